//! Memory budgets (issue 14): scene files' `[[include]]` keeps a model's instances,
//! loading and rendering are refused with one exact line when over the memory limit or
//! a texture budget, and the flags and scene settings raise the limits. Every limit is
//! small here, so that no test allocates much.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Quat, Vec3};
use snell::geom::shape::generate;
use snell::geom::{Instance, Shape};
use snell::integrator::{self, RenderOptions};
use snell::scene::budget::GIB;
use snell::scene::{self, Camera, Scene};
use snell::shading::light::{Illuminant, Light};

#[cfg(feature = "cli")]
use crate::repro::run_limited;
use crate::util::load;

/// Writes `m.gltf` + `m.bin` into `dir`: an icosphere (level 1: 42 vertices with
/// normals, 80 triangles) under three nodes (a translation; a rotation and scale; a
/// mirror), and a floor quad (4 vertices, 2 triangles) under a fourth.
fn instanced_gltf(dir: &Path) -> PathBuf {
    instanced_gltf_under(dir, "m", None)
}

/// As [`instanced_gltf`], as `NAME.gltf`, with the four nodes the children of a node
/// with the TRS of `root` when given.
fn instanced_gltf_under(dir: &Path, name: &str, root: Option<serde_json::Value>) -> PathBuf {
    let sphere = generate::icosphere(Vec3::ZERO, 1.0, 1);
    let f32s = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes).collect::<Vec<u8>>();
    let u32s = |v: &[[u32; 3]]| v.iter().flatten().flat_map(|i| i.to_le_bytes()).collect::<Vec<u8>>();
    let normals: Vec<Vec3> = sphere.positions.iter().map(|p| p.normalize()).collect();
    let floor = [
        Vec3::new(-4.0, -1.2, -4.0),
        Vec3::new(4.0, -1.2, -4.0),
        Vec3::new(4.0, -1.2, 4.0),
        Vec3::new(-4.0, -1.2, 4.0),
    ];
    let parts =
        [f32s(&sphere.positions), f32s(&normals), u32s(&sphere.indices), f32s(&floor), u32s(&[[0, 2, 1], [0, 3, 2]])];
    let mut bin = Vec::new();
    let mut views = Vec::new();
    for p in &parts {
        views.push(serde_json::json!({ "buffer": 0, "byteOffset": bin.len(), "byteLength": p.len() }));
        bin.extend_from_slice(p);
    }
    let n = sphere.positions.len();
    let mut nodes = vec![
        serde_json::json!({ "mesh": 0, "translation": [-2.2, 0, 0] }),
        serde_json::json!({ "mesh": 0, "rotation": [0, 0.3826834, 0, 0.9238795], "scale": [0.8, 1.1, 0.9] }),
        serde_json::json!({ "mesh": 0, "translation": [2.2, 0.1, -0.3], "scale": [-1, 1, 1] }),
        serde_json::json!({ "mesh": 1 }),
    ];
    let roots = match root {
        Some(mut r) => {
            r["children"] = serde_json::json!([0, 1, 2, 3]);
            nodes.push(r);
            serde_json::json!([4])
        }
        None => serde_json::json!([0, 1, 2, 3]),
    };
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "scene": 0, "scenes": [{ "nodes": roots }],
        "nodes": nodes,
        "materials": [
            { "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.3, 0.2, 1], "metallicFactor": 0, "roughnessFactor": 0.5 } },
            { "pbrMetallicRoughness": { "baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0, "roughnessFactor": 1 } }
        ],
        "meshes": [
            { "primitives": [{ "attributes": { "POSITION": 0, "NORMAL": 1 }, "indices": 2, "material": 0 }] },
            { "primitives": [{ "attributes": { "POSITION": 3 }, "indices": 4, "material": 1 }] }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1] },
            { "bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5125, "count": 3 * sphere.indices.len(), "type": "SCALAR" },
            { "bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-4, -1.2, -4], "max": [4, -1.2, 4] },
            { "bufferView": 4, "componentType": 5125, "count": 6, "type": "SCALAR" }
        ],
        "bufferViews": views,
        "buffers": [{ "uri": format!("{name}.bin"), "byteLength": bin.len() }]
    });
    std::fs::write(dir.join(format!("{name}.bin")), bin).unwrap();
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

/// Writes `name` into `dir` with `text`.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// 64×48 pixels (the default 4:3, so that a default camera frames a scene loaded bare
/// as one loaded with these settings), 1 sample, the BVH.
const RENDER: &str = "[render]\nwidth = 64\nheight = 48\nspp = 1\naccel = \"bvh\"\n";

fn small(mut s: Scene) -> Scene {
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (64, 48, 1, 2);
    s.settings.accel = Some(snell::accel::Backend::Bvh);
    s
}

fn render(s: &Scene) -> snell::film::Film {
    integrator::render(s, &RenderOptions::default()).unwrap_or_else(|e| panic!("{e}")).film
}

#[test]
fn an_included_instanced_model_renders_as_the_model_bare() {
    let tmp = tempfile::tempdir().unwrap();
    let bare = small(load(&instanced_gltf(tmp.path())).unwrap());
    let toml = write(tmp.path(), "s.toml", &format!("{RENDER}[[include]]\nfile = \"m.gltf\"\n"));
    let included = small(load(&toml).unwrap());
    // The sphere is stored once and drawn by three instances; the floor is drawn once.
    assert_eq!((bare.instances.len(), bare.triangle_counts()), (3, (82, 242)));
    assert_eq!((included.instances.len(), included.triangle_counts()), (3, (82, 242)));
    // Same geometry, same defaults (camera and lights from the same bounds): the same
    // image, bit for bit.
    let (a, b) = (render(&bare), render(&included));
    assert_eq!(a.pixels(), b.pixels());
    assert!(a.pixels().iter().any(|p| p.max_element() > 0.0), "something is lit");
}

#[test]
fn an_include_transform_composes_with_each_instance() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    instanced_gltf(d);
    // The same model under a root node that places it as the include does: translate,
    // then turn 30° about +Y, scale 1.5.
    let (t, angle, scale) = (Vec3::new(0.5, 1.0, -2.0), 30f32.to_radians(), 1.5);
    let q = Quat::from_axis_angle(Vec3::Y, angle);
    let root =
        serde_json::json!({ "translation": t.to_array(), "rotation": q.to_array(), "scale": [scale, scale, scale] });
    let placed_bare = load(&instanced_gltf_under(d, "placed", Some(root))).unwrap();
    let bare = load(&d.join("m.gltf")).unwrap();
    let text = format!(
        "{RENDER}[[include]]\nfile = \"m.gltf\"\n\
         transform = {{ translate = [0.5, 1, -2], rotate = {{ axis = [0, 1, 0], angle = 30 }}, scale = 1.5 }}\n"
    );
    let included = load(&write(d, "s.toml", &text)).unwrap();
    let m = Affine3A::from_scale_rotation_translation(Vec3::splat(scale), q, t);
    assert_eq!((included.instances.len(), included.triangle_counts()), (3, (82, 242)));
    for ((got, glb), was) in included.instances.iter().zip(&placed_bare.instances).zip(&bare.instances) {
        assert!(got.to_world().abs_diff_eq(m * was.to_world(), 1e-6), "{:?}", got.to_world());
        assert!(got.to_world().abs_diff_eq(glb.to_world(), 1e-6), "{:?}", got.to_world());
    }
    // The prototype keeps its object space; the floor, drawn once, is moved.
    let positions = |s: &Scene, k: usize| match &s.shapes[k] {
        Shape::Triangles(t) => t.positions.clone(),
        Shape::Spheres(_) => unreachable!(),
    };
    let sphere = bare.instances[0].shape() as usize;
    assert_eq!(positions(&included, sphere), positions(&bare, sphere));
    for (p, q) in positions(&included, 1 - sphere).iter().zip(positions(&bare, 1 - sphere)) {
        assert!(p.abs_diff_eq(m.transform_point3(q), 1e-5), "{p} vs {q}");
    }
    // Rendered from the same camera under the same light, the include and the placed
    // model agree to rounding (the transforms are composed in a different order):
    // relative RMSE ≤ 1e-5 and no pixel off by more than 1/255 in sRGB (measured: the
    // same image).
    let lit = |s: Scene| {
        let mut s = small(s);
        s.camera = Some(Camera::look_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.5, 0.5, -2.0), Vec3::Y, 50.0));
        s.lights = vec![Light::Point {
            position: Vec3::new(3.0, 8.0, 4.0),
            intensity: Vec3::splat(80.0),
            range: None,
            illuminant: Illuminant::D65,
        }];
        render(&s)
    };
    let (a, b) = (lit(placed_bare), lit(included));
    assert!(a.pixels().iter().filter(|p| p.max_element() > 0.01).count() > 1000, "the model is in view");
    let (rmse, off) = crate::util::compare(&a, &b);
    assert!(rmse <= 1e-5 && off == 0.0, "relative RMSE {rmse:e}, {off:e} of pixels off");
}

#[test]
fn include_material_overrides_apply_to_instances() {
    let tmp = tempfile::tempdir().unwrap();
    instanced_gltf(tmp.path());
    let text = "[material.red]\ntype = \"phong\"\ndiffuse = [0.8, 0.1, 0.1]\n\
                [[include]]\nfile = \"m.gltf\"\nmaterial = \"red\"\nlights = false\n";
    let s = load(&write(tmp.path(), "s.toml", text)).unwrap();
    assert_eq!(s.instances.len(), 3);
    assert_eq!(s.materials.len(), 1, "the model's materials are not taken");
    assert!(s.surfaces.iter().all(|x| x.material == 0));
}

#[test]
fn render_settings_take_sizes() {
    let tmp = tempfile::tempdir().unwrap();
    instanced_gltf(tmp.path());
    let load = |render: &str| {
        let text = format!("[render]\n{render}\n[[include]]\nfile = \"m.gltf\"\n");
        load(&write(tmp.path(), "s.toml", &text)).map(|s| (s.settings.memory_limit, s.settings.texture_budget))
    };
    assert_eq!(load("memory_limit = 4096\ntexture_budget = \"512 MiB\"").unwrap(), (Some(4 * GIB), Some(512 << 20)));
    assert_eq!(load("memory_limit = \"6GiB\"").unwrap(), (Some(6 * GIB), None));
    let e = load("memory_limit = \"3 XB\"").unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}:2:16: memory_limit: '3 XB' is not a size: give a number of MiB, or a number with a unit (B, KiB, \
             MiB, GiB, TiB, KB, MB, GB, TB)",
            tmp.path().join("s.toml").display()
        )
    );
    let e = load("texture_budget = 0").unwrap_err().to_string();
    assert!(e.ends_with("s.toml:2:18: texture_budget: '0': a size must be at least one byte"), "{e}");
}

/// The model's geometry, exactly: sphere 42·12 (positions) + 80·12 (indices) + 42·12
/// (normals), floor 4·12 + 2·12, 3 instances of 192 B; BVH at medium quality: 82
/// primitives at 220 B and 3 instances at 512 B. 2616 + 19 576 = 22 192 B = 21.7 KiB.
const MODEL_NEEDS: &str = "needs about 21.7 KiB (82 triangles in 3 instances, 242 drawn: 21.7 KiB of geometry \
                           and acceleration structure)";

#[test]
fn includes_are_held_to_the_memory_limit_while_loading() {
    assert_eq!(size_of::<Instance>(), 192);
    let tmp = tempfile::tempdir().unwrap();
    instanced_gltf(tmp.path());
    let toml =
        write(tmp.path(), "s.toml", &format!("{RENDER}memory_limit = \"16 KiB\"\n[[include]]\nfile = \"m.gltf\"\n"));
    let e = load(&toml).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}:8:8: with this model the scene {MODEL_NEEDS}, over the memory limit of 16.0 KiB; raise it with \
             --memory-limit or [render] memory_limit",
            toml.display()
        )
    );
    // The limit the caller gives wins over the file's.
    let options = scene::LoadOptions { memory_limit: Some(1 << 20), ..Default::default() };
    assert_eq!(scene::load(&toml, &options).unwrap().scene.instances.len(), 3);
}

#[test]
fn a_render_over_the_memory_limit_is_refused_before_the_build() {
    let tmp = tempfile::tempdir().unwrap();
    let gltf = instanced_gltf(tmp.path());
    let mut s = small(load(&gltf).unwrap());
    // With the image: 22 192 + 64·48·24 = 95 920 B (93.7 KiB).
    s.settings.memory_limit = Some(93_000);
    let e = integrator::render(&s, &RenderOptions::default()).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: the scene needs about 93.7 KiB (82 triangles in 3 instances, 242 drawn: 21.7 KiB of geometry and \
             acceleration structure, 72.0 KiB of image), over the memory limit of 90.8 KiB; raise it with \
             --memory-limit or [render] memory_limit",
            gltf.display()
        )
    );
    s.settings.memory_limit = Some(95_920);
    assert_eq!(integrator::memory::check(&s).unwrap().total(), 95_920);
    // Flattening is held to the limit too: 3 copies of the sphere (3·1968 B) and 242
    // primitives at 220 B, with the originals, are 2616 + 5904 + 53 240 = 61 760 B.
    s.settings.memory_limit = Some(61_759);
    let e = s.clone().flatten().unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: flattening its 3 instances: the scene then needs about 60.3 KiB (242 triangles: 60.3 KiB of \
             geometry and acceleration structure), over the memory limit of 60.3 KiB; raise it with \
             --memory-limit or [render] memory_limit",
            gltf.display()
        )
    );
    s.settings.memory_limit = Some(61_760);
    s.flatten().unwrap();
    assert_eq!(s.instances.len(), 0);
}

#[cfg(feature = "cli")]
/// One error line from the binary, or the output written.
fn snell(args: &[&str], cwd: &Path) -> (Option<i32>, String) {
    let o = run_limited(args, cwd);
    let lines: Vec<&str> = o.stderr.lines().filter(|l| !l.contains("warning:")).collect();
    (o.code, lines.join("\n"))
}

#[cfg(feature = "cli")]
#[test]
fn flags_and_settings_set_the_memory_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    instanced_gltf(d);
    let toml = write(d, "s.toml", &format!("{RENDER}memory_limit = \"16 KiB\"\n[[include]]\nfile = \"m.gltf\"\n"));
    let toml = toml.to_str().unwrap();
    let (code, err) = snell(&["render", toml, "-o", "a.png"], d);
    assert_eq!(code, Some(2));
    // One line, naming the scene file once, at the include.
    assert_eq!(
        err,
        format!(
            "snell: {toml}:8:8: with this model the scene {MODEL_NEEDS}, over the memory limit of 16.0 KiB; \
             raise it with --memory-limit or [render] memory_limit"
        )
    );
    assert!(!d.join("a.png").exists());
    // The flag raises the file's limit, at load and for the render.
    let (code, err) = snell(&["render", toml, "-o", "a.png", "--memory-limit", "1MiB"], d);
    assert_eq!((code, err.as_str()), (Some(0), ""));
    assert!(d.join("a.png").is_file());
    // Or lowers it: the image (64·48·24 B) no longer fits.
    let args = ["render", "m.gltf", "-o", "b.png", "--width", "64", "--height", "48", "--accel", "bvh"];
    let (code, err) = snell(&[&args[..], &["--memory-limit", "90000B"]].concat(), d);
    let want = "snell: m.gltf: the scene needs about 93.7 KiB (82 triangles in 3 instances, 242 drawn: 21.7 KiB of \
                geometry and acceleration structure, 72.0 KiB of image), over the memory limit of 87.9 KiB; raise \
                it with --memory-limit or [render] memory_limit";
    assert_eq!((code, err.as_str()), (Some(2), want));
    assert!(!d.join("b.png").exists());
}

#[cfg(feature = "cli")]
#[test]
fn flags_and_settings_set_the_texture_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    image::RgbImage::new(64, 64).save(d.join("t.png")).unwrap();
    let scene = |budget: &str| {
        let text = format!(
            "{RENDER}{budget}\n[camera]\neye = [0, 3, 3]\ntarget = [0, 0, 0]\n\
             [material.m]\ntype = \"phong\"\ntexture = {{ file = \"t.png\" }}\n\
             [[object]]\ntype = \"plane\"\nsize = 2\nmaterial = \"m\"\n\
             [[light]]\ntype = \"point\"\nposition = [0, 3, 0]\nintensity = 10\n"
        );
        write(d, "t.toml", &text).to_str().unwrap().to_owned()
    };
    // 64² texels with the pyramid: 5461·16 = 87 376 B (85.3 KiB).
    let over = format!(
        "snell: {}: {}: texture 64×64 needs 85.3 KiB as linear float with its mip maps, over the per-texture budget of \
         50.0 KiB (raise it with --texture-budget or [render] texture_budget)",
        d.join("t.toml").display(),
        d.join("t.png").display()
    );
    assert_eq!(snell(&["render", &scene(""), "-o", "a.png", "--texture-budget", "50KiB"], d), (Some(2), over.clone()));
    let file = scene("texture_budget = \"50 KiB\"");
    assert_eq!(snell(&["render", &file, "-o", "a.png"], d), (Some(2), over));
    assert!(!d.join("a.png").exists());
    assert_eq!(snell(&["render", &file, "-o", "a.png", "--texture-budget", "0.1"], d), (Some(0), String::new()));
    assert!(d.join("a.png").is_file());
}
