//! Camera rays: a pinhole or orthographic camera looking down its local −Z, +Y up.
//!
//! A film position (x, y) in pixels (x right, y down, (0, 0) the top-left corner)
//! maps to screen coordinates s_x = (2x/W − 1)·h_x, s_y = (1 − 2y/H)·h_y, with
//! * perspective: h_x = tan(φ_x/2), h_y = h_x·H/W, φ_x the horizontal field of view;
//!   the ray leaves the eye toward (s_x, s_y, −1) in camera space;
//! * orthographic: h_x the half width of the view and h_y its half height (h_x·H/W
//!   unless given); the ray leaves (s_x, s_y, 0) along −Z.
//!
//! Both are mapped to the world by the camera's `to_world`.
//!
//! Each camera ray also starts a ray cone ([`Cone`], for texture filtering): a
//! perspective camera's spread angle is one pixel's, β = atan(2·h_y/H), from width 0;
//! an orthographic camera's rays are beams one pixel wide, 2·h_x/W, that do not spread.

use glam::{Mat4, Vec3};

use crate::geom::Ray;
use crate::scene::{Camera, Fov, Projection};

use crate::{Error, Result};

/// A ray cone (Akenine-Möller et al., Ray Tracing Gems, ch. 20): its width is
/// w(t) = `width` + `spread`·t at distance t along the ray. A reflected or refracted
/// child continues from the width at the hit with the same spread (the surface's
/// curvature is not added: flat mirrors and glass are exact, curved ones under-blur).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cone {
    /// Width at the ray's origin (scene units).
    pub width: f32,
    /// Spread angle (radians; width grows by this per unit distance).
    pub spread: f32,
}

impl Cone {
    /// The width at distance `t`.
    #[inline]
    #[must_use]
    pub fn width_at(&self, t: f32) -> f32 {
        (self.width + self.spread * t).abs()
    }

    /// The cone of a child ray leaving the hit at distance `t`.
    #[inline]
    #[must_use]
    pub fn continued(&self, t: f32) -> Cone {
        Cone { width: self.width_at(t), spread: self.spread }
    }
}

/// Generates camera rays for an image of a given size.
#[derive(Clone, Debug)]
pub struct CameraRays {
    to_world: Mat4,
    eye: Vec3,
    forward: Vec3,
    orthographic: bool,
    half: (f32, f32),
    size: (f32, f32),
}

impl CameraRays {
    /// Sets up `camera` for a `width`×`height` image (the image's aspect ratio wins over
    /// the camera's `aspect`).
    ///
    /// # Errors
    /// [`Error::Invalid`] for a field of view outside (0, π), a non-positive or
    /// non-finite orthographic size, or a non-finite transform.
    pub fn new(camera: &Camera, width: u32, height: u32) -> Result<Self> {
        let aspect = width as f32 / height as f32;
        if !camera.to_world.is_finite() {
            return Err(Error::Invalid("camera transform is not finite".into()));
        }
        let (orthographic, half) = match camera.projection {
            Projection::Perspective { fov } => {
                let fov_x = fov.horizontal(aspect);
                let given = match fov {
                    Fov::Horizontal(x) | Fov::Vertical(x) => x,
                };
                if !(given > 0.0 && given < std::f32::consts::PI && fov_x > 0.0 && fov_x < std::f32::consts::PI) {
                    return Err(Error::Invalid(format!(
                        "camera field of view {:.3}° is not between 0° and 180°",
                        given.to_degrees()
                    )));
                }
                let hx = (0.5 * fov_x).tan();
                (false, (hx, hx / aspect))
            }
            Projection::Orthographic { half_width, half_height } => {
                let hy = half_height.unwrap_or(half_width / aspect);
                if !(half_width > 0.0 && half_width.is_finite() && hy > 0.0 && hy.is_finite()) {
                    return Err(Error::Invalid(format!(
                        "orthographic camera size {half_width} × {hy} is not positive and finite"
                    )));
                }
                (true, (half_width, hy))
            }
        };
        let forward = camera.to_world.transform_vector3(-Vec3::Z).normalize_or_zero();
        if forward == Vec3::ZERO {
            return Err(Error::Invalid("camera transform is singular".into()));
        }
        Ok(CameraRays {
            to_world: camera.to_world,
            eye: camera.to_world.transform_point3(Vec3::ZERO),
            forward,
            orthographic,
            half,
            size: (width as f32, height as f32),
        })
    }

    /// The ray cone every camera ray starts (one pixel's footprint).
    #[must_use]
    pub fn cone(&self) -> Cone {
        if self.orthographic {
            Cone { width: 2.0 * self.half.0 / self.size.0, spread: 0.0 }
        } else {
            Cone { width: 0.0, spread: (2.0 * self.half.1 / self.size.1).atan() }
        }
    }

    /// The ray through film position (`x`, `y`) in pixels (continuous; pixel (i, j)
    /// covers [i, i+1) × [j, j+1)). Unit direction, `[0, ∞)`.
    #[inline]
    #[must_use]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        let sx = (2.0 * x / self.size.0 - 1.0) * self.half.0;
        let sy = (1.0 - 2.0 * y / self.size.1) * self.half.1;
        if self.orthographic {
            Ray::new(self.to_world.transform_point3(Vec3::new(sx, sy, 0.0)), self.forward)
        } else {
            Ray::new(self.eye, self.to_world.transform_vector3(Vec3::new(sx, sy, -1.0)).normalize())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn center_ray_looks_forward_and_edges_follow_the_fov() {
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 90.0);
        let rays = CameraRays::new(&cam, 200, 100).unwrap();
        let c = rays.ray(100.0, 50.0);
        assert_eq!(c.o, Vec3::new(0.0, 0.0, 5.0));
        assert!((c.d - -Vec3::Z).length() < 1e-6);
        // The right edge at 45° (tan = 1), the top edge at tan = 0.5.
        let r = rays.ray(200.0, 50.0);
        assert!((r.d - Vec3::new(1.0, 0.0, -1.0).normalize()).length() < 1e-6);
        let t = rays.ray(100.0, 0.0);
        assert!((t.d - Vec3::new(0.0, 0.5, -1.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn cones_cover_one_pixel() {
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 90.0);
        let rays = CameraRays::new(&cam, 200, 100).unwrap();
        let c = rays.cone();
        // Neighbouring pixels' centre rays are one spread angle apart near the axis.
        let (a, b) = (rays.ray(100.5, 50.5).d, rays.ray(101.5, 50.5).d);
        assert!((a.cross(b).length().atan2(a.dot(b)) - c.spread).abs() < 1e-3 * c.spread);
        assert_eq!(c.width, 0.0);
        assert!((c.width_at(10.0) - 10.0 * c.spread).abs() < 1e-6);
        let mut cam = cam;
        cam.projection = Projection::Orthographic { half_width: 2.0, half_height: None };
        let c = CameraRays::new(&cam, 4, 2).unwrap().cone();
        assert_eq!((c.width, c.spread, c.continued(3.0).width), (1.0, 0.0, 1.0));
    }

    #[test]
    fn vertical_fov_is_converted() {
        let mut cam = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 90.0);
        cam.projection = Projection::Perspective { fov: Fov::Vertical(90f32.to_radians()) };
        let rays = CameraRays::new(&cam, 200, 100).unwrap();
        let t = rays.ray(100.0, 0.0);
        assert!((t.d - Vec3::new(0.0, 1.0, -1.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let mut cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 45.0);
        cam.projection = Projection::Orthographic { half_width: 2.0, half_height: None };
        let rays = CameraRays::new(&cam, 4, 2).unwrap();
        let a = rays.ray(0.0, 0.0);
        assert!((a.o - Vec3::new(-2.0, 1.0, 5.0)).length() < 1e-6);
        assert_eq!(a.d, rays.ray(3.0, 1.5).d);
        assert!((a.d - -Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn bad_cameras_are_rejected() {
        let mut cam = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 180.0);
        assert!(CameraRays::new(&cam, 10, 10).is_err());
        cam.projection = Projection::Orthographic { half_width: 0.0, half_height: None };
        assert!(CameraRays::new(&cam, 10, 10).is_err());
    }
}
