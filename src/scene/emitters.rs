//! The scene's emitting meshes: every drawn triangle mesh whose material emits and
//! lights the scene ([`Material::light`]), as the mesh light samples them
//! ([`crate::shading::mesh_light`]).
//!
//! Only triangles light: a sphere's emission glows (camera and secondary rays see it)
//! without lighting other surfaces; a scene file that asks a sphere to light is refused
//! at load time.

use super::{Scene, Shape};
use crate::shading::mesh_light::Emitter;

#[cfg(doc)]
use crate::shading::material::Material;

/// The emitting meshes of `scene`, each as placed (an instanced mesh once per
/// instance), in geometry-id order.
#[must_use]
pub fn emitters(scene: &Scene) -> Vec<Emitter> {
    let prototype = scene.prototypes();
    (0..scene.geometry_count() as u32)
        .filter_map(|g| {
            let (s, instance) = scene.placement(g)?;
            if instance.is_none() && prototype[s as usize] {
                return None;
            }
            let surface = scene.surface(g)?;
            let material = scene.materials.get(surface.material as usize)?;
            let Shape::Triangles(mesh) = scene.shapes.get(s as usize)? else { return None };
            (material.light && material.emission.max_element() > 0.0).then(|| Emitter {
                mesh: mesh.clone(),
                to_world: instance.map(super::Instance::to_world),
                geom_id: g,
                material: surface.material,
                emission: material.emission,
                textured: material.emission_texture.is_some(),
            })
        })
        .collect()
}
