//! Raw azimuth rows into the streaming converter (the MICRO grid, with
//! crossover): rows of any length and content, in any order, with resets.
//! Every push of a row of the right length must succeed and count; every
//! other length must be refused with `RowLength` and change nothing. When
//! the first byte asks for it, the turn in progress is then finished with
//! clean rows and one clean turn follows, which must give exactly the
//! whole-scan converter's image of that scan (nothing of the hostile rows
//! may leak into it).
//!
//! Input: a list of ops, each a tag byte and its operands (a missing
//! operand reads as 0):
//!
//! | tag % 4 | op |
//! | --- | --- |
//! | 0 | fixture row `k` (1 byte), then `n` (1 byte) edits of (offset u16 LE, byte) |
//! | 1 | a row of the right length filled with the next `m` (1 byte) input bytes, repeated |
//! | 2 | a row of length `l` (u16 LE) — usually wrong |
//! | 3 | reset |

use radarloc_core::polar::{builtin, polar_to_cartesian, Progress, StreamingConverter};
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

/// Runs one op list.
pub fn run(data: &[u8]) -> Outcome {
    let lut = builtin::GRID_64_1_5;
    let g = *lut.geometry();
    let mut rows = vec![0; radarloc_core::polar::stream_row_buffer_len(&g)];
    let mut image = vec![0; radarloc_core::polar::stream_image_buffer_len(lut.grid())];
    let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut image)
        .expect("buffers sized for the grid");
    let mut ops = Ops::new(data);
    let finish = ops.u8() & 7 == 0;
    let mut refused = 0usize;
    while !ops.done() {
        let tag = ops.u8();
        if tag % 4 == 3 {
            conv.reset();
            assert_eq!(conv.received(), 0);
            continue;
        }
        let row = hostile_row(tag % 4, &mut ops);
        let before = conv.received() % g.azimuths;
        match conv.push_raw(&row) {
            Ok(p) => {
                assert_eq!(
                    row.len(),
                    g.row_bytes(),
                    "a row of the wrong length was taken"
                );
                assert_eq!(conv.received(), before + 1);
                assert_eq!(p == Progress::Complete, conv.received() == g.azimuths);
            }
            Err(Error::RowLength { expected, actual }) => {
                assert_ne!(
                    row.len(),
                    g.row_bytes(),
                    "a row of the right length was refused"
                );
                assert_eq!((expected, actual), (g.row_bytes(), row.len()));
                assert_eq!(
                    conv.received() % g.azimuths,
                    before,
                    "a refused row counted"
                );
                refused += 1;
            }
            Err(e) => panic!("push_raw: unexpected {e:?}"),
        }
    }
    if !finish {
        return if refused > 0 { "RowLength" } else { "pushed" }.to_owned();
    }
    // Finish the hostile turn with clean rows, then one clean turn.
    while conv.received() % g.azimuths != 0 {
        conv.push_raw(&fixture_row(conv.received()))
            .expect("a clean row is taken");
    }
    let scan = fixtures::scan();
    for k in 0..g.azimuths {
        conv.push_raw(&fixture_row(k))
            .expect("a clean row is taken");
    }
    let mut fresh = vec![0; lut.grid().pixels()];
    polar_to_cartesian(&lut, &scan.polar(), true, &mut fresh).expect("the fixture converts");
    assert!(
        conv.image() == fresh.as_slice(),
        "a clean turn after hostile rows differs from a fresh conversion"
    );
    assert!(conv.report().is_nominal(), "a clean turn is not nominal");
    "clean turn identical".to_owned()
}

/// A clean turn; a row of each kind then a clean turn; wrong lengths.
pub fn seeds() -> Vec<Vec<u8>> {
    let mut clean = vec![0u8];
    for k in 0..=255u8 {
        clean.extend([0, k, 0]);
    }
    vec![
        clean,
        vec![0, 0, 7, 2, 0x10, 0x00, 0x00, 1, 4, 1, 2, 3, 4, 3],
        vec![8, 2, 0xC3, 0x0E, 2, 0xC2, 0x0E, 2, 0, 0, 2, 0xFF, 0xFF],
        vec![0, 0, 0, 1, 0x0A, 0x00, 0xFF],
    ]
}
