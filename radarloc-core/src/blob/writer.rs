//! Writing a blob: the inverse of [`Blob::parse`](super::Blob::parse),
//! into a caller-owned buffer.
//!
//! ```text
//! magic "RLMB" | version u16 | flags u16 = 0 | blob length u32 | header length u32
//! postcard header | zeros to the next multiple of 16
//! payload (header.payload_len bytes) | CRC-32 of everything before it
//! ```
//!
//! The header's byte fields (configuration, buffer and tensor tables) are
//! the caller's; [`buffer_len`] says how many bytes [`emit`] writes.

use postcard::ser_flavors::Size;

use super::crc::Crc32;
use super::format::{BlobHeader, CRC_BYTES, MAGIC, PAYLOAD_ALIGN, PREFIX_BYTES, VERSION};
use crate::error::Error;

/// Where the parts of a blob go.
#[derive(Clone, Copy, Debug)]
struct Layout {
    header_len: usize,
    payload_start: usize,
    total: usize,
}

fn layout(header: &BlobHeader<'_>) -> Result<Layout, Error> {
    // Serializing into the `Size` flavor only counts bytes; it cannot fail.
    let header_len = postcard::serialize_with_flavor(header, Size::default())
        .map_err(|_| Error::HeaderLength)?;
    let payload_start = PREFIX_BYTES
        .checked_add(header_len)
        .and_then(|n| n.checked_next_multiple_of(PAYLOAD_ALIGN))
        .ok_or(Error::HeaderLength)?;
    let total = payload_start
        .checked_add(header.payload_len as usize)
        .and_then(|n| n.checked_add(CRC_BYTES))
        .ok_or(Error::PayloadLength)?;
    // The prefix stores both lengths as u32.
    if u32::try_from(total).is_err() {
        return Err(Error::PayloadLength);
    }
    Ok(Layout {
        header_len,
        payload_start,
        total,
    })
}

/// Bytes the blob of `header` takes: prefix, header, padding, payload
/// (`header.payload_len` bytes) and CRC.
pub fn buffer_len(header: &BlobHeader<'_>) -> Result<usize, Error> {
    layout(header).map(|l| l.total)
}

/// Writes the blob of `header` and `payload` to the start of `out` and
/// returns its length ([`buffer_len`]).
///
/// Errors: [`Error::PayloadLength`] if `payload` is not
/// `header.payload_len` bytes; [`Error::BufferLength`] if `out` is shorter
/// than the blob (nothing is written then).
pub fn emit(header: &BlobHeader<'_>, payload: &[u8], out: &mut [u8]) -> Result<usize, Error> {
    if payload.len() != header.payload_len as usize {
        return Err(Error::PayloadLength);
    }
    let l = layout(header)?;
    let actual = out.len();
    let blob = out.get_mut(..l.total).ok_or(Error::BufferLength {
        expected: l.total,
        actual,
    })?;
    // Every split below is within `blob` by construction of `layout`;
    // the checked forms keep even a wrong `layout` from panicking.
    let bad = Error::HeaderLength;
    let (prefix, rest) = blob.split_at_mut_checked(PREFIX_BYTES).ok_or(bad)?;
    let (header_area, rest) = rest
        .split_at_mut_checked(l.payload_start - PREFIX_BYTES)
        .ok_or(bad)?;
    let (payload_area, crc_area) = rest.split_at_mut_checked(payload.len()).ok_or(bad)?;
    let (header_bytes, padding) = header_area.split_at_mut_checked(l.header_len).ok_or(bad)?;
    // `layout` checked that both lengths fit in u32.
    let [v0, v1] = VERSION.to_le_bytes();
    let [t0, t1, t2, t3] = (l.total as u32).to_le_bytes();
    let [h0, h1, h2, h3] = (l.header_len as u32).to_le_bytes();
    let [m0, m1, m2, m3] = MAGIC;
    prefix.copy_from_slice(&[m0, m1, m2, m3, v0, v1, 0, 0, t0, t1, t2, t3, h0, h1, h2, h3]);
    postcard::to_slice(header, header_bytes).map_err(|_| bad)?;
    padding.fill(0);
    payload_area.copy_from_slice(payload);
    let mut crc = Crc32::new();
    crc.update(prefix);
    crc.update(header_area);
    crc.update(payload_area);
    crc_area.copy_from_slice(&crc.finish().to_le_bytes());
    Ok(l.total)
}

/// [`emit`] into a new `Vec` of exactly the blob's length (feature `alloc`).
#[cfg(feature = "alloc")]
pub fn to_vec(header: &BlobHeader<'_>, payload: &[u8]) -> Result<alloc::vec::Vec<u8>, Error> {
    let mut out = alloc::vec![0; buffer_len(header)?];
    emit(header, payload, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blob::format::ScanRecord;
    use crate::blob::Blob;
    use crate::geometry::ScanGeometry;

    fn header(payload_len: u32) -> BlobHeader<'static> {
        BlobHeader {
            config_fingerprint: 0x0123_4567_89ab_cdef,
            config: &[1, 2, 3],
            scan: ScanRecord::from(ScanGeometry::CTS350X),
            grid_width: 64,
            grid_resolution_m: 1.5,
            translation_mean: [1.0, 2.0, 3.0],
            translation_std: [4.0, 5.0, 6.0],
            fix_noise: [3.0, 1.5, 0.01],
            buffers: &[7; 16],
            tensors: &[],
            payload_len,
        }
    }

    #[test]
    fn emit_is_what_parse_reads() {
        let payload = [0x5a_u8; 32];
        let h = header(32);
        let n = buffer_len(&h).unwrap();
        let mut out = [0xff_u8; 512];
        assert_eq!(emit(&h, &payload, &mut out), Ok(n));
        let blob = Blob::parse(&out[..n]).unwrap();
        assert_eq!(blob.header, h);
        assert_eq!(blob.payload, &payload);
        assert_eq!(out[n], 0xff, "nothing written past the blob");
        assert_eq!((n - CRC_BYTES - payload.len()) % PAYLOAD_ALIGN, 0);
    }

    #[test]
    fn short_buffers_and_wrong_payloads_are_refused_untouched() {
        let payload = [1_u8; 16];
        let h = header(16);
        let n = buffer_len(&h).unwrap();
        let mut out = [0xee_u8; 512];
        assert_eq!(
            emit(&h, &payload, &mut out[..n - 1]),
            Err(Error::BufferLength {
                expected: n,
                actual: n - 1
            })
        );
        assert!(out.iter().all(|&b| b == 0xee));
        assert_eq!(
            emit(&h, &payload[..15], &mut out),
            Err(Error::PayloadLength)
        );
        assert_eq!(
            emit(&header(u32::MAX), &[], &mut out),
            Err(Error::PayloadLength)
        );
    }
}
