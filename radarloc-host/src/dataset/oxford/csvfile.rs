//! The CSV files of the dataset: exact headers, typed fields, errors that
//! name the line and column. Built on the `csv` crate.

use std::path::Path;
use std::str::FromStr;

use super::error::{OxfordError, Result};

/// One record type of a dataset CSV file.
pub trait CsvRecord: Sized {
    /// The header, exactly as the dataset writes it.
    const COLUMNS: &'static [&'static str];
    /// Parses one data line.
    fn parse(fields: &Fields<'_>) -> Result<Self>;
    /// The fields of one data line, in column order.
    fn fields(&self) -> Vec<String>;
    /// The timestamp that orders the file (must grow strictly).
    fn timestamp(&self) -> i64;
}

/// The fields of one data line, with what errors need to name it.
#[derive(Debug)]
pub struct Fields<'a> {
    path: &'a Path,
    line: u64,
    record: &'a csv::StringRecord,
    columns: &'static [&'static str],
}

/// A value a CSV field holds, with what makes it acceptable beyond parsing.
pub trait FieldValue: FromStr {
    /// Why the parsed value is not acceptable, if it is not.
    fn reject(&self) -> Option<&'static str> {
        None
    }
}

impl FieldValue for f64 {
    fn reject(&self) -> Option<&'static str> {
        // NaN and infinities parse, but no measurement is one.
        (!self.is_finite()).then_some("not a finite number")
    }
}

impl FieldValue for i64 {}
impl FieldValue for u32 {}
impl FieldValue for u8 {}
impl FieldValue for u16 {}

/// Timestamps (UNIX µs) must lie in 1970–2100: anything else is a
/// corrupt field (an extreme one made ground truth of 10²¹ m).
pub const TIMESTAMP_RANGE_US: std::ops::RangeInclusive<i64> = 0..=4_102_444_800_000_000;

impl Fields<'_> {
    /// Column `index` (0-based) parsed as `T` (finite, for numbers).
    pub fn get<T: FieldValue>(&self, index: usize) -> Result<T>
    where
        T::Err: std::fmt::Display,
    {
        let text = self.record.get(index).unwrap_or("");
        let err = |reason: String| OxfordError::Parse {
            path: self.path.to_owned(),
            line: self.line,
            column: index + 1,
            name: self.columns.get(index).copied().unwrap_or("?"),
            text: text.to_owned(),
            reason,
        };
        let v: T = text
            .trim()
            .parse()
            .map_err(|e: T::Err| err(e.to_string()))?;
        match v.reject() {
            Some(reason) => Err(err(reason.to_string())),
            None => Ok(v),
        }
    }

    /// Column `index` as a timestamp (µs, within `TIMESTAMP_RANGE_US`).
    pub fn timestamp(&self, index: usize) -> Result<i64> {
        let t: i64 = self.get(index)?;
        if TIMESTAMP_RANGE_US.contains(&t) {
            Ok(t)
        } else {
            Err(OxfordError::Parse {
                path: self.path.to_owned(),
                line: self.line,
                column: index + 1,
                name: self.columns.get(index).copied().unwrap_or("?"),
                text: t.to_string(),
                reason: "timestamp outside 1970–2100".into(),
            })
        }
    }

    /// Column `index` as text.
    pub fn text(&self, index: usize) -> String {
        self.record.get(index).unwrap_or("").trim().to_owned()
    }
}

/// Reads every record of `path`, checking the header, the column count of
/// every line, every field and strictly growing timestamps.
pub fn read_csv<R: CsvRecord>(path: &Path) -> Result<Vec<R>> {
    let file = std::fs::File::open(path).map_err(|e| OxfordError::io(path, e))?;
    parse_csv(std::io::BufReader::new(file), path)
}

/// [`read_csv`] on any reader (e.g. bytes in memory); `path` names it in errors.
pub fn parse_csv<R: CsvRecord>(data: impl std::io::Read, path: &Path) -> Result<Vec<R>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(data);
    let mut records = reader.records();
    let header = match records.next() {
        Some(h) => h.map_err(|e| csv_error(path, e))?,
        None => csv::StringRecord::new(),
    };
    let found: Vec<&str> = header.iter().map(str::trim).collect();
    if found != R::COLUMNS {
        return Err(OxfordError::Header {
            path: path.to_owned(),
            expected: R::COLUMNS.join(","),
            found: found.join(","),
        });
    }
    let mut out: Vec<R> = Vec::new();
    for record in records {
        let record = record.map_err(|e| csv_error(path, e))?;
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != R::COLUMNS.len() {
            return Err(OxfordError::ColumnCount {
                path: path.to_owned(),
                line,
                expected: R::COLUMNS.len(),
                found: record.len(),
            });
        }
        let fields = Fields {
            path,
            line,
            record: &record,
            columns: R::COLUMNS,
        };
        let r = R::parse(&fields)?;
        if let Some(prev) = out.last() {
            if r.timestamp() <= prev.timestamp() {
                return Err(OxfordError::NonMonotonic {
                    path: path.to_owned(),
                    what: "line",
                    row: line as usize,
                    timestamp: r.timestamp(),
                    previous: prev.timestamp(),
                });
            }
        }
        out.push(r);
    }
    Ok(out)
}

/// Writes `records` with the dataset's header.
pub fn write_csv<R: CsvRecord>(path: &Path, records: &[R]) -> Result<()> {
    let io = |e: csv::Error| csv_error(path, e);
    let mut writer = csv::Writer::from_path(path).map_err(io)?;
    writer.write_record(R::COLUMNS).map_err(io)?;
    for r in records {
        writer.write_record(r.fields()).map_err(io)?;
    }
    writer.flush().map_err(|e| OxfordError::io(path, e))
}

fn csv_error(path: &Path, e: csv::Error) -> OxfordError {
    match e.into_kind() {
        csv::ErrorKind::Io(source) => OxfordError::io(path, source),
        other => OxfordError::Csv {
            path: path.to_owned(),
            message: format!("{other:?}"),
        },
    }
}
