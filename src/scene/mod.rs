//! Scene input: geometry, materials, lights, camera and settings, as loaded from glTF,
//! OBJ+MTL and TOML scene files. Everything after this stage reads a [`Scene`].

pub mod budget;
pub mod builtin;
pub(crate) mod camera;
pub mod defaults;
mod emitters;
pub mod load;
pub mod rebase;
pub mod settings;

use std::path::PathBuf;
use std::sync::Arc;

pub use camera::{Camera, Fov, Projection, SceneCamera};
pub use emitters::emitters;
pub use load::{LoadOptions, Loaded, load};
pub use settings::RenderSettings;

use glam::{DVec3, Mat4, Vec2, Vec3, Vec4};
use rayon::prelude::*;

use crate::color::Rgb;
use crate::geom::shape::{SurfacePoint, TexPoint, VertexData};
use crate::geom::{Aabb, Hit, Instance, Ray, Shape, Sphere, TriangleMesh, prototype_mask};
use crate::shading::environment::Environment;
use crate::shading::light::{Illuminant, Light};
use crate::shading::material::{Material, Model};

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

impl Surface {
    /// The per-vertex data, as the shapes read it.
    #[inline]
    #[must_use]
    pub fn vertex_data(&self) -> VertexData<'_> {
        VertexData { normals: self.normals.as_deref(), uvs: &self.uvs, tangents: self.tangents.as_deref() }
    }
}

/// A scene ready to render.
///
/// # Geometry ids
/// Hits name what they hit by a geometry id ([`crate::accel::Hit::geom_id`]):
/// `0..shapes.len()` are the shapes themselves, `shapes.len() + k` is
/// `instances[k]`. A shape some instance points to is a prototype, in object space,
/// drawn only through its instances; every other shape is in world space.
///
/// # Coordinates
/// "World space" is the scene's own frame: the user's coordinates minus
/// [`Scene::origin`] (zero unless a loader or [`Scene::camera_relative`] moved it; see
/// [`rebase`]).
/// [`Scene::placement`] resolves an id, [`Scene::surface`] finds its shading attributes.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Geometry, in world space except for the prototypes of `instances`.
    pub shapes: Vec<Shape>,
    /// Shading attributes, one per shape (instances share their prototype's).
    pub surfaces: Vec<Surface>,
    /// Shapes placed by transforms (glTF meshes used by several nodes); empty for
    /// scenes without instancing.
    pub instances: Vec<Instance>,
    /// Materials, indexed by [`Surface::material`].
    pub materials: Vec<Material>,
    /// Light sources.
    pub lights: Vec<Light>,
    /// `lights` are the default key and fill ([`defaults`]), made because nothing else
    /// lit the scene.
    pub default_lights: bool,
    /// What rays that leave the scene see (`None`: black).
    pub environment: Option<Environment>,
    /// The camera rendered (`None`: a default one framing the scene is made at render
    /// time): the first of `cameras` unless the scene file or
    /// [`Scene::select_camera`] chose another.
    pub camera: Option<Camera>,
    /// Every camera the scene's file defines, named, in order (empty for a model
    /// without cameras and for scenes made in code, whose `camera` may still be set).
    pub cameras: Vec<SceneCamera>,
    /// How to render.
    pub settings: RenderSettings,
    /// The file the scene came from.
    pub source: Option<PathBuf>,
    /// Where the scene's coordinates are centred, in the user's own: every position
    /// above is relative to it (zero for the user's coordinates; see [`rebase`]).
    pub origin: DVec3,
}

impl Scene {
    /// Bounds of all valid geometry, in world space: for instanced triangles, the box of
    /// their transformed vertices (as the flattened scene's); for instanced spheres, of
    /// the transformed corners of their box.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        let prototype = self.prototypes();
        let shapes = self.shapes.iter().zip(&prototype).filter(|(_, p)| !**p).map(|(s, _)| s.bounds());
        let world = shapes.fold(Aabb::EMPTY, Aabb::union);
        if self.instances.is_empty() {
            return world;
        }
        // Per prototype mesh, the vertices of its valid triangles, each once.
        let vertices: Vec<Vec<Vec3>> = self
            .shapes
            .iter()
            .zip(&prototype)
            .map(|(s, &p)| match s {
                Shape::Triangles(m) if p => {
                    let mut used = vec![false; m.positions.len()];
                    for k in (0..m.len()).filter(|&k| m.is_valid_triangle(k)) {
                        for i in m.indices[k] {
                            used[i as usize] = true;
                        }
                    }
                    m.positions.iter().zip(used).filter(|(_, u)| *u).map(|(p, _)| *p).collect()
                }
                _ => Vec::new(),
            })
            .collect();
        let placed = self
            .instances
            .par_iter()
            .filter_map(|i| match self.shapes.get(i.shape() as usize)? {
                Shape::Triangles(_) => Some(
                    vertices[i.shape() as usize]
                        .iter()
                        .fold(Aabb::EMPTY, |b, p| b.grow(i.to_world().transform_point3(*p))),
                ),
                s @ Shape::Spheres(_) => Some(i.world_bounds(s.bounds())),
            })
            .reduce(|| Aabb::EMPTY, Aabb::union);
        world.union(placed)
    }

    /// Per shape, whether it is a prototype of some instance (drawn only through them).
    #[must_use]
    pub fn prototypes(&self) -> Vec<bool> {
        prototype_mask(self.shapes.len(), &self.instances)
    }

    /// Number of geometry ids: shapes and instances.
    #[must_use]
    pub fn geometry_count(&self) -> usize {
        self.shapes.len() + self.instances.len()
    }

    /// The shape index and instance (if any) of geometry id `geom_id`, or `None` for
    /// ids out of range.
    #[inline]
    #[must_use]
    pub fn placement(&self, geom_id: u32) -> Option<(u32, Option<&Instance>)> {
        let g = geom_id as usize;
        if g < self.shapes.len() {
            return Some((geom_id, None));
        }
        let instance = self.instances.get(g - self.shapes.len())?;
        Some((instance.shape(), Some(instance)))
    }

    /// The instance geometry id `geom_id` names, if it names one.
    #[inline]
    #[must_use]
    pub fn instance(&self, geom_id: u32) -> Option<&Instance> {
        (geom_id as usize).checked_sub(self.shapes.len()).and_then(|k| self.instances.get(k))
    }

    /// Where `hit` (of `ray`) is on the scene's geometry, ready to shade: each shape
    /// computes its own ([`Shape::surface_point`], [`Instance::surface_point`]); a hit
    /// whose geometry does not exist is taken at o + t·d.
    #[must_use]
    pub fn surface_point(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let Some((shape_id, instance)) = self.placement(hit.geom_id) else { return SurfacePoint::on_ray(ray, hit) };
        let Some(shape) = self.shapes.get(shape_id as usize) else { return SurfacePoint::on_ray(ray, hit) };
        let vertex = self.surfaces.get(shape_id as usize).map(Surface::vertex_data).unwrap_or_default();
        match instance {
            Some(i) => i.surface_point(ray, hit, shape, &vertex),
            None => shape.surface_point(ray, hit, &vertex),
        }
    }

    /// The bytes of the triangle meshes' indices, positions and shading normals: what
    /// [`Scene::surface_point`] reads of them.
    #[must_use]
    pub fn mesh_bytes(&self) -> usize {
        let vec3 = size_of::<Vec3>();
        let normals = |g: usize| self.surfaces.get(g).and_then(|s| s.normals.as_ref()).map_or(0, Vec::len);
        self.shapes
            .iter()
            .enumerate()
            .map(|(g, shape)| match shape {
                Shape::Triangles(m) => {
                    (m.indices.len() * size_of::<[u32; 3]>()) + (m.positions.len() + normals(g)) * vec3
                }
                _ => 0,
            })
            .sum()
    }

    /// Reads what [`Scene::surface_point`] will read of `hit`'s triangle (its
    /// indices, then its vertices' positions and normals), returning a sum of them that
    /// means nothing. Done for many hits ahead of shading them, their cache misses
    /// overlap.
    #[inline]
    #[must_use]
    pub fn touch(&self, hit: &Hit) -> f32 {
        let Some((g, _)) = self.placement(hit.geom_id) else { return 0.0 };
        let Some(Shape::Triangles(mesh)) = self.shapes.get(g as usize) else { return 0.0 };
        let Some(idx) = mesh.indices.get(hit.prim_id as usize) else { return 0.0 };
        let normals = self.surfaces.get(g as usize).and_then(|s| s.normals.as_deref()).unwrap_or_default();
        idx.iter()
            .map(|&k| {
                let p = mesh.positions.get(k as usize).map_or(0.0, |p| p.x);
                p + normals.get(k as usize).map_or(0.0, |n| n.x)
            })
            .sum()
    }

    /// The texture-space data of `hit` at `sp` (its [`Scene::surface_point`]) for a ray
    /// of unit direction `d` whose cone is `width` wide there.
    #[must_use]
    pub fn tex_point(&self, sp: &SurfacePoint, hit: &Hit, d: Vec3, width: f32) -> TexPoint {
        let Some((shape_id, instance)) = self.placement(hit.geom_id) else { return TexPoint::at(sp.p, sp.ns) };
        let Some(shape) = self.shapes.get(shape_id as usize) else { return TexPoint::at(sp.p, sp.ns) };
        let vertex = self.surfaces.get(shape_id as usize).map(Surface::vertex_data).unwrap_or_default();
        match instance {
            Some(i) => i.tex_point(sp, hit, shape, &vertex, (d, width)),
            None => {
                let mut q = shape.tex_point(sp, hit, &vertex, d, width);
                // 3D textures of world-space shapes stay in the user's coordinates.
                if self.origin != DVec3::ZERO {
                    q.p = (q.p.as_dvec3() + self.origin).as_vec3();
                }
                q
            }
        }
    }

    /// The shading attributes of geometry id `geom_id` (an instance's are its prototype's).
    #[inline]
    #[must_use]
    pub fn surface(&self, geom_id: u32) -> Option<&Surface> {
        self.placement(geom_id).and_then(|(s, _)| self.surfaces.get(s as usize))
    }

    /// Triangles stored (each prototype once) and triangles drawn (each prototype once
    /// per instance), counting every triangle of the meshes.
    #[must_use]
    pub fn triangle_counts(&self) -> (usize, usize) {
        let tris = |s: &Shape| if let Shape::Triangles(m) = s { m.len() } else { 0 };
        let prototype = self.prototypes();
        let stored: usize = self.shapes.iter().map(tris).sum();
        let flat: usize = self.shapes.iter().zip(&prototype).filter(|(_, p)| !**p).map(|(s, _)| tris(s)).sum();
        let placed: usize = self.instances.iter().filter_map(|i| self.shapes.get(i.shape() as usize)).map(tris).sum();
        (stored, flat + placed)
    }

    /// Removes the instances: each becomes a world-space copy of its prototype
    /// (positions, normals and tangents transformed, winding flipped under mirroring),
    /// placed after the other shapes, and the prototypes are dropped. Geometry ids change.
    ///
    /// # Errors
    /// When the copies, with the accelerator over them, would be over the memory limit
    /// of the scene's settings ([`budget::Estimate::flattened`]), before anything is
    /// copied: [`crate::Error::Load`] naming the scene's file, else
    /// [`crate::Error::Invalid`]. The scene is then unchanged.
    pub fn flatten(&mut self) -> crate::Result<()> {
        if self.instances.is_empty() {
            return Ok(());
        }
        if let Some(why) = budget::Estimate::flattened(self).over(&self.settings.limits()) {
            let n = self.instances.len();
            return Err(budget::scene_error(self, format!("flattening its {n} instances: the scene then {why}")));
        }
        let prototype = self.prototypes();
        let shapes = std::mem::take(&mut self.shapes);
        let surfaces = std::mem::take(&mut self.surfaces);
        let mut copies: Vec<(Shape, Surface)> = Vec::new();
        for instance in std::mem::take(&mut self.instances) {
            let k = instance.shape() as usize;
            if let (Some(shape), Some(surface)) = (shapes.get(k), surfaces.get(k)) {
                copies.push(placed(shape, surface, &instance));
            }
        }
        for ((shape, surface), p) in shapes.into_iter().zip(surfaces).zip(prototype) {
            if !p {
                self.shapes.push(shape);
                self.surfaces.push(surface);
            }
        }
        for (shape, surface) in copies {
            self.shapes.push(shape);
            self.surfaces.push(surface);
        }
        Ok(())
    }
}

/// A world-space copy of `shape` (with `surface`) placed by `instance`. Spheres keep
/// their shape only under similarity transforms (the radius scales by |det|^⅓).
fn placed(shape: &Shape, surface: &Surface, instance: &Instance) -> (Shape, Surface) {
    let m = Mat4::from(instance.to_world());
    match shape {
        Shape::Triangles(mesh) => {
            let mut data = load::meshdata::MeshData {
                positions: mesh.positions.clone(),
                indices: mesh.indices.clone(),
                normals: surface.normals.clone(),
                uvs: surface.uvs.clone(),
                tangents: surface.tangents.clone(),
            };
            data.transform(m);
            data.into_shape(surface.material)
        }
        Shape::Spheres(spheres) => {
            let scale = instance.to_world().matrix3.determinant().abs().cbrt();
            let moved =
                spheres.iter().map(|s| Sphere { center: m.transform_point3(s.center), radius: s.radius * scale });
            (Shape::Spheres(Arc::new(moved.collect())), surface.clone())
        }
    }
}
