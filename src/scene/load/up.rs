//! Models that are not Y-up: `--up` and `up = "z"` turn a model's up axis to +Y
//! before it is framed or placed.
//!
//! snell's world is Y-up (glTF's convention); many scans and CAD exports in OBJ are
//! Z-up. A bare model keeps +Y unless told otherwise (no guessing), and when a bare
//! OBJ's bounds suggest another axis ([`suggestion`]), a warning says how to give it
//! (glTF is +Y up by definition, so a glTF model gets no hint).

use std::fmt;
use std::str::FromStr;

use glam::{Mat3, Mat4, Vec3};

use crate::geom::Aabb;
use crate::{Error, Result};

/// The axis of a model that points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpAxis {
    /// +Y (glTF's convention, and snell's).
    #[default]
    Y,
    /// −Y.
    NegY,
    /// +Z (most CAD tools, Blender, many scans).
    Z,
    /// −Z.
    NegZ,
    /// +X.
    X,
    /// −X.
    NegX,
}

impl UpAxis {
    const ALL: [UpAxis; 6] = [UpAxis::Y, UpAxis::NegY, UpAxis::Z, UpAxis::NegZ, UpAxis::X, UpAxis::NegX];

    /// The rotation taking this axis to +Y: a proper rotation (determinant 1), so the
    /// model keeps its handedness. +Z up turns by −90° about X, (x, y, z) → (x, z, −y),
    /// as glTF exporters convert Z-up scenes.
    #[must_use]
    pub fn to_y(self) -> Mat4 {
        // Columns: where +X, +Y and +Z go.
        let (x, y, z) = match self {
            UpAxis::Y => (Vec3::X, Vec3::Y, Vec3::Z),
            UpAxis::NegY => (Vec3::X, -Vec3::Y, -Vec3::Z),
            UpAxis::Z => (Vec3::X, -Vec3::Z, Vec3::Y),
            UpAxis::NegZ => (Vec3::X, Vec3::Z, -Vec3::Y),
            UpAxis::X => (Vec3::Y, -Vec3::X, Vec3::Z),
            UpAxis::NegX => (-Vec3::Y, Vec3::X, Vec3::Z),
        };
        Mat4::from_mat3(Mat3::from_cols(x, y, z))
    }
}

/// `y`, `-y`, `z`, `-z`, `x` or `-x`.
impl fmt::Display for UpAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            UpAxis::Y => "y",
            UpAxis::NegY => "-y",
            UpAxis::Z => "z",
            UpAxis::NegZ => "-z",
            UpAxis::X => "x",
            UpAxis::NegX => "-x",
        })
    }
}

/// `y`, `-y`, `z`, `-z`, `x` or `-x` (also `+z` and capitals): `--up` and `up`.
impl FromStr for UpAxis {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let w = s.trim().to_ascii_lowercase();
        let w = w.strip_prefix('+').unwrap_or(&w);
        UpAxis::ALL
            .into_iter()
            .find(|a| a.to_string() == w)
            .ok_or_else(|| Error::Invalid(format!("unknown up axis '{s}' (expected y, -y, z, -z, x or -x)")))
    }
}

/// For a bare model rendered Y-up, a hint when its bounds suggest it is not: a box
/// more than three times as deep along z (or wide along x) as it is tall along y, as
/// a Z-up statue or building is. No more than a hint: a car or a terrain tile is flat
/// too, which is why the up axis is never guessed.
#[must_use]
pub fn suggestion(bounds: &Aabb) -> Option<String> {
    if bounds.is_empty() || !(bounds.min.is_finite() && bounds.max.is_finite()) {
        return None;
    }
    let e = bounds.max - bounds.min;
    let (axis, long) = if e.z >= e.x { ("z", e.z) } else { ("x", e.x) };
    (e.y > 0.0 && long > 3.0 * e.y).then(|| {
        format!(
            "the model is {:.1} times longer along {axis} than tall along y; rendered Y-up (glTF's convention). \
             If {axis} is its up axis, say so: --up {axis} (or up = \"{axis}\" on its include)",
            long / e.y
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_axis_turns_to_plus_y_by_a_proper_rotation() {
        let axes = [
            (UpAxis::Y, Vec3::Y),
            (UpAxis::NegY, -Vec3::Y),
            (UpAxis::Z, Vec3::Z),
            (UpAxis::NegZ, -Vec3::Z),
            (UpAxis::X, Vec3::X),
            (UpAxis::NegX, -Vec3::X),
        ];
        for (axis, v) in axes {
            let m = axis.to_y();
            assert_eq!(m.transform_vector3(v), Vec3::Y, "{axis}");
            assert_eq!(Mat3::from_mat4(m).determinant(), 1.0, "{axis}");
            assert_eq!(axis.to_string().parse::<UpAxis>().unwrap(), axis);
        }
        // Z-up as exporters convert it: (x, y, z) → (x, z, −y).
        assert_eq!(UpAxis::Z.to_y().transform_point3(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(1.0, 3.0, -2.0));
        assert_eq!("+Z".parse::<UpAxis>().unwrap(), UpAxis::Z);
        let e = "w".parse::<UpAxis>().unwrap_err().to_string();
        assert!(e.contains("unknown up axis 'w' (expected y, -y, z, -z, x or -x)"), "{e}");
    }

    #[test]
    fn a_flat_tall_along_z_box_gets_a_hint_and_a_cube_does_not() {
        let b = |x: f32, y: f32, z: f32| Aabb { min: Vec3::ZERO, max: Vec3::new(x, y, z) };
        let hint = suggestion(&b(1.0, 0.5, 4.0)).expect("a statue lying along z");
        assert!(hint.contains("8.0 times longer along z") && hint.contains("--up z"), "{hint}");
        assert!(suggestion(&b(6.0, 1.0, 2.0)).unwrap().contains("--up x"));
        assert_eq!(suggestion(&b(1.0, 1.0, 2.9)), None);
        assert_eq!(suggestion(&Aabb::EMPTY), None);
        assert_eq!(suggestion(&b(1.0, 0.0, 1.0)), None, "a flat quad has no height to compare");
    }
}
