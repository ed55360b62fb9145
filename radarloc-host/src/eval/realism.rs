//! How alike two radar scans are, as one number: the normalized
//! correlation of their Cartesian images (256 px × 0.5 m, the dataset
//! SDK's converter, bit for bit) after the best rigid alignment within
//! ±4 m and ±2°. It measures how much a scene changes between two looks:
//! consecutive scans of one drive (0.25 s apart: the sensor, moving
//! objects), and the same place seen on two different days (everything
//! that changes between traversals). A simulator whose days differ less
//! than a real radar's quarter-second makes retrieval look easy.
//!
//! The correlation is Pearson's over the pixels both images cover once
//! aligned (zero-mean, unit-variance: gain and offset do not count). The
//! search is exhaustive: rotations in 0.5° steps, shifts in whole pixels.

use radarloc_core::polar::{builtin, polar_to_cartesian, PolarLut};

use crate::dataset::oxford::{GlobalPose, OxfordError, RadarScan, Sequence};

/// What can stop a realism measurement.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A scan or a pose could not be read.
    #[error(transparent)]
    Dataset(#[from] OxfordError),
    /// A scan does not fit the front end (another geometry).
    #[error("front end: {0}")]
    FrontEnd(radarloc_core::Error),
}

impl From<radarloc_core::Error> for Error {
    fn from(e: radarloc_core::Error) -> Self {
        Self::FrontEnd(e)
    }
}

/// The grid the figures use (the SDK's 256 px at 0.5 m).
pub fn lut() -> &'static PolarLut<'static> {
    &builtin::GRID_256_0_5
}

/// The search window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Search {
    /// Largest shift along each axis, metres.
    pub shift_m: f64,
    /// Largest rotation, degrees.
    pub rotation_deg: f64,
    /// Rotation step, degrees.
    pub rotation_step_deg: f64,
}

impl Search {
    /// ±4 m, ±2° in 0.5° steps.
    pub const DEFAULT: Self = Self {
        shift_m: 4.0,
        rotation_deg: 2.0,
        rotation_step_deg: 0.5,
    };
}

/// Where scan B was taken, seen from scan A: B's position in A's frame
/// (metres forward and right) and its heading relative to A's (radians,
/// clockwise seen from above, as yaw grows).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relative {
    /// Metres along A's forward axis.
    pub forward_m: f64,
    /// Metres along A's right axis.
    pub right_m: f64,
    /// Radians.
    pub yaw_rad: f64,
}

impl Relative {
    /// B's pose relative to A's (both global: northing, easting, yaw).
    pub fn between(a: &GlobalPose, b: &GlobalPose) -> Self {
        let (dn, de) = (b.northing - a.northing, b.easting - a.easting);
        let (s, c) = a.yaw.sin_cos();
        Self {
            forward_m: c * dn + s * de,
            right_m: -s * dn + c * de,
            yaw_rad: crate::dataset::oxford::wrap_angle(b.yaw - a.yaw),
        }
    }
}

/// A Cartesian image of the realism grid.
pub fn image(scan: &RadarScan) -> Result<Vec<u8>, Error> {
    let lut = lut();
    let mut out = vec![0; lut.grid().pixels()];
    polar_to_cartesian(lut, &scan.polar(), true, &mut out)?;
    Ok(out)
}

/// `b` rotated by `yaw` about the image centre (the radar), bilinear; pixels
/// that fall outside `b` are `None`. Row 0 is forward, columns to the right.
fn rotated(b: &[u8], width: usize, yaw: f64) -> Vec<Option<f32>> {
    let c = (width as f64 - 1.0) / 2.0;
    let (s, co) = yaw.sin_cos();
    let mut out = vec![None; width * width];
    for r in 0..width {
        for q in 0..width {
            // A point of A's frame at (forward, right) = (c − r, q − c),
            // expressed in B's frame (rotated by yaw).
            let (f, rt) = (c - r as f64, q as f64 - c);
            let (fb, rb) = (co * f + s * rt, -s * f + co * rt);
            let (y, x) = (c - fb, rb + c);
            if y < 0.0 || x < 0.0 || y > width as f64 - 1.0 || x > width as f64 - 1.0 {
                continue;
            }
            let (y0, x0) = (y.floor() as usize, x.floor() as usize);
            let (y1, x1) = ((y0 + 1).min(width - 1), (x0 + 1).min(width - 1));
            let (fy, fx) = ((y - y0 as f64) as f32, (x - x0 as f64) as f32);
            let at = |yy: usize, xx: usize| f32::from(b[yy * width + xx]);
            let top = at(y0, x0) * (1.0 - fx) + at(y0, x1) * fx;
            let bottom = at(y1, x0) * (1.0 - fx) + at(y1, x1) * fx;
            out[r * width + q] = Some(top * (1.0 - fy) + bottom * fy);
        }
    }
    out
}

/// Pearson correlation of `a` and `b` shifted by (`dr`, `dq`) pixels, over
/// the pixels both cover.
fn correlation(a: &[u8], b: &[Option<f32>], width: usize, dr: isize, dq: isize) -> f64 {
    let (mut n, mut sa, mut sb, mut sab, mut saa, mut sbb) = (0f64, 0f64, 0f64, 0f64, 0f64, 0f64);
    let w = width as isize;
    for r in 0..w {
        let rb = r + dr;
        if rb < 0 || rb >= w {
            continue;
        }
        for q in 0..w {
            let qb = q + dq;
            if qb < 0 || qb >= w {
                continue;
            }
            let Some(vb) = b[(rb * w + qb) as usize] else {
                continue;
            };
            let (va, vb) = (f64::from(a[(r * w + q) as usize]), f64::from(vb));
            n += 1.0;
            sa += va;
            sb += vb;
            sab += va * vb;
            saa += va * va;
            sbb += vb * vb;
        }
    }
    let cov = sab - sa * sb / n;
    let var = (saa - sa * sa / n) * (sbb - sb * sb / n);
    if n < 2.0 || var <= 0.0 {
        0.0
    } else {
        cov / var.sqrt()
    }
}

/// The best correlation of image `b` against image `a` (both of the
/// realism grid) over `search` around the relative pose `prior` of B.
pub fn aligned_correlation(a: &[u8], b: &[u8], prior: Relative, search: Search) -> f64 {
    let grid = lut().grid();
    let width = usize::from(grid.width);
    let res = grid.resolution_m;
    let reach = (search.shift_m / res).round() as isize;
    let steps = (search.rotation_deg / search.rotation_step_deg).round() as i32;
    let mut best = f64::MIN;
    for k in -steps..=steps {
        let yaw = prior.yaw_rad + f64::from(k) * search.rotation_step_deg.to_radians();
        let rb = rotated(b, width, yaw);
        // B's origin sits `prior` away from A's: a point of A at pixel p is
        // at p − prior in B's frame (rows grow backwards).
        let (pr, pq) = (
            (prior.forward_m / res).round() as isize,
            (-prior.right_m / res).round() as isize,
        );
        for dr in -reach..=reach {
            for dq in -reach..=reach {
                best = best.max(correlation(a, &rb, width, pr + dr, pq + dq));
            }
        }
    }
    best
}

/// Mean, minimum and maximum of some correlations, and how many.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Pairs measured.
    pub pairs: usize,
    /// Mean correlation.
    pub mean: f64,
    /// Lowest.
    pub min: f64,
    /// Highest.
    pub max: f64,
}

impl Summary {
    /// Of `values` (`None` if empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        Some(Self {
            pairs: values.len(),
            mean: values.iter().sum::<f64>() / values.len() as f64,
            min: values.iter().copied().fold(f64::MAX, f64::min),
            max: values.iter().copied().fold(f64::MIN, f64::max),
        })
    }
}

/// The aligned correlation of a scan with the next, for `pairs` pairs of
/// `seq` starting every `spacing` scans from the first (1: the first
/// `pairs + 1` scans; more: pairs spread along a long traversal). A real
/// sequence has no poses to use: the search alone aligns them, as
/// consecutive scans are 2 m apart at most.
pub fn consecutive(seq: &Sequence, pairs: usize, spacing: usize) -> Result<Vec<f64>, Error> {
    let spacing = spacing.max(1);
    let mut out = Vec::new();
    let mut next: Option<(usize, Vec<u8>)> = None;
    for k in 0..pairs {
        let i = k * spacing;
        if i + 1 >= seq.len() {
            break;
        }
        // With spacing 1 each image is the next pair's first: read it once.
        let a = match next.take() {
            Some((j, img)) if j == i => img,
            _ => image(&seq.read_scan(i)?)?,
        };
        let b = image(&seq.read_scan(i + 1)?)?;
        // On a bend the heading turns by more than the search's ±2° in a
        // quarter-second: the radar odometry's rotation centres the
        // search (both signs tried: conventions differ between datasets).
        let yaw = turn_between(seq, i).unwrap_or(0.0);
        let mut best = aligned_correlation(&a, &b, Relative::default(), Search::DEFAULT);
        if yaw.abs() > Search::DEFAULT.rotation_deg.to_radians() / 2.0 {
            for y in [yaw, -yaw] {
                let prior = Relative {
                    yaw_rad: y,
                    ..Relative::default()
                };
                best = best.max(aligned_correlation(&a, &b, prior, Search::DEFAULT));
            }
        }
        out.push(best);
        next = Some((i + 1, b));
    }
    Ok(out)
}

/// The radar odometry's rotation between scans `i` and `i + 1` of `seq`,
/// radians, if it has that record.
fn turn_between(seq: &Sequence, i: usize) -> Option<f64> {
    let stamps: Vec<i64> = seq.scan_timestamps().skip(i).take(2).collect();
    let (&a, &b) = (stamps.first()?, stamps.get(1)?);
    seq.odometry()?
        .iter()
        .find(|r| {
            (r.source_radar_timestamp == b && r.destination_radar_timestamp == a)
                || (r.source_radar_timestamp == a && r.destination_radar_timestamp == b)
        })
        .map(|r| r.yaw)
}

/// Same-place pairs between two traversals: for every `stride`-th scan of
/// `a`, the scan of `b` nearest to it if within `within_m` and
/// `within_deg`; their aligned correlation around the pose difference, at
/// most `pairs` of them. Needs both traversals' INS poses.
pub fn same_place(
    a: &Sequence,
    b: &Sequence,
    stride: usize,
    within_m: f64,
    within_deg: f64,
    pairs: usize,
) -> Result<Vec<f64>, Error> {
    let poses = |s: &Sequence| -> Result<Vec<GlobalPose>, Error> {
        s.scan_timestamps()
            .map(|t| s.pose_at(t).map_err(Error::from))
            .collect()
    };
    let (pa, pb) = (poses(a)?, poses(b)?);
    let mut out = Vec::new();
    for (i, p) in pa.iter().enumerate().step_by(stride.max(1)) {
        if out.len() >= pairs {
            break;
        }
        let nearest = pb
            .iter()
            .enumerate()
            .map(|(j, q)| (j, (q.northing - p.northing).hypot(q.easting - p.easting), q))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let Some((j, d, q)) = nearest else { continue };
        let rel = Relative::between(p, q);
        if d > within_m || rel.yaw_rad.abs().to_degrees() > within_deg {
            continue;
        }
        let (ia, ib) = (image(&a.read_scan(i)?)?, image(&b.read_scan(j)?)?);
        out.push(aligned_correlation(&ia, &ib, rel, Search::DEFAULT));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scene of bright blobs, the same scene seen from a pose moved by
    /// `rel`, and a different scene.
    fn scene(seed: u64, rel: Relative) -> Vec<u8> {
        let width = 256usize;
        let c = (width as f64 - 1.0) / 2.0;
        let mut s = seed | 1;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let blobs: Vec<(f64, f64)> = (0..60)
            .map(|_| ((next() - 0.5) * 120.0, (next() - 0.5) * 120.0))
            .collect();
        let (sn, cs) = rel.yaw_rad.sin_cos();
        let mut img = vec![0u8; width * width];
        for r in 0..width {
            for q in 0..width {
                // This pixel, in the frame the blobs are given in.
                let (f, rt) = ((c - r as f64) * 0.5, (q as f64 - c) * 0.5);
                let (fw, rw) = (
                    cs * f - sn * rt + rel.forward_m,
                    sn * f + cs * rt + rel.right_m,
                );
                let v: f64 = blobs
                    .iter()
                    .map(|&(bf, br)| 200.0 * (-((fw - bf).powi(2) + (rw - br).powi(2)) / 2.0).exp())
                    .sum();
                img[r * width + q] = v.min(255.0) as u8;
            }
        }
        img
    }

    #[test]
    fn a_moved_view_of_one_scene_aligns_and_another_scene_does_not() {
        let a = scene(1, Relative::default());
        let moved = Relative {
            forward_m: 2.0,
            right_m: -1.0,
            yaw_rad: 1.0f64.to_radians(),
        };
        let b = scene(1, moved);
        let unaligned = correlation(&a, &rotated(&b, 256, 0.0), 256, 0, 0);
        let found = aligned_correlation(&a, &b, Relative::default(), Search::DEFAULT);
        assert!(found > 0.95, "aligned {found}");
        assert!(unaligned < 0.5, "unaligned {unaligned}");
        // Told where B was, a narrow search finds it as well.
        let narrow = Search {
            shift_m: 0.5,
            rotation_deg: 0.5,
            rotation_step_deg: 0.5,
        };
        assert!(aligned_correlation(&a, &b, moved, narrow) > 0.95);
        let other = scene(2, Relative::default());
        assert!(aligned_correlation(&a, &other, Relative::default(), Search::DEFAULT) < 0.5);
    }

    #[test]
    fn the_relative_pose_is_in_the_first_scan_frame() {
        let a = GlobalPose {
            timestamp: 0,
            northing: 100.0,
            easting: 200.0,
            down: 0.0,
            roll: 0.0,
            pitch: 0.0,
            yaw: std::f64::consts::FRAC_PI_2, // facing east
        };
        let b = GlobalPose {
            easting: 203.0,
            northing: 99.0,
            yaw: std::f64::consts::FRAC_PI_2 + 0.1,
            ..a
        };
        let r = Relative::between(&a, &b);
        assert!(
            (r.forward_m - 3.0).abs() < 1e-9 && (r.right_m - 1.0).abs() < 1e-9,
            "{r:?}"
        );
        assert!((r.yaw_rad - 0.1).abs() < 1e-12);
    }
}
