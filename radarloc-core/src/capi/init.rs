//! Initialising a context: the MICRO entry points (one arena, or two
//! regions), the blob-sized one for any compiled network, and the checks
//! every buffer passes before anything is written.

use super::*;

/// Initialises `ctx` as a MICRO localizer: validates the blob completely
/// (integrity, then every table against the compiled network) and binds the
/// arena and work buffer.
///
/// On error `ctx` is left as it was (still usable if it was initialised,
/// even on the same arena and work buffer).
///
/// # Safety
/// `ctx` points to a writable `radarloc_context`; `blob` to `blob_len`
/// readable bytes; `arena` and `work` to `arena_len` and `work_len` writable
/// bytes that nothing else uses. All four must stay valid while `ctx` is used.
#[no_mangle]
pub unsafe extern "C" fn radarloc_micro_init(
    ctx: *mut radarloc_context,
    blob: *const u8,
    blob_len: usize,
    arena: *mut i8,
    arena_len: usize,
    work: *mut u8,
    work_len: usize,
) -> radarloc_status {
    if ctx.is_null() || blob.is_null() || arena.is_null() || work.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    if arena_len < RADARLOC_MICRO_ARENA_BYTES || work_len < RADARLOC_MICRO_WORK_BYTES {
        return RADARLOC_ERROR_BUFFER_TOO_SMALL;
    }
    // SAFETY: forwarded caller contract; the lengths were checked above.
    unsafe { bind_micro(ctx, blob, blob_len, ArenaPointers::One(arena), work) }
}

/// Bytes of the first arena region of [`radarloc_micro_init_split`] (on an
/// STM32F405/407: in SRAM).
pub const RADARLOC_MICRO_ARENA_FIRST_BYTES: usize = 73_728;
/// Bytes of the second arena region of [`radarloc_micro_init_split`] (on an
/// STM32F405/407: in the CCM).
pub const RADARLOC_MICRO_ARENA_SECOND_BYTES: usize = 32_768;
const _: () = assert!(RADARLOC_MICRO_ARENA_FIRST_BYTES == crate::model::MICRO_ARENA_FIRST_BYTES);
const _: () = assert!(RADARLOC_MICRO_ARENA_SECOND_BYTES == crate::model::MICRO_ARENA_SECOND_BYTES);

/// [`radarloc_micro_init`] with the arena in two memories
/// (`radarloc_core::model::MICRO_ARENA_SPLIT`): `arena_first` of
/// `RADARLOC_MICRO_ARENA_FIRST_BYTES` and `arena_second` of
/// `RADARLOC_MICRO_ARENA_SECOND_BYTES`, e.g. SRAM and the CCM of an
/// STM32F405/407, leaving 52 KiB of its SRAM to the rest of the firmware.
/// The same bits as one arena.
///
/// # Safety
/// As for [`radarloc_micro_init`], for both arena regions.
#[no_mangle]
pub unsafe extern "C" fn radarloc_micro_init_split(
    ctx: *mut radarloc_context,
    blob: *const u8,
    blob_len: usize,
    arena_first: *mut i8,
    first_len: usize,
    arena_second: *mut i8,
    second_len: usize,
    work: *mut u8,
    work_len: usize,
) -> radarloc_status {
    if ctx.is_null()
        || blob.is_null()
        || arena_first.is_null()
        || arena_second.is_null()
        || work.is_null()
    {
        return RADARLOC_ERROR_NULL;
    }
    if first_len < RADARLOC_MICRO_ARENA_FIRST_BYTES
        || second_len < RADARLOC_MICRO_ARENA_SECOND_BYTES
        || work_len < RADARLOC_MICRO_WORK_BYTES
    {
        return RADARLOC_ERROR_BUFFER_TOO_SMALL;
    }
    let arena = ArenaPointers::Two(arena_first, arena_second);
    // SAFETY: forwarded caller contract; the lengths were checked above.
    unsafe { bind_micro(ctx, blob, blob_len, arena, work) }
}

/// Validates a MICRO blob, then binds it with the caller's buffers (one
/// arena or two: the split plan) to `ctx`; the buffers' lengths are the
/// caller's to have checked.
///
/// # Safety
/// As for [`radarloc_micro_init`]; `arena` and `work` non-NULL and as long
/// as MICRO needs.
unsafe fn bind_micro(
    ctx: *mut radarloc_context,
    blob: *const u8,
    blob_len: usize,
    arena: ArenaPointers,
    work: *mut u8,
) -> radarloc_status {
    // SAFETY: forwarded caller contract.
    let blob = match unsafe { blob_slice(blob, blob_len) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    // Validate before touching the arena and work buffer: a context that
    // already uses them stays valid (and usable) when this call fails.
    let model = Model::micro(blob).and_then(|m| match arena {
        ArenaPointers::One(_) => Ok(m),
        ArenaPointers::Two(..) => m.with_plan(crate::interpreter::MICRO_SPLIT_PLAN),
    });
    let model = match model {
        Ok(model) => model,
        Err(e) => return e.into(),
    };
    let sizes = Sizes {
        arena: RADARLOC_MICRO_ARENA_BYTES,
        work: RADARLOC_MICRO_WORK_BYTES,
        rows: ROWS_BYTES,
    };
    // SAFETY: forwarded caller contract.
    unsafe { bind(ctx, model, &builtin::GRID_64_1_5, arena, work, sizes) }
}

/// The arena and work-buffer bytes [`radarloc_init`] needs for `blob`
/// (validated completely, as `radarloc_init` will): written to
/// `*arena_bytes` and `*work_bytes` on `RADARLOC_OK`, untouched otherwise.
///
/// # Safety
/// `blob` points to `blob_len` readable bytes; `arena_bytes` and
/// `work_bytes` to writable `size_t`s.
#[no_mangle]
pub unsafe extern "C" fn radarloc_required_sizes(
    blob: *const u8,
    blob_len: usize,
    arena_bytes: *mut usize,
    work_bytes: *mut usize,
) -> radarloc_status {
    if blob.is_null() || arena_bytes.is_null() || work_bytes.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: forwarded caller contract.
    let blob = match unsafe { blob_slice(blob, blob_len) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    match open_any(blob) {
        Ok((_, _, sizes)) => {
            // SAFETY: non-NULL and writable (caller).
            unsafe {
                ptr::write(arena_bytes, sizes.arena);
                ptr::write(work_bytes, sizes.work);
            }
            RADARLOC_OK
        }
        Err(e) => e,
    }
}

/// Initialises `ctx` as a localizer of whichever network compiled into the
/// library the blob is for (MICRO or PAPER; `radarloc_required_sizes` says
/// the arena and work bytes it needs). The blob is validated completely
/// before the buffers' sizes are checked; otherwise as
/// [`radarloc_micro_init`].
///
/// # Safety
/// As for [`radarloc_micro_init`].
#[no_mangle]
pub unsafe extern "C" fn radarloc_init(
    ctx: *mut radarloc_context,
    blob: *const u8,
    blob_len: usize,
    arena: *mut i8,
    arena_len: usize,
    work: *mut u8,
    work_len: usize,
) -> radarloc_status {
    if ctx.is_null() || blob.is_null() || arena.is_null() || work.is_null() {
        return RADARLOC_ERROR_NULL;
    }
    // SAFETY: forwarded caller contract.
    let blob = match unsafe { blob_slice(blob, blob_len) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    let (model, lut, sizes) = match open_any(blob) {
        Ok(found) => found,
        Err(e) => return e,
    };
    if arena_len < sizes.arena || work_len < sizes.work {
        return RADARLOC_ERROR_BUFFER_TOO_SMALL;
    }
    // SAFETY: forwarded caller contract; the lengths were checked above.
    unsafe { bind(ctx, model, lut, ArenaPointers::One(arena), work, sizes) }
}

/// What a context's buffers must hold.
#[derive(Clone, Copy)]
struct Sizes {
    arena: usize,
    work: usize,
    /// The work buffer's first part: the streaming converter's two rows.
    rows: usize,
}

/// The compiled preset `blob` is for, validated, with its front-end table
/// and buffer sizes.
fn open_any(
    blob: &'static [u8],
) -> Result<(Model<'static, 'static>, &'static PolarLut<'static>, Sizes), radarloc_status> {
    let (model, preset) = Model::open_with_preset(blob)?;
    // The rows the C API takes are the CTS350-X's, as is every built-in table.
    if model.scan_geometry() != *preset.lut.geometry() {
        return Err(Error::GeometryMismatch.into());
    }
    let sizes = Sizes {
        arena: model.arena_bytes(),
        work: ROWS_BYTES + stream_image_buffer_len(&model.grid()),
        rows: ROWS_BYTES,
    };
    Ok((model, preset.lut, sizes))
}

/// Binds a validated model, its table and the caller's buffers to `ctx`.
///
/// # Safety
/// `ctx` is writable and exclusively the caller's; `arena` and `work` are
/// non-NULL, writable for `sizes.arena` and `sizes.work` bytes, exclusive
/// and alive for as long as the context is used.
unsafe fn bind(
    ctx: *mut radarloc_context,
    model: Model<'static, 'static>,
    lut: &'static PolarLut<'static>,
    arena: ArenaPointers,
    work: *mut u8,
    sizes: Sizes,
) -> radarloc_status {
    // SAFETY: non-NULL and valid for these lengths, exclusive for the
    // context's lifetime (caller). Any earlier context on the same buffers
    // is overwritten below.
    let work = unsafe { core::slice::from_raw_parts_mut(work, sizes.work) };
    let Some((rows, image)) = work.split_at_mut_checked(sizes.rows) else {
        return RADARLOC_ERROR_INTERNAL;
    };
    // SAFETY: as for `work`.
    let net = unsafe {
        match arena {
            ArenaPointers::One(p) => {
                Interpreter::new(model, core::slice::from_raw_parts_mut(p, sizes.arena))
            }
            ArenaPointers::Two(first, second) => {
                let plan = model.plan();
                Interpreter::new_split(
                    model,
                    core::slice::from_raw_parts_mut(first, plan.split),
                    core::slice::from_raw_parts_mut(second, plan.size - plan.split),
                )
            }
        }
    };
    let state = net.and_then(|net| {
        StreamingConverter::new(*lut, true, rows, image).map(|conv| Inner {
            magic: MAGIC,
            net,
            conv,
            pose: None,
            staged: None,
        })
    });
    match state {
        Ok(state) => {
            // SAFETY: `ctx` is writable and aligned for `Inner` (asserted);
            // `Inner` has no destructor, so overwriting an old one leaks nothing.
            unsafe { ptr::write(ctx.cast::<Inner>(), state) };
            RADARLOC_OK
        }
        Err(e) => e.into(),
    }
}

/// The caller's arena: one buffer, or two for a split plan.
#[derive(Clone, Copy)]
enum ArenaPointers {
    One(*mut i8),
    Two(*mut i8, *mut i8),
}
