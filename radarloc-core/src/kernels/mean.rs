//! Mean of equal channel groups (UNet++'s mean of its decoder outputs).

use super::params::{OffsetParams, PerTensorQuant};
use super::requant::{ChannelRequant, OutputRange};
use crate::error::Error;

/// Mean of `groups` equal consecutive channel groups:
/// `y = clamp(MBQM(Σ_g (x_g + input_offset)) + output_offset)`; `out` is one group.
pub fn mean_s8(
    input: &[i8],
    groups: usize,
    params: OffsetParams,
    quant: PerTensorQuant,
    out: &mut [i8],
) -> Result<(), Error> {
    let n = out.len();
    if groups == 0 || input.len() != groups * n {
        return Err(Error::OperandShape);
    }
    // Σ_g (x_g + off) = Σ_g x_g + groups·off.
    let base = (groups as i32).wrapping_mul(params.input_offset);
    let mut parts = input.chunks_exact(n.max(1));
    if let (3, Some(a), Some(b), Some(c)) = (groups, parts.next(), parts.next(), parts.next()) {
        // UNet++'s mean of its three decoder outputs: three slices in step
        // (the strided loop of the general case was ~85 instructions an
        // output on the M4).
        let q = ChannelRequant::new(base, quant.pair(), 3 * 128);
        if q.is_short() {
            let range = OutputRange::new(
                params.output_offset,
                params.activation.min,
                params.activation.max,
            );
            let done = mean3_runs(&q, &range, [a, b, c], out);
            let [a, b, c] = [a, b, c].map(|x| x.get(done..).unwrap_or_default());
            let out = out.get_mut(done..).unwrap_or_default();
            mean3_pairs(&q, &range, [a, b, c], out);
            return Ok(());
        }
        for (y, ((&a, &b), &c)) in out.iter_mut().zip(a.iter().zip(b).zip(c)) {
            let acc = base.wrapping_add(i32::from(a) + i32::from(b) + i32::from(c));
            *y = params.requantize(acc, quant.pair());
        }
        return Ok(());
    }
    for (i, y) in out.iter_mut().enumerate() {
        let acc = input
            .iter()
            .skip(i)
            .step_by(n.max(1))
            .fold(base, |a, &v| a.wrapping_add(i32::from(v)));
        *y = params.requantize(acc, quant.pair());
    }
    Ok(())
}

/// The short form of the three-group mean, two outputs a turn.
fn mean3_pairs(q: &ChannelRequant, range: &OutputRange, [a, b, c]: [&[i8]; 3], out: &mut [i8]) {
    let sum = |x: i8, y: i8, z: i8| i32::from(x) + i32::from(y) + i32::from(z);
    let (ys, y_tail) = out.as_chunks_mut::<2>();
    let ((a2, at), (b2, bt), (c2, ct)) =
        (a.as_chunks::<2>(), b.as_chunks::<2>(), c.as_chunks::<2>());
    for (y, ((&[a0, a1], &[b0, b1]), &[c0, c1])) in ys.iter_mut().zip(a2.iter().zip(b2).zip(c2)) {
        *y = q.pair_as::<true>(sum(a0, b0, c0), sum(a1, b1, c1), range);
    }
    for (y, ((&a, &b), &c)) in y_tail.iter_mut().zip(at.iter().zip(bt).zip(ct)) {
        *y = q.pair_as::<true>(sum(a, b, c), 0, range)[0];
    }
}

/// With the `mve` feature, the whole three-group mean in Helium
/// ([`ChannelRequant::requantize_sum3`], any short channel); with `dsp`,
/// 16 outputs a turn: the sums into a row of accumulators, then the
/// convolutions' assembly run requantizes them, but only for a channel in
/// the folded form (no left shift), which MICRO's mean is not: on the M4F
/// it runs [`mean3_pairs`]. Returns how many outputs it wrote (with
/// `dsp`, a multiple of 16; 0 without either feature or if the channel
/// does not allow the form).
fn mean3_runs(
    q: &ChannelRequant,
    range: &OutputRange,
    [a, b, c]: [&[i8]; 3],
    out: &mut [i8],
) -> usize {
    if let Some(done) = q.requantize_sum3(range, [a, b, c], out) {
        return done;
    }
    let Some(round) = q
        .folded_round(range.offset())
        .filter(|_| cfg!(all(feature = "dsp", target_arch = "arm")))
    else {
        return 0;
    };
    let mut done = 0;
    let mut acc = [0i32; 16];
    let chunks = (a.as_chunks::<16>().0.iter())
        .zip(b.as_chunks::<16>().0)
        .zip(c.as_chunks::<16>().0);
    for (y, ((a, b), c)) in out.as_chunks_mut::<16>().0.iter_mut().zip(chunks) {
        for (s, ((&a, &b), &c)) in acc.iter_mut().zip(a.iter().zip(b).zip(c)) {
            *s = i32::from(a) + i32::from(b) + i32::from(c);
        }
        if !q.requantize_run(round, range, &acc, y) {
            break;
        }
        done += 16;
    }
    done
}
