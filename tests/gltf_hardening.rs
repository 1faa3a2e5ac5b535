//! Untrusted glTF: every index checked before the `gltf` crate sees it, texCoord an
//! index and never a size, a byte order mark accepted, only regular files read,
//! repeated primitives instanced, and dropped lights explained. Each case is written
//! to a temporary folder here (the stored reproductions of `../shared/repro` are
//! run through the binary by `repro.rs`).

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use snell::integrator::{self, RenderOptions};
use snell::scene::Scene;

use crate::util::{load, load_warned};
use snell::shading::material::Model;

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn error(path: &Path) -> String {
    match load_warned(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

fn loads(path: &Path) -> (Scene, Vec<String>) {
    load_warned(path).unwrap_or_else(|e| panic!("{e}"))
}

/// The warnings about `path`, without its name.
fn about<'a>(path: &Path, warnings: &'a [String]) -> Vec<&'a str> {
    let prefix = format!("{}: ", path.display());
    warnings.iter().filter_map(|w| w.strip_prefix(prefix.as_str())).collect()
}

/// A 2×2 RGB PNG.
fn png() -> Vec<u8> {
    png_of(&[255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255], 2)
}

/// An RGB PNG of `side`² texels.
fn png_of(rgb: &[u8], side: u32) -> Vec<u8> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(rgb, side, side, image::ExtendedColorType::Rgb8).unwrap();
    out
}

/// The stored reproductions' layout: `quad.bin` holds a quad's positions (view 0),
/// u16 indices (view 1) and UVs (view 2); accessors 0, 1, 2 read them; material 0 has
/// a base colour texture on image 0 (`tex.png`).
fn quad(dir: &Path) -> Value {
    let positions: [[f32; 3]; 4] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    let uvs: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend(uvs.iter().flatten().flat_map(|f| f.to_le_bytes()));
    write(dir, "quad.bin", &bin);
    write(dir, "tex.png", png());
    json!({
        "asset": { "version": "2.0" },
        "scene": 0, "scenes": [{ "nodes": [0] }], "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0, "TEXCOORD_0": 2 }, "indices": 1, "material": 0 }] }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0] },
            { "bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR" },
            { "bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 12 },
            { "buffer": 0, "byteOffset": 60, "byteLength": 32 }
        ],
        "buffers": [{ "byteLength": 92, "uri": "quad.bin" }],
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicFactor": 0 } }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": "tex.png" }]
    })
}

fn write_doc(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    write(dir, name, serde_json::to_vec(doc).unwrap())
}

/// The base colour texture of material 0, if kept.
fn base_texture(s: &Scene) -> Option<&snell::shading::texture::TextureRef> {
    match &s.materials[0].model {
        Model::Phong(p) => p.diffuse_texture.as_ref(),
        other => panic!("not Phong: {other:?}"),
    }
}

#[test]
fn gltf_hardening_an_accessor_that_does_not_exist_is_named() {
    // f_pos_oob: POSITION names accessor 3 of 3 (the crate's own check panicked).
    let tmp = tempfile::tempdir().unwrap();
    let mut doc = quad(tmp.path());
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(3);
    let p = write_doc(tmp.path(), "m.gltf", &doc);
    assert_eq!(
        error(&p),
        format!(
            "{}: meshes[0].primitives[0].attributes.POSITION: accessor 3 does not exist (3 accessors)",
            p.display()
        )
    );
}

/// A change to a document.
type Edit = fn(&mut Value);

#[test]
fn gltf_hardening_out_of_range_indices_are_errors_with_their_path() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cases: [(&str, Edit, &str); 7] = [
        ("node", |v| v["nodes"][0]["mesh"] = json!(1), "nodes[0].mesh: mesh 1 does not exist (1 mesh)"),
        // 2³² would wrap to mesh 0 in the crate's 32-bit indices.
        (
            "wrap",
            |v| v["nodes"][0]["mesh"] = json!(4_294_967_296u64),
            "nodes[0].mesh: mesh 4294967296 does not exist (1 mesh)",
        ),
        (
            "view",
            |v| v["bufferViews"][2]["buffer"] = json!(7),
            "bufferViews[2].buffer: buffer 7 does not exist (1 buffer)",
        ),
        ("source", |v| v["textures"][0]["source"] = json!(1), "textures[0].source: image 1 does not exist (1 image)"),
        ("skin", |v| v["skins"] = json!([{ "joints": [0, 5] }]), "skins[0].joints[1]: node 5 does not exist (1 node)"),
        (
            "ext",
            |v| {
                v["materials"][0]["extensions"] =
                    json!({ "KHR_materials_sheen": { "sheenColorTexture": { "index": 4 } } })
            },
            "materials[0].extensions.KHR_materials_sheen.sheenColorTexture.index: texture 4 does not exist (1 texture)",
        ),
        (
            "negative",
            |v| v["meshes"][0]["primitives"][0]["indices"] = json!(-1),
            "meshes[0].primitives[0].indices: -1 is not an index (a non-negative integer)",
        ),
    ];
    for (name, edit, message) in cases {
        let mut doc = quad(d);
        edit(&mut doc);
        let p = write_doc(d, &format!("{name}.gltf"), &doc);
        assert_eq!(error(&p), format!("{}: {message}", p.display()), "{name}");
    }
}

#[test]
fn gltf_hardening_a_camera_without_its_projection_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let mut doc = quad(tmp.path());
    doc["cameras"] = json!([{ "type": "orthographic", "perspective": { "yfov": 1.0, "znear": 0.1 } }]);
    doc["nodes"][0]["camera"] = json!(0);
    let p = write_doc(tmp.path(), "cam.gltf", &doc);
    assert_eq!(
        error(&p),
        format!("{}: cameras[0]: type is 'orthographic' but it has no orthographic object", p.display())
    );
}

#[test]
fn gltf_hardening_images_without_mime_type_or_source() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // f_img_nomime: the view holds UVs, not an image: a missing texture.
    let mut doc = quad(d);
    doc["images"] = json!([{ "bufferView": 2 }]);
    let p = write_doc(d, "nomime.gltf", &doc);
    let (s, w) = loads(&p);
    assert_eq!(
        about(&p, &w),
        [
            "image 0: no mimeType (glTF requires one for a bufferView image), and its bytes are not PNG or JPEG; texture dropped (untextured)"
        ]
    );
    assert!(base_texture(&s).is_none());
    // A PNG in a view without mimeType: kept, read from its bytes.
    let mut bin = std::fs::read(d.join("quad.bin")).unwrap();
    let image = png();
    let views = doc["bufferViews"].as_array_mut().unwrap();
    views.push(json!({ "buffer": 0, "byteOffset": bin.len(), "byteLength": image.len() }));
    bin.extend(&image);
    doc["buffers"][0] = json!({ "byteLength": bin.len(), "uri": "png.bin" });
    write(d, "png.bin", &bin);
    doc["images"] = json!([{ "bufferView": 3 }]);
    let p = write_doc(d, "pngview.gltf", &doc);
    let (s, w) = loads(&p);
    assert_eq!(
        about(&p, &w),
        ["image 0: no mimeType (glTF requires one for a bufferView image); read as PNG, as its bytes say"]
    );
    let embedded = base_texture(&s).and_then(|t| t.embedded.as_ref()).expect("embedded texture kept");
    assert_eq!((&*embedded.bytes, embedded.mime_type.as_deref()), (&image[..], None));
    // f_img_nouri: neither uri nor bufferView.
    doc["images"] = json!([{}]);
    let p = write_doc(d, "nouri.gltf", &doc);
    let (s, w) = loads(&p);
    assert_eq!(about(&p, &w), ["image 0: has neither uri nor bufferView; texture dropped (untextured)"]);
    assert!(base_texture(&s).is_none());
}

#[test]
fn gltf_hardening_tex_coord_is_checked_against_the_primitive() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // g_texcoord_u32max: the set index used to size an allocation of 96 GiB.
    let mut doc = quad(d);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(4_294_967_295u64);
    let p = write_doc(d, "max.gltf", &doc);
    assert_eq!(
        error(&p),
        format!(
            "{}: mesh 0 primitive 0: material 0 baseColorTexture reads texCoord 4294967295, but the primitive has 1 UV set (TEXCOORD_0)",
            p.display()
        )
    );
    // The KHR_texture_transform override, on a named material.
    let mut doc = quad(d);
    doc["materials"][0]["name"] = json!("wood");
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
        json!({ "KHR_texture_transform": { "texCoord": 1 } });
    let p = write_doc(d, "override.gltf", &doc);
    assert_eq!(
        error(&p),
        format!(
            "{}: mesh 0 primitive 0: material 0 'wood' baseColorTexture reads texCoord 1, but the primitive has 1 UV set (TEXCOORD_0)",
            p.display()
        )
    );
    // Present, but past the four sets snell keeps.
    let mut doc = quad(d);
    let attrs = &mut doc["meshes"][0]["primitives"][0]["attributes"];
    for k in 1..=4 {
        attrs[format!("TEXCOORD_{k}")] = json!(2);
    }
    doc["materials"][0]["normalTexture"] = json!({ "index": 0, "texCoord": 4 });
    let p = write_doc(d, "five.gltf", &doc);
    assert_eq!(
        error(&p),
        format!(
            "{}: mesh 0 primitive 0: material 0 normalTexture reads texCoord 4: snell reads at most 4 UV sets (TEXCOORD_0 to TEXCOORD_3)",
            p.display()
        )
    );
    // A set the primitive has is read into its place.
    let mut doc = quad(d);
    doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = json!(2);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
    let p = write_doc(d, "one.gltf", &doc);
    let (s, w) = loads(&p);
    assert_eq!(about(&p, &w), Vec::<&str>::new());
    assert_eq!(base_texture(&s).map(|t| t.uv_set), Some(1));
    let uvs = &s.surfaces[0].uvs;
    assert_eq!((uvs.len(), uvs[0].len(), uvs[1].len()), (2, 0, 4));
    // No UVs at all under a texture on set 0: zeros, with a warning, as before.
    let mut doc = quad(d);
    doc["meshes"][0]["primitives"][0]["attributes"].as_object_mut().unwrap().remove("TEXCOORD_0");
    let p = write_doc(d, "none.gltf", &doc);
    let (_, w) = loads(&p);
    assert_eq!(about(&p, &w), ["mesh 0 primitive 0: the material reads TEXCOORD_0, which is missing; zeros used"]);
}

/// `doc` as a GLB whose JSON chunk starts with `prefix` (its buffer 0 becomes the BIN chunk).
fn glb(mut doc: Value, bin: &[u8], prefix: &[u8]) -> Vec<u8> {
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    let mut j = prefix.to_vec();
    j.extend(serde_json::to_vec(&doc).unwrap());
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
fn gltf_hardening_a_byte_order_mark_is_accepted() {
    const BOM: &[u8] = b"\xEF\xBB\xBF";
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let doc = quad(d);
    let mut text = BOM.to_vec();
    text.extend(serde_json::to_vec_pretty(&doc).unwrap());
    let (s, w) = loads(&write(d, "bom.gltf", &text));
    assert_eq!((s.triangle_counts().0, w.len()), (2, 0));
    let bin = std::fs::read(d.join("quad.bin")).unwrap();
    let (s, w) = loads(&write(d, "bom.glb", glb(doc, &bin, BOM)));
    assert_eq!((s.triangle_counts().0, w.len()), (2, 0));
    // Only at the start: after a space it is not JSON.
    let mut text = b" ".to_vec();
    text.extend(BOM);
    text.extend(b"{}");
    let p = write(d, "late.gltf", &text);
    assert_eq!(error(&p), format!("{}: not a glTF file (not JSON)", p.display()));
}

#[test]
fn gltf_hardening_application_attributes_are_ignored() {
    let tmp = tempfile::tempdir().unwrap();
    let mut doc = quad(tmp.path());
    doc["meshes"][0]["primitives"][0]["attributes"]["_BATCHID"] = json!(2);
    let (s, w) = loads(&write_doc(tmp.path(), "batch.gltf", &doc));
    assert_eq!((s.triangle_counts().0, w.len()), (2, 0));
}

fn mkfifo(path: &Path) {
    let ok = std::process::Command::new("mkfifo").arg(path).status().expect("mkfifo runs").success();
    assert!(ok, "mkfifo {}", path.display());
}

#[test]
fn gltf_hardening_only_regular_files_are_read() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut doc = quad(d);
    // An image that is a FIFO: a warning, untextured, no hang.
    mkfifo(&d.join("fifo.png"));
    doc["images"][0]["uri"] = json!("fifo.png");
    let p = write_doc(d, "fifotex.gltf", &doc);
    let (s, w) = loads(&p);
    assert_eq!(
        about(&p, &w),
        ["image 0: 'fifo.png' is not a regular file (it is a FIFO); texture dropped (untextured)"]
    );
    assert!(base_texture(&s).is_none());
    // A buffer that is a FIFO or a folder: an error.
    mkfifo(&d.join("fifo.bin"));
    doc["buffers"][0]["uri"] = json!("fifo.bin");
    let p = write_doc(d, "fifobuf.gltf", &doc);
    assert_eq!(error(&p), format!("{}: buffer 0: 'fifo.bin' is not a regular file (it is a FIFO)", p.display()));
    std::fs::create_dir(d.join("dir.bin")).unwrap();
    doc["buffers"][0]["uri"] = json!("dir.bin");
    let p = write_doc(d, "dirbuf.gltf", &doc);
    assert_eq!(error(&p), format!("{}: buffer 0: 'dir.bin' is not a regular file (it is a folder)", p.display()));
    // The model itself.
    let p = d.join("fifo.gltf");
    mkfifo(&p);
    assert_eq!(error(&p), format!("{}: is not a regular file (it is a FIFO)", p.display()));
}

/// A document over one tetrahedron (accessors 0 positions, 1 indices) drawn `n` times
/// along x: by `n` meshes on `n` nodes, or by one mesh on `n` nodes.
fn repeated(dir: &Path, name: &str, n: usize, one_mesh: bool) -> PathBuf {
    let positions: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend([0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    write(dir, "tet.bin", &bin);
    let mesh = json!({ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] });
    let meshes: Vec<Value> = (0..if one_mesh { 1 } else { n }).map(|_| mesh.clone()).collect();
    let nodes: Vec<Value> = (0..n)
        .map(|i| json!({ "mesh": if one_mesh { 0 } else { i }, "translation": [1.5 * i as f32, 0.0, 0.0] }))
        .collect();
    let doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0, "scenes": [{ "nodes": (0..n).collect::<Vec<_>>() }], "nodes": nodes, "meshes": meshes,
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1] },
            { "bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 24 }
        ],
        "buffers": [{ "byteLength": 72, "uri": "tet.bin" }]
    });
    write_doc(dir, name, &doc)
}

#[test]
fn gltf_hardening_meshes_sharing_accessors_are_instanced() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // g_amp_1000meshes in small: 1000 meshes over one accessor set.
    let mut meshes = load(&repeated(d, "meshes.gltf", 1000, false)).unwrap();
    assert_eq!((meshes.shapes.len(), meshes.instances.len()), (1, 1000));
    assert!(meshes.instances.iter().all(|i| i.shape() == 0));
    assert_eq!(meshes.triangle_counts(), (4, 4000));
    // The node-instanced equivalent loads to the same geometry and renders the same image.
    let mut nodes = load(&repeated(d, "nodes.gltf", 1000, true)).unwrap();
    assert_eq!((nodes.shapes.len(), nodes.instances.len()), (1, 1000));
    for s in [&mut meshes, &mut nodes] {
        (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (64, 16, 1, 2);
    }
    let a = integrator::render(&meshes, &RenderOptions::default()).unwrap().film;
    let b = integrator::render(&nodes, &RenderOptions::default()).unwrap().film;
    assert!(a.pixels().iter().any(|p| p.max_element() > 0.0), "something is lit");
    assert!(a.pixels() == b.pixels(), "the two files render differently");
    // Drawn once, a primitive stays a world-space shape.
    let once = load(&repeated(d, "once.gltf", 1, false)).unwrap();
    assert_eq!((once.shapes.len(), once.instances.len()), (1, 0));
}

#[test]
fn gltf_hardening_a_dropped_light_says_why() {
    let tmp = tempfile::tempdir().unwrap();
    let mut doc = quad(tmp.path());
    let lights = json!([
        { "type": "spot", "spot": { "innerConeAngle": 0.8, "outerConeAngle": 0.4 } },
        { "type": "point", "intensity": -3 },
        { "type": "directional" },
        { "type": "area" },
        { "type": "point", "color": [1, 1, 1], "intensity": 5 }
    ]);
    doc["extensions"] = json!({ "KHR_lights_punctual": { "lights": lights } });
    let nodes = doc["nodes"].as_array_mut().unwrap();
    for l in 0..4 {
        nodes.push(json!({ "extensions": { "KHR_lights_punctual": { "light": l } } }));
    }
    // The directional light's node squashes −Z to nothing.
    nodes[3]["scale"] = json!([1, 1, 0]);
    nodes.push(json!({ "translation": [0, 0, 3], "extensions": { "KHR_lights_punctual": { "light": 4 } } }));
    doc["scenes"][0]["nodes"] = json!([0, 1, 2, 3, 4, 5]);
    let p = write_doc(tmp.path(), "lights.gltf", &doc);
    let (s, w) = loads(&p);
    assert_eq!(
        about(&p, &w),
        [
            "node 1: light 0 'spot' ignored: innerConeAngle 0.8 is outside [0, outerConeAngle 0.4]",
            "node 2: light 1 'point' ignored: intensity -3 is negative or not finite",
            "node 3: light 2 'directional' ignored: its node transform collapses its direction (−Z maps to zero or a non-finite vector)",
            "node 4: light 3 'area' ignored: unknown type 'area' (expected point, spot or directional)",
        ]
    );
    assert_eq!(s.lights.len(), 1, "the valid point light is kept");
}

#[test]
fn gltf_hardening_embedded_images_are_copied_once() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut doc = quad(d);
    let mut bin = std::fs::read(d.join("quad.bin")).unwrap();
    // 32×32 texels of noise, which does not compress: larger than the quad's data.
    let mut x = 1u32;
    let noise: Vec<u8> = (0..32 * 32 * 3)
        .map(|_| {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (x >> 24) as u8
        })
        .collect();
    let image = png_of(&noise, 32);
    assert!(image.len() > bin.len());
    let at = bin.len();
    bin.extend(&image);
    bin.push(0);
    write(d, "img.bin", &bin);
    doc["buffers"][0] = json!({ "byteLength": bin.len(), "uri": "img.bin" });
    let views = doc["bufferViews"].as_array_mut().unwrap();
    views.push(json!({ "buffer": 0, "byteOffset": at, "byteLength": image.len() }));
    views.push(json!({ "buffer": 0, "byteOffset": at, "byteLength": image.len() + 1 }));
    // Three materials on three images; images 0 and 1 name the same bytes.
    doc["images"] = json!([
        { "bufferView": 3, "mimeType": "image/png" },
        { "bufferView": 3, "mimeType": "image/png" },
        { "bufferView": 4, "mimeType": "image/png" }
    ]);
    doc["textures"] = json!([{ "source": 0 }, { "source": 1 }, { "source": 2 }]);
    let material =
        |i: usize| json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": i }, "metallicFactor": 0 } });
    doc["materials"] = json!([material(0), material(1), material(2)]);
    let prim = |m: usize| json!({ "attributes": { "POSITION": 0, "TEXCOORD_0": 2 }, "indices": 1, "material": m });
    doc["meshes"] = json!([{ "primitives": [prim(0), prim(1), prim(2)] }]);
    let p = write_doc(d, "shared.gltf", &doc);
    let (s, w) = loads(&p);
    // Image 2 overlaps image 0: copying it too would take more than the buffer holds.
    assert_eq!(
        about(&p, &w),
        [format!(
            "image 2: its buffer view overlaps other images' (they would copy more than the {} bytes the buffers hold); texture dropped (untextured)",
            bin.len()
        )]
    );
    let texture = |m: usize| match &s.materials[m].model {
        Model::Phong(p) => p.diffuse_texture.clone(),
        other => panic!("{other:?}"),
    };
    let (a, b) = (texture(0).unwrap(), texture(1).unwrap());
    assert_eq!(a.path, b.path, "one name: decoded once");
    assert_eq!(a.path, PathBuf::from(format!("{}#images[0]", p.display())));
    assert!(std::sync::Arc::ptr_eq(&a.embedded.unwrap().bytes, &b.embedded.unwrap().bytes));
    assert!(texture(2).is_none());
}

#[test]
fn gltf_hardening_repeated_accessor_definitions_are_instanced() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let p = repeated(d, "dup.gltf", 3, false);
    let mut doc: Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    // Each mesh its own copy of the accessors and views, named apart.
    let (accessors, views) = (doc["accessors"].clone(), doc["bufferViews"].clone());
    let mut all_accessors = Vec::new();
    let mut all_views = Vec::new();
    for m in 0..3 {
        for k in 0..2 {
            let mut v = views[k].clone();
            v["name"] = json!(format!("view {m}.{k}"));
            all_views.push(v);
            let mut a = accessors[k].clone();
            a["bufferView"] = json!(2 * m + k);
            a["name"] = json!(format!("accessor {m}.{k}"));
            all_accessors.push(a);
        }
        doc["meshes"][m]["primitives"][0] = json!({ "attributes": { "POSITION": 2 * m }, "indices": 2 * m + 1 });
    }
    doc["accessors"] = Value::from(all_accessors);
    doc["bufferViews"] = Value::from(all_views);
    // A fourth mesh reads other bytes (its indices from offset 2): its own shape.
    doc["bufferViews"].as_array_mut().unwrap().push(json!({ "buffer": 0, "byteOffset": 50, "byteLength": 18 }));
    doc["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "bufferView": 6, "componentType": 5123, "count": 9, "type": "SCALAR" }));
    doc["meshes"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 6 }] }));
    doc["nodes"].as_array_mut().unwrap().push(json!({ "mesh": 3, "translation": [0, 3, 0] }));
    doc["scenes"][0]["nodes"] = json!([0, 1, 2, 3]);
    let p = write_doc(d, "dup.gltf", &doc);
    let s = load(&p).unwrap();
    assert_eq!((s.shapes.len(), s.instances.len()), (2, 3));
    assert_eq!(s.prototypes(), vec![true, false]);
}

/// KHR_materials_ior below 1 (other than 0) is a load error naming the material; 0 is a
/// perfect reflector, and a strong dispersion is clamped at 1, as the extensions say.
#[test]
fn gltf_hardening_bad_indices_of_refraction_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut doc = quad(dir.path());
    doc["extensionsUsed"] = json!(["KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_dispersion"]);
    doc["materials"][0]["name"] = json!("glass");
    doc["materials"][0]["extensions"] =
        json!({ "KHR_materials_transmission": { "transmissionFactor": 1.0 }, "KHR_materials_ior": { "ior": 0.5 } });
    let path = write_doc(dir.path(), "low.gltf", &doc);
    assert_eq!(
        error(&path),
        format!(
            "{}: material 0 'glass': KHR_materials_ior: ior 0.5 is below 1 (glTF allows 0 or at least 1)",
            path.display()
        )
    );
    // ior 0 is a perfect reflector, as the extension says.
    doc["materials"][0]["extensions"]["KHR_materials_ior"]["ior"] = json!(0.0);
    let (s, _) = loads(&write_doc(dir.path(), "zero.gltf", &doc));
    let Model::Dielectric(d) = &s.materials[0].model else { panic!("dielectric") };
    assert_eq!(d.ior, snell::shading::ior::Ior::Constant(f32::INFINITY));
    // A dispersion strong enough to take n under 1 in the red: KHR_materials_dispersion
    // clamps the index at 1 there, so it loads.
    doc["materials"][0]["extensions"]["KHR_materials_ior"]["ior"] = json!(1.01);
    doc["materials"][0]["extensions"]["KHR_materials_dispersion"] = json!({ "dispersion": 100.0 });
    let (s, _) = loads(&write_doc(dir.path(), "abbe.gltf", &doc));
    let Model::Dielectric(d) = &s.materials[0].model else { panic!("dielectric") };
    assert_eq!(d.ior, snell::shading::ior::Ior::Abbe { n_d: 1.01, v_d: 0.2 });
    assert_eq!(d.ior.at(830.0), 1.0);
}
