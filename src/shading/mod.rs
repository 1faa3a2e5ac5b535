//! Shading: what the materials and lights of a [`crate::scene::Scene`] do with light.
//!
//! One concept per file: [`refraction`] (reflect, Snell's law), [`fresnel`](mod@fresnel) (exact and
//! Schlick), [`ior`] (n(λ)), [`ior_stack`] (nested media), [`normals`] (oriented
//! geometric and shading normals), [`light`] (irradiance from each light), [`area_light`]
//! (quads, disks and spheres, and sampling them), [`mesh_light`] (emitting meshes, with
//! [`spherical_triangle`]), [`thin_film`]
//! (interference of a film on dielectrics and conductors), and one file
//! per material model: [`material`] (`phong`, `mirror`, `dielectric`, `conductor`, behind one interface). Spectral transport:
//! [`spectrum`] (sampled wavelengths), [`rgb_to_spectrum`] (Smits), [`cie`] (CMFs, D65, sRGB; the CIE 1931 table in `cie_1931`).
//! Textures, normal and bump maps, Perlin noise: [`texture`]. The sky: [`environment`], and as a light,
//! [`environment_light`].

pub mod area_light;
pub mod cie;
mod cie_1931;
pub mod environment;
pub mod environment_light;
pub mod fresnel;
pub mod ior;
pub mod ior_stack;
pub mod light;
pub mod material;
pub mod mesh_light;
pub mod normals;
pub mod radiance;
pub mod refraction;
pub mod rgb_to_spectrum;
pub mod spectrum;
pub mod spherical_triangle;
pub mod texture;
pub mod thin_film;

pub use fresnel::{fresnel, fresnel_dielectric, fresnel_schlick};
pub use ior_stack::IorStack;
pub use light::{LightColor, LightSample};
pub use normals::Normals;
pub use refraction::{reflect, refract};
