//! Textures: decoded image pyramids ([`image`]), Perlin noise ([`perlin`]) and the
//! procedural patterns on it ([`procedural`]), and what they do at a hit: colours that
//! multiply a material's diffuse, specular and emission, and shading normals from
//! normal maps and bump maps ([`MaterialTextures::shading_normal`]).
//!
//! "Model only what a scene requires": a [`TextureSet`] is built once per render from
//! the materials, decoding every distinct image (file or embedded bytes, once per
//! colour space) in parallel; materials without textures get `None`, and their hits
//! compute no texture coordinates at all.
//!
//! # Texture coordinates and the footprint
//!
//! A hit's [`TexPoint`] carries its UVs (glTF convention: (0, 0) at the image's top
//! left), the tangent frame ∂p/∂u, ∂p/∂v and the width of the ray's footprint in UV
//! units, from a ray cone (T. Akenine-Möller et al., "Texture Level of Detail
//! Strategies for Real-Time Ray Tracing", Ray Tracing Gems, ch. 20): the cone's width
//! w at the hit, divided by |cos θ| (the footprint stretches on oblique surfaces), times
//! √(A_uv/A_world) of the triangle. The image level is λ = log₂(width·max(W, H)).
//!
//! # Normal maps and bump maps
//!
//! * Normal map (tangent space, green = +Y): n = normalize(x·T + y·B + z·N) with
//!   (x, y, z) = (2·rgb − 1)·(scale, scale, 1), N the interpolated shading normal, T the
//!   interpolated tangent made orthogonal to N, B = (N × T)·w. Without usable tangents
//!   the frame comes from ∂p/∂u, with B pointing to decreasing v.
//! * Bump map, as in the lecture: the surface displaced to p + h·N has tangents
//!   ∂p/∂u + (∂h/∂u)·N and ∂p/∂v + (∂h/∂v)·N; n is their normalized cross product on N's
//!   side. ∂h/∂u, ∂h/∂v are central differences (half a texel for images). Procedural
//!   heights in 3D use their gradient instead: n = normalize(N − (∇h − (∇h·N)·N)).
//!
//! The geometric normal is left alone: rays still leave along it.

pub mod decode;
pub mod image;
pub mod perlin;
pub mod procedural;
mod refs;
mod set;

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4, Vec4Swizzles};

pub use self::image::{MipMap, Sampler};
pub use self::refs::{Bump, EmbeddedImage, NormalMap, Pattern, Procedural, TexSpace, TextureRef, UvTransform, Wrap};
pub use self::set::{PlannedImage, TextureSet};
use crate::color::Rgb;
pub use crate::geom::shape::surface::{MAX_UV_SETS, TexPoint, fallback_frame, triangle_frame};

#[derive(Clone, Debug)]
enum Source {
    Image(Arc<MipMap>),
    Procedural(Procedural),
}

/// A texture ready to look up.
#[derive(Clone, Debug)]
pub struct Texture {
    source: Source,
    sampler: Sampler,
    transform: UvTransform,
    uv_set: usize,
}

impl Texture {
    /// A texture over an already decoded image, sampled as `r` says.
    #[must_use]
    pub fn image(image: Arc<MipMap>, r: &TextureRef) -> Self {
        Texture::with(Source::Image(image), r)
    }

    /// A procedural texture.
    #[must_use]
    pub fn procedural(p: Procedural, r: &TextureRef) -> Self {
        Texture::with(Source::Procedural(p), r)
    }

    fn with(source: Source, r: &TextureRef) -> Self {
        Texture {
            source,
            sampler: Sampler { wrap: r.wrap, nearest: r.nearest },
            transform: r.transform,
            uv_set: (r.uv_set as usize).min(MAX_UV_SETS - 1),
        }
    }

    /// uv' = offset + R·(scale ⊙ uv), R = [cos r, sin r; −sin r, cos r]: with v pointing
    /// down, this turns the image counter-clockwise on screen, as KHR_texture_transform's
    /// TextureTransformTest checks (its arrow then points at the green marker).
    fn transformed(&self, uv: Vec2) -> Vec2 {
        let t = &self.transform;
        let s = uv * t.scale;
        let s = if t.rotation == 0.0 {
            s
        } else {
            let (sin, cos) = t.rotation.sin_cos();
            Vec2::new(cos * s.x + sin * s.y, cos * s.y - sin * s.x)
        };
        t.offset + s
    }

    /// The raw value at `q` (RGBA for images; (f, f, f, 1) for procedurals), with
    /// `du` added to the texture coordinates (for bump differences).
    fn lookup(&self, q: &TexPoint, du: Vec2) -> Vec4 {
        let uv = q.uv[self.uv_set] + du;
        match &self.source {
            Source::Image(m) => {
                let scale = self.transform.scale.abs().max_element();
                m.sample(self.transformed(uv), q.footprint * scale, self.sampler)
            }
            Source::Procedural(p) => {
                let x = match p.space {
                    TexSpace::Uv => self.transformed(uv).extend(0.0),
                    TexSpace::Object => q.p,
                };
                let f = p.value(x);
                Vec4::new(f, f, f, 1.0)
            }
        }
    }

    /// The colour at `q` (RGB of images; the mixed colours of procedurals).
    #[must_use]
    pub fn color(&self, q: &TexPoint) -> Rgb {
        match &self.source {
            Source::Procedural(p) => {
                let f = self.lookup(q, Vec2::ZERO).x;
                p.colors[0].lerp(p.colors[1], f)
            }
            Source::Image(_) => self.lookup(q, Vec2::ZERO).xyz(),
        }
    }

    /// Channel `c` (0 to 3) at `q`: of the image's RGBA, or (f, f, f, 1) for procedurals.
    #[must_use]
    pub fn channel(&self, q: &TexPoint, c: usize) -> f32 {
        self.lookup(q, Vec2::ZERO)[c.min(3)]
    }

    /// The scalar at `q` (first channel of images; f of procedurals).
    #[must_use]
    pub fn scalar(&self, q: &TexPoint) -> f32 {
        self.lookup(q, Vec2::ZERO).x
    }

    /// The normal map's tangent-space normal at `q`: 2·rgb − 1 with x, y scaled.
    fn tangent_normal(&self, q: &TexPoint, scale: f32) -> Vec3 {
        let t = self.lookup(q, Vec2::ZERO).xyz() * 2.0 - Vec3::ONE;
        Vec3::new(t.x * scale, t.y * scale, t.z)
    }

    /// The bumped normal for height h·`scale` at `q`.
    fn bumped(&self, q: &TexPoint, scale: f32) -> Vec3 {
        let n = q.n;
        if let Source::Procedural(p) = &self.source
            && p.space == TexSpace::Object
        {
            let e = 1e-3 / p.frequency.abs().max(1e-6);
            let h = |d: Vec3| p.value(q.p + d);
            let grad = Vec3::new(
                h(e * Vec3::X) - h(-e * Vec3::X),
                h(e * Vec3::Y) - h(-e * Vec3::Y),
                h(e * Vec3::Z) - h(-e * Vec3::Z),
            ) * (scale / (2.0 * e));
            return (n - (grad - grad.dot(n) * n)).normalize_or(n);
        }
        let (du, dv) = match &self.source {
            Source::Image(m) => {
                let (w, h) = m.size();
                (0.5 / w as f32, 0.5 / h as f32)
            }
            Source::Procedural(_) => (1e-3, 1e-3),
        };
        let h = |d: Vec2| self.lookup(q, d).x;
        let hu = (h(Vec2::new(du, 0.0)) - h(Vec2::new(-du, 0.0))) * (scale / (2.0 * du));
        let hv = (h(Vec2::new(0.0, dv)) - h(Vec2::new(0.0, -dv))) * (scale / (2.0 * dv));
        let m = (q.dpdu + hu * n).cross(q.dpdv + hv * n);
        let m = if m.dot(n) < 0.0 { -m } else { m };
        let m = m.normalize_or(n);
        if m.is_finite() { m } else { n }
    }
}

/// The textures of one material.
#[derive(Clone, Debug, Default)]
pub struct MaterialTextures {
    /// Multiplies the diffuse albedo.
    pub diffuse: Option<Texture>,
    /// Multiplies the specular colour.
    pub specular: Option<Texture>,
    /// Multiplies the emission.
    pub emission: Option<Texture>,
    /// Normal map and its scale.
    pub normal: Option<(Texture, f32)>,
    /// Height map and its scale.
    pub bump: Option<(Texture, f32)>,
    /// A thin film's thickness (green channel) and strength (red channel).
    pub film: [Option<Texture>; 2],
}

impl MaterialTextures {
    /// The shading normal at `q` after the normal map, then the bump map.
    #[must_use]
    pub fn shading_normal(&self, q: &TexPoint) -> Vec3 {
        let mut n = q.n;
        if let Some((t, scale)) = &self.normal {
            let c = t.tangent_normal(q, *scale);
            let (tan, sign) = match q.tangent {
                Some(t) => (t.xyz(), if t.w < 0.0 { -1.0 } else { 1.0 }),
                None => (q.dpdu, if n.cross(q.dpdu).dot(q.dpdv) > 0.0 { -1.0 } else { 1.0 }),
            };
            let tan = (tan - n * n.dot(tan)).normalize_or_zero();
            let (tan, b) =
                if tan == Vec3::ZERO || !tan.is_finite() { fallback_frame(n) } else { (tan, n.cross(tan) * sign) };
            let m = (c.x * tan + c.y * b + c.z * n).normalize_or_zero();
            if m.is_finite() && m != Vec3::ZERO {
                n = m;
            }
        }
        if let Some((t, scale)) = &self.bump {
            n = t.bumped(&TexPoint { n, ..*q }, *scale);
        }
        n
    }

    /// True when a texture multiplies the Phong colours.
    #[must_use]
    pub fn colors_phong(&self) -> bool {
        self.diffuse.is_some() || self.specular.is_some()
    }

    /// True when a texture sets a thin film's thickness or strength.
    #[must_use]
    pub fn colors_film(&self) -> bool {
        self.film.iter().any(Option::is_some)
    }

    /// `e` multiplied by the emission texture at `q`.
    #[must_use]
    pub fn emission(&self, e: Rgb, q: &TexPoint) -> Rgb {
        match &self.emission {
            Some(t) if e != Rgb::ZERO => e * t.color(q),
            _ => e,
        }
    }

    /// True when the shading normal depends on a texture.
    #[must_use]
    pub fn perturbs_normal(&self) -> bool {
        self.normal.is_some() || self.bump.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::texture::{Pattern, Wrap};

    fn plane_point(uv: Vec2, s: f32) -> TexPoint {
        TexPoint {
            p: Vec3::new(uv.x * s, uv.y * s, 0.0),
            uv: [uv; MAX_UV_SETS],
            dpdu: Vec3::X * s,
            dpdv: Vec3::Y * s,
            n: Vec3::Z,
            tangent: None,
            footprint: 0.0,
        }
    }

    /// A plane p = s·(u, v, 0) displaced by h(u, v) = a·(½ + ½·sin(k·u)) along +z has the
    /// normal ∝ (∂p/∂u + h_u·n) × (∂p/∂v + h_v·n) = (−s·h_u, −s·h_v, s²).
    #[test]
    fn bumped_plane_normal_matches_the_analytic_gradient() {
        let (k, a, s) = (7.0_f32, 0.05_f32, 2.0_f32);
        let marble = Procedural {
            pattern: Pattern::Marble { octaves: 1, strength: 0.0 },
            colors: [Rgb::ZERO, Rgb::ONE],
            space: TexSpace::Uv,
            frequency: k,
        };
        let r = TextureRef::procedural("waves", marble.clone());
        let bump = MaterialTextures { bump: Some((Texture::procedural(marble, &r), a)), ..Default::default() };
        for i in 0..20 {
            let uv = Vec2::new(i as f32 * 0.049, 0.3);
            let n = bump.shading_normal(&plane_point(uv, s));
            let hu = a * 0.5 * k * (k * uv.x).cos();
            let expected = Vec3::new(-s * hu, 0.0, s * s).normalize();
            assert!((n - expected).length() < 1e-3, "u = {}: {n} vs {expected}", uv.x);
        }
    }

    /// A linear ramp image (texel i = c·i) under bilinear filtering has h_u = c·W.
    #[test]
    fn bump_image_ramp_gives_its_slope() {
        let (w, c, scale) = (16u32, 0.01_f32, 0.5_f32);
        let image = Arc::new(MipMap::new(w, 1, (0..w).map(|i| Vec4::splat(c * i as f32)).collect()));
        let mut r = TextureRef::procedural(
            "ramp",
            Procedural { pattern: Pattern::Checker, colors: [Rgb::ZERO; 2], space: TexSpace::Uv, frequency: 1.0 },
        );
        r.procedural = None;
        r.wrap = [Wrap::ClampToEdge; 2];
        let t = MaterialTextures { bump: Some((Texture::image(image, &r), scale)), ..Default::default() };
        let n = t.shading_normal(&plane_point(Vec2::new(0.5, 0.5), 1.0));
        let hu = scale * c * w as f32;
        assert!((n - Vec3::new(-hu, 0.0, 1.0).normalize()).length() < 1e-5, "{n}");
    }

    #[test]
    fn flat_normal_map_keeps_the_normal_and_tilts_follow_the_tangent() {
        let flat = Arc::new(MipMap::new(1, 1, vec![Vec4::new(0.5, 0.5, 1.0, 1.0)]));
        let right = Arc::new(MipMap::new(1, 1, vec![Vec4::new(1.0, 0.5, 0.5, 1.0)]));
        let up = Arc::new(MipMap::new(1, 1, vec![Vec4::new(0.5, 1.0, 0.5, 1.0)]));
        let r = TextureRef { procedural: None, ..TextureRef::procedural("n", dummy()) };
        let q = TexPoint { tangent: Some(Vec4::new(1.0, 0.0, 0.0, 1.0)), ..plane_point(Vec2::splat(0.5), 1.0) };
        let map = |m: &Arc<MipMap>| MaterialTextures {
            normal: Some((Texture::image(m.clone(), &r), 1.0)),
            ..Default::default()
        };
        assert!((map(&flat).shading_normal(&q) - Vec3::Z).length() < 1e-6);
        assert!((map(&right).shading_normal(&q) - Vec3::X).length() < 1e-6);
        // Green is +Y = N × T·w.
        assert!((map(&up).shading_normal(&q) - Vec3::Y).length() < 1e-6);
        let q = TexPoint { tangent: Some(Vec4::new(1.0, 0.0, 0.0, -1.0)), ..q };
        assert!((map(&up).shading_normal(&q) + Vec3::Y).length() < 1e-6);
        // No tangents: T = ∂p/∂u and B toward decreasing v (here −∂p/∂v = −y).
        let q = TexPoint { tangent: None, ..q };
        assert!((map(&up).shading_normal(&q) + Vec3::Y).length() < 1e-6);
    }

    fn dummy() -> Procedural {
        Procedural { pattern: Pattern::Checker, colors: [Rgb::ZERO; 2], space: TexSpace::Uv, frequency: 1.0 }
    }

    #[test]
    fn uv_transform_scales_rotates_then_offsets() {
        let r = TextureRef {
            transform: UvTransform {
                offset: Vec2::new(0.5, 0.25),
                rotation: std::f32::consts::FRAC_PI_2,
                scale: Vec2::new(2.0, 3.0),
            },
            ..TextureRef::procedural("t", dummy())
        };
        let t = Texture::procedural(dummy(), &r);
        // (1, 0) → scale (2, 0) → rotate (0, −2) → offset (0.5, −1.75).
        assert!((t.transformed(Vec2::X) - Vec2::new(0.5, -1.75)).length() < 1e-6);
        // (0, 1) → (0, 3) → (3, 0) → (3.5, 0.25).
        assert!((t.transformed(Vec2::Y) - Vec2::new(3.5, 0.25)).length() < 1e-6);
    }

    #[test]
    fn degenerate_uvs_fall_back_without_nan() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(triangle_frame(p, [Vec2::ZERO; 3]).is_none());
        assert!(triangle_frame(p, [Vec2::ZERO, Vec2::X, Vec2::X * 2.0]).is_none(), "collinear UVs");
        let (u, v) = fallback_frame(Vec3::Z);
        assert!(u.is_finite() && v.is_finite() && (u.cross(v) - Vec3::Z).length() < 1e-6);
        let (du, dv, s) = triangle_frame(p, [Vec2::ZERO, Vec2::X * 0.5, Vec2::Y * 0.25]).unwrap();
        assert_eq!((du, dv), (Vec3::X * 2.0, Vec3::Y * 4.0));
        assert!((s - (0.125f32 / 1.0).sqrt()).abs() < 1e-6);
        // A bump map on the fallback frame stays finite.
        let bump = MaterialTextures {
            bump: Some((
                Texture::procedural(
                    Procedural { pattern: Pattern::Noise, ..dummy() },
                    &TextureRef::procedural("n", dummy()),
                ),
                1.0,
            )),
            ..Default::default()
        };
        let q = TexPoint::at(Vec3::new(0.3, 0.2, 0.0), Vec3::Z);
        assert!(bump.shading_normal(&q).is_finite());
    }
}
