//! The pose filter's C API (`radarloc_filter_*`): `radarloc_core::filter`
//! behind caller-owned storage, like the context.

use core::mem::{align_of, size_of};
use core::ptr;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::{blob_slice, radarloc_pose, radarloc_status, radarloc_status::*};
use crate::filter::{FilterConfig, FixNoise, Odometry, PoseFilter};
use crate::interpreter::Model;
use crate::pose::Pose;

/// Bytes of a `radarloc_filter`.
pub const RADARLOC_FILTER_BYTES: usize = 256;
/// The same in 8-byte words (the filter's storage type, for its alignment).
pub const RADARLOC_FILTER_WORDS: usize = 32;
const _: () = assert!(RADARLOC_FILTER_WORDS * 8 == RADARLOC_FILTER_BYTES);

const FILTER_MAGIC: u32 = 0x524C_4631; // "RLF1"

/// Storage for one pose filter (declare it statically); its contents are private.
#[repr(C)]
pub struct radarloc_filter {
    opaque: [u64; RADARLOC_FILTER_WORDS],
}

impl core::fmt::Debug for radarloc_filter {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("radarloc_filter").finish_non_exhaustive()
    }
}

#[repr(C)]
struct FilterInner {
    magic: u32,
    filter: PoseFilter,
}

const _: () = assert!(size_of::<FilterInner>() <= RADARLOC_FILTER_BYTES);
const _: () = assert!(align_of::<FilterInner>() <= align_of::<radarloc_filter>());

/// The filter's parameters (see `radarloc_core::filter::FilterConfig`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct radarloc_filter_config {
    /// One-σ fix error along the direction of travel, metres.
    pub fix_along_m: f32,
    /// One-σ fix error across it, metres.
    pub fix_across_m: f32,
    /// One-σ fix yaw error, radians.
    pub fix_yaw_rad: f32,
    /// Mahalanobis gate on the squared distance (χ², 3 dof; 11.345 = 99 %).
    pub gate_chi2: f32,
    /// Consecutive rejections after which the next fix re-initializes.
    pub max_rejections: u16,
    /// Position σ (m) past which the next fix re-initializes.
    pub max_position_sigma_m: f32,
}

/// The filter's output.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct radarloc_filter_state {
    /// Map origin of the fixes (northing, easting, down), metres.
    pub origin: [f32; 3],
    /// Filtered northing, easting (relative to `origin`, metres) and yaw (radians).
    pub pose: [f32; 3],
    /// Covariance of `pose`, row-major 3×3 (m², rad²).
    pub covariance: [f32; 9],
    /// Down (relative to `origin`, metres), roll and pitch (radians) of the
    /// latest accepted fix.
    pub down_roll_pitch: [f32; 3],
    /// 0 initializing (no fix yet), 1 tracking, 2 the last fix was
    /// rejected, 3 the last fix re-initialized the filter.
    pub status: u8,
    /// Rejections in a row.
    pub consecutive_rejections: u16,
    /// Fixes seen.
    pub fixes: u32,
    /// Fixes rejected in total.
    pub rejected: u32,
    /// Re-initializations after the first fix.
    pub reinitializations: u32,
}

/// # Safety
/// `f` is NULL or points to a `radarloc_filter` no other reference uses.
unsafe fn filter_inner<'c>(
    f: *mut radarloc_filter,
) -> Result<&'c mut FilterInner, radarloc_status> {
    if f.is_null() {
        return Err(RADARLOC_ERROR_NULL);
    }
    // SAFETY: readable storage (caller); `magic` is the first field of the
    // `repr(C)` `FilterInner` once initialised.
    if unsafe { ptr::read(f.cast::<u32>()) } != FILTER_MAGIC {
        return Err(RADARLOC_ERROR_NOT_INITIALIZED);
    }
    // SAFETY: initialised by `radarloc_filter_init` (the magic), aligned
    // (asserted above), exclusive (caller).
    Ok(unsafe { &mut *f.cast::<FilterInner>() })
}

/// Fills `*config` with the defaults (99 % gate, 5 rejections, 50 m) and the
/// fix noise calibrated into `blob` (validated completely).
/// `RADARLOC_ERROR_NOT_CALIBRATED` if the blob has none.
///
/// # Safety
/// `blob` points to `blob_len` readable bytes; `config` to a writable
/// `radarloc_filter_config`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_filter_config_from_blob(
    blob: *const u8,
    blob_len: usize,
    config: *mut radarloc_filter_config,
) -> radarloc_status {
    if blob.is_null() || config.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: forwarded caller contract.
    let blob = match unsafe { blob_slice(blob, blob_len) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    let noise = match Model::open(blob) {
        Ok(m) => m.fix_noise(),
        Err(e) => return e.into(),
    };
    let Some(n) = noise else {
        return RADARLOC_ERROR_NOT_CALIBRATED;
    };
    let c = FilterConfig::new(n);
    let out = radarloc_filter_config {
        fix_along_m: n.along_m,
        fix_across_m: n.across_m,
        fix_yaw_rad: n.yaw_rad,
        gate_chi2: c.gate_chi2,
        max_rejections: c.max_rejections,
        max_position_sigma_m: c.max_position_sigma_m,
    };
    // SAFETY: non-NULL and writable (caller).
    unsafe { ptr::write(config, out) };
    RADARLOC_OK
}

/// Initialises `*filter` (waiting for its first fix) from `*config`.
/// On error `*filter` is left as it was.
///
/// # Safety
/// `filter` points to a writable `radarloc_filter`; `config` to a readable
/// `radarloc_filter_config`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_filter_init(
    filter: *mut radarloc_filter,
    config: *const radarloc_filter_config,
) -> radarloc_status {
    if filter.is_null() || config.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: non-NULL and readable (caller); plain old data.
    let c = unsafe { ptr::read(config) };
    let cfg = FilterConfig {
        fix_noise: FixNoise {
            along_m: c.fix_along_m,
            across_m: c.fix_across_m,
            yaw_rad: c.fix_yaw_rad,
        },
        gate_chi2: c.gate_chi2,
        max_rejections: c.max_rejections,
        max_position_sigma_m: c.max_position_sigma_m,
    };
    match PoseFilter::new(cfg) {
        Ok(f) => {
            let inner = FilterInner {
                magic: FILTER_MAGIC,
                filter: f,
            };
            // SAFETY: writable, aligned storage of sufficient size (asserted).
            unsafe { ptr::write(filter.cast::<FilterInner>(), inner) };
            RADARLOC_OK
        }
        Err(e) => e.into(),
    }
}

/// Moves the filter by an odometry increment in the vehicle frame at the
/// previous scan (`dx_m` forward, `dy_m` right, `dyaw_rad` about down) with
/// its covariance `q` (row-major 3×3: forward m², right m², yaw rad²).
/// Before the first fix it does nothing.
///
/// # Safety
/// `filter` as for `radarloc_filter_init`; `q` points to 9 readable floats.
#[no_mangle]
pub unsafe extern "C" fn radarloc_filter_predict(
    filter: *mut radarloc_filter,
    dx_m: f32,
    dy_m: f32,
    dyaw_rad: f32,
    q: *const f32,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let inner = match unsafe { filter_inner(filter) } {
        Ok(i) => i,
        Err(e) => return e,
    };
    if q.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: 9 readable floats (caller).
    let v = unsafe { ptr::read(q.cast::<[f32; 9]>()) };
    let [a, b, c, d, e, f, g, h, i] = v;
    let odo = Odometry {
        dx_m,
        dy_m,
        dyaw_rad,
    };
    match inner
        .filter
        .predict(odo, &[[a, b, c], [d, e, f], [g, h, i]])
    {
        Ok(()) => RADARLOC_OK,
        Err(e) => e.into(),
    }
}

/// Fuses `*pose` (from `radarloc_get_pose`; its `local`, `origin` and
/// `rotation` are used). The outcome is the state's `status`.
///
/// # Safety
/// `filter` as for `radarloc_filter_init`; `pose` points to a readable `radarloc_pose`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_filter_update(
    filter: *mut radarloc_filter,
    pose: *const radarloc_pose,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let inner = match unsafe { filter_inner(filter) } {
        Ok(i) => i,
        Err(e) => return e,
    };
    if pose.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: non-NULL and readable (caller). `bool` is read as a byte
    // first: C may have stored any value in it.
    let p = unsafe { ptr::read_unaligned(pose.cast::<PoseBytes>()) };
    let [w, x, y, z] = p.rotation;
    let [tx, ty, tz] = p.translation;
    let core_pose = Pose {
        translation: Vector3::new(tx, ty, tz),
        rotation: UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
        p_norm: p.p_norm,
        log_q: p.log_q,
        q: p.rotation,
        local: p.local,
        origin: p.origin,
    };
    match inner.filter.update(&core_pose) {
        Ok(_) => RADARLOC_OK,
        Err(e) => e.into(),
    }
}

/// `radarloc_pose` with its `bool` as a byte, so that reading a C value of
/// any bit pattern is defined.
#[repr(C)]
#[derive(Clone, Copy)]
struct PoseBytes {
    translation: [f32; 3],
    rotation: [f32; 4],
    p_norm: [f32; 3],
    log_q: [f32; 3],
    nominal_turn: u8,
    turn_sequence: u32,
    rows_filled: u16,
    rows_dropped: u16,
    rows_unmatched: u16,
    local: [f32; 3],
    origin: [f32; 3],
}

const _: () = assert!(size_of::<PoseBytes>() == size_of::<radarloc_pose>());

/// Copies the filter's state into `*out`.
///
/// # Safety
/// `filter` as for `radarloc_filter_init`; `out` points to a writable
/// `radarloc_filter_state`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_filter_get_state(
    filter: *mut radarloc_filter,
    out: *mut radarloc_filter_state,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let inner = match unsafe { filter_inner(filter) } {
        Ok(i) => i,
        Err(e) => return e,
    };
    if out.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    let s = inner.filter.state();
    let [[a, b, c], [d, e, f], [g, h, i]] = s.covariance;
    let state = radarloc_filter_state {
        origin: s.origin,
        pose: [s.pose.northing, s.pose.easting, s.pose.yaw],
        covariance: [a, b, c, d, e, f, g, h, i],
        down_roll_pitch: [s.down_m, s.roll, s.pitch],
        status: s.status as u8,
        consecutive_rejections: s.consecutive_rejections,
        fixes: s.fixes,
        rejected: s.rejected,
        reinitializations: s.reinitializations,
    };
    // SAFETY: non-NULL and writable (caller).
    unsafe { ptr::write(out, state) };
    RADARLOC_OK
}
