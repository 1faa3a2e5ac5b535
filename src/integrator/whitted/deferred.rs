//! The shadow rays of a whole pixel, answered together.
//!
//! Point lights give each shading point one shadow ray per light, too few to batch at
//! the point. But the n² camera samples of a pixel hit nearly the same points, so their
//! shadow rays toward one light are nearly the same rays: a coherent packet. A pixel
//! traced level by level ([`super::wavefront`]) has its branches shaded as usual,
//! except that what each hit adds to its sample is recorded ([`Deferred`]) instead of
//! summed: the radiance known at once ([`Entry::Add`]: an emitter seen, the
//! environment) and, per shaded hit, its throughput, emission and direct-lighting
//! terms, each f_r·E⊥·cosθ behind its shadow ray. Once the pixel's trees are done and
//! the record is in sample order ([`Deferred::reorder`]), the shadow rays are answered
//! together, grouped by light ([`Accel::occluded_batch`]: Embree's packets) or one by
//! one where batches do not pay (our BVH's), and each sample's radiance is summed from
//! its record in the order the depth-first path adds it: the same bits.
//!
//! Only what the tree's shape does not depend on is deferred: which branches exist
//! never depends on a shadow ray. Transmissive shadows (a shadow ray that follows the
//! glass it meets) and spectral transport (whose one-wavelength branches read the
//! sum) take the depth-first path.

use crate::accel::Accel;
use crate::geom::Ray;
use crate::integrator::stats::RenderStats;
use crate::shading::radiance::Radiance;

/// No shadow ray: the term counts whatever the scene holds.
const UNSHADOWED: u32 = u32::MAX;

/// One addition to a camera sample's radiance, in the order the sample makes them.
#[derive(Clone, Copy, Debug)]
pub(super) enum Entry<R> {
    /// Radiance known without a shadow ray.
    Add(R),
    /// A shaded hit: throughput·(emission + Σ unblocked terms), the terms
    /// `terms.0..terms.1` of [`Deferred::terms`]; without `direct`, the emission alone
    /// (a material that reflects no light).
    Hit { throughput: R, emission: Option<R>, terms: (u32, u32), direct: bool },
}

/// A direct-lighting term and its shadow ray (an index into [`Deferred::rays`], or
/// [`UNSHADOWED`]).
#[derive(Clone, Copy, Debug)]
struct Term<R> {
    f: R,
    ray: u32,
}

/// The record of one pixel's camera samples, reused from pixel to pixel.
#[derive(Debug)]
pub(crate) struct Deferred<R> {
    entries: Vec<Entry<R>>,
    /// Where each sample's entries end.
    samples: Vec<u32>,
    terms: Vec<Term<R>>,
    rays: Vec<Ray>,
    /// The group of each ray, its light and the depth of the branch it leaves: rays are
    /// answered group by group, coherent with each other (the n² camera samples' first
    /// hits toward one light, then their reflections' ...).
    lights: Vec<u32>,
    /// The depth of the branch being shaded.
    depth: u32,
    /// The distinct groups of the pixel's rays (and, while sorting, their counts, then
    /// where each goes next, and at last where each ends), each ray's group among them, the rays in the order they
    /// are answered, the rays of one batch, and its answers.
    groups: Vec<(u32, u32)>,
    group_of: Vec<u32>,
    order: Vec<u32>,
    packed: Vec<Ray>,
    answers: Vec<bool>,
    blocked: Vec<bool>,
    /// The entries being put in order ([`Self::reorder`]).
    reordered: Vec<Entry<R>>,
}

impl<R> Default for Deferred<R> {
    fn default() -> Self {
        Deferred {
            entries: Vec::new(),
            samples: Vec::new(),
            terms: Vec::new(),
            rays: Vec::new(),
            lights: Vec::new(),
            depth: 0,
            groups: Vec::new(),
            group_of: Vec::new(),
            order: Vec::new(),
            packed: Vec::new(),
            answers: Vec::new(),
            blocked: Vec::new(),
            reordered: Vec::new(),
        }
    }
}

impl<R: Radiance> Deferred<R> {
    /// Forgets the last pixel.
    pub(crate) fn clear(&mut self) {
        self.entries.clear();
        self.samples.clear();
        self.terms.clear();
        self.rays.clear();
        self.lights.clear();
    }

    /// Radiance the current sample gets without a shadow ray.
    #[inline]
    pub(super) fn add(&mut self, x: R) {
        self.entries.push(Entry::Add(x));
    }

    /// Where the terms of the next hit, at `depth`, start.
    #[inline]
    pub(super) fn start_hit(&mut self, depth: u32) -> u32 {
        self.depth = depth;
        self.terms.len() as u32
    }

    /// A direct-lighting term `f` of light `light` behind the shadow ray `ray` (`None`:
    /// unshadowed).
    #[inline]
    pub(super) fn term(&mut self, f: R, ray: Option<Ray>, light: u32) {
        let ray = match ray {
            Some(r) => {
                self.rays.push(r);
                self.lights.push(light.saturating_mul(256) | self.depth.min(255));
                (self.rays.len() - 1) as u32
            }
            None => UNSHADOWED,
        };
        self.terms.push(Term { f, ray });
    }

    /// A shaded hit whose terms began at `start` (see [`Entry::Hit`]).
    #[inline]
    pub(super) fn hit(&mut self, throughput: R, emission: Option<R>, start: u32, direct: bool) {
        let terms = (start, self.terms.len() as u32);
        self.entries.push(Entry::Hit { throughput, emission, terms, direct });
    }

    /// How many entries the record holds.
    #[inline]
    pub(super) fn len(&self) -> usize {
        self.entries.len()
    }

    /// Puts the entries, recorded in another order than their samples', in sample order:
    /// `order` lists them sample after sample, each sample's ending at its `ends`.
    pub(super) fn reorder(&mut self, order: &[u32], ends: &[u32]) {
        debug_assert!(self.samples.is_empty() && order.len() == self.entries.len());
        self.reordered.clear();
        self.reordered.extend(order.iter().map(|&i| self.entries[i as usize]));
        std::mem::swap(&mut self.entries, &mut self.reordered);
        self.samples.clear();
        self.samples.extend_from_slice(ends);
    }

    /// Answers the recorded shadow rays, light by light: through `occluded_batch` when
    /// a light has at least `batch_from` of them, else one by one. Counts them in `stats`.
    pub(crate) fn answer(&mut self, accel: &dyn Accel, batch_from: usize, stats: &mut RenderStats) {
        let n = self.rays.len();
        stats.shadow_rays += n as u64;
        self.blocked.clear();
        self.blocked.resize(n, false);
        if n < batch_from {
            for (ray, blocked) in self.rays.iter().zip(&mut self.blocked) {
                *blocked = accel.occluded(ray);
            }
            return;
        }
        // The rays by group, each group in recorded order: a counting sort over the few
        // groups a pixel has (a stable sort by group took a third of the instructions
        // the batches saved, an unstable one a sixth).
        self.groups.clear();
        self.group_of.clear();
        for &g in &self.lights {
            let k = self.groups.iter().position(|&(key, _)| key == g).unwrap_or_else(|| {
                self.groups.push((g, 0));
                self.groups.len() - 1
            });
            self.groups[k].1 += 1;
            self.group_of.push(k as u32);
        }
        let mut next = 0;
        for (_, count) in &mut self.groups {
            (*count, next) = (next, next + *count);
        }
        self.order.clear();
        self.order.resize(n, 0);
        for (i, &k) in self.group_of.iter().enumerate() {
            let at = &mut self.groups[k as usize].1;
            self.order[*at as usize] = i as u32;
            *at += 1;
        }
        // Each group's count has become where its members end.
        let mut start = 0;
        for &(_, end) in &self.groups {
            let members = &self.order[start..end as usize];
            if members.len() < batch_from {
                for &i in members {
                    self.blocked[i as usize] = accel.occluded(&self.rays[i as usize]);
                }
            } else {
                self.packed.clear();
                self.packed.extend(members.iter().map(|&i| self.rays[i as usize]));
                self.answers.clear();
                self.answers.resize(members.len(), false);
                accel.occluded_batch(&self.packed, &mut self.answers);
                stats.batched_shadow_rays += members.len() as u64;
                for (&i, &a) in members.iter().zip(&self.answers) {
                    self.blocked[i as usize] = a;
                }
            }
            start = end as usize;
        }
    }

    /// The radiance of each camera sample, in order, once [`Self::answer`]ed: each
    /// entry added as the one-at-a-time path adds it.
    pub(crate) fn radiances<'d>(&'d self, wl: &'d R::Wavelengths) -> impl Iterator<Item = R> + 'd {
        let starts = std::iter::once(0).chain(self.samples.iter().copied());
        starts.zip(&self.samples).map(move |(a, b)| {
            let mut l = R::zero(wl);
            for entry in &self.entries[a as usize..*b as usize] {
                match *entry {
                    Entry::Add(x) => l += x,
                    Entry::Hit { throughput, emission, terms, direct } => {
                        let mut local = emission;
                        if direct {
                            let mut sum = R::zero(wl);
                            for t in &self.terms[terms.0 as usize..terms.1 as usize] {
                                if t.ray == UNSHADOWED || !self.blocked[t.ray as usize] {
                                    sum += t.f;
                                }
                            }
                            local = Some(match local {
                                Some(mut e) => {
                                    e += sum;
                                    e
                                }
                                None => sum,
                            });
                        }
                        if let Some(e) = local {
                            l += throughput * e;
                        }
                    }
                }
            }
            l
        })
    }
}
