//! TOML scene files: camera, lights, render settings, materials and objects.
//!
//! ```toml
//! [camera]                       # or: gltf = 0 / gltf = "Name" (a camera of an [[include]]); or [[camera]], several
//! name = "front"                 # what the camera is selected by (default "camera N", N its 0-based place)
//! eye = [0, 2, 6]
//! target = [0, 0.5, 0]
//! up = [0, 1, 0]                 # default
//! fov = 40                       # horizontal, degrees (default 40); or fov_y; or half_width (+ half_height) for orthographic
//!
//! [render]                       # every field of RenderSettings, all optional
//! width = 640                    # 1 to 65536, as height
//! height = 480
//! spp = 16                       # 1 to 65536
//! max_depth = 8
//! accel = "bvh"                  # or "embree"
//! quality = "high"               # low | medium | high
//! fresnel = "schlick"            # or "exact"
//! acne = 1e-4                    # an epsilon ≥ 0 (also "1e-4" or { epsilon = 1e-4 }), or "robust"
//! spectral = "auto"              # "rgb", or a number of wavelengths (1 to 64)
//! dispersion = "auto"            # "hero" or "split": what a dispersive refraction does in spectral transport
//! camera_relative = "auto"       # "on" or "off": rebase the scene on the camera (auto: when far from the origin)
//! throughput_cutoff = 1e-3
//! light_samples = 8              # shadow rays per shading point of every area light and a lighting environment (over their own)
//! transmissive_shadows = false
//! threads = 0
//! memory_limit = "12 GiB"        # most the render may take (default: 80% of what the machine allows)
//! texture_budget = "4 GiB"       # most one decoded texture may take (default 2 GiB)
//!
//! [environment]                  # what rays that leave the scene see (default: black)
//! file = "sky.hdr"               # equirectangular radiance (.hdr, .exr): +Y up, centre column facing −Z; or color = [r, g, b]
//! intensity = 1
//! rotation = 0                   # degrees about +Y
//! light = false                  # true: it lights surfaces too, by `samples` (default 16) directions per shading point
//!
//! [material.glass]
//! type = "dielectric"            # phong | mirror | dielectric | conductor
//! ior = "bk7"                    # a number, a preset (bk7, fused_silica, water, diamond),
//!                                # { cauchy = { a, b, c } }, { sellmeier = { b = [..], c = [..] } }, { abbe = { n_d, v_d } }
//!
//! [material.gold]
//! type = "conductor"             # a polished metal of complex IOR η + i·k
//! preset = "gold"                # gold | silver | copper | aluminium (aluminum); or eta = [r, g, b] and k = [r, g, b]
//! tint = [1, 1, 1]               # multiplies the reflection
//!
//! [material.marble]              # textures (phong: texture, specular_texture; all but dielectrics: bump, normal_map)
//! type = "phong"
//! texture = { pattern = "marble", scale = 2, octaves = 5, strength = 6, colors = [[0.9, 0.9, 0.85], [0.2, 0.2, 0.3]] }
//! bump = { pattern = "fbm", scale = 8, height = 0.02 }    # height: scene units per unit of the pattern (default 0.01)
//! # pattern: checker | noise | fbm | turbulence | marble | wood (octaves 1-16, default 4; strength: marble 5, wood 1);
//! # space = "object" (3D, default) or "uv"; scale = frequency (patterns) or UV scale (images);
//! # or an image: { file = "wood.png", wrap = "repeat" | "clamp" | "mirror", filter = "linear" | "nearest" }
//!
//! [[light]]
//! type = "point"                 # point (position, intensity W/sr, color, range) | spot (+ direction or
//! position = [2, 4, 3]           # target, inner_cone, outer_cone in degrees) | directional (direction,
//! intensity = 20                 # irradiance W/m², color) | quad (corner, edges) | disk (center,
//!                                # normal, radius) | sphere (center, radius): area lights, with
//!                                # radiance W/(sr·m²) or power W, color, samples (area_light.rs)
//!
//! [[object]]
//! type = "sphere"                # mesh (file, transform, material) | sphere (center, radius) |
//! center = [0, 1, 0]             # plane (point, normal, size) | quad (vertices: 4 corners) |
//! radius = 1                     # checkerboard (point, normal, size, tiles, materials = [a, b])
//! material = "glass"
//!
//! [[include]]                    # a model with its lights, cameras and instances (lights/cameras = false to drop them)
//! file = "${SNELL_ASSETS}/gltf/Box/glTF-Binary/Box.glb"
//! transform = { translate = [0, 1, 0], rotate = { axis = [0, 1, 0], angle = 30 }, scale = 2 }
//! up = "z"                       # the model's up axis (y default; -y, z, -z, x, -x), turned to +Y before `transform`
//! ```
//!
//! A scene lists its cameras ([`Scene::cameras`]) and renders the first, unless
//! [`Scene::select_camera`] (the command line's `--camera NAME|INDEX`) picks another
//! by name or 0-based place. `[camera]` is one camera; `[[camera]]` tables are
//! several, listed in the file's order. Then come the cameras of the `[[include]]`s
//! (not those with `cameras = false`), in order, named by their glTF name, else
//! `camera N` for their place in the scene's list; a `gltf` entry is the model's camera
//! it picks, listed at the entry's place (named by its `name`, else the model
//! camera's) and not again after. Two of the file's own cameras of one name are an
//! error; an included camera may repeat a name (selecting by name takes the first).
//!
//! `[render]` and the command line's flags are one thing: the flag of a key's name
//! (`--max-depth` for `max_depth`) overrides it and takes the same values, read by the
//! same parsers ([`crate::scene::settings`]).
//!
//! Colours and scales are one number or `[r, g, b]`. `rotate = [x, y, z]` turns about
//! X, then Y, then Z (degrees); a transform is T·R·S, or `matrix` (four rows as
//! written, last row `[0, 0, 0, 1]`). An object's `material` overrides all of a
//! model's materials; objects without one are grey Lambertian. Mirrors default to
//! reflectance 0.9, Phong to diffuse 0.8 and exponent 32, dielectrics to n = 1.5.
//!
//! An included model (or a `mesh` object) keeps its instances: their prototypes stay in
//! object space and the include's transform composes with each instance's; the shapes
//! drawn once are moved into place. Each model is refused, naming its place, when the
//! scene's geometry and acceleration structure with it would be over the memory limit.
//!
//! `memory_limit` and `texture_budget` are a number of MiB (`4096`) or a string with a
//! unit (`"6 GiB"`, `"512MiB"`, `"1.5 GB"`); the command line's `--memory-limit` and
//! `--texture-budget` override them. The render is refused before the accelerator is
//! built when its estimate (geometry, acceleration structure, image and decoded
//! textures) is over the memory limit, or a texture (linear float with its mip maps)
//! over the texture budget; all textures together may take the larger of the texture
//! budget and 8 GiB. See [`crate::scene::budget`].
//!
//! Paths are relative to the scene file. A path may start with `${SNELL_ASSETS}`: the
//! `SNELL_ASSETS` environment variable if set, else the nearest `shared/assets` folder
//! above the scene file (for a scene in the repository, `../shared/assets` beside it).
//!
//! Every unknown key is an error naming it and its place, as
//! `file.toml:line:column: message`.

mod area_light;
mod defs;
mod environment;
mod values;

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Mat4, Vec2, Vec3};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::geom::{Instance, Shape, Sphere, TriangleMesh};
use crate::scene::budget::{Estimate, Limits};
use crate::scene::defaults::add_defaults;
use crate::scene::load::diag::{Warnings, error_at, line_col};
use crate::scene::load::{LoadOptions, Model, NamedCamera, UpAxis, load_model};
use crate::scene::rebase::FAR_RATIO;
use crate::scene::{Scene, Surface};
use crate::shading::material::Material;
use crate::{Error, Result};
use defs::*;

const OBJECT_TYPES: &[&str] = &["mesh", "sphere", "plane", "quad", "checkerboard"];

/// A scene being built from a scene file.
pub(super) struct Builder<'a> {
    pub(super) path: &'a Path,
    pub(super) dir: PathBuf,
    pub(super) text: &'a str,
    pub(super) scene: Scene,
    pub(super) names: HashMap<String, u32>,
    pub(super) default_material: Option<u32>,
    pub(super) cameras: Vec<NamedCamera>,
    /// The memory limit of [`LoadOptions`], over the file's own.
    memory_limit: Option<u64>,
    /// The scene's origin ([`Scene::origin`]): the first camera's `eye` (read in f64)
    /// when that camera is far from the file's origin ([`far_eye`]), so that positions given
    /// far away are stored relative to the viewer; else zero.
    anchor: DVec3,
}

/// Loads a TOML scene file.
pub(crate) fn load(path: &Path, options: &LoadOptions, warnings: &mut Warnings) -> Result<Scene> {
    let bytes = crate::files::read(path).map_err(|e| Error::load(path, e.to_string()))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        error_at(path, line, None, "not UTF-8 text (is this a TOML scene file?)")
    })?;
    let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let mut b = Builder {
        path,
        dir,
        text,
        scene: Scene { source: Some(path.to_path_buf()), ..Scene::default() },
        names: HashMap::new(),
        default_material: None,
        cameras: Vec::new(),
        memory_limit: options.memory_limit,
        anchor: DVec3::ZERO,
    };
    let root = DeTable::parse(text).map_err(|e| b.toml_error(e))?;
    let root_span = root.span();
    let mut root = root.into_inner();
    let materials = root.remove("material");
    let lights = root.remove("light");
    let objects = root.remove("object");
    let cameras = root.remove("camera");
    let top: TopDef = parse_table(root_span, root).map_err(|e| b.toml_error(e))?;
    let cameras = b.camera_defs(cameras)?;
    if let Some(eye) = cameras.first().and_then(|c| far_eye(c.get_ref())) {
        b.anchor = eye;
        b.scene.origin = eye;
    }
    if let Some(m) = materials {
        b.materials(m)?;
    }
    if let Some(r) = &top.render {
        b.settings(r)?;
    }
    for inc in &top.include {
        b.include(inc, warnings)?;
    }
    for item in b.array(objects, "object")? {
        b.object(item, warnings)?;
    }
    for item in b.array(lights, "light")? {
        b.light(item)?;
    }
    if let Some(e) = &top.environment {
        b.scene.environment = Some(b.environment(e)?);
    }
    b.list_cameras(&cameras)?;
    if b.scene.shapes.is_empty() {
        return Err(Error::load(path, "nothing to render: no [[object]] or [[include]] with triangles or spheres"));
    }
    add_defaults(&mut b.scene);
    Ok(b.scene)
}

/// A camera's eye, when it is more than [`FAR_RATIO`] times farther from the file's
/// origin than from its target (the picture is far from the origin, so positions are
/// better stored relative to the eye); `None` otherwise, and the scene keeps the
/// file's coordinates bit for bit.
fn far_eye(c: &CameraDef) -> Option<DVec3> {
    let (eye, target) = (DVec3::from(c.eye?), DVec3::from(c.target?));
    let far = eye.abs().max_element() > FAR_RATIO * (target - eye).abs().max_element();
    (far && eye.as_vec3().is_finite() && target.as_vec3().is_finite()).then_some(eye)
}

impl Builder<'_> {
    /// A position of the file, relative to the scene's origin, rounded to f32 once.
    pub(super) fn at(&self, p: [f64; 3]) -> Vec3 {
        (DVec3::from(p) - self.anchor).as_vec3()
    }

    pub(super) fn err(&self, span: Range<usize>, message: impl Into<String>) -> Error {
        let (line, col) = line_col(self.text, span.start);
        error_at(self.path, line, Some(col), message)
    }

    pub(super) fn toml_error(&self, e: toml::de::Error) -> Error {
        let message = e.message().trim().to_owned();
        match e.span() {
            Some(span) => self.err(span, message),
            None => Error::load(self.path, message),
        }
    }

    pub(super) fn def_error(&self, (span, message): DefError) -> Error {
        match span {
            Some(s) => self.err(s, message),
            None => Error::load(self.path, message),
        }
    }

    /// `[camera]` (one table) or `[[camera]]` (an array of tables), in order.
    fn camera_defs(&self, value: Option<Spanned<DeValue<'_>>>) -> Result<Vec<Spanned<CameraDef>>> {
        let Some(value) = value else { return Ok(Vec::new()) };
        let items = match value.get_ref() {
            DeValue::Table(_) => vec![value],
            DeValue::Array(_) => self.array(Some(value), "camera")?,
            _ => {
                let why = "`camera` must be a table ([camera]) or an array of tables ([[camera]])";
                return Err(self.err(value.span(), why));
            }
        };
        let parse = |item: Spanned<DeValue<'_>>| {
            let span = item.span();
            let DeValue::Table(table) = item.into_inner() else {
                return Err(self.err(span, "each [[camera]] must be a table"));
            };
            let def: CameraDef = parse_table(span.clone(), table).map_err(|e| self.toml_error(e))?;
            Ok(Spanned::new(span, def))
        };
        items.into_iter().map(parse).collect()
    }

    /// The items of `[[name]]`.
    fn array<'i>(&self, value: Option<Spanned<DeValue<'i>>>, name: &str) -> Result<Vec<Spanned<DeValue<'i>>>> {
        let Some(value) = value else { return Ok(Vec::new()) };
        let span = value.span();
        match value.into_inner() {
            DeValue::Array(items) => Ok(items.to_vec()),
            _ => Err(self.err(span, format!("`{name}` must be an array of tables: write [[{name}]]"))),
        }
    }

    /// Resolves a path from the file: `${SNELL_ASSETS}` first, then relative to the
    /// scene file's folder.
    pub(super) fn resolve(&self, p: &Spanned<String>) -> Result<PathBuf> {
        let s = p.get_ref().as_str();
        let resolved = if let Some(rest) = s.strip_prefix("${SNELL_ASSETS}") {
            let assets = assets_dir(&self.dir).ok_or_else(|| {
                self.err(p.span(), "${SNELL_ASSETS}: not set, and no shared/assets folder above the scene file")
            })?;
            assets.join(rest.trim_start_matches(['/', '\\']))
        } else if s.contains("${") {
            return Err(self.err(p.span(), format!("unknown variable in '{s}' (only ${{SNELL_ASSETS}} is known)")));
        } else {
            self.dir.join(s)
        };
        Ok(resolved)
    }

    fn material_index(&mut self, name: Option<&Spanned<String>>) -> Result<u32> {
        match name {
            Some(n) => self.names.get(n.get_ref()).copied().ok_or_else(|| {
                let mut known: Vec<&str> = self.names.keys().map(String::as_str).collect();
                known.sort_unstable();
                let known = if known.is_empty() { "none".to_string() } else { known.join(", ") };
                self.err(n.span(), format!("unknown material `{}` (defined: {known})", n.get_ref()))
            }),
            None => Ok(*self.default_material.get_or_insert_with(|| {
                self.scene.materials.push(Material::default());
                (self.scene.materials.len() - 1) as u32
            })),
        }
    }

    /// Adds a model's shapes and materials (placed by the linear part `m` and then the
    /// translation `t`, materials overridden by `material`), and with `extras` its
    /// lights and cameras. Instances stay instances: their prototypes keep their object
    /// space and `m` composes with each transform; the shapes drawn once are moved into
    /// place. The translation, the model's own origin (turned by `m`) and the scene's
    /// are added in f64 ([`Model::shift`]). Refused (at `at`) when the scene with the model would be over
    /// the memory limit.
    fn add_model(
        &mut self,
        mut model: Model,
        (m, t): (Mat4, DVec3),
        material: Option<u32>,
        extras: (bool, bool),
        at: Range<usize>,
    ) -> Result<()> {
        self.check_memory(&mut model, at)?;
        model.transform(m);
        model.shift(model.scene.origin + t - self.anchor);
        let base = self.scene.shapes.len() as u32;
        let offset = self.scene.materials.len() as u32;
        let mut surfaces = model.scene.surfaces.into_iter();
        for shape in model.scene.shapes {
            let mut surface = surfaces.next().unwrap_or_default();
            match material {
                Some(i) => {
                    surface = Surface { material: i, normals: surface.normals, uvs: Vec::new(), tangents: None };
                }
                None => surface.material += offset,
            }
            self.scene.shapes.push(shape);
            self.scene.surfaces.push(surface);
        }
        for instance in model.scene.instances {
            if let Some(placed) = Instance::new(instance.shape() + base, instance.to_world()) {
                self.scene.instances.push(placed);
            }
        }
        if material.is_none() {
            self.scene.materials.extend(model.scene.materials);
        }
        if extras.0 {
            self.scene.lights.extend(model.scene.lights);
        }
        if extras.1 {
            self.cameras.extend(model.cameras);
        }
        Ok(())
    }

    /// Refuses `model` (at `at`) when the scene's geometry and accelerator with it would
    /// be over the memory limit ([`Estimate::of_geometry`]; the textures and the image
    /// are checked before the render).
    fn check_memory(&self, model: &mut Model, at: Range<usize>) -> Result<()> {
        let settings = &self.scene.settings;
        let limits = Limits::new(self.memory_limit.or(settings.memory_limit), settings.texture_budget);
        model.scene.settings = settings.clone();
        let (mut e, m) = (Estimate::of_geometry(&self.scene), Estimate::of_geometry(&model.scene));
        e.add(&m);
        match e.over(&limits) {
            None => Ok(()),
            Some(why) => Err(self.err(at, format!("with this model the scene {why}"))),
        }
    }

    /// An include's `transform` after its `up` axis is turned to +Y.
    fn placement(&self, t: Option<&Spanned<TransformDef>>, up: Option<&Spanned<String>>) -> Result<(Mat4, DVec3)> {
        let (m, t) = self.transform(t)?;
        let Some(up) = up else { return Ok((m, t)) };
        let axis: UpAxis = up.get_ref().parse().map_err(|e: Error| self.err(up.span(), e.to_string()))?;
        Ok((m * axis.to_y(), t))
    }

    fn load_file(&self, file: &Spanned<String>, warnings: &mut Warnings) -> Result<Model> {
        let path = self.resolve(file)?;
        load_model(&path, warnings).map_err(|e| self.err(file.span(), e.to_string()))
    }

    fn include(&mut self, inc: &Spanned<IncludeDef>, warnings: &mut Warnings) -> Result<()> {
        let d = inc.get_ref();
        let model = self.load_file(&d.file, warnings)?;
        let m = self.placement(d.transform.as_ref(), d.up.as_ref())?;
        let material = d.material.as_ref().map(|n| self.material_index(Some(n))).transpose()?;
        let extras = (d.lights.unwrap_or(true), d.cameras.unwrap_or(true));
        self.add_model(model, m, material, extras, d.file.span())
    }

    fn object(&mut self, item: Spanned<DeValue<'_>>, warnings: &mut Warnings) -> Result<()> {
        let tagged = Tagged::split(item, "object", OBJECT_TYPES).map_err(|e| self.def_error(e))?;
        match tagged.kind.as_str() {
            "mesh" => {
                let d: MeshDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let model = self.load_file(&d.file, warnings)?;
                let m = self.placement(d.transform.as_ref(), d.up.as_ref())?;
                let material = d.material.as_ref().map(|n| self.material_index(Some(n))).transpose()?;
                self.add_model(model, m, material, (false, false), d.file.span())?;
            }
            "sphere" => {
                let d: SphereDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let sphere = Sphere { center: self.at(d.center), radius: *d.radius.get_ref() };
                if !sphere.is_valid() {
                    return Err(
                        self.err(d.radius.span(), "sphere: the radius must be positive (and the center finite)")
                    );
                }
                let material = self.material_index(d.material.as_ref())?;
                if let Some(m) = self.scene.materials.get(material as usize).filter(|m| m.light) {
                    let span = d.material.as_ref().map_or(d.radius.span(), Spanned::span);
                    let why = format!(
                        "sphere: material `{}` has light = true, but only triangle meshes light; \
                         a sphere light is a [[light]] of type = \"sphere\"",
                        m.name
                    );
                    return Err(self.err(span, why));
                }
                self.push(Shape::Spheres(Arc::new(vec![sphere])), material);
            }
            "plane" => {
                let d: PlaneDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let (corner, u, v) = self.rectangle(d.point, d.normal.as_ref(), &d.size)?;
                let material = self.material_index(d.material.as_ref())?;
                self.push_quads(&[[corner, corner + u, corner + u + v, corner + v]], material);
            }
            "quad" => {
                let d: QuadDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let q = d.vertices.get_ref().map(|v| self.at(v));
                if !q.iter().all(|p| p.is_finite()) {
                    return Err(self.err(d.vertices.span(), "quad: vertices must be finite"));
                }
                let material = self.material_index(d.material.as_ref())?;
                self.push_quads(&[q], material);
            }
            _ => {
                let d: CheckerDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let (corner, u, v) = self.rectangle(d.point, d.normal.as_ref(), &d.size)?;
                let n = d.tiles.as_ref().map_or(8, |t| *t.get_ref());
                if !(1..=1024).contains(&n) {
                    let span = d.tiles.as_ref().map_or(0..0, Spanned::span);
                    return Err(self.err(span, "checkerboard: tiles must be 1 to 1024"));
                }
                let materials =
                    [self.material_index(Some(&d.materials[0]))?, self.material_index(Some(&d.materials[1]))?];
                let (du, dv) = (u / n as f32, v / n as f32);
                for (parity, &material) in materials.iter().enumerate() {
                    let quads: Vec<[Vec3; 4]> = (0..n)
                        .flat_map(|i| (0..n).map(move |j| (i, j)))
                        .filter(|(i, j)| ((i + j) % 2) as usize == parity)
                        .map(|(i, j)| {
                            let p = corner + du * i as f32 + dv * j as f32;
                            [p, p + du, p + du + dv, p + dv]
                        })
                        .collect();
                    self.push_quads(&quads, material);
                }
            }
        }
        Ok(())
    }

    /// A rectangle through `point` facing `normal`: its corner and edge vectors,
    /// counter-clockwise seen from the normal's side.
    fn rectangle(
        &self,
        point: Option<[f64; 3]>,
        normal: Option<&Spanned<[f32; 3]>>,
        size: &SizeDef,
    ) -> Result<(Vec3, Vec3, Vec3)> {
        let p = self.at(point.unwrap_or_default());
        let n = normal.map_or(Vec3::Y, |n| Vec3::from(*n.get_ref())).normalize_or_zero();
        if n == Vec3::ZERO || !n.is_finite() || !p.is_finite() {
            let span = normal.map_or(size.span(), Spanned::span);
            return Err(self.err(span, "the normal must be a non-zero vector and the point finite"));
        }
        let [w, h] = size.get_ref().0;
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
            return Err(self.err(size.span(), "size must be positive"));
        }
        let helper = if n.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y };
        let u = helper.cross(n).normalize();
        let v = n.cross(u);
        Ok((p - 0.5 * w * u - 0.5 * h * v, w * u, h * v))
    }

    fn push(&mut self, shape: Shape, material: u32) {
        self.scene.shapes.push(shape);
        self.scene.surfaces.push(Surface { material, ..Surface::default() });
    }

    fn push_quads(&mut self, quads: &[[Vec3; 4]], material: u32) {
        if quads.is_empty() {
            return;
        }
        let positions: Vec<Vec3> = quads.iter().flatten().copied().collect();
        let indices =
            (0..quads.len() as u32).flat_map(|q| [[4 * q, 4 * q + 1, 4 * q + 2], [4 * q, 4 * q + 2, 4 * q + 3]]);
        self.push(Shape::Triangles(Arc::new(TriangleMesh::new(positions, indices.collect()))), material);
        // UVs (0, 0), (1, 0), (1, 1), (0, 1) per quad, only for materials whose textures read them.
        if self.scene.materials.get(material as usize).is_some_and(|m| m.textures().any(|t| t.uses_uv()))
            && let Some(surface) = self.scene.surfaces.last_mut()
        {
            let corners = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
            surface.uvs = vec![quads.iter().flat_map(|_| corners).collect()];
        }
    }
}

/// `SNELL_ASSETS`, else the nearest `shared/assets` folder above `dir`.
pub(crate) fn assets_dir(dir: &Path) -> Option<PathBuf> {
    if let Some(v) = std::env::var_os("SNELL_ASSETS").filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(v));
    }
    let dir = std::path::absolute(dir).ok()?;
    dir.ancestors().map(|a| a.join("shared/assets")).find(|p| p.is_dir())
}
