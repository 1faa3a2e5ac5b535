//! Whitted's recursive ray tracer (T. Whitted, "An Improved Illumination Model for
//! Shaded Display", CACM 23(6), 1980; Rendering Algorithms, "Shadows", "Mirror
//! reflection", "Specular refraction", "Implementation").
//!
//! The radiance arriving along a ray that hits x is
//!
//! L = Lₑ(x) + Σ_lights f_r·E⊥·cosθ·V + kₛ·Lᵢ(x, r) (mirrors, Phong's mirror term)
//!   + F·Lᵢ(x, r) + (1 − F)·Lᵢ(x, t) (dielectrics; F = 1 and no t under TIR),
//!
//! with V the shadow ray's visibility (0 or 1; with transmissive shadows the product
//! of (1 − F)·tint over the dielectrics crossed, and their Beer–Lambert absorption),
//! and each Lᵢ the same sum one level deeper, up to `max_depth` levels. Because L is
//! linear in every Lᵢ, the recursion is run as a stack of branches, each carrying its
//! throughput (the product of the weights above it): a branch adds
//! throughput·(Lₑ + direct) and pushes its children. A child whose throughput (max
//! over channels) falls under `throughput_cutoff` is not traced; a ray travelling
//! inside an absorbing dielectric is weighted by exp(−σ·ℓ) over its length ℓ there.
//!
//! What a scene does not need costs nothing: no Fresnel or media work on opaque
//! materials, no shadow rays for lights behind the surface or for materials that
//! reflect no light (ρ = kₛ = 0), no recursion from materials with no mirror term.
//!
//! Textures ([`crate::shading::texture`]) are decoded when the integrator is set up;
//! a hit on a textured material gets its texture coordinates and footprint (from the
//! ray cone each branch carries), its shading normal from the normal and bump maps,
//! and its diffuse, specular and emission multiplied by their textures. Hits on
//! untextured materials do none of this.

use glam::Vec3;

use super::camera::Cone;
use super::stats::{RayKind, RenderStats};
use crate::accel::{Accel, Hit};
use crate::color::Rgb;
use crate::geom::shape::SurfacePoint;
use crate::geom::{Ray, spawn_ray, spawn_ray_to};
use crate::scene::Scene;
use crate::scene::settings::{AcneMethod, FresnelModel};
use crate::shading::material::Phong;
use crate::shading::material::{Material, Mirror, Model};

use crate::shading::material::mirror::mirror;
use crate::shading::texture::{MaterialTextures, TexPoint, TextureSet};
use crate::shading::{IorStack, LightColor, LightSample, Lobe, Normals};
use crate::{Error, Result};

/// Most surfaces one transmissive shadow ray passes before it counts as blocked.
pub const MAX_SHADOW_SURFACES: usize = 64;

/// A branch of the ray tree waiting to be traced.
#[derive(Clone, Copy, Debug)]
pub(super) struct Branch {
    ray: Ray,
    /// The surface point the ray leaves (the camera for camera rays): the segment to the
    /// next hit is measured from here, not from the offset origin.
    from: Vec3,
    throughput: Rgb,
    media: IorStack,
    depth: u32,
    /// The ray's cone (texture footprints).
    cone: Cone,
}

/// The integrator over one scene and its accelerator.
pub(super) struct Whitted<'a> {
    pub(super) scene: &'a Scene,
    pub(super) accel: &'a dyn Accel,
    /// Material index per geometry; `scene.materials.len()` stands for [`Self::default`].
    pub(super) material_of: Vec<u32>,
    pub(super) default: Material,
    pub(super) max_depth: u32,
    pub(super) cutoff: f32,
    pub(super) acne: AcneMethod,
    pub(super) fresnel: FresnelModel,
    pub(super) transmissive_shadows: bool,
    /// Decoded textures per material.
    pub(super) textures: TextureSet,
    /// Per light of `scene.lights`, its colour.
    pub(super) light_colors: Vec<LightColor>,
}

/// The textures of a hit and its texture-space data.
pub(super) type Textured<'t> = Option<(&'t MaterialTextures, TexPoint)>;

impl<'a> Whitted<'a> {
    /// Sets up the integrator. Shapes without a [`crate::scene::Surface`] get a grey
    /// Lambertian material.
    ///
    /// # Errors
    /// [`Error::Invalid`] when a surface names a material that does not exist;
    /// [`Error::Load`] for a texture image that cannot be read or decoded.
    pub(super) fn new(scene: &'a Scene, accel: &'a dyn Accel) -> Result<Self> {
        let count = scene.materials.len();
        let default_id = u32::try_from(count).map_err(|_| Error::Invalid("more than 2³² materials".into()))?;
        let material_of = (0..scene.geometry_count())
            .map(|g| {
                let m = scene.surface(g as u32).map_or(default_id, |s| s.material);
                if scene.surface(g as u32).is_some() && m as usize >= count {
                    Err(Error::Invalid(format!("shape {g} uses material {m}, but the scene has {count} materials")))
                } else {
                    Ok(m)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let s = &scene.settings;
        Ok(Whitted {
            scene,
            accel,
            material_of,
            default: Material::default(),
            max_depth: s.max_depth,
            cutoff: s.throughput_cutoff,
            acne: s.acne,
            fresnel: s.fresnel,
            transmissive_shadows: s.transmissive_shadows,
            textures: TextureSet::load(&scene.materials, &s.limits())?,
            light_colors: scene.lights.iter().map(|l| LightColor::new(l.illuminant())).collect(),
        })
    }

    #[inline]
    pub(super) fn material_id(&self, hit: &Hit) -> u32 {
        self.material_of.get(hit.geom_id as usize).copied().unwrap_or(u32::MAX)
    }

    #[inline]
    pub(super) fn material(&self, id: u32) -> &Material {
        self.scene.materials.get(id as usize).unwrap_or(&self.default)
    }

    /// The textures of material `id` at the hit `sp` of a ray of unit direction `d`
    /// whose cone is `width` wide there, with the shading normal of `sp` replaced by
    /// the normal or bump map's; `None` (and no work) for untextured materials.
    pub(super) fn textured(&self, id: u32, sp: &mut SurfacePoint, hit: &Hit, d: Vec3, width: f32) -> Textured<'_> {
        let t = self.textures.get(id)?;
        let q = self.scene.tex_point(sp, hit, d, width);
        if t.perturbs_normal() {
            sp.ns = t.shading_normal(&q);
        }
        Some((t, q))
    }

    /// The radiance arriving along the camera ray `ray`, whose closest hit is `hit`,
    /// with the camera's ray `cone`. `stack` is scratch space, reused across calls.
    pub(super) fn radiance(
        &self,
        ray: &Ray,
        hit: Option<Hit>,
        cone: Cone,
        stack: &mut Vec<Branch>,
        stats: &mut RenderStats,
    ) -> Rgb {
        stack.clear();
        let mut l = Rgb::ZERO;
        let camera = Branch { ray: *ray, from: ray.o, throughput: Rgb::ONE, media: IorStack::VACUUM, depth: 0, cone };
        self.shade(&camera, hit, &mut l, stack, stats);
        while let Some(branch) = stack.pop() {
            let hit = self.accel.intersect(&branch.ray);
            self.shade(&branch, hit, &mut l, stack, stats);
        }
        l
    }

    /// Adds the branch's own contribution to `l` and pushes its children.
    fn shade(&self, b: &Branch, hit: Option<Hit>, l: &mut Rgb, stack: &mut Vec<Branch>, stats: &mut RenderStats) {
        stats.max_depth_reached = stats.max_depth_reached.max(b.depth);
        let Some(hit) = hit else { return };
        let mut sp = self.scene.surface_point(&b.ray, &hit);
        // Beer–Lambert over the segment travelled inside the current medium.
        let dist = (sp.p - b.from).length();
        let throughput = b.throughput * self.absorption(&b.media, dist);
        if throughput == Rgb::ZERO {
            return;
        }
        let d = b.ray.d.normalize();
        let id = self.material_id(&hit);
        let material = self.material(id);
        let textured = self.textured(id, &mut sp, &hit, d, b.cone.width_at(dist));
        let normals = Normals::new(sp.ng, sp.ns, d);
        let mut local = material.emission;
        if let Some((t, q)) = &textured {
            local = t.emission(local, q);
        }
        let cone = b.cone.continued(dist);
        let mut push = |lobe: Lobe, kind: RayKind, media: IorStack, stats: &mut RenderStats| {
            self.push(&sp, lobe, kind, throughput, media, (b.depth, cone), stack, stats);
        };
        match &material.model {
            Model::Phong(phong) => {
                let phong = match &textured {
                    Some((t, q)) => t.phong_at(phong, q),
                    None => std::borrow::Cow::Borrowed(phong),
                };
                let phong = phong.as_ref();
                if phong.is_lit() {
                    local += self.direct(phong, &sp, &normals, -d, stats);
                }
                if phong.mirror != Rgb::ZERO {
                    push(mirror(&normals, d, phong.mirror), RayKind::Reflection, b.media, stats);
                }
            }
            Model::Mirror(Mirror { reflectance }) => {
                push(mirror(&normals, d, *reflectance), RayKind::Reflection, b.media, stats)
            }
            Model::Dielectric(dielectric) => {
                let s = dielectric.scatter(id, &normals, d, &b.media, self.fresnel);
                stats.tir_events += u64::from(s.tir);
                push(s.reflected, RayKind::Reflection, b.media, stats);
                if let Some((lobe, inside)) = s.transmitted {
                    push(lobe, RayKind::Refraction, inside, stats);
                }
            }
        }
        *l += throughput * local;
    }

    /// Queues the child `lobe` unless its weight is zero, it would exceed `max_depth`
    /// or its throughput falls under the cutoff.
    #[allow(clippy::too_many_arguments)]
    fn push(
        &self,
        sp: &SurfacePoint,
        lobe: Lobe,
        kind: RayKind,
        throughput: Rgb,
        media: IorStack,
        (depth, cone): (u32, Cone),
        stack: &mut Vec<Branch>,
        stats: &mut RenderStats,
    ) {
        let throughput = throughput * lobe.weight;
        if !self.admit(throughput.max_element(), depth, kind, stats) {
            return;
        }
        let ray = spawn_ray(sp.p, sp.p_error, sp.ng, lobe.dir, self.acne);
        stack.push(Branch { ray, from: sp.p, throughput, media, depth: depth + 1, cone });
    }

    /// Whether a child of a branch at `depth`, with largest throughput component `m`,
    /// is traced: not when `m` is zero or NaN, past `max_depth` or under the cutoff
    /// (each counted in `stats`); an admitted child is counted as a ray of `kind`.
    /// Shared by RGB and spectral transport.
    pub(super) fn admit(&self, m: f32, depth: u32, kind: RayKind, stats: &mut RenderStats) -> bool {
        if m.is_nan() || m <= 0.0 {
            return false;
        }
        if depth >= self.max_depth {
            stats.depth_limited += 1;
            return false;
        }
        if m < self.cutoff {
            stats.cut_branches += 1;
            return false;
        }
        stats.count(kind);
        true
    }

    /// exp(−σ·ℓ) of the innermost medium over length `length`; 1 outside absorbers.
    fn absorption(&self, media: &IorStack, length: f32) -> Rgb {
        let Some(id) = media.top_material() else { return Rgb::ONE };
        match &self.material(id).model {
            Model::Dielectric(d) => d.attenuation.map_or(Rgb::ONE, |a| a.transmittance(length)),
            _ => Rgb::ONE,
        }
    }

    /// Σ over lights of f_r·E⊥·cosθ·V at `sp`, seen from `wo`.
    fn direct(&self, phong: &Phong, sp: &SurfacePoint, normals: &Normals, wo: Vec3, stats: &mut RenderStats) -> Rgb {
        let mut l = Rgb::ZERO;
        for (light, color) in self.scene.lights.iter().zip(&self.light_colors) {
            let Some(sample) = light.sample(sp.p) else { continue };
            // Lights behind the surface (geometric or shaded) give nothing.
            if normals.ng.dot(sample.wi) <= 0.0 || normals.ns.dot(sample.wi) <= 0.0 {
                continue;
            }
            let f = phong.reflected(normals.ns, wo, sample.wi, sample.irradiance * color.tint);
            if f == Rgb::ZERO {
                continue;
            }
            let v = self.visibility(sp, &sample, stats);
            l += f * v;
        }
        l
    }

    /// The shadow ray toward `light` from `sp`: `None` when the light is no farther
    /// than the acne method's start.
    pub(super) fn shadow_ray(&self, sp: &SurfacePoint, light: &LightSample) -> Option<Ray> {
        match light.position {
            Some(x) => spawn_ray_to(sp.p, sp.p_error, sp.ng, x, self.acne),
            None => Some(spawn_ray(sp.p, sp.p_error, sp.ng, light.wi, self.acne)),
        }
    }

    /// V: 1 (unoccluded) or 0; with transmissive shadows, the product over the
    /// dielectrics the shadow ray passes of (1 − F)·tint and, for each segment inside
    /// an absorbing one, exp(−σ·ℓ). Opaque surfaces block.
    fn visibility(&self, sp: &SurfacePoint, light: &LightSample, stats: &mut RenderStats) -> Rgb {
        let Some(mut ray) = self.shadow_ray(sp, light) else { return Rgb::ONE };
        if !self.transmissive_shadows {
            stats.count(RayKind::Shadow);
            return if self.accel.occluded(&ray) { Rgb::ZERO } else { Rgb::ONE };
        }
        let mut t = Rgb::ONE;
        let mut from = sp.p;
        for _ in 0..MAX_SHADOW_SURFACES {
            stats.count(RayKind::Shadow);
            let Some(hit) = self.accel.intersect(&ray) else { return t };
            let Model::Dielectric(d) = &self.material(self.material_id(&hit)).model else { return Rgb::ZERO };
            let sp = self.scene.surface_point(&ray, &hit);
            let normals = Normals::new(sp.ng, sp.ns, ray.d);
            t *= d.shadow_transmittance(normals.cos_theta(ray.d), normals.entering, self.fresnel);
            if let (false, Some(a)) = (normals.entering, d.attenuation) {
                t *= a.transmittance((sp.p - from).length());
            }
            from = sp.p;
            if t.max_element() <= 0.0 {
                return Rgb::ZERO;
            }
            match self.shadow_ray(&sp, light) {
                Some(next) => ray = next,
                None => return t,
            }
        }
        Rgb::ZERO
    }
}
