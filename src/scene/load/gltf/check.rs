//! Checks on the raw JSON of an untrusted glTF document, made before the `gltf` crate
//! sees it.
//!
//! The crate validates references itself, but not before using some of them: its
//! check that the POSITION accessor has `min`/`max` indexes `accessors[..]` with the
//! unchecked index (a panic), it truncates indices to 32 bits (index 2³² reads as 0,
//! silently), and its accessors for cameras and images unwrap what validation never
//! checked. So every index the document holds is checked here against the array it
//! points into, and every camera against its type, with one-line errors naming the
//! JSON path:
//!
//! `m.gltf: meshes[0].primitives[0].attributes.POSITION: accessor 3 does not exist (3 accessors)`
//!
//! Images are not checked here: one with neither `uri` nor `bufferView` is a missing
//! texture, not a broken file (see [`super::material`]).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{Map, Value};

use crate::{Error, Result};

/// One kind of object an index points to: its names and how many the file has.
#[derive(Clone, Copy)]
struct Kind {
    one: &'static str,
    many: &'static str,
    count: usize,
}

/// The top-level arrays of a document.
const ARRAYS: &[&str] = &[
    "accessors",
    "animations",
    "buffers",
    "bufferViews",
    "cameras",
    "images",
    "materials",
    "meshes",
    "nodes",
    "samplers",
    "scenes",
    "skins",
    "textures",
];

/// What the indices of a document can point to.
struct Kinds {
    accessor: Kind,
    buffer: Kind,
    view: Kind,
    camera: Kind,
    image: Kind,
    material: Kind,
    mesh: Kind,
    node: Kind,
    sampler: Kind,
    scene: Kind,
    skin: Kind,
    texture: Kind,
    light: Kind,
}

/// Checks every index in `json` (the document of `path`) and every camera.
///
/// # Errors
/// [`Error::Load`] naming the file and the JSON path of the first bad value: a
/// top-level array that is not one, an index that is not a non-negative integer or
/// points past its array, or a camera whose `type` names a projection it lacks.
pub(crate) fn check(path: &Path, json: &Value) -> Result<()> {
    let c = Checker::new(path, json)?;
    c.scenes()?;
    c.nodes()?;
    c.skins()?;
    c.meshes()?;
    c.accessors()?;
    c.buffer_views()?;
    c.images()?;
    c.textures()?;
    c.materials()?;
    c.animations()?;
    c.cameras()
}

struct Checker<'a> {
    path: &'a Path,
    root: &'a Value,
    k: Kinds,
}

/// The elements of array `key` of `v`, numbered (none when it is missing or not an
/// array: the crate's own parsing rejects wrong types).
fn items<'v>(v: &'v Value, key: &str) -> impl Iterator<Item = (usize, &'v Value)> {
    v.get(key).and_then(Value::as_array).into_iter().flatten().enumerate()
}

/// The members of object `key` of `v` (none when missing or not an object).
fn members<'v>(v: &'v Value, key: &str) -> impl Iterator<Item = (&'v String, &'v Value)> {
    v.get(key).and_then(Value::as_object).into_iter().flatten()
}

impl<'a> Checker<'a> {
    fn new(path: &'a Path, root: &'a Value) -> Result<Self> {
        if !root.is_object() {
            return Err(Error::load(path, "the glTF JSON is not an object"));
        }
        let err = |at: &str| Error::load(path, format!("{at}: not an array"));
        for &key in ARRAYS {
            if root.get(key).is_some_and(|v| !v.is_array()) {
                return Err(err(key));
            }
        }
        let lights = root.pointer("/extensions/KHR_lights_punctual/lights");
        if lights.is_some_and(|l| !l.is_array()) {
            return Err(err("extensions.KHR_lights_punctual.lights"));
        }
        let count = |v: Option<&Value>| v.and_then(Value::as_array).map_or(0, Vec::len);
        let kind = |key: &str, one, many| Kind { one, many, count: count(root.get(key)) };
        let k = Kinds {
            accessor: kind("accessors", "accessor", "accessors"),
            buffer: kind("buffers", "buffer", "buffers"),
            view: kind("bufferViews", "buffer view", "buffer views"),
            camera: kind("cameras", "camera", "cameras"),
            image: kind("images", "image", "images"),
            material: kind("materials", "material", "materials"),
            mesh: kind("meshes", "mesh", "meshes"),
            node: kind("nodes", "node", "nodes"),
            sampler: kind("samplers", "sampler", "samplers"),
            scene: kind("scenes", "scene", "scenes"),
            skin: kind("skins", "skin", "skins"),
            texture: kind("textures", "texture", "textures"),
            light: Kind { one: "light", many: "lights", count: count(lights) },
        };
        Ok(Checker { path, root, k })
    }

    fn err(&self, at: &str, message: impl std::fmt::Display) -> Error {
        Error::load(self.path, format!("{at}: {message}"))
    }

    /// Checks that `v` (at JSON path `at`) is an index of `kind`.
    fn index(&self, at: &str, v: &Value, kind: Kind) -> Result<()> {
        let Some(i) = v.as_u64() else {
            return Err(self.err(at, format_args!("{v} is not an index (a non-negative integer)")));
        };
        if i >= kind.count as u64 {
            let n = kind.count;
            let noun = if n == 1 { kind.one } else { kind.many };
            return Err(self.err(at, format_args!("{} {i} does not exist ({n} {noun})", kind.one)));
        }
        Ok(())
    }

    /// Checks `obj.key` as an index of `kind` when present; `at` is the path of `obj`.
    fn field(&self, at: &str, obj: &Value, key: &str, kind: Kind) -> Result<()> {
        match obj.get(key) {
            Some(v) => self.index(&format!("{at}.{key}"), v, kind),
            None => Ok(()),
        }
    }

    /// Checks every element of the array `obj.key` as an index of `kind`.
    fn list(&self, at: &str, obj: &Value, key: &str, kind: Kind) -> Result<()> {
        for (j, v) in items(obj, key) {
            self.index(&format!("{at}.{key}[{j}]"), v, kind)?;
        }
        Ok(())
    }

    fn scenes(&self) -> Result<()> {
        if let Some(s) = self.root.get("scene") {
            self.index("scene", s, self.k.scene)?;
        }
        for (i, scene) in items(self.root, "scenes") {
            self.list(&format!("scenes[{i}]"), scene, "nodes", self.k.node)?;
        }
        Ok(())
    }

    fn nodes(&self) -> Result<()> {
        for (i, n) in items(self.root, "nodes") {
            let at = format!("nodes[{i}]");
            self.field(&at, n, "camera", self.k.camera)?;
            self.list(&at, n, "children", self.k.node)?;
            self.field(&at, n, "skin", self.k.skin)?;
            self.field(&at, n, "mesh", self.k.mesh)?;
            if let Some(l) = n.get("extensions").and_then(|e| e.get("KHR_lights_punctual")) {
                self.field(&format!("{at}.extensions.KHR_lights_punctual"), l, "light", self.k.light)?;
            }
        }
        Ok(())
    }

    fn skins(&self) -> Result<()> {
        for (i, s) in items(self.root, "skins") {
            let at = format!("skins[{i}]");
            self.field(&at, s, "inverseBindMatrices", self.k.accessor)?;
            self.list(&at, s, "joints", self.k.node)?;
            self.field(&at, s, "skeleton", self.k.node)?;
        }
        Ok(())
    }

    fn meshes(&self) -> Result<()> {
        for (i, m) in items(self.root, "meshes") {
            for (j, p) in items(m, "primitives") {
                let at = format!("meshes[{i}].primitives[{j}]");
                for (name, v) in members(p, "attributes") {
                    self.index(&format!("{at}.attributes.{name}"), v, self.k.accessor)?;
                }
                self.field(&at, p, "indices", self.k.accessor)?;
                self.field(&at, p, "material", self.k.material)?;
                for (k, t) in items(p, "targets") {
                    for (name, v) in t.as_object().into_iter().flatten() {
                        self.index(&format!("{at}.targets[{k}].{name}"), v, self.k.accessor)?;
                    }
                }
                let variants = p.get("extensions").and_then(|e| e.get("KHR_materials_variants"));
                for (k, mapping) in variants.into_iter().flat_map(|v| items(v, "mappings")) {
                    let at = format!("{at}.extensions.KHR_materials_variants.mappings[{k}]");
                    self.field(&at, mapping, "material", self.k.material)?;
                }
            }
        }
        Ok(())
    }

    fn accessors(&self) -> Result<()> {
        for (i, a) in items(self.root, "accessors") {
            let at = format!("accessors[{i}]");
            self.field(&at, a, "bufferView", self.k.view)?;
            if let Some(sparse) = a.get("sparse") {
                for part in ["indices", "values"] {
                    if let Some(p) = sparse.get(part) {
                        self.field(&format!("{at}.sparse.{part}"), p, "bufferView", self.k.view)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn buffer_views(&self) -> Result<()> {
        for (i, v) in items(self.root, "bufferViews") {
            self.field(&format!("bufferViews[{i}]"), v, "buffer", self.k.buffer)?;
        }
        Ok(())
    }

    fn images(&self) -> Result<()> {
        for (i, image) in items(self.root, "images") {
            self.field(&format!("images[{i}]"), image, "bufferView", self.k.view)?;
        }
        Ok(())
    }

    /// Samplers, sources, and the sources of extensions that give another image
    /// format (`KHR_texture_basisu`, `EXT_texture_webp`, `MSFT_texture_dds`, ...).
    fn textures(&self) -> Result<()> {
        for (i, t) in items(self.root, "textures") {
            let at = format!("textures[{i}]");
            self.field(&at, t, "sampler", self.k.sampler)?;
            self.field(&at, t, "source", self.k.image)?;
            for (name, ext) in members(t, "extensions") {
                self.field(&format!("{at}.extensions.{name}"), ext, "source", self.k.image)?;
            }
        }
        Ok(())
    }

    fn materials(&self) -> Result<()> {
        for (i, m) in items(self.root, "materials") {
            if let Some(obj) = m.as_object() {
                let mut at = format!("materials[{i}]");
                self.texture_infos(&mut at, obj)?;
            }
        }
        Ok(())
    }

    /// Every texture reference under a material, core or extension: each object whose
    /// key ends in `Texture` and that has an `index` (application data in `extras` is
    /// not looked at). `at` is the path of `obj`, restored on return.
    fn texture_infos(&self, at: &mut String, obj: &Map<String, Value>) -> Result<()> {
        for (key, v) in obj {
            if key == "extras" || !v.is_object() {
                continue;
            }
            let len = at.len();
            let _ = write!(at, ".{key}");
            if key.ends_with("Texture") && v.get("index").is_some() {
                self.field(at, v, "index", self.k.texture)?;
                self.tex_coord(at, v)?;
                if let Some(t) = v.get("extensions").and_then(|e| e.get("KHR_texture_transform")) {
                    self.tex_coord(&format!("{at}.extensions.KHR_texture_transform"), t)?;
                }
            } else if let Some(inner) = v.as_object() {
                self.texture_infos(at, inner)?;
            }
            at.truncate(len);
        }
        Ok(())
    }

    /// `texCoord` names a UV set: a non-negative integer (whether the primitives have
    /// that set is checked when they are read).
    fn tex_coord(&self, at: &str, obj: &Value) -> Result<()> {
        match obj.get("texCoord") {
            Some(v) if v.as_u64().is_none() => {
                Err(self.err(&format!("{at}.texCoord"), format_args!("{v} is not a UV set (a non-negative integer)")))
            }
            _ => Ok(()),
        }
    }

    fn animations(&self) -> Result<()> {
        for (i, a) in items(self.root, "animations") {
            let at = format!("animations[{i}]");
            let samplers = Kind {
                one: "sampler",
                many: "samplers",
                count: a.get("samplers").and_then(Value::as_array).map_or(0, Vec::len),
            };
            for (j, ch) in items(a, "channels") {
                let at = format!("{at}.channels[{j}]");
                self.field(&at, ch, "sampler", samplers)?;
                if let Some(target) = ch.get("target") {
                    self.field(&format!("{at}.target"), target, "node", self.k.node)?;
                }
            }
            for (j, s) in items(a, "samplers") {
                let at = format!("{at}.samplers[{j}]");
                self.field(&at, s, "input", self.k.accessor)?;
                self.field(&at, s, "output", self.k.accessor)?;
            }
        }
        Ok(())
    }

    /// A camera must hold the projection its `type` names (the crate unwraps it).
    fn cameras(&self) -> Result<()> {
        for (i, c) in items(self.root, "cameras") {
            if let Some(kind) = c.get("type").and_then(Value::as_str) {
                if matches!(kind, "perspective" | "orthographic") && !c.get(kind).is_some_and(Value::is_object) {
                    return Err(self
                        .err(&format!("cameras[{i}]"), format_args!("type is '{kind}' but it has no {kind} object")));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn error(doc: Value) -> String {
        check(Path::new("m.gltf"), &doc).unwrap_err().to_string()
    }

    fn base() -> Value {
        json!({
            "asset": { "version": "2.0" },
            "scene": 0, "scenes": [{ "nodes": [0] }], "nodes": [{ "mesh": 0 }],
            "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1, "material": 0 }] }],
            "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
            "textures": [{ "source": 0, "sampler": 0 }],
            "samplers": [{}],
            "images": [{ "uri": "t.png" }],
            "buffers": [{ "byteLength": 4 }],
            "bufferViews": [{ "buffer": 0, "byteLength": 4 }],
            "accessors": [
                { "bufferView": 0, "componentType": 5126, "count": 1, "type": "SCALAR" },
                { "bufferView": 0, "componentType": 5125, "count": 1, "type": "SCALAR" }
            ]
        })
    }

    fn with(edit: impl FnOnce(&mut Value)) -> Value {
        let mut v = base();
        edit(&mut v);
        v
    }

    #[test]
    fn a_valid_document_passes() {
        check(Path::new("m.gltf"), &base()).unwrap();
    }

    #[test]
    fn out_of_range_indices_name_their_path() {
        assert_eq!(
            error(with(|v| v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(3))),
            "m.gltf: meshes[0].primitives[0].attributes.POSITION: accessor 3 does not exist (2 accessors)"
        );
        assert_eq!(
            error(with(|v| v["nodes"][0]["mesh"] = json!(4_294_967_296u64))),
            "m.gltf: nodes[0].mesh: mesh 4294967296 does not exist (1 mesh)"
        );
        assert_eq!(
            error(with(|v| v["bufferViews"][0]["buffer"] = json!(1))),
            "m.gltf: bufferViews[0].buffer: buffer 1 does not exist (1 buffer)"
        );
        assert_eq!(
            error(with(|v| v["textures"][0]["extensions"] = json!({ "EXT_texture_webp": { "source": 5 } }))),
            "m.gltf: textures[0].extensions.EXT_texture_webp.source: image 5 does not exist (1 image)"
        );
        assert_eq!(
            error(with(|v| v["materials"][0]["extensions"] =
                json!({ "KHR_materials_clearcoat": { "clearcoatNormalTexture": { "index": 2 } } }))),
            "m.gltf: materials[0].extensions.KHR_materials_clearcoat.clearcoatNormalTexture.index: texture 2 does not exist (1 texture)"
        );
        assert_eq!(
            error(with(
                |v| v["animations"] = json!([{ "channels": [{ "sampler": 1, "target": { "node": 0 } }], "samplers": [{ "input": 0, "output": 1 }] }])
            )),
            "m.gltf: animations[0].channels[0].sampler: sampler 1 does not exist (1 sampler)"
        );
        assert_eq!(
            error(with(|v| v["nodes"][0]["extensions"] = json!({ "KHR_lights_punctual": { "light": 0 } }))),
            "m.gltf: nodes[0].extensions.KHR_lights_punctual.light: light 0 does not exist (0 lights)"
        );
    }

    #[test]
    fn indices_must_be_non_negative_integers() {
        assert_eq!(
            error(with(|v| v["scenes"][0]["nodes"][0] = json!(-1))),
            "m.gltf: scenes[0].nodes[0]: -1 is not an index (a non-negative integer)"
        );
        assert_eq!(
            error(with(|v| v["accessors"][0]["bufferView"] = json!(0.5))),
            "m.gltf: accessors[0].bufferView: 0.5 is not an index (a non-negative integer)"
        );
        assert_eq!(
            error(with(|v| v["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(-2))),
            "m.gltf: materials[0].pbrMetallicRoughness.baseColorTexture.texCoord: -2 is not a UV set (a non-negative integer)"
        );
        assert_eq!(error(with(|v| v["nodes"] = json!({}))), "m.gltf: nodes: not an array");
    }

    #[test]
    fn extras_are_not_texture_references() {
        check(Path::new("m.gltf"), &with(|v| v["materials"][0]["extras"] = json!({ "myTexture": { "index": 9 } })))
            .unwrap();
    }

    #[test]
    fn a_camera_needs_the_projection_its_type_names() {
        assert_eq!(
            error(with(
                |v| v["cameras"] = json!([{ "type": "orthographic", "perspective": { "yfov": 1, "znear": 0.1 } }])
            )),
            "m.gltf: cameras[0]: type is 'orthographic' but it has no orthographic object"
        );
    }
}
