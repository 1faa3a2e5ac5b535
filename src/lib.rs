//! snell: a Whitted ray tracer for real scenes.
//!
//! Data flows one way: [`scene`] loads models, [`accel`] answers ray queries
//! (Intel Embree or our own BVH, behind one trait), the integrator shades,
//! and the film stores and writes the image.
//!
//! The names to start from are here: [`load()`] a scene file or model (or take a
//! [`scene::builtin`] one), change its [`RenderSettings`], [`render`] it, and write the
//! [`Render`]'s [`Film`]. Nothing is printed: the loader's and the render's warnings
//! come back with their results.
//!
//! ```
//! # fn main() -> snell::Result<()> {
//! let mut scene = snell::scene::builtin::by_name("showcase").expect("a built-in scene");
//! (scene.settings.width, scene.settings.height, scene.settings.spp) = (32, 24, 1);
//! scene.settings.accel = Some(snell::Backend::Bvh);
//! let render = snell::render(&scene, &snell::RenderOptions::default())?;
//! assert!(render.is_complete() && render.warnings.is_empty());
//! assert_eq!((render.film.width(), render.film.height()), (32, 24));
//! # Ok(()) }
//! ```
//!
//! From a file, to a file:
//!
//! ```no_run
//! # fn main() -> snell::Result<()> {
//! use std::path::Path;
//! let loaded = snell::load(Path::new("scenes/cornell-box.toml"), &snell::LoadOptions::default())?;
//! for w in &loaded.warnings {
//!     eprintln!("warning: {w}");
//! }
//! let render = snell::render(&loaded.scene, &snell::RenderOptions::default())?;
//! render.film.write(Path::new("cornell-box.png"))?;
//! # Ok(()) }
//! ```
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

pub use accel::Backend;
pub use error::{Error, Result};
pub use film::Film;
pub use integrator::{Render, RenderOptions, render};
pub use scene::{LoadOptions, Loaded, RenderSettings, Scene, load};

/// This crate's version, as in `Cargo.toml`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
