//! The Oxford dataset readers on bytes: the CSV files and
//! `radar.timestamps` (whatever is accepted has finite fields, timestamps
//! in range and strictly growing), and scan PNGs (whatever is accepted is
//! a whole scan of the radar's geometry and survives an encode/decode
//! round trip).

use std::path::Path;

use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::{
    parse_csv, parse_timestamps, CsvRecord, GpsRecord, InsRecord, OdometryRecord, OxfordError,
    RadarScan,
};

use crate::{fixtures, variant_name, Outcome};

fn outcome<T>(r: Result<T, OxfordError>) -> Outcome {
    match r {
        Ok(_) => "accepted".to_owned(),
        Err(e) => variant_name(&e),
    }
}

/// Timestamps the readers accept (UNIX µs, 1970–2100).
const TIMESTAMPS: core::ops::Range<i64> = 0..4_102_444_800_000_000;

fn check_records<R: CsvRecord + core::fmt::Debug>(records: &[R]) {
    for w in records.windows(2) {
        assert!(
            w[0].timestamp() < w[1].timestamp(),
            "timestamps not growing"
        );
    }
    for r in records {
        assert!(
            TIMESTAMPS.contains(&r.timestamp()),
            "timestamp out of range: {r:?}"
        );
        let text = format!("{r:?}");
        assert!(
            !text.contains("NaN") && !text.contains("inf"),
            "non-finite field accepted: {text}"
        );
    }
}

fn csv<R: CsvRecord + core::fmt::Debug>(text: &[u8], name: &str) -> Outcome {
    let r = parse_csv::<R>(text, Path::new(name));
    if let Ok(records) = &r {
        check_records(records);
    }
    outcome(r)
}

/// The first byte picks the file (mod 4), the rest is its text.
pub fn run_csv(data: &[u8]) -> Outcome {
    let Some((&kind, text)) = data.split_first() else {
        return "empty".to_owned();
    };
    match kind % 4 {
        0 => csv::<InsRecord>(text, "gps/ins.csv"),
        1 => csv::<GpsRecord>(text, "gps/gps.csv"),
        2 => csv::<OdometryRecord>(text, "gt/radar_odometry.csv"),
        _ => {
            let Ok(text) = std::str::from_utf8(text) else {
                return "not UTF-8".to_owned();
            };
            let r = parse_timestamps(text, Path::new("radar.timestamps"));
            if let Ok(stamps) = &r {
                for w in stamps.windows(2) {
                    assert!(w[0].timestamp < w[1].timestamp, "timestamps not growing");
                }
            }
            outcome(r)
        }
    }
}

/// The fixture traversal's four files, each behind its selector byte.
pub fn csv_seeds() -> Vec<Vec<u8>> {
    [
        fixtures::INS_CSV,
        fixtures::GPS_CSV,
        fixtures::ODOMETRY_CSV,
        fixtures::RADAR_TIMESTAMPS,
    ]
    .iter()
    .enumerate()
    .map(|(i, text)| {
        let mut v = vec![i as u8];
        v.extend_from_slice(text);
        v
    })
    .collect()
}

/// A scan PNG.
pub fn run_png(data: &[u8]) -> Outcome {
    let g = ScanGeometry::CTS350X;
    let name = Path::new("1547127044000000.png");
    let r = RadarScan::decode_png(data, name, g);
    if let Ok(scan) = &r {
        assert_eq!(scan.raw().len(), g.scan_bytes());
        let again = RadarScan::decode_png(&scan.encode_png(), name, g)
            .expect("an accepted scan re-encodes to an accepted PNG");
        assert!(
            again.raw() == scan.raw(),
            "the PNG round trip changed the scan"
        );
    }
    outcome(r)
}

/// The fixture scan, and the same re-encoded without compression.
pub fn png_seeds() -> Vec<Vec<u8>> {
    let scan = fixtures::scan();
    vec![
        fixtures::SCAN_PNG.to_vec(),
        scan.encode_png_with(png::Compression::NoCompression),
    ]
}
