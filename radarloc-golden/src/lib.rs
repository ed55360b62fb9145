//! The golden-vector format of RadarLoc's on-target conformance, in one
//! place: the host writes it (`radarloc_host::tools::golden`, `radarloc
//! golden`), the firmware (`tests/firmware`) and the C test read it.
//! `no_std`, no dependencies, no panics: the readers check the header and
//! the length, and every accessor returns `None` out of range.
//!
//! # Files
//!
//! All integers little-endian.
//!
//! `scans.bin`: the scans as the radar delivers them, each row cut after the
//! last range bin the model's lookup table reads (the firmware pads the rest
//! with zeros; `radarloc_host::tools::golden::make` checks that this
//! changes no output bit):
//!
//! | bytes | field |
//! | --- | --- |
//! | 4 | magic `RLSC` |
//! | 2 | version (2) |
//! | 2 | scans `S` |
//! | 2 | azimuths `A` per scan |
//! | 2 | range bins `R` of a full row |
//! | 2 | stored bins `K ≤ R` per row |
//! | 2 | reserved (0) |
//! | `S·A·(11 + K)` | rows: i64 timestamp µs, u16 encoder, u8 valid flag, `K` power bytes |
//!
//! `golden.bin`:
//!
//! | bytes | field |
//! | --- | --- |
//! | 4 | magic `RLGV` |
//! | 2 | version (2) |
//! | 2 | scans `S` |
//! | 2 | ops `N` per scan |
//! | 2 | reserved (0) |
//! | 4 | the blob's own CRC-32 (its last 4 bytes: the CRC of everything before them) |
//! | `S·(4·N + 4·16)` | per scan: `N` layer CRC-32s (int8 bytes, or f32 LE bytes of a last layer), then 16 words: the f32 bit patterns of p_norm (3), log q (3), translation (3), q as w, x, y, z (4); the pose filter's digest and status word after this scan (below); a zero word |
//!
//! The pose filter (version 2): one `radarloc_core::filter::PoseFilter`
//! runs over the scans in order, configured with the blob's calibrated fix
//! noise (or [`FILTER_FALLBACK_NOISE`] if it has none): before every scan
//! but the first it predicts by [`FILTER_ODOMETRY`] with covariance
//! [`FILTER_Q`], then it updates with the scan's pose. Word 13 is
//! [`filter_digest`] of its 17 state words (`PoseFilter::bits`), word 14
//! the status word among them (status | consecutive rejections << 16).
#![no_std]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

/// Magic of `scans.bin`.
pub const SCANS_MAGIC: [u8; 4] = *b"RLSC";
/// Magic of `golden.bin`.
pub const GOLDEN_MAGIC: [u8; 4] = *b"RLGV";
/// Version of both files.
pub const VERSION: u16 = 2;
/// The odometry between golden scans: forward m, right m, yaw rad.
pub const FILTER_ODOMETRY: [f32; 3] = [0.4, 0.01, 0.002];
/// Its covariance, row-major.
pub const FILTER_Q: [f32; 9] = [1e-3, 0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0, 1e-6];
/// Fix noise (along m, across m, yaw rad) for a blob without one.
pub const FILTER_FALLBACK_NOISE: [f32; 3] = [4.0, 2.0, 0.02];
/// Pose word holding the filter digest.
pub const FILTER_DIGEST_WORD: usize = 13;
/// Pose word holding the filter status word.
pub const FILTER_STATUS_WORD: usize = 14;

/// CRC-32 (zlib's) of `words` as little-endian bytes: the filter state's
/// digest.
pub fn filter_digest(words: &[u32]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for w in words {
        for b in w.to_le_bytes() {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
    }
    !crc
}
/// Bytes of either file's header.
pub const HEADER_BYTES: usize = 16;
/// Meta bytes before the power of a row: i64 timestamp, u16 encoder, u8 valid.
pub const ROW_META: usize = 11;
/// Pose words per scan in `golden.bin`.
pub const POSE_WORDS: usize = 16;

/// Why the vectors are unusable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum VectorError {
    /// Wrong magic or version.
    Header,
    /// Not the length its header says.
    Truncated,
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(
        b.get(at..at.checked_add(2)?)?.try_into().ok()?,
    ))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

/// The header of `scans.bin` (`stored_bins ≤ range_bins` bins kept per row).
pub fn scans_header(
    scans: u16,
    azimuths: u16,
    range_bins: u16,
    stored_bins: u16,
) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    let words = [VERSION, scans, azimuths, range_bins, stored_bins, 0];
    h[..4].copy_from_slice(&SCANS_MAGIC);
    for (dst, w) in h[4..].chunks_exact_mut(2).zip(words) {
        dst.copy_from_slice(&w.to_le_bytes());
    }
    h
}

/// The header of `golden.bin` for `ops` layers a scan and the blob whose
/// own CRC-32 is `blob_crc`.
pub fn golden_header(scans: u16, ops: u16, blob_crc: u32) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    h[..4].copy_from_slice(&GOLDEN_MAGIC);
    for (dst, w) in h[4..12].chunks_exact_mut(2).zip([VERSION, scans, ops, 0]) {
        dst.copy_from_slice(&w.to_le_bytes());
    }
    h[12..].copy_from_slice(&blob_crc.to_le_bytes());
    h
}

/// The scans, rows cut after `stored_bins`.
#[derive(Clone, Copy, Debug)]
pub struct Scans<'a> {
    data: &'a [u8],
    /// Scans.
    pub count: usize,
    /// Rows per scan.
    pub azimuths: usize,
    /// Bins of a full row.
    pub range_bins: usize,
    /// Bins stored per row.
    pub stored_bins: usize,
}

impl<'a> Scans<'a> {
    /// Checks the header and the length.
    pub fn parse(data: &'a [u8]) -> Result<Self, VectorError> {
        if data.get(0..4) != Some(&SCANS_MAGIC[..]) || u16_at(data, 4) != Some(VERSION) {
            return Err(VectorError::Header);
        }
        let field = |at| {
            u16_at(data, at)
                .map(usize::from)
                .ok_or(VectorError::Truncated)
        };
        let s = Self {
            data,
            count: field(6)?,
            azimuths: field(8)?,
            range_bins: field(10)?,
            stored_bins: field(12)?,
        };
        let body = s
            .count
            .checked_mul(s.azimuths)
            .and_then(|n| n.checked_mul(s.row_len()))
            .and_then(|n| n.checked_add(HEADER_BYTES));
        if s.stored_bins > s.range_bins || body != Some(data.len()) {
            return Err(VectorError::Truncated);
        }
        Ok(s)
    }

    /// Bytes of one stored row.
    pub const fn row_len(&self) -> usize {
        ROW_META + self.stored_bins
    }

    /// Row `k` of scan `s`, cut.
    pub fn row(&self, s: usize, k: usize) -> Option<&'a [u8]> {
        let at = s
            .checked_mul(self.azimuths)?
            .checked_add(k)?
            .checked_mul(self.row_len())?
            .checked_add(HEADER_BYTES)?;
        self.data.get(at..at.checked_add(self.row_len())?)
    }
}

/// Expected layer checksums and pose bits.
#[derive(Clone, Copy, Debug)]
pub struct Golden<'a> {
    data: &'a [u8],
    /// Scans.
    pub count: usize,
    /// Ops per scan.
    pub ops: usize,
    /// The own CRC-32 (last four bytes) of the blob the vectors were made with.
    pub blob_crc: u32,
}

impl<'a> Golden<'a> {
    /// Checks the header and the length.
    pub fn parse(data: &'a [u8]) -> Result<Self, VectorError> {
        if data.get(0..4) != Some(&GOLDEN_MAGIC[..]) || u16_at(data, 4) != Some(VERSION) {
            return Err(VectorError::Header);
        }
        let g = Self {
            data,
            count: u16_at(data, 6).ok_or(VectorError::Truncated)?.into(),
            ops: u16_at(data, 8).ok_or(VectorError::Truncated)?.into(),
            blob_crc: u32_at(data, 12).ok_or(VectorError::Truncated)?,
        };
        if data.len() != HEADER_BYTES + g.count * g.scan_len() {
            return Err(VectorError::Truncated);
        }
        Ok(g)
    }

    const fn scan_len(&self) -> usize {
        4 * (self.ops + POSE_WORDS)
    }

    fn word(&self, s: usize, w: usize) -> Option<u32> {
        let at = s
            .checked_mul(self.scan_len())?
            .checked_add(w.checked_mul(4)?)?
            .checked_add(HEADER_BYTES)?;
        u32_at(self.data, at)
    }

    /// CRC-32 of op `op`'s output on scan `s`.
    pub fn layer(&self, s: usize, op: usize) -> Option<u32> {
        if op >= self.ops {
            return None;
        }
        self.word(s, op)
    }

    /// Pose word `w` of scan `s`: p_norm (3), log q (3), translation (3), q (4), zeros.
    pub fn pose_word(&self, s: usize, w: usize) -> Option<u32> {
        if w >= POSE_WORDS {
            return None;
        }
        self.word(s, self.ops + w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_are_what_the_readers_accept() {
        let mut scans = [0u8; HEADER_BYTES + 2 * 3 * (ROW_META + 5)];
        scans[..HEADER_BYTES].copy_from_slice(&scans_header(2, 3, 9, 5));
        scans[HEADER_BYTES] = 7;
        let s = Scans::parse(&scans).unwrap();
        assert_eq!(
            (s.count, s.azimuths, s.range_bins, s.stored_bins),
            (2, 3, 9, 5)
        );
        assert_eq!(s.row(0, 0).map(|r| r[0]), Some(7));
        assert!(s.row(2, 0).is_none());
        assert_eq!(
            Scans::parse(&scans[..scans.len() - 1]).unwrap_err(),
            VectorError::Truncated
        );
        let mut golden = [0u8; HEADER_BYTES + 4 * (3 + POSE_WORDS)];
        golden[..HEADER_BYTES].copy_from_slice(&golden_header(1, 3, 0xdead_beef));
        golden[HEADER_BYTES + 4 * 3] = 1;
        let g = Golden::parse(&golden).unwrap();
        assert_eq!((g.count, g.ops, g.blob_crc), (1, 3, 0xdead_beef));
        assert_eq!(g.pose_word(0, 0), Some(1));
        assert_eq!(g.layer(0, 3), None);
        assert_eq!(g.pose_word(0, POSE_WORDS), None);
        golden[4] = 1;
        assert_eq!(Golden::parse(&golden).unwrap_err(), VectorError::Header);
    }

    #[test]
    fn filter_digest_is_zlibs_crc32() {
        // CRC-32 of the bytes "1234" (0x34333231 LE) is 0x9BE3E0A3.
        assert_eq!(filter_digest(&[0x3433_3231]), 0x9BE3_E0A3);
        assert_eq!(filter_digest(&[]), 0);
    }
}
