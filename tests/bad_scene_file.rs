//! Malformed scene files (TOML), written in a temporary folder: every error is one
//! line naming the file and the place of the value at fault.

use std::path::Path;

use snell::geom::Shape;

use crate::bad_input::{TRI, error, gltf_doc, loads, write, write_gltf};

/// The error for the scene file `text`, with its path shortened to `s.toml`.
fn toml_error(dir: &Path, text: &str) -> String {
    let p = write(dir, "s.toml", text);
    error(&p).replacen(&p.display().to_string(), "s.toml", 1)
}

const SPHERE: &str = "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";

/// Unknown fields and object types, and a missing type, at their place.
#[test]
fn bad_input_scene_file_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    assert_eq!(
        toml_error(d, "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\ncolour = 3\n"),
        "s.toml:4:1: unknown field `colour`, expected one of `eye`, `target`, `up`, `fov`, `fov_y`, `half_width`, `half_height`, `gltf`, `name`"
    );
    assert_eq!(
        toml_error(d, &format!("{SPHERE}colour = 3\n")),
        "s.toml:5:1: unknown field `colour`, expected one of `center`, `radius`, `material`"
    );
    assert_eq!(
        toml_error(d, "[[object]]\ntype = \"cube\"\n"),
        "s.toml:2:8: unknown object type `cube`, expected one of `mesh`, `sphere`, `plane`, `quad`, `checkerboard`"
    );
    assert_eq!(
        toml_error(d, "[[object]]\ncenter = [0, 0, 0]\n"),
        "s.toml:1:1: object: missing field `type` (one of `mesh`, `sphere`, `plane`, `quad`, `checkerboard`)"
    );
}

/// An unknown material and section, and a texture on a material that takes none.
#[test]
fn bad_input_scene_file_references_and_materials() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    assert_eq!(
        toml_error(d, &format!("[material.glass]\ntype = \"dielectric\"\n{SPHERE}material = \"glas\"\n")),
        "s.toml:7:12: unknown material `glas` (defined: glass)"
    );
    assert_eq!(
        toml_error(d, "[material.wood]\ntype = \"mirror\"\ntexture = { file = \"wood.png\" }\n"),
        "s.toml:3:11: material `wood`: texture: only phong materials take a colour texture"
    );
    assert_eq!(
        toml_error(d, "[lights]\nx = 1\n"),
        "s.toml:1:2: unknown field `lights`, expected one of `camera`, `render`, `environment`, `include`, `material`, `light`, `object`"
    );
}

/// Values of the wrong type, length or range, a syntax error, unknown presets and cameras,
/// each at the value's place.
#[test]
fn bad_input_scene_file_values() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    assert_eq!(
        toml_error(d, &format!("{SPHERE}[render]\naccel = \"optix\"\n")),
        "s.toml:6:9: unknown backend 'optix' (expected 'embree' or 'bvh')"
    );
    assert_eq!(
        toml_error(d, &format!("{SPHERE}[render]\nspectral = 0\n")),
        "s.toml:6:12: spectral: 0 wavelengths; spectral transport takes 1 to 64"
    );
    assert_eq!(
        toml_error(d, "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = \"big\"\n"),
        "s.toml:4:10: invalid type: string \"big\", expected f32"
    );
    assert_eq!(
        toml_error(d, "[[object]]\ntype = \"sphere\"\ncenter = [0, 0]\nradius = 1\n"),
        "s.toml:3:10: invalid length 2, expected an array of length 3"
    );
    assert_eq!(
        toml_error(d, "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1\n"),
        "s.toml:4:10: sphere: the radius must be positive (and the center finite)"
    );
    assert_eq!(toml_error(d, "[camera\n"), "s.toml:1:8: unclosed table, expected `]`");
    assert_eq!(
        toml_error(d, &format!("{SPHERE}[material.g]\ntype = \"dielectric\"\nior = \"glass\"\n")),
        "s.toml:7:7: material `g`: ior: unknown preset `glass`, expected one of bk7, fused_silica, water, diamond"
    );
    assert_eq!(
        toml_error(d, &format!("{SPHERE}[camera]\ngltf = 3\n")),
        "s.toml:6:8: camera: no such camera in the included models (they have: none)"
    );
}

/// Files and variables that the scene names but that do not exist.
#[test]
fn bad_input_scene_file_paths_and_cameras() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let missing = d.join("nope.glb");
    assert_eq!(
        toml_error(d, "[[object]]\ntype = \"mesh\"\nfile = \"nope.glb\"\n"),
        format!("s.toml:3:8: {}: not found", missing.display())
    );
    assert_eq!(
        toml_error(d, "[[object]]\ntype = \"mesh\"\nfile = \"${HOME}/x.glb\"\n"),
        "s.toml:3:8: unknown variable in '${HOME}/x.glb' (only ${SNELL_ASSETS} is known)"
    );
}

/// Lights given too little or an impossible temperature.
#[test]
fn bad_input_scene_file_lights() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    assert_eq!(
        toml_error(d, &format!("{SPHERE}[[light]]\ntype = \"spot\"\nposition = [0, 1, 0]\nintensity = 1\n")),
        "s.toml:5:1: spot light: give either `direction` or `target`"
    );
    assert_eq!(
        toml_error(
            d,
            &format!("{SPHERE}[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = 1\ntemperature = 20\n")
        ),
        "s.toml:5:1: light temperature 20 K: give kelvin from 500 to 100000"
    );
    assert_eq!(
        toml_error(
            d,
            &format!("{SPHERE}[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = 1\ntemperature = nan\n")
        ),
        "s.toml:5:1: light temperature NaN K: give kelvin from 500 to 100000"
    );
}

/// `[render]` reads each value as the command line's flag of the same name does: the
/// settings' own parsers, the same ranges, the errors at the value's place.
#[test]
fn scene_file_settings_read_as_the_flags_do() {
    use snell::scene::RenderSettings;
    use snell::scene::settings::{
        AcneMethod, Backend, BuildQuality, CameraRelative, DispersionMode, Overrides, SpectralMode,
    };
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let with = |line: &str| loads(&write(d, "s.toml", format!("{SPHERE}[render]\n{line}\n"))).0.settings;
    let applied = |o: Overrides| {
        let mut s = RenderSettings::default();
        s.apply(&o);
        s
    };
    let none = Overrides::default();
    let cases = [
        ("accel = \"bvh\"", Overrides { accel: Some("bvh".parse().unwrap()), ..none.clone() }),
        ("quality = \"low\"", Overrides { quality: Some(BuildQuality::Low), ..none.clone() }),
        ("fresnel = \"schlick\"", Overrides { fresnel: Some("schlick".parse().unwrap()), ..none.clone() }),
        ("acne = \"robust\"", Overrides { acne: Some(AcneMethod::Robust), ..none.clone() }),
        ("acne = 1e-4", Overrides { acne: Some("1e-4".parse().unwrap()), ..none.clone() }),
        ("acne = \"1e-4\"", Overrides { acne: Some(AcneMethod::Epsilon(1e-4)), ..none.clone() }),
        ("acne = { epsilon = 1e-4 }", Overrides { acne: Some(AcneMethod::Epsilon(1e-4)), ..none.clone() }),
        ("acne = 0", Overrides { acne: Some(AcneMethod::Epsilon(0.0)), ..none.clone() }),
        ("spectral = \"rgb\"", Overrides { spectral: Some(SpectralMode::Rgb), ..none.clone() }),
        ("spectral = 64", Overrides { spectral: Some("64".parse().unwrap()), ..none.clone() }),
        ("spectral = \"16\"", Overrides { spectral: Some(SpectralMode::Wavelengths(16)), ..none.clone() }),
        ("transmissive_shadows = true", Overrides { transmissive_shadows: Some(true), ..none.clone() }),
        ("dispersion = \"split\"", Overrides { dispersion: Some(DispersionMode::Split), ..none.clone() }),
        ("dispersion = \"hero\"", Overrides { dispersion: Some(DispersionMode::Hero), ..none.clone() }),
        ("memory_limit = 4096", Overrides { memory_limit: Some(4 << 30), ..none.clone() }),
        ("camera_relative = \"off\"", Overrides { camera_relative: Some(CameraRelative::Off), ..none.clone() }),
        ("camera_relative = \"on\"", Overrides { camera_relative: Some(CameraRelative::On), ..none.clone() }),
    ];
    for (line, o) in cases {
        assert_eq!(with(line), applied(o), "{line}");
    }
    assert_eq!(with("accel = \"embree\"").accel, Some(Backend::Embree), "a backend this build may lack still parses");
    let bad = |line: &str| toml_error(d, &format!("{SPHERE}[render]\n{line}\n"));
    assert_eq!(
        bad("quality = \"best\""),
        "s.toml:6:11: unknown build quality 'best' (expected 'low', 'medium' or 'high')"
    );
    assert_eq!(bad("fresnel = \"fast\""), "s.toml:6:11: unknown Fresnel model 'fast' (expected 'exact' or 'schlick')");
    assert_eq!(bad("acne = -1"), "s.toml:6:8: acne epsilon -1 must be finite and ≥ 0");
    assert_eq!(bad("acne = { epsilon = -1 }"), "s.toml:6:8: acne epsilon -1 must be finite and ≥ 0");
    assert_eq!(
        bad("acne = \"sometimes\""),
        "s.toml:6:8: 'sometimes' is neither 'robust' nor an epsilon (a number ≥ 0)"
    );
    assert_eq!(bad("spectral = 65"), "s.toml:6:12: spectral: 65 wavelengths; spectral transport takes 1 to 64");
    assert_eq!(
        bad("spectral = \"RGB\""),
        "s.toml:6:12: 'RGB' is not 'auto', 'rgb' or a number of wavelengths from 1 to 64"
    );
    assert_eq!(
        bad("dispersion = \"spread\""),
        "s.toml:6:14: unknown dispersion mode 'spread' (expected 'auto', 'hero' or 'split')"
    );
    assert_eq!(
        bad("camera_relative = \"yes\""),
        "s.toml:6:19: unknown camera_relative mode 'yes' (expected 'auto', 'on' or 'off')"
    );
    assert_eq!(bad("width = 0"), "s.toml:6:9: width 0 must be between 1 and 65536");
    assert_eq!(bad("spp = 70000"), "s.toml:6:7: spp 70000 must be between 1 and 65536");
    assert_eq!(bad("throughput_cutoff = -1"), "s.toml:6:21: throughput cutoff -1 must be finite and ≥ 0");
    assert_eq!(bad("light_samples = 0"), "s.toml:6:17: light_samples 0 must be between 1 and 4096");
}

#[test]
fn bad_input_scene_file_settings_and_transforms() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (doc, bin) = gltf_doc(&TRI, &[0, 1, 2]);
    write_gltf(d, "tri.gltf", &doc, &bin);
    let text = "[render]\nwidth = 320\nheight = 200\nspp = 9\nmax_depth = 3\naccel = \"bvh\"\nquality = \"high\"\n\
        fresnel = \"schlick\"\nacne = { epsilon = 1e-4 }\nspectral = 8\nthroughput_cutoff = 0.01\n\
        transmissive_shadows = true\nthreads = 2\nlight_samples = 7\n\
        [[object]]\ntype = \"mesh\"\nfile = \"tri.gltf\"\ntransform = { translate = [1, 2, 3], scale = [-2, 1, 1] }\n";
    let p = write(d, "ok.toml", text);
    let (s, w) = loads(&p);
    assert_eq!(w, Vec::<String>::new());
    use snell::scene::settings::{AcneMethod, FresnelModel, SpectralMode};
    let r = &s.settings;
    assert_eq!((r.width, r.height, r.spp, r.max_depth), (320, 200, 9, 3));
    assert_eq!((r.accel, r.quality), (Some(snell::accel::Backend::Bvh), snell::accel::BuildQuality::High));
    assert_eq!(
        (r.fresnel, r.acne, r.spectral),
        (FresnelModel::Schlick, AcneMethod::Epsilon(1e-4), SpectralMode::Wavelengths(8))
    );
    assert_eq!((r.throughput_cutoff, r.transmissive_shadows, r.threads), (0.01, true, 2));
    assert_eq!(r.light_samples, Some(7));
    let Shape::Triangles(m) = &s.shapes[0] else { panic!() };
    // Mirrored by scale x = −2: positions moved, winding flipped so the face still points +z.
    assert_eq!(
        m.positions,
        vec![glam::Vec3::new(1.0, 2.0, 3.0), glam::Vec3::new(-1.0, 2.0, 3.0), glam::Vec3::new(1.0, 3.0, 3.0)]
    );
    assert_eq!(m.indices, vec![[0, 2, 1]]);
    let p = write(d, "bad.toml", "[[object]]\ntype = \"mesh\"\nfile = \"tri.gltf\"\ntransform = { scale = 0 }\n");
    assert_eq!(error(&p), format!("{}:4:13: transform: must be finite and invertible (no zero scale)", p.display()));
}
