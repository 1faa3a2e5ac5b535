//! Area lights: quads, disks and spheres of uniform radiance L (W·sr⁻¹·m⁻²), and how
//! a point samples the light it receives from them.
//!
//! A point p receives from an area light the irradiance E = ∫ L cosθ dω over the solid
//! angle the light subtends. Direct lighting estimates it with N directions ωₖ drawn
//! with density pdf(ω): E ≈ (1/N) Σ L cosθₖ/pdf(ωₖ), each direction checked by a shadow
//! ray toward its point on the light. [`AreaShape::sample`] returns, per direction, the
//! point and the weight 1/pdf(ω):
//!
//! * **Quad** (a rectangle: a corner and two perpendicular edges): uniform over its
//!   solid angle Ω by spherical rectangle sampling (C. Ureña, M. Fajardo, A. King, "An
//!   Area-Preserving Parametrization for Spherical Rectangles", EGSR 2013), weight Ω,
//!   set up in f64. Where Ω is too small for that setup to resolve (a light very far
//!   away or seen edge-on: Ω below [`MIN_SPHERICAL_RECT`] sr) and for parallelograms,
//!   uniform over its area, weight A·cosθ_L/d².
//! * **Disk**: a disk's solid angle has no closed-form sampling. From farther from its
//!   plane than its radius, uniform over its area by the concentric map (P. Shirley,
//!   K. Chiu, "A Low Distortion Map Between Disk and Square", 1997), weight A·cosθ_L/d²,
//!   which varies little there. Closer, where sampling by area spends most samples far
//!   from the point (a disk of radius 3 at height 0.5: 2.6% error from 1024 samples),
//!   uniform over the solid angle of its bounding square, as a rectangle, the
//!   directions that miss the disk giving nothing (weight Ω_square for those that meet
//!   it).
//! * **Sphere**: uniform over the cone of directions it subtends (pbrt-v4
//!   `Sphere::Sample`, with its Taylor expansion for small cones), weight
//!   2π(1 − cosθ_max).
//!
//! Quads and disks emit from their front (the side e₀ × e₁ or `normal` points to);
//! spheres outward. The N directions are stratified: a rotated Hammersley set
//! ([`stratified`]), which has one point per 1/N of the first axis and a
//! van der Corput second axis, for any N.
//!
//! Lights are not surfaces: camera, reflected and refracted rays that reach a light's
//! emitting side see its radiance ([`AreaShape::hit`]), and nothing else meets them:
//! they cast no shadows and are transparent from behind, like the point lights.

use std::f64::consts::PI as PI64;

use glam::{DVec3, Vec3};

use super::light::Illuminant;
use crate::color::Rgb;

/// Solid angle (sr) under which spherical rectangle sampling gives way to area sampling:
/// there g₀ + g₁ − k, a difference of angles near 2π, has lost most of its digits in f64.
pub const MIN_SPHERICAL_RECT: f64 = 1e-9;

/// Shadow rays per shading point per area light unless the scene says otherwise (the
/// README's tradeoff table shows the choice).
pub const DEFAULT_LIGHT_SAMPLES: u32 = 4;

/// Most samples a light may take per shading point.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;

/// The shape of an area light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaShape {
    /// A parallelogram: `corner`, `corner + edge0`, `corner + edge0 + edge1`,
    /// `corner + edge1`; emits toward edge0 × edge1.
    Quad {
        /// One corner.
        corner: Vec3,
        /// First edge.
        edge0: Vec3,
        /// Second edge.
        edge1: Vec3,
    },
    /// A disk; emits toward `normal`.
    Disk {
        /// Centre.
        center: Vec3,
        /// Unit normal.
        normal: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A sphere; emits outward.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
}

/// An area light.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// Its shape.
    pub shape: AreaShape,
    /// Emitted radiance per channel (W·sr⁻¹·m⁻²), the same everywhere on its emitting
    /// side and in every direction.
    pub radiance: Rgb,
    /// Shadow rays per shading point (at least 1).
    pub samples: u32,
    /// Spectral shape.
    pub illuminant: Illuminant,
}

/// A direction toward an area light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaSample {
    /// The point on the light.
    pub point: Vec3,
    /// Unit direction from the shading point to `point`.
    pub wi: Vec3,
    /// 1/pdf(ωᵢ) (sr): E ≈ L·cosθ·weight for one sample.
    pub weight: f32,
}

/// The `i`-th of `n` stratified points in [0, 1)², rotated by `shift` (Cranley–Patterson):
/// (frac((i + ½)/n + s₀), frac(Φ₂(i) + s₁)), Φ₂ the base-2 radical inverse.
#[must_use]
pub fn stratified(i: u32, n: u32, shift: (f32, f32)) -> (f32, f32) {
    let u = (i as f32 + 0.5) / n.max(1) as f32 + shift.0;
    let v = i.reverse_bits() as f32 * (1.0 / 4_294_967_296.0) + shift.1;
    let wrap = |x: f32| {
        let f = x - x.floor();
        f.min(1.0 - f32::EPSILON / 2.0)
    };
    (wrap(u), wrap(v))
}

/// The concentric map of [0, 1)² onto the unit disk.
fn concentric(u: f32, v: f32) -> (f32, f32) {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let q = std::f32::consts::FRAC_PI_4;
    let (r, phi) = if a.abs() > b.abs() { (a, q * (b / a)) } else { (b, 2.0 * q - q * (a / b)) };
    (r * phi.cos(), r * phi.sin())
}

/// Two unit vectors completing the unit `n` to an orthonormal basis (Duff et al. 2017).
pub(super) fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3::new(b, sign + n.y * n.y * a, -n.y))
}

impl AreaShape {
    /// Surface area (m²): of the emitting side for quads and disks.
    #[must_use]
    pub fn area(&self) -> f32 {
        match *self {
            AreaShape::Quad { edge0, edge1, .. } => edge0.cross(edge1).length(),
            AreaShape::Disk { radius, .. } => std::f32::consts::PI * radius * radius,
            AreaShape::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
        }
    }

    /// Whether the shape is well formed: finite, a quad of non-parallel edges, a disk of
    /// unit normal, positive radii.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let area = self.area();
        let finite = match *self {
            AreaShape::Quad { corner, edge0, edge1 } => corner.is_finite() && edge0.is_finite() && edge1.is_finite(),
            AreaShape::Disk { center, normal, radius } => {
                center.is_finite() && radius.is_finite() && radius > 0.0 && (normal.length() - 1.0).abs() < 1e-4
            }
            AreaShape::Sphere { center, radius } => center.is_finite() && radius.is_finite() && radius > 0.0,
        };
        finite && area > 0.0 && area.is_finite()
    }

    /// The front normal of a quad or disk (`None` for a sphere).
    fn normal(&self) -> Option<Vec3> {
        match *self {
            AreaShape::Quad { edge0, edge1, .. } => Some(edge0.cross(edge1).normalize()),
            AreaShape::Disk { normal, .. } => Some(normal),
            AreaShape::Sphere { .. } => None,
        }
    }

    /// The ray parameter at which the ray o + t·d (d need not be unit) reaches the
    /// shape's emitting side within (t_min, t_max), if it does.
    #[must_use]
    pub fn hit(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        let within = |t: f32| (t > t_min && t < t_max).then_some(t);
        match *self {
            AreaShape::Quad { corner, edge0, edge1 } => {
                let n = edge0.cross(edge1);
                let denom = d.dot(n);
                if denom >= 0.0 {
                    return None; // from behind, or along the plane
                }
                let t = within((corner - o).dot(n) / denom)?;
                let q = o + t * d - corner;
                let n2 = n.length_squared();
                let a = q.cross(edge1).dot(n) / n2;
                let b = edge0.cross(q).dot(n) / n2;
                ((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)).then_some(t)
            }
            AreaShape::Disk { center, normal, radius } => {
                let denom = d.dot(normal);
                if denom >= 0.0 {
                    return None;
                }
                let t = within((center - o).dot(normal) / denom)?;
                ((o + t * d - center).length_squared() <= radius * radius).then_some(t)
            }
            AreaShape::Sphere { center, radius } => {
                // In f64: the discriminant of a small sphere far away cancels in f32.
                let (oc, d) = (o.as_dvec3() - center.as_dvec3(), d.as_dvec3());
                let (a, b, c) = (d.length_squared(), oc.dot(d), oc.length_squared() - f64::from(radius).powi(2));
                let disc = b * b - a * c;
                if c <= 0.0 || disc < 0.0 || b >= 0.0 {
                    return None; // inside (transparent), missing, or moving away
                }
                within(((-b - disc.sqrt()) / a) as f32)
            }
        }
    }

    /// A direction from `p` toward the shape for the stratified point `u` in [0, 1)²,
    /// or `None` when `p` sees no emitting side (behind a quad or disk, in its plane,
    /// inside a sphere).
    #[must_use]
    pub fn sample(&self, p: Vec3, u: (f32, f32)) -> Option<AreaSample> {
        match *self {
            AreaShape::Quad { corner, edge0, edge1 } => {
                let n = edge0.cross(edge1);
                if (p - corner).dot(n) <= 0.0 {
                    return None;
                }
                let rectangle = edge0.dot(edge1).abs() <= 1e-5 * edge0.length() * edge1.length();
                let spherical = rectangle.then(|| SphericalRect::new(corner, edge0, edge1, p)).flatten();
                match spherical {
                    Some(rect) => rect.sample(u),
                    None => self.by_area(p, corner + u.0 * edge0 + u.1 * edge1),
                }
            }
            AreaShape::Disk { center, normal, radius } => {
                if (p - center).dot(normal) <= 0.0 {
                    return None;
                }
                let (t, b) = basis(normal);
                // Closer to its plane than its radius: uniform over the solid angle of the
                // disk's bounding square, keeping the directions that meet the disk.
                let close = (p - center).dot(normal) < radius;
                let square = close
                    .then(|| SphericalRect::new(center - radius * (t + b), 2.0 * radius * t, 2.0 * radius * b, p))
                    .flatten();
                if let Some(rect) = square {
                    let s = rect.sample(u)?;
                    return ((s.point - center).length_squared() <= radius * radius).then_some(s);
                }
                let (x, y) = concentric(u.0, u.1);
                self.by_area(p, center + radius * (x * t + y * b))
            }
            AreaShape::Sphere { center, radius } => sphere_sample(center, radius, p, u),
        }
    }

    /// The sample of the point `x` on a quad or disk drawn uniformly over its area.
    fn by_area(&self, p: Vec3, x: Vec3) -> Option<AreaSample> {
        let to = x - p;
        let d2 = to.length_squared();
        let wi = to / d2.sqrt();
        let cos_light = -wi.dot(self.normal()?);
        let weight = self.area() * cos_light / d2;
        (cos_light > 0.0 && weight.is_finite()).then_some(AreaSample { point: x, wi, weight })
    }

    /// The solid angle (sr) the shape subtends from `p` (0 where it sees no emitting
    /// side): exact for spheres and rectangles, by 64×64 midpoints over the area
    /// otherwise (for tests and statistics, not for rendering).
    #[must_use]
    pub fn solid_angle(&self, p: Vec3) -> f64 {
        match *self {
            AreaShape::Sphere { center, radius } => {
                let d2 = (p - center).as_dvec3().length_squared();
                let s2 = f64::from(radius).powi(2) / d2;
                if s2 >= 1.0 { 0.0 } else { 2.0 * PI64 * (1.0 - (1.0 - s2).sqrt()) }
            }
            AreaShape::Quad { corner, edge0, edge1 }
                if edge0.dot(edge1).abs() <= 1e-5 * edge0.length() * edge1.length() =>
            {
                if (p - corner).dot(edge0.cross(edge1)) <= 0.0 {
                    return 0.0;
                }
                SphericalRect::new(corner, edge0, edge1, p).map_or(0.0, |r| r.solid_angle)
            }
            _ => {
                let n = 64;
                let mut sum = 0.0;
                for i in 0..n {
                    for j in 0..n {
                        let u = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                        // Midpoints of the area: the by-area samples of the grid's centres.
                        let x = match *self {
                            AreaShape::Quad { corner, edge0, edge1 } => corner + u.0 * edge0 + u.1 * edge1,
                            AreaShape::Disk { center, normal, radius } => {
                                let (x, y) = concentric(u.0, u.1);
                                let (t, b) = basis(normal);
                                center + radius * (x * t + y * b)
                            }
                            AreaShape::Sphere { .. } => unreachable!("handled above"),
                        };
                        sum += self.by_area(p, x).map_or(0.0, |s| f64::from(s.weight));
                    }
                }
                sum / f64::from(n * n)
            }
        }
    }

    /// The shape moved by the affine map `m` (a sphere's radius scaled by the cube root
    /// of the determinant, as spheres of meshes are).
    #[must_use]
    pub fn transformed(&self, m: &glam::Mat4) -> AreaShape {
        match *self {
            AreaShape::Quad { corner, edge0, edge1 } => AreaShape::Quad {
                corner: m.transform_point3(corner),
                edge0: m.transform_vector3(edge0),
                edge1: m.transform_vector3(edge1),
            },
            AreaShape::Disk { center, normal, radius } => {
                let scale = glam::Mat3::from_mat4(*m).determinant().abs().cbrt();
                let normal_matrix = glam::Mat3::from_mat4(*m).inverse().transpose();
                AreaShape::Disk {
                    center: m.transform_point3(center),
                    normal: (normal_matrix * normal).normalize_or(normal),
                    radius: radius * scale,
                }
            }
            AreaShape::Sphere { center, radius } => {
                let scale = glam::Mat3::from_mat4(*m).determinant().abs().cbrt();
                AreaShape::Sphere { center: m.transform_point3(center), radius: radius * scale }
            }
        }
    }

    /// The shape with its corner or centre moved by `f` (edges, normal and radius kept).
    #[must_use]
    pub fn moved(&self, f: impl Fn(Vec3) -> Vec3) -> AreaShape {
        match *self {
            AreaShape::Quad { corner, edge0, edge1 } => AreaShape::Quad { corner: f(corner), edge0, edge1 },
            AreaShape::Disk { center, normal, radius } => AreaShape::Disk { center: f(center), normal, radius },
            AreaShape::Sphere { center, radius } => AreaShape::Sphere { center: f(center), radius },
        }
    }
}

/// A sample of the cone of directions from `p` that sees the sphere, uniform in solid
/// angle (pbrt-v4 `Sphere::Sample(ctx, u)`).
fn sphere_sample(center: Vec3, radius: f32, p: Vec3, u: (f32, f32)) -> Option<AreaSample> {
    let to = center - p;
    let d2 = to.length_squared();
    let sin2_max = radius * radius / d2;
    if sin2_max.is_nan() || sin2_max >= 1.0 {
        return None; // inside the light, or a NaN
    }
    let sin_max = sin2_max.sqrt();
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    let (mut cos_t, mut sin2_t) = {
        let c = (cos_max - 1.0) * u.0 + 1.0;
        (c, (1.0 - c * c).max(0.0))
    };
    let mut one_minus_cos_max = 1.0 - cos_max;
    if sin2_max < 0.000_685_23 {
        // Small cones (under 1.5°): 1 − cos θ would cancel; expand in sin²θ instead.
        sin2_t = sin2_max * u.0;
        cos_t = (1.0 - sin2_t).sqrt();
        one_minus_cos_max = sin2_max / 2.0;
    }
    // The angle α at the centre between −ẑ and the point on the sphere.
    let cos_a = sin2_t / sin_max + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u.1;
    let z = to / d2.sqrt();
    let (x, y) = basis(z);
    let n = -(sin_a * phi.cos() * x + sin_a * phi.sin() * y + cos_a * z);
    let point = center + radius * n;
    let wi = (point - p).normalize();
    let weight = std::f32::consts::TAU * one_minus_cos_max;
    (wi.is_finite() && weight > 0.0).then_some(AreaSample { point, wi, weight })
}

/// A rectangle as seen from a point, set up for sampling its solid angle uniformly
/// (Ureña et al. 2013), in f64.
#[derive(Clone, Copy, Debug)]
struct SphericalRect {
    o: DVec3,
    x: DVec3,
    y: DVec3,
    z: DVec3,
    z0: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    b0: f64,
    b1: f64,
    k: f64,
    solid_angle: f64,
}

impl SphericalRect {
    /// `None` when the solid angle is under [`MIN_SPHERICAL_RECT`] or not finite.
    fn new(corner: Vec3, edge0: Vec3, edge1: Vec3, p: Vec3) -> Option<Self> {
        let (e0, e1, o) = (edge0.as_dvec3(), edge1.as_dvec3(), p.as_dvec3());
        let (l0, l1) = (e0.length(), e1.length());
        let (x, y) = (e0 / l0, e1 / l1);
        let mut z = x.cross(y);
        let d = corner.as_dvec3() - o;
        let mut z0 = d.dot(z);
        if z0 > 0.0 {
            z = -z;
            z0 = -z0;
        }
        let (x0, y0) = (d.dot(x), d.dot(y));
        let (x1, y1) = (x0 + l0, y0 + l1);
        let v00 = DVec3::new(x0, y0, z0);
        let v01 = DVec3::new(x0, y1, z0);
        let v10 = DVec3::new(x1, y0, z0);
        let v11 = DVec3::new(x1, y1, z0);
        let n0 = v00.cross(v10).normalize();
        let n1 = v10.cross(v11).normalize();
        let n2 = v11.cross(v01).normalize();
        let n3 = v01.cross(v00).normalize();
        let angle = |a: DVec3, b: DVec3| (-a.dot(b)).clamp(-1.0, 1.0).acos();
        let (g0, g1, g2, g3) = (angle(n0, n1), angle(n1, n2), angle(n2, n3), angle(n3, n0));
        let k = 2.0 * PI64 - g2 - g3;
        let solid_angle = g0 + g1 - k;
        (solid_angle.is_finite() && solid_angle >= MIN_SPHERICAL_RECT).then_some(SphericalRect {
            o,
            x,
            y,
            z,
            z0,
            x0,
            x1,
            y0,
            y1,
            b0: n0.z,
            b1: n2.z,
            k,
            solid_angle,
        })
    }

    fn sample(&self, (u, v): (f32, f32)) -> Option<AreaSample> {
        let (u, v) = (f64::from(u), f64::from(v));
        let au = u * self.solid_angle + self.k;
        let fu = (au.cos() * self.b0 - self.b1) / au.sin();
        let cu = (1.0 / (fu * fu + self.b0 * self.b0).sqrt()).copysign(fu).clamp(-1.0, 1.0);
        let xu = (-(cu * self.z0) / (1.0 - cu * cu).max(0.0).sqrt()).clamp(self.x0, self.x1);
        let d = (xu * xu + self.z0 * self.z0).sqrt();
        let h0 = self.y0 / (d * d + self.y0 * self.y0).sqrt();
        let h1 = self.y1 / (d * d + self.y1 * self.y1).sqrt();
        let hv = h0 + v * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-12 { hv * d / (1.0 - hv2).sqrt() } else { self.y1 };
        let local = xu * self.x + yv.clamp(self.y0, self.y1) * self.y + self.z0 * self.z;
        let point = (self.o + local).as_vec3();
        let wi = local.normalize().as_vec3();
        let weight = self.solid_angle as f32;
        (wi.is_finite() && weight > 0.0).then_some(AreaSample { point, wi, weight })
    }
}

impl AreaLight {
    /// The radiance of a light of power `watts` and colour `color` over `shape`: a
    /// Lambertian emitter of radiance L sends π·L·A watts from its area A, so
    /// L = color·Φ/(π·A).
    #[must_use]
    pub fn radiance_for_power(shape: &AreaShape, color: Rgb, watts: f32) -> Rgb {
        color * (watts / (std::f32::consts::PI * shape.area()))
    }
}

#[cfg(test)]
#[path = "area_light_tests.rs"]
pub(super) mod tests;
