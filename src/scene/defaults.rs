//! What a scene lacks, made up sensibly: a camera framing it, and lights.
//!
//! - Camera: horizontal field of view 40°, looking at the centre of the scene's bounds
//!   from the front (+Z) and above (about 19° up), far enough that the bounding
//!   sphere fits the image (the image's aspect comes from the render settings).
//! - Lights, when the scene has none, its environment lights nothing and no emitting
//!   mesh is a lamp: a key and a fill point light around the camera, at the camera's
//!   distance d, with intensity E·d² so that the irradiance they give at the scene's
//!   centre is E = 1.0 (key) and E = 0.25 (fill) W/m².
//!
//! Emitting meshes ([`super::emitters`]) always light the scene, as a mesh light. They
//! count as *the scene's lights*, and replace the key and fill, when one of them is a
//! lamp: its emission is uniform, a colour with no texture (OBJ `Ke` without `map_Ke`,
//! glTF `emissiveFactor` without `emissiveTexture`). Emission painted by a texture is
//! taken for details (a screen, a visor's glow, lit windows), which light their
//! surroundings but not a whole model, so the key and fill stay.

use glam::Vec3;

use super::{Camera, Illuminant, Light, Projection, Scene};

/// Horizontal field of view of the default camera.
pub const DEFAULT_FOV_X_DEGREES: f32 = 40.0;
/// Irradiance of the default key light at the scene's centre (W/m²).
pub const KEY_IRRADIANCE: f32 = 1.0;
/// Irradiance of the default fill light at the scene's centre (W/m²).
pub const FILL_IRRADIANCE: f32 = 0.25;

/// Adds a camera when the scene has none, and lights when it has none.
pub fn add_defaults(scene: &mut Scene) {
    let (center, radius) = bounding_sphere(scene);
    if scene.camera.is_none() {
        let aspect = scene.settings.width.max(1) as f32 / scene.settings.height.max(1) as f32;
        scene.camera = Some(framing_camera(center, radius, aspect));
    }
    add_lights(scene, center, radius);
}

/// The key and fill, when `scene` has no lights, its environment lights nothing and no
/// emitter is a lamp (an environment that lights the scene is its light).
fn add_lights(scene: &mut Scene, center: Vec3, radius: f32) {
    let lit = scene.environment.as_ref().is_some_and(|e| e.light.is_some());
    if scene.lights.is_empty() && !lit && !has_lamp(scene) {
        let camera = scene.camera.as_ref().map_or_else(|| framing_camera(center, radius, 1.0), Clone::clone);
        scene.lights = light_rig(&camera, center, radius);
        scene.default_lights = true;
    }
}

/// Applies the default-lights rule again after the scene's environment changed (the
/// command line's `--environment`, `--environment-light`): the key and fill go when
/// the environment now lights the scene, and come when it no longer does and nothing
/// else lights it. Lights of the scene's own stay.
pub fn relight(scene: &mut Scene) {
    if scene.default_lights {
        scene.lights.clear();
        scene.default_lights = false;
    }
    let (center, radius) = bounding_sphere(scene);
    add_lights(scene, center, radius);
}

/// The camera a render sees `scene` through: its own, or (for scenes made in code
/// without one) a [`framing_camera`] around its bounds, for the render's aspect.
#[must_use]
pub fn render_camera(scene: &Scene) -> std::borrow::Cow<'_, Camera> {
    if let Some(c) = &scene.camera {
        return std::borrow::Cow::Borrowed(c);
    }
    let b = scene.bounds();
    let (center, radius) = if b.is_empty() { (Vec3::ZERO, 1.0) } else { (b.center(), 0.5 * b.extent().length()) };
    let aspect = scene.settings.width as f32 / scene.settings.height as f32;
    std::borrow::Cow::Owned(framing_camera(center, radius.max(1e-6), aspect))
}

/// Whether an emitting mesh of `scene` has untextured emission: a lamp, which lights
/// the scene in place of the default key and fill.
#[must_use]
pub fn has_lamp(scene: &Scene) -> bool {
    super::emitters(scene).iter().any(|e| !e.textured)
}

/// Centre and radius of the sphere around the scene's bounds (unit sphere at the
/// origin for an empty scene).
fn bounding_sphere(scene: &Scene) -> (Vec3, f32) {
    let b = scene.bounds();
    if b.is_empty() || !b.min.is_finite() || !b.max.is_finite() {
        return (Vec3::ZERO, 1.0);
    }
    let r = 0.5 * (b.max - b.min).length();
    (b.center(), if r > 0.0 { r } else { 1.0 })
}

/// A camera with [`DEFAULT_FOV_X_DEGREES`] seeing the sphere (`center`, `radius`) whole
/// in an image of `aspect` = width/height, from the front and above.
#[must_use]
pub fn framing_camera(center: Vec3, radius: f32, aspect: f32) -> Camera {
    let fov_x = DEFAULT_FOV_X_DEGREES.to_radians();
    let fov_y = 2.0 * ((0.5 * fov_x).tan() / aspect.max(1e-3)).atan();
    let half = 0.5 * fov_x.min(fov_y);
    let distance = 1.05 * radius / half.sin();
    let eye = center + Vec3::new(0.0, 0.35, 1.0).normalize() * distance;
    Camera::look_at(eye, center, Vec3::Y, DEFAULT_FOV_X_DEGREES)
}

/// A key light above and right of the camera and a fill light left of it.
fn light_rig(camera: &Camera, center: Vec3, radius: f32) -> Vec<Light> {
    let m = camera.to_world;
    let (right, up) = (m.x_axis.truncate().normalize_or_zero(), m.y_axis.truncate().normalize_or_zero());
    let back = m.z_axis.truncate().normalize_or_zero();
    let eye = m.w_axis.truncate();
    let d = match camera.projection {
        Projection::Perspective { .. } => (eye - center).length().max(2.0 * radius),
        Projection::Orthographic { .. } => 3.0 * radius,
    };
    let place = |dir: Vec3, irradiance: f32| {
        let dir = dir.normalize_or(Vec3::Y);
        Light::Point {
            position: center + dir * d,
            intensity: Vec3::splat(irradiance * d * d),
            range: None,
            illuminant: Illuminant::D65,
        }
    };
    vec![place(back + up + 0.7 * right, KEY_IRRADIANCE), place(back + 0.2 * up - right, FILL_IRRADIANCE)]
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::color::Rgb;
    use crate::geom::{Shape, TriangleMesh};
    use crate::scene::Surface;
    use crate::shading::material::Material;
    use crate::shading::texture::{Pattern, Procedural, TexSpace, TextureRef};

    fn quad_scene(emission: Vec3) -> Scene {
        let mesh = TriangleMesh::new(
            vec![
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(-1.0, 0.0, 1.0),
            ],
            vec![[0, 2, 1], [0, 3, 2]],
        );
        Scene {
            shapes: vec![Shape::Triangles(Arc::new(mesh))],
            surfaces: vec![Surface::default()],
            materials: vec![Material { emission, ..Material::default() }],
            ..Scene::default()
        }
    }

    #[test]
    fn rig_gives_unit_irradiance_at_the_centre() {
        let mut s = quad_scene(Vec3::ZERO);
        add_defaults(&mut s);
        assert_eq!(s.lights.len(), 2);
        let Light::Point { position, intensity, .. } = s.lights[0] else { panic!("point light") };
        let e = intensity.x / position.distance_squared(Vec3::ZERO);
        assert!((e - KEY_IRRADIANCE).abs() < 1e-4, "{e}");
        // The camera sees the centre straight ahead.
        let c = s.camera.unwrap();
        let forward = c.to_world.transform_vector3(-Vec3::Z);
        let to_center = (Vec3::ZERO - c.to_world.transform_point3(Vec3::ZERO)).normalize();
        assert!(forward.dot(to_center) > 0.9999);
    }

    #[test]
    fn relighting_follows_the_environment() {
        let mut s = quad_scene(Vec3::ZERO);
        add_defaults(&mut s);
        assert!(s.default_lights && s.lights.len() == 2);
        let mut sky = crate::shading::environment::Environment::color(Rgb::ONE);
        sky.light = Some(16);
        s.environment = Some(sky);
        relight(&mut s);
        assert!(s.lights.is_empty() && !s.default_lights, "the sky lights the scene");
        s.environment.as_mut().unwrap().light = None;
        relight(&mut s);
        assert!(s.default_lights && s.lights.len() == 2, "a backdrop alone: the rig again");
        // A scene's own lights stay whatever the environment does.
        let mut own = quad_scene(Vec3::ZERO);
        own.lights = vec![s.lights[0].clone()];
        own.environment = s.environment.clone();
        own.environment.as_mut().unwrap().light = Some(4);
        relight(&mut own);
        assert_eq!(own.lights.len(), 1);
    }

    #[test]
    fn lamps_replace_the_rig_and_painted_emission_keeps_it() {
        // A lamp: untextured emission that lights.
        let mut s = quad_scene(Vec3::splat(2.0));
        s.materials[0].light = true;
        add_defaults(&mut s);
        assert!(s.lights.is_empty(), "the emitting mesh is the scene's light");
        // Emission that only glows: the rig.
        let mut s = quad_scene(Vec3::splat(2.0));
        add_defaults(&mut s);
        assert_eq!(s.lights.len(), 2);
        // Painted by a texture: details, the rig stays.
        let mut s = quad_scene(Vec3::splat(2.0));
        s.materials[0].light = true;
        let glow = Procedural {
            pattern: Pattern::Checker,
            colors: [Rgb::ZERO, Rgb::ONE],
            space: TexSpace::Uv,
            frequency: 8.0,
        };
        s.materials[0].emission_texture = Some(TextureRef::procedural("glow", glow));
        add_defaults(&mut s);
        assert_eq!(s.lights.len(), 2);
    }
}
