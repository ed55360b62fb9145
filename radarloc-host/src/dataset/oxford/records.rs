//! The dataset's pose and timing files, one record type each.

use std::path::Path;

use super::csvfile::{CsvRecord, Fields};
use super::error::{OxfordError, Result};

/// A line of `gps/ins.csv` (NovAtel INS, global 6-DoF pose, ~50 Hz).
#[derive(Clone, Debug, PartialEq)]
pub struct InsRecord {
    /// UNIX µs.
    pub timestamp: i64,
    /// Solution status, e.g. `INS_SOLUTION_GOOD`.
    pub ins_status: String,
    /// Degrees.
    pub latitude: f64,
    /// Degrees.
    pub longitude: f64,
    /// Metres.
    pub altitude: f64,
    /// UTM northing, metres.
    pub northing: f64,
    /// UTM easting, metres.
    pub easting: f64,
    /// Metres, positive down.
    pub down: f64,
    /// UTM zone, e.g. `30U`.
    pub utm_zone: String,
    /// m/s.
    pub velocity_north: f64,
    /// m/s.
    pub velocity_east: f64,
    /// m/s.
    pub velocity_down: f64,
    /// Radians.
    pub roll: f64,
    /// Radians.
    pub pitch: f64,
    /// Radians.
    pub yaw: f64,
}

impl CsvRecord for InsRecord {
    const COLUMNS: &'static [&'static str] = &[
        "timestamp",
        "ins_status",
        "latitude",
        "longitude",
        "altitude",
        "northing",
        "easting",
        "down",
        "utm_zone",
        "velocity_north",
        "velocity_east",
        "velocity_down",
        "roll",
        "pitch",
        "yaw",
    ];

    fn parse(f: &Fields<'_>) -> Result<Self> {
        Ok(Self {
            timestamp: f.timestamp(0)?,
            ins_status: f.text(1),
            latitude: f.get(2)?,
            longitude: f.get(3)?,
            altitude: f.get(4)?,
            northing: f.get(5)?,
            easting: f.get(6)?,
            down: f.get(7)?,
            utm_zone: f.text(8),
            velocity_north: f.get(9)?,
            velocity_east: f.get(10)?,
            velocity_down: f.get(11)?,
            roll: f.get(12)?,
            pitch: f.get(13)?,
            yaw: f.get(14)?,
        })
    }

    fn fields(&self) -> Vec<String> {
        vec![
            self.timestamp.to_string(),
            self.ins_status.clone(),
            self.latitude.to_string(),
            self.longitude.to_string(),
            self.altitude.to_string(),
            self.northing.to_string(),
            self.easting.to_string(),
            self.down.to_string(),
            self.utm_zone.clone(),
            self.velocity_north.to_string(),
            self.velocity_east.to_string(),
            self.velocity_down.to_string(),
            self.roll.to_string(),
            self.pitch.to_string(),
            self.yaw.to_string(),
        ]
    }

    fn timestamp(&self) -> i64 {
        self.timestamp
    }
}

/// A line of `gps/gps.csv` (GNSS fixes).
#[derive(Clone, Debug, PartialEq)]
pub struct GpsRecord {
    /// UNIX µs.
    pub timestamp: i64,
    /// Satellites in the fix.
    pub num_satellites: u32,
    /// Degrees.
    pub latitude: f64,
    /// Degrees.
    pub longitude: f64,
    /// Metres.
    pub altitude: f64,
    /// Metres.
    pub latitude_sigma: f64,
    /// Metres.
    pub longitude_sigma: f64,
    /// Metres.
    pub altitude_sigma: f64,
    /// UTM northing, metres.
    pub northing: f64,
    /// UTM easting, metres.
    pub easting: f64,
    /// Metres, positive down.
    pub down: f64,
    /// UTM zone.
    pub utm_zone: String,
}

impl CsvRecord for GpsRecord {
    const COLUMNS: &'static [&'static str] = &[
        "timestamp",
        "num_satellites",
        "latitude",
        "longitude",
        "altitude",
        "latitude_sigma",
        "longitude_sigma",
        "altitude_sigma",
        "northing",
        "easting",
        "down",
        "utm_zone",
    ];

    fn parse(f: &Fields<'_>) -> Result<Self> {
        Ok(Self {
            timestamp: f.timestamp(0)?,
            num_satellites: f.get(1)?,
            latitude: f.get(2)?,
            longitude: f.get(3)?,
            altitude: f.get(4)?,
            latitude_sigma: f.get(5)?,
            longitude_sigma: f.get(6)?,
            altitude_sigma: f.get(7)?,
            northing: f.get(8)?,
            easting: f.get(9)?,
            down: f.get(10)?,
            utm_zone: f.text(11),
        })
    }

    fn fields(&self) -> Vec<String> {
        vec![
            self.timestamp.to_string(),
            self.num_satellites.to_string(),
            self.latitude.to_string(),
            self.longitude.to_string(),
            self.altitude.to_string(),
            self.latitude_sigma.to_string(),
            self.longitude_sigma.to_string(),
            self.altitude_sigma.to_string(),
            self.northing.to_string(),
            self.easting.to_string(),
            self.down.to_string(),
            self.utm_zone.clone(),
        ]
    }

    fn timestamp(&self) -> i64 {
        self.timestamp
    }
}

/// A line of `gt/radar_odometry.csv`: the pose of the source scan in the
/// frame of the destination scan (x forward, y right, z down; radians).
#[derive(Clone, Debug, PartialEq)]
pub struct OdometryRecord {
    /// UNIX µs.
    pub source_timestamp: i64,
    /// UNIX µs.
    pub destination_timestamp: i64,
    /// Metres.
    pub x: f64,
    /// Metres.
    pub y: f64,
    /// Metres.
    pub z: f64,
    /// Radians.
    pub roll: f64,
    /// Radians.
    pub pitch: f64,
    /// Radians.
    pub yaw: f64,
    /// UNIX µs of the source radar scan.
    pub source_radar_timestamp: i64,
    /// UNIX µs of the destination radar scan.
    pub destination_radar_timestamp: i64,
}

impl CsvRecord for OdometryRecord {
    const COLUMNS: &'static [&'static str] = &[
        "source_timestamp",
        "destination_timestamp",
        "x",
        "y",
        "z",
        "roll",
        "pitch",
        "yaw",
        "source_radar_timestamp",
        "destination_radar_timestamp",
    ];

    fn parse(f: &Fields<'_>) -> Result<Self> {
        Ok(Self {
            source_timestamp: f.timestamp(0)?,
            destination_timestamp: f.timestamp(1)?,
            x: f.get(2)?,
            y: f.get(3)?,
            z: f.get(4)?,
            roll: f.get(5)?,
            pitch: f.get(6)?,
            yaw: f.get(7)?,
            source_radar_timestamp: f.timestamp(8)?,
            destination_radar_timestamp: f.timestamp(9)?,
        })
    }

    fn fields(&self) -> Vec<String> {
        vec![
            self.source_timestamp.to_string(),
            self.destination_timestamp.to_string(),
            self.x.to_string(),
            self.y.to_string(),
            self.z.to_string(),
            self.roll.to_string(),
            self.pitch.to_string(),
            self.yaw.to_string(),
            self.source_radar_timestamp.to_string(),
            self.destination_radar_timestamp.to_string(),
        ]
    }

    fn timestamp(&self) -> i64 {
        self.source_timestamp
    }
}

/// A line of `radar.timestamps`: `<timestamp> <flag>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScanTimestamp {
    /// UNIX µs: the scan's first row and its file name.
    pub timestamp: i64,
    /// The dataset's chunk/valid flag.
    pub flag: i64,
}

/// Reads `radar.timestamps` (strictly growing timestamps).
pub fn read_timestamps(path: &Path) -> Result<Vec<ScanTimestamp>> {
    let text = std::fs::read_to_string(path).map_err(|e| OxfordError::io(path, e))?;
    parse_timestamps(&text, path)
}

/// [`read_timestamps`] on text in memory; `path` names it in errors.
pub fn parse_timestamps(text: &str, path: &Path) -> Result<Vec<ScanTimestamp>> {
    let mut out: Vec<ScanTimestamp> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let number = i as u64 + 1;
        if line.trim().is_empty() {
            continue;
        }
        let parts: Vec<&str> = line.split_whitespace().collect();
        if parts.len() != 2 {
            return Err(OxfordError::ColumnCount {
                path: path.to_owned(),
                line: number,
                expected: 2,
                found: parts.len(),
            });
        }
        let field = |column: usize, name: &'static str| -> Result<i64> {
            let text = parts.get(column).copied().unwrap_or("");
            text.parse()
                .map_err(|e: std::num::ParseIntError| OxfordError::Parse {
                    path: path.to_owned(),
                    line: number,
                    column: column + 1,
                    name,
                    text: text.to_owned(),
                    reason: e.to_string(),
                })
        };
        let t = ScanTimestamp {
            timestamp: field(0, "timestamp")?,
            flag: field(1, "flag")?,
        };
        if let Some(prev) = out.last() {
            if t.timestamp <= prev.timestamp {
                return Err(OxfordError::NonMonotonic {
                    path: path.to_owned(),
                    what: "line",
                    row: number as usize,
                    timestamp: t.timestamp,
                    previous: prev.timestamp,
                });
            }
        }
        out.push(t);
    }
    Ok(out)
}

/// Writes `radar.timestamps`.
pub fn write_timestamps(path: &Path, stamps: &[ScanTimestamp]) -> Result<()> {
    let text: String = stamps
        .iter()
        .map(|t| format!("{} {}\n", t.timestamp, t.flag))
        .collect();
    std::fs::write(path, text).map_err(|e| OxfordError::io(path, e))
}
