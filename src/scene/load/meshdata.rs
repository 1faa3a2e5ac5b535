//! One shape's vertex data while it is loaded: moved to world space, cleaned of
//! triangles no ray can hit, and turned into a [`Shape`] and its [`Surface`].

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use crate::geom::{Shape, TriangleMesh};
use crate::scene::Surface;

/// UV sets a shape may carry: the sets the shading reads
/// (`shading::texture::MAX_UV_SETS`, which a test keeps equal; defined here too so
/// that the loaders do not depend on the shading layer).
pub(crate) const MAX_UV_SETS: usize = 4;

/// Positions, triangles and the optional per-vertex attributes of one shape.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct MeshData {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles (indices are in range: the loaders check that).
    pub indices: Vec<[u32; 3]>,
    /// Shading normals per vertex.
    pub normals: Option<Vec<Vec3>>,
    /// UV sets per vertex (an empty set is one no texture uses).
    pub uvs: Vec<Vec<Vec2>>,
    /// Tangents per vertex (xyz, w = bitangent sign).
    pub tangents: Option<Vec<Vec4>>,
}

/// What [`MeshData::clean`] removed, summed over a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Dropped {
    /// Triangles with a NaN or infinite vertex.
    pub non_finite: usize,
    /// Triangles of zero area.
    pub degenerate: usize,
    /// Shapes whose normals were unusable (NaN or zero), now flat shaded.
    pub bad_normals: usize,
    /// Shapes whose tangents were unusable (their normal map is then ignored).
    pub bad_tangents: usize,
    /// Texture coordinates that were NaN or infinite, set to 0.
    pub bad_uvs: usize,
}

impl Dropped {
    /// One line describing what was dropped, if anything.
    pub(crate) fn describe(&self) -> Option<String> {
        let mut parts = Vec::new();
        if self.non_finite > 0 {
            parts.push(format!("dropped {} triangles with NaN or infinite vertices", self.non_finite));
        }
        if self.degenerate > 0 {
            parts.push(format!("dropped {} zero-area triangles", self.degenerate));
        }
        if self.bad_normals > 0 {
            parts.push(format!("{} meshes had NaN or zero normals and are flat shaded", self.bad_normals));
        }
        if self.bad_tangents > 0 {
            parts.push(format!("{} meshes had unusable tangents (normal map ignored)", self.bad_tangents));
        }
        if self.bad_uvs > 0 {
            parts.push(format!("{} NaN or infinite texture coordinates set to 0", self.bad_uvs));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

impl MeshData {
    /// Applies `m`: positions as points, normals by the inverse transpose, tangents by
    /// the linear part; a mirroring transform (negative determinant) flips the winding
    /// and the tangents' handedness so that both keep their meaning.
    pub(crate) fn transform(&mut self, m: Mat4) {
        if m == Mat4::IDENTITY {
            return;
        }
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        let linear = Mat3::from_mat4(m);
        let det = linear.determinant();
        if let Some(normals) = &mut self.normals {
            if det != 0.0 && det.is_finite() {
                let nm = linear.inverse().transpose();
                for n in normals.iter_mut() {
                    *n = (nm * *n).normalize_or_zero();
                }
            } else {
                self.normals = None;
            }
        }
        if let Some(tangents) = &mut self.tangents {
            let sign = if det < 0.0 { -1.0 } else { 1.0 };
            for t in tangents.iter_mut() {
                *t = (linear * t.truncate()).normalize_or_zero().extend(t.w * sign);
            }
        }
        if det < 0.0 {
            for t in &mut self.indices {
                t.swap(1, 2);
            }
        }
    }

    /// Drops triangles with non-finite vertices or zero area, then vertices no triangle
    /// uses; replaces unusable normals and tangents by none, and non-finite UVs by 0.
    pub(crate) fn clean(&mut self, dropped: &mut Dropped) {
        let p = &self.positions;
        self.indices.retain(|&[a, b, c]| {
            let (p0, p1, p2) = (p[a as usize], p[b as usize], p[c as usize]);
            if !(p0.is_finite() && p1.is_finite() && p2.is_finite()) {
                dropped.non_finite += 1;
                false
            } else if (p1 - p0).cross(p2 - p0) == Vec3::ZERO {
                dropped.degenerate += 1;
                false
            } else {
                true
            }
        });
        self.compact();
        if let Some(normals) = &mut self.normals {
            let mut ok = true;
            for n in normals.iter_mut() {
                *n = n.normalize_or_zero();
                ok &= *n != Vec3::ZERO;
            }
            if !ok {
                self.normals = None;
                dropped.bad_normals += 1;
            }
        }
        if let Some(tangents) = &mut self.tangents {
            let mut ok = true;
            for t in tangents.iter_mut() {
                let xyz = t.truncate().normalize_or_zero();
                ok &= xyz != Vec3::ZERO && t.w.is_finite();
                *t = xyz.extend(if t.w < 0.0 { -1.0 } else { 1.0 });
            }
            if !ok {
                self.tangents = None;
                dropped.bad_tangents += 1;
            }
        }
        for set in &mut self.uvs {
            for uv in set.iter_mut().filter(|uv| !uv.is_finite()) {
                *uv = Vec2::ZERO;
                dropped.bad_uvs += 1;
            }
        }
    }

    /// Removes vertices that no triangle references, renumbering the triangles.
    fn compact(&mut self) {
        const UNUSED: u32 = u32::MAX;
        let mut remap = vec![UNUSED; self.positions.len()];
        let mut used = 0u32;
        for t in &self.indices {
            for &i in t {
                if remap[i as usize] == UNUSED {
                    remap[i as usize] = used;
                    used += 1;
                }
            }
        }
        if used as usize == self.positions.len() {
            return; // all used: keep the file's vertex order
        }
        for t in &mut self.indices {
            *t = t.map(|i| remap[i as usize]);
        }
        fn gather<T: Copy + Default>(v: &[T], remap: &[u32], used: u32) -> Vec<T> {
            let mut out = vec![T::default(); used as usize];
            for (i, &r) in remap.iter().enumerate() {
                if r != UNUSED {
                    out[r as usize] = v[i];
                }
            }
            out
        }
        self.positions = gather(&self.positions, &remap, used);
        if let Some(n) = &self.normals {
            self.normals = Some(gather(n, &remap, used));
        }
        for set in &mut self.uvs {
            if !set.is_empty() {
                *set = gather(set, &remap, used);
            }
        }
        if let Some(t) = &self.tangents {
            self.tangents = Some(gather(t, &remap, used));
        }
    }

    /// The shape and its surface with `material`.
    pub(crate) fn into_shape(self, material: u32) -> (Shape, Surface) {
        let surface = Surface { material, normals: self.normals, uvs: self.uvs, tangents: self.tangents };
        (Shape::Triangles(Arc::new(TriangleMesh::new(self.positions, self.indices))), surface)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> MeshData {
        MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y, Vec3::splat(9.0)],
            indices: vec![[0, 1, 2], [0, 2, 3]],
            normals: Some(vec![Vec3::Z; 5]),
            uvs: vec![vec![Vec2::ZERO; 5]],
            tangents: Some(vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 5]),
        }
    }

    #[test]
    fn mirror_transform_flips_winding_and_handedness() {
        let mut m = quad();
        m.transform(Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0)));
        assert_eq!(m.indices, vec![[0, 2, 1], [0, 3, 2]]);
        assert_eq!(m.positions[2], Vec3::new(-1.0, 2.0, 0.0));
        assert_eq!(m.normals.as_ref().unwrap()[0], Vec3::Z);
        assert_eq!(m.tangents.as_ref().unwrap()[0], Vec4::new(-1.0, 0.0, 0.0, -1.0));
        // The geometric normal still agrees with the shading normal.
        let [a, b, c] = m.indices[0].map(|i| m.positions[i as usize]);
        assert!((b - a).cross(c - a).z > 0.0);
    }

    #[test]
    fn clean_drops_bad_triangles_and_unused_vertices() {
        let mut m = quad();
        m.positions.push(Vec3::NAN);
        m.indices.push([0, 1, 5]); // NaN vertex
        m.indices.push([0, 1, 1]); // zero area
        let mut d = Dropped::default();
        m.clean(&mut d);
        assert_eq!((d.non_finite, d.degenerate), (1, 1));
        assert_eq!(m.positions.len(), 4, "vertex 4 and the NaN vertex are unused");
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.normals.as_ref().unwrap().len(), 4);
        assert_eq!(
            d.describe().unwrap(),
            "dropped 1 triangles with NaN or infinite vertices; dropped 1 zero-area triangles"
        );
    }

    #[test]
    fn loaders_keep_the_uv_sets_the_shading_reads() {
        assert_eq!(MAX_UV_SETS, crate::shading::texture::MAX_UV_SETS);
    }

    #[test]
    fn zero_normals_mean_flat_shading() {
        let mut m = quad();
        m.normals.as_mut().unwrap()[1] = Vec3::ZERO;
        let mut d = Dropped::default();
        m.clean(&mut d);
        assert_eq!(m.normals, None);
        assert_eq!(d.bad_normals, 1);
    }
}
