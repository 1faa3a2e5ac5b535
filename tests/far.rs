//! Far from the origin: a scene placed 10⁴ or 10⁶ from the origin renders as it does
//! at the origin, because its coordinates are centred on the camera
//! (`snell::scene::rebase`), on both backends; in world f32 coordinates it does not.
//!
//! Each comparison is the mean ꟻLIP and the share of visibly wrong pixels (ꟻLIP ≥ 0.1)
//! against the same scene at the origin; the budget is the issue's: mean ꟻLIP ≤ 0.005
//! and ≤ 0.1% of the pixels visibly wrong.

use std::path::Path;

use glam::DVec3;
use snell::accel::Backend;
use snell::film::{Film, metrics};
use snell::integrator::{self, RenderOptions};
use snell::scene::Scene;
use snell::scene::builtin::{baked, placed, showcase};
use snell::scene::settings::CameraRelative;

use crate::util;

const FLIP_BUDGET: f64 = 0.005;
const VISIBLE_BUDGET: f64 = 0.001;

fn render(mut scene: Scene, backend: Backend, mode: CameraRelative) -> Film {
    let s = &mut scene.settings;
    (s.width, s.height, s.spp, s.threads, s.accel, s.camera_relative) = (200, 150, 4, 2, Some(backend), mode);
    integrator::render(&scene, &RenderOptions::default()).expect("renders").film
}

/// Offsets along each axis, along the diagonal and against it.
fn offsets(d: f64) -> [DVec3; 5] {
    [DVec3::X * d, DVec3::Y * d, DVec3::Z * d, DVec3::splat(d), DVec3::new(-d, d, -d)]
}

fn error(test: &Film, reference: &Film) -> metrics::ImageError {
    metrics::compare(test, reference).expect("same sizes")
}

/// Asserts that `test` is within mean ꟻLIP `flip` of `reference`, with at most
/// [`VISIBLE_BUDGET`] of its pixels visibly wrong, naming `what` and the figures.
fn within(test: &Film, reference: &Film, flip: f64, what: &str) {
    let e = error(test, reference);
    let figures = format!("{what}: mean ꟻLIP {:.5}, visible {:.3}%", e.flip_mean, 100.0 * e.visible_fraction);
    assert!(e.flip_mean <= flip && e.visible_fraction <= VISIBLE_BUDGET, "{figures}");
}

#[test]
fn the_showcase_far_away_renders_as_at_the_origin_on_both_backends() {
    for &backend in Backend::available() {
        let reference = render(showcase(), backend, CameraRelative::Auto);
        for d in [1e4, 1e6] {
            for t in offsets(d) {
                // `on` rebases the placed scene on its camera: every position moves.
                within(
                    &render(placed(showcase(), t), backend, CameraRelative::On),
                    &reference,
                    FLIP_BUDGET,
                    &format!("{backend} at {t}"),
                );
            }
        }
    }
}

/// The counterpart that fails: in world f32 coordinates (`off`) the showcase at 10⁴ has
/// percent of its pixels wrong (the robust offset's error bound and ulps reach 0.03
/// units there), and camera-relative rendering of the same f32 input removes most of
/// that, leaving the vertices' own rounding; at 10⁶ (spacing 1/16) that rounding
/// alone ruins the picture, which no choice of frame can restore.
#[test]
fn in_world_f32_coordinates_the_far_showcase_is_visibly_wrong() {
    let backend = Backend::default_for_build();
    let reference = render(showcase(), backend, CameraRelative::Auto);
    let t = DVec3::splat(1e4);
    let world = error(&render(baked(showcase(), t), backend, CameraRelative::Off), &reference);
    let relative = error(&render(baked(showcase(), t), backend, CameraRelative::Auto), &reference);
    assert!(world.visible_fraction > 0.01, "world f32 at 10⁴: {world:?}");
    assert!(relative.flip_mean < world.flip_mean / 3.0, "{relative:?} against {world:?}");
    assert!(relative.visible_fraction < world.visible_fraction / 10.0, "{relative:?} against {world:?}");
    let rounded = error(&render(baked(showcase(), DVec3::splat(1e6)), backend, CameraRelative::Auto), &reference);
    assert!(rounded.visible_fraction > 0.1, "vertices rounded at 10⁶: {rounded:?}");
}

/// A scene file written in world coordinates far from the origin: spheres, a
/// checkerboard, an OBJ placed by a transform, lights and the camera, all given at
/// `t` + their place in a scene at the origin.
fn scene_file(dir: &Path, t: DVec3) -> std::path::PathBuf {
    let p = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x + t.x, y + t.y, z + t.z);
    let prism = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/prism.obj");
    let text = format!(
        r#"
[camera]
eye = {eye}
target = {target}
fov = 45

[material.glass]
type = "dielectric"
ior = 1.5

[material.mirror]
type = "mirror"

[material.light_tile]
type = "phong"
diffuse = 0.8

[material.dark_tile]
type = "phong"
diffuse = 0.1

[[object]]
type = "sphere"
center = {glass}
radius = 1.0
material = "glass"

[[object]]
type = "sphere"
center = {mirror}
radius = 0.6
material = "mirror"

[[object]]
type = "checkerboard"
point = {floor}
size = 12
tiles = 24
materials = ["light_tile", "dark_tile"]

[[object]]
type = "mesh"
file = "{prism}"
material = "glass"
transform = {{ translate = {at}, scale = 0.8 }}

[[light]]
type = "point"
position = {key}
intensity = 60

[[light]]
type = "spot"
position = {spot}
target = {floor}
intensity = 30
outer_cone = 40
"#,
        eye = p(0.0, 2.5, 7.0),
        target = p(0.0, 0.8, 0.0),
        glass = p(-0.8, 1.0, 0.0),
        mirror = p(1.3, 0.6, -0.8),
        floor = p(0.0, 0.0, 0.0),
        prism = prism.display(),
        at = p(2.2, 0.0, 1.0),
        key = p(-3.0, 6.0, 4.0),
        spot = p(3.0, 5.0, 3.0),
    );
    let path = dir.join(format!("far-{}-{}-{}.toml", t.x, t.y, t.z));
    std::fs::write(&path, text).expect("writes the scene");
    path
}

#[test]
fn a_scene_file_written_far_from_the_origin_renders_as_at_the_origin() {
    let dir = tempfile::tempdir().expect("temp dir");
    let load = |t: DVec3| util::load(&scene_file(dir.path(), t)).expect("loads");
    for &backend in Backend::available() {
        let reference = render(load(DVec3::ZERO), backend, CameraRelative::Auto);
        for d in [1e4, 1e6] {
            for t in offsets(d) {
                let scene = load(t);
                assert!((scene.origin - (t + DVec3::new(0.0, 2.5, 7.0))).abs().max_element() < 1e-9);
                within(
                    &render(scene, backend, CameraRelative::Auto),
                    &reference,
                    FLIP_BUDGET,
                    &format!("{backend} at {t}"),
                );
            }
        }
        // The same file rendered in world f32 coordinates is wrong at 10⁴.
        let world = error(&render(load(DVec3::splat(1e4)), backend, CameraRelative::Off), &reference);
        assert!(world.visible_fraction > 0.01, "{backend}: world f32 at 10⁴: {world:?}");
    }
}

/// A glTF model placed far away by its nodes' translations (as georeferenced exports
/// do): the node transforms are read in f64 and the model stored relative to its first
/// mesh node, so a glass sphere drawn twice (instances) and a floor render as they do
/// at the origin. Read in f32, the translations would be rounded to 1 unit at 10⁷ and
/// the spheres would move against the floor.
#[test]
fn a_gltf_model_placed_far_away_renders_as_at_the_origin() {
    let load = |t: DVec3| {
        let dir = tempfile::tempdir().expect("temp dir");
        // Each node carries the whole translation, so the nodes' places relative to
        // each other are only as good as the numbers read from the file.
        let at = |x: f64, y: f64, z: f64| format!("[{:?},{:?},{:?}]", t.x + x, t.y + y, t.z + z);
        let nodes = format!(
            r#"[{{"mesh":0,"translation":{}}},
              {{"mesh":0,"translation":{},"scale":[0.9,0.9,0.9]}},
              {{"mesh":1,"translation":{}}}]"#,
            at(-1.0, 0.1, 0.1),
            at(1.7, -0.5, -1.0),
            at(0.3, 0.1, -0.2)
        );
        let path = crate::instancing::write_gltf(dir.path(), &nodes, "[0,1,2]");
        util::load(&path).expect("loads")
    };
    for &backend in Backend::available() {
        let reference = render(load(DVec3::ZERO), backend, CameraRelative::Auto);
        for t in [DVec3::splat(1e4), DVec3::new(1e6, -1e6, 1e6), DVec3::X * 1e7] {
            let scene = load(t);
            assert_eq!(scene.instances.len(), 2, "the sphere stays instanced");
            let want = t + DVec3::new(-1.0, 0.1, 0.1);
            assert!((scene.origin - want).abs().max_element() < 1e-6, "{} against {want}", scene.origin);
            within(
                &render(scene, backend, CameraRelative::Auto),
                &reference,
                FLIP_BUDGET,
                &format!("{backend} at {t}"),
            );
        }
    }
}

/// An OBJ written in world coordinates 10⁶ and 10⁷ from the origin (as a scan or a CAD
/// export around a survey point is): its vertices are read in f64 and stored relative
/// to the model's centre, so the bare model renders as at the origin. Read in f32, its
/// vertices would be rounded to 1/16 and to 1 unit, on a prism 1.2 units wide.
#[test]
fn an_obj_written_far_from_the_origin_renders_as_at_the_origin() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/prism.obj")).unwrap();
    let dir = tempfile::tempdir().expect("temp dir");
    let load = |t: DVec3| {
        let moved: String = text
            .lines()
            .map(|line| match line.strip_prefix("v ") {
                Some(v) => {
                    let p: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
                    format!("v {:?} {:?} {:?}\n", p[0] + t.x, p[1] + t.y, p[2] + t.z)
                }
                None => format!("{line}\n"),
            })
            .collect();
        let path = dir.path().join(format!("prism-{}.obj", t.x));
        std::fs::write(&path, moved).unwrap();
        util::load(&path).expect("loads")
    };
    for &backend in Backend::available() {
        let reference = render(load(DVec3::ZERO), backend, CameraRelative::Auto);
        for t in [DVec3::new(1e6, 0.0, -1e6), DVec3::splat(1e7)] {
            let scene = load(t);
            assert!((scene.origin - t).abs().max_element() < 1.0, "{}", scene.origin);
            within(
                &render(scene, backend, CameraRelative::Auto),
                &reference,
                FLIP_BUDGET,
                &format!("{backend} at {t}"),
            );
        }
    }
}

/// The glass dragon (871k triangles, glass to depth 16), placed 10⁴ and 10⁶ away, on
/// both backends. Rebased on its camera it is bit for bit the dragon at the origin
/// rebased on its camera. Against the dragon at the origin in its file's coordinates
/// it is within 0.1% of visible pixels but not within mean ꟻLIP 0.005: its glass
/// compounds every change of rounding, and rebasing the dragon at the origin changes
/// it by as much (0.004–0.006 here), so that comparison has the tradeoff's ꟻLIP
/// budget, 0.01.
#[test]
fn the_glass_dragon_far_away_renders_as_at_the_origin_on_both_backends() {
    if util::assets("the_glass_dragon_far_away_renders_as_at_the_origin_on_both_backends").is_none() {
        return;
    }
    let dragon = util::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glass-dragon.toml")).expect("loads");
    for &backend in Backend::available() {
        let reference = render(dragon.clone(), backend, CameraRelative::Auto);
        let rebased = render(dragon.clone(), backend, CameraRelative::On);
        for t in [DVec3::new(1e4, -1e4, 1e4), DVec3::Y * 1e6] {
            let far = render(placed(dragon.clone(), t), backend, CameraRelative::On);
            assert!(far.pixels() == rebased.pixels(), "{backend} at {t}: not the dragon at the origin rebased");
            within(&far, &reference, 0.01, &format!("{backend} at {t}"));
        }
    }
}
