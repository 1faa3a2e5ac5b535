//! What a render has to tell its user ([`super::Render::warnings`], one line each):
//! what it cannot do exactly as the scene and its settings ask, and what it does
//! instead. The library prints nothing; the command line prints these.
//!
//! * spp that is not a square: n×n stratified samples, n = ⌈√spp⌉ ([`super::sampler`]);
//! * a camera made for another aspect ratio than the image's (glTF `aspectRatio`): the
//!   field of view it gives is kept, the other follows the image;
//! * an orthographic view whose half width and height disagree with the image's aspect:
//!   its pixels are not square, the image is stretched;
//! * a texture reading a UV set past [`MAX_UV_SETS`]: the last set kept is read;
//! * (when the render builds the accelerator) `quality = low` on our BVH, which builds
//!   the same tree as at medium; `threads` with Embree, whose build runs on its own
//!   thread pool with every core unless `SNELL_EMBREE_CONFIG` sets `threads`.

use crate::accel::{Backend, BuildQuality};
use crate::scene::settings::RenderSettings;
use crate::scene::{Fov, Projection, Scene};
use crate::shading::texture::{MAX_UV_SETS, TexSpace, TextureRef};

use super::sampler::strata;

/// Aspect ratios further apart than this (relative) are reported.
const ASPECT_TOLERANCE: f32 = 0.01;

/// What any render of `scene` approximates: its sampling, camera and textures.
pub(super) fn of_scene(scene: &Scene) -> Vec<String> {
    let s = &scene.settings;
    let mut warnings = Vec::new();
    let n = strata(s.spp);
    if n * n != s.spp {
        warnings.push(format!(
            "spp {} is not a square: {} samples per pixel are taken ({n}×{n} stratified)",
            s.spp,
            n * n
        ));
    }
    warnings.extend(camera(scene));
    for m in &scene.materials {
        let reads_uvs = |t: &&TextureRef| t.procedural.as_ref().is_none_or(|p| p.space == TexSpace::Uv);
        if let Some(t) = m.textures().filter(reads_uvs).find(|t| t.uv_set as usize >= MAX_UV_SETS) {
            warnings.push(format!(
                "material '{}': a texture reads UV set {}, but only sets 0 to {} are kept: set {} is read",
                m.name,
                t.uv_set,
                MAX_UV_SETS - 1,
                MAX_UV_SETS - 1
            ));
        }
    }
    warnings
}

/// The scene's own camera against the image's aspect ratio (a camera made at render
/// time fits the image).
fn camera(scene: &Scene) -> Option<String> {
    let (s, camera) = (&scene.settings, scene.camera.as_ref()?);
    let image = s.width as f32 / s.height as f32;
    let differs = |a: f32| (image / a - 1.0).abs() > ASPECT_TOLERANCE;
    let size = format!("{}×{}", s.width, s.height);
    match camera.projection {
        Projection::Perspective { fov } => {
            let made = camera.aspect.filter(|&a| differs(a))?;
            let (kept, change) = match fov {
                Fov::Vertical(_) => ("vertical", if image < made { "narrower" } else { "wider" }),
                Fov::Horizontal(_) => ("horizontal", if image < made { "taller" } else { "shorter" }),
            };
            Some(format!(
                "the camera was made for aspect ratio {made:.3} and the image is {size} ({image:.3}): its {kept} \
                 field of view is kept, so the view is {change} than the camera's"
            ))
        }
        Projection::Orthographic { half_width, half_height: Some(half_height) } => {
            let view = half_width / half_height;
            differs(view).then(|| {
                format!(
                    "the orthographic view is {} × {} (aspect ratio {view:.3}) and the image is {size} \
                     ({image:.3}): the pixels are not square, the image is stretched",
                    2.0 * half_width,
                    2.0 * half_height
                )
            })
        }
        Projection::Orthographic { half_height: None, .. } => None,
    }
}

/// What building the accelerator `settings` ask for on `backend` cannot honour.
pub(super) fn of_build(settings: &RenderSettings, backend: Backend) -> Vec<String> {
    let mut warnings = Vec::new();
    if backend == Backend::Bvh && settings.quality == BuildQuality::Low {
        warnings.push("quality low: the BVH has no faster build, so it is built as at medium".to_string());
    }
    if backend == Backend::Embree && settings.threads != 0 && !embree_threads_set() {
        warnings.push(format!(
            "threads {}: Embree builds on its own thread pool with every core (SNELL_EMBREE_CONFIG=threads=N \
             sets its threads); the render runs on {}",
            settings.threads, settings.threads
        ));
    }
    warnings
}

/// True when `SNELL_EMBREE_CONFIG` gives Embree's build a number of threads.
fn embree_threads_set() -> bool {
    #[cfg(feature = "embree")]
    if let Ok(config) = crate::accel::embree::Config::from_env() {
        return config.user().split(',').any(|e| e.split('=').next().is_some_and(|k| k.trim() == "threads"));
    }
    false
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::scene::Camera;
    use crate::shading::material::{Material, Model, Phong};
    use crate::shading::texture::{Pattern, Procedural};

    fn scene(width: u32, height: u32, spp: u32, camera: Option<Camera>) -> Scene {
        let settings = RenderSettings { width, height, spp, ..RenderSettings::default() };
        Scene { settings, camera, ..Scene::default() }
    }

    fn glb_camera(fov: Fov, aspect: f32) -> Camera {
        let projection = Projection::Perspective { fov };
        Camera { projection, aspect: Some(aspect), ..Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0) }
    }

    #[test]
    fn a_plain_scene_has_nothing_to_say() {
        assert_eq!(of_scene(&scene(640, 480, 16, None)), Vec::<String>::new());
        let c = Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0);
        assert_eq!(of_scene(&scene(640, 480, 1, Some(c))), Vec::<String>::new());
        // Within 1%: 1920×1080 for a 16:9 camera.
        assert_eq!(
            of_scene(&scene(1920, 1080, 4, Some(glb_camera(Fov::Vertical(0.5), 16.0 / 9.0)))),
            Vec::<String>::new()
        );
        assert_eq!(of_build(&RenderSettings::default(), Backend::Bvh), Vec::<String>::new());
        assert_eq!(
            of_build(&RenderSettings { threads: 2, ..RenderSettings::default() }, Backend::Bvh),
            Vec::<String>::new()
        );
    }

    #[test]
    fn spp_that_is_not_a_square_is_rounded_up() {
        assert_eq!(
            of_scene(&scene(8, 8, 5, None)),
            ["spp 5 is not a square: 9 samples per pixel are taken (3×3 stratified)"]
        );
    }

    #[test]
    fn a_camera_for_another_aspect_keeps_its_field_of_view() {
        let w = of_scene(&scene(96, 72, 4, Some(glb_camera(Fov::Vertical(0.7), 1.5))));
        assert_eq!(
            w,
            ["the camera was made for aspect ratio 1.500 and the image is 96×72 (1.333): its vertical field of \
              view is kept, so the view is narrower than the camera's"]
        );
        let w = of_scene(&scene(200, 100, 4, Some(glb_camera(Fov::Horizontal(0.7), 1.5))));
        assert!(
            w[0].ends_with("its horizontal field of view is kept, so the view is shorter than the camera's"),
            "{w:?}"
        );
        let mut ortho = Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0);
        ortho.projection = Projection::Orthographic { half_width: 2.0, half_height: Some(2.0) };
        assert_eq!(
            of_scene(&scene(64, 32, 1, Some(ortho.clone()))),
            ["the orthographic view is 4 × 4 (aspect ratio 1.000) and the image is 64×32 (2.000): the pixels are \
              not square, the image is stretched"]
        );
        ortho.projection = Projection::Orthographic { half_width: 2.0, half_height: None };
        assert_eq!(of_scene(&scene(64, 32, 1, Some(ortho))), Vec::<String>::new());
    }

    #[test]
    fn a_uv_set_past_the_last_kept_is_named() {
        let mut s = scene(8, 8, 1, None);
        let pattern =
            |space| Procedural { pattern: Pattern::Checker, colors: [Vec3::ZERO, Vec3::ONE], space, frequency: 1.0 };
        let procedural = |space| TextureRef { uv_set: 7, ..TextureRef::procedural("p", pattern(space)) };
        let image = TextureRef { procedural: None, ..procedural(TexSpace::Uv) };
        for (texture, warns) in [(procedural(TexSpace::Object), false), (procedural(TexSpace::Uv), true), (image, true)]
        {
            let model = Model::Phong(Phong { diffuse_texture: Some(texture), ..Phong::default() });
            s.materials = vec![Material { name: "wood".into(), model, ..Material::default() }];
            let want = ["material 'wood': a texture reads UV set 7, but only sets 0 to 3 are kept: set 3 is read"];
            assert_eq!(of_scene(&s), if warns { &want[..] } else { &[] });
        }
    }

    #[test]
    fn what_a_backend_cannot_build_is_named() {
        let low = RenderSettings { quality: BuildQuality::Low, ..RenderSettings::default() };
        assert_eq!(
            of_build(&low, Backend::Bvh),
            ["quality low: the BVH has no faster build, so it is built as at medium"]
        );
        assert_eq!(of_build(&low, Backend::Embree), Vec::<String>::new());
        let threads = RenderSettings { threads: 2, ..RenderSettings::default() };
        let w = of_build(&threads, Backend::Embree);
        if embree_threads_set() {
            assert_eq!(w, Vec::<String>::new());
        } else {
            assert_eq!(
                w,
                [
                    "threads 2: Embree builds on its own thread pool with every core (SNELL_EMBREE_CONFIG=threads=N sets \
                  its threads); the render runs on 2"
                ]
            );
        }
    }
}
