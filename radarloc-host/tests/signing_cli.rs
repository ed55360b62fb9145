//! `radarloc keygen`, `sign`, `verify` and `pack --sign-key` with a key
//! pair made at test time: a signed blob verifies and localizes exactly as
//! the unsigned one; rollback, a foreign key, a tampered byte and a missing
//! signature are refused with the core's error named; `pack --sign-key`
//! equals `pack` then `sign`.

mod common;

use common::{ok, root, run};

fn refused(args: &[&str], variant: &str) {
    let o = run(args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(
        stderr.contains(variant),
        "{args:?}: expected {variant}: {stderr}"
    );
}

#[test]
fn sign_verify_and_refusals() {
    let t = tempfile::tempdir().unwrap();
    let p = |name: &str| t.path().join(name).to_string_lossy().into_owned();
    let unsigned = root()
        .join("fixtures/models/micro.rlm")
        .to_string_lossy()
        .into_owned();
    ok(&["keygen", "--out", &p("a")]);
    ok(&["keygen", "--out", &p("b")]);
    let out = ok(&[
        "sign",
        "--key",
        &p("a.key.pem"),
        "--version",
        "5",
        &unsigned,
        "--out",
        &p("s.rlm"),
    ]);
    assert!(out.contains("model version 5"), "{out}");
    let out = ok(&[
        "verify",
        "--pubkey",
        &p("b.pub.pem"),
        "--pubkey",
        &p("a.pub.bin"),
        "--min-version",
        "5",
        &p("s.rlm"),
    ]);
    assert!(out.contains("signature OK"), "{out}");
    refused(
        &[
            "verify",
            "--pubkey",
            &p("a.pub.pem"),
            "--min-version",
            "6",
            &p("s.rlm"),
        ],
        "VersionBelowMinimum",
    );
    refused(
        &["verify", "--pubkey", &p("b.pub.pem"), &p("s.rlm")],
        "UnknownKey",
    );
    refused(
        &["verify", "--pubkey", &p("a.pub.pem"), &unsigned],
        "SignatureRequired",
    );
    let mut bytes = std::fs::read(p("s.rlm")).unwrap();
    bytes[4096] ^= 1;
    std::fs::write(p("t.rlm"), &bytes).unwrap();
    refused(
        &["verify", "--pubkey", &p("a.pub.pem"), &p("t.rlm")],
        "DigestMismatch",
    );
    // The private key is not a public key, and a public key cannot sign.
    refused(
        &[
            "sign",
            "--key",
            &p("a.pub.pem"),
            "--version",
            "1",
            &unsigned,
            "--out",
            &p("x.rlm"),
        ],
        "PKCS#8",
    );
    // The signed model computes exactly what the unsigned one does.
    let scan = root().join("fixtures/sim/2019-01-10-13-30-44/radar/1547127044000000.png");
    let scan = scan.to_string_lossy();
    let pose = |blob: &str| {
        ok(&["localize", "--model", blob, &scan])
            .lines()
            .nth(2)
            .unwrap_or_default()[..60]
            .to_string()
    };
    assert_eq!(pose(&unsigned), pose(&p("s.rlm")));
    // pack --sign-key ≡ pack, then sign.
    let weights = root()
        .join("fixtures/models/micro.safetensors")
        .to_string_lossy()
        .into_owned();
    let ranges = root()
        .join("fixtures/models/micro.ranges.json")
        .to_string_lossy()
        .into_owned();
    ok(&[
        "pack",
        "--weights",
        &weights,
        "--ranges",
        &ranges,
        "--out",
        &p("u.rlm"),
    ]);
    ok(&[
        "sign",
        "--key",
        &p("a.key.pem"),
        "--version",
        "9",
        &p("u.rlm"),
        "--out",
        &p("us.rlm"),
    ]);
    ok(&[
        "pack",
        "--weights",
        &weights,
        "--ranges",
        &ranges,
        "--sign-key",
        &p("a.key.pem"),
        "--model-version",
        "9",
        "--out",
        &p("ps.rlm"),
    ]);
    assert_eq!(
        std::fs::read(p("us.rlm")).unwrap(),
        std::fs::read(p("ps.rlm")).unwrap()
    );
}
