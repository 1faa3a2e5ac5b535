//! Direct lighting: Σ over lights of f_r·E·cosθ·V at a hit, its shadow rays, and the
//! area lights that rays see.
//!
//! A point light (or spot, or directional) gives one direction and one shadow ray. An
//! area light of radiance L gives N = `samples` directions ωₖ, stratified over the
//! light ([`stratified`], rotated per shading point and light by the branch's seed) and
//! drawn by [`AreaShape::sample`]: each is a light sample of irradiance
//! E⊥ₖ = L·weightₖ/N toward its point on the light, and goes through the same
//! material evaluation and shadow ray as a point light's. So every material that
//! reflects light ([`Model::eval`]) is lit by area lights, and transmissive shadows
//! filter them too. The environment, when it is a light, gives `samples` directions
//! ([`crate::shading::environment_light`]) the same way, toward infinity, each of
//! irradiance L(ω)·weight/N. The emitting meshes, one light ([`MeshLight`]), give
//! `samples` points on their triangles, each of irradiance Lₑ(x)·weight/N toward a
//! point just off the triangle, so that the emitter does not shadow its own light.
//!
//! In RGB, a whole pixel's shadow rays wait to be answered together ([`Deferred`], see
//! there; not with transmissive shadows); otherwise the shadow rays of one light's samples at one
//! point leave together ([`ShadowBatch`], Embree's occlusion packets) when they are
//! enough for the backend to answer them faster
//! ([`crate::accel::Accel::occlusion_batch_size`]: a full packet of 8 on Embree, never
//! on our BVH, whose batch traversal gains too little), the same bits as one at a time;
//! point lights' single rays, and every ray with transmissive shadows (which follows
//! each through the glass it meets), go one by one.

use super::shadow_batch::ShadowBatch;
use super::{Branch, Deferred, Out, Shading, Whitted};
use crate::accel::Hit;
use crate::color::Rgb;
use crate::geom::{Ray, SpawnPoint, SplitMix64};
use crate::integrator::stats::{RayKind, RenderStats};
use crate::shading::area_light::{AreaLight, stratified};
use crate::shading::light::Light;
use crate::shading::material::Brdf;
use crate::shading::radiance::Radiance;
use crate::shading::{LightColor, LightSample, Normals};

#[cfg(doc)]
use crate::shading::{area_light::AreaShape, material::Model, mesh_light::MeshLight};

/// Most surfaces one transmissive shadow ray passes before it counts as blocked.
pub const MAX_SHADOW_SURFACES: usize = 64;

/// What a shadow ray found between a surface point and a light.
enum Visibility<R> {
    /// Something opaque (or too much glass) is in the way.
    Blocked,
    /// Nothing is.
    Clear,
    /// Dielectrics are, which let this fraction through (transmissive shadows).
    Filtered(R),
}

/// Where a light sample's term goes: to the sum at once (`later` is `None`), or to the
/// pixel's record, behind its shadow ray, as light `light`'s.
struct Sink<'d, R> {
    later: Option<&'d mut Deferred<R>>,
    light: u32,
}

/// The rotation of light `index`'s stratified samples at a shading point seeded `seed`.
#[inline]
fn shift(seed: u64, index: usize) -> (f32, f32) {
    let mut rng = SplitMix64(seed ^ (index as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03));
    (rng.next_f32(), rng.next_f32())
}

impl Whitted<'_> {
    /// Adds to `l` what the hit `s` of a branch at `depth`, seeded `seed`, gives its
    /// sample before its children: throughput·(Lₑ + Σ over lights f_r·E⊥·cosθ·V), or in
    /// deferred mode records it with its direct terms, waiting for their shadow rays.
    pub(super) fn add_local<R: Radiance>(
        &self,
        s: &Shading,
        throughput: R,
        (depth, seed): (u32, u64),
        wl: &R::Wavelengths,
        l: &mut Out<R>,
        stats: &mut RenderStats,
    ) {
        let emitted = R::emitted(s.emission, wl);
        let reflects = s.model.reflects_light();
        match l {
            Out::Now(l) => {
                let local = if reflects {
                    let direct = self.direct(s, seed, wl, None, stats);
                    Some(match emitted {
                        Some(mut e) => {
                            e += direct;
                            e
                        }
                        None => direct,
                    })
                } else {
                    emitted
                };
                if let Some(e) = local {
                    **l += throughput * e;
                }
            }
            Out::Later(d) => {
                let terms = d.start_hit(depth);
                if reflects {
                    self.direct(s, seed, wl, Some(d), stats);
                }
                d.hit(throughput, emitted, terms, reflects);
            }
        }
    }

    /// Σ over lights of f_r·E⊥·cosθ·V at the hit `s`, seen along `-s.d`; `seed` rotates
    /// the area lights' samples. With `later`, each term f_r·E⊥·cosθ is recorded there
    /// behind its shadow ray instead, and the sum returned is meaningless.
    pub(super) fn direct<R: Radiance>(
        &self,
        s: &Shading,
        seed: u64,
        wl: &R::Wavelengths,
        mut later: Option<&mut Deferred<R>>,
        stats: &mut RenderStats,
    ) -> R {
        let mut l = R::zero(wl);
        let mut albedo = None;
        for (index, (light, color)) in self.scene.lights.iter().zip(&self.light_colors).enumerate() {
            let mut to = Sink { later: later.as_deref_mut(), light: index as u32 };
            match light {
                Light::Area(area) => {
                    self.area(s, area, (color, shift(seed, index)), &mut albedo, (&mut l, &mut to), wl, stats);
                }
                _ => {
                    if let Some(sample) = light.sample(s.sp.p) {
                        self.add_light(s, &sample, color, &mut albedo, (&mut l, &mut to), wl, stats);
                    }
                }
            }
        }
        let lights = self.scene.lights.len();
        if let (Some(map), Some((light, color))) = (&self.environment, &self.environment_light) {
            let shift = shift(seed, lights);
            let n = self.light_samples.unwrap_or(light.samples).max(1);
            let mut to = Sink { later: later.as_deref_mut(), light: lights as u32 };
            let mut batch = self.batch(n, l, &to);
            for i in 0..n {
                let Some(x) = light.sample(s.normals.ns, stratified(i, n, shift)) else { continue };
                let radiance = map.radiance(x.wi, 0.0);
                if radiance == Rgb::ZERO {
                    continue;
                }
                let sample = LightSample { wi: x.wi, position: None, irradiance: radiance * (x.weight / n as f32) };
                self.add_sample(s, &sample, color, &mut albedo, (&mut l, &mut batch, &mut to), wl, stats);
            }
            if let Some(b) = batch {
                l = b.finish(self.accel, stats);
            }
        }
        if let Some((light, color)) = &self.mesh_light {
            let shift = shift(seed, lights + 1);
            let n = self.light_samples.unwrap_or(light.samples).max(1);
            let mut to = Sink { later, light: lights as u32 + 1 };
            let mut batch = self.batch(n, l, &to);
            let mut seen = light.seen_from(s.sp.p);
            for i in 0..n {
                let Some(x) = seen.sample(stratified(i, n, shift)) else { continue };
                // Behind the surface: no texture lookup (add_light would refuse it too).
                if !s.normals.sees(x.wi) {
                    continue;
                }
                let radiance = self.mesh_emission(light, &x);
                if radiance == Rgb::ZERO {
                    continue;
                }
                let irradiance = radiance * (x.weight / n as f32);
                let sample = LightSample { wi: x.wi, position: Some(x.target), irradiance };
                self.add_sample(s, &sample, color, &mut albedo, (&mut l, &mut batch, &mut to), wl, stats);
            }
            if let Some(b) = batch {
                l = b.finish(self.accel, stats);
            }
        }
        l
    }

    /// Adds to `l` what the area light `area` gives the hit `s`: its `samples`
    /// stratified directions, rotated by `shift`, each weighted 1/N.
    #[allow(clippy::too_many_arguments)]
    fn area<R: Radiance>(
        &self,
        s: &Shading,
        area: &AreaLight,
        (color, shift): (&LightColor, (f32, f32)),
        albedo: &mut Option<R::Albedo>,
        (l, to): (&mut R, &mut Sink<R>),
        wl: &R::Wavelengths,
        stats: &mut RenderStats,
    ) {
        let n = self.light_samples.unwrap_or(area.samples).max(1);
        let per_sample = area.radiance / n as f32;
        let mut batch = self.batch(n, *l, to);
        for i in 0..n {
            let Some(x) = area.shape.sample(s.sp.p, stratified(i, n, shift)) else { continue };
            let sample = LightSample { wi: x.wi, position: Some(x.point), irradiance: per_sample * x.weight };
            self.add_sample(s, &sample, color, albedo, (l, &mut batch, to), wl, stats);
        }
        if let Some(b) = batch {
            *l = b.finish(self.accel, stats);
        }
    }

    /// Adds to `l` the radiance the hit `s` reflects from one light sample: f_r·E⊥·cosθ·V,
    /// nothing for lights behind the surface (geometric or shaded normal) or materials
    /// that reflect none of it, and no shadow ray then. `albedo` caches the material's
    /// upsampled colours over the hit's samples.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn add_light<R: Radiance>(
        &self,
        s: &Shading,
        sample: &LightSample,
        color: &LightColor,
        albedo: &mut Option<R::Albedo>,
        (l, to): (&mut R, &mut Sink<R>),
        wl: &R::Wavelengths,
        stats: &mut RenderStats,
    ) {
        let Some(f) = self.reflected(s, sample, color, albedo, wl) else { return };
        if let Some(d) = to.later.as_deref_mut() {
            // Counted when the pixel's rays are answered.
            d.term(f, Self::shadow_ray(&s.from, sample), to.light);
            return;
        }
        match self.visibility(&s.from, sample, wl, stats) {
            Visibility::Blocked => {}
            Visibility::Clear => *l += f,
            Visibility::Filtered(t) => *l += f * t,
        }
    }

    /// A batch for a light's `n` samples, adding to `sum`, where batches pay
    /// ([`Whitted::batch_from`]) and the terms are not deferred to the pixel's; `None`
    /// sends them one by one (or to the pixel's record).
    #[inline]
    fn batch<R: Radiance>(&self, n: u32, sum: R, to: &Sink<R>) -> Option<ShadowBatch<R>> {
        (to.later.is_none() && n as usize >= self.batch_from).then(|| ShadowBatch::new(sum))
    }

    /// [`Self::add_light`] to `l`, or through `batch` when there is one (the sum is then
    /// the batch's, until it finishes): the shadow ray waits to be answered with the
    /// light's other samples.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn add_sample<R: Radiance>(
        &self,
        s: &Shading,
        sample: &LightSample,
        color: &LightColor,
        albedo: &mut Option<R::Albedo>,
        (l, batch, to): (&mut R, &mut Option<ShadowBatch<R>>, &mut Sink<R>),
        wl: &R::Wavelengths,
        stats: &mut RenderStats,
    ) {
        let Some(batch) = batch else { return self.add_light(s, sample, color, albedo, (l, to), wl, stats) };
        if let Some(f) = self.reflected(s, sample, color, albedo, wl) {
            batch.push(f, Self::shadow_ray(&s.from, sample), self.accel, stats);
        }
    }

    /// f_r·E⊥·cosθ of one light sample at the hit `s`, before its shadow ray: `None` for
    /// lights behind the surface (geometric or shaded normal) and materials that reflect
    /// none of it.
    #[inline]
    fn reflected<R: Radiance>(
        &self,
        s: &Shading,
        sample: &LightSample,
        color: &LightColor,
        albedo: &mut Option<R::Albedo>,
        wl: &R::Wavelengths,
    ) -> Option<R> {
        let normals = &s.normals;
        if !normals.sees(sample.wi) {
            return None;
        }
        let brdf: Brdf = s.model.eval(normals.ns, -s.d, sample.wi)?;
        let cos = normals.ns.dot(sample.wi).max(0.0);
        let albedo = albedo.get_or_insert_with(|| R::albedo(&brdf, wl));
        let f = R::reflected(&brdf, albedo, cos, R::light(sample.irradiance, color, wl));
        (!f.is_black()).then_some(f)
    }

    /// What branch `b` sees of the area lights before its closest hit `hit` (or before
    /// its range ends, when it hits nothing): the nearest light's radiance times the
    /// branch's throughput (absorbed on the way inside a medium), or `None` when no
    /// light is nearer.
    pub(super) fn light_seen<R: Radiance>(&self, b: &Branch<R>, hit: Option<&Hit>, wl: &R::Wavelengths) -> Option<R> {
        let ray = &b.ray;
        let mut nearest: Option<(f32, usize)> = None;
        for &i in &self.area_lights {
            let Some(area) = self.scene.lights[i].as_area() else { continue };
            let t_max = nearest.map_or_else(|| hit.map_or(ray.t_max, |h| h.t), |(t, _)| t);
            if let Some(t) = area.shape.hit(ray.o, ray.d, ray.t_min, t_max) {
                nearest = Some((t, i));
            }
        }
        let (t, i) = nearest?;
        let area = self.scene.lights[i].as_area()?;
        let mut throughput = b.throughput;
        if let Some(a) = self.medium(&b.media) {
            throughput = throughput.absorbed(a, (ray.o + t * ray.d - b.from).length(), wl);
        }
        Some(throughput * R::light(area.radiance, &self.light_colors[i], wl))
    }

    /// The shadow ray toward `light` from `from`: `None` when the light is no farther
    /// than the acne method's start. Inlined, as [`Light::sample`] is: out of line, the
    /// light sample went through memory and was read back in wider loads than its
    /// stores, which cannot be forwarded.
    #[inline(always)]
    fn shadow_ray(from: &SpawnPoint, light: &LightSample) -> Option<Ray> {
        match light.position {
            Some(x) => from.ray_to(x),
            None => Some(from.ray(light.wi)),
        }
    }

    /// V between `sp` and `light`: blocked or clear; with transmissive shadows, the
    /// product over the dielectrics the shadow ray passes of (1 − F)·tint and, for
    /// each segment inside an absorbing one, exp(−σ·ℓ). Opaque surfaces block.
    fn visibility<R: Radiance>(
        &self,
        at: &SpawnPoint,
        light: &LightSample,
        wl: &R::Wavelengths,
        stats: &mut RenderStats,
    ) -> Visibility<R> {
        let Some(mut ray) = Self::shadow_ray(at, light) else { return Visibility::Clear };
        if !self.transmissive_shadows {
            stats.count(RayKind::Shadow);
            return if self.accel.occluded(&ray) { Visibility::Blocked } else { Visibility::Clear };
        }
        let mut t = R::one(wl);
        let mut from = at.point();
        for _ in 0..MAX_SHADOW_SURFACES {
            stats.count(RayKind::Shadow);
            let Some(hit) = self.accel.intersect(&ray) else { return Visibility::Filtered(t) };
            let Some(d) = self.material(self.material_id(&hit)).model.as_dielectric() else {
                return Visibility::Blocked;
            };
            let sp = self.scene.surface_point(&ray, &hit);
            let normals = Normals::new(sp.ng, sp.ns, ray.d);
            t = t.shadow_filtered(d, (normals.cos_theta(ray.d), normals.entering), self.fresnel, wl);
            if let (false, Some(a)) = (normals.entering, &d.attenuation) {
                t = t.absorbed(a, (sp.p - from).length(), wl);
            }
            from = sp.p;
            if t.max_value() <= 0.0 {
                return Visibility::Blocked;
            }
            match Self::shadow_ray(&SpawnPoint::new(sp.p, sp.p_error, sp.ng, self.acne), light) {
                Some(next) => ray = next,
                None => return Visibility::Filtered(t),
            }
        }
        Visibility::Blocked
    }
}
