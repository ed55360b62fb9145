//! `include/radarloc.h` is exactly what cbindgen makes of
//! `radarloc-core/src/capi/{mod,filter}.rs` with `cbindgen.toml`.
//! Regenerate with `RADARLOC_BLESS=1 cargo test -p radarloc-capi --test header`.

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        // The module root only: cbindgen follows its `mod` declarations
        // (filter, init, rows), so each function is declared once.
        .with_src(dir.join("../radarloc-core/src/capi/mod.rs"))
        .generate()
        .expect("cbindgen")
        .write(&mut generated);
    let path = dir.join("include/radarloc.h");
    if std::env::var_os("RADARLOC_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write header");
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/radarloc.h is stale: run RADARLOC_BLESS=1 cargo test -p radarloc-capi --test header"
    );
}
