//! The table builder: every pixel of every image computed directly in the
//! SDK's float32 arithmetic, folded onto the fundamental domain, checked
//! monotone and with its exceptions listed. `build.rs` runs this same code
//! to generate the built-in tables.

#![allow(clippy::wildcard_imports)] // the encoding it builds is its parent's
use super::*;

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
