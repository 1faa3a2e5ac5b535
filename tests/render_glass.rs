//! The Whitted integrator through glass, against analytic answers: an index of one,
//! closed meshes with absorption, nested media, total internal reflection and shadows
//! through glass. Scenes are built with `render.rs`'s helpers.

use std::f32::consts::PI;

use glam::Vec3;
use snell::color::Rgb;
use snell::geom::TriangleMesh;
use snell::scene::Scene;
use snell::scene::settings::FresnelModel;
use snell::shading::fresnel::fresnel_dielectric;
use snell::shading::light::{Illuminant, Light};
use snell::shading::material::{Attenuation, Dielectric};

use crate::render::{
    add, assert_close, base, center, cuboid, dielectric, emitter, glass, lambert, mesh, ortho, render,
    spheres_on_a_floor, square,
};

#[test]
fn glass_of_index_one_is_invisible() {
    let without = render(&spheres_on_a_floor(None));
    let with = render(&spheres_on_a_floor(Some(1.0)));
    assert!(with.stats.refraction_rays > 0, "the sphere is in view");
    assert_eq!(with.stats.reflection_rays, 0, "F = 0 exactly: no reflection is traced");
    // Refracted rays continue from the sphere's surface with the same direction, from
    // an origin offset by ~10⁻⁵, so they reach the same points up to that shift: every
    // pixel agrees to 10⁻³ relative (the worst is ~2·10⁻⁴, where shading varies fast
    // on the diffuse sphere), and 99% of them to 10⁻⁵.
    let rel: Vec<f32> = without
        .film
        .pixels()
        .iter()
        .zip(with.film.pixels())
        .map(|(a, b)| ((*a - *b).abs() / a.max(Rgb::splat(1e-3))).max_element())
        .collect();
    let worst = rel.iter().copied().fold(0.0, f32::max);
    let loose = rel.iter().filter(|&&r| r > 1e-5).count();
    assert!(worst <= 1e-3, "a pixel differs by {worst:e} relative");
    assert!(loose * 100 <= rel.len(), "{loose} of {} pixels differ by more than 1e-5", rel.len());
}

/// A glass cube (n = `n`, absorbing to `color` per unit length) of depth 2 seen head-on
/// in front of an emitter E = (1, 2, 3).
fn glass_cube(n: f32, color: Rgb, fresnel: FresnelModel, max_depth: u32) -> Scene {
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 1e-3), 3, 1);
    let d = Dielectric { attenuation: Some(Attenuation { color, distance: 1.0 }), ..glass(n) };
    add(&mut s, mesh(cuboid(Vec3::new(-1.0, -1.0, -1.0), Vec3::ONE)), dielectric(d));
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, -4.0), Vec3::Z, 5.0)), emitter(Rgb::new(1.0, 2.0, 3.0)));
    (s.settings.fresnel, s.settings.max_depth) = (fresnel, max_depth);
    s
}

#[test]
fn rays_enter_and_leave_a_closed_glass_mesh() {
    // Normal incidence in and out: (1 − F)² with F = ((n − 1)/(n + 1))², times the
    // Beer–Lambert transmittance color^(length/distance) over the 2 units inside. At depth
    // 2 the internal reflections are not traced, so this is exact.
    for fresnel in [FresnelModel::Exact, FresnelModel::Schlick] {
        let r = render(&glass_cube(1.5, Rgb::new(0.5, 0.8, 1.0), fresnel, 2));
        let t = 1.0 - fresnel_dielectric(1.0, 1.5);
        let want = t * t * Rgb::new(0.25, 0.64, 1.0) * Rgb::new(1.0, 2.0, 3.0);
        assert_close(center(&r), want, 1e-5, &format!("{fresnel:?}"));
        assert_eq!(r.stats.refraction_rays, 2 * r.stats.camera_rays);
    }
    // Deeper, the light bouncing twice inside adds (1 − F)²·F²·T³ and so on.
    let r = render(&glass_cube(1.5, Rgb::ONE, FresnelModel::Exact, 8));
    let (f, t) = (0.04f32, 0.96f32);
    let want = t * t * (1.0 + f * f + f.powi(4)) * Rgb::new(1.0, 2.0, 3.0);
    assert_close(center(&r), want, 1e-4, "with internal reflections");
}

#[test]
fn nested_dielectrics_refract_by_the_ratio_of_their_indices() {
    // Glass (1.5, depth 1) inside water (1.33, depth 3), head-on: four interfaces with
    // η = 1.33, 1.5/1.33, 1.33/1.5, 1/1.33.
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 1e-3), 3, 1);
    add(&mut s, mesh(cuboid(Vec3::splat(-1.5), Vec3::splat(1.5))), dielectric(glass(1.33)));
    add(&mut s, mesh(cuboid(Vec3::splat(-0.5), Vec3::splat(0.5))), dielectric(glass(1.5)));
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, -4.0), Vec3::Z, 5.0)), emitter(Rgb::ONE));
    s.settings.max_depth = 4;
    let r = render(&s);
    let want: f32 =
        [1.33f32, 1.5 / 1.33, 1.33 / 1.5, 1.0 / 1.33].iter().map(|&eta| 1.0 - fresnel_dielectric(1.0, eta)).product();
    assert_close(center(&r), Rgb::splat(want), 1e-5, "glass in water");
    // Against vacuum at every interface the glass faces would reflect 4% each.
    assert!((want - 0.96 * 0.96 * (1.0 - fresnel_dielectric(1.0, 1.33)).powi(2)).abs() > 0.05);
}

#[test]
fn total_internal_reflection_in_a_right_angle_prism() {
    // Light enters the leg face z = 0 head-on and meets the hypotenuse at 45°, beyond
    // the critical angle of glass (41.8°) but not of n = 1.3 (50.3°).
    let prism = |n: f32| {
        let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 0.4), 4, 1);
        let (a, b, c) = (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, -2.0));
        let h = Vec3::Y;
        let positions = vec![a - h, b - h, c - h, a + h, b + h, c + h];
        let indices = vec![[0, 2, 1], [3, 4, 5], [0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [2, 0, 3], [2, 3, 5]];
        add(&mut s, mesh(TriangleMesh::new(positions, indices)), dielectric(glass(n)));
        // TIR sends the light out through the face x = −1: an emitter there.
        add(&mut s, mesh(square(Vec3::new(-5.0, 0.0, -1.0), Vec3::X, 5.0)), emitter(Rgb::ONE));
        s.settings.max_depth = 3;
        render(&s)
    };
    let r = prism(1.5);
    assert!(r.stats.tir_events >= r.stats.camera_rays, "{} TIR for {} rays", r.stats.tir_events, r.stats.camera_rays);
    let t = 1.0 - fresnel_dielectric(1.0, 1.5);
    for y in 0..4 {
        for x in 0..4 {
            assert_close(r.film.pixel(x, y), Rgb::splat(t * t), 1e-5, "in through the leg, TIR, out the other leg");
        }
    }
    let r = prism(1.3);
    assert!(r.stats.tir_events < r.stats.camera_rays / 10, "{} TIR at n = 1.3", r.stats.tir_events);
}

#[test]
fn shadows_through_glass_are_opaque_unless_transmissive() {
    // A horizontal glass slab (thickness 0.5, keeping half its light per 0.5) above a
    // Lambertian floor, a light straight above, the camera straight above: with
    // transmissive shadows the floor gets E·(1 − F)²·½ and is seen through the slab
    // with the same factor again (depth 2: no internal reflections).
    let slab = |transmissive: bool| {
        let mut s = base(ortho(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y, 0.01), 3, 1);
        add(&mut s, mesh(square(Vec3::ZERO, Vec3::Y, 10.0)), lambert(0.5));
        let d = Dielectric { attenuation: Some(Attenuation { color: Rgb::splat(0.5), distance: 0.5 }), ..glass(1.5) };
        add(&mut s, mesh(cuboid(Vec3::new(-2.0, 1.0, -2.0), Vec3::new(2.0, 1.5, 2.0))), dielectric(d));
        s.lights.push(Light::Directional {
            direction: -Vec3::Y,
            irradiance: Rgb::splat(2.0),
            illuminant: Illuminant::D65,
        });
        (s.settings.max_depth, s.settings.transmissive_shadows) = (2, transmissive);
        render(&s)
    };
    let r = slab(false);
    assert_eq!(center(&r), Rgb::ZERO, "classic Whitted: glass casts a full shadow");
    let r = slab(true);
    let path = 0.96f32 * 0.96 * 0.5;
    assert_close(center(&r), Rgb::splat(0.5 / PI * 2.0 * path * path), 1e-5, "transmissive shadow");
    assert!(r.stats.shadow_rays >= 3 * r.stats.camera_rays, "the walk crosses both faces");
}
