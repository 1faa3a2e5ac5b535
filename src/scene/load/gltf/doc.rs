//! Reading a glTF 2.0 file: the GLB container or JSON, the extensions it requires,
//! validation, buffers, and bounded accessor reads.
//!
//! The `gltf` crate rejects files whose `extensionsRequired` lists extensions it was
//! not built with, and it knows nothing of `KHR_materials_volume` or
//! `KHR_materials_dispersion` at all. So the JSON is parsed twice: into the crate's
//! types, with the extensions snell supports removed from `extensionsRequired` before
//! the crate validates the rest, and into a [`serde_json::Value`] from which the
//! loaders read every extension themselves. No crate features are needed.
//!
//! Accessors are read here rather than by the crate's reader, which trusts counts and
//! offsets: every element range is checked against its buffer view and buffer before
//! anything is allocated, so a file claiming a billion vertices fails at once.
//!
//! The crate panics on some broken references before and after its own validation,
//! so every index in the JSON is checked first ([`super::check`]). Only regular files
//! are read (the model and its buffers: a FIFO would block), and a UTF-8 byte order
//! mark before the JSON, which some editors write, is skipped.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use gltf::accessor::{DataType, Dimensions};
use serde_json::Value;

use crate::scene::load::diag::{Warnings, sniff};
use crate::{Error, Result, files};

/// Extensions whose data snell reads; files may require them.
pub(crate) const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_dispersion",
    "KHR_materials_iridescence",
    "KHR_texture_transform",
    "KHR_mesh_quantization",
];

/// Largest accessor without a buffer view (all zeros, or sparse) in bytes.
const MAX_ZERO_ACCESSOR_BYTES: usize = 64 << 20;

const GLB_MAGIC: &[u8] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// A validated glTF document with its buffers loaded.
pub(crate) struct Doc {
    /// The file.
    pub path: PathBuf,
    /// Its folder, against which URIs resolve.
    pub dir: PathBuf,
    /// The validated document.
    pub document: gltf::Document,
    /// The same JSON, untyped, for extensions.
    pub json: Value,
    /// Buffer contents, indexed like the document's buffers.
    pub buffers: Vec<Arc<Vec<u8>>>,
    /// The bytes of the buffers' distinct sources, in all.
    pub buffer_bytes: usize,
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Splits a GLB into its JSON chunk and the byte range of its BIN chunk.
fn split_glb(path: &Path, bytes: &[u8]) -> Result<(Vec<u8>, Option<std::ops::Range<usize>>)> {
    let err = |m: String| Error::load(path, m);
    let version = u32_at(bytes, 4).ok_or_else(|| err("truncated GLB: no complete header".into()))?;
    if version != 2 {
        return Err(err(format!("GLB version {version} is not supported (only glTF 2.0)")));
    }
    let length = u32_at(bytes, 8).ok_or_else(|| err("truncated GLB: no complete header".into()))? as usize;
    if length > bytes.len() {
        return Err(err(format!("truncated GLB: the header says {length} bytes, the file has {}", bytes.len())));
    }
    let bytes = &bytes[..length];
    let (mut at, mut json, mut bin) = (12usize, None, None);
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(bytes, at), u32_at(bytes, at + 4)) else {
            return Err(err(format!("truncated GLB: incomplete chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start.checked_add(len as usize).filter(|&e| e <= bytes.len()).ok_or_else(|| {
            err(format!("truncated GLB: chunk at byte {at} claims {len} bytes, {} remain", bytes.len() - start))
        })?;
        match kind {
            CHUNK_JSON if json.is_none() && at == 12 => json = Some(bytes[start..end].to_vec()),
            CHUNK_BIN if bin.is_none() && json.is_some() => bin = Some(start..end),
            _ if at == 12 => return Err(err("GLB: the first chunk is not JSON".into())),
            _ => {} // unknown chunks are skipped, as the spec asks
        }
        at = (end + 3) & !3;
    }
    let json = json.ok_or_else(|| err("GLB without a JSON chunk".into()))?;
    Ok((json, bin))
}

/// Reads and validates `path` (.gltf or .glb) and loads its buffers.
pub(crate) fn open(path: &Path, warnings: &mut Warnings) -> Result<Doc> {
    let bytes = files::read(path).map_err(|e| Error::load(path, e.to_string()))?;
    if bytes.is_empty() {
        return Err(Error::load(path, "empty file"));
    }
    let is_glb_name = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let (json_bytes, bin) = if bytes.starts_with(GLB_MAGIC) {
        if !is_glb_name {
            return Err(Error::load(path, "this is a binary glTF (GLB) file; name it .glb"));
        }
        let (json, range) = split_glb(path, &bytes)?;
        // The BIN chunk becomes buffer 0 in place: no copy of a large file.
        let bin = range.map(|r| {
            let mut b = bytes;
            b.truncate(r.end);
            b.drain(..r.start);
            b
        });
        (json, bin)
    } else {
        let what = sniff(without_bom(&bytes));
        if is_glb_name {
            let hint = what.map(|w| format!(": it looks like {w}")).unwrap_or_default();
            return Err(Error::load(path, format!("not a binary glTF file (no 'glTF' magic){hint}")));
        }
        if what != Some("a JSON file") {
            let hint = what.map(|w| format!(": it looks like {w}")).unwrap_or_default();
            return Err(Error::load(path, format!("not a glTF file (not JSON){hint}")));
        }
        (bytes, None)
    };
    let mut json: Value = serde_json::from_slice(without_bom(&json_bytes)).map_err(|e| {
        let text = e.to_string();
        let what = text.split(" at line ").next().unwrap_or(&text);
        Error::load(path, format!("invalid JSON at line {}, column {}: {what}", e.line(), e.column()))
    })?;
    let version = json.pointer("/asset/version").and_then(Value::as_str);
    match version {
        Some(v) if v.starts_with("2.") => {}
        Some(v) => return Err(Error::load(path, format!("glTF {v} is not supported (only glTF 2.x)"))),
        None => return Err(Error::load(path, "no asset.version: not glTF 2.0 (glTF 1.0 is not supported)")),
    }
    drop_missing_scene(path, &mut json, warnings);
    super::check::check(path, &json)?;
    patch(&mut json);
    let mut root: gltf::json::Root =
        serde_json::from_value(json.clone()).map_err(|e| Error::load(path, format!("invalid glTF: {e}")))?;
    let unsupported: Vec<&str> =
        root.extensions_required.iter().map(String::as_str).filter(|e| !SUPPORTED_EXTENSIONS.contains(e)).collect();
    if !unsupported.is_empty() {
        return Err(Error::load(path, format!("requires unsupported glTF extensions: {}", unsupported.join(", "))));
    }
    let ignored: Vec<&str> =
        root.extensions_used.iter().map(String::as_str).filter(|e| !SUPPORTED_EXTENSIONS.contains(e)).collect();
    if !ignored.is_empty() {
        warnings.add(path, format!("glTF extensions not supported, ignored: {}", ignored.join(", ")));
    }
    root.extensions_required.clear();
    let document = gltf::Document::from_json(root).map_err(|e| Error::load(path, validation_message(&e)))?;
    let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let buffers = super::buffer::load(path, &dir, &document, bin)?;
    Ok(Doc {
        path: path.to_path_buf(),
        dir,
        document,
        json,
        buffers: buffers.data,
        buffer_bytes: buffers.distinct_bytes,
    })
}

/// The JSON without the UTF-8 byte order mark some editors write before it (the spec
/// forbids it and lets readers ignore it).
fn without_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// Drops, with a warning, a default `scene` index that points nowhere: the first
/// scene is rendered instead.
fn drop_missing_scene(path: &Path, json: &mut Value, warnings: &mut Warnings) {
    let scenes = json.get("scenes").and_then(Value::as_array).map_or(0, Vec::len);
    if let Some(s) = json.get("scene").and_then(Value::as_u64) {
        if s >= scenes as u64 {
            warnings.add(path, format!("scene {s} does not exist ({scenes} scenes); using the first"));
            if let Some(obj) = json.as_object_mut() {
                obj.remove("scene");
            }
        }
    }
}

/// Fills in what the `gltf` crate insists on but files often lack, and that snell
/// does not use: `nodes` of a scene (optional in the spec), `min`/`max` of POSITION
/// accessors (required by the spec, but only bounds). Removes the
/// application-specific attributes (`_NAME`), which the crate, built without its
/// `extras` feature, rejects as unknown semantics.
fn patch(json: &mut Value) {
    for mesh in json.get_mut("meshes").and_then(Value::as_array_mut).into_iter().flatten() {
        for prim in mesh.get_mut("primitives").and_then(Value::as_array_mut).into_iter().flatten() {
            if let Some(attrs) = prim.get_mut("attributes").and_then(Value::as_object_mut) {
                attrs.retain(|name, _| !name.starts_with('_'));
            }
        }
    }
    if let Some(list) = json.get_mut("scenes").and_then(Value::as_array_mut) {
        for scene in list.iter_mut().filter_map(Value::as_object_mut) {
            scene.entry("nodes").or_insert_with(|| Value::Array(Vec::new()));
        }
    }
    let mut positions = Vec::new();
    for mesh in json.get("meshes").and_then(Value::as_array).into_iter().flatten() {
        for prim in mesh.get("primitives").and_then(Value::as_array).into_iter().flatten() {
            let targets = prim.get("targets").and_then(Value::as_array).into_iter().flatten();
            for attrs in std::iter::once(prim.get("attributes")).flatten().chain(targets) {
                positions.extend(attrs.get("POSITION").and_then(Value::as_u64));
            }
        }
    }
    if let Some(accessors) = json.get_mut("accessors").and_then(Value::as_array_mut) {
        for i in positions {
            let Some(acc) = accessors.get_mut(i as usize).and_then(Value::as_object_mut) else { continue };
            if acc.get("type").and_then(Value::as_str) != Some("VEC3") {
                continue;
            }
            for key in ["min", "max"] {
                acc.entry(key).or_insert_with(|| serde_json::json!([0.0, 0.0, 0.0]));
            }
        }
    }
}

/// The crate's validation errors, shortened to one line.
fn validation_message(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Validation(list) => {
            let shown: Vec<String> = list.iter().take(3).map(|(p, e)| format!("{p}: {e}")).collect();
            let more = if list.len() > 3 { format!(" (and {} more)", list.len() - 3) } else { String::new() };
            format!("invalid glTF: {}{more}", shown.join("; "))
        }
        other => format!("invalid glTF: {other}"),
    }
}

/// Reads little-endian component `b` of type `t` as a float (normalized integers map
/// to [0, 1] or [−1, 1] as the spec says).
fn component_f32(t: DataType, normalized: bool, b: &[u8]) -> f32 {
    match t {
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        DataType::U8 => f32::from(b[0]) / if normalized { 255.0 } else { 1.0 },
        DataType::I8 => {
            let v = f32::from(b[0] as i8);
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        DataType::U16 => f32::from(u16::from_le_bytes([b[0], b[1]])) / if normalized { 65535.0 } else { 1.0 },
        DataType::I16 => {
            let v = f32::from(i16::from_le_bytes([b[0], b[1]]));
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        DataType::U32 => {
            let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32;
            if normalized { v / u32::MAX as f32 } else { v }
        }
    }
}

fn component_u32(t: DataType, b: &[u8]) -> Option<u32> {
    match t {
        DataType::U8 => Some(u32::from(b[0])),
        DataType::U16 => Some(u32::from(u16::from_le_bytes([b[0], b[1]]))),
        DataType::U32 => Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        _ => None,
    }
}

fn type_name(d: Dimensions) -> &'static str {
    match d {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

/// Elements of one accessor (or sparse part) in a buffer: checked byte ranges.
struct Span<'a> {
    data: &'a [u8],
    stride: usize,
    elem: usize,
}

impl Span<'_> {
    fn element(&self, i: usize) -> &[u8] {
        &self.data[i * self.stride..i * self.stride + self.elem]
    }
}

impl Doc {
    fn err(&self, message: String) -> Error {
        Error::load(&self.path, message)
    }

    /// The bytes of buffer view `view`, checked against its buffer.
    pub(crate) fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8]> {
        let buffer = &self.buffers[view.buffer().index()];
        let end = view.offset().checked_add(view.length());
        end.and_then(|end| buffer.get(view.offset()..end)).ok_or_else(|| {
            self.err(format!(
                "buffer view {}: bytes {}..{} lie beyond the end of buffer {} ({} bytes)",
                view.index(),
                view.offset(),
                end.map_or_else(|| "∞".to_string(), |e| e.to_string()),
                view.buffer().index(),
                buffer.len()
            ))
        })
    }

    /// `count` elements of `elem` bytes at `offset` in `view`, range-checked.
    fn span(
        &self,
        what: &str,
        view: &gltf::buffer::View,
        offset: usize,
        count: usize,
        elem: usize,
    ) -> Result<Span<'_>> {
        let data = self.view_bytes(view)?;
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(self.err(format!(
                "{what}: buffer view {} has byteStride {stride}, less than the element size {elem}",
                view.index()
            )));
        }
        if count == 0 {
            return Ok(Span { data: &[], stride, elem });
        }
        let need = stride.checked_mul(count - 1).and_then(|n| n.checked_add(elem)).and_then(|n| n.checked_add(offset));
        match need {
            Some(need) if need <= data.len() => Ok(Span { data: &data[offset..need], stride, elem }),
            _ => Err(self.err(format!(
                "{what}: {count} elements of {elem} bytes (stride {stride}) from offset {offset} do not fit in buffer view {} ({} bytes)",
                view.index(),
                data.len()
            ))),
        }
    }

    /// Calls `put(i, bytes)` for every element of `acc` (base data, then sparse
    /// substitutions), after checking every range.
    fn elements(&self, acc: &gltf::Accessor, what: &str, mut put: impl FnMut(usize, &[u8])) -> Result<()> {
        let what = format!("accessor {} ({what})", acc.index());
        let elem = acc.size();
        let count = acc.count();
        match acc.view() {
            Some(view) => {
                let span = self.span(&what, &view, acc.offset(), count, elem)?;
                for i in 0..count {
                    put(i, span.element(i));
                }
            }
            None => {
                if count.checked_mul(elem).is_none_or(|n| n > MAX_ZERO_ACCESSOR_BYTES) {
                    return Err(self.err(format!("{what}: {count} elements without a buffer view")));
                }
                let zeros = vec![0u8; elem];
                for i in 0..count {
                    put(i, &zeros);
                }
            }
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(self.err(format!("{what}: {n} sparse values for {count} elements")));
            }
            let indices = sparse.indices();
            let index_size = match indices.index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let index_span = self.span(&what, &indices.view(), indices.offset(), n, index_size)?;
            let values = sparse.values();
            let value_span = self.span(&what, &values.view(), values.offset(), n, elem)?;
            for k in 0..n {
                let b = index_span.element(k);
                let i = match index_size {
                    1 => b[0] as usize,
                    2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                };
                if i >= count {
                    return Err(self.err(format!("{what}: sparse index {i} out of range ({count} elements)")));
                }
                put(i, value_span.element(k));
            }
        }
        Ok(())
    }

    /// Reads `acc` as `N`-component float vectors (`what` names it in messages).
    pub(crate) fn read_floats<const N: usize>(&self, acc: &gltf::Accessor, what: &str) -> Result<Vec<[f32; N]>> {
        if acc.dimensions().multiplicity() != N {
            return Err(self.err(format!(
                "accessor {} ({what}): type {}, expected {N} components",
                acc.index(),
                type_name(acc.dimensions())
            )));
        }
        let (t, normalized, size) = (acc.data_type(), acc.normalized(), acc.data_type().size());
        let mut out: Vec<[f32; N]> = Vec::new();
        let count = acc.count();
        self.elements(acc, what, |i, b| {
            if i == 0 && out.is_empty() {
                out.reserve_exact(count); // the ranges are checked by now
            }
            if i == out.len() {
                let mut v = [0.0; N];
                for (k, x) in v.iter_mut().enumerate() {
                    *x = component_f32(t, normalized, &b[k * size..]);
                }
                out.push(v);
            } else {
                for k in 0..N {
                    out[i][k] = component_f32(t, normalized, &b[k * size..]);
                }
            }
        })?;
        Ok(out)
    }

    /// Reads an index accessor (unsigned scalars).
    pub(crate) fn read_indices(&self, acc: &gltf::Accessor) -> Result<Vec<u32>> {
        let t = acc.data_type();
        if acc.dimensions() != Dimensions::Scalar || component_u32(t, &[0; 4]).is_none() || acc.normalized() {
            return Err(self.err(format!(
                "accessor {} (indices): must be unsigned byte, short or int scalars, not {:?} {}",
                acc.index(),
                t,
                type_name(acc.dimensions())
            )));
        }
        let mut out = Vec::new();
        let count = acc.count();
        self.elements(acc, "indices", |i, b| {
            if i == 0 && out.is_empty() {
                out.reserve_exact(count);
            }
            let v = component_u32(t, b).unwrap_or(u32::MAX);
            if i == out.len() { out.push(v) } else { out[i] = v }
        })?;
        Ok(out)
    }

    /// The untyped JSON object `kind[index]` (e.g. `materials`, 3).
    pub(crate) fn json_item(&self, kind: &str, index: usize) -> Option<&Value> {
        self.json.get(kind)?.get(index)
    }
}

/// `obj.extensions.<name>`.
pub(crate) fn extension<'a>(obj: &'a Value, name: &str) -> Option<&'a Value> {
    obj.get("extensions")?.get(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glb(json: &str, bin: Option<&[u8]>) -> Vec<u8> {
        let mut j = json.as_bytes().to_vec();
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend(0u32.to_le_bytes());
        out.extend((j.len() as u32).to_le_bytes());
        out.extend(CHUNK_JSON.to_le_bytes());
        out.extend(j);
        if let Some(b) = bin {
            out.extend((b.len() as u32).to_le_bytes());
            out.extend(CHUNK_BIN.to_le_bytes());
            out.extend(b);
        }
        let n = out.len() as u32;
        out[8..12].copy_from_slice(&n.to_le_bytes());
        out
    }

    #[test]
    fn glb_chunks_split_and_truncation_is_caught() {
        let bytes = glb("{}", Some(&[1, 2, 3, 4]));
        let (json, bin) = split_glb(Path::new("x.glb"), &bytes).unwrap();
        assert_eq!(json, b"{}  ");
        assert_eq!(&bytes[bin.unwrap()], [1, 2, 3, 4]);
        let cut = &bytes[..bytes.len() - 2];
        assert_eq!(
            split_glb(Path::new("x.glb"), cut).unwrap_err().to_string(),
            format!("x.glb: truncated GLB: the header says {} bytes, the file has {}", bytes.len(), cut.len())
        );
    }

    #[test]
    fn normalized_components() {
        assert_eq!(component_f32(DataType::U8, true, &[255]), 1.0);
        assert_eq!(component_f32(DataType::I8, true, &[0x80]), -1.0);
        assert_eq!(component_f32(DataType::I16, false, &(-3i16).to_le_bytes()), -3.0);
        assert_eq!(component_f32(DataType::F32, false, &1.5f32.to_le_bytes()), 1.5);
    }
}
