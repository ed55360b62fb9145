//! The core's front end against the Oxford dataset SDK's own output on a
//! real scan (`../shared/reference/oxford-sdk/`: one real scan and
//! `radar_polar_to_cartesian`'s float32 result for it on four grids).
//!
//! Not identical by construction: the SDK's float32 `arctan2` is numpy's,
//! which on AVX-512 CPUs takes a SIMD path up to 3 ULP from the correctly
//! rounded value that the core uses; near a 1/32-px rounding boundary that
//! moves a coordinate by 1/32. So the bounds are: ≥ 99.9 % identical, the
//! centre pixel within 1 LSB, ≤ 0.02 % more than 1 LSB off — and every pixel
//! that differs at all has an SDK coordinate within a few ULP of a
//! rounding boundary (anything else would be a bug).

use std::path::PathBuf;

use radarloc_core::{CartesianGrid, ScanGeometry};
use radarloc_host::dataset::oxford::RadarScan;
use radarloc_host::frontend::{compare_with_sdk, read_sdk_f32};

/// Where the shared reference lives: `RADARLOC_SDK_REFERENCE`, else
/// [`radarloc_tests::shared_reference`].
fn reference_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("RADARLOC_SDK_REFERENCE") {
        return PathBuf::from(dir);
    }
    radarloc_tests::shared_reference("oxford-sdk")
}

const SCAN: &str = "1547131046353776";
/// (width, resolution, crossover) of the SDK outputs in the folder.
const GRIDS: [(u16, f64, bool); 4] = [
    (501, 0.25, true),
    (512, 0.25, true),
    (64, 1.5, true),
    (256, 0.5, false),
];
/// An SDK coordinate this close to a 1/32 boundary may round the other way
/// under a 3-ULP `arctan2`.
const BOUNDARY_ULPS: f32 = 4.0;

#[test]
fn core_equals_the_sdk_output_on_a_real_scan() {
    let dir = reference_dir();
    if !dir.join(format!("{SCAN}.png")).exists() {
        eprintln!(
            "SKIPPED: no SDK reference at {} (set RADARLOC_SDK_REFERENCE to the oxford-sdk folder)",
            dir.display()
        );
        return;
    }
    let scan = RadarScan::read_png(&dir.join(format!("{SCAN}.png")), ScanGeometry::CTS350X)
        .expect("the real scan reads");
    for (w, r, crossover) in GRIDS {
        let file = dir.join(format!("{SCAN}-cart-{w}px-{r}m-crossover-{crossover}.f32"));
        let sdk = read_sdk_f32(&file, w).expect("SDK output reads");
        let c = compare_with_sdk(&scan, CartesianGrid::new(w, r), crossover, &sdk)
            .expect("conversion runs");
        let a = c.agreement;
        let share = a.identical_share();
        let over_share = c.over_one_lsb as f64 / a.pixels as f64;
        println!(
            "W={w} r={r} crossover={crossover}: {:.4} % identical ({} px differ), max |diff| {} LSB, \
             {} px > 1 LSB, centre {:?}",
            100.0 * share,
            a.pixels - a.identical,
            a.max_abs_diff,
            c.over_one_lsb,
            c.centre
        );
        assert!(
            share >= 0.999,
            "W={w}: only {:.4} % identical",
            100.0 * share
        );
        assert!(
            over_share <= 0.0002,
            "W={w}: {} px more than 1 LSB off",
            c.over_one_lsb
        );
        if let Some((core, sdk)) = c.centre {
            assert!(
                core.abs_diff(sdk) <= 1,
                "W={w}: centre pixel {core} vs SDK {sdk}"
            );
        }
        // `largest` holds every differing pixel here (fewer than 20 differ).
        assert_eq!(
            c.largest.len(),
            a.pixels - a.identical,
            "W={w}: test needs every diff"
        );
        for d in &c.largest {
            assert!(
                d.boundary_ulps <= BOUNDARY_ULPS,
                "W={w}: pixel ({}, {}) core {} vs SDK {} with its coordinates {} ULP from a \
                 rounding boundary: not the SDK's arctan2",
                d.row,
                d.col,
                d.core,
                d.sdk,
                d.boundary_ulps
            );
        }
    }
}
