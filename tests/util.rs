//! Shared helpers: the asset folder, cached meshes, seeded rays.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use snell::accel::{self, Accel, AccelOptions, Backend, BuildQuality};
use snell::film::Film;
use snell::geom::{Shape, TriangleMesh};
use snell::scene::load::gltf;
use snell::scene::{LoadOptions, Scene};

/// `path` loaded with the default options: the scene and its warnings.
pub fn load_warned(path: &Path) -> snell::Result<(Scene, Vec<String>)> {
    snell::scene::load(path, &LoadOptions::default()).map(|l| (l.scene, l.warnings))
}

/// `path` loaded with the default options: the scene (its warnings are not looked at).
pub fn load(path: &Path) -> snell::Result<Scene> {
    snell::scene::load(path, &LoadOptions::default()).map(|l| l.scene)
}

/// The third-party asset folder (`SNELL_ASSETS`, default `../shared/assets`).
///
/// Under CI (`CI` set) a missing folder fails the test; elsewhere the test is skipped
/// with a visible notice, and `None` is returned.
pub fn assets(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("SNELL_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets"));
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(std::env::var_os("CI").is_none(), "{test}: asset folder {} is missing (set SNELL_ASSETS)", dir.display());
    eprintln!("NOTICE: {test} skipped: asset folder {} not found (set SNELL_ASSETS)", dir.display());
    None
}

/// The 871k-triangle Stanford dragon, loaded once per test binary.
pub fn dragon(test: &str) -> Option<Arc<TriangleMesh>> {
    static DRAGON: OnceLock<Arc<TriangleMesh>> = OnceLock::new();
    let dir = assets(test)?;
    Some(
        DRAGON
            .get_or_init(|| {
                let path = dir.join("meshes/stanford_dragon_vrip.glb");
                Arc::new(gltf::load_triangles(&path).unwrap_or_else(|e| panic!("{e}")).0)
            })
            .clone(),
    )
}

/// Both backends (or only the BVH in a build without Embree) over `shapes`.
pub fn backends(shapes: &[Shape], robust: bool) -> Vec<Box<dyn Accel>> {
    backends_at(shapes, robust, BuildQuality::default())
}

/// [`backends`] built at `quality` (at `High`, our BVH makes spatial splits).
pub fn backends_at(shapes: &[Shape], robust: bool, quality: BuildQuality) -> Vec<Box<dyn Accel>> {
    Backend::available()
        .iter()
        .map(|&backend| {
            let options = AccelOptions { backend, robust, quality, ..Default::default() };
            accel::build(shapes, &options).unwrap_or_else(|e| panic!("{backend}: {e}"))
        })
        .collect()
}

/// Runs `f` on a render thread pool (FTZ/DAZ set, as for rendering).
pub fn on_render_threads<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    accel::thread_pool(0).expect("thread pool").install(f)
}

/// Relative RMSE and the share of pixels whose 8-bit sRGB value differs by more than 1.
pub fn compare(a: &Film, b: &Film) -> (f64, f64) {
    let (mut se, mut sum) = (0.0f64, 0.0f64);
    for (x, y) in a.pixels().iter().zip(b.pixels()) {
        se += f64::from((*x - *y).length_squared());
        sum += f64::from(x.length_squared());
    }
    let (sa, sb) = (a.to_srgb8(), b.to_srgb8());
    let off = sa.chunks(3).zip(sb.chunks(3)).filter(|(p, q)| p.iter().zip(*q).any(|(u, v)| u.abs_diff(*v) > 1)).count();
    ((se / sum.max(1e-30)).sqrt(), off as f64 / a.pixels().len() as f64)
}

/// The error loading a scene file of `text` in `dir`, its path shortened to `s.toml`.
pub fn toml_error(dir: &Path, text: &str) -> String {
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    match load_warned(&p) {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(e) => e.to_string().replacen(&p.display().to_string(), "s.toml", 1),
    }
}
