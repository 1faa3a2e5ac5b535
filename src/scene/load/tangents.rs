//! Tangent generation for normal-mapped meshes that come without tangents, with the
//! MikkTSpace algorithm (the `mikktspace` crate), as glTF prescribes.
//!
//! MikkTSpace runs on (u, 1 − v): the bottom-left image origin it assumes, and with
//! which the TANGENT attributes of glTF files are made (glTF's own UVs start at the
//! top left). So generated tangents match the ones files carry, handedness included.
//!
//! MikkTSpace gives one tangent per triangle corner; corners of one vertex that get
//! different tangents (UV seams, mirrored UVs) split the vertex. A mesh without
//! normals gets flat (face) normals first, which splits every vertex by face.

use std::collections::HashMap;

use glam::{Vec2, Vec3, Vec4};

use crate::scene::load::meshdata::MeshData;

struct Corners<'a> {
    positions: &'a [Vec3],
    indices: &'a [[u32; 3]],
    /// Per vertex, or `None` for flat normals.
    normals: Option<&'a [Vec3]>,
    uvs: &'a [Vec2],
    tangents: Vec<[f32; 4]>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.indices[face][vert] as usize
    }

    fn face_normal(&self, face: usize) -> Vec3 {
        let [a, b, c] = self.indices[face].map(|i| self.positions[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }
}

impl mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        match self.normals {
            Some(n) => n[self.vertex(face, vert)].to_array(),
            None => self.face_normal(face).to_array(),
        }
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.uvs[self.vertex(face, vert)];
        [uv.x, 1.0 - uv.y]
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.tangents[3 * face + vert] = tangent;
    }
}

/// Adds MikkTSpace tangents to `mesh` from UV set `uv_set` (and flat normals when the
/// mesh has none), splitting vertices where corners disagree. Returns false, leaving
/// the mesh as it was, when the UV set is missing or the algorithm fails.
pub(crate) fn generate(mesh: &mut MeshData, uv_set: usize) -> bool {
    let Some(uvs) = mesh.uvs.get(uv_set).filter(|s| s.len() == mesh.positions.len()) else {
        return false;
    };
    if mesh.indices.is_empty() {
        return false;
    }
    let mut corners = Corners {
        positions: &mesh.positions,
        indices: &mesh.indices,
        normals: mesh.normals.as_deref(),
        uvs,
        tangents: vec![[0.0; 4]; 3 * mesh.indices.len()],
    };
    if !mikktspace::generate_tangents(&mut corners) {
        return false;
    }
    let flat = corners.normals.is_none();
    let face_normals: Vec<Vec3> =
        if flat { (0..mesh.indices.len()).map(|f| corners.face_normal(f)).collect() } else { Vec::new() };
    let tangents = corners.tangents;

    // Re-weld: one vertex per distinct (original vertex, normal, tangent).
    let mut map: HashMap<(u32, [u32; 3], [u32; 4]), u32> = HashMap::with_capacity(mesh.positions.len());
    let mut origin: Vec<u32> = Vec::with_capacity(mesh.positions.len());
    let mut new_normals: Vec<Vec3> = Vec::new();
    let mut new_tangents: Vec<Vec4> = Vec::with_capacity(mesh.positions.len());
    let mut new_indices = Vec::with_capacity(mesh.indices.len());
    for (f, tri) in mesh.indices.iter().enumerate() {
        let mut out = [0u32; 3];
        for k in 0..3 {
            let t = tangents[3 * f + k];
            let n = if flat { face_normals[f].to_array().map(f32::to_bits) } else { [0; 3] };
            let key = (tri[k], n, t.map(f32::to_bits));
            out[k] = *map.entry(key).or_insert_with(|| {
                origin.push(tri[k]);
                new_tangents.push(Vec4::from_array(t));
                if flat {
                    new_normals.push(face_normals[f]);
                }
                (origin.len() - 1) as u32
            });
        }
        new_indices.push(out);
    }
    let pick = |v: &[Vec3]| origin.iter().map(|&o| v[o as usize]).collect::<Vec<_>>();
    mesh.positions = pick(&mesh.positions);
    mesh.normals = Some(match &mesh.normals {
        Some(n) => pick(n),
        None => new_normals,
    });
    for set in &mut mesh.uvs {
        if !set.is_empty() {
            *set = origin.iter().map(|&o| set[o as usize]).collect();
        }
    }
    mesh.tangents = Some(new_tangents);
    mesh.indices = new_indices;
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_in_xy_gets_plus_x_tangents() {
        // u along +x, v along +y (so the image's top is at −y); normal +z.
        let mut m = MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            indices: vec![[0, 1, 2], [0, 2, 3]],
            normals: Some(vec![Vec3::Z; 4]),
            uvs: vec![vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]],
            tangents: None,
        };
        assert!(generate(&mut m, 0));
        assert_eq!(m.positions.len(), 4, "no seams, no split");
        for t in m.tangents.as_ref().unwrap() {
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            assert_eq!(t.w, -1.0, "bitangent N × T = +y points to decreasing v");
        }
    }

    #[test]
    fn flat_normals_split_vertices_by_face() {
        let mut m = MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            indices: vec![[0, 1, 2], [0, 3, 1]],
            normals: None,
            uvs: vec![vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::Y]],
            tangents: None,
        };
        assert!(generate(&mut m, 0));
        assert_eq!(m.positions.len(), 6);
        let n = m.normals.as_ref().unwrap();
        assert_eq!(n[m.indices[0][0] as usize], Vec3::Z);
        assert_eq!(n[m.indices[1][0] as usize], Vec3::Y);
        assert!(!generate(&mut m, 1), "no UV set 1");
    }
}
