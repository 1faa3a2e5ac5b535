//! Scene loading on real files: the shared assets, Debian's assimp test models, and
//! the scene files in `scenes/`, with exact expected values for known assets.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use snell::geom::Shape;
use snell::scene::load::gltf;
use snell::scene::{Fov, Projection, Scene};

use crate::util::load_warned;
use snell::shading::ior::Ior;
use snell::shading::light::Light;
use snell::shading::material::Attenuation;
use snell::shading::material::{Mirror, Model};
use snell::shading::texture::Wrap;

use crate::util;

/// Debian's assimp-testmodels.
const ASSIMP_MODELS: &str = "/usr/share/assimp/models";

fn model_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for p in paths {
        let ext = p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if p.is_dir() {
            model_files(&p, out);
        } else if matches!(ext.as_deref(), Some("obj" | "gltf" | "glb")) {
            out.push(p);
        }
    }
}

/// Loads every model under `dir`; returns (loaded, rejected). Panics are caught and
/// fail the test, as do errors that do not name the file.
fn load_corpus(dir: &Path) -> (usize, usize) {
    let mut files = Vec::new();
    model_files(dir, &mut files);
    assert!(!files.is_empty(), "no models under {}", dir.display());
    let (mut loaded, mut rejected, mut panics) = (0, 0, Vec::new());
    for file in &files {
        match catch_unwind(AssertUnwindSafe(|| load_warned(file))) {
            Ok(Ok((scene, _))) => {
                // Lit by lights of its own or the default ones, or by a lamp it emits.
                let lit = !scene.lights.is_empty() || snell::scene::defaults::has_lamp(&scene);
                assert!(!scene.shapes.is_empty() && scene.camera.is_some() && lit, "{}", file.display());
                loaded += 1;
            }
            Ok(Err(e)) => {
                let message = e.to_string();
                assert!(message.starts_with(&file.display().to_string()), "error does not name the file: {message}");
                assert!(!message.contains('\n'), "not one line: {message}");
                assert!(message.len() > file.display().to_string().len() + 5, "empty message: {message}");
                rejected += 1;
            }
            Err(_) => panics.push(file.display().to_string()),
        }
    }
    println!("{}: {loaded} loaded, {rejected} rejected, {} panics", dir.display(), panics.len());
    assert_eq!(panics, Vec::<String>::new(), "loaders panicked");
    (loaded, rejected)
}

#[test]
fn loaders_shared_assets_load() {
    let Some(dir) = util::assets("loaders_shared_assets_load") else { return };
    assert_eq!(load_corpus(&dir), (66, 9));
}

#[test]
fn loaders_assimp_models_load_or_fail_clearly() {
    let dir = Path::new(ASSIMP_MODELS);
    if !dir.is_dir() {
        assert!(std::env::var_os("CI").is_none(), "{ASSIMP_MODELS} is missing (apt-get install assimp-testmodels)");
        eprintln!("NOTICE: loaders_assimp_models_load_or_fail_clearly skipped: {ASSIMP_MODELS} not found");
        return;
    }
    assert_eq!(load_corpus(dir), (40, 38));
}

fn load(path: &Path) -> (Scene, Vec<String>) {
    load_warned(path).unwrap_or_else(|e| panic!("{e}"))
}

fn triangles(s: &Scene) -> usize {
    s.shapes.iter().map(|s| if let Shape::Triangles(m) = s { m.len() } else { 0 }).sum()
}

#[test]
fn loaders_box_has_12_triangles_with_normals_only() {
    let Some(dir) = util::assets("loaders_box_has_12_triangles_with_normals_only") else { return };
    let (s, warnings) = load(&dir.join("gltf/Box/glTF-Binary/Box.glb"));
    assert_eq!(warnings, Vec::<String>::new());
    assert_eq!((s.shapes.len(), triangles(&s)), (1, 12));
    let surface = &s.surfaces[0];
    assert_eq!(surface.normals.as_ref().map(Vec::len), Some(24));
    assert!(surface.uvs.is_empty() && surface.tangents.is_none(), "no textures: no UVs, no tangents");
    // Defaults were added: a camera and the key and fill lights.
    assert_eq!(s.lights.len(), 2);
    assert!(s.camera.is_some());
}

#[test]
fn loaders_textured_box_keeps_uvs_and_embedded_image() {
    let Some(dir) = util::assets("loaders_textured_box_keeps_uvs_and_embedded_image") else { return };
    let path = dir.join("gltf/BoxTextured/glTF-Binary/BoxTextured.glb");
    let (s, _) = load(&path);
    assert_eq!(s.surfaces[0].uvs.len(), 1);
    assert_eq!(s.surfaces[0].uvs[0].len(), 24);
    let Model::Phong(p) = &s.materials[s.surfaces[0].material as usize].model else { panic!("phong") };
    let t = p.diffuse_texture.as_ref().expect("base colour texture");
    let image = t.embedded.as_ref().expect("embedded in the GLB");
    assert_eq!(image.mime_type.as_deref(), Some("image/png"));
    assert!(image.bytes.starts_with(b"\x89PNG"));
    assert_eq!(t.path, PathBuf::from(format!("{}#images[0]", path.display())));
    assert!(t.srgb);
}

#[test]
fn loaders_cameras_gltf_projections() {
    let Some(dir) = util::assets("loaders_cameras_gltf_projections") else { return };
    let (s, _) = load(&dir.join("gltf/Cameras/glTF/Cameras.gltf"));
    let c = s.camera.expect("the first camera node");
    assert_eq!(c.projection, Projection::Perspective { fov: Fov::Vertical(0.7) });
    assert_eq!(c.aspect, Some(1.0));
    assert_eq!(c.to_world, Mat4::from_translation(Vec3::new(0.5, 0.5, 3.0)));
    // The second camera, picked by a scene file.
    let tmp = tempfile::tempdir().unwrap();
    let toml = tmp.path().join("cam.toml");
    let file = dir.join("gltf/Cameras/glTF/Cameras.gltf");
    std::fs::write(&toml, format!("[camera]\ngltf = 1\n[[include]]\nfile = {:?}\n", file.display().to_string()))
        .unwrap();
    let (s, _) = load(&toml);
    let c = s.camera.unwrap();
    assert_eq!(c.projection, Projection::Orthographic { half_width: 1.0, half_height: Some(1.0) });
    assert_eq!(c.aspect, Some(1.0));
}

#[test]
fn loaders_lights_punctual_lamp_has_5_point_lights() {
    let Some(dir) = util::assets("loaders_lights_punctual_lamp_has_5_point_lights") else { return };
    let (s, _) = load(&dir.join("gltf/LightsPunctualLamp/glTF/LightsPunctualLamp.gltf"));
    assert_eq!(s.lights.len(), 5);
    assert!(s.lights.iter().all(|l| matches!(l, Light::Point { range: None, .. })));
    let Light::Point { intensity, .. } = s.lights[0] else { unreachable!() };
    assert_eq!(intensity, Vec3::new(1.0, 0.631_875, 0.239_099_76) * 15.0, "candela × colour");
    let Light::Point { intensity, .. } = s.lights[1] else { unreachable!() };
    assert_eq!(intensity, Vec3::splat(1.5), "white by default");
}

#[test]
fn loaders_transmission_roughness_iors() {
    let Some(dir) = util::assets("loaders_transmission_roughness_iors") else { return };
    let (s, _) = load(&dir.join("gltf/TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb"));
    let mut iors: Vec<(String, f32, bool)> = s
        .materials
        .iter()
        .filter_map(|m| match &m.model {
            Model::Dielectric(d) => match d.ior {
                Ior::Constant(n) => Some((m.name.clone(), n, d.thin_walled)),
                _ => None,
            },
            _ => None,
        })
        .collect();
    iors.sort_by(|a, b| a.1.total_cmp(&b.1));
    let expected = [("Mat_IOR_1.0", 1.0), ("Mat_IOR_1.33", 1.33), ("Mat_IOR_1.50", 1.5), ("Mat_IOR_1.76", 1.76)];
    let expected: Vec<(String, f32, bool)> = expected
        .iter()
        .map(|&(n, i)| (n.to_string(), i, false))
        .chain([("Mat_IOR_2.42".to_string(), 2.42, false)])
        .collect();
    assert_eq!(iors, expected);
}

#[test]
fn loaders_attenuation_test_volumes() {
    let Some(dir) = util::assets("loaders_attenuation_test_volumes") else { return };
    let (s, _) = load(&dir.join("gltf/AttenuationTest/glTF-Binary/AttenuationTest.glb"));
    let find = |name: &str| match &s.materials.iter().find(|m| m.name == name).expect(name).model {
        Model::Dielectric(d) => d.clone(),
        other => panic!("{name}: {other:?}"),
    };
    let color = Vec3::new(0.1, 0.5, 0.9);
    let d = find("R5_Attenuation_1.5");
    assert_eq!(d.attenuation, Some(Attenuation { color, distance: 0.666_666_7 }));
    assert!(!d.thin_walled);
    assert_eq!(d.transmission_tint, Vec3::ONE);
    assert_eq!(find("R5_Attenuation_0.25").attenuation, Some(Attenuation { color, distance: 4.0 }));
    // Transmission without a volume: a thin wall tinted by the base colour.
    let d = find("R1_Sample_2.0");
    assert!(d.thin_walled && d.attenuation.is_none());
    assert_eq!(d.transmission_tint, Vec3::new(0.01, 0.25, 0.81));
}

#[test]
fn loaders_texture_transform_and_samplers() {
    let Some(dir) = util::assets("loaders_texture_transform_and_samplers") else { return };
    let (s, _) = load(&dir.join("gltf/TextureTransformTest/glTF/TextureTransformTest.gltf"));
    let textures: Vec<_> = s
        .materials
        .iter()
        .filter_map(|m| match &m.model {
            Model::Phong(p) => p.diffuse_texture.clone().map(|t| (m.name.clone(), t)),
            _ => None,
        })
        .collect();
    let (_, t) = textures.iter().find(|(n, _)| n == "Offset U").expect("Offset U");
    assert_eq!(t.transform.offset, glam::Vec2::new(0.5, 0.0));
    assert!(t.path.ends_with("UV.png") && t.embedded.is_none());
    assert_eq!((t.wrap, t.nearest, t.uv_set), ([Wrap::ClampToEdge; 2], false, 0));
    let (_, t) = textures.iter().find(|(n, _)| n == "Rotation").expect("Rotation");
    assert_eq!(t.transform.rotation, std::f32::consts::FRAC_PI_8, "0.39269908169872414 in the file");
    let (_, t) = textures.iter().find(|(n, _)| n == "Scale").expect("Scale");
    assert_eq!(t.transform.scale, glam::Vec2::new(1.5, 1.5));
    assert!(t.path.ends_with("Arrow.png"));

    let (s, _) = load(&dir.join("gltf/TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb"));
    let wraps: Vec<[Wrap; 2]> = s
        .materials
        .iter()
        .filter_map(|m| match &m.model {
            Model::Phong(p) => p.diffuse_texture.as_ref().map(|t| t.wrap),
            _ => None,
        })
        .collect();
    for w in [
        [Wrap::Repeat, Wrap::MirroredRepeat],
        [Wrap::MirroredRepeat, Wrap::Repeat],
        [Wrap::Repeat, Wrap::ClampToEdge],
        [Wrap::ClampToEdge, Wrap::Repeat],
        [Wrap::Repeat, Wrap::Repeat],
    ] {
        assert!(wraps.contains(&w), "{w:?} in {wraps:?}");
    }
    let sided = |name: &str| s.materials.iter().find(|m| m.name == name).expect(name).double_sided;
    assert!(sided("DoubleSidedMaterial") && !sided("SingleSidedMaterial"));
}

/// Writes `src` (a GLB) to `dst` with `edit` applied to its JSON.
fn rewrite_glb(src: &Path, dst: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let bytes = std::fs::read(src).unwrap();
    let n = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + n]).unwrap();
    edit(&mut json);
    let mut j = serde_json::to_vec(&json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let rest = &bytes[20 + n..];
    let mut out = bytes[..12].to_vec();
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&j);
    out.extend(rest);
    let total = out.len() as u32;
    out[8..12].copy_from_slice(&total.to_le_bytes());
    std::fs::write(dst, out).unwrap();
}

#[test]
fn loaders_generated_tangents_match_the_files() {
    let Some(dir) = util::assets("loaders_generated_tangents_match_the_files") else { return };
    let src = dir.join("gltf/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let (with, _) = load(&src);
    let tmp = tempfile::tempdir().unwrap();
    let stripped = tmp.path().join("no-tangents.glb");
    rewrite_glb(&src, &stripped, |j| {
        for m in j["meshes"].as_array_mut().unwrap() {
            for p in m["primitives"].as_array_mut().unwrap() {
                p["attributes"].as_object_mut().unwrap().remove("TANGENT");
            }
        }
    });
    let (generated, _) = load(&stripped);
    let key = |p: Vec3, n: Vec3| (p.to_array().map(f32::to_bits), n.to_array().map(f32::to_bits));
    let mut file_tangents = std::collections::HashMap::new();
    let Shape::Triangles(m) = &with.shapes[0] else { panic!() };
    let s = &with.surfaces[0];
    for (i, p) in m.positions.iter().enumerate() {
        file_tangents.insert(key(*p, s.normals.as_ref().unwrap()[i]), s.tangents.as_ref().unwrap()[i]);
    }
    let Shape::Triangles(g) = &generated.shapes[0] else { panic!() };
    let gs = &generated.surfaces[0];
    let (mut same, mut total) = (0, 0);
    for (i, p) in g.positions.iter().enumerate() {
        let Some(f) = file_tangents.get(&key(*p, gs.normals.as_ref().unwrap()[i])) else { continue };
        let t = gs.tangents.as_ref().unwrap()[i];
        total += 1;
        if t.w == f.w && t.truncate().dot(f.truncate()) > 0.99 {
            same += 1;
        }
    }
    println!("generated tangents: {same} of {total} agree with the file's");
    assert!(total > 1000, "{total} vertices compared");
    assert!(same * 100 >= total * 95, "{same} of {total} tangents agree with the file's");
}

#[test]
fn loaders_cornell_sphere_materials() {
    let Some(dir) = util::assets("loaders_cornell_sphere_materials") else { return };
    let (s, warnings) = load(&dir.join("obj/mcguire-cornell/CornellBox-Sphere.obj"));
    assert_eq!(warnings, Vec::<String>::new());
    assert_eq!((s.shapes.len(), triangles(&s)), (7, 2186));
    let find = |name: &str| &s.materials.iter().find(|m| m.name == name).expect(name).model;
    let Model::Dielectric(glass) = find("rightSphere") else { panic!("glass") };
    assert_eq!(glass.ior, Ior::Constant(2.5));
    assert_eq!(glass.transmission_tint, Vec3::ONE, "Tf 0 0 0 on glass means clear");
    assert_eq!(find("leftSphere"), &Model::Mirror(Mirror { reflectance: Vec3::splat(0.95) }));
    let Model::Phong(floor) = find("floor") else { panic!("phong") };
    assert_eq!((floor.diffuse, floor.specular, floor.shininess), (Vec3::new(0.725, 0.71, 0.0), Vec3::ZERO, 10.0));
    // The original box's lamp (Ke 17 12 4, no map_Ke) is its light: a mesh light, and
    // no key and fill.
    let (s, _) = load(&dir.join("obj/mcguire-cornell/CornellBox-Original.obj"));
    assert!(s.lights.is_empty());
    let lamps = snell::scene::emitters(&s);
    assert_eq!(lamps.len(), 1);
    assert_eq!((lamps[0].emission, lamps[0].textured, lamps[0].mesh.len()), (Vec3::new(17.0, 12.0, 4.0), false, 2));
}

#[test]
fn loaders_dragons() {
    let Some(dir) = util::assets("loaders_dragons") else { return };
    let glb = dir.join("meshes/stanford_dragon_vrip.glb");
    let t = std::time::Instant::now();
    let (s, warnings) = load(&glb);
    let glb_seconds = t.elapsed().as_secs_f64();
    assert_eq!(warnings, vec![format!("{}: dropped 108 zero-area triangles", glb.display())]);
    assert_eq!((s.shapes.len(), triangles(&s)), (1, 871_306));
    assert!(s.surfaces[0].normals.is_none(), "positions only: flat shading");
    assert_eq!(gltf::load_triangles(&glb).unwrap().0.len(), 871_414, "load_triangles keeps every triangle");
    let t = std::time::Instant::now();
    let (s, warnings) = load(&dir.join("meshes/stanford_dragon_vrip_res2.obj"));
    let obj_seconds = t.elapsed().as_secs_f64();
    assert_eq!(warnings, Vec::<String>::new());
    assert_eq!((s.shapes.len(), triangles(&s)), (1, 202_520));
    println!("dragon load: glb {glb_seconds:.3} s, obj {obj_seconds:.3} s");
}

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

#[test]
fn loaders_scene_files_load() {
    let expect = [
        // (file, shapes, lights, materials)
        ("glass-sphere.toml", 3, 1, 3),
        ("glass-sphere-two-lights.toml", 3, 2, 3),
        ("mirror-glass.toml", 8, 2, 7),
        ("cornell-box.toml", 8, 0, 6), // lit by its lamp panel
        ("conductors.toml", 8, 2, 8),
        ("lecture-spheres.toml", 5, 2, 5),
    ];
    for (file, shapes, lights, materials) in expect {
        let (s, warnings) = load(&scenes_dir().join(file));
        assert_eq!(warnings, Vec::<String>::new(), "{file}");
        assert_eq!((s.shapes.len(), s.lights.len(), s.materials.len()), (shapes, lights, materials), "{file}");
        assert!(s.camera.is_some(), "{file}");
    }
    let (s, _) = load(&scenes_dir().join("cornell-box.toml"));
    assert_eq!((s.settings.width, s.settings.height, s.settings.spp), (512, 512, 16));
    let glass = s.materials.iter().find(|m| m.name == "glass").expect("glass");
    let Model::Dielectric(d) = &glass.model else { panic!("glass") };
    assert_eq!(d.ior, Ior::Constant(1.5));
    let (s, _) = load(&scenes_dir().join("mirror-glass.toml"));
    assert!(s.materials.iter().any(|m| matches!(&m.model, Model::Dielectric(d) if d.ior.is_dispersive())));
}

#[test]
fn loaders_glass_dragon_scene() {
    if util::assets("loaders_glass_dragon_scene").is_none() {
        return;
    }
    let (s, _) = load(&scenes_dir().join("glass-dragon.toml"));
    assert_eq!((s.settings.width, s.settings.height, s.settings.spp), (512, 512, 16));
    // The dragon, the floor and the back wall as meshes; the sky as a sphere.
    assert_eq!((s.shapes.len(), s.lights.len()), (4, 2));
    assert_eq!(triangles(&s), 871_306 + 2 * 12 * 12);
    let b = s.shapes[0].bounds();
    assert!(b.min.y.abs() < 1e-3, "the dragon stands on the floor: {b:?}");
    assert!((b.max.x - b.min.x - 2.049).abs() < 0.01, "scaled ten times: {b:?}");
    let Model::Dielectric(_) = &s.materials[s.surfaces[0].material as usize].model else { panic!("glass override") };
    assert!(s.surfaces[0].uvs.is_empty());
}
