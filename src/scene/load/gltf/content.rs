//! When two glTF primitives are the same geometry, so that the loader stores it once
//! and draws it through instances (see [`crate::scene::load::gltf`]): the same mode and material,
//! and accessors that read the same bytes.

use std::collections::HashMap;
use std::sync::Arc;

use gltf::mesh::Semantic;
use serde_json::Value;

use super::doc::Doc;
use super::material::Needs;

/// What makes two primitives the same geometry: everything `gltf::primitive` reads for
/// them (the accessors, as [`accessor_classes`], and the material that decides which
/// attributes it needs).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Content {
    mode: u32,
    material: Option<usize>,
    position: Option<usize>,
    indices: Option<usize>,
    normals: Option<usize>,
    tangents: Option<usize>,
    uvs: Vec<Option<usize>>,
}

impl Content {
    /// The content of `prim` read for a material with `needs`; `classes` from
    /// [`accessor_classes`].
    pub(crate) fn of(prim: &gltf::Primitive, needs: &Needs, classes: &[usize]) -> Self {
        let class = |a: gltf::Accessor| classes.get(a.index()).copied().unwrap_or(a.index());
        let accessor = |s: Semantic| prim.get(&s).map(class);
        Content {
            mode: prim.mode().as_gl_enum(),
            material: prim.material().index(),
            position: accessor(Semantic::Positions),
            indices: prim.indices().map(class),
            normals: accessor(Semantic::Normals),
            tangents: needs.normal_map_set.and_then(|_| accessor(Semantic::Tangents)),
            uvs: needs
                .uv_sets
                .iter()
                .map(|u| u32::try_from(u.set).ok().and_then(|s| accessor(Semantic::TexCoords(s))))
                .collect(),
        }
    }
}

/// For each accessor, the first accessor that reads the same data: the same JSON but
/// for names, bounds and extras, over buffer views that are the same but for their
/// names, over the same buffer bytes. Meshes that each repeat one accessor definition
/// (or one view, or one buffer file) then share their geometry as meshes naming one
/// accessor do.
pub(crate) fn accessor_classes(doc: &Doc) -> Vec<usize> {
    let list = |key: &str| doc.json.get(key).and_then(Value::as_array).map_or(&[][..], Vec::as_slice);
    let strip = |v: &Value, keys: &[&str]| {
        let mut v = v.clone();
        if let Some(obj) = v.as_object_mut() {
            for key in keys {
                obj.remove(*key);
            }
        }
        v
    };
    // Buffers by the bytes they share, views by their JSON on those buffers.
    let mut by_bytes: HashMap<*const Vec<u8>, usize> = HashMap::new();
    let buffers: Vec<usize> =
        doc.buffers.iter().enumerate().map(|(i, b)| *by_bytes.entry(Arc::as_ptr(b)).or_insert(i)).collect();
    let views: Vec<String> = list("bufferViews")
        .iter()
        .map(|v| {
            let mut v = strip(v, &["name", "extras"]);
            if let Some(b) = v.get("buffer").and_then(Value::as_u64).and_then(|b| buffers.get(b as usize)) {
                v["buffer"] = Value::from(*b);
            }
            v.to_string()
        })
        .collect();
    let view_key = |v: &mut Value| {
        if let Some(k) = v.get("bufferView").and_then(Value::as_u64).and_then(|i| views.get(i as usize)) {
            v["bufferView"] = Value::from(k.as_str());
        }
    };
    let mut first: HashMap<String, usize> = HashMap::new();
    let mut classes = Vec::new();
    for (i, a) in list("accessors").iter().enumerate() {
        let mut a = strip(a, &["name", "min", "max", "extras"]);
        view_key(&mut a);
        if let Some(sparse) = a.get_mut("sparse") {
            for part in ["indices", "values"] {
                if let Some(p) = sparse.get_mut(part) {
                    view_key(p);
                }
            }
        }
        classes.push(*first.entry(a.to_string()).or_insert(i));
    }
    classes
}
