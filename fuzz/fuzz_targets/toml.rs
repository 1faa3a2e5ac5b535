//! Fuzz target: the toml loader, from bytes to a 16×16 render at 1 spp on every backend
//! (see `harness.rs` for how the bytes become files).
#![no_main]

include!("../harness.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| run(Format::Toml, data));
