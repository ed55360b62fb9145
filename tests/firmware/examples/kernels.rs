//! On-target check of the kernels whose fast path is target-only assembly
//! and whose parameters the MICRO conformance run meets in a few values
//! only: the ×2 upsample (its table builder splits at the first
//! non-negative high product, its row loops have fixed-width variants).
//! Every output of 400 parameter sets (multipliers, shifts, offsets, clamps
//! from a fixed LCG) over inputs holding all 256 byte values is compared
//! with TFLite's requantization in its general form
//! ([`multiply_by_quantized_multiplier`]), on the target itself. Then the
//! per-channel affine (its four-at-a-time assembly loop, the portable
//! tail, the general form where the short one does not hold): 400 sets of
//! weights, biases, multipliers, shifts, offsets and clamps, planes of
//! every byte value, aligned and not, multiples of four and not.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use radarloc_core::kernels::{
    affine_s8, multiply_by_quantized_multiplier, upsample2x_s8, Dims, LeI32s, OffsetParams,
    PerChannelQuant, PerTensorQuant,
};
use radarloc_core::model::Arena;
use radarloc_firmware::fail;

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    fail(format_args!("panic: {info}"))
}

/// Numerical Recipes' LCG: the same parameter sets on every board.
struct Lcg(u32);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        self.0 >> 8
    }
    fn range(&mut self, lo: i32, hi: i32) -> i32 {
        lo + (self.next() % (hi - lo + 1) as u32) as i32
    }
}

static mut INPUT: Arena<1024> = Arena::new();
static mut OUTPUT: Arena<4096> = Arena::new();

#[entry]
fn main() -> ! {
    // SAFETY: main runs once and nothing else touches these buffers.
    let (input, output) = unsafe {
        (
            &mut (*core::ptr::addr_of_mut!(INPUT)).0,
            &mut (*core::ptr::addr_of_mut!(OUTPUT)).0,
        )
    };
    let mut rng = Lcg(0x5eed);
    // Widths 16 and 32 (the fixed-width loops), 48 (the general one), 12
    // (no assembly), and one unaligned case (the byte-wise path).
    let shapes = [
        (1, 16, 16, 0),
        (2, 8, 32, 0),
        (1, 8, 48, 0),
        (2, 4, 12, 0),
        (1, 16, 16, 1),
    ];
    let mut checked = 0u32;
    for set in 0..400 {
        let (c, h, w, skew) = shapes[set % shapes.len()];
        let n = c * h * w;
        let x = &mut input[skew..skew + n];
        // Every byte value, in an order that changes with the set.
        let start = rng.next() as usize;
        for (i, v) in x.iter_mut().enumerate() {
            *v = ((i * 73 + start) % 256) as u8 as i8;
        }
        let multiplier = match set % 8 {
            0 => 0,
            1 => i32::MAX,
            _ => (1 << 30) + rng.range(0, (1 << 30) - 1),
        };
        let shift = rng.range(-14, 4);
        let zi = rng.range(-128, 127);
        let zo = rng.range(-128, 127);
        let params = OffsetParams::new(zi, zo, set % 5 == 4);
        let quant = PerTensorQuant { multiplier, shift };
        let y = &mut output[skew..skew + 4 * n];
        if let Err(e) = upsample2x_s8(
            x,
            Dims::new(c, h, w),
            params,
            quant,
            y,
            Dims::new(c, 2 * h, 2 * w),
        ) {
            fail(format_args!("set {set}: {e:?}"));
        }
        for (i, &got) in y.iter().enumerate() {
            let (plane, rest) = (i / (4 * h * w), i % (4 * h * w));
            let (oy, ox) = (rest / (2 * w), rest % (2 * w));
            let v = i32::from(x[plane * h * w + (oy / 2) * w + ox / 2]);
            let q = multiply_by_quantized_multiplier(v + params.input_offset, multiplier, shift);
            let want = q
                .saturating_add(params.output_offset)
                .clamp(params.activation.min, params.activation.max);
            if i32::from(got) != want {
                fail(format_args!(
                    "set {set} (c {c} h {h} w {w} skew {skew}, M {multiplier} shift {shift} zi {zi} zo {zo}): output {i} = {got}, want {want}"
                ));
            }
            checked += 1;
        }
    }
    hprintln!(
        "PASS upsample2x_s8: 400 parameter sets, {} outputs",
        checked
    );
    let checked = affine_sets(&mut rng, input, output);
    hprintln!("PASS affine_s8: 400 parameter sets, {} outputs", checked);
    debug::exit(debug::EXIT_SUCCESS);
    radarloc_firmware::halt()
}

/// The affine against `bias + w·(x + zi)` requantized in TFLite's general
/// form, per channel; returns the outputs checked.
fn affine_sets(rng: &mut Lcg, input: &mut [i8], output: &mut [i8]) -> u32 {
    // (channels, plane, skew): MICRO's planes (256, 64, 16), a tail that
    // is not a multiple of four, unaligned buffers.
    let shapes = [
        (4, 16, 0),
        (2, 64, 0),
        (3, 13, 1),
        (1, 256, 2),
        (4, 4, 0),
        (2, 30, 3),
    ];
    let mut checked = 0u32;
    for set in 0..400 {
        let (c, plane, skew) = shapes[set % shapes.len()];
        let n = c * plane;
        let start = rng.next() as usize;
        for (i, v) in input[skew..skew + n].iter_mut().enumerate() {
            *v = ((i * 73 + start) % 256) as u8 as i8;
        }
        let (mut w, mut b, mut m, mut sh) = ([0i8; 4], [0u8; 16], [0u8; 16], [0u8; 16]);
        for ch in 0..c {
            w[ch] = match (set + ch) % 7 {
                0 => -128,
                1 => 127,
                _ => rng.range(-128, 127) as i8,
            };
            // Mostly the short form; every 9th set a bias so large it is not.
            let bias = if set % 9 == 8 {
                rng.range(-(1 << 29), 1 << 29)
            } else {
                rng.range(-(1 << 16), 1 << 16)
            };
            let multiplier = match (set + ch) % 8 {
                0 => 0,
                _ => (1 << 30) + rng.range(0, (1 << 30) - 1),
            };
            let shift = if set % 11 == 10 {
                rng.range(0, 2)
            } else {
                rng.range(-14, -1)
            };
            b[4 * ch..4 * ch + 4].copy_from_slice(&bias.to_le_bytes());
            m[4 * ch..4 * ch + 4].copy_from_slice(&multiplier.to_le_bytes());
            sh[4 * ch..4 * ch + 4].copy_from_slice(&shift.to_le_bytes());
        }
        let (zi, zo) = (rng.range(-128, 127), rng.range(-128, 127));
        let params = OffsetParams::new(zi, zo, set % 5 == 4);
        let (Some(bias), Some(mult), Some(shift)) = (
            LeI32s::new(&b[..4 * c]),
            LeI32s::new(&m[..4 * c]),
            LeI32s::new(&sh[..4 * c]),
        ) else {
            fail(format_args!("set {set}: parameter bytes"))
        };
        let quant = PerChannelQuant {
            multiplier: mult,
            shift,
        };
        let (x, y) = (&input[skew..skew + n], &mut output[skew..skew + n]);
        if let Err(e) = affine_s8(x, Dims::new(c, 1, plane), params, &w[..c], bias, quant, y) {
            fail(format_args!("affine set {set}: {e:?}"));
        }
        for (i, &got) in y.iter().enumerate() {
            let ch = i / plane;
            let (Some(bc), Some((mc, sc))) = (bias.get(ch), quant.get(ch)) else {
                fail(format_args!("set {set}: channel {ch}"))
            };
            let acc = bc.wrapping_add(i32::from(w[ch]) * (i32::from(x[i]) + params.input_offset));
            let q = multiply_by_quantized_multiplier(acc, mc, sc);
            let want = q
                .saturating_add(params.output_offset)
                .clamp(params.activation.min, params.activation.max);
            if i32::from(got) != want {
                fail(format_args!(
                    "affine set {set} (c {c} plane {plane} skew {skew}, w {} bias {bc} M {mc} shift {sc} zi {zi} zo {zo}): output {i} = {got}, want {want}; x {} y {:?}",
                    w[ch], x[i], &y[ch * plane..ch * plane + plane]
                ));
            }
            checked += 1;
        }
    }
    checked
}
