//! Instancing: a glTF mesh under several nodes is stored once and placed by transforms.
//!
//! The test file (written to a temporary folder) places one glass icosphere with vertex
//! normals under four nodes, among them a TRS child of a scaled, rotated parent, a
//! matrix node with shear, and a mirrored (negative-scale) node, above a floor used by
//! one node (which stays flattened). The instanced scene must load as instances, hold
//! the sphere once, agree between the backends, and render as the same scene copied
//! into world space ([`Scene::flatten`]) does.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};
use snell::accel::{self, Accel, AccelOptions, Backend, Hit};
use snell::geom::Instance;
use snell::geom::shape::generate;
use snell::geom::{Ray, SplitMix64};
use snell::integrator::{self, RenderOptions};
use snell::scene::{self, Camera, Scene};
use snell::shading::light::{Illuminant, Light};

use crate::util::{self, load, load_warned};

/// Bytes of a little-endian f32/u32 buffer.
fn bytes<T: Copy, const N: usize>(items: &[[T; N]], to: impl Fn(T) -> [u8; 4]) -> Vec<u8> {
    items.iter().flat_map(|a| a.iter().flat_map(|&x| to(x))).collect()
}

/// Writes `scene.gltf` + `scene.bin` into `dir`: mesh 0 an icosphere (radius 1, with
/// normals), mesh 1 a 20×20 floor at y = −1.5; `nodes` is the JSON of the node list,
/// `roots` the scene's root nodes.
pub(crate) fn write_gltf(dir: &Path, nodes: &str, roots: &str) -> PathBuf {
    let sphere = generate::icosphere(Vec3::ZERO, 1.0, 3);
    let normals: Vec<[f32; 3]> = sphere.positions.iter().map(|p| p.normalize().to_array()).collect();
    let positions: Vec<[f32; 3]> = sphere.positions.iter().map(|p| p.to_array()).collect();
    let floor: Vec<[f32; 3]> = vec![[-10.0, -1.5, -10.0], [10.0, -1.5, -10.0], [10.0, -1.5, 10.0], [-10.0, -1.5, 10.0]];
    let floor_idx: Vec<[u32; 3]> = vec![[0, 2, 1], [0, 3, 2]];
    let parts = [
        bytes(&positions, f32::to_le_bytes),
        bytes(&normals, f32::to_le_bytes),
        bytes(&sphere.indices, u32::to_le_bytes),
        bytes(&floor, f32::to_le_bytes),
        bytes(&floor_idx, u32::to_le_bytes),
    ];
    let mut bin = Vec::new();
    let mut views = Vec::new();
    for p in &parts {
        views.push(format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#, bin.len(), p.len()));
        bin.extend_from_slice(p);
    }
    let n = positions.len();
    let (lo, hi) =
        sphere.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":{roots}}}],"nodes":{nodes},
        "extensionsUsed":["KHR_materials_transmission"],
        "materials":[
          {{"pbrMetallicRoughness":{{"baseColorFactor":[1,1,1,1],"metallicFactor":0,"roughnessFactor":0}},
            "extensions":{{"KHR_materials_transmission":{{"transmissionFactor":1}}}}}},
          {{"pbrMetallicRoughness":{{"baseColorFactor":[0.6,0.5,0.4,1],"metallicFactor":0,"roughnessFactor":1}}}}],
        "meshes":[
          {{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}},"indices":2,"material":0}}]}},
          {{"primitives":[{{"attributes":{{"POSITION":3}},"indices":4,"material":1}}]}}],
        "accessors":[
          {{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}},
          {{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},
          {{"bufferView":2,"componentType":5125,"count":{},"type":"SCALAR"}},
          {{"bufferView":3,"componentType":5126,"count":4,"type":"VEC3","min":[-10,-1.5,-10],"max":[10,-1.5,10]}},
          {{"bufferView":4,"componentType":5125,"count":6,"type":"SCALAR"}}],
        "bufferViews":[{}],
        "buffers":[{{"uri":"scene.bin","byteLength":{}}}]}}"#,
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        3 * sphere.indices.len(),
        views.join(","),
        bin.len()
    );
    std::fs::write(dir.join("scene.bin"), bin).unwrap();
    let path = dir.join("scene.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

/// The sphere under four nodes (node 2 the child of node 1), the floor under node 5.
const NODES: &str = r#"[
  {"mesh":0,"translation":[-3.2,0,0]},
  {"translation":[0.2,0.3,-0.5],"rotation":[0,0.3826834,0,0.9238795],"scale":[1.2,0.8,1],"children":[2]},
  {"mesh":0,"translation":[0,0.4,0],"rotation":[0.2588190,0,0,0.9659258],"scale":[0.9,1,1.3]},
  {"mesh":0,"matrix":[0.8,0,0,0, 0.3,0.7,0,0, 0,0,0.9,0, 3.1,-0.2,0.4,1]},
  {"mesh":0,"translation":[0.1,0.2,-3.4],"scale":[-1.1,0.9,1]},
  {"mesh":1}
]"#;
const ROOTS: &str = "[0,1,3,4,5]";

/// The test scene, instanced as loaded, lit and framed.
fn scene(dir: &Path) -> Scene {
    let mut s = load(&write_gltf(dir, NODES, ROOTS)).unwrap_or_else(|e| panic!("{e}"));
    s.camera = Some(Camera::look_at(Vec3::new(0.5, 3.0, 9.0), Vec3::new(0.0, -0.2, -0.8), Vec3::Y, 60.0));
    s.lights = vec![Light::Point {
        position: Vec3::new(4.0, 8.0, 6.0),
        intensity: Vec3::splat(120.0),
        range: None,
        illuminant: Illuminant::D65,
    }];
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (96, 72, 1, 2);
    s
}

fn flattened(s: &Scene) -> Scene {
    let mut f = s.clone();
    f.flatten().unwrap();
    f
}

fn build(s: &Scene, backend: Backend) -> Box<dyn Accel> {
    let options = AccelOptions { backend, ..integrator::accel_options(&s.settings) };
    accel::build_instanced(&s.shapes, &s.instances, &options).unwrap_or_else(|e| panic!("{backend}: {e}"))
}

#[test]
fn a_mesh_under_several_nodes_loads_as_instances() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    // Shape 0 the sphere prototype (1280 triangles, object space), shape 1 the floor.
    assert_eq!((s.shapes.len(), s.instances.len()), (2, 4));
    assert!(s.instances.iter().all(|i| i.shape() == 0));
    assert_eq!(s.prototypes(), vec![true, false]);
    assert_eq!(s.triangle_counts(), (1282, 4 * 1280 + 2));
    assert!(s.shapes[0].bounds().center().abs().max_element() < 1e-6, "prototype in its own space");
    // The hierarchy: node 2's world transform is node 1's times its own.
    let (t1, r1, s1) = (
        Vec3::new(0.2, 0.3, -0.5),
        glam::Quat::from_xyzw(0.0, 0.382_683_4, 0.0, 0.923_879_5),
        Vec3::new(1.2, 0.8, 1.0),
    );
    let (t2, r2, s2) =
        (Vec3::new(0.0, 0.4, 0.0), glam::Quat::from_xyzw(0.258_819, 0.0, 0.0, 0.965_925_8), Vec3::new(0.9, 1.0, 1.3));
    let want =
        Affine3A::from_scale_rotation_translation(s1, r1, t1) * Affine3A::from_scale_rotation_translation(s2, r2, t2);
    assert!(s.instances[1].to_world().abs_diff_eq(want, 1e-6), "{:?}", s.instances[1].to_world());
    assert!(s.instances[2].to_world().translation.abs_diff_eq(glam::Vec3A::new(3.1, -0.2, 0.4), 1e-6));
    assert_eq!(s.instances.iter().map(Instance::mirrors).collect::<Vec<_>>(), [false, false, false, true]);
    // Geometry ids: shapes, then instances; instances share the prototype's surface.
    assert_eq!(s.geometry_count(), 6);
    assert_eq!(s.placement(4).map(|(shape, i)| (shape, i.is_some())), Some((0, true)));
    assert_eq!(s.placement(1).map(|(shape, i)| (shape, i.is_some())), Some((1, false)));
    assert!(std::ptr::eq(s.surface(5).unwrap(), &s.surfaces[0]));
    assert!(s.placement(6).is_none());
    // The same bounds as the copies.
    let f = flattened(&s);
    assert_eq!((f.shapes.len(), f.instances.len(), f.triangle_counts()), (5, 0, (5122, 5122)));
    let (a, b) = (s.bounds(), f.bounds());
    assert!(a.min.abs_diff_eq(b.min, 1e-3) && a.max.abs_diff_eq(b.max, 1e-3), "{a:?} vs {b:?}");
}

#[test]
fn instanced_structures_hold_the_mesh_once() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let f = flattened(&s);
    for &backend in Backend::available() {
        let (i, c) = (build(&s, backend).info(), build(&f, backend).info());
        eprintln!(
            "{backend}: instanced {} prims {} bytes; flattened {} prims {} bytes",
            i.primitives, i.memory_bytes, c.primitives, c.memory_bytes
        );
        assert_eq!((i.primitives, c.primitives), (1282, 5122), "{backend}");
        assert!(i.memory_bytes < c.memory_bytes, "{backend}: {} vs {} bytes", i.memory_bytes, c.memory_bytes);
    }
}

/// Seeded rays from around the scene toward its objects.
fn rays(n: usize) -> Vec<Ray> {
    let mut rng = SplitMix64(11);
    (0..n)
        .map(|_| {
            let o = Vec3::new(0.0, 1.0, 0.0) + 9.0 * rng.unit_vector();
            let target = Vec3::new(8.0 * rng.next_f32() - 4.0, 3.0 * rng.next_f32() - 1.5, 6.0 * rng.next_f32() - 4.5);
            Ray::new(o, target - o)
        })
        .collect()
}

fn close(a: &Hit, b: &Hit, ray: &Ray) -> bool {
    let tol = 1e-4 * a.t.max(b.t) + 64.0 * f32::EPSILON * (ray.o.abs().max_element() + 10.0) / ray.d.length();
    (a.t - b.t).abs() <= tol && a.ng.dot(b.ng) > 0.999
}

#[test]
fn backends_agree_on_instanced_hits_and_match_the_flattened_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let f = flattened(&s);
    let rays = rays(20_000);
    let answers = |s: &Scene, b: Backend| -> Vec<Option<Hit>> {
        let a = build(s, b);
        util::on_render_threads(|| rays.iter().map(|r| a.intersect(r)).collect())
    };
    let reference = answers(&f, Backend::Bvh);
    let hits = reference.iter().flatten().count();
    assert!(hits > 10_000, "{hits} hits: rays should mostly hit");
    let mut first: Option<Vec<Option<Hit>>> = None;
    for &backend in Backend::available() {
        let got = answers(&s, backend);
        let (mut hit_miss, mut off) = (0, 0);
        for ((g, r), ray) in got.iter().zip(&reference).zip(&rays) {
            match (g, r) {
                (Some(g), Some(r)) if !close(g, r, ray) => off += 1,
                (Some(_), None) | (None, Some(_)) => hit_miss += 1,
                _ => {}
            }
        }
        eprintln!("{backend} instanced vs flattened: {hit_miss} hit/miss, {off} t or normal off of {hits}");
        assert!(hit_miss <= 2 && off <= 2, "{backend}: {hit_miss} hit/miss and {off} t/normal disagreements");
        if let Some(prev) = &first {
            // Same instance and triangle (ties on shared edges allowed at equal t).
            let mut differ = 0;
            for ((a, b), ray) in prev.iter().zip(&got).zip(&rays) {
                match (a, b) {
                    (Some(a), Some(b)) if (a.geom_id, a.prim_id) != (b.geom_id, b.prim_id) && !close(a, b, ray) => {
                        differ += 1
                    }
                    (Some(a), Some(b)) if !close(a, b, ray) => differ += 1,
                    (Some(_), None) | (None, Some(_)) => differ += 1,
                    _ => {}
                }
            }
            assert!(differ <= 2, "Embree and the BVH differ on {differ} instanced rays");
            let on_instances = got.iter().flatten().filter(|h| h.geom_id >= 2).count();
            assert!(on_instances > 3_000, "{on_instances} hits on instances");
        }
        first = Some(got);
    }
}

#[test]
fn shadow_rays_are_blocked_by_instances() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    // Node 3's sphere (matrix node) lies around (3.1, −0.2, 0.4) (sheared, radius ~0.8):
    // a segment through its center is blocked, one passing 2 units above is not, and
    // one stopping short of it is not either. The mirrored node 4 sits around
    // (0.1, 0.2, −3.4) with x half-width 1.1: blocked at x = 1.0, clear at x = 1.4.
    let seg = |a: Vec3, b: Vec3| Ray::with_range(a, b - a, 0.0, 1.0);
    let cases = [
        (seg(Vec3::new(3.1, -0.2, 5.0), Vec3::new(3.1, -0.2, -5.0)), true),
        (seg(Vec3::new(3.1, 1.8, 5.0), Vec3::new(3.1, 1.8, -5.0)), false),
        (seg(Vec3::new(3.1, -0.2, 5.0), Vec3::new(3.1, -0.2, 2.0)), false),
        (seg(Vec3::new(1.0, 0.2, 5.0), Vec3::new(1.0, 0.2, -8.0)), true),
        (seg(Vec3::new(1.4, 0.2, -1.5), Vec3::new(1.4, 0.2, -8.0)), false),
    ];
    for &backend in Backend::available() {
        let a = build(&s, backend);
        for (i, (ray, blocked)) in cases.iter().enumerate() {
            assert_eq!(util::on_render_threads(|| a.occluded(ray)), *blocked, "{backend}: case {i}");
        }
    }
}

/// The sphere under similarity transforms only (rotations, uniform and mirroring scales).
const RIGID_NODES: &str = r#"[
  {"mesh":0,"translation":[-3.2,0,0]},
  {"translation":[0.2,0.3,-0.5],"rotation":[0,0.3826834,0,0.9238795],"scale":[1.2,1.2,1.2],"children":[2]},
  {"mesh":0,"translation":[0,0.4,0],"rotation":[0.2588190,0,0,0.9659258],"scale":[0.9,0.9,0.9]},
  {"mesh":0,"matrix":[0.8,0,0,0, 0,0.8,0,0, 0,0,0.8,0, 3.1,-0.2,0.4,1]},
  {"mesh":0,"translation":[0.1,0.2,-3.4],"scale":[-1,1,1]},
  {"mesh":1}
]"#;

#[test]
fn instanced_renders_equal_flattened_renders_on_both_backends() {
    // Under similarity transforms the instanced render equals the flattened one to
    // rounding: relative RMSE ≤ 1e-5 (measured 5.3e-7 on both backends) and no pixel off by more
    // than 1/255 in sRGB. Object-space triangle tests round differently from
    // world-space ones (t and the barycentrics agree to ~1e-6), which the glass paths
    // carry over several bounces.
    //
    // Under non-uniform scales and shear the shading normals differ by more than
    // rounding, by design: an instance interpolates its object-space vertex normals
    // and transforms the result, the copy transforms (and renormalizes) each vertex
    // normal before interpolating, and the two agree only when the transform keeps
    // angles. There the bound is relative RMSE ≤ 5e-4 (measured 1.35e-4), still with
    // no pixel off by more than 1/255.
    for (nodes, max_rmse) in [(RIGID_NODES, 1e-5), (NODES, 5e-4)] {
        let tmp = tempfile::tempdir().unwrap();
        let mut s = scene(tmp.path());
        let loaded = load(&write_gltf(tmp.path(), nodes, ROOTS)).unwrap();
        (s.shapes, s.surfaces, s.instances) = (loaded.shapes, loaded.surfaces, loaded.instances);
        assert_eq!(s.instances.len(), 4);
        let f = flattened(&s);
        let render = |scene: &Scene, backend: Backend| {
            let a = build(scene, backend);
            integrator::render_with(scene, a.as_ref(), &RenderOptions::default()).unwrap().film
        };
        let reference = render(&f, Backend::Bvh);
        let lit = reference.pixels().iter().filter(|p| p.max_element() > 0.01).count();
        assert!(lit > reference.pixels().len() / 2, "the scene is visible ({lit} lit pixels)");
        let mut results = Vec::new();
        for &backend in Backend::available() {
            let (rmse, off) = util::compare(&reference, &render(&s, backend));
            eprintln!("{backend} instanced vs bvh flattened: relative RMSE {rmse:.2e}, {:.3}% pixels off", 100.0 * off);
            results.push((backend, rmse, off));
        }
        for (backend, rmse, off) in results {
            assert!(rmse <= max_rmse && off == 0.0, "{backend}: RMSE {rmse:e}, {off:e} of pixels off");
        }
        // And through the ordinary entry point (which builds with the instances).
        let (rmse, _) = util::compare(&reference, &integrator::render(&s, &RenderOptions::default()).unwrap().film);
        assert!(rmse <= max_rmse, "render(): RMSE {rmse:e}");
    }
}

#[test]
fn bad_instance_transforms_are_reported_with_the_node() {
    let tmp = tempfile::tempdir().unwrap();
    // A singular (zero-scale) node is skipped with a warning naming it; the rest stays.
    let nodes =
        r#"[{"mesh":0},{"mesh":0,"scale":[1,0,1],"translation":[3,0,0]},{"mesh":0,"translation":[-3,0,0]},{"mesh":1}]"#;
    let (s, warnings) = load_warned(&write_gltf(tmp.path(), nodes, "[0,1,2,3]")).unwrap();
    assert_eq!(s.instances.len(), 2, "{warnings:?}");
    assert!(warnings.iter().any(|w| w.contains("node 1") && w.contains("singular")), "{warnings:?}");
    // So is one whose scale underflows the determinant (1e-15³ = 0 in f32).
    let nodes = r#"[{"mesh":0},{"mesh":0,"scale":[1e-15,1e-15,1e-15]},{"mesh":1}]"#;
    let (s, warnings) = load_warned(&write_gltf(tmp.path(), nodes, "[0,1,2]")).unwrap();
    assert_eq!(s.instances.len(), 1, "{warnings:?}");
    assert!(warnings.iter().any(|w| w.contains("node 1") && w.contains("singular")), "{warnings:?}");
    // A transform that is not finite (1e39 overflows f32) is an error naming the node.
    let nodes = r#"[{"mesh":0},{"mesh":0,"matrix":[1e39,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]},{"mesh":1}]"#;
    let e = load(&write_gltf(tmp.path(), nodes, "[0,1,2]")).unwrap_err().to_string();
    assert!(e.contains("scene.gltf") && e.contains("node 1") && e.contains("not finite"), "{e}");
    // Instances are validated on construction too.
    assert!(Instance::new(0, Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0))).is_none());
    assert!(Instance::new(0, Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.0))).is_none());
    assert!(Instance::new(0, Affine3A::from_scale(Vec3::splat(2.0))).is_some());
}

#[test]
fn a_scene_file_including_an_instanced_model_keeps_its_instances() {
    let tmp = tempfile::tempdir().unwrap();
    write_gltf(tmp.path(), NODES, ROOTS);
    let toml = tmp.path().join("scene.toml");
    std::fs::write(&toml, "[[include]]\nfile = \"scene.gltf\"\n").unwrap();
    let s = load(&toml).unwrap_or_else(|e| panic!("{e}"));
    // The sphere once (1280 triangles) drawn by four instances, the floor (2) once.
    assert_eq!((s.instances.len(), s.triangle_counts()), (4, (1282, 5122)));
}

#[test]
fn emissive_instances_light_where_they_are() {
    // An emitting quad (prototype at the origin, facing down) placed at x = −5 and
    // x = +5, 2 up: a floor point under each is lit, the origin between them far less.
    use crate::render::{add, emitter, lambert, mesh, square};
    let mut s = Scene::default();
    let glow = snell::shading::material::Material { light: true, ..emitter(Vec3::splat(2.0)) };
    add(&mut s, mesh(square(Vec3::ZERO, -Vec3::Y, 1.0)), glow);
    add(&mut s, mesh(square(Vec3::ZERO, Vec3::Y, 50.0)), lambert(0.8));
    for x in [-5.0, 5.0] {
        s.instances.push(Instance::new(0, Affine3A::from_translation(Vec3::new(x, 2.0, 0.0))).unwrap());
    }
    scene::defaults::add_defaults(&mut s);
    assert!(s.lights.is_empty(), "the two lamps light the scene");
    let placed: Vec<f32> = scene::emitters(&s).iter().map(|e| e.to_world.unwrap().translation.x).collect();
    assert_eq!(placed, [-5.0, 5.0]);
    let at = |x: f32| {
        let mut view = s.clone();
        view.camera = Some(crate::render::ortho(Vec3::new(x, 1.0, 0.0), -Vec3::Y, 1e-5));
        (view.settings.width, view.settings.height, view.settings.spp) = (2, 2, 16);
        view.settings.light_samples = Some(16);
        crate::render::center(&crate::render::render(&view)).x
    };
    let (left, middle, right) = (at(-5.0), at(0.0), at(5.0));
    // Under a lamp: ρ/π·L·E/L = 0.8/π · 2 · 0.7520 = 0.3830 (E/L = 4·corner(1, 1, 2), the
    // rectangle's form factor), and 0.2% more from the other lamp, 10 away.
    assert!((left - right).abs() < 1e-2 * left, "{left} {right}");
    assert!((left / 0.3830 - 1.0).abs() < 1e-2, "{left}");
    assert!(middle < 0.1 * left, "{middle}");
}

/// A grid of `n`×`n` quads over the unit square in xz, with UVs = (x, z) and normals +y.
fn uv_grid(n: u32) -> (snell::geom::TriangleMesh, snell::scene::Surface) {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
            positions.push(Vec3::new(u - 0.5, 0.0, v - 0.5));
            uvs.push(glam::Vec2::new(u, v));
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let k = j * (n + 1) + i;
            indices.push([k, k + n + 1, k + 1]);
            indices.push([k + 1, k + n + 1, k + n + 2]);
        }
    }
    let normals = vec![Vec3::Y; positions.len()];
    let surface = snell::scene::Surface { material: 0, normals: Some(normals), uvs: vec![uvs], tangents: None };
    (snell::geom::TriangleMesh::new(positions, indices), surface)
}

#[test]
fn textured_instances_render_as_their_flattened_copies() {
    // A UV checker (colour) with a UV bump on a grid placed three times: rotated and
    // scaled, mirrored, and tilted. UVs, ∂p/∂u and ∂p/∂v and the bumped normal of an
    // instanced hit must be those of the world-space copy.
    use snell::color::Rgb;
    use snell::geom::Shape;
    use snell::shading::material::Phong;
    use snell::shading::material::{Material, Model};
    use snell::shading::texture::{Bump, Pattern, Procedural, TexSpace, TextureRef};
    let (mesh, surface) = uv_grid(4);
    let checker = Procedural {
        pattern: Pattern::Checker,
        colors: [Rgb::new(0.9, 0.2, 0.1), Rgb::new(0.1, 0.3, 0.9)],
        space: TexSpace::Uv,
        frequency: 6.0,
    };
    let bumps = Procedural { pattern: Pattern::Noise, space: TexSpace::Uv, frequency: 5.0, ..checker.clone() };
    let material = Material {
        model: Model::Phong(Phong {
            diffuse: Rgb::ONE,
            diffuse_texture: Some(TextureRef::procedural("checker", checker)),
            ..Phong::default()
        }),
        bump: Some(Bump { texture: TextureRef::procedural("bumps", bumps), scale: 0.05 }),
        ..Material::default()
    };
    let mut s = Scene {
        shapes: vec![Shape::Triangles(std::sync::Arc::new(mesh))],
        surfaces: vec![surface],
        materials: vec![material],
        camera: Some(Camera::look_at(Vec3::new(0.0, 4.0, 4.0), Vec3::ZERO, Vec3::Y, 60.0)),
        lights: vec![Light::Point {
            position: Vec3::new(1.0, 5.0, 2.0),
            intensity: Vec3::splat(40.0),
            range: None,
            illuminant: Illuminant::D65,
        }],
        ..Scene::default()
    };
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (64, 48, 1, 2);
    let placements = [
        Affine3A::from_scale_rotation_translation(
            Vec3::splat(1.5),
            glam::Quat::from_rotation_y(0.7),
            Vec3::new(-1.2, 0.0, 0.0),
        ),
        Affine3A::from_scale_rotation_translation(
            Vec3::new(-1.2, 1.0, 1.2),
            glam::Quat::IDENTITY,
            Vec3::new(1.2, 0.0, 0.3),
        ),
        Affine3A::from_scale_rotation_translation(
            Vec3::ONE,
            glam::Quat::from_rotation_x(0.4),
            Vec3::new(0.0, 0.3, -1.3),
        ),
    ];
    s.instances = placements.iter().map(|&m| Instance::new(0, m).unwrap()).collect();
    let f = flattened(&s);
    assert_eq!(f.shapes.len(), 3);
    for &backend in Backend::available() {
        let render = |scene: &Scene| {
            let a = build(scene, backend);
            integrator::render_with(scene, a.as_ref(), &RenderOptions::default()).unwrap().film
        };
        let (reference, instanced) = (render(&f), render(&s));
        let coloured = reference.pixels().iter().filter(|p| (p.x - p.z).abs() > 0.05).count();
        assert!(coloured > 250, "{backend}: the checker is visible ({coloured} pixels)");
        let (rmse, off) = util::compare(&reference, &instanced);
        assert!(rmse < 1e-4 && off < 0.002, "{backend}: instanced vs flattened: RMSE {rmse:e}, {off:e} of pixels off");
    }
}
