//! The conductor material end to end: gold's colour in RGB and spectral renders on
//! every backend, its scene-file parameters and their errors, and glTF's polished
//! metals as conductors of the base colour's reflectance.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use serde_json::json;
use snell::accel::{self, AccelOptions, Backend};
use snell::color::Rgb;
use snell::geom::{Shape, TriangleMesh};
use snell::integrator::{self, Render, RenderOptions};
use snell::scene::settings::SpectralMode;
use snell::scene::{Camera, Projection, Scene, Surface};
use snell::shading::cie::{D65_SCALE, cmf, d65, integrate, xyz_to_linear_srgb};
use snell::shading::material::conductor::{fresnel_conductor, nk_at};
use snell::shading::material::{Conductor, Material, Model, Phong};

use crate::util::{load, toml_error};

fn add(scene: &mut Scene, shape: TriangleMesh, material: Material) {
    scene.surfaces.push(Surface { material: scene.materials.len() as u32, ..Surface::default() });
    scene.materials.push(material);
    scene.shapes.push(Shape::Triangles(Arc::new(shape)));
}

/// A square of half-size `h` centred at `c`, spanned by the unit vectors `u` and `v`.
fn square(c: Vec3, u: Vec3, v: Vec3, h: f32) -> TriangleMesh {
    let p = [c - h * u - h * v, c + h * u - h * v, c + h * u + h * v, c - h * u + h * v];
    TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]])
}

/// A gold square facing (0, 1, 1)/√2 at the origin, seen along −Z by an orthographic
/// camera: every camera ray meets it at 45° and reflects straight up, into a white
/// emitter of radiance 1 at y = 5. No lights: the pixels are F(45°)·1.
fn gold_under_white_sky(spectral: SpectralMode) -> Scene {
    let mut c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0);
    c.projection = Projection::Orthographic { half_width: 0.1, half_height: None };
    let mut s = Scene { camera: Some(c), ..Scene::default() };
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (4, 4, 16, 2);
    s.settings.spectral = spectral;
    let n = Vec3::new(0.0, 1.0, 1.0).normalize();
    let gold = Material { model: Model::Conductor(Conductor::preset("gold").unwrap()), ..Material::default() };
    add(&mut s, square(Vec3::ZERO, Vec3::X, n.cross(Vec3::X), 1.0), gold);
    let sky = Material {
        model: Model::Phong(Phong { diffuse: Rgb::ZERO, ..Phong::default() }),
        emission: Rgb::ONE,
        ..Material::default()
    };
    add(&mut s, square(Vec3::new(0.0, 5.0, 0.0), Vec3::X, Vec3::Z, 20.0), sky);
    s
}

fn render_on(scene: &Scene, backend: Backend) -> Render {
    let options = AccelOptions { backend, ..integrator::accel_options(&scene.settings) };
    let accel = accel::build(&scene.shapes, &options).unwrap_or_else(|e| panic!("{backend}: {e}"));
    integrator::render_with(scene, accel.as_ref(), &RenderOptions::default()).unwrap()
}

fn mean(r: &Render) -> Rgb {
    r.film.pixels().iter().copied().sum::<Rgb>() / r.film.pixels().len() as f32
}

/// The white-balanced linear sRGB of gold's spectral F(45°) under the white light's
/// spectrum k·D65: what spectral transport estimates, integrated at 0.5 nm.
fn gold_spectral_colour(cos: f32) -> Rgb {
    let table = Conductor::preset("gold").unwrap().spectrum.unwrap();
    xyz_to_linear_srgb(integrate(|l| {
        let (eta, k) = nk_at(table, l);
        cmf(l) * d65(l) * *D65_SCALE * fresnel_conductor(cos, eta, k)
    }))
}

#[test]
fn conductor_gold_is_gold_in_rgb_and_spectral_on_every_backend() {
    let cos = std::f32::consts::FRAC_1_SQRT_2;
    let gold = Conductor::preset("gold").unwrap();
    let f_rgb = gold.reflectance_rgb(cos, 1.0);
    let f_spectral = gold_spectral_colour(cos);
    for (mode, want, tolerance) in [
        // RGB: F per channel (the ray meets the square at 45° within rounding; 4·10⁻⁷
        // measured).
        (SpectralMode::Rgb, f_rgb, 1e-5),
        // Spectral: 16 wavelengths × 16 samples per pixel, stratified, averaged over 16
        // pixels: the estimate of the integral is within 0.1% (2·10⁻⁵ measured).
        (SpectralMode::Wavelengths(16), f_spectral, 1e-3),
    ] {
        let renders: Vec<(Backend, Rgb)> =
            Backend::available().iter().map(|&b| (b, mean(&render_on(&gold_under_white_sky(mode), b)))).collect();
        for &(backend, got) in &renders {
            let what = format!("{mode:?} on {backend}");
            println!("{what}: {got}, want {want}");
            assert!(got.x > got.y && got.y > got.z, "{what}: gold is R > G > B: {got}");
            let err = ((got - want).abs() / want).max_element();
            assert!(err <= tolerance, "{what}: {got}, want {want} (relative error {err:e})");
            let ratios = |c: Rgb| Vec3::new(c.x / c.y, c.y / c.z, 1.0);
            let err = ((ratios(got) - ratios(want)).abs() / ratios(want)).max_element();
            assert!(err <= 2.0 * tolerance, "{what}: ratios R/G, G/B {} against {}", ratios(got), ratios(want));
        }
        let (a, b) = (renders[0].1, renders[renders.len() - 1].1);
        assert!(((a - b).abs() / a).max_element() <= 1e-6, "{mode:?}: the backends agree: {a} and {b}");
    }
    // The two transports see the same metal: their colours agree to what sampling the
    // spectrum at three wavelengths misses (at 45°: RGB (0.969, 0.774, 0.415), spectral
    // (1.032, 0.729, 0.373); blue differs most, by 11%).
    assert!(((f_rgb - f_spectral).abs() / f_spectral).max_element() < 0.15, "{f_rgb} against {f_spectral}");
}

#[test]
fn conductor_scene_file_errors_name_the_place() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let m = "[material.m]\ntype = \"conductor\"\n";
    let cases = [
        (
            "preset = \"brass\"\n",
            "s.toml:3:10: material `m`: preset: unknown preset `brass`, expected one of gold, silver, copper, aluminium",
        ),
        ("eta = [0.2, 0, 1]\nk = 3\n", "s.toml:3:7: material `m`: eta must be positive and finite"),
        ("eta = nan\nk = 3\n", "s.toml:3:7: material `m`: eta must be positive and finite"),
        ("eta = 0.2\nk = [3, -1, 2]\n", "s.toml:4:5: material `m`: k must be finite and not negative"),
        ("eta = 0.2\nk = inf\n", "s.toml:4:5: material `m`: k must be finite and not negative"),
        (
            "preset = \"gold\"\neta = 0.2\nk = 3\n",
            "s.toml:4:7: material `m`: preset: give either `preset` or `eta` and `k`",
        ),
        ("eta = 0.2\n", "s.toml:3:7: material `m`: type: give both `eta` and `k`"),
        ("", "s.toml:1:1: material `m`: type: give a `preset` or `eta` and `k`"),
        ("preset = \"gold\"\ntint = -1\n", "s.toml:1:1: material `m`: tint must be finite and not negative"),
        (
            "preset = \"gold\"\ntexture = { file = \"a.png\" }\n",
            "s.toml:4:11: material `m`: texture: only phong materials take a colour texture",
        ),
    ];
    for (text, want) in cases {
        assert_eq!(toml_error(d, &format!("{m}{text}")), want, "{text}");
    }
    let e = toml_error(d, "[material.m]\ntype = \"metal\"\n");
    assert!(e.contains("`conductor`"), "the known types include conductor: {e}");
}

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

#[test]
fn conductor_scene_file_reads_presets_and_constants() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("s.toml");
    let text = "[material.a]\ntype = \"conductor\"\npreset = \"aluminum\"\ntint = [1, 0.5, 1]\n\
                [material.b]\ntype = \"conductor\"\neta = [0.2, 0.4, 1.4]\nk = 3\n\
                [[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"a\"\n\
                [[object]]\ntype = \"sphere\"\ncenter = [3, 0, 0]\nradius = 1\nmaterial = \"b\"\n";
    std::fs::write(&p, text).unwrap();
    let s = load(&p).unwrap_or_else(|e| panic!("{e}"));
    let find = |name: &str| &s.materials.iter().find(|m| m.name == name).expect(name).model;
    let want = Conductor { tint: Rgb::new(1.0, 0.5, 1.0), ..Conductor::preset("aluminium").unwrap() };
    assert_eq!(find("a"), &Model::Conductor(want));
    assert_eq!(find("b"), &Model::Conductor(Conductor::rgb(Rgb::new(0.2, 0.4, 1.4), Rgb::splat(3.0))));
    let s = load(&scenes_dir().join("conductors.toml")).unwrap_or_else(|e| panic!("{e}"));
    let mut metals: Vec<&str> = Vec::new();
    for m in &s.materials {
        if let Model::Conductor(c) = &m.model {
            assert_eq!(Some(c), Conductor::preset(&m.name).as_ref(), "{}", m.name);
            metals.push(&m.name);
        }
    }
    metals.sort_unstable();
    assert_eq!(metals, ["aluminium", "copper", "gold", "silver"]);
}

/// A one-triangle glTF whose material is `pbr`, with its buffer beside it.
fn gltf_with_material(dir: &Path, pbr: serde_json::Value) -> PathBuf {
    let positions: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let bin: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.join("tri.bin"), &bin).unwrap();
    let doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "material": 0 }] }],
        "materials": [{ "name": "metal", "pbrMetallicRoughness": pbr }],
        "buffers": [{ "uri": "tri.bin", "byteLength": bin.len() }],
        "bufferViews": [{ "buffer": 0, "byteOffset": 0, "byteLength": bin.len() }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                        "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] }]
    });
    let p = dir.join("metal.gltf");
    std::fs::write(&p, serde_json::to_vec(&doc).unwrap()).unwrap();
    p
}

#[test]
fn conductor_gltf_polished_metal_reflects_its_base_colour_at_normal_incidence() {
    let tmp = tempfile::tempdir().unwrap();
    let base = [0.955f32, 0.638, 0.538];
    let pbr =
        json!({ "baseColorFactor": [base[0], base[1], base[2], 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.0 });
    let s = load(&gltf_with_material(tmp.path(), pbr)).unwrap_or_else(|e| panic!("{e}"));
    let Model::Conductor(c) = &s.materials.iter().find(|m| m.name == "metal").unwrap().model else {
        panic!("a polished metal is a conductor")
    };
    let f0 = c.reflectance_rgb(1.0, 1.0);
    for (got, want) in f0.to_array().into_iter().zip(base) {
        let ulps = (got.to_bits() as i64 - want.to_bits() as i64).unsigned_abs();
        assert!(ulps <= 4, "R(0°) = {got}, base colour {want}: {ulps} ulps");
    }
    assert_eq!(c.reflectance_rgb(0.0, 1.0), Rgb::ONE, "white at grazing incidence");
    assert!(c.spectrum.is_none() && c.tint == Rgb::ONE);
    // A rough metal stays a Phong highlight.
    let pbr = json!({ "baseColorFactor": [0.9, 0.6, 0.3, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.5 });
    let s = load(&gltf_with_material(tmp.path(), pbr)).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(s.materials.iter().find(|m| m.name == "metal").unwrap().model, Model::Phong(_)));
}
