//! Borrowing an op's operands out of the arena: the output mutably, the
//! inputs shared, proven disjoint by splitting (no `unsafe`).

use core::ops::Range;

use crate::error::Error;

/// `arena[out]` mutably and `arena[ins[i]]` shared; an input overlapping the
/// output is [`Error::InvalidGraph`] (the plan and the lowering never do it).
pub(super) fn split<'a>(
    arena: &'a mut [i8],
    out: Range<usize>,
    ins: [Range<usize>; 2],
) -> Result<(&'a mut [i8], [&'a [i8]; 2]), Error> {
    let (head, rest) = arena
        .split_at_mut_checked(out.start)
        .ok_or(Error::InvalidGraph)?;
    let (out_slice, tail) = rest
        .split_at_mut_checked(out.end.saturating_sub(out.start))
        .ok_or(Error::InvalidGraph)?;
    let (head, tail) = (&*head, &*tail);
    let take = |r: Range<usize>| -> Result<&'a [i8], Error> {
        if r.is_empty() {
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
    Ok((out_slice, [take(a)?, take(b)?]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_disjoint_and_rejects_overlap() {
        let mut arena: [i8; 10] = core::array::from_fn(|i| i as i8);
        let (out, [a, b]) = split(&mut arena, 4..6, [0..4, 6..10]).unwrap();
        assert_eq!((out.len(), a, b), (2, &[0, 1, 2, 3][..], &[6, 7, 8, 9][..]));
        assert_eq!(
            split(&mut arena, 4..6, [3..5, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
        assert_eq!(
            split(&mut arena, 8..12, [0..1, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
        assert_eq!(
            split(&mut arena, 0..2, [2..11, 0..0]).unwrap_err(),
            Error::InvalidGraph
        );
    }
}
