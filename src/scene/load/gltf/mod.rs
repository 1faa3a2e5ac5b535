//! glTF 2.0 models (`.gltf` with external or embedded buffers, `.glb`): every
//! triangle primitive of the default scene (else scene 0) in world space, with its
//! material, and the scene's cameras and `KHR_lights_punctual` lights.
//!
//! # Geometry
//! A mesh under one node: one [`Shape`](crate::geom::Shape) per primitive, in world space:
//! node matrices and TRS hierarchies are applied to positions, the inverse transpose to
//! normals, the linear part to tangents, and the winding flips under a mirroring
//! transform (negative determinant). Geometry drawn more than once is instanced, not
//! copied: primitives with the same content (mode, accessors read, material), under
//! several nodes or repeated by several meshes, become one prototype shape in the
//! mesh's own space, drawn by one [`Instance`] per use with its
//! node's world transform (the accelerators transform rays instead of triangles).
//! Content drawn once stays a world-space shape. A node whose transform
//! cannot be inverted (determinant 0, or an inverse that overflows) is skipped with a
//! warning naming it; NaN or infinite transforms are an error.
//! Triangle strips and fans become triangle lists; points and lines are
//! skipped with a warning. Normals are kept only when the file has them; UV sets only when a
//! texture reads them (a set the primitive lacks, or past the four snell keeps, is an
//! error); tangents only for normal maps, generated with MikkTSpace when
//! the file has none. Triangles with NaN/infinite vertices or zero area are dropped
//! and counted in one warning. Cycles in the node graph are an error; a node with two
//! parents is used once, with a warning.
//!
//! # Lights and units
//! Point, spot and directional lights shine down their node's −Z. glTF gives point
//! and spot intensity in candela and directional in lux; snell maps them one to one:
//! 1 cd ↦ 1 W/sr and 1 lx ↦ 1 W/m² in render units (as other renderers do), times
//! `color`. `range` is kept; spot cones are the glTF half-angles. A light that cannot
//! be rendered as meant is dropped with a warning saying why (non-finite position,
//! collapsed direction, negative or non-finite intensity or colour, cone angles out
//! of range, unknown type).
//!
//! # Cameras
//! Perspective cameras keep `yfov` as [`Fov::Vertical`](crate::scene::Fov) and `aspectRatio`
//! as [`Camera::aspect`](crate::scene::Camera); orthographic ones `xmag`/`ymag` as half
//! extents. The camera's node transform, less any scale, is its pose (looking down −Z).
//! Every camera node is listed in node order ([`Scene::cameras`](crate::scene::Scene)),
//! named by its camera's `name`, else its node's, else `camera N` (N its 0-based place
//! in the list); the first one is the scene's camera unless a scene file or
//! [`Scene::select_camera`](crate::scene::Scene::select_camera) picks another.
//!
//! # Materials
//! `base` is `baseColorFactor` (its texture multiplies the factor where a texture is
//! kept), m = metallic, r = roughness, α = r²:
//!
//! | glTF | snell |
//! |---|---|
//! | `KHR_materials_transmission` factor > 0 | [`Model::Dielectric`](crate::shading::material::Model): tint = base, n from `KHR_materials_ior` (default 1.5; 0 ↦ ∞) |
//! | … with `KHR_materials_dispersion` d > 0 | [`Ior::Abbe`](crate::shading::ior::Ior) { n_d: ior, v_d: 20/d } |
//! | … with `KHR_materials_volume` thickness > 0 | solid; attenuationColor/Distance ↦ [`Attenuation`](crate::shading::material::Attenuation) |
//! | … without volume, or thickness 0 | thin-walled |
//! | m ≥ 0.5 and r < 0.3 | [`Model::Conductor`](crate::shading::material::Model) with F₀ = base ([`Conductor::from_f0`](crate::shading::material::Conductor::from_f0): η = 1, k = 2√(F₀/(1 − F₀)), clamped to [0, 1]) |
//! | m ≥ 0.5, r ≥ 0.3 | Phong: diffuse = base·(1−m), specular = 0.04·(1−m) + base·m (base texture on both), exponent 2/α² − 2 |
//! | m < 0.5 | Phong: diffuse = base·(1−m) (base texture), specular as above, exponent 2/α² − 2; r < 0.3 adds a 0.04 mirror term |
//! | `KHR_materials_iridescence` factor > 0 on a dielectric or polished metal | [`ThinFilm`](crate::shading::thin_film::ThinFilm): ior, thickness = maximum (minimum to maximum by the thickness texture's G), strength = factor × R of its texture; ignored, with a warning, on Phong |
//! | emissiveFactor × `KHR_materials_emissive_strength` | emission (radiance), emissiveTexture multiplies it |
//! | normalTexture (+ scale) | normal map (linear), tangents from the file or MikkTSpace |
//! | doubleSided | `double_sided` |
//! | no material | [`Material::default`](crate::shading::material::Material) (grey Lambertian) |
//!
//! Exponents are clamped to [1, 10⁴]. Not mapped: metallicRoughnessTexture,
//! occlusionTexture, transmissionTexture, roughness of transmissive and polished-metal
//! surfaces, base color textures of polished metals and dielectrics, alpha modes.
//! Textures keep their sampler (wrap modes, nearest magnification), UV set and
//! `KHR_texture_transform` (offset, rotation, scale, texCoord override). Images are
//! referenced, not decoded: a file (confined to the model's folder) or embedded bytes.

mod buffer;
mod check;
mod content;
mod doc;
mod light;
mod material;
mod nodes;

use std::collections::HashMap;
use std::path::Path;

use glam::{Affine3A, Mat4, Vec2, Vec3, Vec4};
use gltf::mesh::{Mode, Semantic};

use crate::geom::{Instance, TriangleMesh};
use crate::scene::load::diag::Warnings;
use crate::scene::load::meshdata::{Dropped, MAX_UV_SETS, MeshData};
use crate::scene::load::{Model, NamedCamera, tangents};
use crate::scene::{Camera, Fov, Projection, Scene};
use crate::{Error, Result};
use content::{Content, accessor_classes};
use doc::{Doc, extension};
use light::{LightDef, punctual_lights};
use material::{Materials, Needs, UvUse};
use nodes::{anchor, walk};

/// Deepest node hierarchy followed; deeper graphs are an error.
const MAX_NODE_DEPTH: usize = 256;

/// Loads all triangles of the default scene (or the first scene) of a `.gltf`/`.glb`
/// file into one world-space mesh, applying node transforms. Positions and indices
/// only; invalid triangles are kept (the accelerators skip them). Returns the mesh and
/// the warnings (one line each, naming the file).
///
/// # Errors
/// [`Error::Load`] naming the file, and the mesh or accessor, when the file cannot be
/// read, is not glTF, or has out-of-range indices or missing buffers.
pub fn load_triangles(path: &Path) -> Result<(TriangleMesh, Vec<String>)> {
    let mut warnings = Warnings::default();
    let doc = doc::open(path, &mut warnings)?;
    let mut mesh = TriangleMesh::default();
    walk(&doc, glam::DVec3::ZERO, &mut warnings, &mut |node, world, warnings| {
        let Some(m) = node.mesh() else { return Ok(()) };
        for prim in m.primitives() {
            let Some(mut data) = primitive(&doc, &m, &prim, None, warnings)? else { continue };
            data.transform(world);
            let offset = u32::try_from(mesh.positions.len())
                .ok()
                .filter(|o| o.checked_add(data.positions.len() as u32).is_some())
                .ok_or_else(|| Error::load(path, "more than 2³² vertices in all"))?;
            mesh.positions.extend(data.positions);
            mesh.indices.extend(data.indices.into_iter().map(|t| t.map(|i| i + offset)));
        }
        Ok(())
    })?;
    Ok((mesh, warnings.into_lines()))
}

/// Loads a glTF model: shapes, surfaces, materials, lights and all cameras.
///
/// Primitives whose [`Content`] is drawn more than once (a mesh under several nodes,
/// or meshes repeating the same accessors) become one prototype shape with one
/// instance per draw; content drawn once is a world-space shape.
pub(crate) fn load_model(path: &Path, warnings: &mut Warnings) -> Result<Model> {
    let doc = doc::open(path, warnings)?;
    let mut b = Builder {
        doc: &doc,
        materials: Materials::new(&doc),
        lights: punctual_lights(&doc)?,
        classes: accessor_classes(&doc),
        draws: HashMap::new(),
        prototypes: HashMap::new(),
        scene: Scene { source: Some(path.to_path_buf()), ..Scene::default() },
        cameras: Vec::new(),
        dropped: Dropped::default(),
        skinned: false,
    };
    // This first walk converts the materials in the order the second meets them; its
    // own warnings come again in the second.
    let origin = anchor(&doc);
    b.scene.origin = origin;
    walk(&doc, origin, &mut Warnings::default(), &mut |node, _, _| b.count(node, warnings))?;
    walk(&doc, origin, warnings, &mut |node, world, warnings| {
        if let Some(m) = node.mesh() {
            b.mesh(node, &m, world, warnings)?;
        }
        b.camera(node, world, warnings);
        b.light(node, world, warnings)
    })?;
    if b.skinned {
        warnings.add(path, "skins and morph targets are not applied (the bind pose is rendered)");
    }
    if let Some(d) = b.dropped.describe() {
        warnings.add(path, d);
    }
    let mut scene = b.scene;
    scene.materials = b.materials.out;
    Ok(Model { scene, cameras: b.cameras })
}

/// The model being built from a document's nodes.
struct Builder<'d> {
    doc: &'d Doc,
    materials: Materials<'d>,
    lights: Vec<LightDef>,
    /// See [`accessor_classes`].
    classes: Vec<usize>,
    /// How often each content is drawn.
    draws: HashMap<Content, usize>,
    /// Prototype shapes of content drawn more than once; `None` for content without
    /// a surface.
    prototypes: HashMap<Content, Option<u32>>,
    scene: Scene,
    cameras: Vec<NamedCamera>,
    dropped: Dropped,
    skinned: bool,
}

impl Builder<'_> {
    /// Counts the draws of the primitives of `node`'s mesh.
    fn count(&mut self, node: &gltf::Node, warnings: &mut Warnings) -> Result<()> {
        for prim in node.mesh().iter().flat_map(gltf::Mesh::primitives) {
            let (_, needs) = self.materials.get(prim.material().index(), warnings)?;
            *self.draws.entry(Content::of(&prim, &needs, &self.classes)).or_default() += 1;
        }
        Ok(())
    }

    fn shared(&self, content: &Content) -> bool {
        self.draws.get(content).is_some_and(|&n| n > 1)
    }

    /// Adds mesh `m` of `node` (world transform `world`): shared content as instances
    /// of its prototype, the rest in world space.
    fn mesh(&mut self, node: &gltf::Node, m: &gltf::Mesh, world: Mat4, warnings: &mut Warnings) -> Result<()> {
        let doc = self.doc;
        self.skinned |= node.skin().is_some() || m.primitives().any(|p| p.morph_targets().len() > 0);
        let mut prims = Vec::new();
        for prim in m.primitives() {
            let (material, needs) = self.materials.get(prim.material().index(), warnings)?;
            let content = Content::of(&prim, &needs, &self.classes);
            prims.push((prim, material, needs, content));
        }
        let mut placement = None;
        if prims.iter().any(|p| self.shared(&p.3)) {
            placement = Instance::new(0, Affine3A::from_mat4(world));
            if placement.is_none() {
                let message = format!(
                    "node {}: transform is singular (determinant 0) or overflows; mesh {} skipped",
                    node.index(),
                    m.index()
                );
                warnings.add(&doc.path, message);
                return Ok(());
            }
        }
        for (prim, material, needs, content) in prims {
            if let (true, Some(place)) = (self.shared(&content), placement) {
                let shape = match self.prototypes.get(&content) {
                    Some(&shape) => shape,
                    None => {
                        let data = primitive(doc, m, &prim, Some(&needs), warnings)?;
                        let shape = data.and_then(|d| self.add(d, material));
                        self.prototypes.insert(content, shape);
                        shape
                    }
                };
                if let Some(shape) = shape {
                    self.scene.instances.extend(Instance::new(shape, place.to_world()));
                }
            } else if let Some(mut data) = primitive(doc, m, &prim, Some(&needs), warnings)? {
                data.transform(world);
                self.add(data, material);
            }
        }
        Ok(())
    }

    /// Cleans `data` and adds it as a shape with `material`, unless nothing is left.
    fn add(&mut self, mut data: MeshData, material: u32) -> Option<u32> {
        data.clean(&mut self.dropped);
        if data.indices.is_empty() {
            return None;
        }
        let (shape, surface) = data.into_shape(material);
        self.scene.shapes.push(shape);
        self.scene.surfaces.push(surface);
        Some((self.scene.shapes.len() - 1) as u32)
    }

    fn camera(&mut self, node: &gltf::Node, world: Mat4, warnings: &mut Warnings) {
        let Some(c) = node.camera() else { return };
        match camera(&c, world) {
            Some(camera) => self.cameras.push(NamedCamera {
                index: c.index(),
                name: c.name().or(node.name()).map(str::to_owned),
                camera,
            }),
            None => {
                warnings.add(&self.doc.path, format!("camera {} (node {}): invalid, ignored", c.index(), node.index()))
            }
        }
    }

    /// The `KHR_lights_punctual` light of `node`, or a warning saying why it is dropped.
    fn light(&mut self, node: &gltf::Node, world: Mat4, warnings: &mut Warnings) -> Result<()> {
        let doc = self.doc;
        let light_ref = doc.json_item("nodes", node.index()).and_then(|n| extension(n, "KHR_lights_punctual"));
        let Some(l) = light_ref.and_then(|l| l.get("light")) else { return Ok(()) };
        let i = l.as_u64().unwrap_or(u64::MAX);
        let def = usize::try_from(i).ok().and_then(|i| self.lights.get(i)).ok_or_else(|| {
            let message = format!("node {}: light {l} does not exist ({} lights)", node.index(), self.lights.len());
            Error::load(&doc.path, message)
        })?;
        match def.to_light(world) {
            Ok(light) => self.scene.lights.push(light),
            Err(why) => {
                warnings.add(&doc.path, format!("node {}: light {i} '{}' ignored: {why}", node.index(), def.kind))
            }
        }
        Ok(())
    }
}

/// One primitive's data in its mesh's space: positions and triangles, and when
/// `needs` is given, normals, the UV sets and tangents the material needs.
/// `None` (with a warning) for primitives without a surface.
fn primitive(
    doc: &Doc,
    mesh: &gltf::Mesh,
    prim: &gltf::Primitive,
    needs: Option<&Needs>,
    warnings: &mut Warnings,
) -> Result<Option<MeshData>> {
    let place = format!("mesh {} primitive {}", mesh.index(), prim.index());
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        warnings.add(&doc.path, format!("{place}: {mode:?} primitive skipped (no surface)"));
        return Ok(None);
    }
    let Some(pos) = prim.get(&Semantic::Positions) else {
        warnings.add(&doc.path, format!("{place}: no POSITION attribute; skipped"));
        return Ok(None);
    };
    let positions: Vec<Vec3> = doc.read_floats::<3>(&pos, "POSITION")?.into_iter().map(Vec3::from).collect();
    let n = positions.len();
    let n32 = u32::try_from(n).map_err(|_| Error::load(&doc.path, format!("{place}: more than 2³² vertices")))?;
    let indices = match prim.indices() {
        Some(acc) => doc.read_indices(&acc)?,
        None => (0..n32).collect(),
    };
    if let Some(bad) = indices.iter().find(|&&i| i >= n32) {
        return Err(Error::load(&doc.path, format!("{place}: index {bad} out of range ({n} vertices)")));
    }
    let tris = triangles(doc, &place, mode, &indices, warnings);
    let mut data = MeshData { positions, indices: tris, ..MeshData::default() };
    if let Some(needs) = needs {
        Attributes { doc, prim, place: &place, n }.read_shading(needs, &mut data, warnings)?;
    }
    Ok(Some(data))
}

/// The triangles of a primitive's `indices` in `mode`: a list, a strip (every other
/// triangle turned back to the strip's winding) or a fan.
fn triangles(doc: &Doc, place: &str, mode: Mode, indices: &[u32], warnings: &mut Warnings) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                let (a, b, c) = (indices[k - 2], indices[k - 1], indices[k]);
                if k % 2 == 0 { [a, b, c] } else { [b, a, c] }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len()).map(|k| [indices[0], indices[k - 1], indices[k]]).collect(),
        _ => {
            if !indices.len().is_multiple_of(3) {
                warnings.add(&doc.path, format!("{place}: {} indices, not a multiple of 3", indices.len()));
            }
            indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()
        }
    }
}

/// The vertex attributes of a primitive being read: its document, the primitive, its
/// place for messages and its vertex count.
struct Attributes<'a> {
    doc: &'a Doc,
    prim: &'a gltf::Primitive<'a>,
    place: &'a str,
    n: usize,
}

impl Attributes<'_> {
    /// The attribute `semantic` (called `name` in messages), if present: one element
    /// per vertex, or an error.
    fn attribute(&self, semantic: Semantic, name: &str) -> Result<Option<gltf::Accessor<'_>>> {
        let Some(acc) = self.prim.get(&semantic) else { return Ok(None) };
        if acc.count() != self.n {
            return Err(Error::load(
                &self.doc.path,
                format!("{}: {name} has {} elements, POSITION has {}", self.place, acc.count(), self.n),
            ));
        }
        Ok(Some(acc))
    }

    /// What the material `needs` into `data`: the normals, its UV sets (zeros, with a
    /// warning, for one that is missing) and the tangents of its normal map (generated
    /// when the file has none).
    fn read_shading(&self, needs: &Needs, data: &mut MeshData, warnings: &mut Warnings) -> Result<()> {
        let (doc, place) = (self.doc, self.place);
        if let Some(acc) = self.attribute(Semantic::Normals, "NORMAL")? {
            data.normals = Some(doc.read_floats::<3>(&acc, "NORMAL")?.into_iter().map(Vec3::from).collect());
        }
        for uv in &needs.uv_sets {
            let name = format!("TEXCOORD_{}", uv.set);
            let present = has_uv_set(doc, self.prim, place, needs, uv)?;
            let acc = if present { self.attribute(Semantic::TexCoords(uv.set as u32), &name)? } else { None };
            let uvs = match acc {
                Some(acc) => doc.read_floats::<2>(&acc, &name)?.into_iter().map(Vec2::from).collect(),
                None => {
                    warnings
                        .add(&doc.path, format!("{place}: the material reads {name}, which is missing; zeros used"));
                    vec![Vec2::ZERO; self.n]
                }
            };
            let set = uv.set as usize; // below MAX_UV_SETS: checked by `has_uv_set`
            if data.uvs.len() <= set {
                data.uvs.resize(set + 1, Vec::new());
            }
            data.uvs[set] = uvs;
        }
        if let Some(set) = needs.normal_map_set {
            if let Some(acc) = self.attribute(Semantic::Tangents, "TANGENT")? {
                data.tangents = Some(doc.read_floats::<4>(&acc, "TANGENT")?.into_iter().map(Vec4::from).collect());
            } else if !tangents::generate(data, set as usize) {
                warnings.add(&doc.path, format!("{place}: cannot generate tangents; normal map ignored"));
            }
        }
        Ok(())
    }
}

/// Whether the primitive at `place` has the UV set `uv` its material reads, which
/// must be one snell keeps ([`MAX_UV_SETS`]). A primitive without any UVs under a
/// texture on set 0 is not an error (exporters write such files): `false`, and the
/// caller uses zeros with a warning.
///
/// # Errors
/// A set the primitive lacks, or one past [`MAX_UV_SETS`], naming the material, the
/// texture slot and the primitive. The set is an index from the file and never sizes
/// anything before this check.
fn has_uv_set(doc: &Doc, prim: &gltf::Primitive, place: &str, needs: &Needs, uv: &UvUse) -> Result<bool> {
    let has = |set: u64| u32::try_from(set).is_ok_and(|s| prim.get(&Semantic::TexCoords(s)).is_some());
    let sets = (0..).take_while(|&s| has(s)).count();
    let what = format!("{place}: {} {} reads texCoord {}", needs.material, uv.slot, uv.set);
    if has(uv.set) {
        if uv.set >= MAX_UV_SETS as u64 {
            let last = MAX_UV_SETS - 1;
            return Err(Error::load(
                &doc.path,
                format!("{what}: snell reads at most {MAX_UV_SETS} UV sets (TEXCOORD_0 to TEXCOORD_{last})"),
            ));
        }
        return Ok(true);
    }
    if uv.set == 0 && sets == 0 {
        return Ok(false);
    }
    let has_sets = match sets {
        0 => "no UV sets".to_string(),
        1 => "1 UV set (TEXCOORD_0)".to_string(),
        n => format!("{n} UV sets (TEXCOORD_0 to TEXCOORD_{})", n - 1),
    };
    Err(Error::load(&doc.path, format!("{what}, but the primitive has {has_sets}")))
}

/// The camera of a node with world transform `world` (scale removed), or `None` when
/// its parameters or pose are unusable.
fn camera(c: &gltf::Camera, world: Mat4) -> Option<Camera> {
    let (_, rotation, translation) = world.to_scale_rotation_translation();
    let to_world = Mat4::from_rotation_translation(rotation.normalize(), translation);
    if !to_world.is_finite() {
        return None;
    }
    let (projection, aspect) = match c.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let y = p.yfov();
            if !(y > 0.0 && y < std::f32::consts::PI) {
                return None;
            }
            (Projection::Perspective { fov: Fov::Vertical(y) }, p.aspect_ratio().filter(|a| a.is_finite() && *a > 0.0))
        }
        gltf::camera::Projection::Orthographic(o) => {
            let (x, y) = (o.xmag().abs(), o.ymag().abs());
            if !(x > 0.0 && x.is_finite() && y > 0.0 && y.is_finite()) {
                return None;
            }
            (Projection::Orthographic { half_width: x, half_height: Some(y) }, Some(x / y))
        }
    };
    Some(Camera { to_world, projection, aspect })
}
