use super::*;

/// (1/N) Σ cosθ·weight over N stratified samples from `p` facing `n`: the estimate of
/// E/L, the irradiance per unit radiance.
fn irradiance_per_radiance(shape: &AreaShape, p: Vec3, n: Vec3, count: u32, shift: (f32, f32)) -> f64 {
    let mut sum = 0.0;
    for i in 0..count {
        if let Some(s) = shape.sample(p, stratified(i, count, shift)) {
            sum += f64::from(s.weight) * f64::from(s.wi.dot(n).max(0.0));
        }
    }
    sum / f64::from(count)
}

pub(in crate::shading) fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn stratified_points_have_one_per_stratum_of_the_first_axis() {
    for n in [1u32, 2, 3, 7, 16, 100] {
        let mut seen = vec![0; n as usize];
        for i in 0..n {
            let (u, v) = stratified(i, n, (0.37, 0.81));
            assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
            let shifted = (u - 0.37).rem_euclid(1.0);
            seen[((shifted * n as f32) as usize).min(n as usize - 1)] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1), "n = {n}: {seen:?}");
    }
    // Unshifted, the second axis is van der Corput: 0, ½, ¼, ¾.
    let v: Vec<f32> = (0..4).map(|i| stratified(i, 4, (0.0, 0.0)).1).collect();
    assert_eq!(v, [0.0, 0.5, 0.25, 0.75]);
}

#[test]
fn sphere_light_irradiance_is_pi_r2_over_d2() {
    // E⊥ = π·L·r²/d² at normal incidence; the solid angle is 2π(1 − √(1 − r²/d²)).
    for (r, d) in [(1.0f32, 3.0f32), (0.5, 1.2), (0.01, 10.0), (1e-3, 1e3)] {
        let sphere = AreaShape::Sphere { center: Vec3::new(0.0, d, 0.0), radius: r };
        let e = irradiance_per_radiance(&sphere, Vec3::ZERO, Vec3::Y, 1024, (0.3, 0.6));
        let exact = PI64 * f64::from(r * r) / f64::from(d * d);
        assert!(relative(e, exact) < 2e-4, "r {r}, d {d}: {e} vs {exact}");
        let omega = 2.0 * PI64 * (1.0 - (1.0 - f64::from(r * r) / f64::from(d * d)).sqrt());
        assert!(relative(sphere.solid_angle(Vec3::ZERO), omega) < 1e-6);
        // Every sample lies on the sphere, on the side facing the point.
        for i in 0..64 {
            let s = sphere.sample(Vec3::ZERO, stratified(i, 64, (0.1, 0.2))).expect("outside the sphere");
            let c = Vec3::new(0.0, d, 0.0);
            assert!(((s.point - c).length() - r).abs() <= 1e-5 * d, "on the sphere");
            assert!((s.point - c).dot(-c) >= -1e-6 * d * r, "on the near side");
            assert!((s.wi.length() - 1.0).abs() < 1e-6);
        }
    }
    let sphere = AreaShape::Sphere { center: Vec3::ZERO, radius: 1.0 };
    assert!(sphere.sample(Vec3::new(0.5, 0.0, 0.0), (0.5, 0.5)).is_none(), "inside sees nothing");
    assert!(sphere.sample(Vec3::NAN, (0.5, 0.5)).is_none());
}

#[test]
fn disk_light_on_its_axis_gives_pi_l_r2_over_r2_plus_h2() {
    for (r, h) in [(1.0f32, 1.0f32), (0.5, 2.0), (2.0, 0.25), (0.1, 50.0)] {
        let disk = AreaShape::Disk { center: Vec3::new(0.0, h, 0.0), normal: -Vec3::Y, radius: r };
        let e = irradiance_per_radiance(&disk, Vec3::ZERO, Vec3::Y, 4096, (0.3, 0.6));
        let exact = PI64 * f64::from(r * r) / f64::from(r * r + h * h);
        assert!(relative(e, exact) < 1e-3, "r {r}, h {h}: {e} vs {exact}");
    }
    // From behind (the disk faces -y; the point is above it): nothing.
    let disk = AreaShape::Disk { center: Vec3::ZERO, normal: -Vec3::Y, radius: 1.0 };
    assert!(disk.sample(Vec3::new(0.0, 1.0, 0.0), (0.5, 0.5)).is_none());
    assert!(disk.sample(Vec3::new(3.0, 0.0, 0.0), (0.5, 0.5)).is_none(), "in its plane");
}

/// E/L at a point at height h below the corner of an a×b rectangle parallel to its
/// surface: π times the form factor (1/2π)[X/√(1+X²)·atan(Y/√(1+X²)) + Y/√(1+Y²)·atan(X/√(1+Y²))],
/// X = a/h, Y = b/h.
pub(in crate::shading) fn corner_irradiance(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a / h, b / h);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
}

#[test]
fn rectangle_light_matches_its_solid_angle_and_form_factor() {
    for (a, b, h) in [(1.0f32, 1.0f32, 1.0f32), (2.0, 0.5, 0.3), (0.2, 0.2, 5.0), (4.0, 4.0, 0.05)] {
        // Centred above the origin, facing down: e0 × e1 = x × z = -y.
        let quad = AreaShape::Quad {
            corner: Vec3::new(-a / 2.0, h, -b / 2.0),
            edge0: Vec3::new(a, 0.0, 0.0),
            edge1: Vec3::new(0.0, 0.0, b),
        };
        let (a, b, h) = (f64::from(a), f64::from(b), f64::from(h));
        let omega = 4.0 * (a * b / ((a * a + 4.0 * h * h) * (b * b + 4.0 * h * h)).sqrt()).asin();
        assert!(relative(quad.solid_angle(Vec3::ZERO), omega) < 1e-9, "a {a} b {b} h {h}");
        let exact = 4.0 * corner_irradiance(a / 2.0, b / 2.0, h);
        let e = irradiance_per_radiance(&quad, Vec3::ZERO, Vec3::Y, 4096, (0.7, 0.2));
        assert!(relative(e, exact) < 1e-3, "a {a} b {b} h {h}: {e} vs {exact}");
        // Solid-angle sampling: every sample has the weight Ω.
        let s = quad.sample(Vec3::ZERO, (0.3, 0.9)).expect("in front");
        assert!(relative(f64::from(s.weight), omega) < 1e-6);
        // The sample is on the rectangle, and its direction points at it.
        assert!((s.point.y - h as f32).abs() < 1e-5 * h as f32);
        assert!(s.point.x.abs() <= a as f32 / 2.0 * (1.0 + 1e-5) && s.point.z.abs() <= b as f32 / 2.0 * (1.0 + 1e-5));
        assert!(s.wi.dot(s.point.normalize()) > 1.0 - 1e-5);
    }
    let quad = AreaShape::Quad { corner: Vec3::ZERO, edge0: Vec3::X, edge1: Vec3::Z };
    assert!(quad.sample(Vec3::new(0.5, 1.0, 0.5), (0.5, 0.5)).is_none(), "behind: the quad faces -y");
}

#[test]
fn a_far_or_grazing_rectangle_falls_back_to_area_sampling_without_nans() {
    // 1e6 away, a unit square subtends 1e-12 sr: below what the spherical setup resolves.
    let d = 1e6f32;
    let quad = AreaShape::Quad { corner: Vec3::new(-0.5, d, -0.5), edge0: Vec3::X, edge1: Vec3::Z };
    let e = irradiance_per_radiance(&quad, Vec3::ZERO, Vec3::Y, 16, (0.5, 0.5));
    let exact = 1.0 / f64::from(d).powi(2);
    assert!(relative(e, exact) < 1e-4, "{e} vs {exact}");
    // Seen almost edge-on from the side: finite weights, small and positive.
    let p = Vec3::new(10.0, d - 1e-3, 0.0);
    for i in 0..16 {
        if let Some(s) = quad.sample(p, stratified(i, 16, (0.5, 0.5))) {
            assert!(s.weight.is_finite() && s.weight > 0.0 && s.wi.is_finite());
        }
    }
    // A parallelogram is sampled over its area, and agrees with its midpoint solid angle.
    let skew = AreaShape::Quad { corner: Vec3::new(0.0, 1.0, 0.0), edge0: Vec3::X, edge1: Vec3::new(0.5, 0.0, 1.0) };
    let omega = skew.solid_angle(Vec3::ZERO);
    let mut sum = 0.0;
    for i in 0..4096 {
        sum += skew.sample(Vec3::ZERO, stratified(i, 4096, (0.1, 0.4))).map_or(0.0, |s| f64::from(s.weight));
    }
    assert!(relative(sum / 4096.0, omega) < 2e-3, "{} vs {omega}", sum / 4096.0);
}

#[test]
fn rays_see_the_emitting_side_only() {
    let quad = AreaShape::Quad {
        corner: Vec3::new(-1.0, 2.0, -1.0),
        edge0: Vec3::new(2.0, 0.0, 0.0),
        edge1: Vec3::new(0.0, 0.0, 2.0),
    };
    assert_eq!(quad.hit(Vec3::ZERO, Vec3::Y, 0.0, f32::INFINITY), Some(2.0));
    assert_eq!(quad.hit(Vec3::ZERO, 2.0 * Vec3::Y, 0.0, f32::INFINITY), Some(1.0), "t in units of d");
    assert_eq!(quad.hit(Vec3::ZERO, Vec3::Y, 0.0, 1.5), None, "beyond t_max");
    assert_eq!(quad.hit(Vec3::new(0.0, 4.0, 0.0), -Vec3::Y, 0.0, f32::INFINITY), None, "from behind");
    assert_eq!(quad.hit(Vec3::new(1.5, 0.0, 0.0), Vec3::Y, 0.0, f32::INFINITY), None, "beside");
    let disk = AreaShape::Disk { center: Vec3::new(0.0, 2.0, 0.0), normal: -Vec3::Y, radius: 1.0 };
    assert_eq!(disk.hit(Vec3::new(0.7, 0.0, 0.7), Vec3::Y, 0.0, f32::INFINITY), Some(2.0));
    assert_eq!(disk.hit(Vec3::new(0.8, 0.0, 0.8), Vec3::Y, 0.0, f32::INFINITY), None, "outside the radius");
    let sphere = AreaShape::Sphere { center: Vec3::new(0.0, 0.0, -5.0), radius: 1.0 };
    assert_eq!(sphere.hit(Vec3::ZERO, -Vec3::Z, 0.0, f32::INFINITY), Some(4.0));
    assert_eq!(sphere.hit(Vec3::ZERO, Vec3::Z, 0.0, f32::INFINITY), None, "behind the ray");
    assert_eq!(sphere.hit(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 0.0, f32::INFINITY), None, "from inside");
    // A tiny sphere far away: the f64 discriminant still finds it.
    let tiny = AreaShape::Sphere { center: Vec3::new(0.0, 0.0, -1e4), radius: 1e-2 };
    let t = tiny.hit(Vec3::new(0.0, 0.005, 0.0), -Vec3::Z, 0.0, f32::INFINITY).expect("hit");
    assert!((t - (1e4 - 0.01 * (0.75f32).sqrt())).abs() < 1e-2);
}

#[test]
fn power_gives_radiance_over_pi_times_area() {
    let disk = AreaShape::Disk { center: Vec3::ZERO, normal: Vec3::Y, radius: 1.0 };
    let l = AreaLight::radiance_for_power(&disk, Rgb::ONE, 100.0);
    assert!((l.x - 100.0 / (PI64 * PI64) as f32).abs() < 1e-5);
    let sphere = AreaShape::Sphere { center: Vec3::ZERO, radius: 2.0 };
    let l = AreaLight::radiance_for_power(&sphere, Rgb::new(1.0, 0.5, 0.0), 16.0 * (PI64 * PI64) as f32);
    assert!((l - Rgb::new(1.0, 0.5, 0.0)).abs().max_element() < 1e-5);
}
