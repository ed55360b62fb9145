//! Where an azimuth row goes: its slot from its encoder angle, and the turn
//! boundary from the encoder wrapping (not from a row count).
//!
//! A Navtech radar sends one azimuth per Ethernet packet. A lost packet is a
//! missing slot, a repeated one a duplicate, a reordered one a late row; a
//! counted turn would shift every later row by one. Placing each row by the
//! angle it carries keeps every fault inside the turn it happened in.
//!
//! The rules, in the order they are applied to a row whose encoder matched
//! slot `s`, the last placed slot being `l` (turn of `N` slots):
//!
//! - `d = (s − l) mod N` is how far forward the row lies;
//! - `d = 0` and a timestamp no later than the last row's: a **duplicate**,
//!   dropped;
//! - `N − d ≤ REORDER_WINDOW` and a timestamp no later than the last row's:
//!   a **late** row (captured before it, reordered on the way; its pixels
//!   are already written), dropped;
//! - otherwise the row is `d` slots ahead; if `s ≤ l` the turn wrapped on the
//!   way: the turn in progress ends after its last `N − 1 − l` slots are
//!   filled, and the row opens the next turn after its first `s` slots.
//!   A row captured after the last one is never late or a duplicate: at the
//!   same or a nearby earlier slot it is a later turn (rows were lost).
//!
//! Missing slots are filled by [`MAX_FILL`]-bounded rules (`stream.rs`).

use crate::geometry::ScanGeometry;

/// Missing slots filled in a row's place at most: a longer run of lost rows
/// tears the turn (dropped, counted), so no push ever converts more than
/// `2·MAX_FILL + 1` slots (a tail and a head gap across a wrap, and the row).
pub const MAX_FILL: u16 = 4;

/// How far back a row may arrive and still count as late rather than as the
/// next turn.
pub const REORDER_WINDOW: u16 = 8;

/// The slot whose nominal encoder angle `encoder` is nearest (circularly,
/// over `encoder_size` counts), if it lies strictly within half an encoder
/// step of it; `None` for an angle between slots or past `encoder_size`.
pub fn slot_of(geometry: &ScanGeometry, encoder: u16) -> Option<u16> {
    let size = u32::from(geometry.encoder_size);
    let step = u32::from(geometry.encoder_step);
    let e = u32::from(encoder);
    if e >= size || step == 0 {
        return None;
    }
    // Counts past row 0's angle, on the circle.
    let rel = (e + size - u32::from(geometry.first_encoder) % size) % size;
    let near = (rel + step / 2) / step;
    let slot = if near >= u32::from(geometry.azimuths) {
        // Past the last slot: only the wrap back to slot 0 can be near.
        0
    } else {
        near
    };
    let nominal = (slot * step) % size;
    let off = rel.abs_diff(nominal);
    let off = off.min(size - off);
    // Strictly within half a step: a halfway angle belongs to no slot.
    if 2 * off < step {
        u16::try_from(slot).ok()
    } else {
        None
    }
}

/// What to do with a row whose encoder matched `slot`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Placement {
    /// The first row since start-up or a reset: the turn opens at `slot`
    /// (its first `slot` slots are missing).
    Open,
    /// Within the turn: `gap` missing slots come before it.
    Forward {
        /// Missing slots between the last row and this one.
        gap: u16,
    },
    /// The encoder wrapped: `tail` missing slots end the turn in progress;
    /// the row opens the next turn at its slot.
    Wrap {
        /// Missing slots at the end of the turn in progress.
        tail: u16,
    },
    /// The same slot as the last row.
    Duplicate,
    /// A slot shortly before the last row's.
    Late,
}

/// The placement of a row at `slot` after `last` (`None`: no row yet);
/// `newer`: the row was captured after the last one.
pub(crate) fn place(azimuths: u16, last: Option<u16>, slot: u16, newer: bool) -> Placement {
    let Some(last) = last else {
        return Placement::Open;
    };
    let n = u32::from(azimuths);
    // A checked geometry has ≥ 2 azimuths; 0 would only divide by zero.
    let Some(d) = (u32::from(slot) + n)
        .checked_sub(u32::from(last).checked_rem(n).unwrap_or(0))
        .and_then(|x| x.checked_rem(n))
    else {
        return Placement::Open;
    };
    if d == 0 && !newer {
        Placement::Duplicate
    } else if d != 0 && n - d <= u32::from(REORDER_WINDOW) && !newer {
        Placement::Late
    } else if slot <= last {
        Placement::Wrap {
            tail: azimuths.saturating_sub(1).saturating_sub(last),
        }
    } else {
        Placement::Forward {
            gap: slot - last - 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_angles_match_their_slots_and_halfway_angles_none() {
        let g = ScanGeometry::CTS350X;
        for k in 0..g.azimuths {
            let e = g.nominal_encoder(k) as u16;
            assert_eq!(slot_of(&g, e), Some(k));
            for j in 1..=6 {
                assert_eq!(slot_of(&g, (e + j) % 5600), Some(k), "{e}+{j}");
                assert_eq!(slot_of(&g, (e + 5600 - j) % 5600), Some(k), "{e}-{j}");
            }
            assert_eq!(slot_of(&g, (e + 7) % 5600), None, "halfway after {k}");
        }
        // 0..=5 lie within 6 counts of slot 399 (5599) across the wrap.
        assert_eq!(slot_of(&g, 0), Some(399));
        assert_eq!(slot_of(&g, 5), Some(399));
        assert_eq!(slot_of(&g, 6), None);
        assert_eq!(slot_of(&g, 7), Some(0));
        assert_eq!(slot_of(&g, 5600), None);
        assert_eq!(slot_of(&g, u16::MAX), None);
    }

    #[test]
    fn placement_rules() {
        assert_eq!(place(400, None, 17, true), Placement::Open);
        assert_eq!(place(400, Some(5), 6, true), Placement::Forward { gap: 0 });
        assert_eq!(place(400, Some(5), 9, true), Placement::Forward { gap: 3 });
        assert_eq!(place(400, Some(5), 5, false), Placement::Duplicate);
        assert_eq!(place(400, Some(5), 0, false), Placement::Late);
        assert_eq!(place(400, Some(20), 12, false), Placement::Late);
        assert_eq!(
            place(400, Some(20), 11, false),
            Placement::Wrap { tail: 379 }
        );
        assert_eq!(place(400, Some(399), 0, true), Placement::Wrap { tail: 0 });
        assert_eq!(place(400, Some(397), 2, true), Placement::Wrap { tail: 2 });
        assert_eq!(place(400, Some(3), 395, false), Placement::Late);
        assert_eq!(
            place(400, Some(3), 394, false),
            Placement::Forward { gap: 390 }
        );
        // Captured later: a later turn, not a stale packet.
        assert_eq!(place(400, Some(5), 5, true), Placement::Wrap { tail: 394 });
        assert_eq!(place(400, Some(5), 0, true), Placement::Wrap { tail: 394 });
        assert_eq!(
            place(400, Some(3), 396, true),
            Placement::Forward { gap: 392 }
        );
    }
}
