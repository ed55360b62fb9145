//! The stable runner's mutator: libFuzzer's usual byte-level moves, without
//! coverage feedback. One to four moves per input; half of all offsets fall
//! in the first 16 KiB, where formats keep their headers and tables.

use rand::{Rng, RngCore};

/// Bytes, u32 and f32 values that tend to sit on boundaries.
const INTERESTING_U8: [u8; 8] = [0, 1, 0x7F, 0x80, 0xFE, 0xFF, 16, 32];
const INTERESTING_U32: [u32; 9] = [
    0,
    1,
    0x7FFF_FFFF,
    0x8000_0000,
    0xFFFF_FFFF,
    0xFFFF_FFE1,
    0x0001_0000,
    400,
    3779,
];
const INTERESTING_F32: [f32; 9] = [
    f32::MAX,
    f32::MIN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    f32::MIN_POSITIVE,
    1.0e-45,
    -0.0,
    1.0e30,
];

/// Where in the first 16 KiB the headers live.
const HEAD: usize = 16 * 1024;

fn offset(rng: &mut impl RngCore, len: usize) -> usize {
    if rng.random_bool(0.5) {
        rng.random_range(0..len.min(HEAD))
    } else {
        rng.random_range(0..len)
    }
}

/// Applies 1–4 random moves to `input`, splicing from `other` for one of
/// them; never grows it past `max_len`.
pub fn mutate(rng: &mut impl RngCore, input: &mut Vec<u8>, other: &[u8], max_len: usize) {
    for _ in 0..rng.random_range(1..=4) {
        if input.is_empty() {
            input.push(rng.random());
            continue;
        }
        let n = input.len();
        match rng.random_range(0..11) {
            0 => {
                let at = offset(rng, n);
                input[at] ^= 1 << rng.random_range(0..8);
            }
            1 => {
                let at = offset(rng, n);
                input[at] = rng.random();
            }
            2 => {
                let at = offset(rng, n);
                input[at] = INTERESTING_U8[rng.random_range(0..INTERESTING_U8.len())];
            }
            3 if n >= 4 => {
                let at = offset(rng, n - 3);
                let v = INTERESTING_U32[rng.random_range(0..INTERESTING_U32.len())];
                input[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            4 if n >= 4 => {
                let at = offset(rng, n - 3);
                let v = INTERESTING_F32[rng.random_range(0..INTERESTING_F32.len())];
                input[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            5 => {
                let at = offset(rng, n);
                let v: i8 = rng.random_range(-16..=16);
                input[at] = input[at].wrapping_add(v as u8);
            }
            6 => input.truncate(rng.random_range(0..n)),
            7 => {
                let at = offset(rng, n);
                let end = (at + rng.random_range(1..=64)).min(n);
                input.drain(at..end);
            }
            8 if n < max_len => {
                let at = offset(rng, n);
                let k = rng.random_range(1..=64).min(max_len - n);
                let bytes: Vec<u8> = (0..k).map(|_| rng.random()).collect();
                input.splice(at..at, bytes);
            }
            9 if n < max_len => {
                let at = offset(rng, n);
                let end = (at + rng.random_range(1..=64)).min(n);
                let copy = input[at..end].to_vec();
                let to = rng.random_range(0..=n);
                let k = copy.len().min(max_len - n);
                input.splice(to..to, copy[..k].iter().copied());
            }
            _ if !other.is_empty() => {
                // Splice: a stretch of another input over the same offsets.
                let at = offset(rng, n.min(other.len()));
                let end = (at + rng.random_range(1..=256)).min(n).min(other.len());
                input[at..end].copy_from_slice(&other[at..end]);
            }
            _ => {}
        }
    }
}
