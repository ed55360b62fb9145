//! The polar→Cartesian lookup table: encoding and borrowed view; the
//! builder is `generate`.
//!
//! # What one entry holds
//!
//! The Cartesian grid is symmetric under the eight reflections/rotations that
//! map the square onto itself. The table stores only the fundamental domain
//! `x ≥ y ≥ 0` (in pixel half-units `p = |2i − (W−1)|`, `q = |2j − (W−1)|`);
//! the other seven images of each pixel are derived at run time:
//!
//! | bits | field | meaning |
//! | --- | --- | --- |
//! | w0[0..23] | `range_q5` | range coordinate `u` in 1/32 bins (the SDK's, `super::sdk`) |
//! | w0\[23\] | `exception` | some image of this pixel is in the exception list |
//! | w0[24..32] | `a` | `p div 2` |
//! | w1[0..16] | `phi_q5` | image 0's azimuth coordinate minus `base_q5[0]` (φ = atan2(y, x) ∈ [0, π/4]) |
//! | w1[16..24] | `fix` | bit `i`: image `i` needs its correction step |
//! | w1[24..32] | `b` | `q div 2` |
//!
//! Image `i` has azimuth angle `θᵢ = mᵢ·π/2 + sᵢ·φ`. Its sample coordinate
//! `vᵢ` — exactly what the Oxford SDK computes in float32 and OpenCV's remap
//! rounds to 1/32 (`super::sdk`) — equals
//! `base_q5[i] + sᵢ·phi_q5 + fix_step[i]·bitᵢ(fix)`: rounding a sum is off
//! from the sum of the roundings by at most one step, nearly always in the
//! direction of the constant's fraction (the builder takes each image's
//! majority direction). The few pixels where float32 rounding breaks that
//! (a step against the majority, a range that differs between images, the
//! centre pixel of an odd grid, which samples θ = π) are the table's
//! *exceptions*: a list after the entries holding their exact coordinates,
//! flagged in their entry. The builder computes every pixel of every image
//! directly, so the eight-fold table reproduces the full-grid table bit for
//! bit — it is not an approximation of it.
//!
//! The entries hold the coordinates of the SDK's default crossover layout;
//! where the layout without crossover rounds differently (its `v` lacks a
//! float32 `+ 1`), the pixel is an exception of that layout only.
//!
//! An exception takes two entries of storage:
//! `[a | b << 8 | image << 16 | layout << 24, v_q5]`, `[range_q5, 0]`
//! (layout 0: both, 1: crossover only, 2: without crossover only). Every
//! grid tried has at most a dozen.
//!
//! Entries are sorted by φ (exactly: by cross-multiplied slopes), so for
//! every image the azimuth row a pixel needs is monotone along the table
//! (float32 rounding is monotone too). The streaming converter relies on
//! that (checked by the builder, exceptions aside: they are emitted on their
//! own) to emit each pixel as soon as its two azimuth rows have arrived.
//!
//! Pixels whose range index lies at or beyond the last bin read only zeros
//! and are left out of the table.
//!
//! This file is also compiled into `build.rs`, so it depends on nothing but
//! `core`, `libm`, [`crate::error`], [`crate::geometry`] and `super::sdk`.

use core::cmp::Ordering;
use core::f64::consts::FRAC_PI_2;

use super::sdk::{pixel_xy, SdkAxes};
use crate::error::Error;
use crate::geometry::{CartesianGrid, ScanGeometry};

mod generate;
use generate::generate;

/// Fractional bits of sample coordinates: OpenCV's `INTER_BITS`, 1/32 pixel.
pub const COORD_FRAC_BITS: u32 = 5;
const COORD_ONE: f64 = (1u32 << COORD_FRAC_BITS) as f64;
const COORD_MASK: i32 = (1 << COORD_FRAC_BITS) - 1;
const RANGE_Q5_MAX: u32 = (1 << 23) - 1;
const EXCEPTION_FLAG: u32 = 1 << 23;
/// Most exceptions a table may have (two entries of storage each).
pub const MAX_LUT_EXCEPTIONS: usize = 48;

/// One of the eight symmetry images of a fundamental-domain pixel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Image {
    /// Swap the roles of p and q.
    swap: bool,
    /// Negate x (look backwards).
    neg_x: bool,
    /// Negate y (look left).
    neg_y: bool,
    /// θ = quarter·π/2 + sign·φ.
    quarter: u8,
    sign: i32,
}

impl Image {
    const fn new(swap: bool, neg_x: bool, neg_y: bool, quarter: u8, sign: i32) -> Self {
        Self {
            swap,
            neg_x,
            neg_y,
            quarter,
            sign,
        }
    }

    /// Signed (x, y) half-unit coordinates of this image of (p, q).
    pub(crate) const fn half_coords(&self, p: i32, q: i32) -> (i32, i32) {
        let (x, y) = if self.swap { (q, p) } else { (p, q) };
        (
            if self.neg_x { -x } else { x },
            if self.neg_y { -y } else { y },
        )
    }

    /// Image row and column of this image of (p, q) on a grid of `width`:
    /// row 0 is +x, columns grow with +y; (W−1) ∓ h is even by construction.
    pub(crate) const fn pixel(&self, width: u16, p: i32, q: i32) -> (i32, i32) {
        let w1 = width as i32 - 1;
        let (xh, yh) = self.half_coords(p, q);
        ((w1 - xh) / 2, (w1 + yh) / 2)
    }

    /// Whether φ grows along the image's azimuth (entries visited front to back).
    pub(crate) const fn ascending(&self) -> bool {
        self.sign > 0
    }
}

/// The images, in azimuth order θ ∈ [0, π/4], [π/4, π/2], … [7π/4, 2π].
pub(crate) const IMAGES: [Image; 8] = [
    Image::new(false, false, false, 0, 1), // ( p,  q): φ
    Image::new(true, false, false, 1, -1), // ( q,  p): π/2 − φ
    Image::new(true, true, false, 1, 1),   // (−q,  p): π/2 + φ
    Image::new(false, true, false, 2, -1), // (−p,  q): π − φ
    Image::new(false, true, true, 2, 1),   // (−p, −q): π + φ
    Image::new(true, true, true, 3, -1),   // (−q, −p): 3π/2 − φ
    Image::new(true, false, true, 3, 1),   // ( q, −p): 3π/2 + φ
    Image::new(false, false, true, 4, -1), // ( p, −q): 2π − φ
];

/// Which images of (p, q) are distinct pixels (bit i = image i).
pub(crate) const fn distinct_images(p: i32, q: i32) -> u8 {
    if p == 0 {
        0b0000_0001 // the centre pixel of an odd grid
    } else if p == q {
        0b0101_0101 // on a diagonal: images 2k+1 repeat images 2k
    } else if q == 0 {
        0b0010_1011 // on an axis of an odd grid: keep 0, 1, 3, 5
    } else {
        0xFF
    }
}

/// One packed table entry (8 bytes); see the module docs for the layout.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LutEntry(pub(crate) [u32; 2]);

impl LutEntry {
    /// The all-zero entry, for initialising storage.
    pub const ZERO: Self = Self([0; 2]);

    const fn encode(a: u8, b: u8, range_q5: u32, phi_q5: u16, fix: u8, exception: bool) -> Self {
        Self([
            (range_q5 & RANGE_Q5_MAX)
                | (a as u32) << 24
                | if exception { EXCEPTION_FLAG } else { 0 },
            phi_q5 as u32 | (fix as u32) << 16 | (b as u32) << 24,
        ])
    }

    /// Whether an image of this pixel is in the table's exception list.
    const fn has_exception(self) -> bool {
        self.0[0] & EXCEPTION_FLAG != 0
    }

    /// Fundamental-domain pixel half-index `p div 2`.
    pub const fn a(self) -> u8 {
        (self.0[0] >> 24) as u8
    }

    /// Fundamental-domain pixel half-index `q div 2`.
    pub const fn b(self) -> u8 {
        (self.0[1] >> 24) as u8
    }

    /// Range sample coordinate in 1/32 bins.
    pub const fn range_q5(self) -> u32 {
        self.0[0] & RANGE_Q5_MAX
    }

    /// Fundamental angle φ in 1/32 azimuth steps.
    pub const fn phi_q5(self) -> u16 {
        self.0[1] as u16
    }

    const fn fix(self) -> u8 {
        (self.0[1] >> 16) as u8
    }
}

/// Per-image constants of a table: `vᵢ = base_q5[i] + sᵢ·phi_q5 + fix_step[i]·bitᵢ`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageOffsets {
    pub(crate) base_q5: [i32; 8],
    pub(crate) fix_step: [i8; 8],
}

/// Where one output pixel samples the polar data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Sample {
    /// Output pixel index, `row·W + col`.
    pub index: usize,
    /// Azimuth row below the sample point (may be −1 or `azimuths − 1`).
    pub row: i32,
    /// Azimuth fraction in 1/32.
    pub row_frac: u32,
    /// Range coordinate in 1/32 bins.
    pub range_q5: u32,
}

/// A polar→Cartesian lookup table for one (scan geometry, grid) pair,
/// borrowed from flash (the built-in tables) or from caller storage
/// ([`PolarLut::build`]).
#[derive(Clone, Copy, Debug)]
pub struct PolarLut<'a> {
    geometry: ScanGeometry,
    grid: CartesianGrid,
    offsets: ImageOffsets,
    entries: &'a [LutEntry],
    /// Pairs of words per exception (module docs).
    exceptions: &'a [LutEntry],
}

/// One exception: in `layout`, image `image` of the pixel `(a, b)` samples
/// at `v_q5`, `range_q5`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) struct Exception {
    pub(crate) a: u8,
    pub(crate) b: u8,
    pub(crate) image: u8,
    /// 0: both layouts, 1: crossover only, 2: without crossover only.
    pub(crate) layout: u8,
    pub(crate) v_q5: i32,
    pub(crate) range_q5: u32,
}

impl Exception {
    const BOTH: u8 = 0;
    const CROSSOVER: u8 = 1;
    const PLAIN: u8 = 2;

    const fn encode(&self) -> [LutEntry; 2] {
        [
            LutEntry([
                self.a as u32
                    | (self.b as u32) << 8
                    | (self.image as u32) << 16
                    | (self.layout as u32) << 24,
                self.v_q5 as u32,
            ]),
            LutEntry([self.range_q5, 0]),
        ]
    }

    fn decode(pair: &[LutEntry]) -> Option<Self> {
        let (w, r) = (pair.first()?.0, pair.get(1)?.0);
        Some(Self {
            a: w[0] as u8,
            b: (w[0] >> 8) as u8,
            image: (w[0] >> 16) as u8,
            layout: (w[0] >> 24) as u8,
            v_q5: w[1] as i32,
            range_q5: r[0],
        })
    }

    /// Whether it applies to the layout with or without `crossover`.
    pub(crate) const fn applies(&self, crossover: bool) -> bool {
        match self.layout {
            Self::BOTH => true,
            Self::CROSSOVER => crossover,
            _ => !crossover,
        }
    }

    fn is(&self, a: u8, b: u8, i: usize, crossover: bool) -> bool {
        self.a == a && self.b == b && self.image as usize == i && self.applies(crossover)
    }
}

impl<'a> PolarLut<'a> {
    /// Entries a table for `grid` can need (the size of the fundamental
    /// domain); pixels beyond the last range bin are left out, so the built
    /// table may be shorter.
    pub const fn capacity_for(grid: &CartesianGrid) -> usize {
        let half = (grid.width as usize).div_ceil(2);
        half * (half + 1) / 2 + 2 * MAX_LUT_EXCEPTIONS
    }

    /// Builds the table for `geometry` and `grid` into `storage` (at least
    /// [`Self::capacity_for`] entries, or as many as the grid needs).
    ///
    /// ```
    /// use radarloc_core::{polar::{LutEntry, PolarLut}, CartesianGrid, ScanGeometry};
    /// let grid = CartesianGrid::new(64, 1.0);
    /// let mut storage = [LutEntry::ZERO; PolarLut::capacity_for(&CartesianGrid::new(64, 1.0))];
    /// let lut = PolarLut::build(ScanGeometry::CTS350X, grid, &mut storage)?;
    /// assert_eq!(lut.bytes(), lut.len() * 8 + lut.exception_count() * 16);
    /// # Ok::<(), radarloc_core::Error>(())
    /// ```
    pub fn build(
        geometry: ScanGeometry,
        grid: CartesianGrid,
        storage: &'a mut [LutEntry],
    ) -> Result<Self, Error> {
        let (offsets, len, words) = generate(&geometry, &grid, storage)?;
        let capacity = storage.len();
        let used = storage.get(..len + words).ok_or(Error::LutCapacity {
            needed: len + words,
            capacity,
        })?;
        let (entries, exceptions) = used.split_at(len);
        Ok(Self {
            geometry,
            grid,
            offsets,
            entries,
            exceptions,
        })
    }

    /// Assembles a table generated by `build.rs` (trusted input).
    pub(crate) const fn from_generated(
        geometry: ScanGeometry,
        grid: CartesianGrid,
        offsets: ImageOffsets,
        entries: &'a [LutEntry],
        exceptions: &'a [LutEntry],
    ) -> Self {
        Self {
            geometry,
            grid,
            offsets,
            entries,
            exceptions,
        }
    }

    /// The scan geometry the table was built for.
    pub const fn geometry(&self) -> &ScanGeometry {
        &self.geometry
    }

    /// The Cartesian grid the table produces.
    pub const fn grid(&self) -> &CartesianGrid {
        &self.grid
    }

    /// Number of entries.
    pub const fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the table is empty (a grid entirely beyond the sensor's range).
    pub const fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Bytes of the entries and exceptions (what the table costs in flash).
    pub const fn bytes(&self) -> usize {
        core::mem::size_of_val(self.entries) + core::mem::size_of_val(self.exceptions)
    }

    /// The packed entries.
    pub const fn entries(&self) -> &'a [LutEntry] {
        self.entries
    }

    /// The packed exception list (two words pairs per exception).
    pub const fn exception_words(&self) -> &'a [LutEntry] {
        self.exceptions
    }

    /// Range bins a conversion through this table can read: one past the
    /// farthest bilinear tap of any entry or exception (at most the
    /// geometry's bins). A streaming converter keeps only these of each
    /// row: the grid's corners reach 68 m, a 3 768-bin Navtech row 163 m.
    pub fn bins_read(&self) -> usize {
        let far = self
            .entries
            .iter()
            .map(|e| e.range_q5())
            .chain((0..self.exception_count()).filter_map(|k| Some(self.exception(k)?.range_q5)))
            .max()
            .unwrap_or(0);
        // Taps at bins `far >> 5` and one more.
        ((far >> 5) as usize + 2).min(usize::from(self.geometry.range_bins))
    }

    /// Number of exceptions.
    pub const fn exception_count(&self) -> usize {
        self.exceptions.len() / 2
    }

    /// Exception `k`.
    pub(crate) fn exception(&self, k: usize) -> Option<Exception> {
        Exception::decode(self.exceptions.get(2 * k..)?)
    }

    /// The exception for image `i` of `e` in the layout, if it has one.
    fn exception_of(&self, e: LutEntry, i: usize, crossover: bool) -> Option<Exception> {
        if !e.has_exception() {
            return None;
        }
        (0..self.exception_count())
            .filter_map(|k| self.exception(k))
            .find(|x| x.is(e.a(), e.b(), i, crossover))
    }

    /// Whether image `i` of `e` is in the exception list of the layout.
    pub(crate) fn is_exception(&self, e: LutEntry, i: usize, crossover: bool) -> bool {
        self.exception_of(e, i, crossover).is_some()
    }

    /// Where exception `x` samples the polar data.
    pub(crate) fn exception_sample(&self, x: &Exception) -> Option<Sample> {
        self.place(x.a, x.b, usize::from(x.image), x.v_q5, x.range_q5)
    }

    /// The per-image constants.
    pub const fn offsets(&self) -> &ImageOffsets {
        &self.offsets
    }

    /// Entry `t` in image `image`'s ascending-azimuth order.
    pub(crate) fn entry_in_order(&self, image: &Image, t: usize) -> Option<LutEntry> {
        let index = if image.ascending() {
            t
        } else {
            self.entries.len().checked_sub(t + 1)?
        };
        self.entries.get(index).copied()
    }

    /// Where image `i` of entry `e` samples the polar data in the layout
    /// with or without `crossover` (its exception's coordinates if it has one).
    pub(crate) fn sample(&self, e: LutEntry, i: usize, crossover: bool) -> Option<Sample> {
        if let Some(x) = self.exception_of(e, i, crossover) {
            return self.exception_sample(&x);
        }
        let v = image_coord_q5(&self.offsets, e, i, IMAGES.get(i)?)?;
        self.place(e.a(), e.b(), i, v, e.range_q5())
    }

    /// The sample of image `i` of the pixel `(a, b)` at coordinates `v`, `range_q5`.
    fn place(&self, a: u8, b: u8, i: usize, v: i32, range_q5: u32) -> Option<Sample> {
        let image = IMAGES.get(i)?;
        let parity = i32::from(self.grid.width.is_multiple_of(2));
        let (row, col) = image.pixel(
            self.grid.width,
            2 * i32::from(a) + parity,
            2 * i32::from(b) + parity,
        );
        let index = usize::try_from(row).ok()? * usize::from(self.grid.width)
            + usize::try_from(col).ok()?;
        Some(Sample {
            index,
            row: v >> COORD_FRAC_BITS,
            row_frac: (v & COORD_MASK) as u32,
            range_q5,
        })
    }

    /// Which images of `e` are distinct pixels.
    pub(crate) fn distinct(&self, e: LutEntry) -> u8 {
        let parity = i32::from(self.grid.width.is_multiple_of(2));
        distinct_images(2 * i32::from(e.a()) + parity, 2 * i32::from(e.b()) + parity)
    }
}

/// Azimuth sample coordinate (1/32 rows) of image `i` of `e`.
fn image_coord_q5(offsets: &ImageOffsets, e: LutEntry, i: usize, image: &Image) -> Option<i32> {
    let base = *offsets.base_q5.get(i)?;
    let step = if e.fix() & (1 << i) != 0 {
        i32::from(*offsets.fix_step.get(i)?)
    } else {
        0
    };
    Some(base + image.sign * i32::from(e.phi_q5()) + step)
}
