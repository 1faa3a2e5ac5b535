//! A two-level BVH for instanced scenes: a top-level tree over the instances' world
//! bounds, each leaf pointing to one shared bottom-level [`Bvh`] per prototype shape,
//! beside a single-level [`Bvh`] over the scene's world-space shapes.
//!
//! A ray reaching an instance is transformed into object space by the inverse
//! transform, its direction not renormalized, so `t` means the same in both spaces and
//! hits compare across instances without rescaling. The bottom-level query runs with
//! the closest `t` found so far as its `t_max`; a hit's normal goes back to world space
//! by the inverse transpose, and its geometry id becomes the instance's
//! (`shapes.len() + k`). The hit point and its error bound are recomputed in object
//! space and brought to world space by the instance
//! ([`crate::geom::Instance::point_to_world`]), so the robust offset holds.
//!
//! The top-level tree is binary, split by the surface area heuristic over the
//! instances' sorted centroids, leaves of up to [`TOP_LEAF_SIZE`] instances,
//! traversed nearest child first. It traces single rays only: its
//! [`crate::accel::Accel::intersect_batch`] is the trait's, one ray at a time (the
//! packets of `packet.rs` are the single-level [`Bvh`]'s).

use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use super::{Bvh, BvhOptions};
use crate::accel::object_range::ObjectRange;
use crate::accel::{Accel, AccelInfo, Backend, Hit};
use crate::geom::float::gamma;
use crate::geom::{Aabb, Instance, Ray, Shape, TriangleMesh};

/// Most instances in one top-level leaf.
pub const TOP_LEAF_SIZE: usize = 2;
/// Top-level levels split by the SAH; deeper ones split at the median.
const SAH_DEPTH: usize = 48;

/// A top-level node: a leaf over `order[first..first + count]`, or (count 0) an inner
/// node whose children are the next node and node `first`, split along `axis`.
#[derive(Clone, Copy, Debug)]
struct TopNode {
    bounds: Aabb,
    first: u32,
    count: u32,
    axis: u8,
}

/// One instance as the top level sees it.
#[derive(Clone, Copy, Debug)]
struct Placed {
    instance: Instance,
    /// Index into [`TwoLevel::bottom`].
    bottom: u32,
    /// The hit's geometry id.
    geom_id: u32,
}

/// Instanced scenes on our side: see the module docs.
#[derive(Debug)]
pub struct TwoLevel {
    /// The world-space shapes (prototypes left out, ids kept); `None` when there are none.
    flat: Option<Bvh>,
    /// One bottom-level tree per prototype shape.
    bottom: Vec<Bvh>,
    placed: Vec<Placed>,
    /// Instances in top-level leaf order (indices into `placed`).
    order: Vec<u32>,
    nodes: Vec<TopNode>,
    info: AccelInfo,
    /// How far the instances carry rays into their spaces: rays carried beyond
    /// Embree's range miss whole, as on Embree ([`ObjectRange`]).
    object_range: Option<ObjectRange>,
}

impl TwoLevel {
    /// Whether `ray` is answered: valid, and valid in every instance's space.
    #[inline]
    fn answers(&self, ray: &Ray) -> bool {
        ray.is_valid() && self.object_range.is_none_or(|r| r.admits(ray))
    }

    /// Builds over `shapes` and `instances`: shapes some instance points to become
    /// bottom-level trees, the others one world-space tree. Instances of shapes out of
    /// range, or of shapes without valid primitives, are left out.
    #[must_use]
    pub fn build(shapes: &[Shape], instances: &[Instance], options: &BvhOptions) -> TwoLevel {
        let start = Instant::now();
        let prototype = crate::geom::prototype_mask(shapes.len(), instances);
        let empty = Shape::Triangles(std::sync::Arc::new(TriangleMesh::default()));
        let flat = prototype.iter().any(|p| !p).then(|| {
            let world: Vec<Shape> =
                shapes.iter().zip(&prototype).map(|(s, &p)| if p { empty.clone() } else { s.clone() }).collect();
            Bvh::build(&world, options)
        });
        // Bottom-level trees, in order of first use.
        let mut slot = vec![u32::MAX; shapes.len()];
        let mut used = Vec::new();
        for i in instances {
            let s = i.shape() as usize;
            if s < shapes.len() && slot[s] == u32::MAX {
                slot[s] = used.len() as u32;
                used.push(s);
            }
        }
        let (bottom, bounds): (Vec<Bvh>, Vec<Aabb>) = used
            .par_iter()
            .map(|&s| (Bvh::build(std::slice::from_ref(&shapes[s]), options), shapes[s].bounds()))
            .unzip();
        let mut placed = Vec::new();
        let mut world = Vec::new();
        for (k, instance) in instances.iter().enumerate() {
            let Some(&b) = slot.get(instance.shape() as usize) else { continue };
            let box_ = padded(instance.world_bounds(bounds[b as usize]));
            if box_.is_empty() || bottom[b as usize].primitives() == 0 {
                continue;
            }
            let Ok(geom_id) = u32::try_from(shapes.len() + k) else { continue };
            placed.push(Placed { instance: *instance, bottom: b, geom_id });
            world.push(box_);
        }
        let mut order: Vec<u32> = (0..placed.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * placed.len());
        if !placed.is_empty() {
            build_top(&mut nodes, &mut order, &world, 0, 0);
        }
        let primitives = flat.as_ref().map_or(0, Bvh::primitives) + bottom.iter().map(Bvh::primitives).sum::<usize>();
        let memory_bytes = size_of::<TwoLevel>()
            + flat.as_ref().map_or(0, Bvh::memory_bytes)
            + bottom.iter().map(Bvh::memory_bytes).sum::<usize>()
            + placed.capacity() * size_of::<Placed>()
            + order.capacity() * size_of::<u32>()
            + nodes.capacity() * size_of::<TopNode>();
        let info =
            AccelInfo { backend: Backend::Bvh, primitives, memory_bytes, build_seconds: start.elapsed().as_secs_f64() };
        let object_range = ObjectRange::of(instances);
        TwoLevel { flat, bottom, placed, order, nodes, info, object_range }
    }

    /// Number of instances in the top-level tree.
    #[must_use]
    pub fn instance_count(&self) -> usize {
        self.placed.len()
    }

    /// Visits the instances whose boxes `ray` enters within `[t_min, t_max()]`, nearest
    /// child first; `visit` returns false to stop. `t_max` is re-read after every visit.
    fn traverse(&self, ray: &Ray, t_max: &dyn Fn() -> f32, visit: &mut dyn FnMut(&Placed) -> bool) {
        if self.nodes.is_empty() {
            return;
        }
        let inv_d = ray.d.recip();
        // At most SAH_DEPTH SAH levels, then median splits halve: depth ≤ 48 + 32, and
        // a depth-first stack holds at most one entry per level plus one.
        let mut stack = [0u32; 128];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !enters(&node.bounds, ray.o, inv_d, ray.t_min, t_max()) {
                continue;
            }
            if node.count > 0 {
                let leaf = &self.order[node.first as usize..(node.first + node.count) as usize];
                for &k in leaf {
                    if !visit(&self.placed[k as usize]) {
                        return;
                    }
                }
                continue;
            }
            // The left child (lower coordinates along `axis`) is the next node. The
            // child the ray reaches first is pushed last, so it is popped first.
            let (left, right) = (stack[top] + 1, node.first);
            let (later, sooner) = if ray.d[node.axis as usize] < 0.0 { (left, right) } else { (right, left) };
            stack[top] = later;
            stack[top + 1] = sooner;
            top += 2;
        }
    }
}

impl Accel for TwoLevel {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if !self.answers(ray) {
            return None;
        }
        let best = std::cell::Cell::new(self.flat.as_ref().and_then(|f| f.intersect(ray)));
        let t_max = || best.get().map_or(ray.t_max, |h| h.t);
        self.traverse(ray, &t_max, &mut |p| {
            let local = Ray { t_max: t_max(), ..p.instance.ray_to_object(ray) };
            if let Some(h) = self.bottom[p.bottom as usize].intersect(&local)
                && best.get().is_none_or(|b| h.t < b.t)
            {
                best.set(Some(Hit { ng: p.instance.normal_to_world(h.ng), geom_id: p.geom_id, ..h }));
            }
            true
        });
        best.get()
    }

    fn occluded(&self, ray: &Ray) -> bool {
        if !self.answers(ray) {
            return false;
        }
        if self.flat.as_ref().is_some_and(|f| f.occluded(ray)) {
            return true;
        }
        let mut hit = false;
        self.traverse(ray, &|| ray.t_max, &mut |p| {
            hit = self.bottom[p.bottom as usize].occluded(&p.instance.ray_to_object(ray));
            !hit
        });
        hit
    }

    fn info(&self) -> AccelInfo {
        self.info.clone()
    }
}

/// True when the ray `o + t·d` (`inv_d` = 1/d) meets `b` for some t in `[t_min, t_max]`.
/// The far distance is scaled by 1 + 2γ₃ as pbrt-v4 does, so rounding never culls.
#[inline]
fn enters(b: &Aabb, o: Vec3, inv_d: Vec3, t_min: f32, t_max: f32) -> bool {
    let t0 = (b.min - o) * inv_d;
    let t1 = (b.max - o) * inv_d;
    // NaN (0·∞, a ray in a slab's plane) is dropped by f32::min/max: conservative.
    let near = t0.min(t1).max_element().max(t_min);
    let far = t0.max(t1).min_element().min(t_max) * (1.0 + 2.0 * gamma(3));
    near <= far
}

/// `b` grown by a few ulps of its coordinates, so transforming the corners cannot
/// round the box inside a transformed vertex.
fn padded(b: Aabb) -> Aabb {
    if b.is_empty() {
        return b;
    }
    let pad = Vec3::splat(b.min.abs().max(b.max.abs()).max_element() * 8.0 * f32::EPSILON + f32::MIN_POSITIVE);
    Aabb { min: b.min - pad, max: b.max + pad }
}

/// Appends the subtree over the instances `order` (a slice of the full order starting
/// at `offset`), reordering them; its root is the first node appended. Splits by the
/// surface area heuristic over every sorted position on each axis (instances are
/// few), and at the median below [`SAH_DEPTH`] levels, so the depth stays bounded.
fn build_top(nodes: &mut Vec<TopNode>, order: &mut [u32], boxes: &[Aabb], offset: u32, depth: usize) {
    let bounds = order.iter().fold(Aabb::EMPTY, |b, &k| b.union(boxes[k as usize]));
    let me = nodes.len();
    nodes.push(TopNode { bounds, first: offset, count: order.len() as u32, axis: 0 });
    if order.len() <= TOP_LEAF_SIZE {
        return;
    }
    let centroid = |k: u32, axis: usize| boxes[k as usize].center()[axis];
    let sort = |order: &mut [u32], axis: usize| {
        order.sort_unstable_by(|&a, &b| centroid(a, axis).total_cmp(&centroid(b, axis)))
    };
    let n = order.len();
    let (axis, mid) = if depth < SAH_DEPTH {
        // Cost of a split after i instances: area(left)·i + area(right)·(n − i).
        let mut best = (f32::INFINITY, 0, n / 2);
        let mut right = vec![0.0f32; n];
        for a in 0..3 {
            sort(order, a);
            let mut b = Aabb::EMPTY;
            for i in (1..n).rev() {
                b = b.union(boxes[order[i] as usize]);
                right[i] = b.half_area();
            }
            let mut b = Aabb::EMPTY;
            for i in 1..n {
                b = b.union(boxes[order[i - 1] as usize]);
                let cost = b.half_area() * i as f32 + right[i] * (n - i) as f32;
                if cost < best.0 {
                    best = (cost, a, i);
                }
            }
        }
        (best.1, best.2)
    } else {
        let extent = order.iter().fold(Aabb::EMPTY, |b, &k| b.grow(boxes[k as usize].center())).extent();
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        (axis, n / 2)
    };
    sort(order, axis);
    let (left, right) = order.split_at_mut(mid);
    build_top(nodes, left, boxes, offset, depth + 1);
    let right_root = nodes.len() as u32;
    build_top(nodes, right, boxes, offset + mid as u32, depth + 1);
    nodes[me] = TopNode { bounds, first: right_root, count: 0, axis: axis as u8 };
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::{Affine3A, Quat};

    use super::*;
    use crate::geom::Sphere;

    fn quad() -> Shape {
        let p = vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        Shape::Triangles(Arc::new(TriangleMesh::new(p, vec![[0, 1, 2], [0, 2, 3]])))
    }

    fn build(shapes: &[Shape], instances: &[Instance]) -> TwoLevel {
        TwoLevel::build(shapes, instances, &BvhOptions::default())
    }

    #[test]
    fn the_nearest_instance_wins_with_world_t_and_normal() {
        // Quads at z = 0, −2 (scaled ×3: t stays a world distance) and −4; a ray down −Z.
        let shapes = [quad()];
        let at = |z: f32, s: f32| {
            Instance::new(0, Affine3A::from_scale_rotation_translation(Vec3::splat(s), Quat::IDENTITY, Vec3::Z * z))
                .unwrap()
        };
        let instances = [at(-4.0, 1.0), at(0.0, 1.0), at(-2.0, 3.0)];
        let accel = build(&shapes, &instances);
        let h = accel.intersect(&Ray::new(Vec3::new(0.5, 0.25, 5.0), -Vec3::Z)).expect("hit");
        assert_eq!((h.t, h.geom_id, h.ng), (5.0, 2, Vec3::Z));
        // Through the ×3 instance, t is 7 to the rounding of the inverse scale (1/3).
        let h = accel.intersect(&Ray::with_range(Vec3::new(0.5, 0.25, 5.0), -Vec3::Z, 5.5, 100.0)).expect("hit");
        assert!((h.t - 7.0).abs() <= 1e-6 && h.geom_id == 3, "{h:?}");
        // Outside the unit quads, inside the ×3 one.
        let h = accel.intersect(&Ray::new(Vec3::new(2.5, 0.0, 5.0), -Vec3::Z)).expect("hit");
        assert!((h.t - 7.0).abs() <= 1e-6 && h.geom_id == 3 && h.ng == Vec3::Z, "{h:?}");
        assert!(accel.occluded(&Ray::with_range(Vec3::new(2.5, 0.0, 5.0), -Vec3::Z, 0.0, 7.5)));
        assert!(!accel.occluded(&Ray::with_range(Vec3::new(2.5, 0.0, 5.0), -Vec3::Z, 0.0, 6.5)));
        assert!(accel.intersect(&Ray::new(Vec3::new(3.5, 0.0, 5.0), -Vec3::Z)).is_none());
    }

    #[test]
    fn world_shapes_and_instances_mix_and_prototypes_are_not_drawn_in_place() {
        // Shape 0 is a prototype (at the origin, never drawn there); shape 1 a world sphere.
        let sphere = Shape::Spheres(Arc::new(vec![Sphere { center: Vec3::new(0.0, 0.0, -10.0), radius: 1.0 }]));
        let shapes = [quad(), sphere];
        let moved = Instance::new(0, Affine3A::from_translation(Vec3::new(5.0, 0.0, 0.0))).unwrap();
        let accel = build(&shapes, &[moved]);
        let h = accel.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z)).expect("sphere");
        assert_eq!((h.t, h.geom_id), (14.0, 1));
        let h = accel.intersect(&Ray::new(Vec3::new(5.0, 0.0, 5.0), -Vec3::Z)).expect("instance");
        assert_eq!((h.t, h.geom_id), (5.0, 2));
    }

    #[test]
    fn many_instances_match_a_linear_scan() {
        // 300 instances on a jittered grid, rays at random: the tree finds what a loop
        // over all instances finds.
        let shapes = [quad()];
        let mut rng = crate::geom::SplitMix64(7);
        let instances: Vec<Instance> = (0..300)
            .map(|i| {
                let t = Vec3::new((i % 20) as f32 * 2.5, (i / 20) as f32 * 2.5, rng.next_f32() * 4.0);
                let r = Quat::from_rotation_y(rng.next_f32() - 0.5);
                Instance::new(0, Affine3A::from_rotation_translation(r, t)).unwrap()
            })
            .collect();
        let accel = build(&shapes, &instances);
        let singles: Vec<Bvh> = vec![Bvh::build(&shapes, &BvhOptions::default())];
        for _ in 0..2000 {
            let o = Vec3::new(rng.next_f32() * 50.0, rng.next_f32() * 40.0, 10.0);
            let d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, -1.0);
            let ray = Ray::new(o, d);
            let expect = instances
                .iter()
                .enumerate()
                .filter_map(|(k, i)| singles[0].intersect(&i.ray_to_object(&ray)).map(|h| (h.t, k as u32 + 1)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = accel.intersect(&ray).map(|h| (h.t, h.geom_id));
            assert_eq!(got, expect, "ray {ray:?}");
        }
    }
}
