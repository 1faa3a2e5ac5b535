//! Geometry: rays, bounds and floating-point helpers.

mod bounds;
pub mod float;
pub mod offset;
mod ray;
mod rng;
mod vector;

pub use bounds::Aabb;
pub use offset::{offset_ray_origin, robust_origin, spawn_ray, spawn_ray_to};
pub use ray::{MAX_COORDINATE, Ray};
pub use rng::SplitMix64;
pub use vector::normalize_robust;

pub use glam::Vec3;
