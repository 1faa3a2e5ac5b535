//! Loading a scene from a file: TOML scene files, glTF and OBJ models.
//!
//! [`load`] picks the loader by the file's extension (`.toml`, `.gltf`, `.glb`,
//! `.obj`, any case) and checks that the content matches it. A bare model lists its
//! cameras ([`Scene::cameras`]; glTF only) and renders the first; it gets what it lacks
//! from [`add_defaults`](crate::scene::defaults::add_defaults): a camera framing it
//! (not listed), and lights. Warnings (a missing texture, dropped triangles, an ignored extension...) are
//! returned with the scene ([`Loaded::warnings`], one line each, `file: message`); the
//! library prints nothing.

pub(crate) mod diag;
pub mod gltf;
pub(crate) mod meshdata;
pub mod obj;
pub(crate) mod tangents;
pub mod toml;
pub mod up;
pub(crate) mod uri;

use std::path::Path;
use std::sync::Arc;

use glam::{Affine3A, DVec3, Mat3, Mat4};

use self::diag::Warnings;
use self::meshdata::MeshData;
pub use self::up::UpAxis;
use crate::geom::{Instance, Shape, Sphere, TriangleMesh};
use crate::scene::{Camera, Scene, SceneCamera, defaults};
use crate::shading::light::Light;
use crate::{Error, Result};

/// A model file's content before a scene file places it.
#[derive(Debug)]
pub(crate) struct Model {
    /// Shapes, surfaces, materials and lights (its camera and camera list are left
    /// empty: see `cameras`).
    pub scene: Scene,
    /// Every camera the model defines, in the order they were found.
    pub cameras: Vec<NamedCamera>,
}

/// A camera from a model, with how a scene file can pick it.
#[derive(Clone, Debug)]
pub(crate) struct NamedCamera {
    /// Index in the model's camera list (glTF `cameras`).
    pub index: usize,
    /// The camera's name, else its node's.
    pub name: Option<String>,
    /// The camera, in world space.
    pub camera: Camera,
}

impl NamedCamera {
    /// The camera as a scene lists it at `position`: named by its own name, else
    /// [`SceneCamera::default_name`].
    pub(crate) fn listed(self, position: usize) -> SceneCamera {
        SceneCamera { name: self.name.unwrap_or_else(|| SceneCamera::default_name(position)), camera: self.camera }
    }
}

/// The kinds of file [`load`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// A TOML scene file.
    SceneFile,
    /// glTF 2.0 (JSON or binary).
    Gltf,
    /// Wavefront OBJ (+ MTL).
    Obj,
}

/// The kind of `path`, by its extension.
pub(crate) fn kind(path: &Path) -> Result<Kind> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("toml") => Ok(Kind::SceneFile),
        Some("gltf" | "glb") => Ok(Kind::Gltf),
        Some("obj") => Ok(Kind::Obj),
        Some(other) => {
            Err(Error::load(path, format!("unknown file type '.{other}' (expected .toml, .gltf, .glb or .obj)")))
        }
        None => Err(Error::load(path, "no file extension (expected .toml, .gltf, .glb or .obj)")),
    }
}

/// Loads a model file (glTF or OBJ) as it is: no defaults added.
pub(crate) fn load_model(path: &Path, warnings: &mut Warnings) -> Result<Model> {
    match kind(path)? {
        Kind::Gltf => gltf::load_model(path, warnings),
        Kind::Obj => obj::load_model(path, warnings),
        Kind::SceneFile => Err(Error::load(path, "a scene file cannot be used as a model")),
    }
}

/// How [`load`] loads a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// The memory limit that scene files' includes and meshes are held to while they
    /// load (`None`: the scene file's `[render] memory_limit`, else the default of
    /// [`crate::scene::budget`]): set it to the limit the render will have.
    pub memory_limit: Option<u64>,
    /// A bare model's up axis, turned to +Y before it is framed (`None`: +Y, with a
    /// warning when its bounds suggest otherwise; see [`up`]). Scene files give it per
    /// model (`up = "z"` on an include) and refuse this one.
    pub up: Option<UpAxis>,
}

/// A loaded scene, and what the loader has to say about it.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scene, ready to render.
    pub scene: Scene,
    /// What was approximated or left out (a missing texture, dropped triangles, an
    /// ignored extension...), one line each, naming the file: `file: message`.
    pub warnings: Vec<String>,
}

impl Model {
    /// Turns the model by the linear map `m` (no translation: see [`Model::shift`]),
    /// about the origin of the user's coordinates: the shapes drawn once (with their
    /// normals and tangents; not the prototypes of instances, which stay in object
    /// space), instances, lights, cameras, and the model's own origin.
    pub(crate) fn transform(&mut self, m: Mat4) {
        debug_assert_eq!(m.w_axis, glam::Vec4::W, "a linear map");
        if m == Mat4::IDENTITY {
            return;
        }
        let prototype = self.scene.prototypes();
        let scene = &mut self.scene;
        scene.origin = Mat3::from_mat4(m).as_dmat3() * scene.origin;
        let to_world = Affine3A::from_mat4(m);
        // Both transforms are invertible; a product that under- or overflows is not.
        let placed = scene.instances.iter().filter_map(|i| Instance::new(i.shape(), to_world * i.to_world()));
        scene.instances = placed.collect();
        let shapes = scene.shapes.iter_mut().zip(scene.surfaces.iter_mut()).zip(&prototype);
        for ((shape, surface), _) in shapes.filter(|(_, p)| !**p) {
            *shape = match std::mem::replace(shape, Shape::Spheres(Arc::new(Vec::new()))) {
                Shape::Triangles(mesh) => {
                    let mesh = Arc::try_unwrap(mesh).unwrap_or_else(|a| (*a).clone());
                    let mut data = MeshData {
                        positions: mesh.positions,
                        indices: mesh.indices,
                        normals: surface.normals.take(),
                        uvs: Vec::new(),
                        tangents: surface.tangents.take(),
                    };
                    data.transform(m);
                    surface.normals = data.normals;
                    surface.tangents = data.tangents;
                    Shape::Triangles(Arc::new(TriangleMesh::new(data.positions, data.indices)))
                }
                Shape::Spheres(s) => {
                    let scale = Mat3::from_mat4(m).determinant().abs().cbrt();
                    let moved =
                        s.iter().map(|s| Sphere { center: m.transform_point3(s.center), radius: s.radius * scale });
                    Shape::Spheres(Arc::new(moved.collect()))
                }
            };
        }
        for light in &mut scene.lights {
            match light {
                Light::Point { position, .. } => *position = m.transform_point3(*position),
                Light::Spot { position, direction, .. } => {
                    *position = m.transform_point3(*position);
                    *direction = m.transform_vector3(*direction).normalize_or(*direction);
                }
                Light::Directional { direction, .. } => {
                    *direction = m.transform_vector3(*direction).normalize_or(*direction)
                }
                Light::Area(a) => a.shape = a.shape.transformed(&m),
            }
        }
        for c in &mut self.cameras {
            let (_, r, t) = (m * c.camera.to_world).to_scale_rotation_translation();
            c.camera.to_world = Mat4::from_rotation_translation(r.normalize(), t);
        }
    }

    /// Moves the model by `d` in its own coordinates ([`Scene::shift`]), its cameras
    /// too.
    pub(crate) fn shift(&mut self, d: DVec3) {
        self.scene.shift(d);
        for c in &mut self.cameras {
            let eye = (c.camera.to_world.w_axis.truncate().as_dvec3() + d).as_vec3();
            c.camera.to_world.w_axis = eye.extend(1.0);
        }
    }
}

/// Loads `path` as a scene: a `.toml` scene file, or a `.gltf`/`.glb`/`.obj` model.
///
/// # Errors
/// [`Error::Load`] naming the file and the place in it.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    let mut warnings = Warnings::default();
    let scene = match kind(path)? {
        Kind::SceneFile => {
            if let Some(up) = options.up {
                let message = format!(
                    "an up axis ({up}) is for a bare model; in a scene file give it on the include (up = \"{up}\")"
                );
                return Err(Error::load(path, message));
            }
            toml::load(path, options, &mut warnings)?
        }
        kind @ (Kind::Gltf | Kind::Obj) => {
            let mut model = load_model(path, &mut warnings)?;
            match options.up {
                Some(up) => model.transform(up.to_y()),
                // glTF is +Y up by definition; OBJ has no convention, so a hint.
                None if kind == Kind::Obj => {
                    if let Some(hint) = up::suggestion(&model.scene.bounds()) {
                        warnings.add(path, hint);
                    }
                }
                None => {}
            }
            let mut scene = model.scene;
            if scene.shapes.is_empty() {
                let why = warnings.about(path);
                let why = if why.is_empty() { String::new() } else { format!(" ({})", why.join("; ")) };
                return Err(Error::load(path, format!("nothing to render: no triangles in the model{why}")));
            }
            scene.cameras = model.cameras.into_iter().enumerate().map(|(i, c)| c.listed(i)).collect();
            scene.camera = scene.cameras.first().map(|c| c.camera.clone());
            defaults::add_defaults(&mut scene);
            scene
        }
    };
    Ok(Loaded { scene, warnings: warnings.into_lines() })
}
