//! The cost of a signed model on the target: instructions for the SHA-256
//! of the blob, for the Ed25519 check of its trailer, and for the whole
//! `Verifier::verify` (every check, in order), on the MICRO blob as
//! scripts/firmware.sh signs it with a key made at run time. It runs once
//! per boot or update, never per scan. Also checks the refusals a firmware
//! relies on: a version below the minimum and a key it does not pin.
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use radarloc_core::blob::signature::{sha256, Trailer, TRAILER_BYTES};
use radarloc_core::blob::{PinnedKey, Verifier};
use radarloc_core::{Error, Model};
use radarloc_firmware::timer::{instructions, Timer};
use radarloc_firmware::{fail, PUBKEY, SIGNED_BLOB};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    fail(format_args!("panic"))
}

fn measure<R>(timer: &Timer, f: impl FnOnce() -> R) -> (R, u64) {
    let t0 = timer.now();
    let r = f();
    (r, instructions(u64::from(Timer::ticks(t0, timer.now()))))
}

#[entry]
fn main() -> ! {
    let blob = black_box(SIGNED_BLOB);
    if *PUBKEY == [0; 32] {
        fail(format_args!(
            "no signed blob linked: build with RADARLOC_FW_SIGNED_BLOB and RADARLOC_FW_PUBKEY"
        ));
    }
    let keys = [PinnedKey(*PUBKEY)];
    let timer = Timer::start();
    let split = blob.len() - TRAILER_BYTES;
    let (digest, hash) = measure(&timer, || sha256(black_box(&blob[..split])));
    let Ok(trailer) = Trailer::parse(&blob[split..]) else {
        fail(format_args!("the linked blob has no trailer"))
    };
    if digest != trailer.model_id {
        fail(format_args!("SHA-256 differs from the signed identity"));
    }
    let signed = trailer.signed_bytes();
    let (ok, check) = measure(&timer, || {
        ed25519_dalek::VerifyingKey::from_bytes(&keys[0].0)
            .and_then(|k| {
                k.verify_strict(
                    black_box(&signed),
                    &ed25519_dalek::Signature::from_bytes(&trailer.signature),
                )
            })
            .is_ok()
    });
    if !ok {
        fail(format_args!("Ed25519 check failed"));
    }
    let verifier = Verifier::new(&keys, trailer.model_version);
    let (verified, total) = measure(&timer, || Model::micro_verified(black_box(blob), &verifier));
    match verified {
        Ok((_, v)) if v.model_version == Some(trailer.model_version) => {}
        _ => fail(format_args!(
            "Model::micro_verified refused the signed blob"
        )),
    }
    let (parsed, validate) = measure(&timer, || Model::micro(black_box(blob)).is_ok());
    if !parsed {
        fail(format_args!("Model::micro refused the signed blob"));
    }
    let newer = Verifier::new(&keys, trailer.model_version + 1);
    let refused = Model::micro_verified(blob, &newer).err();
    if refused
        != Some(Error::VersionBelowMinimum {
            found: trailer.model_version,
            minimum: trailer.model_version + 1,
        })
    {
        fail(format_args!("a rollback was not refused: {:?}", refused));
    }
    let other = [PinnedKey([0x11; 32])];
    if Model::micro_verified(blob, &Verifier::new(&other, 0)).err() != Some(Error::UnknownKey) {
        fail(format_args!("a foreign key was not refused"));
    }
    hprintln!(
        "verify bytes={} sha256={} ed25519={} micro_verified={} micro={} (instructions)",
        split,
        hash,
        check,
        total,
        validate
    );
    hprintln!("PASS");
    debug::exit(debug::EXIT_SUCCESS);
    radarloc_firmware::halt()
}
