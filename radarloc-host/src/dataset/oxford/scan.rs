//! Radar scan PNGs: 400 rows (azimuths) × (11 + 3768) columns, 8-bit grey.
//! Per row: bytes 0–7 timestamp (i64 LE, UNIX µs), 8–9 encoder angle (u16 LE,
//! of 5600), 10 valid flag (255 = measured), 11.. power per range bin.

use std::io::Cursor;
use std::path::Path;

use radarloc_core::polar::{AzimuthRow, PolarScan};
use radarloc_core::{ScanGeometry, ROW_META_BYTES};

use super::error::{OxfordError, Result};

/// One radar turn in the dataset's raw row layout (what the PNG holds).
#[derive(Clone, Debug, PartialEq)]
pub struct RadarScan {
    geometry: ScanGeometry,
    raw: Vec<u8>,
}

/// The parts of one azimuth row, for building scans.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowMeta {
    /// Capture time, UNIX µs.
    pub timestamp_us: i64,
    /// Encoder angle.
    pub encoder: u16,
    /// Valid flag byte (255 = measured).
    pub valid_flag: u8,
}

impl RadarScan {
    /// Wraps raw rows (`geometry.scan_bytes()` bytes).
    pub fn from_raw(raw: Vec<u8>, geometry: ScanGeometry) -> Result<Self, radarloc_core::Error> {
        PolarScan::new_checked(&raw, geometry)?;
        Ok(Self { geometry, raw })
    }

    /// Builds a scan from per-row metadata and a `azimuths × range_bins` power image.
    pub fn from_parts(
        geometry: ScanGeometry,
        meta: &[RowMeta],
        power: &[u8],
    ) -> Result<Self, radarloc_core::Error> {
        let bins = usize::from(geometry.range_bins);
        if meta.len() != usize::from(geometry.azimuths) || power.len() != meta.len() * bins {
            return Err(radarloc_core::Error::ScanLength {
                expected: geometry.scan_bytes(),
                actual: meta.len() * ROW_META_BYTES + power.len(),
            });
        }
        let mut raw = Vec::with_capacity(geometry.scan_bytes());
        for (m, p) in meta.iter().zip(power.chunks_exact(bins)) {
            raw.extend_from_slice(&m.timestamp_us.to_le_bytes());
            raw.extend_from_slice(&m.encoder.to_le_bytes());
            raw.push(m.valid_flag);
            raw.extend_from_slice(p);
        }
        Self::from_raw(raw, geometry)
    }

    /// The geometry.
    pub fn geometry(&self) -> &ScanGeometry {
        &self.geometry
    }

    /// The raw rows.
    pub fn raw(&self) -> &[u8] {
        &self.raw
    }

    /// A borrowed core view.
    pub fn polar(&self) -> PolarScan<'_> {
        match PolarScan::new_checked(&self.raw, self.geometry) {
            Ok(scan) => scan,
            Err(e) => unreachable!("raw rows checked at construction: {e}"),
        }
    }

    /// Row `k`.
    pub fn row(&self, k: u16) -> Option<AzimuthRow<'_>> {
        self.raw
            .chunks_exact(self.geometry.row_bytes())
            .nth(usize::from(k))
            .and_then(|r| AzimuthRow::parse(r, &self.geometry).ok())
    }

    /// Iterates the rows.
    pub fn rows(&self) -> impl Iterator<Item = AzimuthRow<'_>> {
        self.raw
            .chunks_exact(self.geometry.row_bytes())
            .filter_map(|r| AzimuthRow::parse(r, &self.geometry).ok())
    }

    /// Timestamp of the first row: the scan's name in the dataset.
    pub fn timestamp_us(&self) -> i64 {
        self.row(0).map_or(0, |r| r.timestamp_us)
    }

    /// Reads a scan PNG of `geometry`.
    pub fn read_png(path: &Path, geometry: ScanGeometry) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| OxfordError::io(path, e))?;
        Self::decode_png(&bytes, path, geometry)
    }

    /// Decodes a scan PNG held in memory; `path` names it in errors.
    pub fn decode_png(bytes: &[u8], path: &Path, geometry: ScanGeometry) -> Result<Self> {
        let png_err = |e: png::DecodingError| OxfordError::Png {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let mut decoder = png::Decoder::new(Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::IDENTITY);
        let mut reader = decoder.read_info().map_err(png_err)?;
        let info = reader.info();
        let (width, height) = (info.width, info.height);
        if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Eight {
            return Err(OxfordError::PixelFormat {
                path: path.to_owned(),
                color: format!("{:?}", info.color_type),
                bit_depth: info.bit_depth as u8,
            });
        }
        let (expected_width, expected_height) =
            (geometry.row_bytes() as u32, u32::from(geometry.azimuths));
        if (width, height) != (expected_width, expected_height) {
            return Err(OxfordError::ImageSize {
                path: path.to_owned(),
                width,
                height,
                expected_width,
                expected_height,
            });
        }
        let mut raw = vec![0; geometry.scan_bytes()];
        reader.next_frame(&mut raw).map_err(png_err)?;
        check_rows(&raw, path, &geometry)?;
        check_name(&raw, path)?;
        Self::from_raw(raw, geometry).map_err(|e| OxfordError::Scan {
            path: path.to_owned(),
            message: e.to_string(),
        })
    }

    /// Encodes the scan as the dataset's PNG.
    pub fn encode_png(&self) -> Vec<u8> {
        let (w, h) = (
            self.geometry.row_bytes() as u32,
            u32::from(self.geometry.azimuths),
        );
        // The raw length is checked at construction, so encoding cannot fail.
        encode_grey(&self.raw, w, h).unwrap_or_default()
    }

    /// The scan as PNG bytes with a chosen compression (the simulator
    /// writes large datasets with a fast one).
    pub fn encode_png_with(&self, compression: png::Compression) -> Vec<u8> {
        let (w, h) = (
            self.geometry.row_bytes() as u32,
            u32::from(self.geometry.azimuths),
        );
        encode_grey_with(&self.raw, w, h, compression).unwrap_or_default()
    }

    /// Writes the scan PNG.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.encode_png()).map_err(|e| OxfordError::io(path, e))
    }
}

/// A file named `<timestamp>.png`, as the dataset names scans, must carry
/// that timestamp in its first row (other names are not checked).
fn check_name(raw: &[u8], path: &Path) -> Result<()> {
    let Some(named) = path
        .file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.parse::<i64>().ok())
    else {
        return Ok(());
    };
    let first_row = raw
        .get(..8)
        .and_then(|b| <[u8; 8]>::try_from(b).ok())
        .map_or(named, i64::from_le_bytes);
    if first_row != named {
        return Err(OxfordError::NameMismatch {
            path: path.to_owned(),
            named,
            first_row,
        });
    }
    Ok(())
}

/// Encoder angles in range, row timestamps non-decreasing.
fn check_rows(raw: &[u8], path: &Path, geometry: &ScanGeometry) -> Result<()> {
    let mut previous = i64::MIN;
    for (row, bytes) in raw.chunks_exact(geometry.row_bytes()).enumerate() {
        let r = AzimuthRow::parse(bytes, geometry).map_err(|e| OxfordError::Scan {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        if r.encoder >= geometry.encoder_size {
            return Err(OxfordError::EncoderRange {
                path: path.to_owned(),
                row,
                value: r.encoder,
                encoder_size: geometry.encoder_size,
            });
        }
        if r.timestamp_us < previous {
            return Err(OxfordError::NonMonotonic {
                path: path.to_owned(),
                what: "row",
                row,
                timestamp: r.timestamp_us,
                previous,
            });
        }
        previous = r.timestamp_us;
    }
    Ok(())
}

/// An 8-bit greyscale PNG of `width × height` bytes (fails only if
/// `pixels` is not `width·height` bytes).
pub fn encode_grey(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    encode_grey_with(pixels, width, height, png::Compression::High)
}

/// [`encode_grey`] with a chosen compression level.
pub fn encode_grey_with(
    pixels: &[u8],
    width: u32,
    height: u32,
    compression: png::Compression,
) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(compression);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(pixels)?;
    writer.finish()?;
    Ok(out)
}

/// An 8-bit grey picture, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GreyImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width · height` bytes.
    pub pixels: Vec<u8>,
}

/// Reads a greyscale PNG of any bit depth (16-bit samples keep their high
/// byte, low depths are expanded to 8 bits).
pub fn read_grey_png(path: &Path) -> Result<GreyImage> {
    let png_err = |e: png::DecodingError| OxfordError::Png {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(|e| OxfordError::io(path, e))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(png_err)?;
    let Some(size) = reader.output_buffer_size() else {
        return Err(OxfordError::Png {
            path: path.to_owned(),
            message: "image too large".into(),
        });
    };
    let mut pixels = vec![0; size];
    let info = reader.next_frame(&mut pixels).map_err(png_err)?;
    if info.color_type != png::ColorType::Grayscale {
        return Err(OxfordError::PixelFormat {
            path: path.to_owned(),
            color: format!("{:?}", info.color_type),
            bit_depth: info.bit_depth as u8,
        });
    }
    pixels.truncate(info.buffer_size());
    Ok(GreyImage {
        width: info.width,
        height: info.height,
        pixels,
    })
}

/// Writes an 8-bit greyscale PNG file.
pub fn write_grey_png(path: &Path, pixels: &[u8], width: u32, height: u32) -> Result<()> {
    let bytes = encode_grey(pixels, width, height).map_err(|e| OxfordError::Png {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    std::fs::write(path, bytes).map_err(|e| OxfordError::io(path, e))
}
