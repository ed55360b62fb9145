//! The polar→Cartesian lookup table: encoding, builder and borrowed view.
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
//! | w0[0..23] | `range_q5` | range coordinate `u` in 1/32 bins (the SDK's, [`super::sdk`]) |
//! | w0[23] | `exception` | some image of this pixel is in the exception list |
//! | w0[24..32] | `a` | `p div 2` |
//! | w1[0..16] | `phi_q5` | image 0's azimuth coordinate minus `base_q5[0]` (φ = atan2(y, x) ∈ [0, π/4]) |
//! | w1[16..24] | `fix` | bit `i`: image `i` needs its correction step |
//! | w1[24..32] | `b` | `q div 2` |
//!
//! Image `i` has azimuth angle `θᵢ = mᵢ·π/2 + sᵢ·φ`. Its sample coordinate
//! `vᵢ` — exactly what the Oxford SDK computes in float32 and OpenCV's remap
//! rounds to 1/32 ([`super::sdk`]) — equals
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
//! `core`, `libm`, [`crate::error`], [`crate::geometry`] and [`super::sdk`].

use core::cmp::Ordering;
use core::f64::consts::FRAC_PI_2;

use super::sdk::{pixel_xy, SdkAxes};
use crate::error::Error;
use crate::geometry::{CartesianGrid, ScanGeometry};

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

/// `round(32·angle/Δθ)` as an i32 (OpenCV's `cvRound`: half to even).
fn angle_q5(angle: f64, step: f64) -> Result<i32, Error> {
    let v = libm::rint(angle / step * COORD_ONE);
    if v.is_finite() && v.abs() < f64::from(i32::MAX / 4) {
        Ok(v as i32)
    } else {
        Err(Error::LutUnrepresentable)
    }
}

/// Orders entries by φ exactly (slope q/p by cross-multiplication, the
/// centre pixel first), ties by distance. `parity` is 1 for even grids.
fn angle_order(x: &LutEntry, y: &LutEntry, parity: u32) -> Ordering {
    let (px, qx) = (2 * u32::from(x.a()) + parity, 2 * u32::from(x.b()) + parity);
    let (py, qy) = (2 * u32::from(y.a()) + parity, 2 * u32::from(y.b()) + parity);
    match (px == 0, py == 0) {
        (true, true) => Ordering::Equal,
        (true, false) => Ordering::Less,
        (false, true) => Ordering::Greater,
        (false, false) => (qx * py).cmp(&(qy * px)).then(px.cmp(&py)),
    }
}

/// Checks that, for every image, the azimuth row a written pixel samples
/// never decreases along the image's order (what the streaming converter
/// needs; repeats and exceptions are not written from the walk).
fn check_monotone(
    offsets: &ImageOffsets,
    table: &[LutEntry],
    parity: i32,
    exceptions: &[Exception],
    crossover: bool,
) -> Result<(), Error> {
    for (i, image) in IMAGES.iter().enumerate() {
        let mut last = i32::MIN;
        for t in 0..table.len() {
            let index = if image.ascending() {
                t
            } else {
                table.len() - 1 - t
            };
            let e = table.get(index).ok_or(Error::LutUnrepresentable)?;
            let (p, q) = (2 * i32::from(e.a()) + parity, 2 * i32::from(e.b()) + parity);
            let excepted = exceptions.iter().any(|x| x.is(e.a(), e.b(), i, crossover));
            if distinct_images(p, q) & (1 << i) == 0 || excepted {
                continue;
            }
            let row = image_coord_q5(offsets, *e, i, image).ok_or(Error::LutUnrepresentable)?
                >> COORD_FRAC_BITS;
            if row < last {
                return Err(Error::LutUnrepresentable);
            }
            last = row;
        }
    }
    Ok(())
}

/// The SDK's coordinates of one pixel, in 1/32 units: range, azimuth with
/// and without crossover.
type Coords = (f64, f64, f64);

/// The SDK's coordinates of every image of the fundamental pixel `(p, q)`.
fn pixel_coords(
    grid: &CartesianGrid,
    axes: &SdkAxes,
    p: i32,
    q: i32,
) -> Result<[Coords; 8], Error> {
    let mut out = [(0.0, 0.0, 0.0); 8];
    for (slot, image) in out.iter_mut().zip(IMAGES.iter()) {
        let (row, col) = image.pixel(grid.width, p, q);
        let row = u16::try_from(row).map_err(|_| Error::LutUnrepresentable)?;
        let col = u16::try_from(col).map_err(|_| Error::LutUnrepresentable)?;
        let (x, y) = pixel_xy(grid, row, col);
        *slot = (
            axes.range_q5(x, y),
            axes.azimuth_q5(x, y, true),
            axes.azimuth_q5(x, y, false),
        );
    }
    Ok(out)
}

/// How image `i`'s coordinate departs from `base_q5[i] + sᵢ·phi_q5`.
fn departure(offsets: &ImageOffsets, i: usize, v_q5: f64, phi_q5: i32) -> Result<i32, Error> {
    let image = IMAGES.get(i).ok_or(Error::LutUnrepresentable)?;
    let base = offsets
        .base_q5
        .get(i)
        .copied()
        .ok_or(Error::LutUnrepresentable)?;
    Ok(q5_int(v_q5)? - base - image.sign * phi_q5)
}

/// A coordinate already in 1/32 units as an i32.
fn q5_int(v_q5: f64) -> Result<i32, Error> {
    if v_q5.is_finite() && v_q5.abs() < f64::from(i32::MAX / 4) {
        Ok(v_q5 as i32)
    } else {
        Err(Error::LutUnrepresentable)
    }
}

/// Every pixel of the fundamental domain in range: `(a, b, p, q)` and the
/// SDK coordinates of its eight images.
fn for_each_pixel(
    geometry: &ScanGeometry,
    grid: &CartesianGrid,
    mut f: impl FnMut(u8, u8, i32, i32, &[Coords; 8]) -> Result<(), Error>,
) -> Result<(), Error> {
    let width = i32::from(grid.width);
    let parity = i32::from(width % 2 == 0);
    let half = (width + 1) / 2;
    let axes = SdkAxes::of(geometry);
    let range_end_q5 = f64::from(geometry.range_bins) * COORD_ONE;
    for a in 0..half {
        for b in 0..=a {
            let (p, q) = (2 * a + parity, 2 * b + parity);
            let coords = pixel_coords(grid, &axes, p, q)?;
            let distinct = distinct_images(p, q);
            let nearest = coords
                .iter()
                .enumerate()
                .filter(|(i, _)| distinct & (1 << i) != 0)
                .map(|(_, c)| c.0)
                .fold(f64::INFINITY, f64::min);
            if nearest >= range_end_q5 {
                continue; // every tap beyond the data: the pixels stay 0
            }
            f(a as u8, b as u8, p, q, &coords)?;
        }
    }
    Ok(())
}

/// Fills `out` with the entries for `grid`, then the exception list, and
/// returns the per-image constants, the number of entries and the words
/// of exceptions after them.
pub(crate) fn generate(
    geometry: &ScanGeometry,
    grid: &CartesianGrid,
    out: &mut [LutEntry],
) -> Result<(ImageOffsets, usize, usize), Error> {
    geometry.check()?;
    grid.check()?;
    if f64::from(geometry.range_bins) * COORD_ONE > f64::from(RANGE_Q5_MAX) {
        return Err(Error::LutUnrepresentable);
    }
    let parity = i32::from(grid.width.is_multiple_of(2));
    let (theta0, dtheta) = (geometry.first_azimuth_rad(), geometry.azimuth_step_rad());
    let mut offsets = ImageOffsets {
        base_q5: [0; 8],
        fix_step: [1; 8],
    };
    for (base, image) in offsets.base_q5.iter_mut().zip(IMAGES.iter()) {
        *base = angle_q5(f64::from(image.quarter) * FRAC_PI_2 - theta0, dtheta)?;
    }
    let phi_of = |offsets: &ImageOffsets, p: i32, coords: &[Coords; 8]| -> Result<i32, Error> {
        // The centre pixel's only image samples wherever the SDK puts it
        // (θ = π): an exception, with φ = 0 for its place in the order.
        if p == 0 {
            return Ok(0);
        }
        departure(offsets, 0, coords[0].1, 0)
    };

    // Pass 1: each image's majority correction direction.
    let mut votes = [[0u32; 2]; 8];
    for_each_pixel(geometry, grid, |_, _, p, q, coords| {
        let phi = phi_of(&offsets, p, coords)?;
        let distinct = distinct_images(p, q);
        for (i, (vote, c)) in votes.iter_mut().zip(coords).enumerate() {
            if distinct & (1 << i) != 0 && p != 0 {
                match departure(&offsets, i, c.1, phi)? {
                    1 => vote[0] += 1,
                    -1 => vote[1] += 1,
                    _ => {}
                }
            }
        }
        Ok(())
    })?;
    for (step, vote) in offsets.fix_step.iter_mut().zip(votes) {
        *step = if vote[1] > vote[0] { -1 } else { 1 };
    }

    // Pass 2: entries and exceptions.
    let mut exceptions = [Exception::default(); MAX_LUT_EXCEPTIONS];
    let mut n_exc = 0usize;
    let mut len = 0usize;
    for_each_pixel(geometry, grid, |a, b, p, q, coords| {
        let phi = phi_of(&offsets, p, coords)?;
        let phi_q5 = u16::try_from(phi).map_err(|_| Error::LutUnrepresentable)?;
        let range_q5 = coords[0].0;
        let distinct = distinct_images(p, q);
        let mut fix = 0u8;
        let mut excepted = false;
        let mut push = |x: Exception| -> Result<(), Error> {
            *exceptions.get_mut(n_exc).ok_or(Error::LutUnrepresentable)? = x;
            n_exc += 1;
            excepted = true;
            Ok(())
        };
        for (i, &(range_i, v_i, v_plain)) in coords.iter().enumerate() {
            if distinct & (1 << i) == 0 {
                continue; // a repeat of another image: never written
            }
            let delta = departure(&offsets, i, v_i, phi)?;
            let step = i32::from(offsets.fix_step.get(i).copied().unwrap_or(1));
            let regular = range_i == range_q5 && p != 0 && (delta == 0 || delta == step);
            if regular && delta != 0 {
                fix |= 1 << i;
            }
            let x = Exception {
                a,
                b,
                image: i as u8,
                layout: Exception::BOTH,
                v_q5: q5_int(v_i)?,
                range_q5: range_i as u32,
            };
            match (regular, v_plain == v_i) {
                (true, true) => {}
                (true, false) => push(Exception {
                    layout: Exception::PLAIN,
                    v_q5: q5_int(v_plain)?,
                    ..x
                })?,
                (false, true) => push(x)?,
                (false, false) => {
                    push(Exception {
                        layout: Exception::CROSSOVER,
                        ..x
                    })?;
                    push(Exception {
                        layout: Exception::PLAIN,
                        v_q5: q5_int(v_plain)?,
                        ..x
                    })?;
                }
            }
        }
        if let Some(slot) = out.get_mut(len) {
            *slot = LutEntry::encode(a, b, range_q5 as u32, phi_q5, fix, excepted);
        }
        len += 1;
        Ok(())
    })?;
    let capacity = out.len();
    let words = 2 * n_exc;
    let (table, rest) = out.split_at_mut_checked(len).ok_or(Error::LutCapacity {
        needed: len + words,
        capacity,
    })?;
    table.sort_unstable_by(|x, y| angle_order(x, y, parity as u32));
    let exceptions = exceptions.get(..n_exc).unwrap_or(&[]);
    check_monotone(&offsets, table, parity, exceptions, true)?;
    check_monotone(&offsets, table, parity, exceptions, false)?;
    let slots = rest.get_mut(..words).ok_or(Error::LutCapacity {
        needed: len + words,
        capacity,
    })?;
    for (pair, x) in slots.chunks_exact_mut(2).zip(exceptions) {
        pair.copy_from_slice(&x.encode());
    }
    Ok((offsets, len, words))
}
