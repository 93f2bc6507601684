//! Any bytes as a baked asset (what the runtime's `load_model` reads): an error or an asset,
//! never a panic, a hang, or an allocation beyond what the bytes hold.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let path = common::anchored("fuzzed.glb");
    let _ = sketch_formats::parse_baked(data, &path, &sketch_formats::ReadPolicy::default());
});
