//! The built-in scenes, built in code, by name ([`by_name`]; `snell render NAME` and
//! `snell tradeoff NAME` take these names when no file of that name exists):
//!
//! * `showcase` ([`showcase`]): the classic Whitted scene. A glass sphere (n = 1.5), a
//!   mirror sphere and a glossy red sphere on a checkerboard floor, with a tinted,
//!   absorbing glass prism whose faces show total internal reflection, under a faint
//!   sky dome (an emissive sphere around everything, seen in reflections and
//!   refractions) and two point lights. 640×480, 4 spp, depth 8. The checkerboard is a
//!   grid of quads in two materials.
//! * `showcase-far` ([`showcase_far`]): the showcase placed [`FAR`] units from the
//!   origin along each axis, held exactly (its coordinates relative to
//!   [`Scene::origin`], as a loader reading f64 stores a model placed far away).
//!   `--camera-relative off` renders it in world f32 coordinates, where a fixed ε
//!   against shadow acne fails and the robust offset loses precision.

use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::{Camera, Illuminant, Light, Material, Model, Rgb, Scene, Shape, Sphere, Surface, TriangleMesh};
use crate::shading::area_light::{AreaLight, AreaShape, DEFAULT_LIGHT_SAMPLES};
use crate::shading::ior::Ior;
use crate::shading::material::{Attenuation, Dielectric, Mirror, Phong};

/// The names [`by_name`] knows, in the order listed by `--help` texts.
pub const NAMES: [&str; 3] = ["showcase", "showcase-far", "showcase-area"];

/// How far `showcase-far` is moved from the origin, along each axis.
pub const FAR: f32 = 1e4;

/// The built-in scene called `name` (one of [`NAMES`]), or `None`.
#[must_use]
pub fn by_name(name: &str) -> Option<Scene> {
    match name {
        "showcase" => Some(showcase()),
        "showcase-far" => Some(showcase_far()),
        "showcase-area" => Some(showcase_area()),
        _ => None,
    }
}

/// Squares per side of the floor.
pub const FLOOR_SQUARES: i32 = 24;

/// The showcase scene.
#[must_use]
pub fn showcase() -> Scene {
    let mut s = Scene::default();
    let mut add = |shape: Shape, material: Material| {
        s.surfaces.push(Surface { material: s.materials.len() as u32, ..Surface::default() });
        s.materials.push(material);
        s.shapes.push(shape);
    };
    let phong = |name: &str, diffuse: Rgb, specular: f32, shininess: f32| Material {
        name: name.into(),
        model: Model::Phong(Phong { diffuse, specular: Rgb::splat(specular), shininess, ..Phong::default() }),
        ..Material::default()
    };
    let (light, dark) = checker_floor(FLOOR_SQUARES, 1.0);
    add(Shape::Triangles(Arc::new(light)), phong("floor light", Rgb::new(0.78, 0.76, 0.72), 0.05, 60.0));
    add(Shape::Triangles(Arc::new(dark)), phong("floor dark", Rgb::new(0.05, 0.06, 0.08), 0.08, 60.0));
    let spheres = |c: Vec3, r: f32| Shape::Spheres(Arc::new(vec![Sphere { center: c, radius: r }]));
    add(
        spheres(Vec3::new(-1.0, 1.0, 0.6), 1.0),
        Material { name: "glass".into(), model: Model::Dielectric(Dielectric::default()), ..Material::default() },
    );
    add(
        spheres(Vec3::new(1.4, 1.0, -1.2), 1.0),
        Material {
            name: "mirror".into(),
            model: Model::Mirror(Mirror { reflectance: Rgb::new(0.92, 0.9, 0.86) }),
            ..Material::default()
        },
    );
    add(spheres(Vec3::new(1.5, 0.55, 1.4), 0.55), phong("red", Rgb::new(0.65, 0.07, 0.05), 0.35, 90.0));
    let prism_glass = Dielectric {
        ior: Ior::Constant(1.5),
        attenuation: Some(Attenuation { color: Rgb::new(0.45, 0.75, 0.85), distance: 1.0 }),
        ..Dielectric::default()
    };
    add(
        // Lifted off the floor: coplanar faces would tie.
        Shape::Triangles(Arc::new(prism(Vec3::new(-3.1, 0.002, 1.3), 1.5, 1.5, -0.35))),
        Material { name: "prism".into(), model: Model::Dielectric(prism_glass), ..Material::default() },
    );
    add(
        spheres(Vec3::ZERO, 60.0),
        Material {
            name: "sky".into(),
            model: Model::Phong(Phong { diffuse: Rgb::ZERO, ..Phong::default() }),
            emission: Rgb::new(0.12, 0.17, 0.3),
            ..Material::default()
        },
    );
    s.lights = vec![
        Light::Point {
            position: Vec3::new(-4.0, 7.0, 5.0),
            intensity: Rgb::new(130.0, 125.0, 115.0),
            range: None,
            illuminant: Illuminant::D65,
        },
        Light::Point {
            position: Vec3::new(6.0, 4.5, 2.0),
            intensity: Rgb::new(30.0, 33.0, 40.0),
            range: None,
            illuminant: Illuminant::D65,
        },
    ];
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 2.9, 8.2), Vec3::new(-0.6, 0.7, 0.0), Vec3::Y, 56.0));
    s
}

/// The showcase placed [`FAR`] from the origin along each axis: the showcase's
/// coordinates, centred on an origin at (FAR, FAR, FAR).
#[must_use]
pub fn showcase_far() -> Scene {
    placed(showcase(), DVec3::splat(f64::from(FAR)))
}

/// `scene` moved by `t`, held exactly: its coordinates unchanged, relative to an origin
/// moved by `t` ([`Scene::origin`]).
#[must_use]
pub fn placed(mut scene: Scene, t: DVec3) -> Scene {
    scene.origin += t;
    scene
}

/// The showcase lit by area lights for soft shadows: its key light becomes a
/// 1.5 × 1.5 m rectangle at the same place facing the scene, of the same intensity
/// along its normal (I = L·A), and its fill light a sphere of radius 0.3 m of the same
/// power (Φ = 4π·I).
#[must_use]
pub fn showcase_area() -> Scene {
    let mut s = showcase();
    let (key, fill) = (Vec3::new(-4.0, 7.0, 5.0), Vec3::new(6.0, 4.5, 2.0));
    let normal = (Vec3::new(-0.6, 0.7, 0.0) - key).normalize();
    let side = 1.5;
    let e0 = normal.cross(Vec3::Y).normalize() * side;
    let e1 = e0.cross(normal).normalize() * side;
    let key_shape = AreaShape::Quad { corner: key - 0.5 * (e0 + e1), edge0: e0, edge1: e1 };
    debug_assert!(e0.cross(e1).dot(normal) > 0.0, "the rectangle faces the scene");
    let fill_shape = AreaShape::Sphere { center: fill, radius: 0.3 };
    let fill_power = 4.0 * std::f32::consts::PI;
    s.lights = vec![
        Light::Area(AreaLight {
            shape: key_shape,
            radiance: Rgb::new(130.0, 125.0, 115.0) / (side * side),
            samples: DEFAULT_LIGHT_SAMPLES,
            illuminant: Illuminant::D65,
        }),
        Light::Area(AreaLight {
            radiance: AreaLight::radiance_for_power(&fill_shape, Rgb::new(30.0, 33.0, 40.0), fill_power),
            shape: fill_shape,
            samples: DEFAULT_LIGHT_SAMPLES,
            illuminant: Illuminant::D65,
        }),
    ];
    s
}

/// `scene` moved by `t` in world f32 coordinates: every position rounded to f32 at its
/// new place, as a file storing world coordinates in f32 holds it.
#[must_use]
pub fn baked(scene: Scene, t: DVec3) -> Scene {
    let mut s = placed(scene, t);
    s.rebase(DVec3::ZERO);
    s
}

/// A `squares`×`squares` checkerboard of `size`-unit squares on y = 0, centred on the
/// origin, facing +Y: the light squares and the dark squares as two meshes.
#[must_use]
pub fn checker_floor(squares: i32, size: f32) -> (TriangleMesh, TriangleMesh) {
    let (mut light, mut dark) = (TriangleMesh::default(), TriangleMesh::default());
    let half = squares / 2;
    for i in -half..squares - half {
        for k in -half..squares - half {
            let mesh = if (i + k).rem_euclid(2) == 0 { &mut light } else { &mut dark };
            let (x, z) = (i as f32 * size, k as f32 * size);
            push_quad(
                mesh,
                [
                    Vec3::new(x, 0.0, z),
                    Vec3::new(x, 0.0, z + size),
                    Vec3::new(x + size, 0.0, z + size),
                    Vec3::new(x + size, 0.0, z),
                ],
            );
        }
    }
    (light, dark)
}

/// Adds the quad `q` (counter-clockwise seen from where its normal points) as two
/// triangles.
fn push_quad(mesh: &mut TriangleMesh, q: [Vec3; 4]) {
    let base = mesh.positions.len() as u32;
    mesh.positions.extend(q);
    mesh.indices.push([base, base + 1, base + 2]);
    mesh.indices.push([base, base + 2, base + 3]);
}

/// A closed upright prism on y = 0 whose cross-section is an equilateral triangle of
/// edge `edge` around `base` (turned by `turn` radians about +Y), `height` tall, with
/// outward winding.
#[must_use]
pub fn prism(base: Vec3, edge: f32, height: f32, turn: f32) -> TriangleMesh {
    let r = edge / 3f32.sqrt();
    let corner = |k: usize, y: f32| {
        let a = turn + k as f32 * std::f32::consts::TAU / 3.0;
        base + Vec3::new(r * a.cos(), y, -r * a.sin())
    };
    // Corners counter-clockwise seen from above: bottom 0..3, top 3..6.
    let mut positions: Vec<Vec3> = (0..3).map(|k| corner(k, 0.0)).collect();
    positions.extend((0..3).map(|k| corner(k, height)));
    let mut indices = vec![[0, 2, 1], [3, 4, 5]];
    for k in 0..3u32 {
        let j = (k + 1) % 3;
        indices.push([k, j, j + 3]);
        indices.push([k, j + 3, k + 3]);
    }
    TriangleMesh::new(positions, indices)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_alternates_and_faces_up() {
        let (light, dark) = checker_floor(4, 1.0);
        assert_eq!((light.len(), dark.len()), (16, 16));
        for i in 0..light.len() {
            let [p0, p1, p2] = light.triangle(i).unwrap();
            assert!((p1 - p0).cross(p2 - p0).y > 0.0);
        }
    }

    #[test]
    fn prism_is_closed_and_outward() {
        let m = prism(Vec3::new(1.0, 0.0, 2.0), 1.0, 2.0, 0.3);
        let mut edges = std::collections::HashMap::new();
        for t in &m.indices {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        assert!(edges.iter().all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1)));
        let c = Vec3::new(1.0, 1.0, 2.0);
        for i in 0..m.len() {
            let [p0, p1, p2] = m.triangle(i).unwrap();
            let centroid = (p0 + p1 + p2) / 3.0;
            assert!((p1 - p0).cross(p2 - p0).dot(centroid - c) > 0.0, "face {i} points inward");
        }
    }

    #[test]
    fn showcase_is_consistent() {
        let s = showcase();
        assert_eq!(s.shapes.len(), s.surfaces.len());
        assert!(s.surfaces.iter().all(|x| (x.material as usize) < s.materials.len()));
        assert!(s.camera.is_some() && s.lights.len() == 2);
    }

    #[test]
    fn every_name_gives_its_scene() {
        for name in NAMES {
            assert!(by_name(name).is_some(), "{name}");
        }
        assert!(by_name("showcase.toml").is_none());
        assert_eq!(by_name("showcase").unwrap().shapes.len(), showcase().shapes.len());
    }

    #[test]
    fn showcase_far_is_the_showcase_moved_far() {
        let (s, m) = (showcase(), showcase_far());
        assert_eq!(m.origin, DVec3::splat(1e4));
        assert_eq!(m.bounds(), s.bounds());
        // Rendered in world f32 coordinates, it is the showcase rounded at 10⁴.
        let b = baked(showcase(), DVec3::splat(1e4));
        let t = Vec3::splat(FAR);
        let eye = |s: &Scene| s.camera.as_ref().unwrap().to_world.w_axis.truncate();
        assert_eq!(eye(&b), eye(&s) + t);
        let Light::Point { position: p, .. } = b.lights[0] else { panic!("the showcase has point lights") };
        let Light::Point { position: q, .. } = s.lights[0] else { panic!("the showcase has point lights") };
        assert_eq!(p, q + t);
        let (Shape::Triangles(mb), Shape::Triangles(ms)) = (&b.shapes[0], &s.shapes[0]) else { panic!("a floor") };
        assert!(mb.positions.iter().zip(&ms.positions).all(|(p, q)| *p == *q + t));
    }

    #[test]
    fn baking_moves_geometry_lights_and_camera() {
        let s = showcase();
        let t = Vec3::new(10.0, -20.0, 30.0);
        let m = baked(s.clone(), t.as_dvec3());
        assert_eq!(m.origin, DVec3::ZERO);
        let d = m.bounds().center() - s.bounds().center();
        assert!((d - t).abs().max_element() < 1e-3, "{d}");
        let eye = |s: &Scene| s.camera.as_ref().unwrap().to_world.w_axis.truncate();
        assert!((eye(&m) - eye(&s) - t).abs().max_element() < 1e-4);
        let Light::Point { position: p, .. } = m.lights[0] else { panic!("the showcase has point lights") };
        let Light::Point { position: q, .. } = s.lights[0] else { panic!("the showcase has point lights") };
        assert!((p - q - t).abs().max_element() < 1e-4);
    }
}
