//! Memory budgets: what a render may take, and what a scene will take, worked out
//! before the memory is spent, so that a scene too large for the machine is refused
//! with a one-line error instead of an abort, an OOM kill or a swap storm.
//!
//! # The limits
//!
//! * **Memory limit** (`--memory-limit`, `[render] memory_limit`,
//!   [`RenderSettings::memory_limit`]): by default 80% ([`MEMORY_PERCENT`](crate::memory::MEMORY_PERCENT)) of the
//!   smallest limit the machine sets the process ([`MachineMemory`]: physical memory,
//!   `ulimit -v`, cgroup). The other 20% is for what the estimate does not count: the
//!   program, its libraries and thread stacks (10–13 MB resident), the allocator's
//!   per-thread arenas, which count against `ulimit -v` although they are only
//!   reserved (with Embree about 450 MB of address space on 2 cores; the BVH under
//!   100 MB), fragmentation, and the rest of the machine.
//! * **Texture budget** (`--texture-budget`, `[render] texture_budget`,
//!   [`RenderSettings::texture_budget`]): the most one decoded texture may take, 2 GiB
//!   by default ([`DEFAULT_TEXTURE_BUDGET`](crate::memory::DEFAULT_TEXTURE_BUDGET)). Textures are decoded to linear float RGBA
//!   (16 B per texel) with their mip pyramid (about 4/3 of that): an 8192² texture, the
//!   largest size in common use, takes 1.43 GB (1.33 GiB) and fits; 11500² (2.63 GiB) and
//!   16384² (5.33 GiB) must be asked for. All the textures of a scene together may take
//!   the larger of 8 GiB ([`DEFAULT_TEXTURES_TOTAL`](crate::memory::DEFAULT_TEXTURES_TOTAL)) and the texture budget, and never
//!   more than the memory limit. A setting raises (or lowers) the per-texture budget
//!   and with it that total.
//!
//! Sizes are written as a number of MiB (`4096`) or a number with a unit (`"4 GiB"`,
//! `"512MiB"`, `"1.5 GB"`): see [`parse_size`].
//!
//! # The estimate
//!
//! [`Estimate::of_geometry`] counts what the scene holds, exactly: positions and
//! indices (12 B per vertex and per triangle), normals (12 B), UVs (8 B per set),
//! tangents (16 B), spheres (16 B) and instances. The accelerator is counted by the
//! peak of its build, measured by `examples/accel_memory.rs` (one build per process,
//! resident set growth at its peak, from 20k to 5.2M triangles: soups, icospheres and
//! the dragon) with 20% headroom ([`accel_bytes_per_primitive`],
//! [`accel_bytes_per_instance`]). The film and the textures are added by
//! `integrator::memory`, which can read the textures' headers.
//!
//! [`RenderSettings::memory_limit`]: super::RenderSettings::memory_limit
//! [`RenderSettings::texture_budget`]: super::RenderSettings::texture_budget

use super::{RenderSettings, Scene, Shape};
use crate::Error;
use crate::accel::{Backend, BuildQuality};
pub use crate::memory::{Bytes, GIB, KIB, Limits, MIB, MachineMemory, format_count, parse_size};

/// Bytes per pixel of the image: the film's linear RGB (12 B) and an output file's
/// copy of it (EXR: 12 B; PNG: 3 B).
pub const FILM_BYTES_PER_PIXEL: u64 = 24;

/// Bytes a triangle or sphere takes at the peak of the accelerator's build: the most
/// measured per triangle, plus 20%. Measured peaks, B/triangle (20k–5.2M triangles):
/// Embree (robust) 116–157 at every quality; BVH 125–182 at low and medium, 155–274
/// at high (spatial splits). The structures kept afterwards are smaller (Embree 82–146,
/// BVH 54–60, as `snell bench` reports): the build's temporary memory is the peak.
#[must_use]
pub fn accel_bytes_per_primitive(backend: Backend, quality: BuildQuality) -> u64 {
    match (backend, quality) {
        (Backend::Embree, _) => 192,
        (Backend::Bvh, BuildQuality::High) => 330,
        (Backend::Bvh, _) => 220,
    }
}

/// Bytes an instance takes in the accelerator at its build's peak, plus 20%: measured
/// 910 B (Embree) and 418 B (BVH) per instance, 10 000 instances of a 320-triangle
/// sphere.
#[must_use]
pub fn accel_bytes_per_instance(backend: Backend) -> u64 {
    match backend {
        Backend::Embree => 1100,
        Backend::Bvh => 512,
    }
}

/// What a render will take, by part, in bytes, and what it draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Estimate {
    /// Triangles stored (each prototype once).
    pub triangles: u64,
    /// Spheres stored.
    pub spheres: u64,
    /// Instances.
    pub instances: u64,
    /// Triangles and spheres drawn (each prototype once per instance).
    pub drawn: u64,
    /// The scene's geometry: vertices, indices, normals, UVs, tangents, spheres and
    /// instance transforms (and, in a render's estimate, the mesh light's tables).
    pub geometry: u64,
    /// The accelerator, at its build's peak.
    pub accel: u64,
    /// The decoded textures with their mip pyramids.
    pub textures: u64,
    /// The image and an output file's copy.
    pub film: u64,
}

impl Estimate {
    /// The geometry of `scene` and the accelerator its settings ask for (backend and
    /// quality); no film and no textures.
    #[must_use]
    pub fn of_geometry(scene: &Scene) -> Estimate {
        let shapes = shape_costs(scene);
        let mut e = Estimate::default();
        for c in &shapes {
            e.triangles += c.triangles;
            e.spheres += c.spheres;
            e.geometry += c.bytes;
        }
        e.instances = scene.instances.len() as u64;
        e.geometry += e.instances * size_of::<super::Instance>() as u64;
        let prototype = scene.prototypes();
        let flat: u64 = shapes.iter().zip(&prototype).filter(|(_, p)| !**p).map(|(c, _)| c.primitives()).sum();
        let placed: u64 =
            scene.instances.iter().filter_map(|i| shapes.get(i.shape() as usize)).map(ShapeCost::primitives).sum();
        e.drawn = flat + placed;
        let (backend, quality) = backend(&scene.settings);
        e.accel = (e.triangles + e.spheres) * accel_bytes_per_primitive(backend, quality)
            + e.instances * accel_bytes_per_instance(backend);
        e
    }

    /// As [`Self::of_geometry`], for `scene` after [`Scene::flatten`]: every instance a
    /// world-space copy of its prototype, counted at the peak of flattening, when the
    /// originals and the copies are all in memory.
    #[must_use]
    pub fn flattened(scene: &Scene) -> Estimate {
        let shapes = shape_costs(scene);
        let mut e = Estimate::of_geometry(scene);
        let copies = scene.instances.iter().filter_map(|i| shapes.get(i.shape() as usize));
        let prototype = scene.prototypes();
        let flat = shapes.iter().zip(&prototype).filter(|(_, p)| !**p).map(|(c, _)| c);
        let (mut triangles, mut spheres) = (0, 0);
        for c in copies.clone().chain(flat) {
            (triangles, spheres) = (triangles + c.triangles, spheres + c.spheres);
        }
        e.geometry += copies.map(|c| c.bytes).sum::<u64>();
        (e.triangles, e.spheres, e.instances) = (triangles, spheres, 0);
        let (backend, quality) = backend(&scene.settings);
        e.accel = (triangles + spheres) * accel_bytes_per_primitive(backend, quality);
        e
    }

    /// Adds `other`'s parts and counts to these.
    pub fn add(&mut self, other: &Estimate) {
        self.triangles += other.triangles;
        self.spheres += other.spheres;
        self.instances += other.instances;
        self.drawn += other.drawn;
        self.geometry += other.geometry;
        self.accel += other.accel;
        self.textures += other.textures;
        self.film += other.film;
    }

    /// The bytes of a `width`×`height` image ([`FILM_BYTES_PER_PIXEL`]).
    #[must_use]
    pub fn film_bytes(width: u32, height: u32) -> u64 {
        u64::from(width) * u64::from(height) * FILM_BYTES_PER_PIXEL
    }

    /// All the parts together.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.geometry + self.accel + self.textures + self.film
    }

    /// What is drawn, for messages: "87.0k triangles, drawn 87.0M times through 1000
    /// instances".
    #[must_use]
    pub fn primitives_phrase(&self) -> String {
        let count = |n: u64, what: &str| format!("{} {what}{}", format_count(n), if n == 1 { "" } else { "s" });
        let mut parts = Vec::new();
        if self.triangles > 0 || self.spheres == 0 {
            parts.push(count(self.triangles, "triangle"));
        }
        if self.spheres > 0 {
            parts.push(count(self.spheres, "sphere"));
        }
        let mut s = parts.join(" and ");
        if self.instances > 0 {
            s += &format!(" in {} instances, {} drawn", format_count(self.instances), format_count(self.drawn));
        }
        s
    }

    /// `None` when the estimate fits `limits.memory`, else the message: "needs about
    /// 5.2 GiB (87.0M triangles: 4.1 GiB of geometry and acceleration structure, ...),
    /// over the memory limit of 3.0 GiB (...); raise it with ...".
    #[must_use]
    pub fn over(&self, limits: &Limits) -> Option<String> {
        if self.total() <= limits.memory {
            return None;
        }
        let mut parts = vec![format!("{} of geometry and acceleration structure", Bytes(self.geometry + self.accel))];
        if self.textures > 0 {
            parts.push(format!("{} of textures", Bytes(self.textures)));
        }
        if self.film > 0 {
            parts.push(format!("{} of image", Bytes(self.film)));
        }
        Some(format!(
            "needs about {} ({}: {}), over {}",
            Bytes(self.total()),
            self.primitives_phrase(),
            parts.join(", "),
            limits.memory_phrase()
        ))
    }
}

/// The backend and quality `settings` ask for.
fn backend(settings: &RenderSettings) -> (Backend, BuildQuality) {
    (settings.accel.unwrap_or_else(Backend::default_for_build), settings.quality)
}

/// What one shape holds (with its surface).
struct ShapeCost {
    triangles: u64,
    spheres: u64,
    bytes: u64,
}

impl ShapeCost {
    fn primitives(&self) -> u64 {
        self.triangles + self.spheres
    }
}

/// Per shape of `scene`, its primitives and bytes (its surface's arrays included).
fn shape_costs(scene: &Scene) -> Vec<ShapeCost> {
    let surfaces = scene.surfaces.iter().map(Some).chain(std::iter::repeat(None));
    scene
        .shapes
        .iter()
        .zip(surfaces)
        .map(|(shape, surface)| {
            let (triangles, spheres, mut bytes) = match shape {
                Shape::Triangles(m) => (m.len() as u64, 0, 12 * (m.positions.len() + m.indices.len()) as u64),
                Shape::Spheres(s) => (0, s.len() as u64, 16 * s.len() as u64),
            };
            if let Some(s) = surface {
                let normals = s.normals.as_ref().map_or(0, Vec::len) * 12;
                let uvs: usize = s.uvs.iter().map(|u| u.len() * 8).sum();
                let tangents = s.tangents.as_ref().map_or(0, Vec::len) * 16;
                bytes += (normals + uvs + tangents) as u64;
            }
            ShapeCost { triangles, spheres, bytes }
        })
        .collect()
}

/// An error about the whole of `scene`: [`Error::Load`] naming its file, else
/// [`Error::Invalid`].
pub(crate) fn scene_error(scene: &Scene, message: String) -> Error {
    match &scene.source {
        Some(path) => Error::load(path, message),
        None => Error::Invalid(message),
    }
}

#[cfg(test)]
#[path = "budget_tests.rs"]
mod tests;
