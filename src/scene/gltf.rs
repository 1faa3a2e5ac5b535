//! glTF 2.0 geometry: every triangle primitive of the default scene, in world space.
//!
//! This stage reads positions and indices only; materials, cameras and lights come
//! with the scene loader.

use std::path::Path;

use glam::{Mat4, Vec3};

use super::TriangleMesh;
use crate::{Error, Result};

/// Deepest node hierarchy followed; deeper (or cyclic) graphs are an error.
const MAX_NODE_DEPTH: usize = 256;

/// Loads all triangles of the default scene (or the first scene) of a `.gltf`/`.glb`
/// file into one world-space mesh, applying node transforms.
///
/// # Errors
/// [`Error::Load`] naming the file, and the mesh or accessor, when the file cannot be
/// read, is not glTF, or has out-of-range indices or missing buffers.
pub fn load_triangles(path: &Path) -> Result<TriangleMesh> {
    let gltf = gltf::Gltf::open(path).map_err(|e| Error::load(path, format!("not a readable glTF file: {e}")))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone())
        .map_err(|e| Error::load(path, format!("buffer: {e}")))?;
    let scene = gltf
        .document
        .default_scene()
        .or_else(|| gltf.document.scenes().next())
        .ok_or_else(|| Error::load(path, "no scene"))?;
    let mut mesh = TriangleMesh::default();
    for node in scene.nodes() {
        add_node(path, &node, Mat4::IDENTITY, &buffers, &mut mesh, 0)?;
    }
    Ok(mesh)
}

fn add_node(
    path: &Path,
    node: &gltf::Node,
    parent: Mat4,
    buffers: &[gltf::buffer::Data],
    out: &mut TriangleMesh,
    depth: usize,
) -> Result<()> {
    if depth > MAX_NODE_DEPTH {
        return Err(Error::load(
            path,
            format!("node {}: hierarchy deeper than {MAX_NODE_DEPTH} (a cycle?)", node.index()),
        ));
    }
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(m) = node.mesh() {
        for prim in m.primitives() {
            add_primitive(path, m.index(), &prim, world, buffers, out)?;
        }
    }
    for child in node.children() {
        add_node(path, &child, world, buffers, out, depth + 1)?;
    }
    Ok(())
}

fn add_primitive(
    path: &Path,
    mesh_index: usize,
    prim: &gltf::Primitive,
    world: Mat4,
    buffers: &[gltf::buffer::Data],
    out: &mut TriangleMesh,
) -> Result<()> {
    use gltf::mesh::Mode;
    let place = || format!("mesh {mesh_index} primitive {}", prim.index());
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| Error::load(path, format!("{}: no POSITION data", place())))?
        .map(|p| world.transform_point3(Vec3::from(p)))
        .collect();
    let n = positions.len() as u32;
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n).collect(),
    };
    if let Some(bad) = indices.iter().find(|&&i| i >= n) {
        return Err(Error::load(path, format!("{}: index {bad} out of range ({n} vertices)", place())));
    }
    let tris: Vec<[u32; 3]> = match prim.mode() {
        Mode::Triangles => indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                let (a, b, c) = (indices[k - 2], indices[k - 1], indices[k]);
                if k % 2 == 0 { [a, b, c] } else { [b, a, c] }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len()).map(|k| [indices[0], indices[k - 1], indices[k]]).collect(),
        _ => return Ok(()), // points and lines carry no surface
    };
    let offset = u32::try_from(out.positions.len())
        .ok()
        .filter(|o| o.checked_add(n).is_some())
        .ok_or_else(|| Error::load(path, format!("{}: more than 2³² vertices in all", place())))?;
    out.positions.extend(positions);
    out.indices.extend(tris.into_iter().map(|t| t.map(|i| i + offset)));
    Ok(())
}
