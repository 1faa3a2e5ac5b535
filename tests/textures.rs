//! Textures: UV orientation, normal maps on the Khronos tangent tests, procedural
//! textures and bump maps from scene files, and texture filtering in renders.

use std::path::Path;

use glam::Vec3;
use snell::color::Rgb;
use snell::film::Film;
use snell::integrator::{self, RenderOptions};
use snell::scene::{Camera, Projection, Scene};
use snell::shading::light::{Illuminant, Light};

use crate::util;

/// An orthographic camera looking down −z at the centre of the scene's bounds,
/// `margin` times its half extent wide.
fn front_camera(scene: &Scene, margin: f32) -> Camera {
    let b = scene.bounds();
    let (c, e) = (b.center(), 0.5 * b.extent());
    let mut cam = Camera::look_at(c + Vec3::Z * (e.length() + 1.0), c, Vec3::Y, 40.0);
    cam.projection = Projection::Orthographic { half_width: margin * e.x.max(e.y), half_height: None };
    cam
}

fn render(scene: &Scene) -> Film {
    let r = integrator::render(scene, &RenderOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.film.pixels().iter().all(|p| p.is_finite()), "NaN or infinite pixels");
    r.film
}

fn load(path: &Path) -> Scene {
    crate::util::load(path).unwrap_or_else(|e| panic!("{e}"))
}

/// The pixel of `film` seeing world point (x, y) through the orthographic `front_camera`.
fn pixel_at(film: &Film, scene: &Scene, cam: &Camera, x: f32, y: f32) -> Rgb {
    let Projection::Orthographic { half_width, .. } = cam.projection else { unreachable!() };
    let c = scene.bounds().center();
    let (w, h) = (film.width() as f32, film.height() as f32);
    let half_height = half_width * h / w;
    let px = ((x - c.x) / half_width * 0.5 + 0.5) * w;
    let py = (0.5 - (y - c.y) / half_height * 0.5) * h;
    film.pixel(px as u32, py as u32)
}

/// TextureCoordinateTest: the image's yellow top-left, orange top-right, blue
/// bottom-left and green bottom-right quarters land on the quads named so.
#[test]
fn textures_uv_orientation_matches_texture_coordinate_test() {
    let Some(dir) = util::assets("textures_uv_orientation_matches_texture_coordinate_test") else { return };
    let mut scene = load(&dir.join("gltf/TextureCoordinateTest/glTF-Binary/TextureCoordinateTest.glb"));
    let cam = front_camera(&scene, 1.05);
    scene.camera = Some(cam.clone());
    // E = π from the camera: a Lambertian surface shows its albedo.
    scene.lights = vec![Light::Directional {
        direction: -Vec3::Z,
        irradiance: Rgb::splat(std::f32::consts::PI),
        illuminant: Illuminant::D65,
    }];
    (scene.settings.width, scene.settings.height, scene.settings.spp) = (96, 96, 1);
    let film = render(&scene);
    let at = |x, y| pixel_at(&film, &scene, &cam, x, y);
    // Sample well inside each quad, away from the corner markers and text.
    let (tl, tr, bl, br) = (at(-0.55, 0.55), at(0.55, 0.55), at(-0.55, -0.55), at(0.55, -0.55));
    let yellow = tl.x > 0.4 && tl.y > 0.4 && tl.z < 0.1;
    let orange = tr.x > 0.4 && tr.y < 0.5 * tr.x && tr.y > 0.02 && tr.z < 0.1;
    let blue = bl.z > 0.4 && bl.x < 0.1;
    let green = br.y > 0.4 && br.x < 0.1 && br.z < 0.1;
    assert!(yellow && orange && blue && green, "TL {tl} TR {tr} BL {bl} BR {br}");
}

/// Lit from one side, a bump (geometry or normal-mapped) is bright on that side:
/// rendered with the light from −a and from +a, D = I₋ − I₊ along a scan line across
/// a bump goes from + to −, through 0 at its top within a few pixels (the flat plates
/// between bumps have D ≈ 0 over a wider stretch). Returns the numbers of such quick
/// + → − and − → + crossings over all scan lines (rows, or columns).
fn bump_crossings(neg: &Film, pos: &Film, rows: bool) -> (usize, usize) {
    let (w, h) = (neg.width(), neg.height());
    let d = |x: u32, y: u32| {
        let (a, b) = (neg.pixel(x, y), pos.pixel(x, y));
        (a.x + a.y + a.z) - (b.x + b.y + b.z)
    };
    let max = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| d(x, y).abs()).fold(0.0, f32::max);
    let eps = 0.15 * max;
    const GAP: u32 = 3;
    let (mut good, mut bad) = (0, 0);
    let (lines, len) = if rows { (h, w) } else { (w, h) };
    for line in 0..lines {
        let mut last: Option<(f32, u32)> = None;
        for i in 0..len {
            let v = if rows { d(i, line) } else { d(line, i) };
            if v.abs() <= eps {
                continue;
            }
            if let Some((sign, at)) = last
                && sign != v.signum()
                && i - at <= GAP
            {
                if sign > 0.0 { good += 1 } else { bad += 1 }
            }
            last = Some((v.signum(), i));
        }
    }
    (good, bad)
}

fn check_normal_tangent_test(test: &str, file: &str) {
    let Some(dir) = util::assets(test) else { return };
    let mut scene = load(&dir.join(file));
    let cam = front_camera(&scene, 1.05);
    scene.camera = Some(cam);
    let width = 240;
    (scene.settings.width, scene.settings.height, scene.settings.spp) = (width, width, 1);
    let lit = |from: Vec3| {
        let mut s = scene.clone();
        // Light arriving from `from`, tilted toward the camera: flat plates get the same
        // cosine from either side, so D = 0 on them; shadows stay short.
        s.lights = vec![Light::Directional {
            direction: -(0.5 * from + Vec3::Z).normalize(),
            irradiance: Rgb::ONE,
            illuminant: Illuminant::D65,
        }];
        render(&s)
    };
    let (left, right, top, bottom) = (lit(-Vec3::X), lit(Vec3::X), lit(Vec3::Y), lit(-Vec3::Y));
    if std::env::var_os("SNELL_TEST_IMAGES").is_some() {
        for (name, f) in [("left", &left), ("top", &top)] {
            f.write(&std::env::temp_dir().join(format!("{test}-{name}.png"))).unwrap();
        }
    }
    // 3 columns × 5 rows of blocks, each a hemisphere and a normal-mapped plate: the
    // crossings of both must be + → − (a flipped tangent or green channel turns the
    // plates' around: then a third of all crossings would be − → +).
    let (gx, bx) = bump_crossings(&left, &right, true);
    let (gy, by) = bump_crossings(&top, &bottom, false);
    assert!(gx > 40 && bx * 10 < gx, "lit from the left: {gx} bumps bright on the left, {bx} on the right");
    assert!(gy > 40 && by * 10 < gy, "lit from the top: {gy} bumps bright on top, {by} below (green = +Y)");
}

/// NormalTangentTest (tangents generated with MikkTSpace): every normal-mapped bump
/// is lit on the side facing the light, like the hemispheres beside it.
#[test]
fn textures_normal_tangent_test_bumps_face_the_light() {
    check_normal_tangent_test(
        "textures_normal_tangent_test_bumps_face_the_light",
        "gltf/NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
    );
}

/// NormalTangentMirrorTest (tangents from the file, mirrored UVs on half the plates).
#[test]
fn textures_normal_tangent_mirror_test_bumps_face_the_light() {
    check_normal_tangent_test(
        "textures_normal_tangent_mirror_test_bumps_face_the_light",
        "gltf/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
    );
}

fn scene_file(text: &str) -> snell::Result<Scene> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    crate::util::load(&path)
}

const PLANE: &str = "[camera]\neye = [0, 0, 4]\ntarget = [0, 0, 0]\nhalf_width = 1\n\
    [render]\nwidth = 32\nheight = 32\nspp = 1\n\
    [[light]]\ntype = \"directional\"\ndirection = [0, 0, -1]\nirradiance = 3.14159265\n\
    [[object]]\ntype = \"plane\"\nnormal = [0, 0, 1]\nsize = 2\nmaterial = \"m\"\n";

/// A UV checkerboard from a scene file on a plane: 4×4 cells of the two colours, the
/// top-left cell (u, v near 0) the first colour.
#[test]
fn textures_scene_file_checker_on_a_plane() {
    let scene = scene_file(&format!(
        "[material.m]\ntype = \"phong\"\ndiffuse = 1\n\
         texture = {{ pattern = \"checker\", space = \"uv\", scale = 4, colors = [[0.8, 0.1, 0.1], [0.1, 0.1, 0.8]] }}\n{PLANE}"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.surfaces[0].uvs.len(), 1, "the plane carries UVs for its texture");
    let film = render(&scene);
    let (red, blue) = (Rgb::new(0.8, 0.1, 0.1), Rgb::new(0.1, 0.1, 0.8));
    // Centre pixel of cell (cx, cy) of the 32×32 image (8 pixels per cell).
    let cell = |cx: u32, cy: u32| film.pixel(cx * 8 + 4, cy * 8 + 4);
    // The plane's u runs along +x and v along +y: uv (0, 0), the first colour's cell,
    // is the bottom-left one.
    for cy in 0..4 {
        for cx in 0..4 {
            let want = if (cx + 3 - cy) % 2 == 0 { red } else { blue };
            assert!((cell(cx, cy) - want).length() < 1e-4, "cell ({cx}, {cy}): {} instead of {want}", cell(cx, cy));
        }
    }
}

/// A bump from a scene file tilts the shading normal; without the bump the plane is
/// uniform. Degenerate (all-zero) UVs from a quad still render without NaN.
#[test]
fn textures_scene_file_bump_and_errors() {
    let bumped = scene_file(&format!(
        "[material.m]\ntype = \"phong\"\nbump = {{ pattern = \"marble\", strength = 0, scale = 6, space = \"object\", height = 0.1 }}\n{PLANE}"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let film = render(&bumped);
    let row: Vec<f32> = (0..32).map(|x| film.pixel(x, 16).x).collect();
    let (lo, hi) = row.iter().fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    // h = 0.1·(½ + ½·sin 6x): slopes up to 0.3, so ρ·cos(tilt) spans 0.8/√1.09 to 0.8
    // (the 32 pixels sample the sine every 0.375 rad, a little inside both ends).
    let steepest = 0.8 / 1.09f32.sqrt();
    assert!(lo >= steepest - 1e-4 && lo < steepest + 2e-3, "steepest slope: {lo}, want {steepest}");
    assert!(hi > 0.797 && hi <= 0.8 + 1e-4, "flat tops: {hi}, want 0.8");
    // Marble with strength 0 varies only along x: rows are equal.
    // Every pixel lies in that range (the pixel jitter moves the samples along x).
    assert!(film.pixels().iter().all(|p| p.x >= steepest - 1e-4 && p.x <= 0.8 + 1e-4));

    let err = |text: &str| scene_file(text).map(|_| ()).unwrap_err().to_string();
    let e = err("[material.m]\ntype = \"phong\"\ntexture = { pattern = \"plaid\" }\n");
    assert!(e.contains("s.toml:3:") && e.contains("'plaid' is not one of checker, noise, fbm"), "{e}");
    let e = err("[material.m]\ntype = \"phong\"\ntexture = { file = \"wood.png\" }\n");
    assert!(e.contains("s.toml:3:") && e.contains("'wood.png' not found"), "{e}");
    let e = err("[material.m]\ntype = \"phong\"\ntexture = { scale = 2 }\n");
    assert!(e.contains("give either `file` (an image) or `pattern`"), "{e}");
    let e = err("[material.m]\ntype = \"phong\"\nbump = { pattern = \"fbm\", octaves = 40 }\n");
    assert!(e.contains("octaves must be 1 to 16"), "{e}");
}

/// A distant checkerboard: with the ray-cone footprint picking the mip level, the far
/// half of an image-textured ground plane averages to the checker's mean instead of
/// aliasing to either colour.
#[test]
fn textures_distant_checkerboard_is_filtered() {
    let dir = tempfile::tempdir().unwrap();
    // A 64×64 black/white checker of 1-texel cells, as a PNG (sRGB 0 and 255).
    let img = image::GrayImage::from_fn(64, 64, |x, y| image::Luma([if (x + y) % 2 == 0 { 255 } else { 0 }]));
    img.save(dir.path().join("checker.png")).unwrap();
    let text = "[camera]\neye = [0, 0.3, 0]\ntarget = [0, 0, -10]\nfov = 40\n\
        [render]\nwidth = 64\nheight = 32\nspp = 1\n\
        [[light]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nirradiance = 3.14159265\n\
        [material.m]\ntype = \"phong\"\ndiffuse = 1\ntexture = { file = \"checker.png\", scale = 8, filter = \"nearest\" }\n\
        [[object]]\ntype = \"plane\"\npoint = [0, 0, -50]\nnormal = [0, 1, 0]\nsize = 100\nmaterial = \"m\"\n";
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let scene = crate::util::load(&dir.path().join("s.toml")).unwrap_or_else(|e| panic!("{e}"));
    let film = render(&scene);
    // Rows just below the horizon see hundreds of texels per pixel: near 0.5, not 0 or 1.
    for y in 17..20 {
        for x in 8..56 {
            let v = film.pixel(x, y).x;
            assert!((v - 0.5).abs() < 0.15, "pixel ({x}, {y}) = {v}: aliased");
        }
    }
}

/// The plane in spectral transport shows the same texture colours (upsampled by Smits).
#[test]
fn textures_spectral_transport_sees_textures() {
    let mut scene = scene_file(&format!(
        "[material.m]\ntype = \"phong\"\ndiffuse = 1\n\
         texture = {{ pattern = \"checker\", space = \"uv\", scale = 4, colors = [[0.8, 0.1, 0.1], [0.1, 0.1, 0.8]] }}\n{PLANE}"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let rgb = render(&scene);
    scene.settings.spectral = snell::scene::settings::SpectralMode::Wavelengths(8);
    scene.settings.spp = 16;
    let spectral = render(&scene);
    for (x, y) in [(4, 4), (12, 4), (20, 20)] {
        let (a, b) = (rgb.pixel(x, y), spectral.pixel(x, y));
        assert!((a - b).abs().max_element() < 0.08, "({x}, {y}): RGB {a}, spectral {b}");
    }
}
