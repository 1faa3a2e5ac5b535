use super::*;
use crate::shading::area_light::stratified;
use crate::shading::area_light::tests::{corner_irradiance, relative};

/// A mesh of the rectangle [x0, x1] × [z0, z1] at height `y`, two triangles.
fn rectangle(x0: f32, x1: f32, z0: f32, z1: f32, y: f32) -> Arc<TriangleMesh> {
    let p = vec![Vec3::new(x0, y, z0), Vec3::new(x1, y, z0), Vec3::new(x1, y, z1), Vec3::new(x0, y, z1)];
    Arc::new(TriangleMesh::new(p, vec![[0, 1, 2], [0, 2, 3]]))
}

fn emitter(mesh: Arc<TriangleMesh>, to_world: Option<Affine3A>) -> Emitter {
    Emitter { mesh, to_world, geom_id: 0, material: 0, emission: Rgb::ONE, textured: false }
}

fn area(t: [Vec3; 3]) -> f32 {
    0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length()
}

/// (1/N) Σ cosθ·weight over N stratified samples from `p` facing `n`: E/L.
fn irradiance_per_radiance(light: &MeshLight, p: Vec3, n: Vec3, count: u32) -> f64 {
    let mut sum = 0.0;
    for i in 0..count {
        if let Some(s) = light.sample(p, stratified(i, count, (0.31, 0.67))) {
            sum += f64::from(s.weight) * f64::from(s.wi.dot(n).max(0.0));
        }
    }
    sum / f64::from(count)
}

#[test]
fn alias_table_gives_each_entry_its_weight() {
    let weights = [1.0, 0.0, 3.0, 0.5, 2.5, 1e-6];
    let table = AliasTable::new(&weights).unwrap();
    let total: f64 = weights.iter().sum();
    let n = 600_000;
    let mut counts = [0usize; 6];
    for k in 0..n {
        let (i, r) = table.sample((k as f32 + 0.5) / n as f32);
        assert!((0.0..1.0).contains(&r), "remapped {r}");
        counts[i] += 1;
    }
    for (i, w) in weights.iter().enumerate() {
        assert!((f64::from(table.pmf(i)) - w / total).abs() < 1e-7);
        let f = counts[i] as f64 / f64::from(n);
        assert!((f - w / total).abs() < 2e-5, "entry {i}: {f} vs {}", w / total);
    }
    assert_eq!(counts[1], 0, "a zero weight is never drawn");
    assert!(AliasTable::new(&[0.0, 0.0]).is_none());
    assert!(AliasTable::new(&[1.0, f64::NAN]).is_none());
    assert!(AliasTable::new(&[]).is_none());
}

#[test]
fn remapped_numbers_stay_uniform_within_a_choice() {
    // Two entries of 1/4 and 3/4: the numbers that pick entry 1 map onto [0, 1) evenly.
    let table = AliasTable::new(&[1.0, 3.0]).unwrap();
    let mut hist = [0usize; 10];
    let n = 100_000;
    for k in 0..n {
        let (i, r) = table.sample((k as f32 + 0.5) / n as f32);
        if i == 1 {
            hist[(r * 10.0) as usize] += 1;
        }
    }
    let expected = 0.75 * n as f64 / 10.0;
    assert!(hist.iter().all(|&h| (h as f64 - expected).abs() < 0.01 * expected), "{hist:?}");
}

#[test]
fn rectangle_mesh_gives_the_form_factor_irradiance() {
    // Facing down above the origin at height h, in two triangles: E/L = 4·corner(a/2, b/2, h).
    for (a, b, h) in [(1.0f32, 1.0f32, 1.0f32), (2.0, 0.5, 0.3), (0.2, 0.2, 5.0)] {
        let mesh = rectangle(-a / 2.0, a / 2.0, -b / 2.0, b / 2.0, h);
        let light = MeshLight::new(vec![emitter(mesh, None)], 4, |_, _, t| area(t)).unwrap();
        let exact = 4.0 * corner_irradiance(f64::from(a) / 2.0, f64::from(b) / 2.0, f64::from(h));
        let e = irradiance_per_radiance(&light, Vec3::ZERO, Vec3::Y, 1 << 16);
        // Area sampling from 65536 stratified points: well under 1% at these sizes.
        assert!(relative(e, exact) < 5e-3, "a {a} b {b} h {h}: {e} vs {exact}");
        assert!((light.power - std::f64::consts::PI * f64::from(a * b)).abs() < 1e-5);
    }
}

#[test]
fn power_weights_choose_the_triangles_and_keep_the_estimate() {
    // The same rectangle split into a bright half and a dim half: drawn 9:1 (by power)
    // or 1:1 (by area), the estimate of Σ Lₑ·E is the same.
    let (bright, dim) = (9.0f32, 1.0f32);
    let halves =
        vec![emitter(rectangle(-1.0, 0.0, -1.0, 1.0, 1.0), None), emitter(rectangle(0.0, 1.0, -1.0, 1.0, 1.0), None)];
    let radiance = |e: u32| if e == 0 { bright } else { dim };
    let estimate = |light: &MeshLight| {
        let n = 1 << 14;
        let mut sum = 0.0;
        let mut first = 0;
        for i in 0..n {
            let Some(s) = light.sample(Vec3::ZERO, stratified(i, n, (0.5, 0.5))) else { continue };
            first += usize::from(s.emitter == 0);
            sum += f64::from(radiance(s.emitter) * s.weight * s.wi.y);
        }
        (sum / f64::from(n), first as f64 / f64::from(n))
    };
    let by_area = MeshLight::new(halves.clone(), 4, |_, _, t| area(t)).unwrap();
    let mut weighted = halves;
    weighted[1].geom_id = 1;
    let by_power = MeshLight::new(weighted, 4, |e, _, t| area(t) * radiance(e.geom_id)).unwrap();
    let (e_area, share_area) = estimate(&by_area);
    let (e_power, share_power) = estimate(&by_power);
    assert!((share_area - 0.5).abs() < 1e-3 && (share_power - 0.9).abs() < 1e-3, "{share_area} {share_power}");
    let exact = 2.0 * (f64::from(bright) + f64::from(dim)) * corner_irradiance(1.0, 1.0, 1.0);
    assert!(relative(e_area, exact) < 5e-3 && relative(e_power, exact) < 5e-3, "{e_area} {e_power} vs {exact}");
}

#[test]
fn instanced_emitters_are_sampled_where_they_are_placed() {
    // The unit rectangle at the origin, placed 2 up and scaled ×2: as the 2×2 rectangle at y = 2.
    let placed =
        Affine3A::from_scale_rotation_translation(Vec3::splat(2.0), glam::Quat::IDENTITY, Vec3::new(0.0, 2.0, 0.0));
    let e = emitter(rectangle(-0.5, 0.5, -0.5, 0.5, 0.0), Some(placed));
    let light = MeshLight::new(vec![e], 4, |_, _, t| area(t)).unwrap();
    let exact = 4.0 * corner_irradiance(1.0, 1.0, 2.0);
    assert!(relative(irradiance_per_radiance(&light, Vec3::ZERO, Vec3::Y, 1 << 14), exact) < 5e-3);
    let s = light.sample(Vec3::ZERO, (0.3, 0.6)).unwrap();
    assert!((s.point.y - 2.0).abs() < 1e-6 && s.ng.y.abs() > 0.999999);
}

#[test]
fn the_target_lies_off_the_triangle_on_the_shading_points_side() {
    let light =
        MeshLight::new(vec![emitter(rectangle(-1e4, 1e4, -1e4, 1e4, 1e3), None)], 4, |_, _, t| area(t)).unwrap();
    for (i, p) in [Vec3::ZERO, Vec3::new(0.0, 2e3, 0.0)].into_iter().enumerate() {
        let s = light.sample(p, (0.37, 0.52)).unwrap();
        let side = (s.target.y - 1e3) * (p.y - 1e3);
        assert!(side > 0.0, "case {i}: target {:?}", s.target);
        assert!((s.target - s.point).length() < 1e-2, "a few ulps of 10⁴");
    }
    // Two-sided: from above and below alike.
    assert!(light.sample(Vec3::new(0.0, 2e3, 0.0), (0.5, 0.5)).is_some());
}

#[test]
fn degenerate_and_powerless_triangles_are_left_out() {
    let mesh = Arc::new(TriangleMesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Z, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0)],
        vec![[0, 1, 2], [0, 1, 3], [0, 1, 4], [0, 9, 1]],
    ));
    let light = MeshLight::new(vec![emitter(mesh.clone(), None)], 0, |_, _, t| area(t)).unwrap();
    assert_eq!(light.triangle_count(), 1, "the NaN, collinear and out-of-range triangles");
    assert_eq!(light.samples, 1, "at least one sample");
    assert_eq!(light.bytes(), BYTES_PER_TRIANGLE);
    assert!(MeshLight::new(vec![emitter(mesh, None)], 4, |_, _, _| 0.0).is_none());
    assert!(light.sample(Vec3::new(0.25, 0.0, 0.25), (0.5, 0.5)).is_none_or(|s| s.weight.is_finite()));
}

/// E/L at the origin, facing `n`, from the polygon `v` above its horizon: Lambert's
/// (1/2)·|Σ Θᵢ·n·(vᵢ × vᵢ₊₁)/|vᵢ × vᵢ₊₁||, Θᵢ the angle between vᵢ and vᵢ₊₁.
fn lambert_polygon(v: &[Vec3], n: Vec3) -> f64 {
    let v: Vec<DVec3> = v.iter().map(|p| p.as_dvec3().normalize()).collect();
    let mut sum = 0.0;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        sum += a.dot(b).clamp(-1.0, 1.0).acos() * n.as_dvec3().dot(a.cross(b).normalize());
    }
    0.5 * sum.abs()
}

#[test]
fn triangles_near_and_far_give_lamberts_polygon_irradiance() {
    // Near and large (sampled by solid angle), tilted, far and small (by area), and
    // nearly edge-on: each against Lambert's closed form, from 16384 stratified samples.
    let cases = [
        [Vec3::new(-2.0, 0.3, -1.0), Vec3::new(3.0, 0.8, -2.0), Vec3::new(0.5, 0.2, 2.5)],
        [Vec3::new(0.2, 1.0, 0.1), Vec3::new(1.5, 2.0, -0.4), Vec3::new(-0.3, 1.6, 1.2)],
        [Vec3::new(10.0, 40.0, 3.0), Vec3::new(10.5, 40.0, 3.0), Vec3::new(10.0, 40.2, 3.4)],
        [Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, -1.0), Vec3::new(0.0, 1.05, 50.0)],
    ];
    for (i, t) in cases.into_iter().enumerate() {
        let mesh = Arc::new(TriangleMesh::new(t.to_vec(), vec![[0, 1, 2]]));
        let light = MeshLight::new(vec![emitter(mesh, None)], 4, |_, _, t| area(t)).unwrap();
        let exact = lambert_polygon(&t, Vec3::Y);
        let e = irradiance_per_radiance(&light, Vec3::ZERO, Vec3::Y, 1 << 14);
        assert!(relative(e, exact) < 2e-3, "case {i}: {e} vs {exact}");
    }
}

#[test]
fn solid_angle_sampling_is_used_near_and_area_sampling_far() {
    let mesh = rectangle(-1.0, 1.0, -1.0, 1.0, 1.0);
    let light = MeshLight::new(vec![emitter(mesh, None)], 4, |_, _, t| area(t)).unwrap();
    // Near: every sample of one triangle weighs Ω/P, the same for all.
    let w: Vec<f32> =
        (0..8).filter_map(|i| light.sample(Vec3::ZERO, (0.01 + 0.06 * i as f32, 0.3))).map(|s| s.weight).collect();
    assert_eq!(w.len(), 8);
    assert!(w.windows(2).all(|p| (p[0] - p[1]).abs() <= 1e-6 * p[0]), "{w:?}");
    // Far (Ω ≈ 4e-8 per triangle): by area, the weights follow cos θₓ/d².
    let far = Vec3::new(0.0, -1e4, 0.0);
    let a = light.sample(far, (0.1, 0.1)).unwrap();
    let b = light.sample(far, (0.4, 0.9)).unwrap();
    let ratio = (a.weight / b.weight) / ((a.wi.y.abs() / a.distance.powi(2)) / (b.wi.y.abs() / b.distance.powi(2)));
    assert!((ratio - 1.0).abs() < 1e-4, "{ratio}");
}

#[test]
fn samples_seen_from_one_point_are_each_drawn_afresh_to_the_bit() {
    // Six triangles (more than a SeenFrom remembers), near and far, one instanced, with
    // a degenerate one among them: a run of samples through one SeenFrom, which sets
    // each triangle up once and forgets the oldest, gives each sample's bits as drawn
    // alone from an empty SeenFrom (MeshLight::sample), and its Nones.
    let placed = Affine3A::from_scale_rotation_translation(
        Vec3::splat(0.5),
        glam::Quat::from_rotation_x(0.3),
        Vec3::new(0.4, 1.5, -0.2),
    );
    let degenerate = Arc::new(TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, 2.0 * Vec3::X], vec![[0, 1, 2]]));
    let emitters = vec![
        emitter(rectangle(-1.0, 1.0, -1.0, 1.0, 1.0), None),
        emitter(rectangle(-0.5, 0.5, -0.5, 0.5, 0.0), Some(placed)),
        emitter(rectangle(30.0, 30.2, 5.0, 5.1, 40.0), None),
        emitter(degenerate, None),
    ];
    let light = MeshLight::new(emitters, 4, |_, _, t| area(t).max(0.05)).unwrap();
    assert_eq!(light.triangle_count(), 6, "the collinear triangle is left out");
    let bits = |s: Option<MeshSample>| {
        s.map(|s| {
            let v = |v: Vec3| v.to_array().map(f32::to_bits);
            (v(s.target), v(s.point), v(s.wi), s.distance.to_bits(), s.weight.to_bits(), s.emitter, s.prim, s.ng)
        })
    };
    let mut rng = crate::geom::SplitMix64(7);
    let (mut somes, mut nones) = (0, 0);
    for p in [Vec3::new(0.1, 0.2, 0.3), Vec3::new(-0.7, 0.9, 0.4), Vec3::new(0.0, 1.0, 0.0), Vec3::new(5.0, -3.0, 2.0)]
    {
        let mut seen = light.seen_from(p);
        for _ in 0..64 {
            let u = (rng.next_f32(), rng.next_f32());
            let (a, b) = (seen.sample(u), light.sample(p, u));
            if a.is_some() {
                somes += 1
            } else {
                nones += 1
            }
            assert_eq!(bits(a), bits(b), "from {p} at {u:?}");
        }
    }
    assert!(somes > 200, "{somes} samples, {nones} without");
    assert!(nones > 0, "a point on the lamp's plane sees some triangles edge-on");
}
