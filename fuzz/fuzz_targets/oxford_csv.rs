#![no_main]
//! libFuzzer target `oxford_csv`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("oxford_csv").map(|t| (t.run)(data));
});
