//! Geometry: rays, bounds, floating-point helpers, and the shapes with the hits rays make
//! on them. Nothing here imports anything else of the crate's.

mod bounds;
pub mod float;
pub mod offset;
mod ray;
mod rng;
pub mod shape;
mod vector;

pub use bounds::Aabb;
pub use offset::{SpawnPoint, offset_ray_origin, robust_origin, spawn_ray, spawn_ray_to};
pub use ray::{MAX_COORDINATE, Ray, shadow_t_max};
pub use rng::SplitMix64;
pub use shape::{Hit, Instance, Shape, Sphere, TriangleMesh, prototype_mask, triangle_normal};
pub use vector::normalize_robust;

pub use glam::Vec3;
