//! The 3×3 arithmetic the filter needs, written out so that every target
//! computes the same bits: f32, no fused multiply-add, `libm` for the
//! transcendental functions, fixed evaluation order.

use core::f32::consts::{PI, TAU};

/// A 3×3 matrix, row-major.
pub type Mat3 = [[f32; 3]; 3];
/// A 3-vector.
pub type Vec3 = [f32; 3];

/// Smallest variance the filter keeps on a diagonal (m², rad²).
pub const MIN_VARIANCE: f32 = 1e-6;
/// Largest variance the filter keeps on a diagonal (σ = 100 km or rad).
pub const MAX_VARIANCE: f32 = 1e10;

/// `a` wrapped into [−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    if !a.is_finite() {
        return 0.0;
    }
    let k = libm::floorf((a + PI) / TAU);
    (a - k * TAU).clamp(-PI, PI)
}

fn dot([a, b, c]: Vec3, [x, y, z]: Vec3) -> f32 {
    a * x + b * y + c * z
}

pub fn transpose(&[[a, b, c], [d, e, f], [g, h, i]]: &Mat3) -> Mat3 {
    [[a, d, g], [b, e, h], [c, f, i]]
}

pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let bt = transpose(b);
    a.map(|row| bt.map(|col| dot(row, col)))
}

pub fn add(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = *a;
    for (row, brow) in m.iter_mut().zip(b) {
        for (v, w) in row.iter_mut().zip(brow) {
            *v += *w;
        }
    }
    m
}

/// I − A.
pub fn identity_minus(a: &Mat3) -> Mat3 {
    let mut m = diagonal([1.0; 3]);
    for (row, arow) in m.iter_mut().zip(a) {
        for (v, w) in row.iter_mut().zip(arow) {
            *v -= *w;
        }
    }
    m
}

pub fn mul_vec(a: &Mat3, x: &Vec3) -> Vec3 {
    a.map(|row| dot(row, *x))
}

/// A · B · Aᵀ.
pub fn congruence(a: &Mat3, b: &Mat3) -> Mat3 {
    mul(&mul(a, b), &transpose(a))
}

/// The rotation by `yaw` of the first two axes (vehicle → world), the third
/// axis unchanged.
pub fn yaw_rotation(yaw: f32) -> Mat3 {
    let (s, c) = (libm::sinf(yaw), libm::cosf(yaw));
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

pub fn diagonal([a, b, c]: Vec3) -> Mat3 {
    [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]]
}

pub fn diag(&[[a, _, _], [_, b, _], [_, _, c]]: &Mat3) -> Vec3 {
    [a, b, c]
}

pub fn is_finite(a: &Mat3) -> bool {
    a.iter().flatten().all(|v| v.is_finite())
}

fn positive_sqrt(v: f32) -> Option<f32> {
    (v > 0.0 && v.is_finite()).then(|| libm::sqrtf(v))
}

/// The lower Cholesky factor of a symmetric `a`, if it is positive definite.
pub fn cholesky(&[[a00, _, _], [a10, a11, _], [a20, a21, a22]]: &Mat3) -> Option<Mat3> {
    let l00 = positive_sqrt(a00)?;
    let l10 = a10 / l00;
    let l20 = a20 / l00;
    let l11 = positive_sqrt(a11 - l10 * l10)?;
    let l21 = (a21 - l20 * l10) / l11;
    let l22 = positive_sqrt(a22 - l20 * l20 - l21 * l21)?;
    let l = [[l00, 0.0, 0.0], [l10, l11, 0.0], [l20, l21, l22]];
    is_finite(&l).then_some(l)
}

/// Whether a symmetric `a` with a positive diagonal is positive definite
/// with margin: the Cholesky pivots of its correlation matrix
/// D^-½·A·D^-½ are at least `PIVOT_MARGIN`. The correlation matrix has a
/// unit diagonal whatever the variances' range (1e-6 to 1e10 here), so its
/// f32 pivots are accurate; on A itself, cancellation in a 10¹⁰:1 matrix
/// let the fuzzer through with a pivot wrong by 3 % of its diagonal.
fn well_conditioned(&[[a00, _, _], [a10, a11, _], [a20, a21, a22]]: &Mat3) -> bool {
    let (s0, s1, s2) = (libm::sqrtf(a00), libm::sqrtf(a11), libm::sqrtf(a22));
    let (r10, r20, r21) = (a10 / (s0 * s1), a20 / (s0 * s2), a21 / (s1 * s2));
    let p1 = 1.0 - r10 * r10;
    if p1 < PIVOT_MARGIN || p1.is_nan() {
        return false;
    }
    let l21 = (r21 - r20 * r10) / libm::sqrtf(p1);
    let p2 = 1.0 - r20 * r20 - l21 * l21;
    p2 >= PIVOT_MARGIN
}

/// See [`well_conditioned`]: the smallest eigenvalue of the correlation
/// matrix is then above about a third of it.
const PIVOT_MARGIN: f32 = 1e-3;

/// Solves L·Lᵀ·x = b for the Cholesky factor `l`.
pub fn cholesky_solve(
    &[[l00, _, _], [l10, l11, _], [l20, l21, l22]]: &Mat3,
    &[b0, b1, b2]: &Vec3,
) -> Vec3 {
    let y0 = b0 / l00;
    let y1 = (b1 - l10 * y0) / l11;
    let y2 = (b2 - l20 * y0 - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    [x0, x1, x2]
}

/// A covariance the filter can use: symmetric, diagonal in
/// [[`MIN_VARIANCE`], [`MAX_VARIANCE`]], positive definite. Off-diagonal
/// terms are kept (clamped to the Cauchy–Schwarz bound) when the result is
/// positive definite, else dropped. `None` for a non-finite entry or a
/// negative variance.
pub fn sanitize(a: &Mat3) -> Option<Mat3> {
    let [d0, d1, d2] = diag(a);
    if !is_finite(a) || d0 < 0.0 || d1 < 0.0 || d2 < 0.0 {
        return None;
    }
    let d = [d0, d1, d2].map(|v| v.clamp(MIN_VARIANCE, MAX_VARIANCE));
    let sd = d.map(libm::sqrtf);
    let [[_, a01, a02], [a10, _, a12], [a20, a21, _]] = *a;
    // Half of each in two steps: no overflow for entries near f32::MAX.
    // max/min, not clamp: clamp asserts its bounds are ordered, a panic path.
    let off = |x: f32, y: f32, s: f32| (x * 0.5 + y * 0.5).max(-s).min(s);
    let [s0, s1, s2] = sd;
    let m01 = off(a01, a10, s0 * s1);
    let m02 = off(a02, a20, s0 * s2);
    let m12 = off(a12, a21, s1 * s2);
    let m = [[d[0], m01, m02], [m01, d[1], m12], [m02, m12, d[2]]];
    Some(if well_conditioned(&m) { m } else { diagonal(d) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_range_and_keeps_small_angles() {
        for &(a, w) in &[
            (0.0f32, 0.0f32),
            (PI + 0.1, -PI + 0.1),
            (-PI - 0.1, PI - 0.1),
            (7.0 * TAU + 0.5, 0.5),
        ] {
            assert!((wrap_angle(a) - w).abs() < 1e-4, "{a} → {}", wrap_angle(a));
        }
        for a in [f32::NAN, f32::INFINITY, f32::MAX, -f32::MAX, 1e30] {
            let w = wrap_angle(a);
            assert!((-PI..=PI).contains(&w), "{a} → {w}");
        }
    }

    #[test]
    fn cholesky_solves_and_rejects_indefinite() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let l = cholesky(&a).unwrap();
        let x = cholesky_solve(&l, &[1.0, 2.0, 3.0]);
        let b = mul_vec(&a, &x);
        for (bi, want) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((bi - want).abs() < 1e-5);
        }
        assert!(cholesky(&[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_none());
    }

    #[test]
    fn sanitize_gives_a_positive_definite_matrix_or_refuses() {
        let bad = [[1.0, 0.99, -0.99], [0.99, 1.0, 0.99], [-0.99, 0.99, 1.0]];
        assert!(cholesky(&sanitize(&bad).unwrap()).is_some());
        let huge = [
            [f32::MAX, f32::MAX, 0.0],
            [f32::MAX, f32::MAX, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let s = sanitize(&huge).unwrap();
        assert!(
            is_finite(&s)
                && cholesky(&s).is_some()
                && s[0][0] == MAX_VARIANCE
                && s[2][2] == MIN_VARIANCE
        );
        assert!(sanitize(&[[f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_none());
        assert!(sanitize(&diagonal([-1.0, 1.0, 1.0])).is_none());
    }
}
