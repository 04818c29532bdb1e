//! Fuzz target: see `quirk_merge_fuzz::harness::pieces` for what is checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    quirk_merge_fuzz::harness::pieces(data);
});
