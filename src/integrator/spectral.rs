//! Spectral Whitted transport with hero-wavelength sampling (A. Wilkie et al., "Hero
//! Wavelength Spectral Sampling", EGSR 2014; pbrt-v4 `SampledWavelengths`).
//!
//! The same ray tree as [`super::whitted`], with every throughput a [`Spectrum`] over
//! the camera sample's N [`Wavelengths`] instead of an RGB triple: reflectances and
//! tints are upsampled by Smits, lights by Smits·D65 (Smits·Planck for blackbody
//! lights), Beer–Lambert absorption is exp(−σ(λ)·ℓ) with the attenuation colour
//! upsampled. All N wavelengths share one ray as long as they would follow the same
//! path:
//!
//! * non-dispersive materials: one ray for all wavelengths, scalar Fresnel weights;
//! * a dispersive interface *reflects* every wavelength into the same mirror direction,
//!   so the reflected child keeps all N, each weighted by its own F(λᵢ);
//! * a dispersive interface *refracts* each wavelength its own way: the refracted child
//!   keeps only the hero λ₀, weighted ×N ([`Spectrum::hero_only`]), and from then on the
//!   path is traced for λ₀ alone (later dispersive interfaces use n(λ₀)). λ₀ is uniform
//!   over 360–830 nm, so this is unbiased; the colour noise it adds is averaged out by
//!   the pixel's samples, whose heroes are stratified over the spectrum.
//! * thin-walled dispersive sheets do not bend light: all wavelengths go on, with
//!   per-wavelength weights.
//!
//! Textures act as in RGB transport: the looked-up RGB colours are upsampled like the
//! material's own (`wl.reflectance`, `wl.illuminant` for emission).

use glam::Vec3;

use super::camera::Cone;
use super::stats::{RayKind, RenderStats};
use super::whitted::{MAX_SHADOW_SURFACES, Whitted};
use crate::accel::Hit;
use crate::color::Rgb;
use crate::geom::shape::SurfacePoint;
use crate::geom::{Ray, spawn_ray};
use crate::shading::material::Model;
use crate::shading::material::{Dielectric, Mirror, Phong};

use crate::shading::spectrum::{Spectrum, Wavelengths};
use crate::shading::{IorStack, LightSample, Normals};

/// A branch of the spectral ray tree waiting to be traced.
#[derive(Clone, Copy, Debug)]
pub(super) struct SpectralBranch<const C: usize> {
    ray: Ray,
    from: Vec3,
    throughput: Spectrum<C>,
    media: IorStack,
    depth: u32,
    /// Only the hero wavelength is alive (the path has been refracted by a dispersive
    /// interface).
    hero: bool,
    /// The ray's cone (texture footprints).
    cone: Cone,
}

/// A child about to be queued.
struct Child<const C: usize> {
    dir: Vec3,
    throughput: Spectrum<C>,
    media: IorStack,
    kind: RayKind,
    hero: bool,
}

impl<const C: usize> SpectralBranch<C> {
    /// This hero-only branch with its spectra cut down to the hero's one slot.
    fn to_hero(self) -> SpectralBranch<1> {
        let SpectralBranch { ray, from, throughput, media, depth, hero, cone } = self;
        SpectralBranch { ray, from, throughput: Spectrum::splat(1, throughput.values()[0]), media, depth, hero, cone }
    }
}

/// The branches waiting to be traced: those with every wavelength alive, and those
/// left with the hero alone, whose spectra have one slot.
#[derive(Debug, Default)]
pub(super) struct SpectralStacks<const C: usize> {
    full: Vec<SpectralBranch<C>>,
    hero: Vec<SpectralBranch<1>>,
}

impl Whitted<'_> {
    /// The spectral radiance arriving along the camera ray `ray` (closest hit `hit`,
    /// ray cone `cone`) at the wavelengths `wl`. `stacks` is scratch space.
    ///
    /// A branch left with the hero wavelength alone is traced with spectra of one slot
    /// ([`Wavelengths::hero`]), not with N − 1 zeros: the arithmetic is the same for
    /// that slot, and so is the order in which branches are traced (a hero branch's
    /// subtree before its full siblings), so the estimate is the same to the bit.
    pub(super) fn radiance_spectral<const C: usize>(
        &self,
        ray: &Ray,
        hit: Option<Hit>,
        cone: Cone,
        wl: &Wavelengths<C>,
        stacks: &mut SpectralStacks<C>,
        stats: &mut RenderStats,
    ) -> Spectrum<C> {
        let SpectralStacks { full, hero } = stacks;
        full.clear();
        hero.clear();
        let mut l = Spectrum::zero(wl.len());
        let camera = SpectralBranch {
            ray: *ray,
            from: ray.o,
            throughput: Spectrum::splat(wl.len(), 1.0),
            media: IorStack::VACUUM,
            depth: 0,
            hero: wl.len() == 1,
            cone,
        };
        let route = |b: SpectralBranch<C>, full: &mut Vec<_>, hero: &mut Vec<_>| {
            if b.hero { hero.push(b.to_hero()) } else { full.push(b) }
        };
        self.shade_spectral(&camera, hit, wl, &mut l, &mut |b| route(b, full, hero), stats);
        let mut hero_wl = None;
        loop {
            if let Some(branch) = hero.pop() {
                let wl = hero_wl.get_or_insert_with(|| wl.hero());
                let hit = self.accel.intersect(&branch.ray);
                let mut l0 = Spectrum::splat(1, l.values()[0]);
                self.shade_spectral(&branch, hit, wl, &mut l0, &mut |b| hero.push(b), stats);
                l.values_mut()[0] = l0.values()[0];
            } else if let Some(branch) = full.pop() {
                let hit = self.accel.intersect(&branch.ray);
                self.shade_spectral(&branch, hit, wl, &mut l, &mut |b| route(b, full, hero), stats);
            } else {
                return l;
            }
        }
    }

    /// Shades the hit of branch `b` (none: nothing) at the wavelengths `wl`: adds what
    /// it emits and reflects from the lights to `l`, and passes its children to `queue`.
    fn shade_spectral<const C: usize>(
        &self,
        b: &SpectralBranch<C>,
        hit: Option<Hit>,
        wl: &Wavelengths<C>,
        l: &mut Spectrum<C>,
        queue: &mut impl FnMut(SpectralBranch<C>),
        stats: &mut RenderStats,
    ) {
        stats.max_depth_reached = stats.max_depth_reached.max(b.depth);
        let Some(hit) = hit else { return };
        let mut sp = self.scene.surface_point(&b.ray, &hit);
        let mut throughput = b.throughput;
        let dist = (sp.p - b.from).length();
        self.absorb(&b.media, dist, wl, &mut throughput);
        if throughput.is_black() {
            return;
        }
        let d = b.ray.d.normalize();
        let id = self.material_id(&hit);
        let material = self.material(id);
        let textured = self.textured(id, &mut sp, &hit, d, b.cone.width_at(dist));
        let normals = Normals::new(sp.ng, sp.ns, d);
        let mut children: [Option<Child<C>>; 2] = [None, None];
        let keep = |kind, dir, throughput, media, hero| Some(Child { dir, throughput, media, kind, hero });
        let emission = match &textured {
            Some((t, q)) => t.emission(material.emission, q),
            None => material.emission,
        };
        let mut local = if emission == Rgb::ZERO { None } else { Some(wl.illuminant(emission)) };
        match &material.model {
            Model::Phong(phong) => {
                let phong = match &textured {
                    Some((t, q)) => t.phong_at(phong, q),
                    None => std::borrow::Cow::Borrowed(phong),
                };
                let phong = phong.as_ref();
                if phong.is_lit() {
                    let direct = self.direct_spectral(phong, &sp, &normals, -d, wl, stats);
                    local = Some(match local {
                        Some(mut e) => {
                            e += direct;
                            e
                        }
                        None => direct,
                    });
                }
                if phong.mirror != Rgb::ZERO {
                    let t = throughput * wl.reflectance(phong.mirror);
                    children[0] = keep(RayKind::Reflection, normals.reflect(d), t, b.media, b.hero);
                }
            }
            Model::Mirror(Mirror { reflectance }) => {
                let t = throughput * wl.reflectance(*reflectance);
                children[0] = keep(RayKind::Reflection, normals.reflect(d), t, b.media, b.hero);
            }
            Model::Dielectric(dl) => {
                children = self.dielectric(dl, id, &normals, d, b, throughput, wl, stats);
            }
        }
        if let Some(e) = local {
            *l += throughput * e;
        }
        let cone = b.cone.continued(dist);
        for c in children.into_iter().flatten() {
            self.push_spectral(&sp, c, (b.depth, cone), wl, queue, stats);
        }
    }

    /// The reflected and refracted children at a dielectric (see the module's scheme).
    #[allow(clippy::too_many_arguments)]
    fn dielectric<const C: usize>(
        &self,
        dl: &Dielectric,
        id: u32,
        normals: &Normals,
        d: Vec3,
        b: &SpectralBranch<C>,
        throughput: Spectrum<C>,
        wl: &Wavelengths<C>,
        stats: &mut RenderStats,
    ) -> [Option<Child<C>>; 2] {
        let tint = |rgb: Rgb| if rgb == Rgb::ONE { None } else { Some(wl.reflectance(rgb)) };
        let tinted = |t: Spectrum<C>, rgb: Rgb| match tint(rgb) {
            Some(s) => t * s,
            None => t,
        };
        let reflect = |t: Spectrum<C>, hero| Child {
            dir: normals.reflect(d),
            throughput: tinted(t, dl.reflection_tint),
            media: b.media,
            kind: RayKind::Reflection,
            hero,
        };
        let refract = |t: Spectrum<C>, dir, media, hero| Child {
            dir,
            throughput: tinted(t, dl.transmission_tint),
            media,
            kind: RayKind::Refraction,
            hero,
        };
        if !dl.ior.is_dispersive() || b.hero {
            // One index for every live wavelength: n, or n(λ₀) on a hero-only path.
            let n = if dl.ior.is_dispersive() { dl.ior.at(wl.lambdas()[0]) } else { dl.ior.rgb() };
            let s = dl.split(id, normals, d, &b.media, self.fresnel, n);
            stats.tir_events += u64::from(s.tir);
            let r = Some(reflect(throughput.scaled(s.f), b.hero));
            let t = s.transmitted.map(|(dir, media)| refract(throughput.scaled(1.0 - s.f), dir, media, b.hero));
            return [r, t];
        }
        // Dispersive, all wavelengths alive: F(λᵢ) per wavelength for the shared
        // reflection; the refraction continues with the hero alone.
        let n = dl.ior.at_each(wl.lambda_slots());
        let f = Spectrum::from_slots(wl.len(), dl.reflectances(id, normals, d, &b.media, self.fresnel, &n));
        let r = Some(reflect(throughput * f, false));
        // The hero's refraction: its F is f's first entry.
        let s = dl.split(id, normals, d, &b.media, self.fresnel, n[0]);
        stats.tir_events += u64::from(s.tir);
        let t = s.transmitted.map(|(dir, media)| {
            let mut one_minus_f = f;
            one_minus_f.values_mut().iter_mut().for_each(|x| *x = 1.0 - *x);
            if dl.thin_walled {
                // No bending: every wavelength passes along d.
                refract(throughput * one_minus_f, dir, media, false)
            } else {
                stats.hero_splits += 1;
                refract((throughput * one_minus_f).hero_only(), dir, media, true)
            }
        });
        [r, t]
    }

    /// Queues `c` unless its throughput is zero, it would exceed `max_depth` or its
    /// throughput falls under the cutoff. The cutoff compares what the branch adds to
    /// the pixel with what an RGB branch would: the max over wavelengths, except on a
    /// hero-only branch, whose single wavelength carries N times its share (×N from
    /// [`Spectrum::hero_only`]) and is compared at 1/N of it. Compared at full weight,
    /// hero paths ran past the cutoff and traced 19% more rays than RGB (prism, 16
    /// wavelengths) for contributions RGB transport drops.
    fn push_spectral<const C: usize>(
        &self,
        sp: &SurfacePoint,
        c: Child<C>,
        (depth, cone): (u32, Cone),
        wl: &Wavelengths<C>,
        queue: &mut impl FnMut(SpectralBranch<C>),
        stats: &mut RenderStats,
    ) {
        let m = c.throughput.max_value();
        let share = if c.hero { m / wl.sampled() as f32 } else { m };
        if !self.admit(share, depth, c.kind, stats) {
            return;
        }
        let ray = spawn_ray(sp.p, sp.p_error, sp.ng, c.dir, self.acne);
        queue(SpectralBranch {
            ray,
            from: sp.p,
            throughput: c.throughput,
            media: c.media,
            depth: depth + 1,
            hero: c.hero,
            cone,
        });
    }

    /// Multiplies `t` by exp(−σ(λ)·ℓ) of the innermost medium: with c(λ) the upsampled
    /// attenuation colour (clamped to [0, 1]) and d its distance, c(λ)^(ℓ/d).
    fn absorb<const C: usize>(&self, media: &IorStack, length: f32, wl: &Wavelengths<C>, t: &mut Spectrum<C>) {
        let Some(id) = media.top_material() else { return };
        let Model::Dielectric(d) = &self.material(id).model else { return };
        let Some(a) = d.attenuation else { return };
        if length == 0.0 || a.sigma() == Rgb::ZERO {
            return;
        }
        let ratio = length / a.distance;
        let c = wl.reflectance(a.color);
        for (x, &c) in t.values_mut().iter_mut().zip(c.values()) {
            *x *= c.clamp(0.0, 1.0).powf(ratio);
        }
    }

    /// Σ over lights of f_r(λ)·E⊥(λ)·cosθ·V(λ).
    fn direct_spectral<const C: usize>(
        &self,
        phong: &Phong,
        sp: &SurfacePoint,
        normals: &Normals,
        wo: Vec3,
        wl: &Wavelengths<C>,
        stats: &mut RenderStats,
    ) -> Spectrum<C> {
        let mut l = Spectrum::zero(wl.len());
        let mut albedo: Option<(Spectrum<C>, Spectrum<C>)> = None;
        for (light, color) in self.scene.lights.iter().zip(&self.light_colors) {
            let Some(sample) = light.sample(sp.p) else { continue };
            if normals.ng.dot(sample.wi) <= 0.0 || normals.ns.dot(sample.wi) <= 0.0 {
                continue;
            }
            let Some((a, s)) = phong.brdf_factors(normals.ns, wo, sample.wi) else { continue };
            let cos = normals.ns.dot(sample.wi).max(0.0);
            let Some(v) = self.visibility_spectral(sp, &sample, wl, stats) else { continue };
            let (rho, ks) =
                *albedo.get_or_insert_with(|| (wl.reflectance(phong.diffuse), wl.reflectance(phong.specular)));
            let mut f = rho.scaled(a * cos);
            if s > 0.0 {
                f += ks.scaled(s * cos);
            }
            let mut e = f * wl.light(sample.irradiance, color.blackbody.as_ref());
            if let Some(v) = v {
                e *= v;
            }
            l += e;
        }
        l
    }

    /// V(λ): `None` when blocked, `Some(None)` when fully visible, else the
    /// transmittance through dielectrics (with transmissive shadows: per-wavelength
    /// (1 − F(λ))·tint(λ), and Beer–Lambert inside absorbers).
    fn visibility_spectral<const C: usize>(
        &self,
        sp: &SurfacePoint,
        light: &LightSample,
        wl: &Wavelengths<C>,
        stats: &mut RenderStats,
    ) -> Option<Option<Spectrum<C>>> {
        let Some(mut ray) = self.shadow_ray(sp, light) else { return Some(None) };
        if !self.transmissive_shadows {
            stats.count(RayKind::Shadow);
            return if self.accel.occluded(&ray) { None } else { Some(None) };
        }
        let mut t = Spectrum::splat(wl.len(), 1.0);
        let mut from = sp.p;
        for _ in 0..MAX_SHADOW_SURFACES {
            stats.count(RayKind::Shadow);
            let Some(hit) = self.accel.intersect(&ray) else { return Some(Some(t)) };
            let id = self.material_id(&hit);
            let Model::Dielectric(d) = &self.material(id).model else { return None };
            let sp = self.scene.surface_point(&ray, &hit);
            let normals = Normals::new(sp.ng, sp.ns, ray.d);
            let cos = normals.cos_theta(ray.d);
            if d.ior.is_dispersive() {
                for (x, &lambda) in t.values_mut().iter_mut().zip(wl.lambdas()) {
                    *x *= d.shadow_fresnel(cos, normals.entering, self.fresnel, d.ior.at(lambda));
                }
            } else {
                t = t.scaled(d.shadow_fresnel(cos, normals.entering, self.fresnel, d.ior.rgb()));
            }
            if d.transmission_tint != Rgb::ONE {
                t *= wl.reflectance(d.transmission_tint);
            }
            if !normals.entering {
                let stack = IorStack::VACUUM.entered(id, 1.0);
                self.absorb(&stack, (sp.p - from).length(), wl, &mut t);
            }
            from = sp.p;
            if t.max_value() <= 0.0 {
                return None;
            }
            match self.shadow_ray(&sp, light) {
                Some(next) => ray = next,
                None => return Some(Some(t)),
            }
        }
        None
    }
}
