#![no_main]
//! libFuzzer target `blob`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("blob").map(|t| (t.run)(data));
});
