//! Cameras: a pinhole or orthographic camera looking down its local −Z, +Y up, and the
//! scene's named list of them ([`Scene::cameras`], [`Scene::select_camera`]).

use glam::{Mat4, Vec3};

use super::Scene;
use crate::{Error, Result};

/// One of a scene's cameras, with the name it is picked by ([`Scene::select_camera`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneCamera {
    /// Its name: the scene file's `name`, the glTF camera's or node's name, else
    /// `camera N` for the N-th (0-based) of the scene's list.
    pub name: String,
    /// The camera, in the scene's coordinates.
    pub camera: Camera,
}

impl SceneCamera {
    /// The default name of the `index`-th camera of a list: `camera N`.
    #[must_use]
    pub fn default_name(index: usize) -> String {
        format!("camera {index}")
    }
}

/// A camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Camera to world: a rigid transform (the camera looks down its −Z axis, +Y is up).
    pub to_world: Mat4,
    /// How rays leave the camera.
    pub projection: Projection,
    /// Width/height the camera was made for (glTF `aspectRatio`); the render's image
    /// size wins when given.
    pub aspect: Option<f32>,
}

/// The projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Pinhole camera.
    Perspective {
        /// Field of view in radians, across the image width or height.
        fov: Fov,
    },
    /// Parallel rays.
    Orthographic {
        /// Half the width of the view, in scene units.
        half_width: f32,
        /// Half the height, in scene units (`None`: from the image's aspect ratio).
        half_height: Option<f32>,
    },
}

/// A field of view, along the axis it was given for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fov {
    /// Across the image width (the project's default for scene files).
    Horizontal(f32),
    /// Across the image height (glTF's `yfov`).
    Vertical(f32),
}

impl Fov {
    /// The horizontal field of view for an image of aspect `width/height`.
    #[must_use]
    pub fn horizontal(self, aspect: f32) -> f32 {
        match self {
            Fov::Horizontal(x) => x,
            Fov::Vertical(y) => 2.0 * ((0.5 * y).tan() * aspect).atan(),
        }
    }
}

impl Camera {
    /// A perspective camera at `eye` looking at `target`, `up` roughly up, with a
    /// horizontal field of view of `fov_x_degrees`.
    #[must_use]
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, fov_x_degrees: f32) -> Camera {
        let forward = (target - eye).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        Camera {
            to_world: Mat4::from_cols(right.extend(0.0), up.extend(0.0), (-forward).extend(0.0), eye.extend(1.0)),
            projection: Projection::Perspective { fov: Fov::Horizontal(fov_x_degrees.to_radians()) },
            aspect: None,
        }
    }
}

impl Scene {
    /// The names of the scene's cameras ([`Scene::cameras`]), in order.
    #[must_use]
    pub fn camera_names(&self) -> Vec<&str> {
        self.cameras.iter().map(|c| c.name.as_str()).collect()
    }

    /// Makes camera `which` of [`Scene::cameras`] the one rendered ([`Scene::camera`]):
    /// the first camera named exactly `which`, else, when `which` is a number, the
    /// camera of that 0-based index. When the scene is lit by the default key and fill
    /// ([`Scene::default_lights`]), they are placed again around the new camera, so
    /// that the scene is the one its file would give with that camera alone.
    ///
    /// Call it before the scene is rebased on its camera ([`Scene::camera_relative`],
    /// which the render does when it is asked to): a rebase centres the coordinates
    /// on the camera rendered at the time (the listed cameras move with the scene, so
    /// selecting afterwards still shows the right view, centred on the old camera).
    ///
    /// # Errors
    /// [`Error::Invalid`] when no camera has that name or index, listing the scene's
    /// cameras (`no camera 'x'; the scene's cameras: 0 'Front', 1 'Side'`), or saying
    /// that the scene has none. The scene is then unchanged.
    pub fn select_camera(&mut self, which: &str) -> Result<()> {
        let index = which.trim().parse::<usize>().ok();
        let by_name = self.cameras.iter().position(|c| c.name == which);
        let Some(i) = by_name.or(index.filter(|&i| i < self.cameras.len())) else {
            let which = index.map_or_else(|| format!("'{which}'"), |i| i.to_string());
            if self.cameras.is_empty() {
                return Err(Error::Invalid(format!("no camera {which}: the scene defines no cameras")));
            }
            return Err(Error::Invalid(format!("no camera {which}; the scene's cameras: {}", self.camera_list())));
        };
        self.camera = Some(self.cameras[i].camera.clone());
        if self.default_lights {
            super::defaults::relight(self);
        }
        Ok(())
    }

    /// The scene's cameras as `0 'Front', 1 'Side'` (`none` without any).
    #[must_use]
    pub fn camera_list(&self) -> String {
        if self.cameras.is_empty() {
            return "none".to_string();
        }
        let names = self.cameras.iter().enumerate().map(|(i, c)| format!("{i} '{}'", c.name));
        names.collect::<Vec<_>>().join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertical_fov_converts_by_aspect() {
        let y = 60f32.to_radians();
        assert!((Fov::Vertical(y).horizontal(1.0) - y).abs() < 1e-6);
        // tan(x/2) = aspect · tan(y/2)
        let x = Fov::Vertical(y).horizontal(2.0);
        assert!(((0.5 * x).tan() - 2.0 * (0.5 * y).tan()).abs() < 1e-6);
    }

    #[test]
    fn look_at_points_minus_z_at_target() {
        let c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 45.0);
        let forward = c.to_world.transform_vector3(-Vec3::Z);
        assert!((forward - -Vec3::Z).length() < 1e-6);
        assert!((c.to_world.transform_point3(Vec3::ZERO) - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-6);
    }
}
