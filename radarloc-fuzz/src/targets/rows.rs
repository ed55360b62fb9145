//! Raw azimuth rows into the streaming converter (the MICRO grid, with
//! crossover): rows of any length and content, with any encoder angle and
//! timestamp, in any order, with resets and takes. Every push of a row of
//! the right length must succeed and count; every other length must be
//! refused with `RowLength` and change nothing. Every published turn must
//! have each slot placed or filled, no run of filled slots longer than
//! `MAX_FILL`, and the turn counts must add up (published = taken +
//! overwritten + waiting). When the first byte asks for it, one clean turn
//! follows, stamped after every hostile row, which must give exactly the
//! whole-scan converter's image of that scan (nothing of the hostile rows
//! may leak into it).
//!
//! Input: a list of ops, each a tag byte and its operands (a missing
//! operand reads as 0):
//!
//! | tag % 6 | op |
//! | --- | --- |
//! | 0 | fixture row `k` (1 byte), then `n` (1 byte) edits of (offset u16 LE, byte) |
//! | 1 | a row of the right length filled with the next `m` (1 byte) input bytes, repeated |
//! | 2 | a row of length `l` (u16 LE) — usually wrong |
//! | 3 | reset |
//! | 4 | fixture row `k` (u16 LE) with encoder angle `e` (u16 LE) and timestamp `t` (u32 LE) |
//! | 5 | take the waiting turn |

use radarloc_core::polar::{
    builtin, polar_to_cartesian, Progress, StreamingConverter, TurnReport, MAX_FILL,
};
use radarloc_core::{Error, ScanGeometry};

use crate::{fixtures, Outcome};

/// Reads operands off the input; past its end every byte is 0.
pub(crate) struct Ops<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Ops<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    pub(crate) fn done(&self) -> bool {
        self.pos >= self.data.len()
    }

    pub(crate) fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    pub(crate) fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    pub(crate) fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// The next `n` bytes (fewer at the end).
    pub(crate) fn bytes(&mut self, n: usize) -> &'a [u8] {
        let start = self.pos.min(self.data.len());
        let end = (start + n).min(self.data.len());
        self.pos += n;
        &self.data[start..end]
    }
}

/// Row `k` (mod the scan's rows) of the fixture scan, raw.
pub(crate) fn fixture_row(k: u16) -> Vec<u8> {
    let g = ScanGeometry::CTS350X;
    let n = g.row_bytes();
    let k = usize::from(k % g.azimuths);
    fixtures::scan().raw()[k * n..(k + 1) * n].to_vec()
}

/// The next row op's bytes (tags 0–2), drawn from `ops`.
pub(crate) fn hostile_row(tag: u8, ops: &mut Ops<'_>) -> Vec<u8> {
    let n = ScanGeometry::CTS350X.row_bytes();
    match tag % 3 {
        0 => {
            let mut row = fixture_row(u16::from(ops.u8()));
            for _ in 0..ops.u8() {
                let at = usize::from(ops.u16()) % n;
                row[at] = ops.u8();
            }
            row
        }
        1 => {
            let m = usize::from(ops.u8()).max(1);
            let fill = ops.bytes(m).to_vec();
            if fill.is_empty() {
                vec![0; n]
            } else {
                fill.iter().copied().cycle().take(n).collect()
            }
        }
        _ => vec![0xA5; usize::from(ops.u16())],
    }
}

/// Row `k` of the fixture scan with its encoder angle and timestamp set.
fn placed_row(k: u16, encoder: u16, timestamp_us: i64) -> Vec<u8> {
    let mut row = fixture_row(k);
    row[..8].copy_from_slice(&timestamp_us.to_le_bytes());
    row[8..10].copy_from_slice(&encoder.to_le_bytes());
    row
}

/// A published turn: every slot placed or filled, no fill run too long.
fn check_published(report: &TurnReport, azimuths: u16) {
    assert_eq!(
        usize::from(report.rows) + report.filled.len(),
        usize::from(azimuths),
        "a published turn has a slot neither placed nor filled: {report:?}"
    );
    let mut run = 0;
    for k in 0..azimuths {
        run = if report.filled.contains(k) {
            run + 1
        } else {
            0
        };
        assert!(
            run <= MAX_FILL,
            "a published turn filled {run} slots in a run"
        );
    }
}

/// Runs one op list.
pub fn run(data: &[u8]) -> Outcome {
    let lut = builtin::GRID_64_1_5;
    let g = *lut.geometry();
    let mut rows = vec![0; radarloc_core::polar::stream_row_buffer_len(&g)];
    let mut image = vec![0; radarloc_core::polar::stream_image_buffer_len(lut.grid())];
    let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut image)
        .expect("buffers sized for the grid");
    let mut taken = vec![0; lut.grid().pixels()];
    let mut ops = Ops::new(data);
    let finish = ops.u8() & 7 == 0;
    let mut refused = 0usize;
    let mut latest = i64::MIN;
    while !ops.done() {
        let tag = ops.u8() % 6;
        let row = match tag {
            3 => {
                conv.reset();
                assert_eq!(conv.received(), 0);
                assert!(!conv.has_turn());
                continue;
            }
            5 => {
                let waiting = conv.has_turn().then(|| conv.image().to_vec());
                let got = conv.take_turn(&mut taken).expect("an image-sized buffer");
                assert_eq!(got.is_some(), waiting.is_some());
                if let Some(w) = waiting {
                    assert!(w == taken, "take_turn copied another image");
                }
                assert!(!conv.has_turn());
                continue;
            }
            4 => placed_row(ops.u16(), ops.u16(), i64::from(ops.u32())),
            t => hostile_row(t, &mut ops),
        };
        let before = *conv.counters();
        match conv.push_raw(&row) {
            Ok(p) => {
                assert_eq!(
                    row.len(),
                    g.row_bytes(),
                    "a row of the wrong length was taken"
                );
                let after = *conv.counters();
                assert_eq!(after.rows, before.rows + 1);
                let published = after.turns_published - before.turns_published;
                assert_eq!(p == Progress::Complete, published == 1);
                assert!(published <= 1, "one push published two turns");
                if published == 1 {
                    check_published(conv.report(), g.azimuths);
                }
                let mut ts = [0u8; 8];
                ts.copy_from_slice(&row[..8]);
                latest = latest.max(i64::from_le_bytes(ts));
            }
            Err(Error::RowLength { expected, actual }) => {
                assert_ne!(
                    row.len(),
                    g.row_bytes(),
                    "a row of the right length was refused"
                );
                assert_eq!((expected, actual), (g.row_bytes(), row.len()));
                assert_eq!(*conv.counters(), before, "a refused row counted");
                refused += 1;
            }
            Err(e) => panic!("push_raw: unexpected {e:?}"),
        }
        let c = conv.counters();
        assert_eq!(
            c.turns_published,
            c.turns_taken + c.turns_dropped + u32::from(conv.has_turn()),
            "turn counts do not add up: {c:?}"
        );
    }
    if !finish {
        return if refused > 0 { "RowLength" } else { "pushed" }.to_owned();
    }
    // One clean turn stamped after every hostile row (a row stamped at the
    // end of time leaves no later stamp: start afresh then).
    let Some(start) = latest
        .checked_add(1)
        .filter(|s| s.checked_add(400).is_some())
    else {
        return "clean turn skipped: no later stamp".to_owned();
    };
    let scan = fixtures::scan();
    let published = conv.counters().turns_published;
    for k in 0..g.azimuths {
        let encoder = g.nominal_encoder(k) as u16;
        conv.push_raw(&placed_row(k, encoder, start + i64::from(k)))
            .expect("a clean row is taken");
    }
    // Its first row may end the hostile turn (published if repairable).
    let more = conv.counters().turns_published - published;
    assert!(
        more == 1 || more == 2,
        "the clean turn was not published ({more})"
    );
    let mut fresh = vec![0; lut.grid().pixels()];
    polar_to_cartesian(&lut, &scan.polar(), true, &mut fresh).expect("the fixture converts");
    assert!(
        conv.image() == fresh.as_slice(),
        "a clean turn after hostile rows differs from a fresh conversion"
    );
    let report = conv.report();
    assert!(
        report.encoder_mismatch.is_empty() && report.filled.is_empty() && report.dropped == 0,
        "a clean turn is not clean: {report:?}"
    );
    "clean turn identical".to_owned()
}

/// A clean turn; a row of each kind then a clean turn; wrong lengths.
pub fn seeds() -> Vec<Vec<u8>> {
    let mut clean = vec![0u8];
    for k in 0..=255u8 {
        clean.extend([0, k, 0]);
    }
    // Rows placed by angle: turn 1 with rows 17 and 18 lost and row 40
    // sent twice, a stray angle, a take, then the start of turn 2.
    let mut placed = vec![0u8];
    let g = ScanGeometry::CTS350X;
    for (t, k) in (0..400u16)
        .filter(|k| *k != 17 && *k != 18)
        .chain([40, 0, 1])
        .enumerate()
    {
        placed.push(4);
        placed.extend(k.to_le_bytes());
        placed.extend((g.nominal_encoder(k) as u16).to_le_bytes());
        placed.extend((t as u32 * 625).to_le_bytes());
    }
    placed.extend([4, 0, 0, 20, 0, 0, 0, 0, 0, 5]);
    vec![
        clean,
        placed,
        vec![0, 0, 7, 2, 0x10, 0x00, 0x00, 1, 4, 1, 2, 3, 4, 3],
        vec![8, 2, 0xC3, 0x0E, 2, 0xC2, 0x0E, 2, 0, 0, 2, 0xFF, 0xFF],
        vec![0, 0, 0, 1, 0x0A, 0x00, 0xFF],
    ]
}
