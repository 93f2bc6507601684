//! Any bytes as a .glb source: the bake's import must return a model or an error, never panic,
//! hang or allocate beyond what the bytes hold.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::import("fuzzed.glb", data));
