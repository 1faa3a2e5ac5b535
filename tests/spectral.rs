//! Spectral transport (issue #7): prism deviation against Snell's law through a real
//! prism mesh, spectral against RGB on a non-dispersive scene, neutrality of white
//! light on a white surface, R + T = 1 per wavelength, only real colours (no NaN, XYZ
//! non-negative), the Smits/CIE round trip, and the choice of transport.

use std::sync::Arc;

use glam::{Mat3, Vec3};
use snell::accel::{self, AccelOptions};
use snell::color::Rgb;
use snell::geom::spawn_ray;
use snell::geom::{Shape, Sphere, TriangleMesh};

use snell::integrator::{self, Render, RenderOptions};
use snell::scene::settings::{AcneMethod, FresnelModel, SpectralMode};
use snell::scene::{Camera, Scene, Surface};
use snell::shading::cie::{WHITE_BALANCE, XYZ_TO_SRGB};
use snell::shading::fresnel::fresnel_transmittance;
use snell::shading::ior::Ior;
use snell::shading::light::{Illuminant, Light};
use snell::shading::material::{Dielectric, Incident, Phong};
use snell::shading::material::{Material, Model};
use snell::shading::spectrum::Wavelengths;
use snell::shading::{IorStack, Normals};

fn add(scene: &mut Scene, shape: Shape, material: Material) {
    scene.surfaces.push(Surface { material: scene.materials.len() as u32, ..Surface::default() });
    scene.materials.push(material);
    scene.shapes.push(shape);
}

fn quad(p: [Vec3; 4]) -> Shape {
    Shape::Triangles(Arc::new(TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]])))
}

fn lambert(rho: Rgb) -> Material {
    Material { model: Model::Phong(Phong { diffuse: rho, ..Phong::default() }), ..Material::default() }
}

fn dielectric(ior: Ior) -> Material {
    Material { model: Model::Dielectric(Dielectric { ior, ..Dielectric::default() }), ..Material::default() }
}

/// A dense flint: glTF Abbe form, n_d = 1.75, V_d = 20.
const FLINT: Ior = Ior::Abbe { n_d: 1.75, v_d: 20.0 };

/// The equilateral prism of `scenes/prism.obj`: apex angle 60°, side 1.2, axis along y,
/// apex toward +x, outward winding.
fn prism() -> TriangleMesh {
    let r = 1.2 / 3f32.sqrt();
    let pts: Vec<(f32, f32)> = (0..3)
        .map(|k| {
            let a = (120.0 * k as f32).to_radians();
            (r * a.cos(), r * a.sin())
        })
        .collect();
    let mut v = Vec::new();
    for y in [-1.0, 1.0] {
        v.extend(pts.iter().map(|&(x, z)| Vec3::new(x, y, z)));
    }
    let mut idx = vec![[0, 1, 2], [3, 5, 4]];
    for k in 0..3u32 {
        let k2 = (k + 1) % 3;
        idx.extend([[k, 3 + k2, k2], [k, 3 + k, 3 + k2]]);
    }
    // Orient outward (the prism is convex around the origin).
    for t in &mut idx {
        let [a, b, c] = t.map(|i| v[i as usize]);
        if (b - a).cross(c - a).dot(a + b + c) < 0.0 {
            t.swap(1, 2);
        }
    }
    TriangleMesh::new(v, idx)
}

#[test]
fn prism_deviation_matches_snells_law_per_wavelength() {
    let mesh = prism();
    let scene = Scene {
        shapes: vec![Shape::Triangles(Arc::new(mesh))],
        surfaces: vec![Surface::default()],
        ..Scene::default()
    };
    let accel = accel::build(&scene.shapes, &AccelOptions::default()).unwrap();
    let glass = Dielectric { ior: FLINT, ..Dielectric::default() };
    // Incidence θ₁ = 55° on the +z face (outward normal at 60° in the xz plane).
    let normal = Vec3::new(60f32.to_radians().cos(), 0.0, 60f32.to_radians().sin());
    let theta_1 = 55f32.to_radians();
    // Rotate −n by θ₁ about y, toward the apex side.
    let d_in = (Mat3::from_rotation_y(theta_1) * -normal).normalize();
    let face_center = Vec3::new(0.5 * 1.2 / 3f32.sqrt() * 0.5, 0.0, 0.3);
    let mut deviations = Vec::new();
    for lambda in [450.0f32, 650.0] {
        let n = FLINT.at(lambda);
        let mut ray = snell::geom::Ray::new(face_center - 3.0 * d_in, d_in);
        let mut stack = IorStack::VACUUM;
        let mut d = d_in;
        let mut exit_normal = Vec3::ZERO;
        for crossing in 0..2 {
            let hit = accel.intersect(&ray).unwrap_or_else(|| panic!("λ {lambda}: crossing {crossing} missed"));
            let sp = scene.surface_point(&ray, &hit);
            exit_normal = sp.ng.normalize();
            let normals = Normals::new(sp.ng, sp.ns, d);
            assert_eq!(normals.entering, crossing == 0);
            let at = Incident {
                d,
                normals: &normals,
                media: &stack,
                material: 0,
                fresnel: FresnelModel::Exact,
                hero: false,
            };
            let s = glass.split(&at, n);
            let (t, media) = s.transmitted.unwrap_or_else(|| panic!("λ {lambda}: TIR at crossing {crossing}"));
            (d, stack) = (t, media);
            ray = spawn_ray(sp.p, sp.p_error, sp.ng, d, AcneMethod::Robust);
        }
        assert_eq!(stack, IorStack::VACUUM);
        let traced = d_in.dot(d).clamp(-1.0, 1.0).acos();
        // Analytic: θ₂ = asin(sinθ₁/n), θ₃ = A − θ₂, θ₄ = asin(n·sinθ₃), δ = θ₁ + θ₄ − A.
        let a = 60f64.to_radians();
        let (t1, nn) = (f64::from(theta_1), f64::from(n));
        let t2 = (t1.sin() / nn).asin();
        let t4 = (nn * (a - t2).sin()).asin();
        let delta = t1 + t4 - a;
        assert!(
            (f64::from(traced) - delta).abs() < 2e-4,
            "λ {lambda} nm, n {n}: traced δ {traced} rad, Snell {delta} rad"
        );
        // The exit direction stays in the xz plane and bends toward the base, the face
        // not crossed, whose outward normal is −(n_entry + n_exit) in an equilateral prism.
        let base = -(normal + exit_normal);
        assert!((exit_normal.dot(normal) + 0.5).abs() < 1e-4, "the exit face is the other side of the apex");
        assert!(d.y.abs() < 1e-5 && (d - d_in).dot(base) > 0.0, "λ {lambda}: {d} from {d_in}");
        deviations.push(traced);
    }
    // Blue is deviated more than red: here by ~4°.
    assert!(deviations[0] - deviations[1] > 3f32.to_radians(), "{deviations:?}");
}

/// A glass sphere over a coloured floor and a white back wall, one white light.
fn glass_scene(ior: Ior, size: u32) -> Scene {
    let mut s = Scene {
        camera: Some(Camera::look_at(Vec3::new(0.0, 1.2, 4.0), Vec3::new(0.0, 0.6, 0.0), Vec3::Y, 45.0)),
        ..Scene::default()
    };
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (size, size * 3 / 4, 4, 2);
    add(
        &mut s,
        Shape::Spheres(Arc::new(vec![Sphere { center: Vec3::new(0.0, 0.7, 0.0), radius: 0.7 }])),
        dielectric(ior),
    );
    let floor =
        [Vec3::new(-4.0, 0.0, 4.0), Vec3::new(4.0, 0.0, 4.0), Vec3::new(4.0, 0.0, -4.0), Vec3::new(-4.0, 0.0, -4.0)];
    add(&mut s, quad(floor), lambert(Rgb::new(0.6, 0.45, 0.3)));
    let wall =
        [Vec3::new(-4.0, 0.0, -2.0), Vec3::new(4.0, 0.0, -2.0), Vec3::new(4.0, 4.0, -2.0), Vec3::new(-4.0, 4.0, -2.0)];
    add(&mut s, quad(wall), lambert(Rgb::new(0.3, 0.5, 0.7)));
    s.lights.push(Light::Point {
        position: Vec3::new(2.0, 4.0, 3.0),
        intensity: Rgb::splat(25.0),
        range: None,
        illuminant: Illuminant::D65,
    });
    s
}

/// Renders `scene`, checking that every pixel is a real colour: finite, and with a
/// non-negative XYZ (linear sRGB may be negative outside its gamut, which the film
/// keeps).
fn render(scene: &Scene) -> Render {
    let r = integrator::render(scene, &RenderOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let to_xyz = XYZ_TO_SRGB.inverse();
    for (i, p) in r.film.pixels().iter().enumerate() {
        let xyz = to_xyz * (*p / *WHITE_BALANCE);
        assert!(p.is_finite() && xyz.min_element() >= -1e-4 * xyz.max_element().max(1e-3), "pixel {i} is {p:?}");
    }
    r
}

fn mean(r: &Render) -> Rgb {
    r.film.pixels().iter().copied().sum::<Rgb>() / r.film.pixels().len() as f32
}

#[test]
fn non_dispersive_glass_renders_the_same_in_spectral_and_rgb() {
    let mut scene = glass_scene(Ior::Constant(1.5), 64);
    scene.settings.spectral = SpectralMode::Rgb;
    let rgb = render(&scene);
    scene.settings.spectral = SpectralMode::Wavelengths(16);
    let spectral = render(&scene);
    assert_eq!((rgb.stats.wavelengths, spectral.stats.wavelengths), (0, 16));
    assert_eq!(spectral.stats.hero_splits, 0, "nothing dispersive: one ray for all wavelengths");
    assert_eq!(rgb.stats.total_rays(), spectral.stats.total_rays(), "the same ray tree");
    // Tolerance: RGB albedos and light colours go through Smits → spectrum → CIE XYZ →
    // sRGB. Products of upsampled spectra differ from products of RGB values, and the
    // round trip of these moderately saturated colours is off by up to ~5%
    // (`rgb_to_spectrum` unit tests); wavelength sampling noise at 16 × 4 stratified
    // wavelengths per pixel adds ~1%. So: image means within 4%, and 95% of the pixels
    // within 8% + 0.005 absolute of the RGB render.
    let (a, b) = (mean(&rgb), mean(&spectral));
    assert!(((a - b).abs() / a).max_element() < 0.04, "means: RGB {a}, spectral {b}");
    let close = rgb
        .film
        .pixels()
        .iter()
        .zip(spectral.film.pixels())
        .filter(|(p, q)| ((**p - **q).abs() - (0.08 * **p + Rgb::splat(0.005))).max_element() <= 0.0)
        .count();
    let n = rgb.film.pixels().len();
    assert!(close * 100 >= 95 * n, "only {close} of {n} pixels agree");
}

/// A white Lambertian plane seen from 2 units above (8×8 pixels, 4 spp), lit by a point
/// light of intensity π with spectral shape `illuminant`, 1 unit above the point under
/// the camera.
fn white_plane(illuminant: Illuminant) -> Scene {
    let mut s = Scene {
        camera: Some(Camera::look_at(Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO, Vec3::Z, 40.0)),
        ..Scene::default()
    };
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (8, 8, 4, 2);
    let floor =
        [Vec3::new(-5.0, 0.0, 5.0), Vec3::new(5.0, 0.0, 5.0), Vec3::new(5.0, 0.0, -5.0), Vec3::new(-5.0, 0.0, -5.0)];
    add(&mut s, quad(floor), lambert(Rgb::ONE));
    s.lights.push(overhead_light(illuminant));
    s
}

/// The light of [`white_plane`].
fn overhead_light(illuminant: Illuminant) -> Light {
    Light::Point {
        position: Vec3::new(0.0, 1.0, 0.0),
        intensity: Rgb::splat(std::f32::consts::PI),
        range: None,
        illuminant,
    }
}

/// Linear sRGB → chromaticity (x, y) (IEC 61966-2-1 matrix).
fn srgb_chromaticity(p: Rgb) -> (f32, f32) {
    let to_xyz = Mat3::from_cols(
        Vec3::new(0.4124, 0.2126, 0.0193),
        Vec3::new(0.3576, 0.7152, 0.1192),
        Vec3::new(0.1805, 0.0722, 0.9505),
    );
    let xyz = to_xyz * p;
    let sum = xyz.x + xyz.y + xyz.z;
    (xyz.x / sum, xyz.y / sum)
}

#[test]
fn white_light_on_a_white_lambertian_plane_stays_neutral() {
    let mut s = white_plane(Illuminant::D65);
    s.settings.spectral = SpectralMode::Wavelengths(8);
    let r = render(&s);
    // Chromaticity against D65 (0.3127, 0.3290).
    for p in r.film.pixels() {
        let (x, y) = srgb_chromaticity(*p);
        assert!((x - 0.3127).abs() < 2e-3 && (y - 0.3290).abs() < 2e-3, "pixel {p}: ({x}, {y})");
    }
    // L = ρ/π·I·cosθ/d² = (1 + r²)^(−3/2) at distance r from the point under the light
    // (the plane is parallel to the film, 2 units away). Pixel (4, 4) has a corner there
    // and sides w = 2·2·tan 20°/8: its box-filtered value is the mean of L over that square.
    let w = 4.0 * 20f64.to_radians().tan() / 8.0;
    let m = 200;
    let mut expected = 0.0;
    for i in 0..m {
        for j in 0..m {
            let (x, z) = ((i as f64 + 0.5) / m as f64 * w, (j as f64 + 0.5) / m as f64 * w);
            expected += (1.0 + x * x + z * z).powf(-1.5);
        }
    }
    let expected = (expected / (m * m) as f64) as f32;
    let c = r.film.pixel(4, 4);
    assert!((c - Rgb::splat(expected)).abs().max_element() < 0.01, "pixel (4, 4) {c}, analytic {expected}");
}

#[test]
fn a_blackbody_light_has_the_planckian_colour_in_both_transports() {
    // A white Lambertian plane under a 3200 K point light, seen from above. Spectral
    // transport uses Planck's spectrum, RGB transport its linear sRGB: both must give
    // the Planckian chromaticity at 3200 K, (0.4234, 0.3990) (CIE 1931, c₂ = 1.4388·10⁻²
    // m·K), and the luminance of the same light in D65 white.
    let mut s = white_plane(Illuminant::D65);
    s.settings.spectral = SpectralMode::Rgb;
    let white = render(&s);
    s.lights[0] = overhead_light(Illuminant::Blackbody(3200.0));
    let rgb = render(&s);
    s.settings.spectral = SpectralMode::Wavelengths(16);
    let spectral = render(&s);
    let luminance = |p: Rgb| p.dot(Vec3::new(0.2126, 0.7152, 0.0722));
    for (i, ((w, a), b)) in white.film.pixels().iter().zip(rgb.film.pixels()).zip(spectral.film.pixels()).enumerate() {
        for (what, p) in [("RGB", a), ("spectral", b)] {
            let (x, y) = srgb_chromaticity(*p);
            assert!((x - 0.4234).abs() < 3e-3 && (y - 0.3990).abs() < 3e-3, "{what} pixel {i} {p}: ({x}, {y})");
            let (lw, l) = (luminance(*w), luminance(*p));
            assert!((l - lw).abs() < 0.01 * lw, "{what} pixel {i}: luminance {l}, white light {lw}");
        }
    }
    // Out of range temperatures are refused by the scene file (see bad_input); the
    // extremes that are allowed stay finite.
    for kelvin in [500.0, 100_000.0] {
        s.lights[0] = overhead_light(Illuminant::Blackbody(kelvin));
        for mode in [SpectralMode::Rgb, SpectralMode::Wavelengths(8)] {
            s.settings.spectral = mode;
            assert!(mean(&render(&s)).max_element() > 0.0, "{kelvin} K is black");
        }
    }
}

#[test]
fn reflectance_plus_transmittance_is_one_per_wavelength() {
    let glass = Dielectric {
        ior: Ior::Sellmeier { b: [0.3306, 4.3356, 0.0], c: [0.030_625, 0.011_236, 0.0] },
        ..Dielectric::default()
    };
    for k in 0..=20 {
        let lambda = 360.0 + 470.0 * k as f32 / 20.0;
        let n = glass.ior.at(lambda);
        for i in 0..=50 {
            let cos = i as f32 / 50.0;
            let d = Vec3::new((1.0 - cos * cos).max(0.0).sqrt(), -cos, 0.0);
            let normals = Normals::new(Vec3::Y, Vec3::Y, d);
            let at = Incident {
                d,
                normals: &normals,
                media: &IorStack::VACUUM,
                material: 0,
                fresnel: FresnelModel::Exact,
                hero: false,
            };
            let s = glass.split(&at, n);
            // R from the split, T from the transmission amplitudes, independently.
            let t = fresnel_transmittance(cos, n);
            assert!((s.f + t - 1.0).abs() < 2e-5, "λ {lambda}, cosθ {cos}: R {} + T {t}", s.f);
            if cos > 0.0 {
                assert!(s.transmitted.is_some());
            }
        }
    }
}

#[test]
fn dispersive_scenes_have_only_real_colours() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for name in ["prism.toml", "dispersive-gem.toml"] {
        let mut scene = crate::util::load(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        (scene.settings.width, scene.settings.height, scene.settings.spp, scene.settings.threads) = (48, 36, 4, 2);
        let r = render(&scene);
        assert_eq!(r.stats.wavelengths, 16, "{name}: {}", r.stats.transport);
        assert!(r.stats.transport.contains("auto") && r.stats.transport.contains("dispersive"));
        assert!(r.stats.hero_splits > 0, "{name}");
        assert!(mean(&r).max_element() > 0.0, "{name} is black");
    }
}

#[test]
fn smits_and_cie_round_trip_white() {
    // RGB white → spectrum (Smits) → ×D65 → XYZ (CIE 1931 fit) → sRGB, averaged over
    // stratified hero wavelengths, is white.
    let m = 256;
    for n in [4, 16, 64] {
        let mut sum = Rgb::ZERO;
        for k in 0..m {
            let wl = Wavelengths::<64>::sample(n, (k as f32 + 0.5) / m as f32);
            let l = wl.illuminant(Rgb::ONE) * wl.reflectance(Rgb::ONE);
            sum += wl.to_rgb(&l);
        }
        let mean = sum / m as f32;
        assert!((mean - Rgb::ONE).abs().max_element() < 2e-3, "N {n}: white → {mean}");
    }
}

#[test]
fn the_transport_is_only_as_spectral_as_the_scene_needs() {
    let mut scene = glass_scene(Ior::Constant(1.5), 16);
    let auto = render(&scene);
    assert_eq!(auto.stats.wavelengths, 0);
    assert!(auto.stats.transport.starts_with("RGB (auto"), "{}", auto.stats.transport);
    scene.settings.spectral = SpectralMode::Rgb;
    assert_eq!(render(&scene).film, auto.film, "auto without dispersion is plain RGB");
    let mut dispersive = glass_scene(FLINT, 16);
    let r = render(&dispersive);
    assert_eq!(r.stats.wavelengths, integrator::AUTO_WAVELENGTHS);
    dispersive.settings.spectral = SpectralMode::Rgb;
    let forced = render(&dispersive);
    assert_eq!(forced.stats.wavelengths, 0);
    assert!(forced.stats.transport.contains("589.3"), "{}", forced.stats.transport);
    dispersive.settings.spectral = SpectralMode::Wavelengths(65);
    assert!(integrator::render(&dispersive, &RenderOptions::default()).is_err());
}
