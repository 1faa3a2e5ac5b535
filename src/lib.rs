//! snell: a Whitted ray tracer for real scenes.
//!
//! Data flows one way: [`scene`] loads models, [`accel`] answers ray queries
//! (Intel Embree or our own BVH, behind one trait), the integrator shades,
//! and the film stores and writes the image.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod accel;
pub mod color;
pub mod error;
pub mod files;
pub mod film;
pub mod geom;
pub mod integrator;
pub mod memory;
pub mod scene;
pub mod shading;

pub use error::{Error, Result};

/// This crate's version, as in `Cargo.toml`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
