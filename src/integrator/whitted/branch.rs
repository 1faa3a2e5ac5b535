//! The branches of a camera sample's ray tree, the stacks and queues they wait on, and
//! where their radiance goes.

use glam::Vec3;

use super::Deferred;
use crate::accel::Hit;
use crate::geom::Ray;
use crate::integrator::camera::Cone;
use crate::shading::IorStack;
use crate::shading::radiance::Radiance;

/// Where a branch's radiance goes: summed at once, or recorded for its pixel's shadow
/// rays to be answered together ([`Deferred`]).
pub(super) enum Out<'o, R> {
    Now(&'o mut R),
    Later(&'o mut Deferred<R>),
}

impl<'o, R: Radiance> Out<'o, R> {
    /// Adds radiance known without a shadow ray.
    #[inline]
    pub(super) fn add(&mut self, x: R) {
        match self {
            Out::Now(l) => **l += x,
            Out::Later(d) => d.add(x),
        }
    }
}

/// A branch of the ray tree waiting to be traced.
#[derive(Clone, Copy, Debug)]
pub(super) struct Branch<R> {
    pub(super) ray: Ray,
    /// The surface point the ray leaves (the camera for camera rays): the segment to the
    /// next hit is measured from here, not from the offset origin.
    pub(super) from: Vec3,
    pub(super) throughput: R,
    pub(super) media: IorStack,
    pub(super) depth: u32,
    /// One wavelength alone is alive (a dispersive interface has refracted the path).
    pub(super) hero: bool,
    /// Which: the slot of the sample's spectrum its radiance goes to (0, the hero, unless
    /// the refraction was split per wavelength).
    pub(super) slot: u8,
    /// The width of the ray's cone (texture footprints) at its origin. Its spread is
    /// the camera sample's, the same for every branch (children keep it), so it is not
    /// stored: a branch of 128 bytes is copied inline, one of 136 through `memcpy`.
    pub(super) width: f32,
    /// Seeds the random numbers of this branch's light samples and, mixed with the
    /// child's index, its children's: a camera sample's tree is the same whatever the
    /// order it is traced in.
    pub(super) seed: u64,
}

// An RGB branch is copied inline (eight 16-byte moves) only up to 128 bytes: at 136 each
// push and pop went through `memcpy`.
const _: () = assert!(size_of::<Branch<Vec3>>() <= 128);

/// The seed of child `k` of a branch seeded `seed`.
#[inline]
pub(super) fn child_seed(seed: u64, k: u64) -> u64 {
    crate::geom::SplitMix64(seed ^ k.wrapping_mul(0xA076_1D64_78BD_642F)).next_u64()
}

/// A camera sample: its ray, the ray's closest hit (traced by the caller, in packets
/// where the backend has them), its cone and the seed of its random numbers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Primary<'r> {
    pub ray: &'r Ray,
    pub hit: Option<Hit>,
    pub cone: Cone,
    pub seed: u64,
}

impl<R: Radiance> Branch<R> {
    /// The root of a camera sample's tree: its camera ray `ray`, of cone width `width`
    /// and seed `seed`, carrying every wavelength of `wl` at full weight.
    #[inline]
    pub(super) fn root(ray: &Ray, width: f32, seed: u64, wl: &R::Wavelengths) -> Self {
        Branch {
            ray: *ray,
            from: ray.o,
            throughput: R::one(wl),
            media: IorStack::VACUUM,
            depth: 0,
            hero: R::starts_hero(wl),
            slot: 0,
            width,
            seed,
        }
    }

    /// The ray's cone, whose spread is the camera sample's `spread`.
    #[inline]
    pub(super) fn cone(&self, spread: f32) -> Cone {
        Cone { width: self.width, spread }
    }

    /// This one-wavelength branch with its throughput cut down to its slot.
    fn to_single(self) -> Branch<R::Hero> {
        let Branch { ray, from, throughput, media, depth, hero, slot, width, seed } = self;
        Branch { ray, from, throughput: throughput.to_slot(usize::from(slot)), media, depth, hero, slot, width, seed }
    }
}

/// Where [`Whitted::shade`] sends the branches it spawns: those that carry every
/// wavelength of the branch shaded, and those of one wavelength split off.
pub(super) trait Queue<R: Radiance> {
    fn full(&mut self, b: Branch<R>);
    fn single(&mut self, b: Branch<R::Hero>);
}

/// The queue of branches that carry every wavelength: one-wavelength branches go to
/// the stack of their own.
pub(super) struct Route<'s, R: Radiance> {
    pub(super) full: &'s mut Vec<Branch<R>>,
    pub(super) single: &'s mut Vec<Branch<R::Hero>>,
}

impl<R: Radiance> Queue<R> for Route<'_, R> {
    #[inline]
    fn full(&mut self, b: Branch<R>) {
        if b.hero { self.single.push(b.to_single()) } else { self.full.push(b) }
    }

    #[inline]
    fn single(&mut self, b: Branch<R::Hero>) {
        self.single.push(b);
    }
}

/// The queue of one-wavelength branches, whose children carry that wavelength too.
pub(super) struct Single<'s, H: Radiance<Hero = H>>(pub(super) &'s mut Vec<Branch<H>>);

impl<H: Radiance<Hero = H>> Queue<H> for Single<'_, H> {
    #[inline]
    fn full(&mut self, b: Branch<H>) {
        self.0.push(b);
    }

    #[inline]
    fn single(&mut self, b: Branch<H>) {
        self.0.push(b);
    }
}

/// The branches waiting to be traced, per render thread: those that carry every
/// wavelength, and those left with one (always empty in RGB).
#[derive(Debug)]
pub(crate) struct Stacks<R: Radiance> {
    pub(super) full: Vec<Branch<R>>,
    pub(super) hero: Vec<Branch<R::Hero>>,
}

impl<R: Radiance> Default for Stacks<R> {
    fn default() -> Self {
        Stacks { full: Vec::new(), hero: Vec::new() }
    }
}
