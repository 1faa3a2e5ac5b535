//! Thin-film interference end to end: the film's reflectance on dielectrics and
//! conductors against the two-interface Airy formula and the characteristic matrix,
//! both evaluated here in f64; its limits (no thickness, a quarter-wave coating,
//! R + T = 1); the colour of a thickness sweep in spectral and RGB renders; glTF's
//! `KHR_materials_iridescence` and the scene-file syntax.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use num_complex::Complex64;
use snell::accel;
use snell::color::Rgb;
use snell::geom::{Shape, TriangleMesh};
use snell::integrator::{self, RenderOptions};
use snell::scene::settings::SpectralMode;
use snell::scene::{Camera, Projection, Scene, Surface};
use snell::shading::cie::{D65_SCALE, cmf, d65, integrate, xyz_to_linear_srgb};
use snell::shading::fresnel::FresnelModel;
use snell::shading::ior::Ior;
use snell::shading::material::conductor::nk_at;
use snell::shading::material::{Conductor, Dielectric, Incident, Material, Model, Phong};
use snell::shading::spectrum::{Spectrum, Wavelengths};
use snell::shading::thin_film::ThinFilm;
use snell::shading::{IorStack, Normals};

use crate::util::{load, load_warned, toml_error};

/// The two-interface Airy formula for a film of index `n2` and thickness `d` nm between
/// dielectrics `n1` (incident, at cosine `cos1`) and `n3`, at `lambda` nm, written
/// directly with the real amplitude coefficients of each polarisation:
/// R = (r₁₂² + r₂₃² + 2r₁₂r₂₃cosδ)/(1 + r₁₂²r₂₃² + 2r₁₂r₂₃cosδ) and
/// T = (n₃cosθ₃/n₁cosθ₁)·t₁₂²t₂₃²/(1 + r₁₂²r₂₃² + 2r₁₂r₂₃cosδ), averaged over s and
/// p. For angles where every medium carries a propagating wave.
fn airy(cos1: f64, n1: f64, n2: f64, n3: f64, d: f64, lambda: f64) -> (f64, f64) {
    let s = n1 * (1.0 - cos1 * cos1).sqrt();
    let cos = |n: f64| (1.0 - (s / n).powi(2)).sqrt();
    let (c1, c2, c3) = (cos1, cos(n2), cos(n3));
    assert!(c2.is_finite() && c3.is_finite(), "no propagating wave");
    let delta = 4.0 * PI * n2 * d * c2 / lambda;
    let pol = |r: &dyn Fn(f64, f64, f64, f64) -> f64, t: &dyn Fn(f64, f64, f64, f64) -> f64| {
        let (r12, r23) = (r(n1, c1, n2, c2), r(n2, c2, n3, c3));
        let (t12, t23) = (t(n1, c1, n2, c2), t(n2, c2, n3, c3));
        let den = 1.0 + r12 * r12 * r23 * r23 + 2.0 * r12 * r23 * delta.cos();
        let big_r = (r12 * r12 + r23 * r23 + 2.0 * r12 * r23 * delta.cos()) / den;
        let big_t = (n3 * c3) / (n1 * c1) * (t12 * t12 * t23 * t23) / den;
        (big_r, big_t)
    };
    let rs = |ni: f64, ci: f64, nj: f64, cj: f64| (ni * ci - nj * cj) / (ni * ci + nj * cj);
    let ts = |ni: f64, ci: f64, nj: f64, cj: f64| 2.0 * ni * ci / (ni * ci + nj * cj);
    let rp = |ni: f64, ci: f64, nj: f64, cj: f64| (nj * ci - ni * cj) / (nj * ci + ni * cj);
    let tp = |ni: f64, ci: f64, nj: f64, cj: f64| 2.0 * ni * ci / (nj * ci + ni * cj);
    let ((r_s, t_s), (r_p, t_p)) = (pol(&rs, &ts), pol(&rp, &tp));
    (0.5 * (r_s + r_p), 0.5 * (t_s + t_p))
}

/// The same stack's reflectance by the characteristic matrix of the film (H. A. Macleod,
/// "Thin-Film Optical Filters", §2.2), for a base of complex index `n3` = η + ik (a
/// conductor), taken as Macleod's η − ik (his waves are e^{i(ωt − κz)}):
/// [B, C] = [[cos φ, i·sin φ/y₂], [i·y₂·sin φ, cos φ]]·[1, y₃], r = (y₁B − C)/(y₁B + C),
/// φ = 2π·n₂·d·cosθ₂/λ, with the tilted admittances y = n·cosθ (s) and n/cosθ (p).
fn matrix(cos1: f64, n1: f64, n2: f64, n3: Complex64, d: f64, lambda: f64) -> f64 {
    let n3 = n3.conj();
    let beta = Complex64::from(n1 * n1 * (1.0 - cos1 * cos1));
    let cos = |n: Complex64| {
        let c = (1.0 - beta / (n * n)).sqrt();
        // The wave that decays into the medium: Im(n·cosθ) ≤ 0 in this convention.
        if (n * c).im > 0.0 { -c } else { c }
    };
    let (m1, m2) = (Complex64::from(n1), Complex64::from(n2));
    let (c1, c2, c3) = (Complex64::from(cos1), cos(m2), cos(n3));
    let phi = 2.0 * PI * d / lambda * m2 * c2;
    let i = Complex64::i();
    let r = |y1: Complex64, y2: Complex64, y3: Complex64| {
        let b = phi.cos() + i * phi.sin() / y2 * y3;
        let c = i * y2 * phi.sin() + phi.cos() * y3;
        ((y1 * b - c) / (y1 * b + c)).norm_sqr()
    };
    0.5 * (r(m1 * c1, m2 * c2, n3 * c3) + r(m1 / c1, m2 / c2, n3 / c3))
}

/// A ray in vacuum (or inside glass of index `inside`, leaving) meeting a surface of
/// normal +Y at incidence cosine `cos`.
fn geometry(cos: f32, inside: Option<f32>) -> (Vec3, Normals) {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let d = if inside.is_some() { Vec3::new(sin, cos, 0.0) } else { Vec3::new(sin, -cos, 0.0) };
    (d, Normals::new(Vec3::Y, Vec3::Y, d))
}

/// The ray of [`geometry`] as a material meets it, in `media`.
fn incident<'a>((d, normals): &'a (Vec3, Normals), media: &'a IorStack) -> Incident<'a> {
    Incident { d: *d, normals, media, material: 1, fresnel: FresnelModel::Exact, hero: false }
}

fn coated(n: f32, film: ThinFilm) -> Dielectric {
    Dielectric { ior: Ior::Constant(n), film: Some(film), ..Dielectric::default() }
}

#[test]
fn iridescence_film_on_glass_is_the_airy_formula_entering_and_leaving() {
    let mut worst = 0.0f64;
    for &n2 in &[1.2f32, 1.33, 1.8, 2.4] {
        for &d in &[25.0f32, 120.0, 300.0, 550.0, 1000.0] {
            let glass = coated(1.5, ThinFilm::new(d, n2));
            let film = glass.film.clone().unwrap();
            for &cos in &[1.0f32, 0.8, 0.5, 0.2] {
                for leaving in [false, true] {
                    let stack = if leaving { IorStack::VACUUM.entered(1, 1.5) } else { IorStack::VACUUM };
                    let ray = geometry(cos, leaving.then_some(1.5));
                    let at = incident(&ray, &stack);
                    let c = f64::from(at.normals.cos_theta(at.d));
                    let (n1, n3) = if leaving { (1.5, 1.0) } else { (1.0, 1.5) };
                    // Leaving past the critical angle (cos < 0.745): everything reflects.
                    let tir = leaving && 1.5 * (1.0 - c * c).sqrt() > 1.0;
                    for l in (360..=830).step_by(10) {
                        let got = f64::from(glass.film_reflectance(&film, &at, 1.5, l as f32));
                        let (want, t) =
                            if tir { (1.0, 0.0) } else { airy(c, n1, f64::from(n2), n3, f64::from(d), f64::from(l)) };
                        let what = format!("n₂ {n2}, d {d}, cos {cos}, leaving {leaving}, λ {l}");
                        assert!((got - want).abs() <= 1e-6, "{what}: R = {got}, Airy {want}");
                        // The transmission amplitudes give 1 − R independently.
                        assert!((got + t - 1.0).abs() <= 1e-6, "{what}: R + T = {}", got + t);
                        worst = worst.max((got - want).abs());
                    }
                }
            }
        }
    }
    println!("largest |R − R_Airy| over the sweep: {worst:e}");
}

#[test]
fn iridescence_film_on_gold_is_the_characteristic_matrix() {
    let gold = Conductor { film: Some(ThinFilm::new(280.0, 1.5)), ..Conductor::preset("gold").unwrap() };
    let (film, table) = (gold.film.clone().unwrap(), gold.spectrum.unwrap());
    for &cos in &[1.0f32, 0.7, 0.3] {
        for l in (360..=830).step_by(5) {
            let (eta, k) = nk_at(table, l as f32);
            let want =
                matrix(f64::from(cos), 1.0, 1.5, Complex64::new(f64::from(eta), f64::from(k)), 280.0, f64::from(l));
            let got = f64::from(gold.film_reflectance(&film, cos, 1.0, l as f32));
            assert!((got - want).abs() <= 1e-6, "cos {cos}, λ {l}: R = {got}, matrix {want}");
        }
    }
    // The test's two references agree with each other on a dielectric base.
    let (airy_r, _) = airy(0.6, 1.0, 1.8, 1.5, 333.0, 480.0);
    assert!((airy_r - matrix(0.6, 1.0, 1.8, Complex64::from(1.5), 333.0, 480.0)).abs() < 1e-12);
}

#[test]
fn iridescence_quarter_wave_coating_cancels_reflection_at_its_design_wavelength() {
    // n_film = √n_glass, d = λ₀/(4·n_film): the two reflections are equal and opposite.
    let n = 1.52f32;
    let lambda = 550.0f32;
    let film = ThinFilm::new(lambda / (4.0 * n.sqrt()), n.sqrt());
    let lens = coated(n, film.clone());
    let ray = geometry(1.0, None);
    let at = incident(&ray, &IorStack::VACUUM);
    let r = lens.film_reflectance(&film, &at, n, lambda);
    assert!(r < 1e-4, "R(λ₀) = {r}");
    // The bare glass reflects 4.3% there; the coating keeps under 1.6% across the
    // visible range and reflects most at its ends (its purple tint).
    let bare = ((n - 1.0) / (n + 1.0)).powi(2);
    let (r400, r700) = (lens.film_reflectance(&film, &at, n, 400.0), lens.film_reflectance(&film, &at, n, 700.0));
    assert!(r400 < bare && r700 < bare && r400 > 1e-3 && r700 > 1e-3, "R(400) {r400}, R(700) {r700}, bare {bare}");
}

#[test]
fn iridescence_lobes_conserve_energy_and_a_film_of_no_thickness_changes_no_bit() {
    let film = ThinFilm::new(420.0, 1.33);
    let glass = coated(1.5, film.clone());
    let bare = Dielectric { film: None, ..glass.clone() };
    let none = coated(1.5, ThinFilm::new(0.0, 1.8));
    let wl = Wavelengths::<16>::sample(16, 0.37);
    for &cos in &[1.0f32, 0.6, 0.1] {
        let ray = geometry(cos, None);
        let at = incident(&ray, &IorStack::VACUUM);
        // Spectral: R + T = 1 at each wavelength, R the film's at that wavelength.
        let s = glass.scatter(&at, Spectrum::splat(16, 1.0), &wl);
        let (r, t) = (s.lobes[0].unwrap().throughput, s.lobes[1].unwrap().throughput);
        for (i, &l) in wl.lambdas().iter().enumerate() {
            let (r, t) = (r.values()[i], t.values()[i]);
            assert_eq!(r, glass.film_reflectance(&film, &at, 1.5, l), "cos {cos}, λ {l}");
            assert!((r + t - 1.0).abs() <= 1e-7, "cos {cos}, λ {l}: R + T = {}", r + t);
        }
        // RGB: the same per channel.
        let s = glass.scatter(&at, Rgb::ONE, &());
        let (r, t) = (s.lobes[0].unwrap().throughput, s.lobes[1].unwrap().throughput);
        assert!(((r + t) - Rgb::ONE).abs().max_element() <= 1e-7, "cos {cos}: RGB R + T = {}", r + t);
        assert_eq!(r, glass.film_reflectance_rgb(&film, &at, 1.5));
        // Zero thickness: the bare interface's lobes, bit for bit, in both transports.
        let (a, b) =
            (none.scatter(&at, Spectrum::splat(16, 1.0), &wl), bare.scatter(&at, Spectrum::splat(16, 1.0), &wl));
        for k in 0..2 {
            let (a, b) = (a.lobes[k].unwrap(), b.lobes[k].unwrap());
            assert_eq!((a.throughput.values(), a.dir), (b.throughput.values(), b.dir));
        }
        let (a, b) = (none.scatter(&at, Rgb::ONE, &()), bare.scatter(&at, Rgb::ONE, &()));
        assert_eq!(a.lobes.map(|l| l.unwrap().throughput), b.lobes.map(|l| l.unwrap().throughput));
        let gold = Conductor::preset("gold").unwrap();
        let thin = Conductor { film: Some(ThinFilm::new(0.0, 1.5)), ..gold.clone() };
        let (a, b) =
            (thin.scatter(&at, Spectrum::splat(16, 1.0), &wl), gold.scatter(&at, Spectrum::splat(16, 1.0), &wl));
        assert_eq!(a.lobes[0].unwrap().throughput.values(), b.lobes[0].unwrap().throughput.values());
    }
}

fn add(scene: &mut Scene, shape: TriangleMesh, material: Material) {
    scene.surfaces.push(Surface { material: scene.materials.len() as u32, ..Surface::default() });
    scene.materials.push(material);
    scene.shapes.push(Shape::Triangles(Arc::new(shape)));
}

/// A square of half-size `h` centred at `c`, spanned by `u` and `v`.
fn square(c: Vec3, u: Vec3, v: Vec3, h: f32) -> TriangleMesh {
    let p = [c - h * u - h * v, c + h * u - h * v, c + h * u + h * v, c - h * u + h * v];
    TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]])
}

/// Glass (1.5) coated with a film of 1.33 and `d` nm, facing +Z, seen at normal
/// incidence by an orthographic camera; behind the camera a white emitter of radiance 1
/// that only reflected rays reach. No lights: the pixels are the film's R(0°)·1.
fn coated_square(d: f32, spectral: SpectralMode) -> Scene {
    let mut c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0);
    c.projection = Projection::Orthographic { half_width: 0.1, half_height: None };
    let mut s = Scene { camera: Some(c), ..Scene::default() };
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (4, 4, 16, 2);
    s.settings.spectral = spectral;
    let glass = Material { model: Model::Dielectric(coated(1.5, ThinFilm::new(d, 1.33))), ..Material::default() };
    add(&mut s, square(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0), glass);
    let sky = Material {
        model: Model::Phong(Phong { diffuse: Rgb::ZERO, ..Phong::default() }),
        emission: Rgb::ONE,
        ..Material::default()
    };
    add(&mut s, square(Vec3::new(0.0, 0.0, 6.0), Vec3::X, Vec3::Y, 20.0), sky);
    s
}

fn mean_colour(scene: &Scene) -> Rgb {
    let a = accel::build(&scene.shapes, &integrator::accel_options(&scene.settings)).unwrap();
    let r = integrator::render_with(scene, a.as_ref(), &RenderOptions::default()).unwrap();
    r.film.pixels().iter().copied().sum::<Rgb>() / r.film.pixels().len() as f32
}

/// The white-balanced linear sRGB of the f64 Airy reflectance at normal incidence under
/// the white emitter's spectrum k·D65, integrated at 0.5 nm.
fn airy_colour(d: f32) -> Rgb {
    xyz_to_linear_srgb(integrate(|l| {
        let (r, _) = airy(1.0, 1.0, 1.33, 1.5, f64::from(d), f64::from(l));
        cmf(l) * d65(l) * *D65_SCALE * r as f32
    }))
}

#[test]
fn iridescence_thickness_sweep_colours_match_the_airy_formula() {
    let (mut spectral_worst, mut rgb_worst) = (0.0f32, 0.0f32);
    for d in (300..=700).step_by(50) {
        let d = d as f32;
        let want = airy_colour(d);
        let spectral = mean_colour(&coated_square(d, SpectralMode::Wavelengths(16)));
        let rgb = mean_colour(&coated_square(d, SpectralMode::Rgb));
        let (es, er) = ((spectral - want).abs().max_element(), (rgb - want).abs().max_element());
        println!("d {d} nm: Airy {want}, spectral 16 {spectral} (|Δ| {es:.2e}), RGB {rgb} (|Δ| {er:.2e})");
        // 16 wavelengths × 16 stratified samples × 16 pixels estimate the integral
        // (4.2·10⁻⁷ at most, measured).
        assert!(es <= 1e-5, "d {d}: spectral {spectral} against {want}");
        // The extension's RGB evaluation (Schlick, three terms of the sum, Gaussian fits
        // of the matching functions): 3.9·10⁻³ at most, measured, on values of 0.005 to
        // 0.05.
        assert!(er <= 1e-2, "d {d}: RGB {rgb} against {want}");
        (spectral_worst, rgb_worst) = (spectral_worst.max(es), rgb_worst.max(er));
    }
    println!("largest |Δ|: spectral {spectral_worst:.2e}, RGB {rgb_worst:.2e}");
}

fn scene_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/iridescence")
}

fn film_of(scene: &Scene, name: &str) -> Option<ThinFilm> {
    let m = scene.materials.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no material {name}"));
    m.model.film().cloned()
}

#[test]
fn iridescence_gltf_films_load_with_their_textures() {
    let (scene, warnings) = load_warned(&scene_dir().join("spheres.gltf")).unwrap();
    assert!(warnings.iter().all(|w| !w.contains("iridescence")), "{warnings:?}");
    let bubble = film_of(&scene, "soap bubble").expect("a film");
    assert_eq!((bubble.thickness_min, bubble.thickness, bubble.ior, bubble.factor), (200.0, 800.0, 1.33, 1.0));
    assert!(bubble.thickness_texture.is_some() && bubble.factor_texture.is_none());
    let metal = film_of(&scene, "coated metal").expect("a film");
    assert_eq!((metal.thickness, metal.ior, metal.factor), (450.0, 2.0, 1.0));
    assert!(matches!(scene.materials.iter().find(|m| m.name == "coated metal").unwrap().model, Model::Conductor(_)));
    let glass = film_of(&scene, "coated glass").expect("a film");
    assert_eq!((glass.thickness, glass.ior, glass.factor), (300.0, 1.3, 0.8));
    assert!(glass.factor_texture.is_some() && glass.thickness_texture.is_none());
    assert!(film_of(&scene, "ground").is_none());
    let (n, why) = integrator::transport(&scene);
    assert_eq!(
        (n, why.as_str()),
        (16, "spectral, 16 wavelengths per sample (auto: material 'soap bubble' is iridescent)")
    );
    // A film of no thickness is no film.
    let zero = load(&scene_dir().join("zero-thickness.gltf")).unwrap();
    assert!(film_of(&zero, "metal with 0 nm film").is_none());
    assert_eq!(integrator::transport(&zero).0, 0, "RGB: nothing needs spectra");
}

/// `required.gltf` with its film, rendered small, and without the extension: the film
/// recolours the sphere's reflection.
#[test]
fn iridescence_gltf_that_requires_the_extension_renders_with_the_effect() {
    let path = scene_dir().join("required.gltf");
    let render = |scene: &mut Scene| {
        (scene.settings.width, scene.settings.height, scene.settings.spp, scene.settings.threads) = (96, 96, 4, 2);
        integrator::render(scene, &RenderOptions::default()).unwrap().film
    };
    let mut with = load(&path).unwrap();
    assert!(film_of(&with, "coated metal").is_some());
    let tmp = tempfile::tempdir().unwrap();
    let mut doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    doc["materials"][0]["extensions"] = serde_json::json!({});
    doc["extensionsRequired"] = serde_json::json!([]);
    let bare_path = tmp.path().join("bare.gltf");
    std::fs::write(&bare_path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let mut bare = load(&bare_path).unwrap();
    bare.settings.spectral = SpectralMode::Wavelengths(16);
    let (a, b) = (render(&mut with), render(&mut bare));
    let (mut differ, mut n) = (0, 0);
    for (p, q) in a.pixels().iter().zip(b.pixels()) {
        if p != q {
            n += 1;
            let chroma = |c: &Rgb| c.max_element() - c.min_element();
            differ += usize::from((chroma(p) - chroma(q)).abs() > 0.02);
        }
    }
    println!("{n} pixels differ, {differ} in their chroma by more than 0.02");
    assert!(n > 100, "the film changes the sphere: {n} pixels differ");
    assert!(differ > 50, "and colours it: {differ} pixels");
}

/// A film where snell cannot put one is a warning; a film of impossible values is an
/// error naming the material.
#[test]
fn iridescence_gltf_films_out_of_place_or_out_of_range() {
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(scene_dir().join("spheres.gltf")).unwrap()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let with = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut d = doc.clone();
        f(&mut d);
        let p = tmp.path().join("m.gltf");
        std::fs::write(&p, serde_json::to_vec(&d).unwrap()).unwrap();
        load_warned(&p).map_err(|e| e.to_string().replacen(&p.display().to_string(), "m.gltf", 1))
    };
    let (_, warnings) = with(&|d| {
        d["materials"][0]["extensions"] =
            serde_json::json!({ "KHR_materials_iridescence": { "iridescenceFactor": 1 } });
    })
    .unwrap();
    let want = "material 0 'ground': KHR_materials_iridescence ignored: the film needs a dielectric (transmission) \
                or a polished metal (metallic ≥ 0.5, roughness < 0.3); this one renders as Phong";
    assert!(warnings.iter().any(|w| w.ends_with(want)), "{warnings:?}");
    let ext = "/materials/2/extensions/KHR_materials_iridescence";
    for (key, value, want) in [
        ("iridescenceIor", 0.5, "iridescenceIor 0.5 is below 1 or not finite"),
        ("iridescenceThicknessMaximum", -1.0, "iridescenceThicknessMaximum -1 is not a thickness in nm (0 or more)"),
    ] {
        let e = with(&|d| d.pointer_mut(ext).unwrap()[key] = serde_json::json!(value)).unwrap_err();
        assert_eq!(e, format!("m.gltf: material 2 'coated metal': KHR_materials_iridescence: {want}"));
    }
}

#[test]
fn iridescence_scene_file_films_and_their_errors() {
    let scene = load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/iridescence.toml")).unwrap();
    let bubble = film_of(&scene, "bubble").unwrap();
    assert_eq!((bubble.thickness_min, bubble.thickness, bubble.ior), (250.0, 750.0, 1.33));
    assert!(bubble.thickness_texture.as_ref().is_some_and(|t| t.procedural.is_some()));
    assert_eq!(film_of(&scene, "anodised").map(|f| (f.thickness, f.ior, f.factor)), Some((350.0, 2.0, 1.0)));
    assert_eq!(film_of(&scene, "coated_lens").map(|f| (f.thickness, f.ior)), Some((100.0, 1.38)));
    let tmp = tempfile::tempdir().unwrap();
    let m = |film: &str| format!("[material.m]\ntype = \"dielectric\"\niridescence = {{ {film} }}\n");
    for (film, want) in [
        (
            "thickness = -5",
            "s.toml:3:29: material `m`: iridescence: thickness = -5 must be a thickness in nm, 0 or more",
        ),
        (
            "thickness = nan",
            "s.toml:3:29: material `m`: iridescence: thickness = NaN must be a thickness in nm, 0 or more",
        ),
        ("ior = 0.5", "s.toml:3:23: material `m`: iridescence: ior = 0.5 must be at least 1"),
        ("factor = 2", "s.toml:3:26: material `m`: iridescence: factor = 2 must be in [0, 1]"),
        (
            "thicknes = 300",
            "s.toml:3:17: unknown field `thicknes`, expected one of `thickness`, `thickness_min`, `ior`, `factor`, \
             `thickness_texture`, `factor_texture`",
        ),
        (
            "thickness_texture = { file = \"missing.png\" }",
            "s.toml:3:46: material `m`: iridescence: thickness_texture: 'missing.png' not found",
        ),
    ] {
        assert_eq!(toml_error(tmp.path(), &m(film)), want, "{film}");
    }
    assert_eq!(
        toml_error(tmp.path(), "[material.m]\ntype = \"phong\"\niridescence = { thickness = 300 }\n"),
        "s.toml:3:15: material `m`: iridescence: only dielectric and conductor materials take a thin film (it \
         lies on a Fresnel interface)"
    );
}
