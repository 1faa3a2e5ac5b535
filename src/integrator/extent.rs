//! What f32 ray tracing can render: a scene whose coordinates Embree would abort on,
//! or whose ray–triangle arithmetic would overflow, is refused before the build,
//! with the file, the extent and the limit. The limits hold for both backends (our
//! BVH accepts exactly the rays Embree does, [`crate::geom::MAX_COORDINATE`]).
//!
//! * Ray origins from the camera (the eye; an orthographic camera's image corners)
//!   lie within ±[`MAX_COORDINATE`] (1.844·10¹⁸, Embree's `FLT_LARGE`), or Embree
//!   asserts. Camera rays have unit directions.
//! * Geometry lies within ±[`MAX_GEOMETRY`] = `MAX_COORDINATE`/4 (4.6·10¹⁷), so that
//!   hit points, their offset origins (a few ulps away) and the vectors between two
//!   points of the scene (up to 2·`MAX_GEOMETRY`) stay inside ±`MAX_COORDINATE`, and
//!   squared distances (at most 3·(2·4.6·10¹⁷)² ≈ 2.5·10³⁶) stay finite.
//! * A ray–triangle test multiplies a squared edge by a distance: in Woop et al.'s
//!   watertight test, T = U·A_z + V·B_z + W·C_z with |U|, |V|, |W| ≤ 8·edge² and
//!   |A_z| ≤ √3·distance, so about 42·edge²·distance (Embree's Plücker test forms
//!   similar products). With edges up to the diagonal D of the geometry's bounds and
//!   distances up to R, the larger of D and the camera's farthest distance to the
//!   geometry, [`PRODUCT_FACTOR`]·D²·R must stay below f32's largest value. Beyond it
//!   t overflows: measured on a quad framed by the default camera, both backends
//!   still hit at ±10¹² and lose it at ±10¹³ (Embree reporting t = ∞, our BVH a miss);
//!   the bound refuses such a quad from about ±4.8·10¹¹.
//! * Instances carry rays into their own spaces, where Embree checks them again: the
//!   ray origins (camera and geometry) must stay within ±`MAX_COORDINATE` there too
//!   ([`ObjectRange`]; a node scaled by 2·10⁻¹³ seen from 10⁶ would abort).

use glam::Vec3;

use crate::accel::object_range::ObjectRange;
use crate::geom::{Aabb, MAX_COORDINATE};
use crate::scene::{Camera, Projection, Scene};

use crate::{Error, Result};

/// The largest coordinate geometry may have: a quarter of [`MAX_COORDINATE`].
pub const MAX_GEOMETRY: f32 = MAX_COORDINATE / 4.0;

/// The margin on the products of a ray–triangle test: `PRODUCT_FACTOR`·D²·R ≤ f32::MAX
/// (42 for the watertight test's largest term, rounded up).
pub const PRODUCT_FACTOR: f64 = 64.0;

/// [`check`] with the camera the render uses
/// ([`crate::scene::defaults::render_camera`]).
///
/// # Errors
/// As [`check`].
pub fn check_scene(scene: &Scene) -> Result<()> {
    check(scene, &crate::scene::defaults::render_camera(scene))
}

/// Checks that `scene`, seen through `camera` (its own or the default one), can be
/// rendered in f32 (see the module's notes).
///
/// # Errors
/// [`Error::Invalid`] naming the scene's file (or "the scene"), the extent and the limit.
pub fn check(scene: &Scene, camera: &Camera) -> Result<()> {
    let name = scene.source.as_ref().map_or_else(|| "the scene".to_string(), |p| p.display().to_string());
    let fail = |what: String| Err(Error::Invalid(format!("{name}: {what}")));
    let default = if scene.camera.is_none() { "default " } else { "" };
    let bounds = scene.bounds();
    let finite = bounds.min.is_finite() && bounds.max.is_finite();
    if !bounds.is_empty() && !finite {
        return fail("the scene's extent is not finite in f32 (its coordinates overflow once placed)".into());
    }
    let reach = if bounds.is_empty() { 0.0 } else { bounds.min.abs().max(bounds.max.abs()).max_element() };
    if reach > MAX_GEOMETRY {
        return fail(format!(
            "the scene's extent reaches ±{}, beyond ±{}, the largest snell renders \
             (a quarter of ±{}, the largest coordinate Embree accepts)",
            num(reach),
            num(MAX_GEOMETRY),
            num(MAX_COORDINATE)
        ));
    }
    let origins = camera_origins(camera, scene.settings.width, scene.settings.height);
    if let Some(o) = origins.iter().find(|o| !o.is_finite()) {
        return fail(format!(
            "the {default}camera's position {} is not finite (the scene's extent ±{})",
            point(o.as_dvec3() + scene.origin),
            num(reach)
        ));
    }
    if !bounds.is_empty() {
        check_products(&bounds, reach, &origins, scene.camera.is_some()).or_else(fail)?;
    }
    let far = origins.iter().map(|o| o.abs().max_element()).fold(0.0f32, f32::max);
    if far > MAX_COORDINATE {
        let eye = origins[0];
        return fail(format!(
            "the scene's extent is ±{} and its {default}camera sits at {}, {} from the origin, \
             beyond ±{}, the largest coordinate Embree accepts",
            num(reach),
            point(eye.as_dvec3() + scene.origin),
            num((eye.as_dvec3() + scene.origin).length()),
            num(MAX_COORDINATE)
        ));
    }
    // Rays start at the camera or on the geometry (a hair off it, hence the margin);
    // each instance carries them into its own space, where Embree checks them again.
    let start = f64::from(reach.max(far)) * (1.0 + 1.0 / 1024.0);
    if let Some(range) = ObjectRange::of(&scene.instances)
        && !range.admits_points(start)
    {
        return fail(format!(
            "the scene's extent ±{} (with its camera) reaches ±{} in the space of an instance that scales \
             by up to {}, beyond ±{}, the largest coordinate Embree accepts",
            num(reach.max(far)),
            num(range.carries(start)),
            num(range.scale()),
            num(MAX_COORDINATE)
        ));
    }
    Ok(())
}

/// `PRODUCT_FACTOR`·D²·R ≤ f32::MAX for the bounds' diagonal D and the largest
/// distance R from a ray origin (the camera's, or a point of the scene) to the
/// geometry; else what is wrong. A camera of the scene's own, far beyond the scene's
/// size, is named as the cause; otherwise the extent is.
fn check_products(bounds: &Aabb, reach: f32, origins: &[Vec3], own_camera: bool) -> std::result::Result<(), String> {
    let diagonal = f64::from(bounds.max.x - bounds.min.x)
        .hypot(f64::from(bounds.max.y - bounds.min.y))
        .hypot(f64::from(bounds.max.z - bounds.min.z));
    let camera_distance = origins.iter().map(|&o| farthest_corner(bounds, o)).fold(0.0, f64::max);
    let distance = diagonal.max(camera_distance);
    let product = PRODUCT_FACTOR * diagonal * diagonal * distance;
    if product <= f64::from(f32::MAX) {
        return Ok(());
    }
    // The same scene and camera scaled by s fit when s³ times the product fits.
    let fits = f64::from(reach) * (f64::from(f32::MAX) / product).cbrt();
    if own_camera && camera_distance > 8.0 * diagonal {
        let most = f64::from(f32::MAX) / (PRODUCT_FACTOR * diagonal * diagonal);
        Err(format!(
            "the scene's extent is ±{} and its camera sits {} from its far side: f32 ray–triangle tests \
             overflow beyond {} at this extent (or, from there, beyond an extent of ±{})",
            num(reach),
            num(camera_distance),
            num(most),
            num(fits)
        ))
    } else {
        Err(format!(
            "the scene's extent ±{} is too large for f32 ray–triangle tests (squared edge × distance \
             overflows): at most ±{} for a scene of this shape and camera",
            num(reach),
            num(fits)
        ))
    }
}

/// `x` for a message: plainly between 10⁻³ and 10⁶, else as `2.0e18`.
fn num(x: impl Into<f64>) -> String {
    let x: f64 = x.into();
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) { format!("{}", x as f32) } else { format!("{x:.1e}") }
}

/// `p` (in the user's coordinates: the scene's plus [`Scene::origin`]) for a message,
/// as `(0, 2, 2.0e18)`.
fn point(p: glam::DVec3) -> String {
    format!("({}, {}, {})", num(p.x), num(p.y), num(p.z))
}

/// The camera rays' origins: the eye, or an orthographic camera's image corners.
fn camera_origins(camera: &Camera, width: u32, height: u32) -> Vec<Vec3> {
    let m = camera.to_world;
    match camera.projection {
        Projection::Perspective { .. } => vec![m.transform_point3(Vec3::ZERO)],
        Projection::Orthographic { half_width, half_height } => {
            let hy = half_height.unwrap_or(half_width * height.max(1) as f32 / width.max(1) as f32);
            let corners = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)];
            let mut v = vec![m.transform_point3(Vec3::ZERO)];
            v.extend(corners.iter().map(|&(x, y)| m.transform_point3(Vec3::new(x * half_width, y * hy, 0.0))));
            v
        }
    }
}

/// The distance from `o` to the farthest corner of `b`, in f64 (no overflow).
fn farthest_corner(b: &Aabb, o: Vec3) -> f64 {
    let (o, lo, hi) = (o.as_dvec3(), b.min.as_dvec3(), b.max.as_dvec3());
    ((o - lo).abs().max((o - hi).abs())).length()
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::sync::Arc;

    use super::*;
    use crate::geom::{Shape, TriangleMesh};
    use crate::scene::defaults::framing_camera;

    /// A square of half size `s` in z = 0, from `file`, framed by the default camera.
    fn quad(s: f32) -> (Scene, Camera) {
        let p = [Vec3::new(-s, -s, 0.0), Vec3::new(s, -s, 0.0), Vec3::new(s, s, 0.0), Vec3::new(-s, s, 0.0)];
        let mesh = TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]]);
        let scene = Scene {
            shapes: vec![Shape::Triangles(Arc::new(mesh))],
            source: Some(PathBuf::from("dir/m.obj")),
            ..Scene::default()
        };
        let r = 0.5 * scene.bounds().extent().length();
        (scene, framing_camera(Vec3::ZERO, r, 1.0))
    }

    fn error(s: &Scene, c: &Camera) -> String {
        check(s, c).unwrap_err().to_string()
    }

    #[test]
    fn ordinary_scenes_pass() {
        for s in [1e-20, 1e-3, 1.0, 1e6, 1e9, 1e11] {
            let (scene, camera) = quad(s);
            assert!(check(&scene, &camera).is_ok(), "±{s:e}: {:?}", check(&scene, &camera));
        }
        assert!(check(&Scene::default(), &framing_camera(Vec3::ZERO, 1.0, 1.0)).is_ok(), "an empty scene");
    }

    #[test]
    fn huge_scenes_are_refused_with_their_extent() {
        let e = error(&quad(1e13).0, &quad(1e13).1);
        assert!(e.starts_with("dir/m.obj: the scene's extent ±1.0e13 is too large for f32"), "{e}");
        // 1e20 and 3e38 are finite, but beyond what can be rendered.
        for s in [5e17, 1e20, 3e38] {
            let (scene, camera) = quad(s);
            let e = error(&scene, &camera);
            assert!(e.starts_with("dir/m.obj: the scene's extent reaches ±"), "{e}");
            assert!(e.contains("beyond ±4.6e17"), "{e}");
        }
    }

    #[test]
    fn instances_that_scale_rays_beyond_embrees_range_are_refused() {
        let (mut scene, camera) = quad(1e6);
        let tiny = crate::geom::Instance::new(0, glam::Affine3A::from_scale(Vec3::splat(2e-13))).unwrap();
        scene.instances = vec![tiny];
        let e = error(&scene, &camera);
        assert!(e.contains("in the space of an instance that scales by up to 5.0e12"), "{e}");
        assert!(e.contains("beyond ±1.8e18, the largest coordinate Embree accepts"), "{e}");
        scene.instances = vec![crate::geom::Instance::new(0, glam::Affine3A::from_scale(Vec3::splat(0.5))).unwrap()];
        assert!(check(&scene, &camera).is_ok());
    }

    #[test]
    fn far_cameras_are_refused() {
        let (scene, _) = quad(1.0);
        let mut far = Camera::look_at(Vec3::new(0.0, 0.0, 2e18), Vec3::ZERO, Vec3::Y, 40.0);
        let mut scene = Scene { camera: Some(far.clone()), ..scene };
        let e = error(&scene, &far);
        assert!(e.contains("extent is ±1 and its camera sits at (0, 0, 2.0e18), 2.0e18 from the origin"), "{e}");
        assert!(e.contains("beyond ±1.8e18, the largest coordinate Embree accepts"), "{e}");
        // Within Embree's range, but too far for this scene's size: the products overflow.
        let (big, _) = quad(1e11);
        far.to_world.w_axis.z = 1e17;
        scene.shapes = big.shapes;
        let e = error(&scene, &far);
        assert!(e.contains("its camera sits 1.0e17 from its far side"), "{e}");
        // An orthographic camera's rays start across its image.
        let (scene, _) = quad(1.0);
        let mut ortho = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0);
        ortho.projection = Projection::Orthographic { half_width: 1.9e18, half_height: None };
        assert!(error(&scene, &ortho).contains("largest coordinate Embree accepts"));
    }
}
