//! Watertightness: rays from inside a closed mesh, aimed exactly at its vertices and
//! at its edges' midpoints, must all hit. Our BVH must lose none; Embree's losses are
//! reported with and without `RTC_SCENE_FLAG_ROBUST`.

use std::sync::Arc;

use glam::Vec3;
use snell::accel::Accel;
use snell::geom::Ray;
use snell::geom::shape::generate;
use snell::geom::{Shape, TriangleMesh};

use crate::util;

fn aimed_rays(mesh: &TriangleMesh, origin: Vec3) -> Vec<Ray> {
    let mut targets: Vec<Vec3> = mesh.positions.clone();
    for t in &mesh.indices {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if a < b {
                targets.push(0.5 * (mesh.positions[a] + mesh.positions[b]));
            }
        }
    }
    targets.into_iter().map(|p| Ray::new(origin, p - origin)).collect()
}

fn escapes(accel: &dyn Accel, rays: &[Ray]) -> usize {
    util::on_render_threads(|| {
        use rayon::prelude::*;
        rays.par_iter().filter(|r| accel.intersect(r).is_none()).count()
    })
}

fn check(name: &str, mesh: TriangleMesh, origins: &[Vec3]) {
    let shapes = [Shape::Triangles(Arc::new(mesh.clone()))];
    for &robust in &[true, false] {
        let backends = util::backends(&shapes, robust);
        for &origin in origins {
            let rays = aimed_rays(&mesh, origin);
            for accel in &backends {
                let lost = escapes(accel.as_ref(), &rays);
                let backend = accel.info().backend;
                eprintln!("{name}: {backend} (robust {robust}) from {origin}: {lost} of {} rays escaped", rays.len());
                if backend == snell::accel::Backend::Bvh {
                    assert_eq!(lost, 0, "{name}: our BVH let rays escape from {origin}");
                }
            }
        }
    }
}

#[test]
fn icosphere() {
    let origins = [Vec3::ZERO, Vec3::new(0.123, -0.31, 0.2), Vec3::new(0.9, 0.0, 0.0)];
    check("icosphere", generate::icosphere(Vec3::ZERO, 1.0, 5), &origins);
}

#[test]
fn icosphere_far_from_origin() {
    let c = Vec3::new(1e5, -3e4, 2e5);
    let origins = [c, c + Vec3::new(10.0, 3.0, -7.0)];
    check("far icosphere", generate::icosphere(c, 100.0, 4), &origins);
}
