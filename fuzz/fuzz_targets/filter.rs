#![no_main]
//! libFuzzer target `filter`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("filter").map(|t| (t.run)(data));
});
