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
//! | w0[0..24] | `range_q5` | range index `u` in 1/32 bins, `round(32·max(0, (ρ − b/2)/b))` |
//! | w0[24..32] | `a` | `p div 2` |
//! | w1[0..16] | `phi_q5` | `round(32·φ/Δθ)`, φ = atan2(y, x) ∈ [0, π/4] |
//! | w1[16..24] | `fix` | bit `i`: image `i` needs its correction step |
//! | w1[24..32] | `b` | `q div 2` |
//!
//! Image `i` has azimuth angle `θᵢ = mᵢ·π/2 + sᵢ·φ`. Its exact sample
//! coordinate `vᵢ = round(32·(θᵢ − θ₀)/Δθ)` (what the Oxford SDK's OpenCV remap
//! uses) equals `base_q5[i] + sᵢ·phi_q5 + fix_step[i]·bitᵢ(fix)`: rounding a sum
//! of two reals is off from the sum of the roundings by at most one, in a
//! direction fixed by the constant's fraction. The builder checks this
//! identity for every pixel against a direct computation, so the eight-fold
//! table reproduces the full-grid table bit for bit — it is not an
//! approximation of it.
//!
//! Entries are sorted by φ (exactly: by cross-multiplied slopes), so for
//! every image the azimuth row an entry needs is monotone along the table.
//! The streaming converter relies on that (checked by the builder) to emit
//! each pixel as soon as its two azimuth rows have arrived.
//!
//! Pixels whose range index lies at or beyond the last bin read only zeros
//! and are left out of the table.
//!
//! This file is also compiled into `build.rs`, so it depends on nothing but
//! `core`, `libm`, [`crate::error`] and [`crate::geometry`].

use core::cmp::Ordering;
use core::f64::consts::{FRAC_PI_2, TAU};

use crate::error::Error;
use crate::geometry::{CartesianGrid, ScanGeometry};

/// Fractional bits of sample coordinates: OpenCV's `INTER_BITS`, 1/32 pixel.
pub const COORD_FRAC_BITS: u32 = 5;
const COORD_ONE: f64 = (1u32 << COORD_FRAC_BITS) as f64;
const COORD_MASK: i32 = (1 << COORD_FRAC_BITS) - 1;
const RANGE_Q5_MAX: u32 = (1 << 24) - 1;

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

    const fn encode(a: u8, b: u8, range_q5: u32, phi_q5: u16, fix: u8) -> Self {
        Self([
            (range_q5 & RANGE_Q5_MAX) | (a as u32) << 24,
            phi_q5 as u32 | (fix as u32) << 16 | (b as u32) << 24,
        ])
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
}

impl<'a> PolarLut<'a> {
    /// Entries a table for `grid` can need (the size of the fundamental
    /// domain); pixels beyond the last range bin are left out, so the built
    /// table may be shorter.
    pub const fn capacity_for(grid: &CartesianGrid) -> usize {
        let half = (grid.width as usize).div_ceil(2);
        half * (half + 1) / 2
    }

    /// Builds the table for `geometry` and `grid` into `storage` (at least
    /// [`Self::capacity_for`] entries, or as many as the grid needs).
    ///
    /// ```
    /// use radarloc_core::{polar::{LutEntry, PolarLut}, CartesianGrid, ScanGeometry};
    /// let grid = CartesianGrid::new(64, 1.0);
    /// let mut storage = [LutEntry::ZERO; PolarLut::capacity_for(&CartesianGrid::new(64, 1.0))];
    /// let lut = PolarLut::build(ScanGeometry::CTS350X, grid, &mut storage)?;
    /// assert_eq!(lut.bytes(), lut.len() * 8);
    /// # Ok::<(), radarloc_core::Error>(())
    /// ```
    pub fn build(
        geometry: ScanGeometry,
        grid: CartesianGrid,
        storage: &'a mut [LutEntry],
    ) -> Result<Self, Error> {
        let (offsets, len) = generate(&geometry, &grid, storage)?;
        let capacity = storage.len();
        let entries = storage.get(..len).ok_or(Error::LutCapacity {
            needed: len,
            capacity,
        })?;
        Ok(Self {
            geometry,
            grid,
            offsets,
            entries,
        })
    }

    /// Assembles a table generated by `build.rs` (trusted input).
    pub(crate) const fn from_generated(
        geometry: ScanGeometry,
        grid: CartesianGrid,
        offsets: ImageOffsets,
        entries: &'a [LutEntry],
    ) -> Self {
        Self {
            geometry,
            grid,
            offsets,
            entries,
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

    /// Bytes of the entries (what the table costs in flash).
    pub const fn bytes(&self) -> usize {
        core::mem::size_of_val(self.entries)
    }

    /// The packed entries.
    pub const fn entries(&self) -> &'a [LutEntry] {
        self.entries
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

    /// Where image `i` of entry `e` samples the polar data.
    pub(crate) fn sample(&self, e: LutEntry, i: usize) -> Option<Sample> {
        let image = IMAGES.get(i)?;
        let v = image_coord_q5(&self.offsets, e, i, image)?;
        let parity = i32::from(self.grid.width.is_multiple_of(2));
        let w1 = i32::from(self.grid.width) - 1;
        let (xh, yh) =
            image.half_coords(2 * i32::from(e.a()) + parity, 2 * i32::from(e.b()) + parity);
        // Row 0 is +x, column grows with +y; (W−1) ∓ h is even by construction.
        let row = (w1 - xh) / 2;
        let col = (w1 + yh) / 2;
        let index = usize::try_from(row).ok()? * usize::from(self.grid.width)
            + usize::try_from(col).ok()?;
        Some(Sample {
            index,
            row: v >> COORD_FRAC_BITS,
            row_frac: (v & COORD_MASK) as u32,
            range_q5: e.range_q5(),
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

/// Metres of a half-unit pixel coordinate, as the SDK computes `(k − (W−1)/2)·r`.
fn half_to_m(h: i32, resolution: f64) -> f64 {
    (h as f64 * 0.5) * resolution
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

/// Checks that, for every image, the azimuth row an entry samples never
/// decreases along the image's order (what the streaming converter needs).
fn check_monotone(offsets: &ImageOffsets, table: &[LutEntry]) -> Result<(), Error> {
    for (i, image) in IMAGES.iter().enumerate() {
        let mut last = i32::MIN;
        for t in 0..table.len() {
            let index = if image.ascending() {
                t
            } else {
                table.len() - 1 - t
            };
            let e = table.get(index).ok_or(Error::LutUnrepresentable)?;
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

/// Fills `out` with the entries for `grid` and returns the per-image
/// constants and the number of entries.
pub(crate) fn generate(
    geometry: &ScanGeometry,
    grid: &CartesianGrid,
    out: &mut [LutEntry],
) -> Result<(ImageOffsets, usize), Error> {
    geometry.check()?;
    grid.check()?;
    let width = i32::from(grid.width);
    let parity = i32::from(width % 2 == 0);
    let half = (width + 1) / 2;
    let (r, bin) = (grid.resolution_m, geometry.range_resolution_m);
    let (theta0, dtheta) = (geometry.first_azimuth_rad(), geometry.azimuth_step_rad());
    let range_end_q5 = f64::from(geometry.range_bins) * COORD_ONE;

    let mut offsets = ImageOffsets {
        base_q5: [0; 8],
        fix_step: [0; 8],
    };
    for (base, image) in offsets.base_q5.iter_mut().zip(IMAGES.iter()) {
        *base = angle_q5(f64::from(image.quarter) * FRAC_PI_2 - theta0, dtheta)?;
    }

    let mut len = 0usize;
    for a in 0..half {
        for b in 0..=a {
            let (p, q) = (2 * a + parity, 2 * b + parity);
            let (xm, ym) = (half_to_m(p, r), half_to_m(q, r));
            let rho = libm::sqrt(xm * xm + ym * ym);
            let range_q5 = libm::rint(((rho - bin / 2.0) / bin).max(0.0) * COORD_ONE);
            if range_q5 >= range_end_q5 {
                continue; // both range taps beyond the data: the pixel stays 0
            }
            let phi = libm::atan2(ym, xm);
            let phi_q5 = libm::rint(phi / dtheta * COORD_ONE);
            if !(0.0..=f64::from(u16::MAX)).contains(&phi_q5) {
                return Err(Error::LutUnrepresentable);
            }
            let distinct = distinct_images(p, q);
            let mut fix = 0u8;
            for (i, image) in IMAGES.iter().enumerate() {
                let theta = if distinct & (1 << i) != 0 {
                    // A real pixel: its angle exactly as the SDK computes it.
                    let (xh, yh) = image.half_coords(p, q);
                    let t = libm::atan2(half_to_m(yh, r), half_to_m(xh, r));
                    if t < 0.0 {
                        t + TAU
                    } else {
                        t
                    }
                } else {
                    // A repeat of another image: only its place in the order matters.
                    f64::from(image.quarter) * FRAC_PI_2 + f64::from(image.sign) * phi
                };
                let exact = angle_q5(theta - theta0, dtheta)?;
                let base = offsets.base_q5.get(i).copied().unwrap_or_default();
                let delta = exact - base - image.sign * phi_q5 as i32;
                match (delta, offsets.fix_step.get_mut(i)) {
                    (0, _) => {}
                    (-1 | 1, Some(step)) => {
                        if *step == 0 {
                            *step = delta as i8;
                        } else if i32::from(*step) != delta {
                            return Err(Error::LutUnrepresentable);
                        }
                        fix |= 1 << i;
                    }
                    _ => return Err(Error::LutUnrepresentable),
                }
            }
            if let Some(slot) = out.get_mut(len) {
                *slot = LutEntry::encode(a as u8, b as u8, range_q5 as u32, phi_q5 as u16, fix);
            }
            len += 1;
        }
    }
    let capacity = out.len();
    let table = out.get_mut(..len).ok_or(Error::LutCapacity {
        needed: len,
        capacity,
    })?;
    table.sort_unstable_by(|x, y| angle_order(x, y, parity as u32));
    for step in offsets.fix_step.iter_mut() {
        if *step == 0 {
            *step = 1; // never used; any non-zero value keeps the identity
        }
    }
    check_monotone(&offsets, table)?;
    Ok((offsets, len))
}
