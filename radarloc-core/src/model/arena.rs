//! Liveness-planned activation arena, computed by `const fn`.
//!
//! Every int8 buffer is live from the first op that touches it to the last.
//! Buffers are placed largest first, each at the lowest 4-byte-aligned
//! offset that does not overlap any already placed buffer whose lifetime
//! overlaps its own (the greedy-by-size plan of TFLite Micro's arena
//! planner). The result is compared with [`Graph::peak_live_bytes`], the
//! lower bound no plan can beat.

#![allow(clippy::indexing_slicing)] // const fns; indices bounded by the graph's counts

use super::graph::Graph;

/// Alignment of every buffer in the arena, bytes.
pub const ARENA_ALIGN: usize = 4;

/// Caller-owned arena storage aligned to 8 bytes (a plain `[i8; N]` static
/// may sit at any address): every buffer then starts word-aligned, which
/// the upsample's word-pair (`LDRD`/`STRD`) loop needs. Any `&mut [i8]`
/// works with [`Interpreter`](crate::interpreter::Interpreter); kernels
/// that need alignment fall back to their byte-wise loops without it.
///
/// ```
/// use radarloc_core::model::{Arena, MICRO_ARENA_BYTES};
/// static mut ARENA: Arena<MICRO_ARENA_BYTES> = Arena::new();
/// let mut local = Arena::<64>::new();
/// assert_eq!(local.0.as_ptr() as usize % 8, 0);
/// ```
#[derive(Clone, Copy, Debug)]
#[repr(C, align(8))]
pub struct Arena<const N: usize>(pub [i8; N]);

impl<const N: usize> Arena<N> {
    /// An arena of zeros.
    pub const fn new() -> Self {
        Self([0; N])
    }
}

impl<const N: usize> Default for Arena<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Where each buffer lives in the arena.
///
/// A plan may be split in two regions (two memories, e.g. SRAM and a
/// core-coupled RAM): offsets below `split` are the first region's, the
/// rest the second's, counted from `split`; no buffer crosses it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArenaPlan<const B: usize> {
    /// Byte offset of buffer `i` (0 for buffers not in the arena).
    pub offsets: [usize; B],
    /// Arena bytes the plan needs.
    pub size: usize,
    /// Bytes of the first region (`size` for a plan in one region).
    pub split: usize,
}

/// An [`ArenaPlan`] borrowed: what a [`Model`](crate::interpreter::Model)
/// holds, whatever the plan's capacity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanView<'p> {
    /// Byte offset of buffer `i` (0 for buffers not in the arena).
    pub offsets: &'p [usize],
    /// Arena bytes the plan needs.
    pub size: usize,
    /// Bytes of the first region (`size` for a plan in one region).
    pub split: usize,
}

impl<const B: usize> ArenaPlan<B> {
    /// This plan borrowed.
    pub const fn view(&self) -> PlanView<'_> {
        PlanView {
            offsets: &self.offsets,
            size: self.size,
            split: self.split,
        }
    }
}

const fn round_up(n: usize) -> usize {
    n.div_ceil(ARENA_ALIGN) * ARENA_ALIGN
}

impl<const O: usize, const B: usize> Graph<O, B> {
    /// The arena plan of this graph, in one region.
    pub const fn plan_arena(&self) -> ArenaPlan<B> {
        let plan = self.plan_arena_split(usize::MAX);
        ArenaPlan {
            split: plan.size,
            ..plan
        }
    }

    /// The arena plan of this graph in two regions: the first `split`
    /// bytes and the rest (a buffer that would cross `split` starts at it).
    /// `split` must be a multiple of [`ARENA_ALIGN`].
    pub const fn plan_arena_split(&self, split: usize) -> ArenaPlan<B> {
        let n = if self.buffer_count() < B {
            self.buffer_count()
        } else {
            B
        };
        let mut size = [0usize; B];
        let mut first = [0usize; B];
        let mut last = [0usize; B];
        let mut order = [0usize; B];
        let mut i = 0;
        while i < n {
            size[i] = round_up(self.buffer_bytes(i as u16));
            if let Some((f, l)) = self.lifetime(i as u16) {
                first[i] = f;
                last[i] = l;
            } else {
                size[i] = 0;
            }
            order[i] = i;
            i += 1;
        }
        // Largest first (insertion sort; ties by index keep the plan deterministic).
        i = 1;
        while i < n {
            let mut j = i;
            while j > 0 && size[order[j - 1]] < size[order[j]] {
                let t = order[j - 1];
                order[j - 1] = order[j];
                order[j] = t;
                j -= 1;
            }
            i += 1;
        }
        let mut offsets = [0usize; B];
        let mut placed = [false; B];
        let mut total = 0;
        let mut k = 0;
        while k < n {
            let b = order[k];
            k += 1;
            if size[b] == 0 {
                continue;
            }
            let mut candidate = 0;
            let mut moved = true;
            while moved {
                moved = false;
                let mut p = 0;
                while p < n {
                    let lifetimes_overlap = placed[p] && first[p] <= last[b] && first[b] <= last[p];
                    if lifetimes_overlap
                        && candidate < offsets[p] + size[p]
                        && offsets[p] < candidate + size[b]
                    {
                        candidate = offsets[p] + size[p];
                        moved = true;
                    }
                    p += 1;
                }
                if candidate < split && candidate + size[b] > split {
                    candidate = split;
                    moved = true;
                }
            }
            offsets[b] = candidate;
            placed[b] = true;
            if candidate + size[b] > total {
                total = candidate + size[b];
            }
        }
        ArenaPlan {
            offsets,
            size: total,
            split: if split < total { split } else { total },
        }
    }
}
