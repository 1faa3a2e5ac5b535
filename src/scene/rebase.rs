//! Camera-relative coordinates: the scene's f32 positions centred on the camera.
//!
//! An f32 keeps 24 bits of each coordinate, so a point 10⁴ units from the origin is
//! stored to within 2⁻¹¹ ≈ 5·10⁻⁴, and at 10⁶ to within 1/32. Everything the render
//! computes from such coordinates (camera rays, hit points, the robust offset of
//! [`crate::geom::offset`], which is a number of ulps of each coordinate) inherits that
//! spacing, however small the scene is. Centred on the camera, the spacing is that of
//! each point's distance from the viewer instead: fine where the picture is, and coarse
//! only far away, where a pixel covers more than the rounding.
//!
//! A [`Scene`] keeps its positions relative to [`Scene::origin`], a point in the user's
//! own coordinates held in f64. [`Scene::rebase`] moves that origin: each position p
//! becomes p + (old − new), added in f64 (exactly, for any two origins within 2²⁹ of
//! each other's scale) and rounded to f32 once. Loaders that read coordinates in f64 can store
//! them relative to an origin near the content, so that a model placed 10⁶ from the
//! origin by a transform keeps the precision of its own vertices;
//! [`Scene::camera_relative`] then moves the origin to the camera before the build.
//!
//! What the user sees stays in their own coordinates: 3D procedural textures of
//! world-space shapes are evaluated at p + origin ([`Scene::tex_point`]), and the
//! render's statistics name the origin in user coordinates.

use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::settings::CameraRelative;
use super::{Scene, Shape};
use crate::geom::{Aabb, Instance};
use crate::shading::light::Light;

/// Loaders store a model relative to its own place (the TOML camera's eye, a glTF
/// model's first mesh node) when that place is more than this many times farther from
/// the file's origin than the model reaches from it. Below, storing it in the file's
/// coordinates loses under 6 bits of its own precision (2⁻¹⁸ of its size, far below a
/// pixel), and files near their origin keep their coordinates bit for bit.
pub const FAR_RATIO: f64 = 64.0;

/// How [`Scene::camera_relative`] moved a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rebased {
    /// The new origin, in the user's coordinates.
    pub origin: DVec3,
    /// The largest coordinate of the scene and its camera before and after (NaN for
    /// `off`, which is not chosen by them).
    pub reach: (f64, f64),
}

impl Scene {
    /// Where the scene's coordinates are centred, one line for the render's
    /// statistics (empty at the user's origin).
    #[must_use]
    pub fn frame_note(&self) -> String {
        let o = self.origin;
        if o == DVec3::ZERO {
            return String::new();
        }
        let at = format!("({}, {}, {})", o.x as f32, o.y as f32, o.z as f32);
        if self.eye() == Vec3::ZERO {
            format!("camera-relative: coordinates centred on the camera, at {at}")
        } else {
            format!("coordinates centred on {at}")
        }
    }

    /// The position of the camera the render uses (its own or the default framing
    /// one), in the scene's coordinates.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        super::defaults::render_camera(self).to_world.w_axis.truncate()
    }

    /// Moves the scene's origin to `to` (in the user's coordinates): every world-space
    /// position becomes p + (origin − to) ([`Scene::shift`]), and the scene stays where
    /// it is in the user's coordinates.
    pub fn rebase(&mut self, to: DVec3) {
        self.shift(self.origin - to);
        self.origin = to;
    }

    /// Moves the scene by `d` in its own coordinates: every world-space position
    /// (vertices of shapes that are not prototypes, sphere centres, instance
    /// translations, lights, the camera and every listed one) becomes p + d, added in
    /// f64 and rounded to f32 once. Directions, normals and prototypes in object space
    /// do not change.
    pub fn shift(&mut self, d: DVec3) {
        if d == DVec3::ZERO {
            return;
        }
        let moved = |p: Vec3| (p.as_dvec3() + d).as_vec3();
        let prototype = self.prototypes();
        for (shape, _) in self.shapes.iter_mut().zip(prototype).filter(|(_, p)| !*p) {
            match shape {
                Shape::Triangles(m) => Arc::make_mut(m).positions.iter_mut().for_each(|p| *p = moved(*p)),
                Shape::Spheres(s) => Arc::make_mut(s).iter_mut().for_each(|s| s.center = moved(s.center)),
            }
        }
        for instance in &mut self.instances {
            let mut m = instance.to_world();
            // A translation moved beyond f32 is kept at ±f32::MAX, so that the extent
            // check refuses the scene instead of rendering it misplaced.
            let t = moved(m.translation.into());
            m.translation = Vec3::select(t.is_finite_mask(), t, t.signum() * f32::MAX).into();
            // The linear part is unchanged, so the transform stays invertible.
            if let Some(i) = Instance::new(instance.shape(), m) {
                *instance = i;
            }
        }
        for light in &mut self.lights {
            match light {
                Light::Point { position, .. } | Light::Spot { position, .. } => *position = moved(*position),
                Light::Directional { .. } => {}
                Light::Area(a) => a.shape = a.shape.moved(moved),
            }
        }
        for c in self.camera.iter_mut().chain(self.cameras.iter_mut().map(|c| &mut c.camera)) {
            let eye = moved(c.to_world.w_axis.truncate());
            c.to_world.w_axis = eye.extend(1.0);
        }
    }

    /// Rebases the scene on its camera as `settings.camera_relative` asks
    /// ([`CameraRelative`]): `on` always, `auto` when that at least halves the largest
    /// coordinate of the scene and camera (so a scene near its origin keeps its bits),
    /// `off` never (and a scene stored relative to another origin goes back to the
    /// user's coordinates). Returns what was done, `None` when nothing moved.
    pub fn camera_relative(&mut self) -> Option<Rebased> {
        let (to, reach) = self.camera_relative_plan()?;
        self.rebase(to);
        Some(Rebased { origin: to, reach })
    }

    /// Where [`Scene::camera_relative`] would move the origin, if anywhere.
    #[must_use]
    pub fn camera_relative_target(&self) -> Option<DVec3> {
        self.camera_relative_plan().map(|(to, _)| to)
    }

    /// The new origin and the largest coordinate before and after.
    fn camera_relative_plan(&self) -> Option<(DVec3, (f64, f64))> {
        let mode = self.settings.camera_relative;
        if mode == CameraRelative::Off {
            return (self.origin != DVec3::ZERO).then_some((DVec3::ZERO, (f64::NAN, f64::NAN)));
        }
        let eye = self.eye();
        if !eye.is_finite() || eye == Vec3::ZERO {
            return None;
        }
        let b = self.coarse_bounds();
        let reach = (reach(&b, eye, Vec3::ZERO), reach(&b, eye, eye));
        let gains = reach.0 > 2.0 * reach.1;
        (mode == CameraRelative::On || gains).then(|| (self.origin + eye.as_dvec3(), reach))
    }

    /// Bounds of the world-space shapes' finite vertices and of the instances' boxes
    /// (coarser than [`Scene::bounds`], which takes only the vertices of valid
    /// triangles and transforms each instance's, and much cheaper: one pass over the
    /// positions, each shape's once).
    fn coarse_bounds(&self) -> Aabb {
        let own: Vec<Aabb> = self
            .shapes
            .iter()
            .map(|s| match s {
                Shape::Triangles(m) => {
                    m.positions.iter().filter(|p| p.is_finite()).fold(Aabb::EMPTY, |b, p| b.grow(*p))
                }
                s @ Shape::Spheres(_) => s.bounds(),
            })
            .collect();
        let prototype = self.prototypes();
        let world = own.iter().zip(&prototype).filter(|(_, p)| !**p).map(|(b, _)| *b);
        let placed = self.instances.iter().filter_map(|i| own.get(i.shape() as usize).map(|b| i.world_bounds(*b)));
        world.chain(placed).fold(Aabb::EMPTY, Aabb::union)
    }
}

/// The largest coordinate of the bounds `b` and the camera at `eye`, measured from
/// `from` (∞ when the bounds are not finite).
fn reach(b: &Aabb, eye: Vec3, from: Vec3) -> f64 {
    let from = from.as_dvec3();
    let eye = (eye.as_dvec3() - from).abs().max_element();
    if b.is_empty() {
        return eye;
    }
    if !(b.min.is_finite() && b.max.is_finite()) {
        return f64::INFINITY;
    }
    let corners = (b.min.as_dvec3() - from).abs().max((b.max.as_dvec3() - from).abs());
    corners.max_element().max(eye)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::{baked, placed, showcase};

    fn eye(s: &Scene) -> Vec3 {
        s.camera.as_ref().unwrap().to_world.w_axis.truncate()
    }

    #[test]
    fn auto_keeps_a_scene_near_its_origin_and_rebases_a_far_one() {
        let mut s = showcase();
        assert_eq!(s.camera_relative_target(), None, "the showcase spans its origin");
        assert!(s.camera_relative().is_none());
        let t = DVec3::new(1e4, -3e6, 0.0);
        let mut far = baked(showcase(), t);
        let to = far.camera_relative_target().expect("far from its origin");
        assert_eq!(to, eye(&far).as_dvec3());
        let r = far.camera_relative().unwrap();
        assert_eq!(r.origin, to);
        assert!(r.reach.0 > 3e6 && r.reach.1 < 100.0, "{:?}", r.reach);
        assert_eq!(eye(&far), Vec3::ZERO);
        assert!(far.camera_relative().is_none(), "a second call does nothing");
        // The camera's f32 position at −3·10⁶ (spacing ¼) is now the exact origin:
        // every position is its f32 value minus the eye, exact in f64 and rounded once.
        let (Shape::Triangles(a), Shape::Triangles(b)) = (&far.shapes[0], &baked(showcase(), t).shapes[0]) else {
            panic!("a floor")
        };
        for (p, q) in a.positions.iter().zip(&b.positions) {
            assert_eq!(*p, (q.as_dvec3() - to).as_vec3());
        }
        s.settings.camera_relative = CameraRelative::On;
        assert_eq!(s.camera_relative_target(), Some(eye(&s).as_dvec3()), "on rebases any scene");
    }

    #[test]
    fn a_placed_scene_keeps_its_coordinates_and_off_brings_it_back() {
        let t = DVec3::splat(1e6);
        let mut p = placed(showcase(), t);
        assert_eq!(p.camera_relative_target(), None, "already centred on its content");
        p.settings.camera_relative = CameraRelative::Off;
        assert_eq!(p.camera_relative_target(), Some(DVec3::ZERO));
        p.camera_relative();
        let b = baked(showcase(), t);
        assert_eq!(p.origin, DVec3::ZERO);
        assert_eq!(eye(&p), eye(&b));
        assert_eq!(p.lights, b.lights);
        assert_eq!(p.bounds(), b.bounds());
    }

    #[test]
    fn rebasing_moves_lights_instances_and_spheres_but_not_prototypes() {
        use glam::Affine3A;
        let mut s = showcase();
        let mesh = s.shapes[0].clone();
        s.shapes.push(mesh);
        s.surfaces.push(s.surfaces[0].clone());
        let proto = (s.shapes.len() - 1) as u32;
        let at = Vec3::new(5.0, 0.0, 0.0);
        s.instances.push(
            Instance::new(
                proto,
                Affine3A::from_scale_rotation_translation(Vec3::splat(2.0), glam::Quat::from_rotation_y(0.3), at),
            )
            .unwrap(),
        );
        let before = s.clone();
        let to = DVec3::new(1.0, 2.0, 3.0);
        s.rebase(to);
        let shift = -to.as_vec3();
        assert_eq!(s.origin, to);
        assert_eq!(s.instances[0].to_world().translation, (at + shift).into());
        assert_eq!(s.instances[0].to_world().matrix3, before.instances[0].to_world().matrix3);
        let (Shape::Triangles(a), Shape::Triangles(b)) = (&s.shapes[proto as usize], &before.shapes[proto as usize])
        else {
            panic!("meshes")
        };
        assert_eq!(a.positions, b.positions, "a prototype stays in object space");
        let (Shape::Spheres(a), Shape::Spheres(b)) = (&s.shapes[2], &before.shapes[2]) else { panic!("the glass") };
        assert_eq!(a[0].center, b[0].center + shift);
        assert_eq!(a[0].radius, b[0].radius);
        let (Light::Point { position: p, .. }, Light::Point { position: q, .. }) = (&s.lights[0], &before.lights[0])
        else {
            panic!("point lights")
        };
        assert_eq!(*p, *q + shift);
        assert_eq!(eye(&s), eye(&before) + shift);
        s.rebase(DVec3::ZERO);
        assert_eq!(eye(&s), eye(&before), "back, exactly for these small values");
    }

    #[test]
    fn textures_in_object_space_see_the_users_coordinates() {
        use crate::geom::shape::Hit;
        use crate::geom::{Ray, Sphere};
        // A unit sphere at the scene's origin, which is 100 along x in the user's
        // coordinates: the hit at its +x pole is at x = 101 for a 3D texture.
        let mut s = Scene {
            shapes: vec![Shape::Spheres(Arc::new(vec![Sphere { center: Vec3::ZERO, radius: 1.0 }]))],
            surfaces: vec![crate::scene::Surface::default()],
            origin: DVec3::new(100.0, 0.0, 0.0),
            ..Scene::default()
        };
        let ray = Ray::new(Vec3::new(3.0, 0.0, 0.0), -Vec3::X);
        let hit = Hit { t: 2.0, u: 0.0, v: 0.0, ng: Vec3::X, geom_id: 0, prim_id: 0 };
        let sp = s.surface_point(&ray, &hit);
        assert_eq!(s.tex_point(&sp, &hit, ray.d, 0.0).p, Vec3::new(101.0, 0.0, 0.0));
        // Rebased elsewhere, the same point keeps its texture coordinates.
        s.rebase(DVec3::new(97.0, 0.0, 0.0));
        let ray = Ray::new(Vec3::new(6.0, 0.0, 0.0), -Vec3::X);
        let hit = Hit { geom_id: 0, ..hit };
        let sp = s.surface_point(&ray, &Hit { t: 2.0, ..hit });
        assert_eq!(sp.p, Vec3::new(4.0, 0.0, 0.0));
        assert_eq!(s.tex_point(&sp, &hit, ray.d, 0.0).p, Vec3::new(101.0, 0.0, 0.0));
    }
}
