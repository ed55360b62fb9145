//! The Armv7E-M DSP instructions the kernels use, each a safe function
//! over registers (core's `dsp` feature on an Arm target).
//!
//! `SXTB16` sign-extends bytes 0 and 2 of a word (or, rotated by 8, bytes
//! 1 and 3) into two halfwords; `SMLAD` adds both halfword products of two
//! words to an accumulator, wrapping modulo 2³² as the portable sums do.
//! So four `i8` taps against four `i8` weights are one word load each, two
//! `SXTB16`s each and two `SMLAD`s.
#![allow(unsafe_code)] // register-only instructions, nothing else

use core::arch::asm;

/// Four bytes as the word a little-endian load gives.
#[inline(always)]
pub(super) fn word(&[b0, b1, b2, b3]: &[i8; 4]) -> u32 {
    u32::from_le_bytes([b0 as u8, b1 as u8, b2 as u8, b3 as u8])
}

/// `(sxtb16(x), sxtb16(x ror 8))`: bytes (0, 2) and (1, 3) as halfwords.
#[inline(always)]
pub(super) fn halves(x: u32) -> (u32, u32) {
    let (even, odd): (u32, u32);
    // SAFETY: SXTB16 reads and writes registers only: no memory, no
    // stack, no flags.
    unsafe {
        asm!(
            "sxtb16 {e}, {x}",
            "sxtb16 {o}, {x}, ror #8",
            x = in(reg) x,
            // Written before `x` is read again: not `lateout`.
            e = out(reg) even,
            o = lateout(reg) odd,
            options(pure, nomem, nostack, preserves_flags)
        );
    }
    (even, odd)
}

/// `acc + lo(a)·lo(b) + hi(a)·hi(b)`, wrapping (SMLAD).
#[inline(always)]
pub(super) fn smlad(a: u32, b: u32, acc: i32) -> i32 {
    let r: i32;
    // SAFETY: SMLAD reads and writes registers only (it may set the sticky
    // Q flag on overflow, which nothing here reads): no memory, no stack.
    unsafe {
        asm!(
            "smlad {r}, {a}, {b}, {acc}",
            a = in(reg) a,
            b = in(reg) b,
            acc = in(reg) acc,
            r = lateout(reg) r,
            options(pure, nomem, nostack)
        );
    }
    r
}

/// Both halfwords of `a` plus those of `b`, each wrapping in 16 bits (SADD16).
#[inline(always)]
pub(super) fn sadd16(a: u32, b: u32) -> u32 {
    let r: u32;
    // SAFETY: SADD16 reads and writes registers only (it sets the GE flags,
    // which nothing here reads): no memory, no stack.
    unsafe {
        asm!(
            "sadd16 {r}, {a}, {b}",
            a = in(reg) a,
            b = in(reg) b,
            r = lateout(reg) r,
            options(pure, nomem, nostack)
        );
    }
    r
}

/// `acc + Σ |a_i − b_i|` over the four unsigned bytes (USADA8).
#[cfg_attr(feature = "mve", allow(dead_code))] // Helium sums filters itself
#[inline(always)]
pub(super) fn usada8(a: u32, b: u32, acc: u32) -> u32 {
    let r: u32;
    // SAFETY: USADA8 reads and writes registers only: no memory, no
    // stack, no flags.
    unsafe {
        asm!(
            "usada8 {r}, {a}, {b}, {acc}",
            a = in(reg) a,
            b = in(reg) b,
            acc = in(reg) acc,
            r = lateout(reg) r,
            options(pure, nomem, nostack, preserves_flags)
        );
    }
    r
}

/// The byte-wise signed maximum of `a` and `b` (SSUB8 sets a GE flag per
/// byte lane, SEL takes `a`'s lanes where it is set).
#[inline(always)]
pub(super) fn max_s8x4(a: u32, b: u32) -> u32 {
    let r: u32;
    // SAFETY: SSUB8 and SEL read and write registers only; the GE flags
    // SSUB8 sets are read by the SEL right after it, in the same block,
    // and by nothing else. No memory, no stack.
    unsafe {
        asm!(
            "ssub8 {r}, {a}, {b}",
            "sel {r}, {a}, {b}",
            a = in(reg) a,
            b = in(reg) b,
            r = out(reg) r,
            options(pure, nomem, nostack)
        );
    }
    r
}

/// The byte-wise signed minimum of `a` and `b` (as [`max_s8x4`], with
/// SEL taking `b`'s lanes where `a ≥ b`).
#[inline(always)]
pub(super) fn min_s8x4(a: u32, b: u32) -> u32 {
    let r: u32;
    // SAFETY: as for `max_s8x4`: registers only, the GE flags read by the
    // SEL right after the SSUB8 that sets them.
    unsafe {
        asm!(
            "ssub8 {r}, {a}, {b}",
            "sel {r}, {b}, {a}",
            a = in(reg) a,
            b = in(reg) b,
            r = out(reg) r,
            options(pure, nomem, nostack)
        );
    }
    r
}

/// `⌊(a·b + 2³¹) / 2³²⌋`, the rounded high word of the product (SMMULR).
#[inline(always)]
pub(super) fn smmulr(a: i32, b: i32) -> i32 {
    let r: i32;
    // SAFETY: SMMULR reads and writes registers only: no memory, no
    // stack, no flags.
    unsafe {
        asm!(
            "smmulr {r}, {a}, {b}",
            a = in(reg) a,
            b = in(reg) b,
            r = lateout(reg) r,
            options(pure, nomem, nostack, preserves_flags)
        );
    }
    r
}
