//! Dispersive refraction, hero against split (issue #16): the split changes nothing
//! where nothing disperses, both are unbiased, the split removes the colour noise of
//! the hero, `auto` chooses by the scene, and out-of-gamut colours reach the film.

use std::path::Path;

use snell::color::Rgb;
use snell::film::metrics;
use snell::integrator::{self, Render, RenderOptions};
use snell::scene::Scene;
use snell::scene::settings::{DispersionMode, SpectralMode};
use snell::shading::cie::{WHITE_BALANCE, XYZ_TO_SRGB};

fn scene(name: &str, (width, height, spp): (u32, u32, u32)) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
    let mut s = crate::util::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (width, height, spp, 2);
    s
}

fn render(scene: &Scene, dispersion: DispersionMode, n: u32) -> Render {
    let mut s = scene.clone();
    (s.settings.dispersion, s.settings.spectral) = (dispersion, SpectralMode::Wavelengths(n));
    let r = integrator::render(&s, &RenderOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.film.pixels().iter().all(|p| p.is_finite()), "a pixel is not finite");
    r
}

fn mean(r: &Render) -> Rgb {
    r.film.pixels().iter().copied().sum::<Rgb>() / r.film.pixels().len() as f32
}

#[test]
fn splitting_changes_nothing_where_nothing_disperses() {
    // Constant-IOR glass: no refraction parts the wavelengths, so split and hero trace
    // the same tree and give the same image, bit for bit.
    let s = scene("glass-sphere.toml", (40, 30, 4));
    let (hero, split) = (render(&s, DispersionMode::Hero, 8), render(&s, DispersionMode::Split, 8));
    assert_eq!((hero.stats.hero_splits, split.stats.hero_splits), (0, 0));
    assert_eq!(hero.stats.total_rays(), split.stats.total_rays());
    assert_eq!(hero.film, split.film);
    assert!(split.stats.dispersion.contains("split"), "{}", split.stats.dispersion);
}

#[test]
fn split_and_hero_agree_on_average_and_the_split_has_no_colour_noise() {
    let s = scene("dispersive-sphere.toml", (64, 64, 4));
    let hero = render(&s, DispersionMode::Hero, 16);
    let split = render(&s, DispersionMode::Split, 16);
    let mut converged = s.clone();
    converged.settings.spp = 64;
    let reference = render(&converged, DispersionMode::Split, 64);
    // Both estimate the same image: means within 1% per channel (they share the pixel
    // positions, so what differs is the wavelength noise, which averages out).
    for r in [&hero, &split] {
        let (a, b) = (mean(r), mean(&reference));
        assert!(((a - b).abs() / b).max_element() < 0.01, "{}: mean {a} against {b}", r.stats.dispersion);
    }
    // The split traces every wavelength of every sample past the sphere: N rays where
    // the hero traces one.
    assert!(split.stats.hero_splits > 0 && split.stats.hero_splits == hero.stats.hero_splits);
    assert!(split.stats.total_rays() > 3 * hero.stats.total_rays());
    // And is closer to the converged image, where what is left is the spatial noise of
    // 4 spp: the hero's relative MSE is 4.0 times the split's here (RMSE 1.95 times),
    // asserted at 2.5 (1.5).
    let e_hero = metrics::compare(&hero.film, &reference.film).unwrap();
    let e_split = metrics::compare(&split.film, &reference.film).unwrap();
    assert!(e_hero.rel_mse > 2.5 * e_split.rel_mse, "hero {e_hero:?}, split {e_split:?}");
    assert!(e_hero.rmse > 1.5 * e_split.rmse, "hero {e_hero:?}, split {e_split:?}");
    assert!(e_hero.flip_mean > e_split.flip_mean, "hero {e_hero:?}, split {e_split:?}");
}

#[test]
fn auto_splits_where_dispersion_is_the_picture() {
    let prism = render(&scene("prism.toml", (96, 72, 1)), DispersionMode::Auto, 16);
    let why = &prism.stats.dispersion;
    assert!(why.starts_with("split into 16 rays (auto: "), "{why}");
    // A small dispersive sphere far off in a wide view of a diffuse floor.
    let mut far = scene("dispersive-sphere.toml", (96, 96, 1));
    for shape in &mut far.shapes {
        if let snell::geom::Shape::Spheres(s) = shape {
            let mut spheres = (**s).clone();
            spheres[0].radius = 0.05;
            *s = std::sync::Arc::new(spheres);
        }
    }
    let r = render(&far, DispersionMode::Auto, 16);
    assert!(r.stats.dispersion.starts_with("hero (auto: only "), "{}", r.stats.dispersion);
    // RGB scenes have no dispersion to choose, and run no pre-pass.
    let mut plain = scene("glass-sphere.toml", (40, 30, 4));
    plain.settings.spectral = SpectralMode::Auto;
    let r = integrator::render(&plain, &RenderOptions::default()).unwrap();
    assert_eq!((r.stats.wavelengths, r.stats.dispersion.as_str()), (0, ""));
    assert_eq!(r.stats.camera_rays, 40 * 30 * 4, "no pre-pass rays");
}

#[test]
fn out_of_gamut_colours_stay_in_the_film() {
    // The prism's spectrum is more saturated than sRGB's primaries: its pixels have
    // negative components, which the film (and the EXR output) keep. Each is still a
    // real colour: its XYZ (the film's value undone through the white balance and the
    // sRGB matrix) is non-negative.
    let r = render(&scene("prism.toml", (96, 72, 4)), DispersionMode::Split, 16);
    let negative = r.film.pixels().iter().filter(|p| p.min_element() < -1e-3).count();
    assert!(negative > 10, "{negative} out-of-gamut pixels");
    let to_xyz = XYZ_TO_SRGB.inverse();
    for p in r.film.pixels() {
        let xyz = to_xyz * (*p / *WHITE_BALANCE);
        assert!(xyz.min_element() >= -1e-4 * xyz.max_element().max(1e-3), "{p} is XYZ {xyz}");
    }
    // The PNG clamps them to 0.
    let bytes = r.film.to_srgb8();
    let i = r.film.pixels().iter().position(|p| p.min_element() < -1e-3).unwrap();
    let channel = (0..3).find(|&c| r.film.pixels()[i][c] < -1e-3).unwrap();
    assert_eq!(bytes[3 * i + channel], 0);
}

#[test]
fn split_renders_are_the_same_on_any_thread_count_and_tile_size() {
    // Per-pixel seeds and the split's fixed order of wavelengths: the image does not
    // depend on how the work is spread (and `auto`'s pre-pass, a sum over pixels, not
    // on it either).
    let mut s = scene("dispersive-sphere.toml", (48, 40, 4));
    let one = {
        s.settings.threads = 1;
        render(&s, DispersionMode::Auto, 8)
    };
    s.settings.threads = 2;
    let mut s2 = s.clone();
    (s2.settings.dispersion, s2.settings.spectral) = (DispersionMode::Auto, SpectralMode::Wavelengths(8));
    let options = RenderOptions { tile_size: 7, ..RenderOptions::default() };
    let two = integrator::render(&s2, &options).unwrap();
    assert!(one.stats.dispersion.starts_with("split"), "{}", one.stats.dispersion);
    assert_eq!(
        (one.stats.dispersion.as_str(), one.stats.total_rays()),
        (two.stats.dispersion.as_str(), two.stats.total_rays())
    );
    let differ = one.film.pixels().iter().zip(two.film.pixels()).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "pixels differ between 1 thread (16-pixel tiles) and 2 (7-pixel tiles)");
}
