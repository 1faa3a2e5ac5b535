use super::*;
use crate::color::Rgb;

fn info(part: u32, parts: u32, grid: TileGrid) -> PartInfo {
    PartInfo {
        scene: "scène.toml".into(),
        scene_hash: "ab".repeat(32),
        settings: "Settings { spp: 4, max_depth: 8 }; packets true".into(),
        camera: String::new(),
        width: grid.width,
        height: grid.height,
        tile_size: grid.size,
        part,
        parts,
        version: "0.1.0".into(),
        backend: "bvh".into(),
        done: grid.part_tiles(part, parts),
    }
}

/// A film whose every pixel is distinct, with values whose bits matter (a negative
/// zero, a subnormal, a NaN payload).
fn film(width: u32, height: u32) -> Film {
    let mut f = Film::new(width, height);
    for (i, p) in f.pixels.iter_mut().enumerate() {
        *p = Rgb::new(i as f32 * 0.37, -(i as f32), f32::from_bits(i as u32 + 1));
    }
    f.pixels[0] = Rgb::new(-0.0, f32::MIN_POSITIVE / 4.0, f32::from_bits(0x7FC0_1234));
    f
}

fn bits(f: &Film) -> Vec<[u32; 3]> {
    f.pixels().iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect()
}

#[test]
fn tiles_cover_the_image_once_in_scanline_order() {
    let grid = TileGrid::new(37, 20, 16);
    assert_eq!(grid.len(), 3 * 2);
    assert_eq!(grid.tile(2), Tile { x0: 32, y0: 0, x1: 37, y1: 16 });
    assert_eq!(grid.tile(5), Tile { x0: 32, y0: 16, x1: 37, y1: 20 });
    let area: u32 = grid.tiles().iter().map(|t| (t.x1 - t.x0) * (t.y1 - t.y0)).sum();
    assert_eq!(area, 37 * 20);
    assert_eq!(TileGrid::new(0, 5, 16).len(), 0);
}

#[test]
fn parts_are_dealt_along_the_z_order_curve() {
    assert_eq!(morton(0, 0), 0);
    assert_eq!(morton(1, 0), 1);
    assert_eq!(morton(0, 1), 2);
    assert_eq!(morton(2, 0), 4);
    assert_eq!(morton(3, 5), 0b10_0111);
    assert_eq!(morton(u32::MAX, 0), 0x5555_5555_5555_5555);
    // A 4×4 grid in 4 parts: each part one tile of every 2×2 patch, a lattice.
    let grid = TileGrid::new(64, 64, 16);
    let tiles_of = |k| -> Vec<usize> { (0..16).filter(|&i| grid.part_tiles(k, 4)[i]).collect() };
    assert_eq!(tiles_of(0), [0, 2, 8, 10]);
    assert_eq!(tiles_of(1), [1, 3, 9, 11]);
    assert_eq!(tiles_of(3), [5, 7, 13, 15]);
}

#[test]
fn parts_cover_the_tiles_once_and_evenly() {
    for (width, height, n) in [(100, 70, 3), (1024, 1024, 16), (1920, 1080, 7), (16, 16, 5)] {
        let grid = TileGrid::new(width, height, 16);
        let masks: Vec<Vec<bool>> = (0..n).map(|k| grid.part_tiles(k, n)).collect();
        for i in 0..grid.len() {
            assert_eq!(masks.iter().filter(|m| m[i]).count(), 1, "{width}×{height}, tile {i}");
        }
        let counts: Vec<usize> = masks.iter().map(|m| m.iter().filter(|b| **b).count()).collect();
        let (least, most) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
        assert!(most - least <= 1, "{width}×{height} in {n}: {counts:?}");
    }
    // Scanline dealing would give part 0 of 16 whole columns of a 64-tile-wide grid;
    // along the curve, each of its 256 tiles is in another 4×4 patch.
    let grid = TileGrid::new(1024, 1024, 16);
    let part = grid.part_tiles(0, 16);
    let columns: std::collections::BTreeSet<usize> = (0..grid.len()).filter(|&i| part[i]).map(|i| i % 64).collect();
    assert_eq!(columns.len(), 16, "every 4th column");
    let patches: std::collections::BTreeSet<(usize, usize)> =
        (0..grid.len()).filter(|&i| part[i]).map(|i| (i % 64 / 4, i / 64 / 4)).collect();
    assert_eq!(patches.len(), 256);
}

#[test]
fn tile_masks_round_trip_through_hex() {
    for len in [0usize, 1, 3, 4, 5, 17] {
        let mask: Vec<bool> = (0..len).map(|i| i % 3 != 1).collect();
        let hex = mask_to_hex(&mask);
        assert_eq!(hex.len(), len.div_ceil(4));
        assert_eq!(mask_from_hex(&hex, len).unwrap(), mask);
    }
    assert_eq!(mask_to_hex(&[true, false, false, true, true]), "98");
    assert_eq!(mask_from_hex("98", 6).unwrap(), [true, false, false, true, true, false]);
    assert_eq!(mask_from_hex("99", 6).unwrap_err(), "'snell.tiles' names tiles past the last");
    assert_eq!(mask_from_hex("9", 6).unwrap_err(), "'snell.tiles' has 1 digits for 6 tiles");
    assert_eq!(mask_from_hex("9g", 6).unwrap_err(), "'snell.tiles' has a 'g', not a hex digit");
}

#[test]
fn a_part_file_keeps_its_tiles_bits_and_description() {
    let dir = tempfile::tempdir().unwrap();
    let grid = TileGrid::new(40, 24, 8);
    let full = film(40, 24);
    let info = info(1, 3, grid);
    let path = dir.path().join("p1.exr");
    write_part(&full, &info, &path).unwrap();
    let again = dir.path().join("again.exr");
    write_part(&full, &info, &again).unwrap();
    assert!(std::fs::read(&path).unwrap() == std::fs::read(&again).unwrap(), "the same part is the same bytes");
    let (back, read) = read_part(&path).unwrap();
    assert_eq!(read, PartInfo { scene: "sc\\u{e8}ne.toml".into(), ..info.clone() });
    let mut expected = Film::new(40, 24);
    copy_tiles(&mut expected, &full, &grid, &info.done);
    assert_eq!(bits(&back), bits(&expected), "the part's tiles exactly, zero elsewhere");
    assert!(bits(&back).iter().any(|b| b[2] == 0x7FC0_1234 || b[0] != 0), "part 1 holds pixels");
}

#[test]
fn merged_parts_are_the_image_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let grid = TileGrid::new(53, 30, 16);
    let full = film(53, 30);
    let mut parts = Vec::new();
    for k in [2, 0, 3, 1] {
        let path = dir.path().join(format!("p{k}.exr"));
        write_part(&full, &info(k, 4, grid), &path).unwrap();
        let (f, i) = read_part(&path).unwrap();
        parts.push((path, f, i));
    }
    assert_eq!(bits(&merge(&parts).unwrap()), bits(&full));
}

#[test]
fn merge_names_the_part_that_does_not_fit() {
    let grid = TileGrid::new(32, 32, 16);
    let f = Film::new(32, 32);
    let part = |name: &str, i: PartInfo| (PathBuf::from(name), f.clone(), i);
    let err = |parts: &[(PathBuf, Film, PartInfo)]| merge(parts).unwrap_err().to_string();
    let other_scene = PartInfo { scene_hash: "cd".repeat(32), ..info(1, 2, grid) };
    assert_eq!(
        err(&[part("a.exr", info(0, 2, grid)), part("b.exr", other_scene)]),
        format!(
            "b.exr: part 1/2 does not match a.exr: scene content is '{}', not '{}'",
            "cd".repeat(32),
            "ab".repeat(32)
        )
    );
    let other_spp = PartInfo { settings: "Settings { spp: 9, max_depth: 8 }; packets true".into(), ..info(1, 2, grid) };
    assert_eq!(
        err(&[part("a.exr", info(0, 2, grid)), part("b.exr", other_spp)]),
        "b.exr: part 1/2 does not match a.exr: a setting is 'spp: 9', not 'spp: 4'"
    );
    let fewer = PartInfo { settings: "Settings { spp: 4, max_depth: 8 }".into(), ..info(1, 2, grid) };
    assert_eq!(
        err(&[part("a.exr", info(0, 2, grid)), part("b.exr", fewer)]),
        "b.exr: part 1/2 does not match a.exr: a setting is '', not 'packets true'"
    );
    assert_eq!(
        err(&[part("a.exr", info(0, 2, grid)), part("b.exr", info(1, 3, grid))]),
        "b.exr: part 1/3 does not match a.exr: part count is '3', not '2'"
    );
    assert_eq!(
        err(&[part("a.exr", info(0, 2, grid)), part("c.exr", info(0, 2, grid))]),
        "c.exr: part 0/2 is given twice (also a.exr)"
    );
    assert_eq!(err(&[part("a.exr", info(1, 4, grid))]), "merge: parts 0, 2, 3 of 4 missing (of the scene in a.exr)");
    let mut cut = info(1, 2, grid);
    cut.done = vec![false; 4];
    assert_eq!(
        err(&[part("a.exr", info(0, 2, grid)), part("b.partial.exr", cut)]),
        "b.partial.exr: part 1/2 is incomplete: 0 of its 2 tiles (resume it with --resume)"
    );
    assert_eq!(merge(&[]).unwrap_err().to_string(), "merge: no part files given");
}

#[test]
fn files_that_are_not_parts_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.exr");
    Film::new(4, 4).write(&plain).unwrap();
    let e = read_part(&plain).unwrap_err().to_string();
    assert!(e.contains("plain.exr") && e.contains("no 'snell.format' attribute: not a snell part file"), "{e}");
    std::fs::write(dir.path().join("junk.exr"), b"junk").unwrap();
    let e = read_part(&dir.path().join("junk.exr")).unwrap_err().to_string();
    assert!(e.contains("junk.exr") && e.contains("cannot read the EXR image"), "{e}");
    let grid = TileGrid::new(4, 4, 16);
    let e = write_part(&Film::new(4, 4), &info(0, 1, grid), &dir.path().join("p.png")).unwrap_err().to_string();
    assert!(e.contains("a part file is an OpenEXR image"), "{e}");
}

#[test]
fn descriptions_out_of_range_are_refused() {
    let grid = TileGrid::new(32, 16, 16);
    let attrs: HashMap<&str, String> = info(0, 2, grid).attributes().into_iter().collect();
    let with = |key: &'static str, value: &str| {
        let mut a = attrs.clone();
        a.insert(key, value.to_string());
        PartInfo::from_attributes(&|n| a.get(n).cloned())
    };
    assert_eq!(with("snell.part", "2/2").unwrap_err(), "part 2/2 with 16-pixel tiles is not a valid part");
    assert_eq!(with("snell.part", "0/0").unwrap_err(), "part 0/0 with 16-pixel tiles is not a valid part");
    assert_eq!(with("snell.size", "32by16").unwrap_err(), "'snell.size' is '32by16', not two numbers");
    assert_eq!(
        with("snell.format", "snell-part-9").unwrap_err(),
        "part file format 'snell-part-9', this snell reads 'snell-part-2'"
    );
    assert!(with("snell.part", "1/2").is_ok());
}
