#![no_main]
//! libFuzzer target `blob_resigned`: see `radarloc_fuzz::TARGETS`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = radarloc_fuzz::target("blob_resigned").map(|t| (t.run)(data));
});
