//! Renders in parts: the parts of an image, each rendered alone (some tiles only),
//! put together are the image one render gives, bit for bit, whatever the backend,
//! transport, thread count and part count; and checkpoints hand over what is done.

use std::path::Path;
use std::sync::{Arc, Mutex};

use snell::film::Film;
use snell::film::parts::{self, TileGrid};
use snell::integrator::Checkpoint;
use snell::scene::builtin;
use snell::scene::settings::{Backend, SpectralMode};
use snell::{RenderOptions, Scene};

fn bits(f: &Film) -> Vec<[u32; 3]> {
    f.pixels().iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect()
}

fn backends() -> Vec<Backend> {
    let mut b = vec![Backend::Bvh];
    if Backend::default_for_build() == Backend::Embree {
        b.push(Backend::Embree);
    }
    b
}

/// The image of `scene` from `n` parts, each rendered alone on `threads` threads.
fn from_parts(scene: &Scene, n: u32, threads: usize) -> Film {
    let mut scene = scene.clone();
    scene.settings.threads = threads;
    let grid = TileGrid::new(scene.settings.width, scene.settings.height, RenderOptions::default().tile_size);
    let mut image = Film::new(grid.width, grid.height);
    for k in 0..n {
        let tiles = grid.part_tiles(k, n);
        let options = RenderOptions { tiles: Some(tiles.clone().into()), ..RenderOptions::default() };
        let part = snell::render(&scene, &options).unwrap();
        assert!(part.is_complete());
        assert_eq!(part.rendered, tiles, "part {k}/{n} rendered its tiles and no other");
        assert_eq!(part.stats.tiles_total, tiles.iter().filter(|t| **t).count() as u64);
        parts::copy_tiles(&mut image, &part.film, &grid, &tiles);
    }
    image
}

fn check_parts(scene: &Scene, what: &str) {
    for backend in backends() {
        let mut scene = scene.clone();
        scene.settings.accel = Some(backend);
        scene.settings.threads = 2;
        let whole = snell::render(&scene, &RenderOptions::default()).unwrap();
        assert!(whole.rendered.iter().all(|t| *t));
        let expected = bits(&whole.film);
        assert!(expected.iter().any(|p| *p != [0; 3]), "{what}: the image is not black");
        for (n, threads) in [(1, 1), (3, 1), (4, 2), (7, 2)] {
            let merged = from_parts(&scene, n, threads);
            assert!(bits(&merged) == expected, "{what}, {backend:?}: {n} parts on {threads} threads differ");
        }
    }
}

#[test]
fn parts_put_together_are_the_image_rgb() {
    let mut scene = builtin::showcase();
    (scene.settings.width, scene.settings.height, scene.settings.spp) = (72, 40, 4);
    check_parts(&scene, "showcase, RGB");
}

#[test]
fn parts_put_together_are_the_image_spectral() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dispersive-sphere.toml");
    let mut scene = crate::util::load(&path).unwrap();
    (scene.settings.width, scene.settings.height, scene.settings.spp) = (48, 36, 4);
    scene.settings.spectral = SpectralMode::Wavelengths(8);
    check_parts(&scene, "dispersive sphere, 8 wavelengths");
}

#[test]
fn parts_put_together_are_the_image_with_area_lights() {
    let mut scene = builtin::showcase_area();
    (scene.settings.width, scene.settings.height, scene.settings.spp) = (48, 32, 4);
    check_parts(&scene, "showcase-area");
}

/// Checkpoints kept by a test: each image with its tiles done.
type Saves = Arc<Mutex<Vec<(Film, Vec<bool>)>>>;

#[test]
fn checkpoints_hold_the_tiles_done() {
    let mut scene = builtin::showcase();
    (scene.settings.width, scene.settings.height, scene.settings.spp, scene.settings.threads) = (64, 48, 1, 2);
    let seen: Saves = Arc::default();
    let keep = Arc::clone(&seen);
    let checkpoint = Checkpoint {
        every: std::time::Duration::ZERO,
        save: Arc::new(move |film: &Film, done: &[bool]| keep.lock().unwrap().push((film.clone(), done.to_vec()))),
    };
    let render =
        snell::render(&scene, &RenderOptions { checkpoint: Some(checkpoint), ..RenderOptions::default() }).unwrap();
    let seen = seen.lock().unwrap();
    let grid = TileGrid::new(64, 48, 16);
    // Every finished tile is due a checkpoint at a zero interval: 12 tiles, 12 saves,
    // each holding one tile more, whose pixels are final.
    assert_eq!(seen.len(), grid.len());
    let mut counts: Vec<usize> = seen.iter().map(|(_, d)| d.iter().filter(|b| **b).count()).collect();
    counts.sort_unstable();
    assert_eq!(counts, (1..=grid.len()).collect::<Vec<_>>());
    for (film, done) in seen.iter() {
        let mut expected = Film::new(64, 48);
        parts::copy_tiles(&mut expected, &render.film, &grid, done);
        let mut held = Film::new(64, 48);
        parts::copy_tiles(&mut held, film, &grid, done);
        assert!(bits(&held) == bits(&expected));
    }
}

#[test]
fn a_render_of_no_tiles_renders_none() {
    let mut scene = builtin::showcase();
    (scene.settings.width, scene.settings.height) = (40, 20);
    let none = RenderOptions { tiles: Some(vec![false; 6].into()), ..RenderOptions::default() };
    let r = snell::render(&scene, &none).unwrap();
    assert!(r.is_complete());
    assert_eq!((r.stats.tiles_done, r.stats.tiles_total), (0, 0));
    assert!(r.film.pixels().iter().all(|p| p.x == 0.0 && p.y == 0.0 && p.z == 0.0));
}
