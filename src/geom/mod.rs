//! Geometry: rays, bounds and floating-point helpers.

mod bounds;
pub mod float;
mod ray;
mod rng;

pub use bounds::Aabb;
pub use ray::Ray;
pub use rng::SplitMix64;

pub use glam::Vec3;
