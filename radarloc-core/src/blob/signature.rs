//! Signed blobs: who made a model and that it only moves forward.
//!
//! A signed blob is format version 4: a version-3 blob (same prefix,
//! header, payload and CRC; flags = [`FLAG_SIGNED`]) followed by a
//! [`TRAILER_BYTES`]-byte signature trailer, counted in the prefix's blob
//! length. The trailer (little-endian):
//!
//! | offset | bytes | field |
//! | --- | --- | --- |
//! | 0 | 4 | magic `RLSG` |
//! | 4 | 2 | trailer format, u16 = 1 |
//! | 6 | 2 | algorithm, u16 = 1 (Ed25519) |
//! | 8 | 4 | model version, u32 (monotonic; the firmware's minimum refuses rollback) |
//! | 12 | 4 | reserved, 0 |
//! | 16 | 32 | model identity: SHA-256 of every byte before the trailer (prefix, header, payload, CRC) |
//! | 48 | 16 | key id: the first 16 bytes of SHA-256 of the signer's public key |
//! | 64 | 64 | Ed25519 signature over trailer bytes 0..64 |
//!
//! As MCUboot signs an image hash, the signature covers the identity, so
//! the 270 KB model is hashed once. [`Verifier::verify`] runs before any
//! other part of the blob is trusted, in this order: prefix (magic,
//! version, flags, length) → an unsigned blob where one is required is
//! [`Error::SignatureRequired`] → trailer layout ([`Error::BadTrailer`]) →
//! key id among the pinned keys ([`Error::UnknownKey`]) → signature over
//! the trailer ([`Error::BadSignature`]) → the model version against the
//! minimum ([`Error::VersionBelowMinimum`]) → the identity against the
//! bytes ([`Error::DigestMismatch`]). Only then does [`super::Blob::parse`]
//! read the header.
//!
//! Ed25519 rather than ECDSA P-256: deterministic signatures (no nonce to
//! get wrong on the signing server), small keys and signatures, a
//! constant-time verifier without big-integer code, and MCUboot supports
//! it. The implementation is `ed25519-dalek` (no_std, no alloc, no
//! precomputed tables: 2 KiB of stack, no 30 KiB table in flash) with
//! its strict verification (non-canonical and small-order keys and `R`
//! refused), the hashes RustCrypto's `sha2`. Of all the Ed25519 crates
//! tried (`ed25519-compact`, `salty`, `ed25519-dalek`), it is the one
//! whose verification keeps a single bounds check the optimizer cannot
//! remove (its NAF table lookup; ARCHITECTURE.md, *No panics*).

use ed25519_dalek::{Signature, Signer, SigningKey, VerifyingKey};
use sha2::{Digest, Sha256};

use super::format::{CRC_BYTES, MAGIC, PREFIX_BYTES, VERSION};
use crate::error::Error;

/// Format version of a signed blob.
pub const VERSION_SIGNED: u16 = 4;
/// The prefix flag a signed blob carries (the only flag there is).
pub const FLAG_SIGNED: u16 = 1;
/// Bytes of the signature trailer.
pub const TRAILER_BYTES: usize = 128;
/// First four bytes of the trailer.
pub const TRAILER_MAGIC: [u8; 4] = *b"RLSG";
/// The trailer layout this crate reads and writes.
pub const TRAILER_FORMAT: u16 = 1;
/// Algorithm code of Ed25519.
pub const ALGORITHM_ED25519: u16 = 1;
/// Bytes of the signed part of the trailer.
pub const SIGNED_TRAILER_BYTES: usize = 64;
/// Bytes of a key id.
pub const KEY_ID_BYTES: usize = 16;

/// A public key the firmware trusts: Ed25519, 32 bytes (the raw key,
/// `radarloc keygen`'s `.pub.bin`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(transparent)]
pub struct PinnedKey(pub [u8; 32]);

impl PinnedKey {
    /// The key's id as a trailer names it (SHA-256 of the key, first 16 bytes).
    pub fn id(&self) -> [u8; KEY_ID_BYTES] {
        key_id(&self.0)
    }
}

/// The id of a 32-byte public key.
pub fn key_id(public_key: &[u8; 32]) -> [u8; KEY_ID_BYTES] {
    let mut id = [0u8; KEY_ID_BYTES];
    for (dst, src) in id.iter_mut().zip(sha256(public_key)) {
        *dst = src;
    }
    id
}

/// SHA-256 of `bytes`: a blob's identity is this of its bytes before the trailer.
pub fn sha256(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// What a verified blob's trailer said (`None` fields: the blob was
/// unsigned and the verifier accepted that).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Verified {
    /// The model version, if signed.
    pub model_version: Option<u32>,
    /// The model identity (SHA-256 of the blob before its trailer), if signed.
    pub model_id: Option<[u8; 32]>,
    /// Which pinned key signed it (index into the verifier's keys).
    pub key_index: Option<usize>,
}

/// The blob's signature policy: the keys it trusts (compiled into the
/// firmware, or passed by the caller), the lowest model version it takes,
/// and whether an unsigned blob is acceptable.
#[derive(Clone, Copy, Debug)]
pub struct Verifier<'k> {
    keys: &'k [PinnedKey],
    min_version: u32,
    require_signature: bool,
}

impl<'k> Verifier<'k> {
    /// A verifier that requires a signature by one of `keys` on a model of
    /// version `min_version` or later.
    pub const fn new(keys: &'k [PinnedKey], min_version: u32) -> Self {
        Self {
            keys,
            min_version,
            require_signature: true,
        }
    }

    /// The same, but unsigned (version 3) blobs pass too (a signed one is
    /// still checked in full). For development builds.
    pub const fn allowing_unsigned(mut self) -> Self {
        self.require_signature = false;
        self
    }

    /// The pinned keys.
    pub const fn keys(&self) -> &'k [PinnedKey] {
        self.keys
    }

    /// The lowest model version taken.
    pub const fn min_version(&self) -> u32 {
        self.min_version
    }

    /// Checks `blob`'s signature and version before anything else in it is
    /// trusted (the order is in the module docs). The header and payload
    /// are then still to be parsed ([`super::Blob::parse`]).
    pub fn verify(&self, blob: &[u8]) -> Result<Verified, Error> {
        let version = signed_prefix(blob)?;
        if version == VERSION {
            if self.require_signature {
                return Err(Error::SignatureRequired);
            }
            return Ok(Verified {
                model_version: None,
                model_id: None,
                key_index: None,
            });
        }
        let split = blob
            .len()
            .checked_sub(TRAILER_BYTES)
            .ok_or(Error::BadTrailer)?;
        let (body, trailer) = blob.split_at_checked(split).ok_or(Error::BadTrailer)?;
        let t = Trailer::parse(trailer)?;
        let key_index = self
            .keys
            .iter()
            .position(|k| k.id() == t.key_id)
            .ok_or(Error::UnknownKey)?;
        let key = self.keys.get(key_index).ok_or(Error::UnknownKey)?;
        let signed = trailer
            .get(..SIGNED_TRAILER_BYTES)
            .ok_or(Error::BadTrailer)?;
        VerifyingKey::from_bytes(&key.0)
            .and_then(|k| k.verify_strict(signed, &Signature::from_bytes(&t.signature)))
            .map_err(|_| Error::BadSignature)?;
        if t.model_version < self.min_version {
            return Err(Error::VersionBelowMinimum {
                found: t.model_version,
                minimum: self.min_version,
            });
        }
        if sha256(body) != t.model_id {
            return Err(Error::DigestMismatch);
        }
        Ok(Verified {
            model_version: Some(t.model_version),
            model_id: Some(t.model_id),
            key_index: Some(key_index),
        })
    }
}

/// The prefix checks a verifier needs before the trailer can be found:
/// magic, version 3 (unsigned, flags 0) or 4 (signed, flags
/// [`FLAG_SIGNED`], room for a trailer), and the declared length equal to
/// the bytes. Returns the version.
fn signed_prefix(blob: &[u8]) -> Result<u16, Error> {
    let prefix = blob.get(..PREFIX_BYTES).ok_or(Error::BlobTruncated {
        expected: PREFIX_BYTES,
        actual: blob.len(),
    })?;
    if prefix.get(..4) != Some(&MAGIC[..]) {
        return Err(Error::BadMagic);
    }
    let version = u16::from_le_bytes(chunk(prefix, 4).map_err(|_| Error::BadMagic)?);
    let flags = u16::from_le_bytes(chunk(prefix, 6).map_err(|_| Error::BadMagic)?);
    match (version, flags) {
        (VERSION, 0) | (VERSION_SIGNED, FLAG_SIGNED) => {}
        (VERSION | VERSION_SIGNED, found) => return Err(Error::UnknownFlags { found }),
        (found, _) => return Err(Error::UnsupportedVersion { found }),
    }
    let declared = u32::from_le_bytes(chunk(prefix, 8).map_err(|_| Error::BadMagic)?) as usize;
    if declared != blob.len() {
        return Err(if declared > blob.len() {
            Error::BlobTruncated {
                expected: declared,
                actual: blob.len(),
            }
        } else {
            Error::BlobTrailingBytes {
                expected: declared,
                actual: blob.len(),
            }
        });
    }
    if version == VERSION_SIGNED && blob.len() < PREFIX_BYTES + TRAILER_BYTES {
        return Err(Error::BadTrailer);
    }
    Ok(version)
}

/// The bytes a signed copy of an unsigned blob of `unsigned_len` bytes takes.
pub const fn signed_len(unsigned_len: usize) -> usize {
    unsigned_len + TRAILER_BYTES
}

/// Signs the unsigned (version 3) blob `unsigned` with the Ed25519 key of
/// `seed` (the 32-byte private seed) as model version `model_version`,
/// writing the signed (version 4) blob into `out`, which must be exactly
/// [`signed_len`] bytes. The unsigned blob is checked first
/// ([`super::Blob::parse`]); the signed one keeps its header and payload
/// byte for byte (version, flags, length and CRC change, the trailer is
/// added). Signing is deterministic (RFC 8032): the same inputs give the
/// same bytes.
pub fn sign(
    unsigned: &[u8],
    seed: &[u8; 32],
    model_version: u32,
    out: &mut [u8],
) -> Result<(), Error> {
    let parsed = super::Blob::parse(unsigned)?;
    if parsed.signed {
        return Err(Error::UnknownFlags { found: FLAG_SIGNED });
    }
    let expected = signed_len(unsigned.len());
    if out.len() != expected {
        return Err(Error::BufferLength {
            expected,
            actual: out.len(),
        });
    }
    let length = u32::try_from(expected).map_err(|_| Error::HeaderLength)?;
    let crc_at = unsigned
        .len()
        .checked_sub(CRC_BYTES)
        .ok_or(Error::HeaderLength)?;
    let (body, trailer) = out
        .split_at_mut_checked(crc_at + CRC_BYTES)
        .ok_or(Error::HeaderLength)?;
    for (dst, src) in body.iter_mut().zip(unsigned) {
        *dst = *src;
    }
    let prefix: [(usize, &[u8]); 3] = [
        (4, &VERSION_SIGNED.to_le_bytes()),
        (6, &FLAG_SIGNED.to_le_bytes()),
        (8, &length.to_le_bytes()),
    ];
    for (at, bytes) in prefix {
        for (dst, src) in body.iter_mut().skip(at).zip(bytes) {
            *dst = *src;
        }
    }
    let crc = super::crc32(body.get(..crc_at).ok_or(Error::HeaderLength)?);
    for (dst, src) in body.iter_mut().skip(crc_at).zip(crc.to_le_bytes()) {
        *dst = src;
    }
    let key = SigningKey::from_bytes(seed);
    let mut t = Trailer {
        model_version,
        model_id: sha256(body),
        key_id: key_id(key.verifying_key().as_bytes()),
        signature: [0; 64],
    };
    t.signature = key.sign(&t.signed_bytes()).to_bytes();
    for (dst, src) in trailer.iter_mut().zip(t.to_bytes()) {
        *dst = src;
    }
    Ok(())
}

/// The public key of a 32-byte private seed.
pub fn public_key(seed: &[u8; 32]) -> PinnedKey {
    PinnedKey(SigningKey::from_bytes(seed).verifying_key().to_bytes())
}

/// A parsed signature trailer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Trailer {
    /// The model version.
    pub model_version: u32,
    /// The model identity.
    pub model_id: [u8; 32],
    /// The signer's key id.
    pub key_id: [u8; KEY_ID_BYTES],
    /// The signature over the trailer's first 64 bytes.
    pub signature: [u8; 64],
}

impl Trailer {
    /// Reads a [`TRAILER_BYTES`]-byte trailer; any other length, magic,
    /// format, algorithm or a non-zero reserved word is [`Error::BadTrailer`].
    pub fn parse(t: &[u8]) -> Result<Self, Error> {
        if t.len() != TRAILER_BYTES
            || chunk::<4>(t, 0)? != TRAILER_MAGIC
            || u16::from_le_bytes(chunk(t, 4)?) != TRAILER_FORMAT
            || u16::from_le_bytes(chunk(t, 6)?) != ALGORITHM_ED25519
            || u32::from_le_bytes(chunk(t, 12)?) != 0
        {
            return Err(Error::BadTrailer);
        }
        Ok(Self {
            model_version: u32::from_le_bytes(chunk(t, 8)?),
            model_id: chunk(t, 16)?,
            key_id: chunk(t, 48)?,
            signature: chunk(t, SIGNED_TRAILER_BYTES)?,
        })
    }

    /// The trailer's signed first 64 bytes.
    pub fn signed_bytes(&self) -> [u8; SIGNED_TRAILER_BYTES] {
        let mut b = [0u8; SIGNED_TRAILER_BYTES];
        let fields: [(usize, &[u8]); 6] = [
            (0, &TRAILER_MAGIC),
            (4, &TRAILER_FORMAT.to_le_bytes()),
            (6, &ALGORITHM_ED25519.to_le_bytes()),
            (8, &self.model_version.to_le_bytes()),
            (16, &self.model_id),
            (48, &self.key_id),
        ];
        for (at, bytes) in fields {
            for (dst, src) in b.iter_mut().skip(at).zip(bytes) {
                *dst = *src;
            }
        }
        b
    }

    /// All [`TRAILER_BYTES`] bytes.
    pub fn to_bytes(&self) -> [u8; TRAILER_BYTES] {
        let mut b = [0u8; TRAILER_BYTES];
        let parts = self.signed_bytes().into_iter().chain(self.signature);
        for (dst, src) in b.iter_mut().zip(parts) {
            *dst = src;
        }
        b
    }
}

/// `N` bytes of `b` at `at`, or [`Error::BadTrailer`].
fn chunk<const N: usize>(b: &[u8], at: usize) -> Result<[u8; N], Error> {
    b.get(at..at.saturating_add(N))
        .and_then(|s| s.try_into().ok())
        .ok_or(Error::BadTrailer)
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use crate::blob::Blob;

    const UNSIGNED: &[u8] = include_bytes!("../../../fixtures/models/micro.rlm");
    /// Test keys, derived here at test time (no key is committed).
    const SEED: [u8; 32] = [0x5a; 32];
    const OTHER_SEED: [u8; 32] = [0xa5; 32];

    fn signed(version: u32) -> std::vec::Vec<u8> {
        let mut out = std::vec![0u8; signed_len(UNSIGNED.len())];
        sign(UNSIGNED, &SEED, version, &mut out).unwrap();
        out
    }

    #[test]
    fn a_signed_blob_verifies_and_keeps_header_and_payload() {
        let b = signed(7);
        assert_eq!(b, signed(7), "signing is deterministic");
        let keys = [public_key(&OTHER_SEED), public_key(&SEED)];
        let v = Verifier::new(&keys, 7).verify(&b).unwrap();
        assert_eq!(v.model_version, Some(7));
        assert_eq!(v.key_index, Some(1));
        assert_eq!(v.model_id, Some(sha256(&b[..b.len() - TRAILER_BYTES])));
        let (s, u) = (Blob::parse(&b).unwrap(), Blob::parse(UNSIGNED).unwrap());
        assert!(s.signed && !u.signed);
        assert_eq!(s.payload, u.payload);
        assert_eq!(s.header.config, u.header.config);
        assert_eq!(s.header.tensors, u.header.tensors);
        // Signing a signed blob is refused.
        let mut again = std::vec![0u8; signed_len(b.len())];
        assert_eq!(
            sign(&b, &SEED, 8, &mut again),
            Err(Error::UnknownFlags { found: FLAG_SIGNED })
        );
    }

    #[test]
    fn every_defect_is_its_own_error() {
        let keys = [public_key(&SEED)];
        let v = Verifier::new(&keys, 5);
        let b = signed(5);
        assert_eq!(v.verify(UNSIGNED), Err(Error::SignatureRequired));
        assert_eq!(
            v.allowing_unsigned()
                .verify(UNSIGNED)
                .map(|v| v.model_version),
            Ok(None)
        );
        assert_eq!(
            Verifier::new(&keys, 6).verify(&b),
            Err(Error::VersionBelowMinimum {
                found: 5,
                minimum: 6
            })
        );
        assert_eq!(
            Verifier::new(&[public_key(&OTHER_SEED)], 0).verify(&b),
            Err(Error::UnknownKey)
        );
        // The trailer's version field, re-signed by nobody: the signature fails.
        let mut t = b.clone();
        let at = t.len() - TRAILER_BYTES + 8;
        t[at] ^= 1;
        assert_eq!(v.verify(&t), Err(Error::BadSignature));
        // A payload byte: the signature holds, the identity does not.
        let mut p = b.clone();
        p[UNSIGNED.len() / 2] ^= 0x10;
        assert_eq!(v.verify(&p), Err(Error::DigestMismatch));
        // The trailer's magic.
        let mut m = b.clone();
        let at = m.len() - TRAILER_BYTES;
        m[at] ^= 1;
        assert_eq!(v.verify(&m), Err(Error::BadTrailer));
        // Prefix: a signed blob's flags, a truncation.
        let mut f = b.clone();
        f[6] = 0;
        assert_eq!(v.verify(&f), Err(Error::UnknownFlags { found: 0 }));
        assert!(matches!(
            v.verify(&b[..b.len() - 1]),
            Err(Error::BlobTruncated { .. })
        ));
        let mut w = b.clone();
        w[4] = 5;
        assert_eq!(v.verify(&w), Err(Error::UnsupportedVersion { found: 5 }));
    }

    #[test]
    fn every_byte_flipped_is_a_typed_error() {
        let keys = [public_key(&SEED)];
        let v = Verifier::new(&keys, 0);
        let b = signed(3);
        let header_end = 16 + u32::from_le_bytes([b[12], b[13], b[14], b[15]]) as usize;
        let payload_end = b.len() - TRAILER_BYTES - 4;
        // Every byte of prefix, header, CRC and trailer; every 61st of the
        // payload (each check hashes the whole blob).
        let bytes = (0..header_end)
            .chain((header_end..payload_end).step_by(61))
            .chain(payload_end..b.len());
        for at in bytes {
            let mut x = b.clone();
            x[at] ^= 0x80;
            assert!(v.verify(&x).is_err(), "byte {at} flipped and accepted");
        }
    }

    #[test]
    fn a_crc_valid_mutant_and_a_cut_signature_are_refused() {
        let keys = [public_key(&SEED)];
        let v = Verifier::new(&keys, 0);
        let b = signed(3);
        // A payload byte changed and the CRC recomputed: integrity passes,
        // the identity does not.
        let mut m = b.clone();
        m[2000] ^= 0x01;
        let crc_at = m.len() - TRAILER_BYTES - 4;
        let crc = crate::blob::crc32(&m[..crc_at]);
        m[crc_at..crc_at + 4].copy_from_slice(&crc.to_le_bytes());
        assert!(Blob::parse(&m).is_ok(), "the mutant is CRC-valid");
        assert_eq!(v.verify(&m), Err(Error::DigestMismatch));
        // The signature cut short, the length field following the bytes.
        let mut t = b[..b.len() - 10].to_vec();
        let n = t.len() as u32;
        t[8..12].copy_from_slice(&n.to_le_bytes());
        assert!(v.verify(&t).is_err());
        assert!(matches!(
            v.verify(&b[..b.len() - 10]),
            Err(Error::BlobTruncated { .. })
        ));
    }

    #[test]
    fn every_bit_of_prefix_and_trailer_matters() {
        let keys = [public_key(&SEED)];
        let v = Verifier::new(&keys, 0);
        let b = signed(3);
        let trailer = b.len() - TRAILER_BYTES;
        for byte in (0..PREFIX_BYTES).chain(trailer..b.len()) {
            for bit in 0..8 {
                let mut x = b.clone();
                x[byte] ^= 1 << bit;
                assert!(v.verify(&x).is_err(), "byte {byte} bit {bit} accepted");
            }
        }
    }
}
