//! Where int8 loses accuracy: every layer's int8 output (the integer
//! reference, dequantized with its buffer's scale and zero point) against
//! the float reference's, on the same images. Each layer sees the int8
//! network's own inputs on one side and the float network's on the other,
//! so the error accumulates as it does in deployment; the layer where it
//! jumps is the one to look at.

use crate::error::ModelError;
use crate::reference::float::FloatModel;
use crate::reference::int::{IntModel, LayerOutput};
use crate::weights::names::{is_resnet, layer_name};

/// One layer's error over the images.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LayerError {
    /// Op index.
    pub op: usize,
    /// Layer name.
    pub name: String,
    /// RMS of the float output.
    pub float_rms: f64,
    /// RMS of (dequantized int8 − float).
    pub error_rms: f64,
    /// Signal-to-quantization-noise ratio, dB (`20·log10(float_rms/error_rms)`).
    pub sqnr_db: f64,
}

/// The per-layer errors of `int` against `float` on `images`.
pub fn layer_errors(
    float: &FloatModel,
    int: &IntModel,
    images: &[Vec<u8>],
) -> Result<Vec<LayerError>, ModelError> {
    let g = float.graph();
    let n = g.op_count();
    let (mut signal, mut noise) = (vec![0f64; n], vec![0f64; n]);
    let mut count = vec![0usize; n];
    let q = int.model();
    for image in images {
        let mut reference: Vec<Vec<f32>> = vec![Vec::new(); n];
        float.forward_with(image, &mut |i, _, out| reference[i] = out.to_vec())?;
        int.forward_with(image, &mut |i, op, out| {
            let Some(f) = reference.get(i) else { return };
            let deq: Vec<f64> = match out {
                LayerOutput::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
                LayerOutput::Int8(v) => {
                    let r = q.buffers[usize::from(op.output.buffer)];
                    v.iter()
                        .map(|&x| f64::from(r.scale) * (f64::from(x) - f64::from(r.zero_point)))
                        .collect()
                }
            };
            for (&d, &x) in deq.iter().zip(f) {
                signal[i] += f64::from(x).powi(2);
                noise[i] += (d - f64::from(x)).powi(2);
            }
            count[i] += deq.len().min(f.len());
        })?;
    }
    let resnet = is_resnet(float.config());
    Ok(g.ops()
        .iter()
        .enumerate()
        .map(|(i, op)| {
            let c = count[i].max(1) as f64;
            let (s, e) = ((signal[i] / c).sqrt(), (noise[i] / c).sqrt());
            LayerError {
                op: i,
                name: layer_name(op.tag, resnet),
                float_rms: s,
                error_rms: e,
                sqnr_db: if e > 0.0 {
                    20.0 * (s / e).log10()
                } else {
                    f64::INFINITY
                },
            }
        })
        .collect())
}

/// The errors as a table, one line per layer.
pub fn render(errors: &[LayerError]) -> String {
    let mut t = format!(
        "{:>4}  {:<40} {:>12} {:>12} {:>9}\n",
        "op", "layer", "float rms", "error rms", "SQNR dB"
    );
    for e in errors {
        t.push_str(&format!(
            "{:>4}  {:<40} {:>12.5} {:>12.5} {:>9.2}\n",
            e.op, e.name, e.float_rms, e.error_rms, e.sqnr_db
        ));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::ptq::{calibrate, quantize};
    use crate::weights::Weights;
    use radarloc_core::model::MICRO;

    #[test]
    fn seeded_micro_errors_are_small_and_the_input_is_exact() {
        let model = FloatModel::new(MICRO, Weights::init(&MICRO, 4)).unwrap();
        let images: Vec<Vec<u8>> = (0..3u32)
            .map(|k| {
                (0..MICRO.input.pixels() as u32)
                    .map(|i| (i.wrapping_mul(2_654_435_761).wrapping_add(k << 20) >> 24) as u8)
                    .collect()
            })
            .collect();
        let ranges = calibrate(&model, &images, 100.0).unwrap();
        let int =
            IntModel::new(quantize(&model, &ranges, radarloc_core::ScanGeometry::CTS350X).unwrap());
        let errors = layer_errors(&model, &int, &images).unwrap();
        assert_eq!(errors.len(), model.graph().op_count());
        assert_eq!(errors[0].name, "input");
        assert!(errors[0].sqnr_db > 100.0, "{:?}", errors[0]);
        for e in &errors {
            assert!(e.float_rms > 0.0 && e.error_rms.is_finite(), "{e:?}");
            assert!(e.sqnr_db > 10.0, "{e:?}");
        }
        assert!(render(&errors).lines().count() == errors.len() + 1);
    }
}
