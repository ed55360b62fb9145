//! Core front end vs the SDK-arithmetic reference (`radarloc_host::reference::cartesian`,
//! the SDK's float32 computation per pixel), and streaming vs whole-scan, on
//! the fixture scans (README "Conformance with the SDK").

use radarloc_core::polar::{stream_row_buffer_len, Progress, StreamingConverter};
use radarloc_core::CartesianGrid;
use radarloc_host::frontend::{convert, lut_for, Agreement};
use radarloc_host::reference::cartesian::{polar_to_cartesian_u8, Sampling};
use radarloc_tests::fixture_scans;

/// Odd and even widths, small and large resolutions, the built-in grids.
const GRIDS: &[(u16, f64)] = &[
    (512, 0.25),
    (256, 0.5),
    (224, 0.5),
    (128, 1.0),
    (255, 0.5),
    (101, 2.0),
    (333, 0.173),
    (64, 0.05),
    (3, 7.0),
    (2, 0.3),
    (1, 1.0),
];

#[test]
fn core_equals_the_sdk_arithmetic_reference() {
    let scans = fixture_scans();
    for &(w, r) in GRIDS {
        let grid = CartesianGrid::new(w, r);
        let lut = lut_for(*scans[0].geometry(), grid).unwrap();
        for crossover in [false, true] {
            let mut total: Option<Agreement> = None;
            for scan in &scans {
                let core = convert(&lut, scan, crossover).unwrap();
                let reference = polar_to_cartesian_u8(scan, &grid, crossover, Sampling::OpenCv);
                let a = Agreement::of(&core.image, &reference);
                total = Some(total.map_or(a, |t| t.merge(a)));
            }
            let t = total.unwrap();
            println!(
                "W={w:<3} r={r:<5} crossover={crossover:<5}: {:.4}% identical, max |diff| {}",
                100.0 * t.identical_share(),
                t.max_abs_diff
            );
            // Bit for bit: the table is the SDK's coordinates exactly and the
            // kernel its float arithmetic exactly.
            assert_eq!(
                t.identical,
                t.pixels,
                "W={w} r={r} crossover={crossover}: {} of {} px differ, max |diff| {}",
                t.pixels - t.identical,
                t.pixels,
                t.max_abs_diff
            );
        }
    }
}

#[test]
fn coordinate_rounding_is_what_separates_core_and_exact_bilinear() {
    // Against exact (unrounded) bilinear sampling the core differs, by at
    // most what a 1/64-pixel shift can make of the data's steepest step.
    let scans = fixture_scans();
    let grid = CartesianGrid::new(256, 0.5);
    let lut = lut_for(*scans[0].geometry(), grid).unwrap();
    let core = convert(&lut, &scans[0], true).unwrap();
    let exact = polar_to_cartesian_u8(&scans[0], &grid, true, Sampling::Exact);
    let a = Agreement::of(&core.image, &exact);
    assert!(
        a.identical_share() < 1.0,
        "exact sampling should not be identical"
    );
    assert!(
        a.max_abs_diff <= 255 / 32 + 1,
        "max |diff| {}",
        a.max_abs_diff
    );
}

#[test]
fn streaming_equals_whole_scan_on_fixtures() {
    let scans = fixture_scans();
    for &(w, r) in &[(256u16, 0.5), (255, 0.5), (512, 0.25), (101, 2.0)] {
        let grid = CartesianGrid::new(w, r);
        let lut = lut_for(*scans[0].geometry(), grid).unwrap();
        for crossover in [false, true] {
            let mut rows = vec![0; stream_row_buffer_len(lut.geometry())];
            let mut image = vec![0; 2 * grid.pixels()];
            let mut conv = StreamingConverter::new(lut, crossover, &mut rows, &mut image).unwrap();
            for (complete_before, scan) in (0u32..).zip(&scans) {
                let whole = convert(&lut, scan, crossover).unwrap();
                let mut complete = 0;
                for row in scan.rows() {
                    if conv.push(row).unwrap() == Progress::Complete {
                        complete += 1;
                    }
                }
                assert_eq!(complete, 1);
                assert!(
                    conv.image() == &whole.image[..],
                    "W={w} crossover={crossover}: streaming differs"
                );
                // The stream numbers its turns; a whole scan has none.
                assert_eq!(conv.report().sequence, complete_before + 1);
                let numbered = radarloc_core::polar::TurnReport {
                    sequence: 0,
                    ..*conv.report()
                };
                assert_eq!(numbered, whole.report);
                assert!(whole.report.is_nominal());
            }
        }
    }
}
