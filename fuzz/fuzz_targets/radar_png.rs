#![no_main]
//! libFuzzer target `radar_png`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("radar_png").map(|t| (t.run)(data));
});
