//! Scene input: geometry, materials, lights, camera and settings, as loaded from glTF,
//! OBJ+MTL and TOML scene files. Everything after this stage reads a [`Scene`].

pub mod camera;
pub mod defaults;
mod diag;
pub mod generate;
pub mod gltf;
mod gltf_doc;
mod gltf_material;
pub mod light;
mod load;
pub mod material;
mod meshdata;
mod mtl;
pub mod obj;
mod scene_defs;
pub mod scene_file;
mod scene_values;
pub mod settings;
mod shape;
pub mod showcase;
mod tangents;
mod uri;

use std::path::PathBuf;

pub use camera::{Camera, Fov, Projection};
pub use light::Light;
pub use load::{load, load_with_warnings};
pub use material::{Material, Model, Rgb};
pub use settings::RenderSettings;
pub use shape::{Shape, Sphere, TriangleMesh};

use glam::{Vec2, Vec3, Vec4};

use crate::geom::Aabb;

/// Shading attributes of one shape: its material and per-vertex data (indexed like the
/// mesh's positions; `None` where the file has none and nothing needs them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Surface {
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// Unit shading normals per vertex (flat shading when `None`).
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates per vertex, one array per UV set (only when a texture uses them).
    pub uvs: Vec<Vec<Vec2>>,
    /// Tangents per vertex, xyz unit and w = ±1 the bitangent sign (only with a normal map).
    pub tangents: Option<Vec<Vec4>>,
}

/// A scene ready to render.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Geometry; a shape's index is the geometry id hits report.
    pub shapes: Vec<Shape>,
    /// Shading attributes, one per shape.
    pub surfaces: Vec<Surface>,
    /// Materials, indexed by [`Surface::material`].
    pub materials: Vec<Material>,
    /// Light sources.
    pub lights: Vec<Light>,
    /// The camera (`None`: a default one framing the scene is made at render time).
    pub camera: Option<Camera>,
    /// How to render.
    pub settings: RenderSettings,
    /// The file the scene came from.
    pub source: Option<PathBuf>,
}

impl Scene {
    /// Bounds of all valid geometry.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.shapes.iter().fold(Aabb::EMPTY, |b, s| b.union(s.bounds()))
    }
}
