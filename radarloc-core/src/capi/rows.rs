//! Rows in, poses out: the interrupt-side ingest, the task-side take and
//! run, the one-call push, the pose, the counters and the reset.

use super::*;

/// A raw row as a slice, its length checked first (a slice longer than
/// isize::MAX, e.g. of SIZE_MAX, would be undefined behaviour).
///
/// # Safety
/// `row` is NULL or points to `row_len` readable bytes.
unsafe fn row_slice<'r>(row: *const u8, row_len: usize) -> Result<&'r [u8], radarloc_status> {
    if row.is_null() {
        return Err(RADARLOC_ERROR_NULL);
    }
    if row_len != RADARLOC_ROW_BYTES {
        return Err(RADARLOC_ERROR_ROW_LENGTH);
    }
    // SAFETY: non-NULL and readable for `row_len` bytes (caller).
    Ok(unsafe { core::slice::from_raw_parts(row, row_len) })
}

/// Ingests one raw azimuth row (`RADARLOC_ROW_BYTES` bytes), placed by its
/// encoder angle. Safe to call from an interrupt handler: bounded cost
/// (at most `2·MAX_FILL + 1` = 9 slots converted and one image cleared),
/// no network, no blocking. Returns `RADARLOC_TURN_READY` when the row
/// completed a turn, `RADARLOC_OK` otherwise (also for a row that was
/// dropped as a duplicate, late, or with an angle between slots: see
/// `radarloc_get_ingest_stats`).
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`; `row` points to `row_len` readable
/// bytes. Not re-entrant: one row path per context, and
/// `radarloc_take_turn` / `radarloc_reset` must not preempt it (call them
/// with this interrupt masked).
#[no_mangle]
pub unsafe extern "C" fn radarloc_ingest_row(
    ctx: *mut radarloc_context,
    row: *const u8,
    row_len: usize,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let conv = match unsafe { converter(ctx) } {
        Ok(c) => c,
        Err(e) => return e,
    };
    // SAFETY: forwarded caller contract.
    let raw = match unsafe { row_slice(row, row_len) } {
        Ok(r) => r,
        Err(e) => return e,
    };
    match AzimuthRow::parse(raw, &GEOMETRY).and_then(|row| conv.push(row)) {
        Ok(Progress::Complete) => RADARLOC_TURN_READY,
        Ok(Progress::Pending { .. }) => RADARLOC_OK,
        Err(e) => e.into(),
    }
}

/// Stages the newest complete turn for [`radarloc_run_staged`]: copies its
/// image into the network's input (one image; each turn once). Returns
/// `RADARLOC_OK` when a turn was staged, `RADARLOC_NO_TURN` when none is
/// waiting.
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`. Call it from the task **with the
/// row interrupt masked** (it reads the converter that interrupt writes),
/// and not during `radarloc_run_staged`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_take_turn(ctx: *mut radarloc_context) -> radarloc_status {
    // SAFETY: forwarded caller contract: the row path is masked, so the
    // converter and the task's fields are this call's alone.
    let (conv, task) = match unsafe { converter(ctx).and_then(|c| Ok((c, task_side(ctx)?))) } {
        Ok(both) => both,
        Err(e) => return e,
    };
    match task.net.stage_turn(conv) {
        Ok(Some(report)) => {
            *task.staged = Some(TurnInfo::from(&report));
            RADARLOC_OK
        }
        Ok(None) => RADARLOC_NO_TURN,
        Err(e) => e.into(),
    }
}

/// Runs the network on the turn [`radarloc_take_turn`] staged and copies
/// the pose into `out` (also kept for `radarloc_get_pose`). Interrupts
/// stay enabled: the row path may ingest meanwhile.
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`; `out` is NULL or points to a
/// writable `radarloc_pose`. One task per context.
#[no_mangle]
pub unsafe extern "C" fn radarloc_run_staged(
    ctx: *mut radarloc_context,
    out: *mut radarloc_pose,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let task = match unsafe { task_side(ctx) } {
        Ok(t) => t,
        Err(e) => return e,
    };
    let Some(report) = task.staged.take() else {
        return RADARLOC_ERROR_NOTHING_STAGED;
    };
    match task.net.run_staged() {
        Ok(pose) => {
            let pose = to_c(&pose, &report);
            *task.pose = Some(pose);
            if !out.is_null() {
                // SAFETY: non-NULL and writable (caller).
                unsafe { ptr::write(out, pose) };
            }
            RADARLOC_OK
        }
        Err(e) => e.into(),
    }
}

/// Ingest counts since init (`radarloc_core::polar::IngestCounters`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct radarloc_ingest_stats {
    /// Rows pushed.
    pub rows: u32,
    /// Turns completed and published.
    pub turns_published: u32,
    /// Published turns staged by `radarloc_take_turn` (or `radarloc_push_row`).
    pub turns_taken: u32,
    /// Published turns never taken: replaced by a newer one, or discarded
    /// by `radarloc_reset`.
    pub turns_dropped: u32,
    /// Turns dropped for more than 4 missing rows in a run.
    pub turns_torn: u32,
    /// Missing slots filled.
    pub slots_filled: u32,
    /// Rows dropped as duplicates or late.
    pub rows_dropped: u32,
    /// Rows whose encoder angle matched no slot.
    pub rows_unmatched: u32,
}

impl From<&IngestCounters> for radarloc_ingest_stats {
    fn from(c: &IngestCounters) -> Self {
        Self {
            rows: c.rows,
            turns_published: c.turns_published,
            turns_taken: c.turns_taken,
            turns_dropped: c.turns_dropped,
            turns_torn: c.turns_torn,
            slots_filled: c.slots_filled,
            rows_dropped: c.rows_dropped,
            rows_unmatched: c.rows_unmatched,
        }
    }
}

/// Copies the ingest counts into `out`.
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`; `out` points to a writable
/// `radarloc_ingest_stats`. Call it where `radarloc_take_turn` may be
/// called (row interrupt masked) for counts of one instant.
#[no_mangle]
pub unsafe extern "C" fn radarloc_get_ingest_stats(
    ctx: *mut radarloc_context,
    out: *mut radarloc_ingest_stats,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let conv = match unsafe { converter(ctx) } {
        Ok(c) => c,
        Err(e) => return e,
    };
    if out.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: non-NULL and writable (caller).
    unsafe { ptr::write(out, conv.counters().into()) };
    RADARLOC_OK
}

/// Pushes the next raw azimuth row (`RADARLOC_ROW_BYTES` bytes) and, when
/// it completes a turn, runs the network in this call and returns
/// `RADARLOC_POSE_READY`: ingest, take and run in one context, for callers
/// whose row path may block for a whole inference. Firmware next to a live
/// radar uses `radarloc_ingest_row` + `radarloc_take_turn` +
/// `radarloc_run_staged` instead.
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`; `row` points to `row_len` readable
/// bytes; no other call on `ctx` runs meanwhile.
#[no_mangle]
pub unsafe extern "C" fn radarloc_push_row(
    ctx: *mut radarloc_context,
    row: *const u8,
    row_len: usize,
) -> radarloc_status {
    // SAFETY: forwarded caller contract (one context does everything).
    match unsafe { radarloc_ingest_row(ctx, row, row_len) } {
        RADARLOC_TURN_READY => {}
        other => return other,
    }
    // SAFETY: as above; no other call runs, so nothing is masked.
    match unsafe { radarloc_take_turn(ctx) } {
        RADARLOC_OK => {}
        other => return other,
    }
    // SAFETY: as above.
    match unsafe { radarloc_run_staged(ctx, ptr::null_mut()) } {
        RADARLOC_OK => RADARLOC_POSE_READY,
        other => other,
    }
}

/// Copies the latest pose into `out`.
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`; `out` points to a writable `radarloc_pose`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_get_pose(
    ctx: *mut radarloc_context,
    out: *mut radarloc_pose,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let task = match unsafe { task_side(ctx) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    if out.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    match *task.pose {
        Some(pose) => {
            // SAFETY: non-NULL and writable (caller).
            unsafe { ptr::write(out, pose) };
            RADARLOC_OK
        }
        None => RADARLOC_ERROR_NO_POSE,
    }
}

/// Drops the turn in progress, any unread or staged turn and the last
/// pose; the next row opens a turn at its slot. The counts are kept.
///
/// # Safety
/// `ctx` as for `radarloc_micro_init`; from the task with the row
/// interrupt masked, not during `radarloc_run_staged`.
#[no_mangle]
pub unsafe extern "C" fn radarloc_reset(ctx: *mut radarloc_context) -> radarloc_status {
    // SAFETY: forwarded caller contract (row path masked).
    match unsafe { converter(ctx).and_then(|c| Ok((c, task_side(ctx)?))) } {
        Ok((conv, task)) => {
            conv.reset();
            *task.pose = None;
            *task.staged = None;
            // A staged input is discarded: the next run needs a new take.
            task.net.discard_staged();
            RADARLOC_OK
        }
        Err(e) => e,
    }
}
