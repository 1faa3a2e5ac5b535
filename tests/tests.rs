//! Integration tests: one binary, one module per topic.

mod util;

mod agreement;
mod bad_input;
mod budget;
mod conductor;
mod files_and_messages;
mod fuzz_replay;
mod gltf_hardening;
mod instancing;
mod loaders;
mod render;
#[cfg(feature = "cli")]
mod repro;
mod spectral;
mod stability;
mod textures;
mod watertight;
