//! Tests of [`super`]: the Fresnel split, total internal reflection, dispersion, thin
//! walls and absorption.

use super::*;
use crate::shading::fresnel::fresnel_dielectric;
use crate::shading::normals::Normals;

fn glass(n: f32) -> Dielectric {
    Dielectric { ior: Ior::Constant(n), ..Dielectric::default() }
}

#[test]
fn reflectance_at_is_the_fresnel_weight_of_split() {
    // Entering and leaving, thin and solid, with a shading normal off the geometric
    // one, across and beyond the critical angle, both Fresnel models: bit-equal,
    // for one index at a time and for all at once.
    let stack = IorStack::VACUUM.entered(1, 1.33);
    let mut rng = crate::geom::SplitMix64(7);
    for k in 0..4000 {
        let thin_walled = k % 4 == 3;
        let dl = Dielectric { ior: Ior::Constant(1.5), thin_walled, ..Dielectric::default() };
        let dir = |r: &mut crate::geom::SplitMix64| {
            Vec3::new(r.next_f32() - 0.5, r.next_f32() - 0.5, r.next_f32() - 0.5).normalize_or(Vec3::Y)
        };
        let (d, ng) = (dir(&mut rng), dir(&mut rng));
        let ns = (ng + 0.3 * dir(&mut rng)).normalize();
        let normals = Normals::new(ng, ns, d);
        let inside = if normals.entering { stack } else { stack.entered(2, 1.5) };
        for model in [FresnelModel::Exact, FresnelModel::Schlick] {
            let indices = [1.0, 1.2, 1.5, 2.42, f32::INFINITY, 1.0 / 1.33, 1.33, 1.7];
            // Also with n_s = n_g, where `reflectances` takes its shortcut.
            for (normals, flat) in [(normals, false), (Normals { ns: normals.ng, ..normals }, true)] {
                let at = Incident { d, normals: &normals, media: &inside, material: 2, fresnel: model, hero: false };
                let f = dl.reflectance_at(&at);
                let all = dl.reflectances(&at, &indices);
                for (&n, f_all) in indices.iter().zip(all) {
                    let split = dl.split(&at, n);
                    assert_eq!(f(n).to_bits(), split.f.to_bits(), "case {k}, n = {n}, {model:?}, flat {flat}");
                    assert_eq!(f_all.to_bits(), split.f.to_bits(), "all: case {k}, n = {n}, {model:?}, flat {flat}");
                }
            }
        }
    }
}

/// The RGB lobes of `dl` (material `id`) for a ray of direction `d` in `media`, with
/// throughput 1, so that their throughputs are their weights: (reflection,
/// refraction, TIR).
fn lobes(
    dl: &Dielectric,
    id: u32,
    d: Vec3,
    media: &IorStack,
    fresnel: FresnelModel,
) -> (Lobe<Rgb>, Option<Lobe<Rgb>>, bool) {
    let at = Incident { d, normals: &Normals::new(Vec3::Y, Vec3::Y, d), media, material: id, fresnel, hero: false };
    let s = dl.scatter(&at, Rgb::ONE, &());
    (s.lobes[0].expect("a reflection"), s.lobes[1], s.tir)
}

#[test]
fn entering_glass_splits_by_fresnel_and_pushes_the_medium() {
    let d = Vec3::new(0.6, -0.8, 0.0);
    let (r, t, tir) = lobes(&glass(1.5), 4, d, &IorStack::VACUUM, FresnelModel::Exact);
    let f = fresnel_dielectric(0.8, 1.5);
    assert!(!tir);
    assert_eq!((r.throughput, r.kind), (Rgb::splat(f), LobeKind::Reflection));
    let t = t.unwrap();
    assert_eq!((t.throughput, t.kind), (Rgb::splat(1.0 - f), LobeKind::Refraction));
    assert!((t.dir.x - 0.6 / 1.5).abs() < 1e-6, "sinθ₂ = sinθ₁/1.5");
    assert_eq!((t.media.ior(), t.media.top_material()), (1.5, Some(4)));
}

#[test]
fn leaving_past_the_critical_angle_reflects_totally() {
    // Inside glass, 60° from the normal > θ_c = 41.8°, through the top face of a
    // slab (outward normal +Y) from inside.
    let d = Vec3::new(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
    assert!(!Normals::new(Vec3::Y, Vec3::Y, d).entering);
    let inside = IorStack::VACUUM.entered(4, 1.5);
    let (r, t, tir) = lobes(&glass(1.5), 4, d, &inside, FresnelModel::Schlick);
    assert!(tir && t.is_none());
    assert_eq!(r.throughput, Rgb::ONE);
    assert!(r.dir.y < 0.0, "reflected back into the glass");
}

#[test]
fn index_one_is_invisible_and_infinity_a_mirror() {
    let d = Vec3::new(0.3, -0.9, 0.1).normalize();
    let (r, t, _) = lobes(&glass(1.0), 0, d, &IorStack::VACUUM, FresnelModel::Exact);
    assert_eq!(r.throughput, Rgb::ZERO);
    let t = t.unwrap();
    assert_eq!((t.dir, t.throughput), (d, Rgb::ONE));
    let (r, t, tir) = lobes(&glass(f32::INFINITY), 0, d, &IorStack::VACUUM, FresnelModel::Exact);
    assert_eq!((r.throughput, t.is_none(), tir), (Rgb::ONE, true, false));
}

#[test]
fn thin_walls_pass_straight_through() {
    let d = Vec3::new(0.6, -0.8, 0.0);
    let sheet = Dielectric { thin_walled: true, ..glass(1.5) };
    let (r, t, _) = lobes(&sheet, 2, d, &IorStack::VACUUM, FresnelModel::Exact);
    let t = t.unwrap();
    assert_eq!((t.dir, t.media), (d, IorStack::VACUUM));
    assert_eq!(t.throughput + r.throughput, Rgb::ONE);
}

#[test]
fn nested_media_use_the_ratio_of_indices() {
    // Glass (1.5) inside water (1.33): leaving the glass at normal incidence
    // reflects ((1.33/1.5 − 1)/(1.33/1.5 + 1))², not the glass/air 4%.
    let stack = IorStack::VACUUM.entered(1, 1.33).entered(2, 1.5);
    let (r, t, _) = lobes(&glass(1.5), 2, Vec3::Y, &stack, FresnelModel::Exact);
    let eta = 1.33f32 / 1.5;
    assert_eq!(r.throughput.x, ((eta - 1.0) / (eta + 1.0)).powi(2));
    assert_eq!(t.unwrap().media.ior(), 1.33);
}

#[test]
fn a_dispersive_refraction_leaves_the_hero_alone() {
    let d = Vec3::new(0.6, -0.8, 0.0);
    let at = Incident {
        d,
        normals: &Normals::new(Vec3::Y, Vec3::Y, d),
        media: &IorStack::VACUUM,
        material: 3,
        fresnel: FresnelModel::Exact,
        hero: false,
    };
    let flint = Dielectric { ior: Ior::Cauchy { a: 1.6, b: 0.02, c: 0.0 }, ..Dielectric::default() };
    let wl = Wavelengths::<4>::sample(4, 0.3);
    let s = flint.scatter(&at, Spectrum::splat(4, 1.0), &wl);
    let (r, t) = (s.lobes[0].unwrap(), s.lobes[1].unwrap());
    assert!(s.hero_split && t.hero && !r.hero);
    // The reflection keeps every wavelength, each with its own F(λ).
    for (i, &lambda) in wl.lambdas().iter().enumerate() {
        let n = flint.ior.at(lambda);
        assert_eq!(r.throughput.values()[i], fresnel_dielectric(0.8, n), "λ = {lambda}");
    }
    // The refraction carries the hero alone, ×4, bent by n(λ₀).
    let n0 = flint.ior.at(wl.lambdas()[0]);
    assert_eq!(t.throughput.values(), [4.0 * (1.0 - fresnel_dielectric(0.8, n0)), 0.0, 0.0, 0.0]);
    assert!((t.dir.x - 0.6 / n0).abs() < 1e-6);
    // On the hero's own path the same interface refracts by n(λ₀), unsplit.
    let hero = flint.scatter(&Incident { hero: true, ..at }, Spectrum::splat(1, 1.0), &wl.hero());
    assert!(!hero.hero_split && hero.lobes[1].unwrap().hero);
    assert_eq!(hero.lobes[1].unwrap().dir, t.dir);
}

#[test]
fn a_split_refraction_sends_every_wavelength_its_own_way() {
    let flint = Dielectric { ior: Ior::Cauchy { a: 1.6, b: 0.02, c: 0.0 }, ..Dielectric::default() };
    let wl = Wavelengths::<8>::sample(8, 0.3);
    // Entering at 36.9°: every wavelength refracts, by its own n(λ).
    let d = Vec3::new(0.6, -0.8, 0.0);
    let normals = Normals::new(Vec3::Y, Vec3::Y, d);
    let at = Incident {
        d,
        normals: &normals,
        media: &IorStack::VACUUM,
        material: 3,
        fresnel: FresnelModel::Exact,
        hero: false,
    };
    let mut lobes = Vec::new();
    let s = flint.split_each(&at, Spectrum::splat(8, 1.0), &wl, &mut |i, l| lobes.push((i, l)));
    // The reflection is the hero split's, bit for bit; there is no shared refraction.
    let hero = flint.split_spectrum(&at, Spectrum::splat(8, 1.0), &wl);
    let (r, h) = (s.lobes[0].unwrap(), hero.lobes[0].unwrap());
    assert_eq!((r.throughput, r.dir, r.hero), (h.throughput, h.dir, false));
    assert!(s.lobes[1].is_none() && s.hero_split && !s.tir);
    assert_eq!(lobes.iter().map(|(i, _)| *i).collect::<Vec<_>>(), (0..8).collect::<Vec<_>>());
    for (i, l) in &lobes {
        let n = flint.ior.at(wl.lambdas()[*i]);
        let f = fresnel_dielectric(0.8, n);
        assert_eq!(l.throughput.values(), [1.0 - f], "unweighted: every wavelength is traced");
        assert_eq!(r.throughput.values()[*i] + l.throughput.values()[0], 1.0, "R + T = 1 at λ{i}");
        assert!((l.dir.x - 0.6 / n).abs() < 1e-6, "sinθ₂ = sinθ₁/n(λ{i})");
        assert_eq!((l.media.ior(), l.kind, l.hero), (n, LobeKind::Refraction, true));
    }
    // Leaving at 36.8°, between the critical angles of the shortest and longest
    // wavelengths: those with n·sin θ > 1 reflect totally and send nothing on.
    let theta = 36.8f32.to_radians();
    let d = Vec3::new(theta.sin(), theta.cos(), 0.0);
    let inside = IorStack::VACUUM.entered(3, 1.7);
    let normals = Normals::new(Vec3::Y, Vec3::Y, d);
    let at = Incident { d, normals: &normals, media: &inside, material: 3, fresnel: FresnelModel::Exact, hero: false };
    let mut lobes = Vec::new();
    let s = flint.split_each(&at, Spectrum::splat(8, 1.0), &wl, &mut |i, l| lobes.push((i, l)));
    let total: Vec<usize> = (0..8).filter(|&i| flint.ior.at(wl.lambdas()[i]) * theta.sin() > 1.0).collect();
    assert!(!total.is_empty() && total.len() < 8, "{total:?}");
    assert_eq!(lobes.len(), 8 - total.len());
    assert!(lobes.iter().all(|(i, _)| !total.contains(i)));
    for &i in &total {
        assert_eq!(s.lobes[0].unwrap().throughput.values()[i], 1.0, "λ{i} reflects totally");
    }
    assert!(!s.tir && s.hero_split, "some wavelengths refract");
}

#[test]
fn beer_lambert_keeps_color_after_distance() {
    let a = Attenuation { color: Rgb::new(0.5, 0.25, 1.0), distance: 2.0 };
    let t = a.transmittance(2.0);
    assert!((t - Rgb::new(0.5, 0.25, 1.0)).abs().max_element() < 1e-6);
    assert!((a.transmittance(4.0).x - 0.25).abs() < 1e-6);
    assert_eq!(a.transmittance(0.0), Rgb::ONE);
    let black = Attenuation { color: Rgb::ZERO, distance: 1.0 };
    assert_eq!(black.transmittance(1e-3), Rgb::ZERO);
    assert_eq!(black.transmittance(0.0), Rgb::ONE);
}

#[test]
fn shadow_transmittance_is_one_minus_f() {
    let g = glass(1.5);
    assert_eq!(g.shadow_transmittance(1.0, true, FresnelModel::Exact), Rgb::splat(0.96));
    assert_eq!(g.shadow_transmittance(0.1, false, FresnelModel::Exact), Rgb::ZERO, "TIR");
    assert_eq!(glass(f32::INFINITY).shadow_transmittance(1.0, true, FresnelModel::Exact), Rgb::ZERO);
}

#[test]
fn shadows_through_a_film_keep_what_it_transmits() {
    use crate::shading::thin_film::ThinFilm;
    let film = ThinFilm::new(300.0, 1.33);
    let g = Dielectric { film: Some(film.clone()), ..glass(1.5) };
    let d = Vec3::new(0.6, -0.8, 0.0);
    let at = Incident {
        d,
        normals: &Normals::new(Vec3::Y, Vec3::Y, d),
        media: &IorStack::VACUUM,
        material: 1,
        fresnel: FresnelModel::Exact,
        hero: false,
    };
    let cos = at.normals.cos_theta(d);
    // In vacuum, entering: what a shadow ray keeps is 1 − F of the film, per channel
    // and per wavelength.
    assert_eq!(
        g.shadow_transmittance(cos, true, FresnelModel::Exact),
        Rgb::ONE - g.film_reflectance_rgb(&film, &at, 1.5)
    );
    for lambda in [400.0, 550.0, 700.0] {
        let pass = g.shadow_pass(cos, true, FresnelModel::Exact, lambda);
        assert_eq!(pass, 1.0 - g.film_reflectance(&film, &at, 1.5, lambda), "λ {lambda}");
    }
    // Without the film, the bare interface's.
    assert_eq!(glass(1.5).shadow_pass(cos, true, FresnelModel::Exact, 550.0), 1.0 - fresnel_dielectric(cos, 1.5));
}
