//! Tests of [`super`]: sizes, limits and the geometry estimate.

use std::sync::Arc;

use glam::{Affine3A, Vec2, Vec3};

use super::*;
use crate::geom::{Instance, Sphere, TriangleMesh};
use crate::scene::Surface;

#[test]
fn sizes_parse_with_and_without_units() {
    assert_eq!(parse_size("4096"), Ok(4096 * MIB));
    assert_eq!(parse_size("0.5"), Ok(MIB / 2));
    assert_eq!(parse_size("4 GiB"), Ok(4 * GIB));
    assert_eq!(parse_size("4GiB"), Ok(4 * GIB));
    assert_eq!(parse_size(" 512 mib "), Ok(512 * MIB));
    assert_eq!(parse_size("2g"), Ok(2 * GIB));
    assert_eq!(parse_size("1.5 GB"), Ok(1_500_000_000));
    assert_eq!(parse_size("3 kB"), Ok(3000));
    assert_eq!(parse_size("3 KiB"), Ok(3072));
    assert_eq!(parse_size("1 TiB"), Ok(1 << 40));
    assert_eq!(parse_size("100 B"), Ok(100));
    let unit = "give a number of MiB, or a number with a unit (B, KiB, MiB, GiB, TiB, KB, MB, GB, TB)";
    assert_eq!(parse_size("4 XB"), Err(format!("'4 XB' is not a size: {unit}")));
    assert_eq!(parse_size(""), Err(format!("'' is not a size: {unit}")));
    assert_eq!(parse_size("-1"), Err(format!("'-1' is not a size: {unit}")));
    assert_eq!(parse_size("lots"), Err(format!("'lots' is not a size: {unit}")));
    assert_eq!(parse_size("0"), Err("'0': a size must be at least one byte".into()));
    assert_eq!(parse_size("0.1 B"), Err("'0.1 B': a size must be at least one byte".into()));
    assert_eq!(parse_size("99999999 TiB"), Err("'99999999 TiB': too large (at most 2⁶⁴ bytes)".into()));
}

#[test]
fn bytes_and_counts_display() {
    assert_eq!(Bytes(512).to_string(), "512 B");
    assert_eq!(Bytes(1536).to_string(), "1.5 KiB");
    assert_eq!(Bytes(87 * MIB).to_string(), "87.0 MiB");
    assert_eq!(Bytes(2 * GIB).to_string(), "2.0 GiB");
    // 11500² texels, 16 B each, with the pyramid: 2.63 GiB.
    assert_eq!(Bytes(2_821_280_512).to_string(), "2.6 GiB");
    assert_eq!(Bytes(3 << 40).to_string(), "3.0 TiB");
    assert_eq!(format_count(9999), "9999");
    assert_eq!(format_count(87_000), "87.0k");
    assert_eq!(format_count(87_000_000), "87.0M");
    assert_eq!(format_count(1_234_000_000), "1.2 billion");
}

#[test]
fn limits_default_to_most_of_the_machine() {
    let machine = MachineMemory { physical: Some(24 * GIB), address_space: Some(4_096_000_000), cgroup: None };
    let settings = RenderSettings::default();
    let l = Limits::with_machine(settings.memory_limit, settings.texture_budget, &machine);
    assert_eq!(l.memory, 3_276_800_000);
    assert_eq!(l.memory_source.as_deref(), Some("80% of the 3.8 GiB address-space limit"));
    assert_eq!(l.per_texture, 2 * GIB);
    assert_eq!(l.textures, 3_276_800_000, "the textures' total is at most the memory limit");
    assert_eq!(
        l.memory_phrase(),
        "the memory limit of 3.1 GiB (80% of the 3.8 GiB address-space limit); \
         raise it with --memory-limit or [render] memory_limit"
    );
    // Without ulimit: 80% of the physical memory, and 8 GiB of textures.
    let l = Limits::with_machine(
        settings.memory_limit,
        settings.texture_budget,
        &MachineMemory { address_space: None, ..machine },
    );
    assert_eq!((l.memory, l.textures), (24 * GIB / 5 * 4, 8 * GIB));
    // Nothing known: no limit.
    let l = Limits::with_machine(settings.memory_limit, settings.texture_budget, &MachineMemory::default());
    assert_eq!((l.memory, l.memory_source.as_deref()), (u64::MAX, Some("no limit known")));
}

#[test]
fn settings_raise_the_limits() {
    let machine = MachineMemory { physical: Some(24 * GIB), ..MachineMemory::default() };
    let settings =
        RenderSettings { memory_limit: Some(40 * GIB), texture_budget: Some(12 * GIB), ..Default::default() };
    let l = Limits::with_machine(settings.memory_limit, settings.texture_budget, &machine);
    assert_eq!((l.memory, l.memory_source.as_deref()), (40 * GIB, None));
    assert_eq!((l.per_texture, l.textures), (12 * GIB, 12 * GIB));
    assert_eq!(
        l.memory_phrase(),
        "the memory limit of 40.0 GiB; raise it with --memory-limit or [render] memory_limit"
    );
    // A small texture budget leaves the total at 8 GiB.
    let settings = RenderSettings { texture_budget: Some(64 * MIB), ..settings };
    let l = Limits::with_machine(settings.memory_limit, settings.texture_budget, &machine);
    assert_eq!((l.per_texture, l.textures), (64 * MIB, 8 * GIB));
}

/// A quad (4 vertices, 2 triangles) with normals and one UV set, drawn by 2 instances,
/// and 3 spheres in world space, for the BVH at medium quality.
fn known_scene() -> Scene {
    let quad = TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::ONE, Vec3::Y], vec![[0, 1, 2], [0, 2, 3]]);
    let spheres = vec![Sphere { center: Vec3::ZERO, radius: 1.0 }; 3];
    let surface = Surface { normals: Some(vec![Vec3::Z; 4]), uvs: vec![vec![Vec2::ZERO; 4]], ..Surface::default() };
    let instances =
        [Vec3::ZERO, Vec3::X * 3.0].map(|t| Instance::new(0, Affine3A::from_translation(t)).unwrap()).to_vec();
    Scene {
        shapes: vec![Shape::Triangles(Arc::new(quad)), Shape::Spheres(Arc::new(spheres))],
        surfaces: vec![surface, Surface::default()],
        instances,
        settings: RenderSettings { accel: Some(Backend::Bvh), ..RenderSettings::default() },
        ..Scene::default()
    }
}

#[test]
fn the_geometry_estimate_counts_every_array() {
    let e = Estimate::of_geometry(&known_scene());
    let instance = size_of::<Instance>() as u64;
    // Positions 4·12, indices 2·12, normals 4·12, UVs 4·8, spheres 3·16, instances.
    assert_eq!(e.geometry, 48 + 24 + 48 + 32 + 48 + 2 * instance);
    // 5 primitives at 220 B (BVH, medium) and 2 instances at 512 B.
    assert_eq!(e.accel, 5 * 220 + 2 * 512);
    assert_eq!((e.triangles, e.spheres, e.instances, e.drawn), (2, 3, 2, 2 * 2 + 3));
    assert_eq!((e.textures, e.film), (0, 0));
    assert_eq!(e.total(), e.geometry + e.accel);
    assert_eq!(Estimate::film_bytes(640, 480), 640 * 480 * 24);
    // Embree at high quality: 192 B per primitive, 1100 per instance.
    let mut s = known_scene();
    (s.settings.accel, s.settings.quality) = (Some(Backend::Embree), BuildQuality::High);
    assert_eq!(Estimate::of_geometry(&s).accel, 5 * 192 + 2 * 1100);
    s.settings.accel = Some(Backend::Bvh);
    assert_eq!(Estimate::of_geometry(&s).accel, 5 * 330 + 2 * 512);
}

#[test]
fn over_the_limit_says_what_and_how_much() {
    let e = Estimate {
        triangles: 87_000,
        instances: 1000,
        drawn: 87_000_000,
        geometry: 300 * MIB,
        accel: 3 * GIB,
        textures: 512 * MIB,
        film: 24 * MIB,
        ..Estimate::default()
    };
    let limits = Limits {
        memory: 3 * GIB,
        memory_source: Some("80% of the 3.8 GiB address-space limit".into()),
        per_texture: 0,
        textures: 0,
    };
    assert_eq!(
        e.over(&limits).unwrap(),
        "needs about 3.8 GiB (87.0k triangles in 1000 instances, 87.0M drawn: 3.3 GiB of geometry and \
         acceleration structure, 512.0 MiB of textures, 24.0 MiB of image), over the memory limit of 3.0 GiB \
         (80% of the 3.8 GiB address-space limit); raise it with --memory-limit or [render] memory_limit"
    );
    assert_eq!(e.over(&Limits { memory: e.total(), ..limits.clone() }), None, "at the limit is within it");
    let spheres = Estimate { spheres: 12, geometry: 4 * GIB, ..Estimate::default() };
    assert!(spheres.over(&limits).unwrap().starts_with("needs about 4.0 GiB (12 spheres: 4.0 GiB of geometry"));
}
