#![no_main]
//! libFuzzer target `rows`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("rows").map(|t| (t.run)(data));
});
