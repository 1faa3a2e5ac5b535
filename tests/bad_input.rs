//! Malformed input, made by hand in a temporary folder: every error is one line naming
//! the file and the place, every recoverable problem a warning, and nothing panics or
//! hangs. Bad scene files are in `bad_scene_file.rs`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use snell::geom::Shape;
use snell::scene::Scene;

use crate::util::load_warned;
use snell::shading::ior::Ior;
use snell::shading::material::Model;

pub(crate) fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The error message for loading `path`.
pub(crate) fn error(path: &Path) -> String {
    match load_warned(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

pub(crate) fn loads(path: &Path) -> (Scene, Vec<String>) {
    load_warned(path).unwrap_or_else(|e| panic!("{e}"))
}

fn triangles(s: &Scene) -> usize {
    s.shapes.iter().map(|s| if let Shape::Triangles(m) = s { m.len() } else { 0 }).sum()
}

/// A glTF document over `mesh.bin` holding `positions` and u16 `indices`.
pub(crate) fn gltf_doc(positions: &[[f32; 3]], indices: &[u16]) -> (Value, Vec<u8>) {
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    let pos_len = bin.len();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let idx_len = bin.len() - pos_len;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }],
        "buffers": [{ "uri": "mesh.bin", "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": pos_len },
            { "buffer": 0, "byteOffset": pos_len, "byteLength": idx_len }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3",
              "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0] },
            { "bufferView": 1, "componentType": 5123, "count": indices.len(), "type": "SCALAR" }
        ]
    });
    (doc, bin)
}

pub(crate) const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

pub(crate) fn write_gltf(dir: &Path, name: &str, doc: &Value, bin: &[u8]) -> PathBuf {
    write(dir, "mesh.bin", bin);
    write(dir, name, serde_json::to_vec(doc).unwrap())
}

/// A GLB with `doc` and `bin` as its chunks (the buffer loses its uri).
fn glb(mut doc: Value, bin: &[u8]) -> Vec<u8> {
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    let mut j = serde_json::to_vec(&doc).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + j.len() + 8 + bin.len()) as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

#[test]
fn bad_input_empty_and_mislabelled_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for name in ["e.obj", "e.gltf", "e.glb"] {
        let p = write(d, name, b"");
        assert_eq!(error(&p), format!("{}: empty file", p.display()));
    }
    let p = write(d, "e.toml", b"");
    assert_eq!(
        error(&p),
        format!("{}: nothing to render: no [[object]] or [[include]] with triangles or spheres", p.display())
    );
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR";
    let p = write(d, "png.obj", png);
    assert_eq!(error(&p), format!("{}: not an OBJ file: it looks like a PNG image", p.display()));
    let p = write(d, "png.glb", png);
    assert_eq!(
        error(&p),
        format!("{}: not a binary glTF file (no 'glTF' magic): it looks like a PNG image", p.display())
    );
    let p = write(d, "png.gltf", png);
    assert_eq!(error(&p), format!("{}: not a glTF file (not JSON): it looks like a PNG image", p.display()));
    let p = write(d, "png.toml", png);
    assert_eq!(error(&p), format!("{}:1: not UTF-8 text (is this a TOML scene file?)", p.display()));
    let (doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    let p = write(d, "binary.gltf", glb(doc, &bin));
    assert_eq!(error(&p), format!("{}: this is a binary glTF (GLB) file; name it .glb", p.display()));
    let p = write(d, "model.ply", b"ply\n");
    assert_eq!(error(&p), format!("{}: unknown file type '.ply' (expected .toml, .gltf, .glb or .obj)", p.display()));
    let p = write(d, "utf16.obj", b"\xfe\xff\x00v\x00 \x001");
    assert_eq!(error(&p), format!("{}: UTF-16 text is not supported (save the OBJ as UTF-8)", p.display()));
}

#[test]
fn bad_input_truncated_glb_and_json() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    let full = glb(doc.clone(), &bin);
    let p = write(d, "ok.glb", &full);
    assert_eq!(triangles(&loads(&p).0), 1);
    let p = write(d, "cut.glb", &full[..full.len() - 10]);
    assert_eq!(
        error(&p),
        format!(
            "{}: truncated GLB: the header says {} bytes, the file has {}",
            p.display(),
            full.len(),
            full.len() - 10
        )
    );
    let p = write(d, "header.glb", &full[..9]);
    assert_eq!(error(&p), format!("{}: truncated GLB: no complete header", p.display()));
    let p = write(d, "cut.gltf", b"{\"asset\": {\"version\": \"2.0\"");
    assert_eq!(error(&p), format!("{}: invalid JSON at line 1, column 27: EOF while parsing an object", p.display()));
    let p = write(d, "v1.gltf", br#"{"asset": {"version": "1.0"}}"#);
    assert_eq!(error(&p), format!("{}: glTF 1.0 is not supported (only glTF 2.x)", p.display()));
}

#[test]
fn bad_input_gltf_indices_counts_and_buffers() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (doc, bin) = gltf_doc(&TRI, &[0, 1, 5]);
    let p = write_gltf(d, "index.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: mesh 0 primitive 0: index 5 out of range (3 vertices)", p.display()));

    // A billion vertices claimed over 36 bytes: refused before anything is allocated.
    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["accessors"][0]["count"] = json!(1_000_000_000u64);
    let p = write_gltf(d, "count.gltf", &doc, &bin);
    let t = Instant::now();
    assert_eq!(
        error(&p),
        format!(
            "{}: accessor 0 (POSITION): 1000000000 elements of 12 bytes (stride 12) from offset 0 do not fit in buffer view 0 (36 bytes)",
            p.display()
        )
    );
    assert!(t.elapsed() < Duration::from_secs(1));

    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["buffers"][0]["uri"] = json!("missing.bin");
    let p = write_gltf(d, "missing.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: buffer 0: 'missing.bin' not found", p.display()));
    doc["buffers"][0]["uri"] = json!("../mesh.bin");
    let p = write_gltf(d, "escape.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: buffer 0: '../mesh.bin' leaves the model's folder", p.display()));
    doc["buffers"][0]["uri"] = json!("/etc/hostname");
    let p = write_gltf(d, "absolute.gltf", &doc, &bin);
    assert_eq!(
        error(&p),
        format!("{}: buffer 0: '/etc/hostname' is an absolute path outside the model's folder", p.display())
    );
    doc["buffers"][0]["uri"] = json!("mesh.bin");
    doc["buffers"][0]["byteLength"] = json!(100);
    let p = write_gltf(d, "short.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: buffer 0: 'mesh.bin' has 44 bytes, but byteLength is 100", p.display()));
    doc["buffers"][0]["byteLength"] = json!(44);
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,AAA*");
    let p = write_gltf(d, "base64.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: buffer 0: invalid base64 character at offset 3", p.display()));
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,AAAA");
    let p = write_gltf(d, "datashort.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: buffer 0: holds 3 bytes, but byteLength is 44", p.display()));

    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["bufferViews"][0]["byteStride"] = json!(8);
    let p = write_gltf(d, "stride.gltf", &doc, &bin);
    assert_eq!(
        error(&p),
        format!(
            "{}: accessor 0 (POSITION): buffer view 0 has byteStride 8, less than the element size 12",
            p.display()
        )
    );
    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["bufferViews"][1]["byteLength"] = json!(4000);
    let p = write_gltf(d, "view.gltf", &doc, &bin);
    assert_eq!(
        error(&p),
        format!("{}: buffer view 1: bytes 36..4036 lie beyond the end of buffer 0 (44 bytes)", p.display())
    );
    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    let p = write_gltf(d, "draco.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: requires unsupported glTF extensions: KHR_draco_mesh_compression", p.display()));
}

#[test]
fn bad_input_recursive_and_deep_node_graphs() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["nodes"] = json!([{ "mesh": 0, "children": [1] }, { "children": [0] }]);
    let p = write_gltf(d, "cycle.gltf", &doc, &bin);
    let t = Instant::now();
    assert_eq!(error(&p), format!("{}: node 0: recursive node graph (node 0 is its own ancestor)", p.display()));
    assert!(t.elapsed() < Duration::from_secs(1));
    let chain: Vec<Value> =
        (0..300).map(|i| if i < 299 { json!({ "children": [i + 1] }) } else { json!({ "mesh": 0 }) }).collect();
    doc["nodes"] = json!(chain);
    let p = write_gltf(d, "deep.gltf", &doc, &bin);
    assert_eq!(error(&p), format!("{}: node 256: node hierarchy deeper than 256", p.display()));
    // Two parents: invalid glTF, used once with a warning.
    doc["nodes"] = json!([{ "children": [2] }, { "children": [2] }, { "mesh": 0 }]);
    doc["scenes"] = json!([{ "nodes": [0, 1] }]);
    let p = write_gltf(d, "dag.gltf", &doc, &bin);
    let (s, w) = loads(&p);
    assert_eq!(triangles(&s), 1);
    assert_eq!(w, vec![format!("{}: node 2 has more than one parent (invalid glTF); used once", p.display())]);
}

#[test]
fn bad_input_nan_and_degenerate_triangles_are_dropped_and_counted() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [f32::NAN, 0.0, 0.0], [2.0, 0.0, 0.0]];
    let (doc, bin) = gltf_doc(&positions, &[0, 1, 2, 0, 3, 1, 0, 1, 4]);
    let p = write_gltf(d, "nan.gltf", &doc, &bin);
    let (s, w) = loads(&p);
    assert_eq!(triangles(&s), 1);
    assert_eq!(
        w,
        vec![format!(
            "{}: dropped 1 triangles with NaN or infinite vertices; dropped 1 zero-area triangles",
            p.display()
        )]
    );
    let Shape::Triangles(m) = &s.shapes[0] else { panic!() };
    assert_eq!(m.positions.len(), 3, "unused vertices removed");
    // All triangles bad: an error that says why.
    let (doc, bin) = gltf_doc(&positions, &[0, 3, 1]);
    let p = write_gltf(d, "allnan.gltf", &doc, &bin);
    assert_eq!(
        error(&p),
        format!(
            "{}: nothing to render: no triangles in the model (dropped 1 triangles with NaN or infinite vertices)",
            p.display()
        )
    );
    let p = write(d, "nan.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 4 2\n");
    let (s, w) = loads(&p);
    assert_eq!(triangles(&s), 1);
    assert_eq!(w, vec![format!("{}: dropped 1 triangles with NaN or infinite vertices", p.display())]);
}

#[test]
fn bad_input_missing_textures_fall_back_to_the_factor() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc["materials"] = json!([{ "pbrMetallicRoughness": {
        "baseColorFactor": [0.5, 0.25, 1.0, 1.0], "metallicFactor": 0.0, "baseColorTexture": { "index": 0 } } }]);
    doc["textures"] = json!([{ "source": 0 }, { "source": 1 }]);
    doc["images"] = json!([{ "uri": "nope.png" }, { "uri": "../../outside.png" }]);
    let p = write_gltf(d, "tex.gltf", &doc, &bin);
    let (s, w) = loads(&p);
    assert_eq!(w, vec![format!("{}: image 0: 'nope.png' not found; texture dropped (untextured)", p.display())]);
    let Model::Phong(ph) = &s.materials[0].model else { panic!("phong") };
    assert_eq!((ph.diffuse, ph.diffuse_texture.is_none()), (glam::Vec3::new(0.5, 0.25, 1.0), true));
    assert!(s.surfaces[0].uvs.is_empty(), "no texture, no UVs");
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = json!(1);
    let p = write_gltf(d, "tex2.gltf", &doc, &bin);
    let (_, w) = loads(&p);
    assert_eq!(
        w,
        vec![format!(
            "{}: image 1: '../../outside.png' leaves the model's folder; texture dropped (untextured)",
            p.display()
        )]
    );
}

#[test]
fn bad_input_supported_required_extensions_load() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (mut doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    doc["extensionsUsed"] = json!([
        "KHR_materials_transmission",
        "KHR_materials_volume",
        "KHR_materials_dispersion",
        "KHR_materials_ior",
        "KHR_materials_clearcoat"
    ]);
    doc["extensionsRequired"] = json!(["KHR_materials_volume", "KHR_materials_dispersion"]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc["materials"] = json!([{ "extensions": {
        "KHR_materials_transmission": { "transmissionFactor": 1.0 },
        "KHR_materials_ior": { "ior": 1.6 },
        "KHR_materials_dispersion": { "dispersion": 0.5 },
        "KHR_materials_volume": { "thicknessFactor": 1.0 } } }]);
    let p = write_gltf(d, "glass.gltf", &doc, &bin);
    let (s, w) = loads(&p);
    assert_eq!(w, vec![format!("{}: glTF extensions not supported, ignored: KHR_materials_clearcoat", p.display())]);
    let Model::Dielectric(g) = &s.materials[0].model else { panic!("dielectric") };
    assert_eq!(g.ior, Ior::Abbe { n_d: 1.6, v_d: 40.0 });
    assert!(!g.thin_walled && g.attenuation.is_none());
    doc["materials"][0]["extensions"]["KHR_materials_ior"]["ior"] = json!(0.0);
    let p = write_gltf(d, "infinite.gltf", &doc, &bin);
    let Model::Dielectric(g) = &loads(&p).0.materials[0].model else { panic!("dielectric") };
    assert_eq!(g.ior, Ior::Constant(f32::INFINITY), "ior 0 means infinite (no dispersion then)");
}

#[test]
fn bad_input_obj_and_mtl() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let p = write(d, "v.obj", "v 0 0 0\nv 1 0\nf 1 2 3\n");
    assert_eq!(error(&p), format!("{}:2: bad vertex position (v needs 3 numbers)", p.display()));
    let p = write(d, "f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    assert_eq!(error(&p), format!("{}:4: bad face", p.display()));
    let p = write(d, "idx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    // Face indices are checked line by line before the faces are read: the line is named.
    let missing = "face corner 3: vertex index 9 does not exist (3 v in the file)";
    assert_eq!(error(&p), format!("{}:4: {missing}", p.display()));
    let p = write(d, "idx2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\ng next\nf 1 2 3\n");
    assert_eq!(error(&p), format!("{}:4: {missing}", p.display()));
    let p = write(d, "text.obj", "hello world\nthis is not a model\n");
    assert_eq!(error(&p), format!("{}: nothing to render: no triangles in the model", p.display()));

    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
    let p = write(d, "nomtl.obj", format!("mtllib nope.mtl\nusemtl red\n{tri}f 1 2 3\n"));
    let (s, w) = loads(&p);
    assert_eq!(triangles(&s), 1);
    assert_eq!(
        w,
        vec![
            format!("{}: line 1: mtllib 'nope.mtl' not found; default material used", p.display()),
            format!("{}: line 2: usemtl 'red': no such material; default material used", p.display()),
        ]
    );
    let p = write(d, "escape.obj", format!("mtllib ../x.mtl\n{tri}f 1 2 3\n"));
    let (_, w) = loads(&p);
    assert_eq!(
        w,
        vec![format!("{}: line 1: mtllib '../x.mtl' leaves the model's folder; default material used", p.display())]
    );

    let mtl = write(
        d,
        "m.mtl",
        "newmtl glass\nillum 7\nNi 1.33\nKd 1 1\nnewmtl tex\nmap_Kd -s 2 wood.png\nmap_Ks ../../x.png\n",
    );
    write(d, "wood.png", b"\x89PNG\r\n\x1a\n");
    let p = write(d, "m.obj", format!("mtllib m.mtl\n{tri}usemtl glass\nf 1/1 2/2 3/3\nusemtl tex\nf 1/1 3/3 2/2\n"));
    let (s, w) = loads(&p);
    assert_eq!(
        w,
        vec![
            format!("{}: line 4: Kd needs 1 or 3 numbers, found 2; statement ignored", mtl.display()),
            format!("{}: texture '../../x.png' leaves the model's folder; texture dropped (untextured)", mtl.display()),
        ]
    );
    let Model::Dielectric(g) = &s.materials[0].model else { panic!("glass") };
    assert_eq!(g.ior, Ior::Constant(1.33));
    assert!(s.surfaces[0].uvs.is_empty(), "glass has no texture: no UVs");
    let Model::Phong(ph) = &s.materials[1].model else { panic!("phong") };
    let t = ph.diffuse_texture.as_ref().expect("map_Kd");
    assert_eq!((t.path.clone(), t.transform.scale), (d.join("wood.png"), glam::Vec2::splat(2.0)));
    assert_eq!(
        s.surfaces[1].uvs[0],
        vec![glam::Vec2::new(0.0, 1.0), glam::Vec2::new(0.0, 0.0), glam::Vec2::new(1.0, 1.0)]
    );
}
