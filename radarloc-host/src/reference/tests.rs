//! Unit tests of the float reference (hand-computed cases of every op) and
//! of the integer reference against the float reference op by op.

use radarloc_core::model::config::{MICRO, MICRO_RESNET, MICRO_UNET};
use radarloc_core::model::graph::{BufferKind, Op, OpKind, Shape, Tag, View, NONE};

use crate::graph::HostGraph;
use crate::reference::float::{run_op, BatchNorm, FloatModel, FloatParams};
use crate::reference::int::{IntModel, LayerOutput};
use crate::tools::ptq::{calibrate, quantize};
use crate::weights::Weights;

/// A graph of `shapes` (buffer 0 first) and one op; runs it on `data`.
fn one_op(
    shapes: &[Shape],
    kind: OpKind,
    inputs: [View; 2],
    output: View,
    p: &FloatParams,
    data: &[Vec<f32>],
) -> Vec<f32> {
    let mut g = Box::new(HostGraph::new());
    for &s in shapes {
        g.add_buffer(s, BufferKind::Int8, NONE);
    }
    g.add_op(kind, inputs[0], inputs[1], output, Tag::Empty);
    let mut bufs: Vec<Vec<f32>> = shapes.iter().map(|s| vec![0.0; s.elems()]).collect();
    for (b, d) in bufs.iter_mut().zip(data) {
        b.copy_from_slice(d);
    }
    let op: Op = g.ops()[0];
    run_op(&g, &op, p, &bufs, &[])
}

fn v(buffer: u16, c0: u16, c: u16) -> View {
    View { buffer, c0, c }
}

fn conv(k: u8, stride: u8, pad: u8) -> OpKind {
    OpKind::Conv {
        k,
        stride,
        pad,
        bn: false,
        relu: false,
        bias: false,
        broadcast: 1,
    }
}

fn params(weight: Vec<f32>, bias: Vec<f32>) -> FloatParams {
    FloatParams {
        weight,
        bias,
        bn: None,
    }
}

fn seq(n: usize) -> Vec<f32> {
    (1..=n).map(|v| v as f32).collect()
}

#[test]
fn conv_with_padding_stride_concat_broadcast_and_bn() {
    // 3×3 ones kernel, pad 1, on 1..9: neighbourhood sums, + bias 1.
    let y = one_op(
        &[Shape::new(1, 3, 3), Shape::new(1, 3, 3)],
        conv(3, 1, 1),
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &params(vec![1.0; 9], vec![1.0]),
        &[seq(9)],
    );
    assert_eq!(y, [13.0, 22.0, 17.0, 28.0, 46.0, 34.0, 25.0, 40.0, 29.0]);
    // Stride 2, pad 1, centre tap only: picks (0,0), (0,2), (2,0), (2,2).
    let mut centre = vec![0.0; 9];
    centre[4] = 1.0;
    let y = one_op(
        &[Shape::new(1, 4, 4), Shape::new(1, 2, 2)],
        conv(3, 2, 1),
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &params(centre, vec![]),
        &[seq(16)],
    );
    assert_eq!(y, [1.0, 3.0, 9.0, 11.0]);
    // Two input views are one concatenated input: 2·10 + 3·100.
    let y = one_op(
        &[
            Shape::new(1, 1, 1),
            Shape::new(1, 1, 1),
            Shape::new(1, 1, 1),
        ],
        conv(1, 1, 0),
        [v(0, 0, 1), v(1, 0, 1)],
        v(2, 0, 1),
        &params(vec![10.0, 100.0], vec![]),
        &[vec![2.0], vec![3.0]],
    );
    assert_eq!(y, [320.0]);
    // A 3-channel broadcast of one plane: (1 + 2 + 3)·5.
    let kind = OpKind::Conv {
        k: 1,
        stride: 1,
        pad: 0,
        bn: false,
        relu: false,
        bias: false,
        broadcast: 3,
    };
    let y = one_op(
        &[Shape::new(1, 1, 1), Shape::new(1, 1, 1)],
        kind,
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &params(vec![1.0, 2.0, 3.0], vec![]),
        &[vec![5.0]],
    );
    assert_eq!(y, [30.0]);
    // BatchNorm (γ 2, β 1, μ 3, σ 2) then ReLU: x ↦ max(0, x − 2).
    let kind = OpKind::Conv {
        k: 1,
        stride: 1,
        pad: 0,
        bn: true,
        relu: true,
        bias: false,
        broadcast: 1,
    };
    let mut p = params(vec![1.0], vec![]);
    p.bn = Some(BatchNorm {
        gamma: vec![2.0],
        beta: vec![1.0],
        mean: vec![3.0],
        std: vec![2.0],
    });
    let y = one_op(
        &[Shape::new(1, 1, 4), Shape::new(1, 1, 4)],
        kind,
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &p,
        &[vec![1.0, 2.0, 5.0, 9.0]],
    );
    assert_eq!(y, [0.0, 0.0, 3.0, 7.0]);
}

#[test]
fn pre_activation_bn_pools_upsample_mean() {
    // Affine on a channel slice: channel 1 of a 2-channel buffer.
    let mut p = params(vec![], vec![]);
    p.bn = Some(BatchNorm {
        gamma: vec![1.0],
        beta: vec![-1.0],
        mean: vec![0.0],
        std: vec![0.5],
    });
    let y = one_op(
        &[Shape::new(2, 1, 2), Shape::new(1, 1, 2)],
        OpKind::Affine { relu: true },
        [v(0, 1, 1), View::NONE],
        v(1, 0, 1),
        &p,
        &[vec![9.0, 9.0, 0.25, 2.0]],
    );
    assert_eq!(y, [0.0, 3.0]);
    let none = params(vec![], vec![]);
    let y = one_op(
        &[Shape::new(1, 4, 4), Shape::new(1, 2, 2)],
        OpKind::MaxPool {
            k: 3,
            stride: 2,
            pad: 1,
        },
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &none,
        &[seq(16)],
    );
    assert_eq!(y, [6.0, 8.0, 14.0, 16.0]);
    let y = one_op(
        &[Shape::new(1, 4, 4), Shape::new(1, 2, 2)],
        OpKind::AvgPool { k: 2, stride: 2 },
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &none,
        &[seq(16)],
    );
    assert_eq!(y, [3.5, 5.5, 11.5, 13.5]);
    let y = one_op(
        &[Shape::new(1, 2, 2), Shape::new(1, 4, 4)],
        OpKind::Upsample2x,
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &none,
        &[seq(4)],
    );
    assert_eq!(
        y,
        [1.0, 1.0, 2.0, 2.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 3.0, 3.0, 4.0, 4.0]
    );
    let y = one_op(
        &[Shape::new(2, 1, 2), Shape::new(1, 1, 2)],
        OpKind::Mean { groups: 2 },
        [v(0, 0, 2), View::NONE],
        v(1, 0, 1),
        &none,
        &[vec![1.0, 3.0, 5.0, 7.0]],
    );
    assert_eq!(y, [3.0, 5.0]);
}

#[test]
fn sigmoid_mul_add_gap_fc() {
    let none = params(vec![], vec![]);
    let s = [
        Shape::new(1, 1, 2),
        Shape::new(1, 1, 2),
        Shape::new(1, 1, 2),
    ];
    let y = one_op(
        &s[..2],
        OpKind::Sigmoid,
        [v(0, 0, 1), View::NONE],
        v(1, 0, 1),
        &none,
        &[vec![0.0, 3f32.ln()]],
    );
    assert!(
        (y[0] - 0.5).abs() < 1e-7 && (y[1] - 0.75).abs() < 1e-6,
        "{y:?}"
    );
    let y = one_op(
        &s,
        OpKind::Mul,
        [v(0, 0, 1), v(1, 0, 1)],
        v(2, 0, 1),
        &none,
        &[vec![0.5, 2.0], vec![4.0, -3.0]],
    );
    assert_eq!(y, [2.0, -6.0]);
    let y = one_op(
        &s,
        OpKind::Add { relu: true },
        [v(0, 0, 1), v(1, 0, 1)],
        v(2, 0, 1),
        &none,
        &[vec![0.5, 2.0], vec![4.0, -3.0]],
    );
    assert_eq!(y, [4.5, 0.0]);
    let y = one_op(
        &[Shape::new(2, 2, 2), Shape::new(2, 1, 1)],
        OpKind::GlobalAvgPool,
        [v(0, 0, 2), View::NONE],
        v(1, 0, 2),
        &none,
        &[seq(8)],
    );
    assert_eq!(y, [2.5, 6.5]);
    let y = one_op(
        &[Shape::new(3, 1, 1), Shape::new(2, 1, 1)],
        OpKind::FullyConnected { relu: true },
        [v(0, 0, 3), View::NONE],
        v(1, 0, 2),
        &params(vec![1.0, 2.0, 3.0, -1.0, -1.0, -1.0], vec![0.5, 1.0]),
        &[vec![1.0, 1.0, 1.0]],
    );
    assert_eq!(y, [6.5, 0.0]);
}

/// Replays the integer reference and checks every op against the float op
/// evaluated on the same (dequantized) int8 inputs and dequantized int8
/// weights: the int8 result must be within one output quantization step.
fn int_ops_match_float_ops(cfg: radarloc_core::model::ModelConfig) {
    let weights = Weights::init(&cfg, 3);
    let model = FloatModel::new(cfg, weights).unwrap();
    let w = usize::from(cfg.input.width);
    let image: Vec<u8> = (0..w * w).map(|i| ((i * 37) % 251) as u8).collect();
    let ranges = calibrate(&model, std::slice::from_ref(&image), 100.0).unwrap();
    let q = quantize(&model, &ranges, radarloc_core::ScanGeometry::CTS350X).unwrap();
    let int = IntModel::new(q.clone());
    let g = int.graph();
    // The int8 state of every buffer after every op, dequantized.
    let mut state: Vec<Vec<f32>> = g
        .buffers()
        .iter()
        .map(|b| vec![0.0; b.shape.elems()])
        .collect();
    let mut worst = 0.0f64;
    int.forward_with(&image, &mut |index, op, out| {
        let qop = &q.ops[index];
        let out_q = q.buffers[usize::from(op.output.buffer)];
        let s_in = if op.inputs[0].is_some() {
            q.buffers[usize::from(op.inputs[0].buffer)].scale
        } else {
            0.0
        };
        // Float op with the dequantized integer parameters.
        let mut kind = op.kind;
        let mut p = FloatParams::default();
        match &mut kind {
            OpKind::Conv {
                bn,
                broadcast,
                bias,
                ..
            } => {
                (*bn, *broadcast, *bias) = (false, 1, true);
                p = dequantized_linear(qop, usize::from(op.output.c), s_in, out_q.scale);
            }
            OpKind::FullyConnected { .. } => {
                p = dequantized_linear(qop, usize::from(op.output.c), s_in, out_q.scale)
            }
            OpKind::Affine { .. } => {
                let sw: Vec<f32> = (0..qop.weights.len())
                    .map(|c| dequant_scale(qop, c, s_in, out_q.scale))
                    .collect();
                p.bn = Some(BatchNorm {
                    gamma: qop
                        .weights
                        .iter()
                        .zip(&sw)
                        .map(|(&x, s)| f32::from(x) * s)
                        .collect(),
                    beta: qop
                        .bias
                        .iter()
                        .zip(&sw)
                        .map(|(&b, s)| b as f32 * s_in * s)
                        .collect(),
                    mean: vec![0.0; sw.len()],
                    std: vec![1.0; sw.len()],
                });
            }
            _ => {}
        }
        let op2 = Op { kind, ..*op };
        let expect = run_op(g, &op2, &p, &state, &image);
        let plane = g.buffers()[usize::from(op.output.buffer)].shape.plane();
        let start = usize::from(op.output.c0) * plane;
        match out {
            LayerOutput::Int8(values) => {
                let z = f32::from(out_q.zero_point);
                let lo = out_q.scale * (-128.0 - z);
                let hi = out_q.scale * (127.0 - z);
                for (i, (&qv, &e)) in values.iter().zip(&expect).enumerate() {
                    let got = out_q.scale * (f32::from(qv) - z);
                    let err = f64::from((got - e.clamp(lo, hi)).abs()) / f64::from(out_q.scale);
                    worst = worst.max(err);
                    assert!(
                        err <= 1.01,
                        "{} op {index} ({:?}) element {i}: int {got} vs float {e} ({err:.3} steps)",
                        cfg.name,
                        op.kind
                    );
                    state[usize::from(op.output.buffer)][start + i] = got;
                }
            }
            LayerOutput::F32(values) => {
                for (&a, &b) in values.iter().zip(&expect) {
                    assert!(
                        (a - b).abs() <= 1e-3 * b.abs().max(1.0),
                        "{} op {index}: last layer {a} vs {b}",
                        cfg.name
                    );
                }
            }
        }
    })
    .unwrap();
    println!(
        "{}: worst int8-vs-float op error {worst:.3} quantization steps",
        cfg.name
    );
}

/// Float weights and biases of a conv/FC from its int8 tensors.
fn dequantized_linear(
    qop: &crate::tools::ptq::QuantOp,
    cout: usize,
    s_in: f32,
    s_out: f32,
) -> FloatParams {
    let per = qop.weights.len() / cout;
    let sw: Vec<f32> = (0..cout)
        .map(|c| {
            qop.dequant
                .get(c)
                .map_or_else(|| dequant_scale(qop, c, s_in, s_out), |d| d / s_in)
        })
        .collect();
    FloatParams {
        weight: qop
            .weights
            .iter()
            .enumerate()
            .map(|(i, &x)| f32::from(x) * sw[i / per])
            .collect(),
        bias: qop
            .bias
            .iter()
            .zip(&sw)
            .map(|(&b, s)| b as f32 * s_in * s)
            .collect(),
        bn: None,
    }
}

/// s_w[c] recovered from the multiplier: M = s_in·s_w/s_out.
fn dequant_scale(q: &crate::tools::ptq::QuantOp, c: usize, s_in: f32, s_out: f32) -> f32 {
    let m = f64::from(q.multiplier[c]) * 2f64.powi(q.shift[c] - 31);
    (m * f64::from(s_out) / f64::from(s_in)) as f32
}

#[test]
fn integer_reference_matches_float_op_by_op_micro() {
    int_ops_match_float_ops(MICRO);
}

#[test]
fn integer_reference_matches_float_op_by_op_unet_and_resnet() {
    int_ops_match_float_ops(MICRO_UNET);
    int_ops_match_float_ops(MICRO_RESNET);
}
