//! Unit tests of the front end: table invariants, both modes, edge grids.

extern crate std;
use std::vec;
use std::vec::Vec;

use super::*;
use crate::error::Error;
use crate::geometry::{CartesianGrid, ScanGeometry, ROW_META_BYTES};

/// A deterministic scan with nominal metadata and xorshift power.
fn scan_bytes(geometry: &ScanGeometry, seed: u64) -> Vec<u8> {
    let mut s = seed | 1;
    let mut data = Vec::with_capacity(geometry.scan_bytes());
    for k in 0..geometry.azimuths {
        data.extend_from_slice(&(1_000_000 + i64::from(k) * 625).to_le_bytes());
        data.extend_from_slice(&(geometry.nominal_encoder(k) as u16).to_le_bytes());
        data.push(VALID_FLAG);
        for _ in 0..geometry.range_bins {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            data.push((s >> 56) as u8);
        }
    }
    data
}

fn build(geometry: ScanGeometry, grid: CartesianGrid) -> (Vec<LutEntry>, usize) {
    let mut storage = vec![LutEntry::ZERO; PolarLut::capacity_for(&grid)];
    let len = PolarLut::build(geometry, grid, &mut storage).unwrap().len();
    (storage, len)
}

fn whole(lut: &PolarLut<'_>, data: &[u8], crossover: bool) -> (Vec<u8>, TurnReport) {
    let scan = PolarScan::new_checked(data, *lut.geometry()).unwrap();
    let mut out = vec![0xAA; lut.grid().pixels()];
    let report = polar_to_cartesian(lut, &scan, crossover, &mut out).unwrap();
    (out, report)
}

fn streamed(lut: &PolarLut<'_>, data: &[u8], crossover: bool) -> (Vec<u8>, TurnReport) {
    let g = *lut.geometry();
    let mut rows = vec![0; stream_row_buffer_len(&g)];
    let mut out = vec![0xAA; stream_image_buffer_len(lut.grid())];
    let mut conv = StreamingConverter::new(*lut, crossover, &mut rows, &mut out).unwrap();
    for (k, raw) in data.chunks(g.row_bytes()).enumerate() {
        let p = conv.push_raw(raw).unwrap();
        assert_eq!(p == Progress::Complete, k + 1 == usize::from(g.azimuths));
    }
    // The whole-scan report has no sequence number; the stream's first turn is 1.
    let report = TurnReport {
        sequence: 0,
        ..*conv.report()
    };
    assert_eq!(conv.report().sequence, 1);
    (conv.image().to_vec(), report)
}

#[test]
fn builtin_tables_equal_runtime_built_ones() {
    assert_eq!(builtin::ALL.len(), 5);
    for lut in builtin::ALL {
        assert!(builtin::find(lut.geometry(), lut.grid()).is_some_and(|f| core::ptr::eq(f, lut)));
        let (storage, len) = build(*lut.geometry(), *lut.grid());
        assert_eq!(&storage[..len], lut.entries());
        let words = lut.exception_words().len();
        assert_eq!(&storage[len..len + words], lut.exception_words());
        let mut again = vec![LutEntry::ZERO; len + words];
        let rebuilt = PolarLut::build(*lut.geometry(), *lut.grid(), &mut again).unwrap();
        assert_eq!(rebuilt.offsets(), lut.offsets());
    }
    assert_eq!(builtin::GRID_256_0_5_BYTES, builtin::GRID_256_0_5.bytes());
    // 8-fold symmetry: a 256² grid needs 128·129/2 entries, not 65536.
    assert_eq!(builtin::GRID_256_0_5.len(), 128 * 129 / 2);
}

/// Every pixel's table coordinates equal the SDK's float32 coordinates
/// computed directly for that pixel (no symmetry used).
#[test]
fn table_reproduces_the_sdk_coordinates_of_every_pixel() {
    let g = ScanGeometry::CTS350X;
    let axes = sdk::SdkAxes::of(&g);
    let mut exceptions = 0;
    for (w, r) in [
        (501u16, 0.25),
        (512, 0.25),
        (64, 1.5),
        (256, 0.5),
        (333, 0.173),
        (493, 1.2873),
        (409, 2.413),
        (101, 2.0),
        (3, 7.0),
        (1, 1.0),
    ] {
        let grid = CartesianGrid::new(w, r);
        let (mut storage, _) = build(g, grid);
        let lut = PolarLut::build(g, grid, &mut storage).unwrap();
        exceptions += lut.exception_count();
        let mut seen = vec![false; grid.pixels()];
        for crossover in [true, false] {
            for &e in lut.entries() {
                for i in (0..8).filter(|i| lut.distinct(e) & (1 << i) != 0) {
                    let s = lut.sample(e, i, crossover).unwrap();
                    let (row, col) = (s.index / usize::from(w), s.index % usize::from(w));
                    let (x, y) = sdk::pixel_xy(&grid, row as u16, col as u16);
                    let v = axes.azimuth_q5(x, y, crossover) as i32;
                    let at = std::format!("W={w} r={r} crossover={crossover} px {row},{col}");
                    assert_eq!((s.row, s.row_frac), (v >> 5, (v & 31) as u32), "{at}");
                    assert_eq!(f64::from(s.range_q5), axes.range_q5(x, y), "{at}");
                    seen[s.index] = true;
                }
            }
        }
        // Pixels left out are beyond the last bin.
        for (index, _) in seen.iter().enumerate().filter(|(_, s)| !**s) {
            let (x, y) = sdk::pixel_xy(
                &grid,
                (index / usize::from(w)) as u16,
                (index % usize::from(w)) as u16,
            );
            assert!(axes.range_q5(x, y) >= f64::from(g.range_bins) * 32.0);
        }
        if w % 2 == 1 {
            // The centre pixel samples θ = π, as the SDK's atan2(+0, −0) does.
            let c = usize::from(w / 2);
            let e = lut.entries()[0];
            let s = lut.sample(e, 0, true).unwrap();
            assert_eq!(s.index, c * usize::from(w) + c);
            assert_eq!(s.row, 199, "W={w}");
        }
    }
    // The odd grids' centres plus the float32 corner cases of 493 and 409 px.
    assert!(exceptions >= 7, "{exceptions}");
}

#[test]
fn every_pixel_is_written_exactly_once() {
    for (w, r) in [
        (1u16, 1.0),
        (2, 1.0),
        (3, 0.7),
        (64, 0.5),
        (65, 0.5),
        (201, 2.0),
        (512, 0.2),
    ] {
        let grid = CartesianGrid::new(w, r);
        let (mut storage, len) = build(ScanGeometry::CTS350X, grid);
        let lut = PolarLut::build(ScanGeometry::CTS350X, grid, &mut storage).unwrap();
        assert_eq!(lut.len(), len);
        let mut hits = vec![0u8; grid.pixels()];
        for &e in lut.entries() {
            for i in 0..8 {
                if lut.distinct(e) & (1 << i) != 0 {
                    hits[lut.sample(e, i, true).unwrap().index] += 1;
                }
            }
        }
        // Pixels beyond the last bin are not in the table; all others once.
        assert!(hits.iter().all(|&h| h <= 1), "W={w}: a pixel written twice");
        if f64::from(w) * r * 0.75 < 160.0 {
            assert!(hits.iter().all(|&h| h == 1), "W={w} r={r}: a pixel missing");
        }
    }
}

#[test]
fn streaming_equals_whole_scan_bit_for_bit() {
    let g = ScanGeometry::CTS350X;
    let data = scan_bytes(&g, 7);
    for (w, r) in [
        (64u16, 0.5),
        (65, 0.5),
        (127, 1.3),
        (256, 0.5),
        (3, 0.05),
        (512, 0.4),
    ] {
        let grid = CartesianGrid::new(w, r);
        let (mut storage, _) = build(g, grid);
        let lut = PolarLut::build(g, grid, &mut storage).unwrap();
        for crossover in [false, true] {
            let (a, ra) = whole(&lut, &data, crossover);
            let (b, rb) = streamed(&lut, &data, crossover);
            assert!(a == b, "W={w} r={r} crossover={crossover}: modes differ");
            assert_eq!(ra, rb);
            assert!(ra.is_nominal());
        }
    }
}

#[test]
fn small_geometries_and_second_turns_stream_identically() {
    let g = ScanGeometry {
        azimuths: 16,
        range_bins: 40,
        range_resolution_m: 0.5,
        encoder_size: 64,
        first_encoder: 1,
        encoder_step: 4,
    };
    let data = scan_bytes(&g, 3);
    for w in [1u16, 2, 5, 16, 33] {
        let grid = CartesianGrid::new(w, 1.1);
        let (mut storage, _) = build(g, grid);
        let lut = PolarLut::build(g, grid, &mut storage).unwrap();
        for crossover in [false, true] {
            let (a, _) = whole(&lut, &data, crossover);
            let mut rows = vec![0; stream_row_buffer_len(&g)];
            let mut out = vec![0; stream_image_buffer_len(&grid)];
            let mut conv = StreamingConverter::new(lut, crossover, &mut rows, &mut out).unwrap();
            // Two turns: the second must not inherit anything from the first.
            for _ in 0..2 {
                for raw in data.chunks(g.row_bytes()) {
                    conv.push_raw(raw).unwrap();
                }
                assert_eq!(conv.image(), &a[..], "W={w} crossover={crossover}");
            }
        }
    }
}

#[test]
fn off_nominal_rows_are_reported() {
    let g = ScanGeometry::CTS350X;
    let mut data = scan_bytes(&g, 11);
    let row = |k: usize| k * g.row_bytes();
    // Jitter within half a step: still row 5, reported.
    let jittered = g.nominal_encoder(5) as u16 + 3;
    data[row(5) + 8..row(5) + 10].copy_from_slice(&jittered.to_le_bytes());
    data[row(9) + 10] = 0;
    data[row(20)..row(20) + 8].copy_from_slice(&0i64.to_le_bytes());
    let lut = builtin::GRID_128_1_0;
    let (_, report) = whole(&lut, &data, true);
    assert_eq!(report.encoder_mismatch.iter().collect::<Vec<_>>(), [5]);
    assert_eq!(report.invalid.iter().collect::<Vec<_>>(), [9]);
    assert_eq!(report.time_regression.iter().collect::<Vec<_>>(), [20]);
    assert!(!report.is_nominal());
    assert_eq!(streamed(&lut, &data, true).1, report);
}

#[test]
fn bad_buffers_and_geometries_are_typed_errors() {
    let g = ScanGeometry::CTS350X;
    let lut = builtin::GRID_128_1_0;
    let data = scan_bytes(&g, 1);
    assert_eq!(
        PolarScan::new_checked(&data[1..], g).unwrap_err(),
        Error::ScanLength {
            expected: g.scan_bytes(),
            actual: g.scan_bytes() - 1
        }
    );
    let scan = PolarScan::new_checked(&data, g).unwrap();
    let mut small = vec![0; 10];
    assert_eq!(
        polar_to_cartesian(&lut, &scan, false, &mut small).unwrap_err(),
        Error::BufferLength {
            expected: 128 * 128,
            actual: 10
        }
    );
    let mut rows = vec![0; 3];
    let mut out = vec![0; 2 * 128 * 128];
    assert!(matches!(
        StreamingConverter::new(lut, false, &mut rows, &mut out),
        Err(Error::BufferLength { .. })
    ));
    let mut rows = vec![0; stream_row_buffer_len(&g)];
    let mut conv = StreamingConverter::new(lut, false, &mut rows, &mut out).unwrap();
    assert_eq!(
        conv.push_raw(&data[..g.row_bytes() - 1]).unwrap_err(),
        Error::RowLength {
            expected: g.row_bytes(),
            actual: g.row_bytes() - 1
        }
    );
    let short = [0u8; 10];
    let row = AzimuthRow {
        timestamp_us: 0,
        encoder: 13,
        valid: true,
        power: &short,
    };
    assert!(matches!(conv.push(row), Err(Error::RowLength { .. })));
    assert_eq!(conv.received(), 0);

    let mut storage = vec![LutEntry::ZERO; 4];
    assert_eq!(
        PolarLut::build(g, CartesianGrid::new(16, 1.0), &mut storage).unwrap_err(),
        Error::LutCapacity {
            needed: 36,
            capacity: 4
        }
    );
    for grid in [
        CartesianGrid::new(0, 1.0),
        CartesianGrid::new(513, 1.0),
        CartesianGrid::new(8, -1.0),
        CartesianGrid::new(8, f64::NAN),
    ] {
        assert_eq!(
            PolarLut::build(g, grid, &mut storage).unwrap_err(),
            Error::InvalidGrid
        );
    }
    let bad = ScanGeometry {
        encoder_step: 15,
        ..g
    };
    assert_eq!(
        PolarLut::build(bad, CartesianGrid::new(4, 1.0), &mut storage).unwrap_err(),
        Error::InvalidScanGeometry
    );
    let other = ScanGeometry {
        range_bins: 100,
        ..g
    };
    let other_data = scan_bytes(&other, 1);
    let other_scan = PolarScan::new_checked(&other_data, other).unwrap();
    assert_eq!(
        polar_to_cartesian(&lut, &other_scan, false, &mut out).unwrap_err(),
        Error::GeometryMismatch
    );
    let _ = ROW_META_BYTES;
}
