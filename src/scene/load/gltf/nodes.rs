//! The node graph: world transforms composed in f64 from the file's own numbers, and
//! the origin the model's f32 coordinates are stored relative to.
//!
//! glTF stores vertex positions in f32 but node transforms as JSON numbers, which the
//! `gltf` crate reads as f32: a node translated to 10⁶ + 0.3 would already be rounded
//! to 1/16 there. So the transforms are read again from the untyped JSON in f64,
//! composed in f64, and made relative to the model's origin ([`anchor`]) before the
//! cast to f32: a model placed far away keeps the precision of its own vertices
//! ([`crate::scene::rebase`]).

use glam::{DMat4, DQuat, DVec3, Mat4};
use serde_json::Value;

use super::{Doc, MAX_NODE_DEPTH};
use crate::scene::load::diag::Warnings;
use crate::scene::rebase::FAR_RATIO;
use crate::{Error, Result};

/// Visits every node of the scene to render with its world transform relative to
/// `origin` (in f64, then cast), depth first.
pub(super) fn walk(
    doc: &Doc,
    origin: DVec3,
    warnings: &mut Warnings,
    visit: &mut dyn FnMut(&gltf::Node, Mat4, &mut Warnings) -> Result<()>,
) -> Result<()> {
    let to_origin = DMat4::from_translation(-origin);
    walk_f64(doc, warnings, &mut |node, world, warnings| visit(node, (to_origin * world).as_mat4(), warnings))
}

/// The model's origin: the f64 world translation of the first node with a mesh, when
/// it is more than [`FAR_RATIO`] times as far from the file's origin as that mesh
/// reaches from it (its POSITION bounds, scaled by the node): the model lies far from
/// the file's origin, so its coordinates are better stored relative to itself. Zero otherwise:
/// the file's own coordinates.
pub(super) fn anchor(doc: &Doc) -> DVec3 {
    let mut found = None;
    let _ = walk_f64(doc, &mut Warnings::default(), &mut |node, world, _| {
        if found.is_none()
            && let Some(mesh) = node.mesh()
        {
            found = Some((world, reach(&mesh)));
        }
        Ok(())
    });
    let Some((world, reach)) = found else { return DVec3::ZERO };
    let t = world.w_axis.truncate();
    let scale = [world.x_axis, world.y_axis, world.z_axis].iter().map(|c| c.truncate().length()).fold(0.0, f64::max);
    let far = t.abs().max_element() > FAR_RATIO * reach * scale;
    if far && t.is_finite() { t } else { DVec3::ZERO }
}

/// The largest coordinate of `mesh`'s POSITION bounds (∞ when a primitive has none).
fn reach(mesh: &gltf::Mesh) -> f64 {
    let bound = |v: Option<Value>| -> f64 {
        let Some(Value::Array(a)) = v else { return f64::INFINITY };
        a.iter().map(|x| x.as_f64().map_or(f64::INFINITY, f64::abs)).fold(0.0, f64::max)
    };
    mesh.primitives()
        .filter_map(|p| p.get(&gltf::Semantic::Positions))
        .map(|a| bound(a.min()).max(bound(a.max())))
        .fold(0.0, f64::max)
}

/// The node's local transform from the file's numbers in f64: `matrix` (column-major)
/// or translation · rotation · scale; the `gltf` crate's f32 values where the JSON
/// cannot be read so (it validated them already).
fn local(doc: &Doc, node: &gltf::Node) -> DMat4 {
    let json = doc.json_item("nodes", node.index());
    let numbers = |key: &str, n: usize| -> Option<Vec<f64>> {
        let a = json?.get(key)?.as_array()?;
        let v: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
        (v.len() == n && a.len() == n).then_some(v)
    };
    let given = |key: &str| json.and_then(|j| j.get(key)).is_some();
    let crate_value = || Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
    if given("matrix") {
        return numbers("matrix", 16).map_or_else(crate_value, |m| DMat4::from_cols_slice(&m));
    }
    let t = if given("translation") { numbers("translation", 3) } else { Some(vec![0.0; 3]) };
    let r = if given("rotation") { numbers("rotation", 4) } else { Some(vec![0.0, 0.0, 0.0, 1.0]) };
    let s = if given("scale") { numbers("scale", 3) } else { Some(vec![1.0; 3]) };
    let (Some(t), Some(r), Some(s)) = (t, r, s) else { return crate_value() };
    let rotation = DQuat::from_xyzw(r[0], r[1], r[2], r[3]);
    let rotation = if rotation.length() > 0.0 { rotation.normalize() } else { DQuat::IDENTITY };
    DMat4::from_scale_rotation_translation(DVec3::from_slice(&s), rotation, DVec3::from_slice(&t))
}

/// [`walk`] with the world transforms in f64.
fn walk_f64(
    doc: &Doc,
    warnings: &mut Warnings,
    visit: &mut dyn FnMut(&gltf::Node, DMat4, &mut Warnings) -> Result<()>,
) -> Result<()> {
    let n = doc.document.nodes().len();
    let mut state = Walk { doc, visited: vec![false; n], on_path: vec![false; n] };
    let roots: Vec<gltf::Node> = match doc.document.default_scene().or_else(|| doc.document.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; n];
            for node in doc.document.nodes() {
                for c in node.children() {
                    child[c.index()] = true;
                }
            }
            if n > 0 {
                warnings.add(&doc.path, "no scene defined; rendering all root nodes");
            }
            doc.document.nodes().filter(|node| !child[node.index()]).collect()
        }
    };
    for root in roots {
        state.node(&root, DMat4::IDENTITY, 0, warnings, visit)?;
    }
    Ok(())
}

struct Walk<'d> {
    doc: &'d Doc,
    visited: Vec<bool>,
    on_path: Vec<bool>,
}

impl Walk<'_> {
    fn node(
        &mut self,
        node: &gltf::Node,
        parent: DMat4,
        depth: usize,
        warnings: &mut Warnings,
        visit: &mut dyn FnMut(&gltf::Node, DMat4, &mut Warnings) -> Result<()>,
    ) -> Result<()> {
        let i = node.index();
        let path = &self.doc.path;
        if self.on_path[i] {
            return Err(Error::load(path, format!("node {i}: recursive node graph (node {i} is its own ancestor)")));
        }
        if self.visited[i] {
            warnings.add(path, format!("node {i} has more than one parent (invalid glTF); used once"));
            return Ok(());
        }
        if depth >= MAX_NODE_DEPTH {
            return Err(Error::load(path, format!("node {i}: node hierarchy deeper than {MAX_NODE_DEPTH}")));
        }
        let local = local(self.doc, node);
        if !local.is_finite() || !local.as_mat4().is_finite() {
            return Err(Error::load(path, format!("node {i}: transform is not finite")));
        }
        self.visited[i] = true;
        self.on_path[i] = true;
        let world = parent * local;
        visit(node, world, warnings)?;
        for child in node.children() {
            self.node(&child, world, depth + 1, warnings, visit)?;
        }
        self.on_path[i] = false;
        Ok(())
    }
}
