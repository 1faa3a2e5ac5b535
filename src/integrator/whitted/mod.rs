//! Whitted's recursive ray tracer (T. Whitted, "An Improved Illumination Model for
//! Shaded Display", CACM 23(6), 1980; Rendering Algorithms, "Shadows", "Mirror
//! reflection", "Specular refraction", "Implementation"), written once over the
//! radiance it carries ([`Radiance`]: RGB, or a spectrum of N wavelengths).
//!
//! The radiance arriving along a ray that hits x is
//!
//! L = Lₑ(x) + Σ_lights f_r·E⊥·cosθ·V + Σ_lobes w·Lᵢ(x, ωₗ),
//!
//! with V the shadow ray's visibility (0 or 1; with transmissive shadows the product
//! of (1 − F)·tint over the dielectrics crossed, and their Beer–Lambert absorption),
//! the lobes those of the material ([`Model::scatter`]: a mirror's kₛ on the reflected
//! ray, a dielectric's F and 1 − F on the reflected and refracted ones), and each Lᵢ
//! the same sum one level deeper, up to `max_depth` levels. Because L is linear in
//! every Lᵢ, the recursion is run as a stack of branches, each carrying its
//! throughput (the product of the weights above it): a branch adds
//! throughput·(Lₑ + direct) and pushes its children. A child whose throughput (max
//! over channels) falls under `throughput_cutoff` is not traced; a ray travelling
//! inside an absorbing dielectric is weighted by exp(−σ·ℓ) over its length ℓ there.
//!
//! # Spectral transport and the hero wavelength
//!
//! With hero-wavelength sampling (A. Wilkie et al., "Hero Wavelength Spectral
//! Sampling", EGSR 2014; pbrt-v4 `SampledWavelengths`) all N wavelengths of a camera
//! sample share one ray as long as they would follow the same path: non-dispersive
//! materials and the reflection of a dispersive one (each wavelength weighted by its
//! own F(λᵢ)) keep them all; a dispersive *refraction* bends each wavelength its own
//! way, so the refracted child keeps the hero λ₀ alone, weighted ×N, and from then on
//! the path is traced for λ₀ alone (later dispersive interfaces use n(λ₀)). λ₀ is
//! uniform over 360–830 nm, so this is unbiased. That split
//! ([`Radiance::split_dispersive`]) is the one place where the transports take
//! different paths: a branch left with the hero is traced with spectra of one slot
//! ([`Radiance::Hero`]), on a stack of its own, before its full siblings.
//!
//! # What a scene does not need costs nothing
//!
//! No Fresnel or media work on opaque materials, no shadow rays for lights behind the
//! surface or for materials that reflect no light, no recursion from materials with
//! no lobes; textures ([`crate::shading::texture`]) only on textured materials, which
//! get their texture coordinates and footprint (from the ray cone each branch
//! carries), their shading normal from the normal and bump maps, and their colours and
//! emission multiplied by their textures.

use std::borrow::Cow;

use glam::Vec3;

use super::camera::Cone;
use super::stats::{RayKind, RenderStats};
use crate::accel::{Accel, Hit};
use crate::geom::{SpawnPoint, offset::AcneMethod, shape::SurfacePoint};
use crate::scene::Scene;
use crate::shading::area_light::DEFAULT_LIGHT_SAMPLES;
use crate::shading::environment::EnvironmentMap;
use crate::shading::environment_light::EnvironmentLight;
use crate::shading::fresnel::FresnelModel;
use crate::shading::light::Illuminant;
use crate::shading::material::{Attenuation, Dielectric, Incident, Lobe, LobeKind, Material, Model, Scattered};
use crate::shading::mesh_light::MeshLight;
use crate::shading::radiance::Radiance;
use crate::shading::texture::{MaterialTextures, TexPoint, TextureSet};
use crate::shading::{IorStack, LightColor, Normals};
use crate::{Error, Result};

mod branch;
mod deferred;
mod direct;
mod emitters;
mod shadow_batch;
mod wavefront;

use branch::{Branch, Out, Queue, Route, Single, child_seed};
pub(super) use branch::{Primary, Stacks};
pub(super) use deferred::Deferred;
pub(super) use wavefront::Wavefront;

/// The integrator over one scene and its accelerator.
pub(super) struct Whitted<'a> {
    scene: &'a Scene,
    accel: &'a dyn Accel,
    /// Material index per geometry; `scene.materials.len()` stands for [`Self::default`].
    material_of: Vec<u32>,
    default: Material,
    max_depth: u32,
    cutoff: f32,
    acne: AcneMethod,
    fresnel: FresnelModel,
    transmissive_shadows: bool,
    /// Dispersive refractions split into one ray per wavelength (else the hero goes on
    /// alone).
    split: bool,
    /// Decoded textures per material.
    textures: TextureSet,
    /// Per light of `scene.lights`, its colour.
    light_colors: Vec<LightColor>,
    /// What rays that leave the scene see (`None`: black, at no cost).
    environment: Option<EnvironmentMap>,
    /// The indices in `scene.lights` of the area lights, which rays can see.
    area_lights: Vec<usize>,
    /// Shadow rays per shading point of every area light and of the environment, over
    /// their own (`[render] light_samples`).
    light_samples: Option<u32>,
    /// The environment as a light (`[environment] light = true`), and its colour.
    environment_light: Option<(EnvironmentLight, LightColor)>,
    /// The emitting meshes as one light, and its colour (D65, as emission is).
    mesh_light: Option<(MeshLight, LightColor)>,
    /// A light's samples at a point go through [`shadow_batch::ShadowBatch`] when they
    /// are at least this many (the backend's [`Accel::occlusion_batch_size`]) and
    /// shadows are not transmissive.
    batch_from: usize,
    /// The triangles a level of hits lands on are read ahead of shading them
    /// ([`Whitted::touch`]): only where the meshes outgrow the caches.
    touch: bool,
}

/// Mesh data (indices, positions, normals) past which a level's triangles are read
/// ahead of shading ([`Whitted::touch`]): about a core's L2 cache. Below it they stay
/// in cache, and reading them ahead only costs instructions (+0.5% on the lecture's
/// spheres, whose floor is 800 triangles).
const TOUCH_FROM_BYTES: usize = 1 << 20;

/// A hit being shaded: where it is, how the ray meets it, and the material's model
/// there (with its textures applied).
struct Shading<'s> {
    sp: SurfacePoint,
    /// Where its shadow rays and children leave from: each side's robust origin,
    /// computed once for all of them.
    from: SpawnPoint,
    normals: Normals,
    /// Unit direction of the arriving ray.
    d: Vec3,
    material: u32,
    /// The material's model, or its textured copy (in the caller's slot, so that an
    /// untextured hit copies no model).
    model: &'s Model,
    emission: crate::color::Rgb,
}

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
        let environment = scene.environment.as_ref().map(|e| EnvironmentMap::load(e, &s.limits())).transpose()?;
        let environment_light = environment
            .as_ref()
            .zip(scene.environment.as_ref().and_then(|e| e.light))
            .map(|(map, samples)| (EnvironmentLight::new(map, samples), LightColor::new(Illuminant::D65)));
        let textures = TextureSet::load(&scene.materials, &s.limits())?;
        let mesh_light = emitters::mesh_light(scene, &textures, DEFAULT_LIGHT_SAMPLES)
            .map(|light| (light, LightColor::new(Illuminant::D65)));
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
            split: false,
            textures,
            mesh_light,
            batch_from: if s.transmissive_shadows { usize::MAX } else { accel.occlusion_batch_size() },
            touch: scene.mesh_bytes() >= TOUCH_FROM_BYTES,
            light_colors: scene.lights.iter().map(|l| LightColor::new(l.illuminant())).collect(),
            environment,
            environment_light,
            light_samples: s.light_samples,
            area_lights: scene
                .lights
                .iter()
                .enumerate()
                .filter(|(_, l)| l.as_area().is_some())
                .map(|(i, _)| i)
                .collect(),
        })
    }

    /// Whether pixels are traced level by level, their shadow rays answered at the end
    /// ([`Whitted::pixel`], RGB transport only): not with transmissive shadows, whose
    /// shadow rays follow the glass they meet.
    pub(super) fn traces_by_level(&self) -> bool {
        !self.transmissive_shadows
    }

    /// Answers the shadow rays of the pixel recorded in `d`, in batches where the
    /// backend answers them faster.
    pub(super) fn answer<R: Radiance>(&self, d: &mut Deferred<R>, stats: &mut RenderStats) {
        d.answer(self.accel, self.accel.occlusion_batch_size(), stats);
    }

    /// Reads the triangles of `hits` (see [`Scene::touch`]) before any of them is
    /// shaded, so that their cache misses overlap instead of waiting one by one.
    pub(super) fn touch(&self, hits: &[Option<Hit>]) {
        if !self.touch {
            return;
        }
        let touched: f32 = hits.iter().flatten().map(|h| self.scene.touch(h)).sum();
        std::hint::black_box(touched);
    }

    /// Splits dispersive refractions into one ray per wavelength (`true`) or keeps the
    /// hero alone (`false`, the default).
    pub(super) fn set_split(&mut self, split: bool) {
        self.split = split;
    }

    #[inline]
    fn material_id(&self, hit: &Hit) -> u32 {
        self.material_of.get(hit.geom_id as usize).copied().unwrap_or(u32::MAX)
    }

    #[inline]
    fn material(&self, id: u32) -> &Material {
        self.scene.materials.get(id as usize).unwrap_or(&self.default)
    }

    /// The absorbing medium a ray in `media` travels through, if any.
    #[inline]
    fn medium(&self, media: &IorStack) -> Option<&Attenuation> {
        let id = media.top_material()?;
        self.material(id).model.as_dielectric()?.attenuation.as_ref()
    }

    /// The textures of material `id` at the hit `sp` of a ray of unit direction `d`
    /// whose cone is `width` wide there, with the shading normal of `sp` replaced by
    /// the normal or bump map's; `None` (and no work) for untextured materials.
    fn textured(
        &self,
        id: u32,
        sp: &mut SurfacePoint,
        hit: &Hit,
        (d, width): (Vec3, f32),
    ) -> Option<(&MaterialTextures, TexPoint)> {
        let t = self.textures.get(id)?;
        let q = self.scene.tex_point(sp, hit, d, width);
        if t.perturbs_normal() {
            sp.ns = t.shading_normal(&q);
        }
        Some((t, q))
    }

    /// The radiance arriving along the camera sample `camera` at the wavelengths `wl`,
    /// its tree traced depth first, each shadow ray answered at once. `stacks` is
    /// scratch space, reused across calls.
    ///
    /// Branches left with one wavelength are traced first, on a stack of their own with
    /// spectra of one slot; their radiance goes to their slot of the sample's.
    pub(super) fn radiance<R: Radiance>(
        &self,
        camera: Primary,
        wl: &R::Wavelengths,
        stacks: &mut Stacks<R>,
        stats: &mut RenderStats,
    ) -> R {
        let Stacks { full, hero } = stacks;
        full.clear();
        hero.clear();
        let splits = stats.hero_splits;
        // Every branch's cone has the camera's spread.
        let spread = camera.cone.spread;
        let mut l = R::zero(wl);
        let root = Branch::root(camera.ray, camera.cone.width, camera.seed, wl);
        let hit = camera.hit.as_ref();
        self.shade((&root, spread), hit, wl, &mut Out::Now(&mut l), &mut Route { full, single: hero }, stats);
        stats.single_wavelength_rays += hero.len() as u64;
        // The wavelengths of the last slot traced alone.
        let mut single_wl: Option<(u8, _)> = None;
        loop {
            if let Some(branch) = hero.pop() {
                let rays = stats.total_rays();
                let slot = branch.slot;
                let wl = match &mut single_wl {
                    Some((s, w)) if *s == slot => w,
                    cached => {
                        let which = self.split.then_some(usize::from(slot));
                        &mut cached.insert((slot, R::single_wavelengths(wl, which))).1
                    }
                };
                let hit = self.accel.intersect(&branch.ray);
                let mut l0 = l.to_slot(usize::from(slot));
                self.shade((&branch, spread), hit.as_ref(), wl, &mut Out::Now(&mut l0), &mut Single(hero), stats);
                l.set_slot(usize::from(slot), l0);
                stats.single_wavelength_rays += stats.total_rays() - rays;
            } else if let Some(branch) = full.pop() {
                let hit = self.accel.intersect(&branch.ray);
                self.shade(
                    (&branch, spread),
                    hit.as_ref(),
                    wl,
                    &mut Out::Now(&mut l),
                    &mut Route { full, single: hero },
                    stats,
                );
                // The rays of branches that went to the one-wavelength stack (it was
                // empty).
                stats.single_wavelength_rays += hero.len() as u64;
            } else {
                stats.dispersed_samples += u64::from(stats.hero_splits > splits);
                return l;
            }
        }
    }

    /// Shades the hit of branch `b` (none: nothing), whose cone spreads by `spread`:
    /// adds what it emits and reflects from the lights to `l`, and passes its children
    /// to `queue`.
    #[inline(always)]
    fn shade<R: Radiance>(
        &self,
        (b, spread): (&Branch<R>, f32),
        hit: Option<&Hit>,
        wl: &R::Wavelengths,
        l: &mut Out<R>,
        queue: &mut impl Queue<R>,
        stats: &mut RenderStats,
    ) {
        stats.max_depth_reached = stats.max_depth_reached.max(b.depth);
        if !self.area_lights.is_empty()
            && let Some(e) = self.light_seen(b, hit, wl)
        {
            l.add(e);
            return;
        }
        let Some(hit) = hit else {
            // Leaving the scene: the environment, unless an absorbing medium takes all.
            if let Some(env) = self.environment.as_ref().filter(|_| self.medium(&b.media).is_none())
                && let Some(e) = env.seen::<R>(b.ray.d.normalize(), spread, wl)
            {
                l.add(b.throughput * e);
            }
            return;
        };
        let mut sp = self.scene.surface_point(&b.ray, hit);
        // Beer–Lambert over the segment travelled inside the current medium.
        let dist = (sp.p - b.from).length();
        let mut throughput = b.throughput;
        if let Some(a) = self.medium(&b.media) {
            throughput = throughput.absorbed(a, dist, wl);
        }
        if throughput.is_black() {
            return;
        }
        let mut textured = None;
        let s = self.shading(&mut sp, hit, b.ray.d.normalize(), b.cone(spread).width_at(dist), &mut textured);
        let at = Incident {
            d: s.d,
            normals: &s.normals,
            media: &b.media,
            material: s.material,
            fresnel: self.fresnel,
            hero: b.hero,
        };
        let cone = b.cone(spread).continued(dist);
        let scattered = if R::SPLITS
            && self.split
            && !b.hero
            && let Some(d) = s.model.as_dielectric().filter(|d| d.ior.is_dispersive())
        {
            self.split_each(d, (&s.sp, &s.from), &at, throughput, (b.depth, cone, b.seed), wl, queue, stats)
        } else {
            s.model.scatter(&at, throughput, wl)
        };
        stats.tir_events += u64::from(scattered.tir);
        stats.hero_splits += u64::from(scattered.hero_split);
        self.add_local(&s, throughput, (b.depth, b.seed), wl, l, stats);
        // By reference: moving the lobes into an iterator copies them (two IorStacks).
        for (k, lobe) in scattered.lobes.iter().flatten().enumerate() {
            let m = lobe.throughput.max_value();
            let share = if lobe.hero { m / R::hero_weight(wl) as f32 } else { m };
            if let Some(branch) = self.spawn(&s.sp, &s.from, lobe, share, (b.depth, cone), stats) {
                queue.full(Branch { slot: b.slot, seed: child_seed(b.seed, k as u64), ..branch });
            }
        }
    }

    /// The lobes of a hit at `sp` on the dispersive dielectric `d` by a branch that
    /// carries every wavelength, split per wavelength ([`Radiance::split_each`]): the
    /// one-wavelength refractions go to `queue`, each with its slot and compared with
    /// the cutoff at its own share; the reflection is returned. Out of line: RGB
    /// transport and the hero never come here.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn split_each<R: Radiance>(
        &self,
        d: &Dielectric,
        (sp, from): (&SurfacePoint, &SpawnPoint),
        at: &Incident,
        throughput: R,
        (depth, cone, seed): (u32, Cone, u64),
        wl: &R::Wavelengths,
        queue: &mut impl Queue<R>,
        stats: &mut RenderStats,
    ) -> Scattered<R> {
        R::split_each(d, at, throughput, wl, &mut |i, lobe| {
            // Each wavelength carries its own share: compared with the cutoff as it is.
            let share = lobe.throughput.max_value();
            if let Some(branch) = self.spawn(sp, from, &lobe, share, (depth, cone), stats) {
                // Seeds 2.. (the lobes of `shade` take 0 and 1).
                queue.single(Branch { slot: i as u8, seed: child_seed(seed, 2 + i as u64), ..branch });
            }
        })
    }

    /// The hit at `sp` of a ray of unit direction `d` whose cone is `width` wide there,
    /// ready to shade: its material with the textures applied (the shading normal of
    /// `sp` too), and the normals oriented for the ray.
    #[inline(always)]
    fn shading<'s>(
        &'s self,
        sp: &mut SurfacePoint,
        hit: &Hit,
        d: Vec3,
        width: f32,
        slot: &'s mut Option<Model>,
    ) -> Shading<'s> {
        let id = self.material_id(hit);
        let material = self.material(id);
        let textured = self.textured(id, sp, hit, (d, width));
        let (model, emission) = match &textured {
            Some((t, q)) => {
                let model = match material.model.textured(t, q) {
                    Cow::Borrowed(m) => m,
                    Cow::Owned(m) => &*slot.insert(m),
                };
                (model, t.emission(material.emission, q))
            }
            None => (&material.model, material.emission),
        };
        let from = SpawnPoint::new(sp.p, sp.p_error, sp.ng, self.acne);
        Shading { sp: *sp, from, normals: Normals::new(sp.ng, sp.ns, d), d, material: id, model, emission }
    }

    /// The branch of `lobe`, unless its throughput is zero, it would exceed
    /// `max_depth` or its `share` falls under the cutoff. The cutoff compares what the
    /// branch adds to the pixel with what an RGB branch would: the max over
    /// wavelengths, except on a hero-only branch, whose single wavelength carries N
    /// times its share (×N from [`crate::shading::spectrum::Spectrum::hero_only`]) and
    /// is compared at 1/N of it. Compared at full weight, hero paths ran past the
    /// cutoff and traced 19% more rays than RGB (prism, 16 wavelengths) for
    /// contributions RGB transport drops. The branch's slot and seed are the caller's to set.
    #[inline]
    fn spawn<X: Radiance>(
        &self,
        sp: &SurfacePoint,
        from: &SpawnPoint,
        lobe: &Lobe<X>,
        share: f32,
        (depth, cone): (u32, Cone),
        stats: &mut RenderStats,
    ) -> Option<Branch<X>> {
        let kind = match lobe.kind {
            LobeKind::Reflection => RayKind::Reflection,
            LobeKind::Refraction => RayKind::Refraction,
        };
        if !self.admit(share, depth, kind, stats) {
            return None;
        }
        let ray = from.ray(lobe.dir);
        Some(Branch {
            ray,
            from: sp.p,
            throughput: lobe.throughput,
            media: lobe.media,
            depth: depth + 1,
            hero: lobe.hero,
            slot: 0,
            width: cone.width,
            seed: 0,
        })
    }

    /// Whether a child of a branch at `depth`, with largest throughput component `m`,
    /// is traced: not when `m` is zero or NaN, past `max_depth` or under the cutoff
    /// (each counted in `stats`); an admitted child is counted as a ray of `kind`.
    fn admit(&self, m: f32, depth: u32, kind: RayKind, stats: &mut RenderStats) -> bool {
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
}
