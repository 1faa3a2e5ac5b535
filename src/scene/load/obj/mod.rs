//! Wavefront OBJ models with MTL materials: geometry through `tobj` (faces
//! triangulated, one index per vertex), materials through snell's own MTL parser.
//!
//! Groups and objects with the same material (and the same attributes) are merged:
//! one [`Shape`](crate::geom::Shape) per material. Normals are kept when every vertex of
//! the shape has one; UVs when a texture needs them, flipped to glTF's convention
//! (v' = 1 − v); tangents (MikkTSpace) for `norm` and `bump` maps. Points and lines are
//! skipped. A missing or unreadable `.mtl` is a warning, and the default material is
//! used; material and texture paths resolve against the `.obj` / `.mtl` folder and
//! may not leave it. Only regular files are read ([`crate::files`]): an `mtllib` or a
//! texture that is a FIFO or a device is a warning saying so, and is skipped.
//!
//! OBJ and MTL files are text: UTF-8, or with a few bytes of a legacy encoding in names
//! and comments (Blender's and 3ds Max's exporters write Latin-1), which are read as
//! Latin-1 with a warning (`decode_text` in `scene/load/diag.rs`); a file that looks binary (a
//! NUL byte, a PNG or ZIP magic, many control bytes) is refused naming what it is.
//!
//! # Materials
//!
//! | MTL | snell |
//! |---|---|
//! | `illum` 0, 1 | Phong, diffuse = `Kd`, no highlight |
//! | `illum` 2 (or none), 10 | Phong: `Kd`, specular `Ks`, exponent `Ns` |
//! | `illum` 3 | as 2, plus a mirror term weighted by `Ks` |
//! | `illum` 4, 6, 7, 9 | [`Model::Dielectric`](crate::shading::material::Model): n = `Ni` (1.5 when absent), tint `Tf` (white when absent or black) |
//! | `illum` 5, 8 | [`Model::Mirror`](crate::shading::material::Model), reflectance `Ks` (white when absent) |
//! | `d` < 0.5 (or `Tr` > 0.5) with another illum | thin-walled dielectric (a window pane), n = `Ni` (1.5), tint `Tf` |
//! | `d` ≥ 0.5 | opaque (partial transparency is not modelled) |
//! | `Ke`, `map_Ke` | emission and its texture |
//! | `map_Kd`, `map_Ks` | textures multiplying `Kd` / `Ks` (sRGB); `-o`, `-s`, `-clamp` kept |
//! | `bump`, `map_Bump` (`-bm`) | bump map, scale `-bm` |
//! | `norm` (`-bm`) | tangent-space normal map, scale `-bm` |
//!
//! An `illum` above 10 is treated as 2, with a warning. Dielectric and mirror models
//! ignore `Kd`, `Ks` textures and `Ns`. `Ka`, `map_Ka`, `map_Ns`, `map_d`, `disp`,
//! `refl` and the PBR extension statements are ignored.

mod check;
mod mtl;

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use glam::{DVec3, Vec2, Vec3};

use crate::scene::Scene;
use crate::scene::load::diag::{Warnings, decode_text, error_at, file_problem, latin1_warning, looks_like_text, sniff};
use crate::scene::load::meshdata::{Dropped, MeshData};
use crate::scene::load::{Model, tangents, uri};
use crate::scene::rebase::FAR_RATIO;
use crate::shading::ior::Ior;
use crate::shading::material::{Dielectric, Material, Mirror, Model as Shading, Phong};
use crate::shading::texture::{Bump, NormalMap, TextureRef, UvTransform, Wrap};
use crate::{Error, Result, files};
use mtl::{MtlMaterial, TexSpec};

/// A `BufRead` over text that counts the lines `tobj` has consumed.
struct CountingReader<'a> {
    data: &'a [u8],
    pos: usize,
    newlines: Rc<Cell<usize>>,
}

impl Read for CountingReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for CountingReader<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }

    fn consume(&mut self, amt: usize) {
        let end = (self.pos + amt).min(self.data.len());
        let n = self.data[self.pos..end].iter().filter(|&&b| b == b'\n').count();
        self.newlines.set(self.newlines.get() + n);
        self.pos = end;
    }
}

/// A material as the OBJ's shapes need it.
struct Converted {
    index: u32,
    uvs: bool,
    tangent_frame: bool,
}

/// Loads an OBJ file and its material libraries.
pub(crate) fn load_model(path: &Path, warnings: &mut Warnings) -> Result<Model> {
    let bytes = files::read(path).map_err(|e| Error::load(path, e.to_string()))?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(Error::load(path, "empty file"));
    }
    if bytes.starts_with(&[0xFE, 0xFF]) || bytes.starts_with(&[0xFF, 0xFE]) {
        return Err(Error::load(path, "UTF-16 text is not supported (save the OBJ as UTF-8)"));
    }
    if !looks_like_text(&bytes) {
        let what = sniff(&bytes).unwrap_or("binary data");
        return Err(Error::load(path, format!("not an OBJ file: it looks like {what}")));
    }
    let (text, latin1) = decode_text(&bytes);
    if let Some(line) = latin1 {
        warnings.add(path, latin1_warning(line));
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    check::check_face_indices(text).map_err(|(line, message)| error_at(path, line, None, message))?;
    let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);

    let newlines = Rc::new(Cell::new(0));
    let libraries: RefCell<Vec<(PathBuf, MtlMaterial)>> = RefCell::new(Vec::new());
    let warn_cell = RefCell::new(std::mem::take(warnings));
    let loader = |p: &Path| -> tobj::MTLLoadResult {
        let line = newlines.get();
        let mut w = warn_cell.borrow_mut();
        let named = p.to_string_lossy().into_owned();
        // tobj passes the rest of the line: one file whose name has spaces when something
        // of that whole name exists (a FIFO too, to be refused below), else several.
        let whole = uri::confined(&dir, &named).ok().filter(|f| f.exists());
        let requested: Vec<String> = match whole {
            Some(_) => vec![named.clone()],
            None => named.split_whitespace().map(str::to_owned).collect(),
        };
        let mut names = Vec::new();
        for name in requested {
            let loaded = uri::confined(&dir, &name).and_then(|file| Ok((mtl::load(&file, &name, &mut w)?, file)));
            match loaded {
                Ok((materials, file)) => {
                    for m in materials {
                        names.push(m.name.clone());
                        libraries.borrow_mut().push((file.clone(), m));
                    }
                }
                Err(e) => w.add(path, format!("line {line}: mtllib {e}; default material used")),
            }
        }
        // Names only: tobj numbers the materials, snell keeps its own parse of them.
        let mut result: tobj::MTLLoadResult = Ok((Vec::new(), Default::default()));
        if let Ok((mats, map)) = &mut result {
            for (i, name) in names.into_iter().enumerate() {
                map.insert(name.clone(), i);
                mats.push(tobj::Material { name, ..Default::default() });
            }
        }
        result
    };
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let mut reader = CountingReader { data: text.as_bytes(), pos: 0, newlines: newlines.clone() };
    let result = tobj::load_obj_buf(&mut reader, &options, loader);
    *warnings = warn_cell.into_inner();
    let models = match result {
        Ok((models, _)) => models,
        Err(e) => {
            let at_end = reader.pos >= reader.data.len();
            let line = newlines.get() + usize::from(at_end && !text.ends_with('\n'));
            return Err(obj_error(path, e, line, at_end));
        }
    };
    let libraries = libraries.into_inner();
    warn_unknown_materials(path, text, &libraries, warnings);
    build(path, models, &libraries, warnings)
}

/// The error for a `tobj` failure, placed at the line it stopped on.
fn obj_error(path: &Path, e: tobj::LoadError, line: usize, at_end: bool) -> Error {
    use tobj::LoadError as E;
    let message = match e {
        E::PositionParseError => "bad vertex position (v needs 3 numbers)",
        E::ScalingByZeroError => "vertex weight w is 0",
        E::ColorParseError => "bad vertex colour",
        E::NormalParseError => "bad normal (vn needs 3 numbers)",
        E::TexcoordParseError => "bad texture coordinate (vt needs 2 numbers)",
        E::FaceParseError => "bad face",
        E::MaterialParseError => "bad usemtl or mtllib statement",
        E::InvalidObjectName => "bad object or group name",
        E::InvalidPolygon => "face with fewer than 3 vertices",
        E::ReadError | E::OpenFileFailed => "cannot read the line (not UTF-8 text?)",
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds | E::FaceColorOutOfBounds => {
            let what = match e {
                E::FaceVertexOutOfBounds => "vertex",
                E::FaceTexCoordOutOfBounds => "texture coordinate",
                E::FaceNormalOutOfBounds => "normal",
                _ => "colour",
            };
            let place = if at_end { "in the last group of faces".to_string() } else { format!("before line {line}") };
            return Error::load(path, format!("face {what} index out of range, {place}"));
        }
        _ => "cannot parse",
    };
    error_at(path, line, None, message)
}

fn warn_unknown_materials(path: &Path, text: &str, libraries: &[(PathBuf, MtlMaterial)], warnings: &mut Warnings) {
    let mut seen: Vec<&str> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let Some(name) = line.trim_start().strip_prefix("usemtl") else { continue };
        let name = name.trim();
        if name.is_empty() || seen.contains(&name) || libraries.iter().any(|(_, m)| m.name == name) {
            continue;
        }
        seen.push(name);
        warnings.add(path, format!("line {}: usemtl '{name}': no such material; default material used", n + 1));
    }
}

/// A group of `tobj`'s meshes that become one shape: their material (its index in
/// the libraries, if any) and whether they all have normals.
type GroupKey = (Option<usize>, bool);

/// Shapes from `tobj`'s models, merged per material.
fn build(
    path: &Path,
    models: Vec<tobj::Model>,
    libraries: &[(PathBuf, MtlMaterial)],
    warnings: &mut Warnings,
) -> Result<Model> {
    let origin = anchor(&models);
    let mut scene = Scene { source: Some(path.to_path_buf()), origin, ..Scene::default() };
    let mut converted: HashMap<Option<usize>, Converted> = HashMap::new();
    let mut groups: Vec<(GroupKey, MeshData)> = Vec::new();
    let mut missing_uvs = false;
    for model in models {
        let mesh = &model.mesh;
        let n = mesh.positions.len() / 3;
        if mesh.indices.is_empty() || n == 0 {
            continue;
        }
        let id = mesh.material_id.filter(|&i| i < libraries.len());
        let conv = match converted.entry(id) {
            Entry::Occupied(e) => e.into_mut(),
            Entry::Vacant(e) => e.insert(convert_material(&mut scene, id.map(|i| &libraries[i]), warnings)?),
        };
        if let Some(bad) = mesh.indices.iter().find(|&&i| i as usize >= n) {
            return Err(Error::load(path, format!("object '{}': index {bad} out of range ({n} vertices)", model.name)));
        }
        let data = group(&mut groups, (id, mesh.normals.len() == 3 * n), conv.uvs);
        missing_uvs |= append(path, data, mesh, origin)?;
    }
    if missing_uvs {
        warnings.add(path, "textured faces without texture coordinates (vt); zeros used");
    }
    let mut dropped = Dropped::default();
    for ((id, _), data) in groups {
        add_shape(path, &mut scene, data, &converted[&id], &mut dropped, warnings);
    }
    if let Some(d) = dropped.describe() {
        warnings.add(path, d);
    }
    Ok(Model { scene, cameras: Vec::new() })
}

/// The origin the model's f32 positions are stored relative to ([`Scene::origin`]):
/// the centre of its finite vertices (read in f64) when it is more than [`FAR_RATIO`]
/// times farther from the file's origin than the model is large, so that a model
/// written in world coordinates far away keeps the precision of its own shape; zero
/// otherwise (the file's coordinates, as they were).
fn anchor(models: &[tobj::Model]) -> DVec3 {
    let (lo, hi) = models
        .iter()
        .flat_map(|m| m.mesh.positions.chunks_exact(3))
        .map(|p| DVec3::new(p[0], p[1], p[2]))
        .filter(|p| p.is_finite() && p.as_vec3().is_finite())
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
    if lo.x > hi.x {
        return DVec3::ZERO;
    }
    let center = 0.5 * (lo + hi);
    let far = center.abs().max_element() > FAR_RATIO * 0.5 * (hi - lo).max_element();
    if far { center } else { DVec3::ZERO }
}

/// The material `library` (a library's path and material; `None`: the default
/// material) converted and added to `scene`.
fn convert_material(
    scene: &mut Scene,
    library: Option<&(PathBuf, MtlMaterial)>,
    warnings: &mut Warnings,
) -> Result<Converted> {
    let (material, uvs, tangent_frame) = match library {
        Some((mtl_path, mtl)) => material(mtl_path, mtl, warnings)?,
        None => (Material::default(), false, false),
    };
    scene.materials.push(material);
    Ok(Converted { index: (scene.materials.len() - 1) as u32, uvs, tangent_frame })
}

/// The mesh data of the group `key`, new (with normals if the key says so, and one UV
/// set if the material reads one) if there is none yet.
fn group(groups: &mut Vec<(GroupKey, MeshData)>, key: GroupKey, uvs: bool) -> &mut MeshData {
    let at = match groups.iter().position(|(k, _)| *k == key) {
        Some(at) => at,
        None => {
            let data = MeshData {
                normals: key.1.then(Vec::new),
                uvs: if uvs { vec![Vec::new()] } else { Vec::new() },
                ..MeshData::default()
            };
            groups.push((key, data));
            groups.len() - 1
        }
    };
    &mut groups[at].1
}

/// Appends `mesh` (its indices checked) to its group's `data`: positions, triangles
/// renumbered after the group's vertices, normals and UVs as the group keeps them
/// (V flipped: OBJ's origin is the image's bottom). True when the group keeps UVs and
/// the mesh has none, so zeros stand in. Positions are stored relative to `origin`,
/// subtracted in f64.
fn append(path: &Path, data: &mut MeshData, mesh: &tobj::Mesh, origin: DVec3) -> Result<bool> {
    let n = mesh.positions.len() / 3;
    let offset = u32::try_from(data.positions.len())
        .ok()
        .filter(|o| o.checked_add(n as u32).is_some())
        .ok_or_else(|| Error::load(path, "more than 2³² vertices"))?;
    data.positions.extend(mesh.positions.chunks_exact(3).map(|p| (DVec3::new(p[0], p[1], p[2]) - origin).as_vec3()));
    data.indices.extend(mesh.indices.chunks_exact(3).map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]));
    if let Some(normals) = &mut data.normals {
        normals.extend(mesh.normals.chunks_exact(3).map(|v| DVec3::new(v[0], v[1], v[2]).as_vec3()));
    }
    let Some(set) = data.uvs.first_mut() else { return Ok(false) };
    if mesh.texcoords.len() == 2 * n {
        set.extend(mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0] as f32, 1.0 - t[1] as f32)));
        Ok(false)
    } else {
        set.extend(std::iter::repeat_n(Vec2::ZERO, n));
        Ok(true)
    }
}

/// One group's mesh data, with tangents if its material needs them and cleaned
/// ([`MeshData::clean`]), as a shape of `scene` (none if no triangle is left).
fn add_shape(
    path: &Path,
    scene: &mut Scene,
    mut data: MeshData,
    conv: &Converted,
    dropped: &mut Dropped,
    warnings: &mut Warnings,
) {
    if conv.tangent_frame && !tangents::generate(&mut data, 0) {
        warnings.add(path, "cannot generate tangents; normal/bump map ignored");
    }
    data.clean(dropped);
    if data.indices.is_empty() {
        return;
    }
    let (shape, surface) = data.into_shape(conv.index);
    scene.shapes.push(shape);
    scene.surfaces.push(surface);
}

fn texture_ref(mtl_path: &Path, spec: &TexSpec, srgb: bool, warnings: &mut Warnings) -> Option<TextureRef> {
    let dir = mtl_path.parent().unwrap_or(Path::new("."));
    let file = match uri::confined(dir, &spec.file) {
        Ok(f) => f,
        Err(e) => {
            warnings.add(mtl_path, format!("texture {e}; texture dropped (untextured)"));
            return None;
        }
    };
    if let Err(e) = files::check_regular(&file) {
        warnings.add(mtl_path, format!("texture {}; texture dropped (untextured)", file_problem(&spec.file, &e)));
        return None;
    }
    let wrap = if spec.clamp { Wrap::ClampToEdge } else { Wrap::Repeat };
    Some(TextureRef {
        path: file,
        embedded: None,
        uv_set: 0,
        srgb,
        wrap: [wrap; 2],
        nearest: false,
        transform: UvTransform { offset: Vec2::from(spec.offset), rotation: 0.0, scale: Vec2::from(spec.scale) },
        procedural: None,
    })
}

/// Converts one MTL material; also says whether it needs UVs and a tangent frame.
///
/// # Errors
/// [`Error::Load`] naming the material when its IOR fails [`Ior::check`].
fn material(mtl_path: &Path, m: &MtlMaterial, warnings: &mut Warnings) -> Result<(Material, bool, bool)> {
    let rgb = |c: Option<[f32; 3]>, default: Vec3| c.map_or(default, Vec3::from);
    let kd = rgb(m.kd, Vec3::splat(0.8));
    let ks = rgb(m.ks, Vec3::ZERO);
    let ior = Ior::Constant(m.ni.filter(|n| *n > 0.0).unwrap_or(1.5));
    ior.check().map_err(|e| Error::load(mtl_path, format!("material '{}': {e}", m.name)))?;
    let tint = m.tf.map(Vec3::from).filter(|t| *t != Vec3::ZERO).unwrap_or(Vec3::ONE);
    let dissolve = m.d.or(m.tr.map(|t| 1.0 - t)).unwrap_or(1.0);
    let mut illum = m.illum.unwrap_or(2);
    if illum > 10 {
        warnings.add(mtl_path, format!("material '{}': illum {illum} is not defined; treated as 2", m.name));
        illum = 2;
    }
    let glass = |thin_walled| {
        Shading::Dielectric(Dielectric {
            ior,
            transmission_tint: tint,
            reflection_tint: Vec3::ONE,
            attenuation: None,
            thin_walled,
            film: None,
        })
    };
    let mut uvs = false;
    let model = match illum {
        4 | 6 | 7 | 9 => glass(false),
        5 | 8 => Shading::Mirror(Mirror { reflectance: rgb(m.ks, Vec3::ONE) }),
        _ if dissolve < 0.5 => glass(true),
        _ => {
            let diffuse_texture = m.map_kd.as_ref().and_then(|t| texture_ref(mtl_path, t, true, warnings));
            let highlight = illum >= 2;
            let specular_texture =
                m.map_ks.as_ref().filter(|_| highlight).and_then(|t| texture_ref(mtl_path, t, true, warnings));
            uvs |= diffuse_texture.is_some() || specular_texture.is_some();
            Shading::Phong(Phong {
                diffuse: kd,
                diffuse_texture,
                specular: if highlight { ks } else { Vec3::ZERO },
                specular_texture,
                shininess: m.ns.unwrap_or(32.0).clamp(1.0, 1e4),
                mirror: if illum == 3 { ks } else { Vec3::ZERO },
            })
        }
    };
    let emission = rgb(m.ke, Vec3::ZERO);
    let emission_texture =
        m.map_ke.as_ref().filter(|_| emission != Vec3::ZERO).and_then(|t| texture_ref(mtl_path, t, true, warnings));
    let normal_map = m
        .norm
        .as_ref()
        .and_then(|t| texture_ref(mtl_path, t, false, warnings).map(|texture| NormalMap { texture, scale: t.bm }));
    let bump = m
        .bump
        .as_ref()
        .and_then(|t| texture_ref(mtl_path, t, false, warnings).map(|texture| Bump { texture, scale: t.bm }));
    let tangent_frame = normal_map.is_some() || bump.is_some();
    uvs |= tangent_frame || emission_texture.is_some();
    let material = Material {
        name: m.name.clone(),
        model,
        emission,
        emission_texture,
        light: emission != Vec3::ZERO,
        normal_map,
        bump,
        double_sided: true,
    };
    Ok((material, uvs, tangent_frame))
}
