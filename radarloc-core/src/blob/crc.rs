//! CRC-32 (ISO-HDLC, the zlib/PNG one: reflected polynomial 0xEDB88320,
//! initial and final XOR 0xFFFFFFFF), table-driven, table built at compile time.

#[allow(clippy::indexing_slicing)] // evaluated at compile time, i < 256
const TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-32 of `data`.
pub fn crc32(data: &[u8]) -> u32 {
    let mut c = Crc32::new();
    c.update(data);
    c.finish()
}

/// CRC-32 over data that arrives in pieces (e.g. f32 outputs serialized
/// one value at a time); `finish` equals [`crc32`] of the concatenation.
#[derive(Clone, Copy, Debug)]
pub struct Crc32(u32);

impl Crc32 {
    /// An empty CRC.
    pub const fn new() -> Self {
        Self(0xFFFF_FFFF)
    }

    /// Adds `data`.
    // The one index below is a u8 into a 256-entry table: it cannot fail.
    #[allow(clippy::indexing_slicing)]
    pub fn update(&mut self, data: &[u8]) {
        // A slice pattern and an array index by a u8 (which cannot be out
        // of bounds: the table has 256 entries) instead of an iterator and
        // `get`: no function call per byte, which makes a whole blob's CRC
        // 12 times faster under Miri (275 KB under Tree Borrows: 70 s → 6 s),
        // where the C API tests validate blobs.
        let mut rest = data;
        while let [b, tail @ ..] = rest {
            self.0 = TABLE[(self.0 as u8 ^ *b) as usize] ^ (self.0 >> 8);
            rest = tail;
        }
    }

    /// The CRC of everything added.
    pub const fn finish(&self) -> u32 {
        !self.0
    }
}

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn check_value() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(super::crc32(b"123456789"), 0xCBF4_3926);
        let mut c = super::Crc32::new();
        c.update(b"1234");
        c.update(b"56789");
        assert_eq!(c.finish(), 0xCBF4_3926);
        assert_eq!(super::crc32(b""), 0);
    }
}
