//! What a scene lacks, made up sensibly: a camera framing it, and lights.
//!
//! - Camera: horizontal field of view 40°, looking at the centre of the scene's bounds
//!   from the front (+Z) and above (about 19° up), far enough that the bounding
//!   sphere fits the image (the image's aspect comes from the render settings).
//! - Lights, when the scene has none and its environment lights nothing: each emissive mesh (up to
//!   [`MAX_EMITTER_LIGHTS`], the brightest) becomes a point light at its centre,
//!   just off the surface towards the scene, with intensity L·A (radiance × area, the
//!   on-axis intensity of a Lambertian emitter). Without emitters, a key and a fill
//!   point light around the camera, at the camera's distance d, with intensity
//!   E·d² so that the irradiance they give at the scene's centre is E = 1.0 (key)
//!   and E = 0.25 (fill) W/m².

use glam::Vec3;

use super::{Camera, Illuminant, Light, Projection, Scene, Shape};

/// Horizontal field of view of the default camera.
pub const DEFAULT_FOV_X_DEGREES: f32 = 40.0;
/// Most lights made from emissive meshes.
pub const MAX_EMITTER_LIGHTS: usize = 8;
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
    // An environment that lights the scene is its light.
    let lit = scene.environment.as_ref().is_some_and(|e| e.light.is_some());
    if scene.lights.is_empty() && !lit {
        scene.lights = emitter_lights(scene, center, radius);
    }
    if scene.lights.is_empty() && !lit {
        let camera = scene.camera.as_ref().map_or_else(|| framing_camera(center, radius, 1.0), Clone::clone);
        scene.lights = light_rig(&camera, center, radius);
    }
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

/// Point lights standing in for the brightest emissive meshes.
fn emitter_lights(scene: &Scene, center: Vec3, radius: f32) -> Vec<Light> {
    let mut found: Vec<(f32, Light)> = Vec::new();
    let prototype = scene.prototypes();
    for (shape, surface, instance) in (0..scene.geometry_count() as u32).filter_map(|g| {
        let (s, instance) = scene.placement(g)?;
        (instance.is_some() || !prototype[s as usize]).then_some((
            &scene.shapes[s as usize],
            scene.surface(g)?,
            instance,
        ))
    }) {
        let Some(material) = scene.materials.get(surface.material as usize) else { continue };
        let (Shape::Triangles(mesh), true) = (shape, material.emission.max_element() > 0.0) else { continue };
        let place = |p: Vec3| instance.map_or(p, |i| i.to_world().transform_point3(p));
        let (mut area, mut centroid, mut normal) = (0.0f32, Vec3::ZERO, Vec3::ZERO);
        for i in (0..mesh.len()).filter(|&i| mesh.is_valid_triangle(i)) {
            let Some([a, b, c]) = mesh.triangle(i).map(|t| t.map(place)) else { continue };
            let n = (b - a).cross(c - a);
            let da = 0.5 * n.length();
            area += da;
            centroid += da * (a + b + c) / 3.0;
            normal += n;
        }
        if area <= 0.0 || !area.is_finite() {
            continue;
        }
        centroid /= area;
        let mut n = normal.normalize_or_zero();
        if n.dot(center - centroid) < 0.0 {
            n = -n;
        }
        let intensity = material.emission * area;
        let position = centroid + n * (1e-3 * radius);
        found.push((
            intensity.element_sum(),
            Light::Point { position, intensity, range: None, illuminant: Illuminant::D65 },
        ));
    }
    found.sort_by(|a, b| b.0.total_cmp(&a.0));
    found.into_iter().take(MAX_EMITTER_LIGHTS).map(|(_, l)| l).collect()
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::geom::TriangleMesh;
    use crate::scene::Surface;
    use crate::shading::material::Material;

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
    fn emitters_become_point_lights() {
        let mut s = quad_scene(Vec3::splat(2.0));
        add_defaults(&mut s);
        assert_eq!(s.lights.len(), 1);
        let Light::Point { position, intensity, .. } = s.lights[0] else { panic!("point light") };
        assert_eq!(intensity, Vec3::splat(8.0), "L·A = 2 · 4");
        assert!(position.x.abs() < 1e-6 && position.z.abs() < 1e-6);
    }
}
