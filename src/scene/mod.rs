//! Scene input: the geometry that the accelerators are built over.
//!
//! Loaders (glTF, OBJ, TOML scene files) produce [`Shape`]s; everything after
//! the scene stage sees only these.

pub mod generate;
pub mod gltf;
mod shape;

pub use shape::{Shape, Sphere, TriangleMesh};
