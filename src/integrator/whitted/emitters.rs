//! The scene's emitting meshes as one light ([`MeshLight`]), and the radiance a light
//! sample on them carries.
//!
//! Each triangle is drawn by its estimated power: area × luminance of its mean emission,
//! the mean read from the emission texture at the mip level whose footprint covers the
//! triangle (a lookup at its centroid, of width √A), floored at
//! [`POWER_FLOOR`] of its untextured emission. The radiance of a sample is the
//! emission exactly as a camera ray would see it there: the factor times the texture at
//! the point, finest level.

use glam::Vec3;

use super::Whitted;
use crate::accel::Hit;
use crate::color::{Rgb, luminance};
use crate::geom::Ray;
use crate::scene::Scene;
use crate::shading::mesh_light::{Emitter, MeshLight, MeshSample, POWER_FLOOR};
use crate::shading::texture::TextureSet;

/// The radiance `emitter`'s material emits at barycentrics (u, v) of triangle `prim`
/// (normal `ng`), seen along `d` with a footprint `width` wide: its emission times its
/// texture there.
fn emission_at(
    scene: &Scene,
    textures: &TextureSet,
    e: &Emitter,
    (prim, u, v): (u32, f32, f32),
    ng: Vec3,
    (d, width): (Vec3, f32),
) -> Rgb {
    if !e.textured {
        return e.emission;
    }
    let Some(t) = textures.get(e.material) else { return e.emission };
    let hit = Hit { t: 1.0, u, v, ng, geom_id: e.geom_id, prim_id: prim };
    let sp = scene.surface_point(&Ray::new(Vec3::ZERO, d), &hit);
    t.emission(e.emission, &scene.tex_point(&sp, &hit, d, width))
}

/// The mesh light of `scene`'s emitting meshes, `samples` shadow rays per shading point;
/// `None` when nothing emits.
pub(super) fn mesh_light(scene: &Scene, textures: &TextureSet, samples: u32) -> Option<MeshLight> {
    let emitters = crate::scene::emitters(scene);
    if emitters.is_empty() {
        return None;
    }
    MeshLight::new(emitters, samples, |e, prim, [a, b, c]| {
        let cross = (b - a).cross(c - a);
        let area = 0.5 * cross.length();
        let ng = cross.normalize_or_zero();
        let third = 1.0 / 3.0;
        let mean = emission_at(scene, textures, e, (prim, third, third), ng, (-ng, area.sqrt()));
        area * luminance(mean).max(POWER_FLOOR * luminance(e.emission)).max(0.0)
    })
}

impl Whitted<'_> {
    /// What the mesh light is, for the render's statistics: "emitting meshes: 2
    /// triangles of 1 mesh, 4 shadow rays per shading point" (empty without one).
    pub(in crate::integrator) fn mesh_light_note(&self) -> String {
        let Some((light, _)) = &self.mesh_light else { return String::new() };
        let (t, m) = (light.triangle_count(), light.emitters().len());
        let samples = self.light_samples.unwrap_or(light.samples);
        let plural = |n: usize| if n == 1 { "" } else { "es" };
        format!(
            "emitting meshes: {t} triangle{} of {m} mesh{}, {samples} shadow ray{} per shading point",
            if t == 1 { "" } else { "s" },
            plural(m),
            if samples == 1 { "" } else { "s" }
        )
    }

    /// The radiance the light sample `x` of the mesh light carries toward the shading
    /// point.
    #[inline]
    pub(super) fn mesh_emission(&self, light: &MeshLight, x: &MeshSample) -> Rgb {
        let e = &light.emitters()[x.emitter as usize];
        emission_at(self.scene, &self.textures, e, (x.prim, x.bary[1], x.bary[2]), x.ng, (x.wi, 0.0))
    }
}
