//! Integration tests: one binary, one module per topic.

mod util;

mod agreement;
mod area_lights;
mod bad_input;
mod bad_scene_file;
mod budget;
mod by_level;
mod cameras;
mod conductor;
mod dispersion;
mod environment;
mod environment_light;
mod far;
mod farm;
#[cfg(feature = "cli")]
mod farm_cli;
mod files_and_messages;
mod fuzz_replay;
mod gltf_hardening;
mod instancing;
mod iridescence;
mod k8s;
mod layers;
mod loaders;
mod mesh_lights;
mod render;
mod render_glass;
#[cfg(feature = "cli")]
mod repro;
mod slurm;
mod spectral;
mod stability;
mod textures;
mod up_axis;
mod watertight;
