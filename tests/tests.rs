//! Integration tests: one binary, one module per topic.

mod util;

mod agreement;
mod bad_input;
mod gltf_hardening;
mod instancing;
mod loaders;
mod render;
mod repro;
mod spectral;
mod stability;
mod textures;
mod watertight;
