//! Blobs: the core's parse and validation, the host reader (which must
//! accept exactly what the core accepts), and for an accepted blob one
//! inference, which must give a finite pose bit-identical to the
//! independent integer reference's.

use std::sync::OnceLock;

use radarloc_core::blob::format::{CRC_BYTES, PREFIX_BYTES};
use radarloc_core::interpreter::Model;
use radarloc_core::model::MICRO_ARENA_BYTES;
use radarloc_core::polar::{builtin, polar_to_cartesian};
use radarloc_core::Interpreter;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::blob::read_blob;

use crate::{fixtures, variant_name, Outcome};

/// The MICRO input image of the fixture scan.
fn image() -> &'static [u8] {
    static IMAGE: OnceLock<Vec<u8>> = OnceLock::new();
    IMAGE.get_or_init(|| {
        let lut = builtin::GRID_64_1_5;
        let mut out = vec![0; lut.grid().pixels()];
        polar_to_cartesian(&lut, &fixtures::scan().polar(), true, &mut out)
            .expect("the fixture scan converts");
        out
    })
}

/// Where the blob's length field is (prefix bytes 8..12).
const LENGTH_FIELD: core::ops::Range<usize> = 8..12;

/// Rewrites the length field and the trailing CRC so that they match the
/// bytes: a mutation then reaches semantic validation instead of the CRC
/// check. Blobs too short to have both are left as they are.
pub fn resign(blob: &mut [u8]) {
    let n = blob.len();
    if n < PREFIX_BYTES + CRC_BYTES {
        return;
    }
    if let Ok(len) = u32::try_from(n) {
        blob[LENGTH_FIELD].copy_from_slice(&len.to_le_bytes());
    }
    let crc = crc32fast::hash(&blob[..n - CRC_BYTES]);
    blob[n - CRC_BYTES..].copy_from_slice(&crc.to_le_bytes());
}

/// A blob as stored.
pub fn run(data: &[u8]) -> Outcome {
    check(data)
}

/// A blob re-signed first ([`resign`]).
pub fn run_resigned(data: &[u8]) -> Outcome {
    let mut blob = data.to_vec();
    resign(&mut blob);
    check(&blob)
}

fn check(blob: &[u8]) -> Outcome {
    let core = Model::micro(blob);
    let host = read_blob(blob);
    match (&core, &host) {
        (Ok(_), Ok(_)) | (Err(_), Err(_)) => {}
        (Ok(_), Err(e)) => panic!("the core accepts a blob the host rejects: {e}"),
        (Err(e), Ok(_)) => panic!("the host accepts a blob the core rejects: {e}"),
    }
    let (model, quant) = match (core, host) {
        (Ok(m), Ok(q)) => (m, q),
        (Err(e), _) => return variant_name(&e),
        (_, Err(e)) => return format!("host: {e}"),
    };
    let mut arena = vec![0i8; MICRO_ARENA_BYTES];
    let mut net = Interpreter::new(model, &mut arena).expect("MICRO_ARENA_BYTES suffice");
    let pose = net
        .run_image(image())
        .unwrap_or_else(|e| panic!("a validated blob failed to run: {e}"));
    let finite = pose
        .translation
        .iter()
        .chain(&pose.q)
        .chain(&pose.p_norm)
        .chain(&pose.log_q)
        .all(|v| v.is_finite());
    assert!(finite, "a validated blob gave a non-finite pose: {pose:?}");
    let reference = IntModel::new(quant)
        .forward(image())
        .expect("the integer reference runs a validated blob");
    assert_eq!(
        (pose.p_norm.map(f32::to_bits), pose.log_q.map(f32::to_bits)),
        (
            reference.p_norm.map(f32::to_bits),
            reference.log_q.map(f32::to_bits)
        ),
        "core and integer reference differ"
    );
    "accepted".to_owned()
}

/// The shipped blob, its prefix + header alone, and a one-byte-short copy.
pub fn seeds() -> Vec<Vec<u8>> {
    let blob = fixtures::MICRO_BLOB.to_vec();
    let header_len = blob
        .get(12..16)
        .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let head = blob[..(PREFIX_BYTES + header_len).min(blob.len())].to_vec();
    let short = blob[..blob.len() - 1].to_vec();
    vec![blob, head, short]
}
