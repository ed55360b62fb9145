//! Oxford Radar RobotCar I/O: every file type round-trips, and every kind of
//! bad input is a typed error naming the file and row/column.

use std::fs;
use std::path::Path;

use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::{
    read_csv, read_timestamps, write_csv, write_timestamps, GpsRecord, InsRecord, OdometryRecord,
    OxfordError, RadarScan, ScanTimestamp, Sequence,
};
use radarloc_tests::{fixture_scans, fixture_sequence};

const G: ScanGeometry = ScanGeometry::CTS350X;

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn scan_png_round_trips_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for scan in fixture_scans() {
        let path = dir.path().join(format!("{}.png", scan.timestamp_us()));
        scan.write_png(&path).unwrap();
        let back = RadarScan::read_png(&path, G).unwrap();
        assert_eq!(back, scan);
        assert_eq!(back.raw().len(), 400 * (11 + 3768));
        let row = back.row(17).unwrap();
        assert_eq!(row.encoder, 13 + 14 * 17);
        assert!(row.valid);
    }
}

#[test]
fn csv_and_timestamp_files_round_trip() {
    let seq = fixture_sequence();
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);

    let ins = seq.ins().unwrap().to_vec();
    write_csv(&p("ins.csv"), &ins).unwrap();
    assert_eq!(read_csv::<InsRecord>(&p("ins.csv")).unwrap(), ins);

    let gps = seq.gps().unwrap().to_vec();
    write_csv(&p("gps.csv"), &gps).unwrap();
    assert_eq!(read_csv::<GpsRecord>(&p("gps.csv")).unwrap(), gps);

    let odo = seq.odometry().unwrap().to_vec();
    assert_eq!(odo.len(), seq.len() - 1);
    write_csv(&p("odo.csv"), &odo).unwrap();
    assert_eq!(read_csv::<OdometryRecord>(&p("odo.csv")).unwrap(), odo);

    let stamps: Vec<ScanTimestamp> = seq
        .scan_timestamps()
        .map(|timestamp| ScanTimestamp { timestamp, flag: 1 })
        .collect();
    write_timestamps(&p("radar.timestamps"), &stamps).unwrap();
    assert_eq!(read_timestamps(&p("radar.timestamps")).unwrap(), stamps);
}

#[test]
fn sequence_opens_in_time_order_with_poses() {
    let seq = fixture_sequence();
    let stamps: Vec<i64> = seq.scan_timestamps().collect();
    assert_eq!(stamps.len(), 4);
    assert!(stamps.windows(2).all(|w| w[0] < w[1]));
    for (i, &ts) in stamps.iter().enumerate() {
        assert_eq!(seq.read_scan(i).unwrap().timestamp_us(), ts);
        let pose = seq.pose_at(ts).unwrap();
        assert_eq!(pose.timestamp, ts);
        assert!(pose.northing > 5_000_000.0 && pose.yaw.abs() <= std::f64::consts::PI);
    }
    // An exact INS record comes back unchanged; between records it interpolates.
    let ins = seq.ins().unwrap();
    let at = seq.pose_at(ins[3].timestamp).unwrap();
    assert_eq!(at.northing, ins[3].northing);
    let mid = seq
        .pose_at((ins[3].timestamp + ins[4].timestamp) / 2)
        .unwrap();
    assert!((mid.northing - (ins[3].northing + ins[4].northing) / 2.0).abs() < 1e-6);
}

fn expect_err<T: std::fmt::Debug>(r: Result<T, OxfordError>) -> OxfordError {
    let e = r.expect_err("bad input must be rejected");
    assert!(!e.to_string().is_empty());
    e
}

fn grey_png(width: u32, height: u32, color: png::ColorType, depth: png::BitDepth) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(color);
    enc.set_depth(depth);
    let samples = match color {
        png::ColorType::Rgb => 3,
        _ => 1,
    } * if depth == png::BitDepth::Sixteen {
        2
    } else {
        1
    };
    let mut w = enc.write_header().unwrap();
    w.write_image_data(&vec![0; (width * height) as usize * samples])
        .unwrap();
    drop(w);
    out
}

#[test]
fn bad_scan_pngs_are_typed_errors() {
    let path = Path::new("bad.png");
    let e = expect_err(RadarScan::decode_png(
        &grey_png(3779, 399, png::ColorType::Grayscale, png::BitDepth::Eight),
        path,
        G,
    ));
    assert!(
        matches!(
            e,
            OxfordError::ImageSize {
                width: 3779,
                height: 399,
                expected_width: 3779,
                expected_height: 400,
                ..
            }
        ),
        "{e}"
    );
    let e = expect_err(RadarScan::decode_png(
        &grey_png(3779, 400, png::ColorType::Rgb, png::BitDepth::Eight),
        path,
        G,
    ));
    assert!(
        matches!(e, OxfordError::PixelFormat { bit_depth: 8, .. }),
        "{e}"
    );
    let e = expect_err(RadarScan::decode_png(
        &grey_png(3779, 400, png::ColorType::Grayscale, png::BitDepth::Sixteen),
        path,
        G,
    ));
    assert!(
        matches!(e, OxfordError::PixelFormat { bit_depth: 16, .. }),
        "{e}"
    );

    let good = fixture_scans().remove(0).encode_png();
    for cut in [0, 7, 30, good.len() / 2, good.len() - 13] {
        let e = expect_err(RadarScan::decode_png(&good[..cut], path, G));
        assert!(
            matches!(e, OxfordError::Png { .. }),
            "truncated at {cut}: {e}"
        );
    }
    let mut corrupt = good.clone();
    let mid = corrupt.len() / 2;
    for b in &mut corrupt[mid..mid + 64] {
        *b ^= 0x5A;
    }
    assert!(matches!(
        expect_err(RadarScan::decode_png(&corrupt, path, G)),
        OxfordError::Png { .. }
    ));
    assert!(matches!(
        expect_err(RadarScan::decode_png(b"not a png at all", path, G)),
        OxfordError::Png { .. }
    ));
}

#[test]
fn bad_scan_contents_name_the_row() {
    let scan = fixture_scans().remove(0);
    let row_bytes = G.row_bytes();
    let mut raw = scan.raw().to_vec();
    raw[7 * row_bytes + 8..7 * row_bytes + 10].copy_from_slice(&5600u16.to_le_bytes());
    let bad = RadarScan::from_raw(raw, G).unwrap();
    let e = expect_err(RadarScan::decode_png(
        &bad.encode_png(),
        Path::new("enc.png"),
        G,
    ));
    assert!(
        matches!(
            e,
            OxfordError::EncoderRange {
                row: 7,
                value: 5600,
                ..
            }
        ),
        "{e}"
    );

    let mut raw = scan.raw().to_vec();
    raw[9 * row_bytes..9 * row_bytes + 8].copy_from_slice(&1i64.to_le_bytes());
    let bad = RadarScan::from_raw(raw, G).unwrap();
    let e = expect_err(RadarScan::decode_png(
        &bad.encode_png(),
        Path::new("time.png"),
        G,
    ));
    assert!(
        matches!(
            e,
            OxfordError::NonMonotonic {
                row: 9,
                timestamp: 1,
                ..
            }
        ),
        "{e}"
    );

    // Named as the dataset names scans, but by another timestamp.
    let first = scan.timestamp_us();
    let png = scan.encode_png();
    let name = format!("{}.png", first + 1);
    let e = expect_err(RadarScan::decode_png(&png, Path::new(&name), G));
    assert!(
        matches!(e, OxfordError::NameMismatch { named, first_row, .. }
            if named == first + 1 && first_row == first),
        "{e}"
    );
    let own = format!("{first}.png");
    assert!(RadarScan::decode_png(&png, Path::new(&own), G).is_ok());
}

#[test]
fn bad_csv_files_name_line_and_column() {
    let seq = fixture_sequence();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ins.csv");
    write_csv(&path, seq.ins().unwrap()).unwrap();
    let good = fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let with = |edit: &dyn Fn(&mut Vec<String>)| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        edit(&mut l);
        fs::write(&path, l.join("\n") + "\n").unwrap();
        expect_err(read_csv::<InsRecord>(&path))
    };

    let e = with(&|l| l[0] = l[0].replace(",yaw", ""));
    assert!(matches!(e, OxfordError::Header { .. }), "{e}");
    let e = with(&|l| l[0].push_str(",extra"));
    assert!(matches!(e, OxfordError::Header { .. }), "{e}");
    let e = with(&|l| {
        let cut = l[3].rfind(',').unwrap();
        l[3].truncate(cut)
    });
    assert!(
        matches!(
            e,
            OxfordError::ColumnCount {
                line: 4,
                expected: 15,
                found: 14,
                ..
            }
        ),
        "{e}"
    );
    let e = with(&|l| l[5].push_str(",1.0"));
    assert!(
        matches!(
            e,
            OxfordError::ColumnCount {
                line: 6,
                found: 16,
                ..
            }
        ),
        "{e}"
    );
    let e = with(&|l| {
        let mut f: Vec<String> = l[2].split(',').map(String::from).collect();
        f[6] = "12x.5".into();
        l[2] = f.join(",");
    });
    assert!(
        matches!(
            e,
            OxfordError::Parse {
                line: 3,
                column: 7,
                name: "easting",
                ..
            }
        ),
        "{e}"
    );
    // NaN, infinities and extreme timestamps parse, but are no measurement.
    for (column, text) in [(7, "NaN"), (13, "inf"), (8, "-inf")] {
        let e = with(&|l| {
            let mut f: Vec<String> = l[2].split(',').map(String::from).collect();
            f[column - 1] = text.into();
            l[2] = f.join(",");
        });
        assert!(
            matches!(e, OxfordError::Parse { line: 3, column: c, .. } if c == column),
            "{text}: {e}"
        );
        assert!(e.to_string().contains("not a finite number"), "{e}");
    }
    let e = with(&|l| {
        let mut f: Vec<String> = l[2].split(',').map(String::from).collect();
        f[0] = "9223372036854775807".into();
        l[2] = f.join(",");
    });
    assert!(
        matches!(
            e,
            OxfordError::Parse {
                line: 3,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("1970–2100"), "{e}");
    let e = with(&|l| l.swap(4, 5));
    assert!(matches!(e, OxfordError::NonMonotonic { row: 6, .. }), "{e}");
    let e = expect_err(read_csv::<GpsRecord>(&dir.path().join("missing.csv")));
    assert!(matches!(e, OxfordError::Io { .. }), "{e}");
}

#[test]
fn bad_timestamp_files_and_sequences() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("radar.timestamps");
    fs::write(&path, "100 1\n200 1\n150 1\n").unwrap();
    assert!(matches!(
        expect_err(read_timestamps(&path)),
        OxfordError::NonMonotonic {
            row: 3,
            timestamp: 150,
            previous: 200,
            ..
        }
    ));
    fs::write(&path, "100 1\n2x0 1\n").unwrap();
    assert!(matches!(
        expect_err(read_timestamps(&path)),
        OxfordError::Parse {
            line: 2,
            column: 1,
            ..
        }
    ));
    fs::write(&path, "100 1 7\n").unwrap();
    assert!(matches!(
        expect_err(read_timestamps(&path)),
        OxfordError::ColumnCount {
            line: 1,
            found: 3,
            ..
        }
    ));

    // A scan with no pose: the INS file ends before the last scan.
    let seq_dir = dir.path().join("seq");
    copy_dir(
        &radarloc_tests::fixtures_dir().join(radarloc_tests::FIXTURE_SEQUENCES[0]),
        &seq_dir,
    );
    let seq = Sequence::open(&seq_dir, G).unwrap();
    let last = seq.scan_timestamps().last().unwrap();
    let ins: Vec<InsRecord> = seq
        .ins()
        .unwrap()
        .iter()
        .filter(|r| r.timestamp < last - 1000)
        .cloned()
        .collect();
    write_csv(&seq_dir.join(Sequence::INS), &ins).unwrap();
    let seq = Sequence::open(&seq_dir, G).unwrap();
    assert!(
        matches!(expect_err(seq.pose_at(last)), OxfordError::NoPose { timestamp, .. } if timestamp == last)
    );

    // A listed scan whose file is missing; a file whose name is not its first row.
    let first = seq.scan_timestamps().next().unwrap();
    fs::rename(seq.scan_path(first), seq_dir.join("radar/1.png")).unwrap();
    assert!(matches!(
        expect_err(Sequence::open(&seq_dir, G)),
        OxfordError::Scan { .. }
    ));
    fs::copy(seq_dir.join("radar/1.png"), seq.scan_path(first)).unwrap();
    fs::copy(seq.scan_path(last), seq.scan_path(first)).unwrap();
    let seq = Sequence::open(&seq_dir, G).unwrap();
    assert!(matches!(
        expect_err(seq.read_scan(0)),
        OxfordError::NameMismatch { named, first_row, .. } if named == first && first_row == last
    ));
}
