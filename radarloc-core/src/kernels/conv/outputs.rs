//! The output side shared by the schedules that accumulate a row of one
//! output channel at a time ([`super::interleaved`], [`super::helium`]).

use super::super::params::{Activation, OffsetParams};
use super::super::requant::{ChannelRequant, OutputRange};
use super::Conv;
use crate::error::Error;

/// The output side of a convolution that accumulates rows: every
/// channel's requantization, decoded once per call (its base sums the
/// channel's filter), and a row of accumulators into bytes.
pub(super) struct Outputs {
    range: OutputRange,
    channels: [ChannelRequant; MAX_COUT],
    /// Each channel's rounding term with the output offset folded in
    /// ([`ChannelRequant::folded_round`]), for the assembly run: decoded
    /// here once a call, not once a row (its 64-bit range check was about
    /// 30 instructions on the M4F, 0.2 M a MICRO scan).
    folded: [Option<i32>; MAX_COUT],
}

/// Output channels the requantization table holds (1 KiB of stack).
pub(super) const MAX_COUT: usize = 64;

impl Outputs {
    pub(super) fn new(conv: &Conv<'_, '_>) -> Result<Self, Error> {
        let OffsetParams {
            output_offset,
            activation: Activation { min, max },
            ..
        } = conv.params;
        let mut channels = [ChannelRequant::default(); MAX_COUT];
        let used = channels.get_mut(..conv.out.c).ok_or(Error::OperandShape)?;
        for (co, q) in used.iter_mut().enumerate() {
            *q = ChannelRequant::new(
                conv.folded_bias(co)?,
                conv.channel(co)?.quant,
                conv.sum_bound(),
            );
        }
        let mut folded = [None; MAX_COUT];
        for (f, q) in folded.iter_mut().zip(used.iter()) {
            *f = q.folded_round(output_offset);
        }
        Ok(Self {
            range: OutputRange::new(output_offset, min, max),
            channels,
            folded,
        })
    }

    /// Channel `co`'s accumulators `acc` (an even count) requantized into
    /// `y`.
    #[inline(always)]
    pub(super) fn put(&self, co: usize, acc: &[i32], y: &mut [i8]) -> Result<(), Error> {
        let q = self.channels.get(co).ok_or(Error::OperandShape)?;
        if let Some(Some(round)) = self.folded.get(co) {
            if q.requantize_run(*round, &self.range, acc, y) {
                return Ok(());
            }
        }
        let pairs = y
            .as_chunks_mut::<2>()
            .0
            .iter_mut()
            .zip(acc.as_chunks::<2>().0);
        if q.is_short() {
            for (o, &[a, b]) in pairs {
                *o = q.pair_as::<true>(a, b, &self.range);
            }
        } else {
            for (o, &[a, b]) in pairs {
                *o = q.pair_as::<false>(a, b, &self.range);
            }
        }
        Ok(())
    }
}
