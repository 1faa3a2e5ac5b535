//! Generated meshes for tests and benchmarks: closed spheres and random triangle soups
//! (feature `testing`).

use glam::Vec3;

use super::TriangleMesh;
use crate::geom::SplitMix64;

/// A closed, watertight icosphere of `radius` around `center`, subdivided `levels`
/// times (20·4^levels triangles), with shared vertices and outward winding.
#[must_use]
pub fn icosphere(center: Vec3, radius: f32, levels: u32) -> TriangleMesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut midpoints = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = mid(a, b, &mut positions);
                let bc = mid(b, c, &mut positions);
                let ca = mid(c, a, &mut positions);
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    for p in &mut positions {
        *p = center + radius * *p;
    }
    TriangleMesh::new(positions, tris)
}

/// `count` random triangles in the unit cube, each with edges up to `size`, from a
/// seeded generator (SplitMix64), so every run builds the same soup.
#[must_use]
pub fn triangle_soup(count: usize, size: f32, seed: u64) -> TriangleMesh {
    let mut rng = SplitMix64(seed);
    let mut next = move || rng.next_f32();
    let mut positions = Vec::with_capacity(3 * count);
    for _ in 0..count {
        let c = Vec3::new(next(), next(), next());
        for _ in 0..3 {
            positions.push(c + size * (Vec3::new(next(), next(), next()) - 0.5));
        }
    }
    let indices = (0..count as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    TriangleMesh::new(positions, indices)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icosphere_is_closed_and_outward() {
        let m = icosphere(Vec3::new(1.0, 2.0, 3.0), 2.0, 2);
        assert_eq!(m.len(), 20 * 16);
        assert_eq!(m.positions.len(), 10 * 16 + 2, "Euler: V = 10·4^n + 2");
        // Every edge is shared by exactly two triangles, in opposite directions.
        let mut edges = std::collections::HashMap::new();
        for t in &m.indices {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        assert!(edges.iter().all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1)));
        for i in 0..m.len() {
            let [p0, p1, p2] = m.triangle(i).unwrap();
            let n = (p1 - p0).cross(p2 - p0);
            assert!(n.dot(p0 - Vec3::new(1.0, 2.0, 3.0)) > 0.0, "triangle {i} faces inward");
        }
    }

    #[test]
    fn soup_is_deterministic() {
        let a = triangle_soup(100, 0.1, 7);
        let b = triangle_soup(100, 0.1, 7);
        assert_eq!(a.positions, b.positions);
        assert_ne!(a.positions, triangle_soup(100, 0.1, 8).positions);
        assert!(a.positions.iter().all(|p| p.cmpge(Vec3::splat(-0.05)).all() && p.cmple(Vec3::splat(1.05)).all()));
    }
}
