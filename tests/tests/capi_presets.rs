//! The C API's `radarloc_init` opens any network compiled into the core:
//! a PAPER blob is sized by `radarloc_required_sizes`, refused with one
//! byte less, and a scan pushed row by row through it gives the host
//! localizer's pose bit for bit.

use radarloc_capi::*;
use radarloc_core::interpreter::Model;
use radarloc_core::model::PAPER;
use radarloc_core::polar::stream_row_buffer_len;
use radarloc_core::ScanGeometry;
use radarloc_host::localize::Localizer;
use radarloc_host::tools::blob::write_blob;
use radarloc_tests::{fixture_images, fixture_scans, seeded_quant_model};

#[test]
fn radarloc_init_runs_a_paper_blob_as_the_host_does() {
    let blob = write_blob(&seeded_quant_model(PAPER, 3, &fixture_images(&PAPER, 1))).unwrap();
    let expected_arena = Model::paper(&blob).unwrap().arena_bytes();
    let expected_work = stream_row_buffer_len(&ScanGeometry::CTS350X) + 2 * PAPER.input.pixels();
    let (mut arena_bytes, mut work_bytes) = (0usize, 0usize);
    // SAFETY: valid pointers and lengths.
    let s = unsafe {
        radarloc_required_sizes(blob.as_ptr(), blob.len(), &mut arena_bytes, &mut work_bytes)
    };
    assert_eq!(s, radarloc_status::RADARLOC_OK);
    assert_eq!((arena_bytes, work_bytes), (expected_arena, expected_work));
    assert!(arena_bytes > RADARLOC_MICRO_ARENA_BYTES);

    // SAFETY: an all-zero context is "not initialised" (magic 0).
    let mut ctx: Box<radarloc_context> = Box::new(unsafe { std::mem::zeroed() });
    let mut arena = vec![0i8; arena_bytes];
    let mut work = vec![0u8; work_bytes];
    let init = |ctx: &mut radarloc_context, arena: &mut [i8], arena_len, work: &mut [u8]| {
        // SAFETY: the buffers outlive every use of the context below.
        unsafe {
            radarloc_init(
                ctx,
                blob.as_ptr(),
                blob.len(),
                arena.as_mut_ptr(),
                arena_len,
                work.as_mut_ptr(),
                work.len(),
            )
        }
    };
    assert_eq!(
        init(&mut ctx, &mut arena, arena_bytes - 1, &mut work),
        radarloc_status::RADARLOC_ERROR_BUFFER_TOO_SMALL
    );
    // MICRO's entry point refuses a PAPER blob.
    // SAFETY: as above.
    let micro = unsafe {
        radarloc_micro_init(
            &mut *ctx,
            blob.as_ptr(),
            blob.len(),
            arena.as_mut_ptr(),
            arena.len(),
            work.as_mut_ptr(),
            work.len(),
        )
    };
    assert_eq!(micro, radarloc_status::RADARLOC_ERROR_BLOB_MISMATCH);
    assert_eq!(
        init(&mut ctx, &mut arena, arena_bytes, &mut work),
        radarloc_status::RADARLOC_OK
    );

    let scan = &fixture_scans()[0];
    let mut last = radarloc_status::RADARLOC_OK;
    for row in scan.raw().chunks_exact(RADARLOC_ROW_BYTES) {
        // SAFETY: a row of RADARLOC_ROW_BYTES readable bytes.
        last = unsafe { radarloc_push_row(&mut *ctx, row.as_ptr(), row.len()) };
        assert!(last as i32 >= 0, "{last:?}");
    }
    assert_eq!(last, radarloc_status::RADARLOC_POSE_READY);
    let mut pose = std::mem::MaybeUninit::<radarloc_pose>::uninit();
    // SAFETY: a writable pose.
    assert_eq!(
        unsafe { radarloc_get_pose(&mut *ctx, pose.as_mut_ptr()) },
        radarloc_status::RADARLOC_OK
    );
    // SAFETY: written on RADARLOC_OK.
    let pose = unsafe { pose.assume_init() };
    let host = Localizer::open(&blob).unwrap().localize(scan).unwrap().pose;
    assert_eq!(pose.p_norm.map(f32::to_bits), host.p_norm.map(f32::to_bits));
    assert_eq!(pose.log_q.map(f32::to_bits), host.log_q.map(f32::to_bits));
    assert_eq!(pose.rotation.map(f32::to_bits), host.q.map(f32::to_bits));
}
