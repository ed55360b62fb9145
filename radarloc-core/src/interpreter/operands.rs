//! Borrowing an op's operands out of the arena: the output mutably, the
//! inputs shared, proven disjoint by splitting (no `unsafe`).

use core::ops::Range;

use crate::error::Error;

/// The activation arena: one caller slice, or two (a split plan: offsets
/// below `split` in `first`, the rest in `second`, counted from `split`).
#[derive(Debug)]
pub(super) struct Regions<'a> {
    first: &'a mut [i8],
    second: &'a mut [i8],
    split: usize,
}

impl<'a> Regions<'a> {
    /// One region: the whole arena.
    pub(super) fn one(arena: &'a mut [i8]) -> Self {
        let split = arena.len();
        Self {
            first: arena,
            second: &mut [],
            split,
        }
    }

    /// Two regions, split at `split` bytes of the plan.
    pub(super) fn two(first: &'a mut [i8], second: &'a mut [i8], split: usize) -> Self {
        Self {
            first,
            second,
            split,
        }
    }

    /// Which region `r` lies in (`true`: the second) and `r` within it; a
    /// range across the split is [`Error::InvalidGraph`].
    fn locate(&self, r: Range<usize>) -> Result<(bool, Range<usize>), Error> {
        if r.is_empty() {
            Ok((false, 0..0))
        } else if r.end <= self.split {
            Ok((false, r))
        } else if r.start >= self.split {
            Ok((true, r.start - self.split..r.end - self.split))
        } else {
            Err(Error::InvalidGraph)
        }
    }

    pub(super) fn get(&self, r: Range<usize>) -> Result<&[i8], Error> {
        let (second, r) = self.locate(r)?;
        let region: &[i8] = if second { self.second } else { self.first };
        region.get(r).ok_or(Error::InvalidGraph)
    }

    pub(super) fn get_mut(&mut self, r: Range<usize>) -> Result<&mut [i8], Error> {
        let (second, r) = self.locate(r)?;
        let region = if second {
            &mut *self.second
        } else {
            &mut *self.first
        };
        region.get_mut(r).ok_or(Error::InvalidGraph)
    }

    /// `arena[out]` mutably and `arena[ins[i]]` shared; an input overlapping
    /// the output is [`Error::InvalidGraph`] (the plan and the lowering
    /// never do it).
    pub(super) fn split(
        &mut self,
        out: Range<usize>,
        ins: [Range<usize>; 2],
    ) -> Result<(&mut [i8], [&[i8]; 2]), Error> {
        let (out_second, out) = self.locate(out)?;
        let [(a_second, a), (b_second, b)] =
            [self.locate(ins[0].clone())?, self.locate(ins[1].clone())?];
        let (own, other): (&mut [i8], &[i8]) = if out_second {
            (self.second, self.first)
        } else {
            (self.first, self.second)
        };
        let (out_slice, [a_own, b_own]) = split(
            own,
            out,
            [a.clone(), b.clone()],
            [a_second == out_second, b_second == out_second],
        )?;
        let from_other = |r: Range<usize>| other.get(r).ok_or(Error::InvalidGraph);
        let a = if a_second == out_second {
            a_own
        } else {
            from_other(a)?
        };
        let b = if b_second == out_second {
            b_own
        } else {
            from_other(b)?
        };
        Ok((out_slice, [a, b]))
    }
}

/// `arena[out]` mutably and, for each input that lies in this slice
/// (`here`), `arena[ins[i]]` shared (an empty slice for the others).
fn split<'a>(
    arena: &'a mut [i8],
    out: Range<usize>,
    ins: [Range<usize>; 2],
    here: [bool; 2],
) -> Result<(&'a mut [i8], [&'a [i8]; 2]), Error> {
    let (head, rest) = arena
        .split_at_mut_checked(out.start)
        .ok_or(Error::InvalidGraph)?;
    let (out_slice, tail) = rest
        .split_at_mut_checked(out.end.saturating_sub(out.start))
        .ok_or(Error::InvalidGraph)?;
    let (head, tail) = (&*head, &*tail);
    let take = |r: Range<usize>, here: bool| -> Result<&'a [i8], Error> {
        if r.is_empty() || !here {
            Ok(&[])
        } else if r.end <= out.start {
            head.get(r).ok_or(Error::InvalidGraph)
        } else if r.start >= out.end {
            tail.get(r.start - out.end..r.end - out.end)
                .ok_or(Error::InvalidGraph)
        } else {
            Err(Error::InvalidGraph)
        }
    };
    let [a, b] = ins;
    Ok((out_slice, [take(a, here[0])?, take(b, here[1])?]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_disjoint_and_rejects_overlap() {
        let mut arena: [i8; 10] = core::array::from_fn(|i| i as i8);
        let mut one = Regions::one(&mut arena);
        let (out, [a, b]) = one.split(4..6, [0..4, 6..10]).unwrap();
        assert_eq!((out.len(), a, b), (2, &[0, 1, 2, 3][..], &[6, 7, 8, 9][..]));
        assert_eq!(
            one.split(4..6, [3..5, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
        assert_eq!(
            one.split(8..12, [0..1, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
        assert_eq!(
            one.split(0..2, [2..11, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
    }

    #[test]
    fn two_regions_lend_across_and_refuse_the_split() {
        let mut lo: [i8; 6] = core::array::from_fn(|i| i as i8);
        let mut hi: [i8; 4] = core::array::from_fn(|i| 10 + i as i8);
        let mut two = Regions::two(&mut lo, &mut hi, 6);
        // Output in the second region, inputs in both.
        let (out, [a, b]) = two.split(8..10, [0..2, 6..8]).unwrap();
        assert_eq!((out, a, b), (&mut [12, 13][..], &[0, 1][..], &[10, 11][..]));
        // Output in the first, an input in the second.
        let (out, [a, b]) = two.split(2..4, [7..9, 0..0]).unwrap();
        assert_eq!((out, a, b), (&mut [2, 3][..], &[11, 12][..], &[][..]));
        assert_eq!(two.get(5..7).unwrap_err(), Error::InvalidGraph);
        assert_eq!(
            two.split(4..8, [0..1, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
        assert_eq!(two.get_mut(9..11).unwrap_err(), Error::InvalidGraph);
        assert_eq!(two.get(6..10).unwrap(), &[10, 11, 12, 13][..]);
    }
}
