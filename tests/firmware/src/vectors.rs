//! Readers of `scans.bin` and `golden.bin` (format: `radarloc_host::tools::golden`).

/// Why the linked vectors are unusable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorError {
    /// Wrong magic or version.
    Header,
    /// Shorter than its header says.
    Truncated,
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes([*b.get(at)?, *b.get(at + 1)?]))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let w = b.get(at..at + 4)?;
    Some(u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
}

/// Meta bytes before the power of a row: i64 timestamp, u16 encoder, u8 valid.
pub const ROW_META: usize = 11;

/// The scans, rows cut after `stored_bins`.
#[derive(Clone, Copy, Debug)]
pub struct Scans {
    data: &'static [u8],
    /// Scans.
    pub count: usize,
    /// Rows per scan.
    pub azimuths: usize,
    /// Bins of a full row.
    pub range_bins: usize,
    /// Bins stored per row.
    pub stored_bins: usize,
}

impl Scans {
    /// Checks the header and the length.
    pub fn parse(data: &'static [u8]) -> Result<Self, VectorError> {
        if data.get(0..4) != Some(b"RLSC") || u16_at(data, 4) != Some(1) {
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
        if s.stored_bins > s.range_bins || data.len() != 16 + s.count * s.azimuths * s.row_len() {
            return Err(VectorError::Truncated);
        }
        Ok(s)
    }

    /// Bytes of one stored row.
    pub const fn row_len(&self) -> usize {
        ROW_META + self.stored_bins
    }

    /// Row `k` of scan `s`, cut.
    pub fn row(&self, s: usize, k: usize) -> Option<&'static [u8]> {
        let at = 16 + (s * self.azimuths + k) * self.row_len();
        self.data.get(at..at + self.row_len())
    }
}

/// Expected layer checksums and pose bits.
#[derive(Clone, Copy, Debug)]
pub struct Golden {
    data: &'static [u8],
    /// Scans.
    pub count: usize,
    /// Ops per scan.
    pub ops: usize,
    /// The own CRC-32 (last four bytes) of the blob the vectors were made with.
    pub blob_crc: u32,
}

/// Pose words per scan.
pub const POSE_WORDS: usize = 16;

impl Golden {
    /// Checks the header and the length.
    pub fn parse(data: &'static [u8]) -> Result<Self, VectorError> {
        if data.get(0..4) != Some(b"RLGV") || u16_at(data, 4) != Some(1) {
            return Err(VectorError::Header);
        }
        let g = Self {
            data,
            count: u16_at(data, 6).ok_or(VectorError::Truncated)?.into(),
            ops: u16_at(data, 8).ok_or(VectorError::Truncated)?.into(),
            blob_crc: u32_at(data, 12).ok_or(VectorError::Truncated)?,
        };
        if data.len() != 16 + g.count * g.scan_len() {
            return Err(VectorError::Truncated);
        }
        Ok(g)
    }

    const fn scan_len(&self) -> usize {
        4 * (self.ops + POSE_WORDS)
    }

    /// CRC-32 of op `op`'s output on scan `s`.
    pub fn layer(&self, s: usize, op: usize) -> Option<u32> {
        u32_at(self.data, 16 + s * self.scan_len() + 4 * op)
    }

    /// Pose word `w` of scan `s`: p_norm (3), log q (3), translation (3), q (4), zeros.
    pub fn pose_word(&self, s: usize, w: usize) -> Option<u32> {
        u32_at(self.data, 16 + s * self.scan_len() + 4 * (self.ops + w))
    }
}
