//! The memory a render will take, estimated before any of it is spent:
//! [`crate::scene::budget::Estimate`] of the scene's geometry and accelerator, plus the
//! image and the decoded textures (from their headers, [`TextureSet::plan`]), checked
//! against the limits of [`crate::scene::budget`]. [`super::render`] checks before it
//! builds the accelerator, so library users are protected as the command line is.

use crate::scene::Scene;
use crate::scene::budget::{Estimate, Limits, scene_error};
use crate::shading::texture::TextureSet;
use crate::{Error, Result};

/// What rendering `scene` will take, under `limits` (which the textures are checked
/// against one by one and together).
///
/// # Errors
/// [`Error::Load`] for a texture that cannot be read, whose header is broken, or that
/// is over its budget, naming the scene's file and then the image's.
pub fn estimate(scene: &Scene, limits: &Limits) -> Result<Estimate> {
    let s = &scene.settings;
    let mut e = Estimate::of_geometry(scene);
    // The mesh light's tables, per emitting triangle.
    let emitting: u64 = crate::scene::emitters(scene).iter().map(|m| m.mesh.len() as u64).sum();
    e.geometry += emitting * crate::shading::mesh_light::BYTES_PER_TRIANGLE;
    e.film = Estimate::film_bytes(s.width, s.height);
    let images = TextureSet::plan(&scene.materials, limits).map_err(|e| in_scene(scene, e))?;
    e.textures = images.iter().map(|i| i.bytes).sum();
    if let Some(env) = &scene.environment {
        e.textures += crate::shading::environment::planned_bytes(env, limits).map_err(|e| in_scene(scene, e))?;
    }
    Ok(e)
}

/// `e` (about a file the scene uses) prefixed by the scene's file, so that the message
/// names both: "scene.toml: wood.png: texture ...".
fn in_scene(scene: &Scene, e: Error) -> Error {
    match (&scene.source, e) {
        (Some(source), Error::Load { path, message }) if path != *source => {
            Error::load(source, format!("{}: {message}", path.display()))
        }
        (_, e) => e,
    }
}

/// Checks that rendering `scene` fits the limits of its settings on this machine, and
/// returns the estimate.
///
/// # Errors
/// As [`estimate`]; and when the whole is over the memory limit, [`Error::Load`]
/// naming the scene's file ([`Error::Invalid`] for a scene without one): "the scene
/// needs about 5.2 GiB (87.0M triangles: ...), over the memory limit of 3.0 GiB (80% of
/// the 3.8 GiB address-space limit); raise it with --memory-limit or `[render]`
/// memory_limit".
pub fn check(scene: &Scene) -> Result<Estimate> {
    let limits = scene.settings.limits();
    let e = estimate(scene, &limits)?;
    match e.over(&limits) {
        None => Ok(e),
        Some(why) => Err(scene_error(scene, format!("the scene {why}"))),
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::accel::Backend;
    use crate::geom::{Shape, TriangleMesh};
    use crate::scene::RenderSettings;
    use crate::scene::budget::MachineMemory;

    /// One triangle (3 vertices) at 100×50 pixels, for the BVH.
    fn triangle() -> Scene {
        let mesh = TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        Scene {
            shapes: vec![Shape::Triangles(Arc::new(mesh))],
            settings: RenderSettings { width: 100, height: 50, accel: Some(Backend::Bvh), ..Default::default() },
            source: Some("tri.toml".into()),
            ..Scene::default()
        }
    }

    #[test]
    fn the_estimate_adds_the_image() {
        let s = triangle();
        let limits =
            Limits::with_machine(s.settings.memory_limit, s.settings.texture_budget, &MachineMemory::default());
        let e = estimate(&s, &limits).unwrap();
        // 3·12 + 12 B of mesh, 220 B of BVH, 100·50·24 B of image.
        assert_eq!((e.geometry, e.accel, e.film, e.textures), (48, 220, 120_000, 0));
        assert_eq!(e.total(), 120_268);
    }

    #[test]
    fn over_the_limit_names_the_scene_file() {
        let mut s = triangle();
        s.settings.memory_limit = Some(100_000);
        assert_eq!(
            check(&s).unwrap_err().to_string(),
            "tri.toml: the scene needs about 117.4 KiB (1 triangle: 268 B of geometry and acceleration \
             structure, 117.2 KiB of image), over the memory limit of 97.7 KiB; raise it with --memory-limit or \
             [render] memory_limit"
        );
        s.settings.memory_limit = Some(120_268);
        assert_eq!(check(&s).unwrap().total(), 120_268);
        s.source = None;
        s.settings.memory_limit = Some(1000);
        assert!(matches!(check(&s), Err(Error::Invalid(m)) if m.starts_with("the scene needs about")));
    }
}
