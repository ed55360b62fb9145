//! The core's blob reader on damaged and wrong blobs: every single-bit flip
//! of the prefix and header, a sampled set of payload flips, every
//! truncation, a blob of another configuration, and one blob per semantic
//! defect (re-signed, so that only the defect is wrong) — each rejected with
//! the variant that names it.

use std::sync::OnceLock;

use radarloc_core::blob::format::{
    BlobHeader, TensorRecord, CRC_BYTES, PAYLOAD_ALIGN, PREFIX_BYTES, TENSOR_RECORD_BYTES,
};
use radarloc_core::blob::Blob;
use radarloc_core::interpreter::Model;
use radarloc_core::model::{preset, MICRO, MICRO_GRAPH};
use radarloc_core::Error;
use radarloc_host::tools::blob::{read_blob, write_blob};
use radarloc_tests::{fixture_images, seeded_quant_model};

fn micro_blob() -> &'static [u8] {
    static BLOB: OnceLock<Vec<u8>> = OnceLock::new();
    BLOB.get_or_init(|| {
        let images = fixture_images(&MICRO, 1);
        write_blob(&seeded_quant_model(MICRO, 5, &images)).unwrap()
    })
}

fn align(n: usize) -> usize {
    n.div_ceil(PAYLOAD_ALIGN) * PAYLOAD_ALIGN
}

fn check(blob: &[u8]) -> Result<(), Error> {
    Model::micro(blob).map(|_| ())
}

/// A blob from `header` and `payload` with correct lengths and CRC,
/// assembled from `docs/blob-format.md` independently of the core's writer
/// (which `the_blob_is_valid_and_reassembles_identically` checks against it).
fn assemble(header: &BlobHeader<'_>, payload: &[u8]) -> Vec<u8> {
    let h = postcard::to_allocvec(header).unwrap();
    assemble_raw(&h, payload)
}

fn assemble_raw(h: &[u8], payload: &[u8]) -> Vec<u8> {
    let total = align(PREFIX_BYTES + h.len()) + payload.len() + CRC_BYTES;
    let mut b = Vec::with_capacity(total);
    b.extend_from_slice(b"RLMB");
    b.extend_from_slice(&3u16.to_le_bytes());
    b.extend_from_slice(&0u16.to_le_bytes());
    b.extend_from_slice(&(total as u32).to_le_bytes());
    b.extend_from_slice(&(h.len() as u32).to_le_bytes());
    b.extend_from_slice(h);
    b.resize(align(b.len()), 0);
    b.extend_from_slice(payload);
    let crc = crc32fast::hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn the_blob_is_valid_and_reassembles_identically() {
    let blob = micro_blob();
    check(blob).unwrap();
    let d = Blob::parse(blob).unwrap();
    assert_eq!(assemble(&d.header, d.payload), blob);
    assert_eq!(
        radarloc_core::blob::writer::to_vec(&d.header, d.payload).unwrap(),
        blob
    );
}

#[test]
fn every_bit_flip_of_prefix_and_header_is_rejected_with_its_variant() {
    let blob = micro_blob();
    let len = blob.len();
    let header_len = u32::from_le_bytes(blob[12..16].try_into().unwrap()) as usize;
    let payload_start = align(PREFIX_BYTES + header_len);
    let mut count = 0;
    for byte in 0..payload_start {
        for bit in 0..8 {
            let mut bad = blob.to_vec();
            bad[byte] ^= 1 << bit;
            let field =
                |at: usize| u32::from_le_bytes(bad[at..at + 4].try_into().unwrap()) as usize;
            let expected = match byte {
                0..4 => Error::BadMagic,
                4..6 => Error::UnsupportedVersion {
                    found: u16::from_le_bytes([bad[4], bad[5]]),
                },
                6..8 => Error::UnknownFlags {
                    found: u16::from_le_bytes([bad[6], bad[7]]),
                },
                8..12 if field(8) > len => Error::BlobTruncated {
                    expected: field(8),
                    actual: len,
                },
                8..12 => Error::BlobTrailingBytes {
                    expected: field(8),
                    actual: len,
                },
                12..16 if align(PREFIX_BYTES + field(12)) + CRC_BYTES > len => Error::HeaderLength,
                _ => {
                    let stored = u32::from_le_bytes(bad[len - 4..].try_into().unwrap());
                    Error::CrcMismatch {
                        stored,
                        computed: crc32fast::hash(&bad[..len - 4]),
                    }
                }
            };
            assert_eq!(check(&bad), Err(expected), "bit {bit} of byte {byte}");
            count += 1;
        }
    }
    assert!(
        count > 8 * 16 + 8 * 1000,
        "{count} flips: the header is the size of MICRO's tables"
    );
}

#[test]
fn sampled_payload_and_crc_flips_are_crc_mismatches() {
    let blob = micro_blob();
    let len = blob.len();
    let header_len = u32::from_le_bytes(blob[12..16].try_into().unwrap()) as usize;
    let payload_start = align(PREFIX_BYTES + header_len);
    // Every 499th bit of the payload, and every bit of the CRC.
    let bits = (payload_start * 8..(len - 4) * 8)
        .step_by(499)
        .chain((len - 4) * 8..len * 8);
    let mut n = 0;
    for b in bits {
        let mut bad = blob.to_vec();
        bad[b / 8] ^= 1 << (b % 8);
        assert!(
            matches!(check(&bad), Err(Error::CrcMismatch { .. })),
            "bit {b}"
        );
        n += 1;
    }
    assert!(n > 4_000, "{n} payload flips");
}

#[test]
fn every_truncation_and_an_extension_are_rejected() {
    let blob = micro_blob();
    for n in 0..blob.len() {
        let expected = if n < PREFIX_BYTES {
            Error::BlobTruncated {
                expected: PREFIX_BYTES,
                actual: n,
            }
        } else {
            Error::BlobTruncated {
                expected: blob.len(),
                actual: n,
            }
        };
        assert_eq!(check(&blob[..n]), Err(expected), "truncated to {n}");
    }
    let mut longer = blob.to_vec();
    longer.push(0);
    assert_eq!(
        check(&longer),
        Err(Error::BlobTrailingBytes {
            expected: blob.len(),
            actual: blob.len() + 1
        })
    );
}

#[test]
fn a_blob_of_another_configuration_is_rejected() {
    for name in ["MICRO-UNET", "MICRO-NOATT", "MICRO-RESNET"] {
        let cfg = preset(name).unwrap();
        let images = fixture_images(&cfg, 1);
        let blob = write_blob(&seeded_quant_model(cfg, 1, &images)).unwrap();
        assert_eq!(
            check(&blob),
            Err(Error::ConfigMismatch {
                found: cfg.fingerprint(),
                expected: MICRO.fingerprint()
            }),
            "{name}"
        );
    }
}

/// The parts of the valid blob, to edit.
struct Parts {
    h: BlobHeader<'static>,
    buffers: Vec<u8>,
    tensors: Vec<u8>,
    payload: Vec<u8>,
}

/// The valid blob edited by `f`, reassembled with correct lengths and CRC.
fn edited(f: impl FnOnce(&mut Parts)) -> Vec<u8> {
    let d = Blob::parse(micro_blob()).unwrap();
    let mut p = Parts {
        h: d.header,
        buffers: d.header.buffers.to_vec(),
        tensors: d.header.tensors.to_vec(),
        payload: d.payload.to_vec(),
    };
    f(&mut p);
    let header = BlobHeader {
        buffers: &p.buffers,
        tensors: &p.tensors,
        payload_len: p.payload.len() as u32,
        ..p.h
    };
    assemble(&header, &p.payload)
}

fn records(tensors: &[u8]) -> Vec<TensorRecord> {
    tensors
        .chunks_exact(TENSOR_RECORD_BYTES)
        .map(|c| TensorRecord::from_bytes(c).unwrap())
        .collect()
}

fn put(tensors: &mut [u8], i: usize, r: TensorRecord) {
    tensors[i * TENSOR_RECORD_BYTES..(i + 1) * TENSOR_RECORD_BYTES].copy_from_slice(&r.to_bytes());
}

/// Index of the first record of `role` (op, record).
fn first(tensors: &[u8], role: u8) -> (usize, TensorRecord) {
    records(tensors)
        .into_iter()
        .enumerate()
        .find(|(_, r)| r.role == role)
        .unwrap()
}

#[test]
fn each_semantic_defect_has_its_own_variant() {
    let fp = MICRO.fingerprint();
    let cases: Vec<(&str, Vec<u8>, Error)> = vec![
        (
            "fingerprint",
            edited(|p| p.h.config_fingerprint ^= 1),
            Error::ConfigMismatch {
                found: fp ^ 1,
                expected: fp,
            },
        ),
        (
            "config bytes",
            edited(|p| p.h.config = b"\x01other"),
            Error::ConfigMismatch {
                found: fp,
                expected: fp,
            },
        ),
        (
            "scan geometry",
            edited(|p| p.h.scan.azimuths = 0),
            Error::InvalidScanGeometry,
        ),
        (
            "grid width",
            edited(|p| p.h.grid_width = 65),
            Error::GridMismatch,
        ),
        (
            "grid resolution",
            edited(|p| p.h.grid_resolution_m = 1.25),
            Error::GridMismatch,
        ),
        (
            "std zero",
            edited(|p| p.h.translation_std[1] = 0.0),
            Error::BadNormalization,
        ),
        (
            "mean NaN",
            edited(|p| p.h.translation_mean[2] = f32::NAN),
            Error::BadNormalization,
        ),
        (
            "std f32::MAX (easting −inf before)",
            edited(|p| p.h.translation_std[1] = f32::MAX),
            Error::BadNormalization,
        ),
        (
            "mean 3.4e38",
            edited(|p| p.h.translation_mean[0] = 3.4e38),
            Error::BadNormalization,
        ),
        (
            "std below the floor",
            edited(|p| p.h.translation_std[0] = 1e-9),
            Error::BadNormalization,
        ),
        (
            "fix noise NaN",
            edited(|p| p.h.fix_noise = [1.0, f32::NAN, 0.01]),
            Error::BadFixNoise,
        ),
        (
            "fix noise partly zero",
            edited(|p| p.h.fix_noise = [1.0, 0.0, 0.01]),
            Error::BadFixNoise,
        ),
        (
            "fix noise negative",
            edited(|p| p.h.fix_noise = [-1.0, 1.0, 0.01]),
            Error::BadFixNoise,
        ),
        (
            "buffer table short",
            edited(|p| p.buffers.truncate(p.buffers.len() - 8)),
            Error::BufferTable,
        ),
        (
            "reserved byte",
            edited(|p| p.buffers[8 * 3 + 6] = 1),
            Error::BadQuantization { buffer: 3 },
        ),
        (
            "scale zero",
            edited(|p| p.buffers[8 * 2..8 * 2 + 4].copy_from_slice(&0f32.to_le_bytes())),
            Error::BadQuantization { buffer: 2 },
        ),
        (
            "input zero point",
            edited(|p| p.buffers[4] = (-127i8) as u8),
            Error::BadQuantization {
                buffer: (1..MICRO_GRAPH.buffer_count() as u16)
                    .find(|&b| MICRO_GRAPH.buffers()[usize::from(b)].group == 0)
                    .unwrap_or(0),
            },
        ),
        (
            "tensor table ragged",
            edited(|p| p.tensors.push(0)),
            Error::TensorTable,
        ),
        (
            "records swapped",
            edited(|p| {
                let (a, b) = (records(&p.tensors)[0], records(&p.tensors)[1]);
                put(&mut p.tensors, 0, b);
                put(&mut p.tensors, 1, a);
            }),
            Error::TensorOrder {
                op: records(Blob::parse(micro_blob()).unwrap().header.tensors)[0].op,
            },
        ),
    ];
    for (what, blob, expected) in cases {
        assert_eq!(check(&blob), Err(expected), "{what}");
    }
}

#[test]
fn each_tensor_defect_has_its_own_variant() {
    let d = Blob::parse(micro_blob()).unwrap();
    let all = records(d.header.tensors);
    let (wi, w) = first(d.header.tensors, 1);
    let (si, s) = first(d.header.tensors, 4);
    let (_, m) = first(d.header.tensors, 3);
    let (di, dq) = first(d.header.tensors, 6);
    let dq_last = *all.iter().rfind(|r| r.role == 6).unwrap();
    let last = *all.last().unwrap();
    let n_ops = MICRO_GRAPH.op_count() as u16;
    let edit_record = |i: usize, f: &dyn Fn(&mut TensorRecord)| {
        edited(|p| {
            let mut r = records(&p.tensors)[i];
            f(&mut r);
            put(&mut p.tensors, i, r);
        })
    };
    let write_i32 = |at: u32, v: u32| {
        edited(move |p| p.payload[at as usize..at as usize + 4].copy_from_slice(&v.to_le_bytes()))
    };
    let cases: Vec<(&str, Vec<u8>, Error)> = vec![
        (
            "unknown role",
            edit_record(wi, &|r| r.role = 9),
            Error::UnknownRole { op: w.op, role: 9 },
        ),
        (
            "dtype",
            edit_record(wi, &|r| r.dtype = 2),
            Error::DTypeMismatch { op: w.op, role: 1 },
        ),
        (
            "misaligned",
            edit_record(wi, &|r| r.offset += 4),
            Error::TensorMisaligned { op: w.op, role: 1 },
        ),
        (
            "out of bounds",
            edit_record(all.len() - 1, &|r| r.offset = d.payload.len() as u32),
            Error::TensorOutOfBounds {
                op: last.op,
                role: last.role,
            },
        ),
        (
            "op beyond the graph",
            edit_record(all.len() - 1, &|r| r.op = n_ops),
            Error::UnexpectedTensor {
                op: n_ops,
                role: last.role,
            },
        ),
        (
            "role the op does not take",
            edit_record(di, &|r| {
                r.role = 3;
                r.dtype = 2;
            }),
            Error::UnexpectedTensor { op: dq.op, role: 3 },
        ),
        (
            "missing",
            edited(|p| {
                p.tensors
                    .drain(si * TENSOR_RECORD_BYTES..(si + 1) * TENSOR_RECORD_BYTES);
            }),
            Error::MissingTensor { op: s.op, role: 4 },
        ),
        (
            "dims",
            edit_record(wi, &|r| r.dims.swap(0, 1)),
            Error::TensorShape { op: w.op, role: 1 },
        ),
        (
            "len",
            edit_record(si, &|r| r.len -= 1),
            Error::TensorShape { op: s.op, role: 4 },
        ),
        (
            "shift 31",
            write_i32(s.offset, 31),
            Error::ShiftRange { op: s.op },
        ),
        (
            "shift -32",
            write_i32(s.offset, (-32i32) as u32),
            Error::ShiftRange { op: s.op },
        ),
        (
            "negative multiplier",
            write_i32(m.offset, u32::MAX),
            Error::MultiplierRange { op: m.op },
        ),
        (
            "dequant NaN",
            write_i32(dq.offset, f32::NAN.to_bits()),
            Error::BadDequant { op: dq.op },
        ),
        (
            "translation dequant f32::MAX (pose ±inf before)",
            write_i32(dq.offset, f32::MAX.to_bits()),
            Error::BadDequant { op: dq.op },
        ),
        (
            "rotation dequant f32::MAX (silent identity before)",
            write_i32(dq_last.offset, f32::MAX.to_bits()),
            Error::BadDequant { op: dq_last.op },
        ),
        (
            "dequant record pointing into another tensor",
            edit_record(di, &|r| r.offset = w.offset),
            Error::TensorOverlap { op: dq.op, role: 6 },
        ),
    ];
    for (what, blob, expected) in cases {
        assert_eq!(check(&blob), Err(expected), "{what}");
    }
}

#[test]
fn header_and_payload_length_defects() {
    let d = Blob::parse(micro_blob()).unwrap();
    let h = postcard::to_allocvec(&d.header).unwrap();
    // A header with a spare byte inside its declared length.
    let mut long = h.clone();
    long.push(0);
    assert_eq!(
        check(&assemble_raw(&long, d.payload)),
        Err(Error::HeaderDecode)
    );
    // A header cut short (valid CRC).
    assert_eq!(
        check(&assemble_raw(&h[..h.len() / 2], d.payload)),
        Err(Error::HeaderDecode)
    );
    // Payload length that disagrees with the blob's.
    let mut header = d.header;
    header.payload_len += 16;
    assert_eq!(
        check(&assemble(&header, d.payload)),
        Err(Error::PayloadLength)
    );
}

/// The host's reader (behind `run-reference`, `inspect --model`) rejects
/// what the core rejects, with the core's reason: it used to index out of
/// bounds on records out of order and to run a bias re-typed as f32.
#[test]
fn the_host_reader_is_as_strict_as_the_core() {
    let d = Blob::parse(micro_blob()).unwrap();
    let (bi, _) = first(d.header.tensors, 2);
    let cases = [
        edited(|p| {
            let (a, b) = (records(&p.tensors)[5], records(&p.tensors)[6]);
            put(&mut p.tensors, 5, b);
            put(&mut p.tensors, 6, a);
        }),
        edited(|p| {
            let mut r = records(&p.tensors)[bi];
            r.dtype = 3; // f32
            put(&mut p.tensors, bi, r);
        }),
        edited(|p| p.h.translation_std[0] = f32::MAX),
    ];
    assert!(read_blob(micro_blob()).is_ok());
    for blob in cases {
        let core = check(&blob).unwrap_err();
        let host = read_blob(&blob).unwrap_err();
        assert_eq!(host.to_string(), format!("blob: {core}"));
    }
}
