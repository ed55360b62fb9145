#![no_main]
//! libFuzzer target `capi`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("capi").map(|t| (t.run)(data));
});
