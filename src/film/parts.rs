//! An image rendered in parts, and the files that carry them: a render farm's tasks
//! each render a part, and [`merge`] puts the parts together, bit for bit the image
//! one machine would have rendered.
//!
//! * **Tiles.** The image is cut into square tiles in scanline order ([`TileGrid`]).
//!   The tiles are dealt to the N parts like cards, in the order of a Z-order (Morton)
//!   curve over the grid ([`TileGrid::part_tiles`]): every run of N tiles along the
//!   curve is a compact patch, and each part gets one tile of each, so every part
//!   samples every region of the image evenly and the parts cost about the same (a sky
//!   does not make one part fast while the glass in another runs for an hour). With N
//!   a power of two each part is a regular lattice of tiles. Dealing in scanline order
//!   instead gives a part whole columns of tiles when N divides the grid's width, and
//!   on the glass dragon its slowest of 16 parts took 1.28 times the mean.
//! * **Part files** are OpenEXR images of the whole frame, linear 32-bit float RGB,
//!   holding the pixels of the tiles they list and zero elsewhere (run-length coded in
//!   64-pixel EXR tiles, so the empty tiles take next to nothing), described by
//!   `snell.*=value` lines in the header's `snell` text attribute ([`PartInfo`]): the
//!   scene's content hash, the settings that decide the pixels, the camera, the image
//!   and tile size, the part and part count, the version and backend, and the tiles
//!   held. The same file is a render's checkpoint (`.partial.exr`): a part with tiles
//!   still missing, which a resumed render completes.
//! * **Merging** checks that the files agree on everything but the part and names the
//!   first that does not, the parts that are missing, and those incomplete.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::{Film, output};
use crate::{Error, Result};

/// A rectangle of pixels, `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

/// The tiles of a `width`×`height` image, `size` pixels square (smaller at the right
/// and bottom edges), numbered in scanline order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileGrid {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Tile edge in pixels (at least 1).
    pub size: u32,
}

impl TileGrid {
    /// The grid of a `width`×`height` image in `size`-pixel tiles (a size of 0 counts
    /// as 1).
    #[must_use]
    pub fn new(width: u32, height: u32, size: u32) -> Self {
        TileGrid { width, height, size: size.max(1) }
    }

    fn columns(&self) -> usize {
        self.width.div_ceil(self.size) as usize
    }

    /// How many tiles there are.
    #[must_use]
    pub fn len(&self) -> usize {
        self.columns() * self.height.div_ceil(self.size) as usize
    }

    /// True for an image without pixels.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Tile `i` (in scanline order; `i` < [`TileGrid::len`]).
    #[must_use]
    pub fn tile(&self, i: usize) -> Tile {
        let columns = self.columns().max(1);
        let (x0, y0) = ((i % columns) as u32 * self.size, (i / columns) as u32 * self.size);
        Tile { x0, y0, x1: (x0 + self.size).min(self.width), y1: (y0 + self.size).min(self.height) }
    }

    /// All tiles, in scanline order.
    #[must_use]
    pub fn tiles(&self) -> Vec<Tile> {
        (0..self.len()).map(|i| self.tile(i)).collect()
    }

    /// Which tiles part `k` of `n` renders: the tiles whose place along the grid's
    /// Z-order curve is `k` mod `n` (the module's notes say why).
    #[must_use]
    pub fn part_tiles(&self, k: u32, n: u32) -> Vec<bool> {
        let n = n.max(1) as usize;
        let columns = self.columns().max(1);
        let mut order: Vec<(u64, usize)> =
            (0..self.len()).map(|i| (morton((i % columns) as u32, (i / columns) as u32), i)).collect();
        order.sort_unstable();
        let mut mask = vec![false; self.len()];
        for (place, (_, i)) in order.iter().enumerate() {
            mask[*i] = place % n == k as usize;
        }
        mask
    }
}

/// The Z-order (Morton) code of tile column `x`, row `y`: their bits interleaved, `x`'s
/// in the even places.
fn morton(x: u32, y: u32) -> u64 {
    let spread = |v: u32| {
        let mut v = u64::from(v);
        v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    };
    spread(x) | (spread(y) << 1)
}

/// What a part file says of itself: everything [`merge`] compares, and the tiles it
/// holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartInfo {
    /// The scene as the user named it (for messages only).
    pub scene: String,
    /// SHA-256 over the scene file and every file it loaded, hex
    /// ([`crate::files::content_hash`]).
    pub scene_hash: String,
    /// The settings that decide the pixels, one line (threads and memory limits, which
    /// do not, are left out).
    pub settings: String,
    /// The camera rendered (a name, or empty for the scene's default).
    pub camera: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Tile edge in pixels.
    pub tile_size: u32,
    /// This part, 0-based.
    pub part: u32,
    /// How many parts the image is cut into.
    pub parts: u32,
    /// The version of snell that rendered it.
    pub version: String,
    /// The intersection backend that answered the rays.
    pub backend: String,
    /// The tiles of the grid this file holds.
    pub done: Vec<bool>,
}

impl PartInfo {
    /// The image's tile grid.
    #[must_use]
    pub fn grid(&self) -> TileGrid {
        TileGrid::new(self.width, self.height, self.tile_size)
    }

    /// The tiles this part renders when it is complete.
    #[must_use]
    pub fn wanted(&self) -> Vec<bool> {
        self.grid().part_tiles(self.part, self.parts)
    }

    /// True when the file holds every tile of its part.
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.wanted().iter().zip(&self.done).all(|(w, d)| !w || *d)
    }

    /// (tiles held, tiles of the part).
    #[must_use]
    pub fn progress(&self) -> (usize, usize) {
        let wanted = self.wanted();
        (wanted.iter().zip(&self.done).filter(|(w, d)| **w && **d).count(), wanted.iter().filter(|w| **w).count())
    }

    /// The first thing on which `self` and `other` differ such that their tiles do not
    /// belong to one image (anything but the part and the tiles held): the name of the
    /// field and both values.
    #[must_use]
    pub fn mismatch(&self, other: &PartInfo) -> Option<(&'static str, String, String)> {
        let fields: [(&'static str, String, String); 7] = [
            ("scene content", self.scene_hash.clone(), other.scene_hash.clone()),
            ("size", format!("{}×{}", self.width, self.height), format!("{}×{}", other.width, other.height)),
            ("tile size", self.tile_size.to_string(), other.tile_size.to_string()),
            ("part count", self.parts.to_string(), other.parts.to_string()),
            ("camera", self.camera.clone(), other.camera.clone()),
            ("version", self.version.clone(), other.version.clone()),
            ("backend", self.backend.clone(), other.backend.clone()),
        ];
        if let Some(differ) = fields.iter().find(|(_, a, b)| a != b) {
            return Some(differ.clone());
        }
        // The settings line is items between commas, semicolons and braces: the first
        // that differs.
        let items = |s: &str| {
            let items = s.split([',', ';', '{', '}']).map(str::trim).filter(|i| !i.is_empty());
            items.map(str::to_string).collect::<Vec<_>>()
        };
        let (ours, theirs) = (items(&self.settings), items(&other.settings));
        let differ = (0..ours.len().max(theirs.len())).find(|&i| ours.get(i) != theirs.get(i))?;
        let item = |v: &[String]| v.get(differ).cloned().unwrap_or_default();
        Some(("a setting", item(&ours), item(&theirs)))
    }

    fn attributes(&self) -> Vec<(&'static str, String)> {
        vec![
            ("snell.format", FORMAT.to_string()),
            ("snell.scene", ascii(&self.scene)),
            ("snell.scene_hash", self.scene_hash.clone()),
            ("snell.settings", ascii(&self.settings)),
            ("snell.camera", ascii(&self.camera)),
            ("snell.size", format!("{}x{}", self.width, self.height)),
            ("snell.tile_size", self.tile_size.to_string()),
            ("snell.part", format!("{}/{}", self.part, self.parts)),
            ("snell.version", ascii(&self.version)),
            ("snell.backend", ascii(&self.backend)),
            ("snell.tiles", mask_to_hex(&self.done)),
        ]
    }

    fn from_attributes(get: &dyn Fn(&str) -> Option<String>) -> std::result::Result<PartInfo, String> {
        let field = |name: &str| get(name).ok_or_else(|| format!("no '{name}' attribute: not a snell part file"));
        let format = field("snell.format")?;
        if format != FORMAT {
            return Err(format!("part file format '{format}', this snell reads '{FORMAT}'"));
        }
        let pair = |name: &str, sep: char| -> std::result::Result<(u32, u32), String> {
            let v = field(name)?;
            let bad = || format!("'{name}' is '{v}', not two numbers");
            let (a, b) = v.split_once(sep).ok_or_else(bad)?;
            Ok((a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?))
        };
        let (width, height) = pair("snell.size", 'x')?;
        let (part, parts) = pair("snell.part", '/')?;
        let tile_size: u32 = field("snell.tile_size")?.parse().map_err(|_| "'snell.tile_size' is not a number")?;
        if tile_size == 0 || parts == 0 || part >= parts {
            return Err(format!("part {part}/{parts} with {tile_size}-pixel tiles is not a valid part"));
        }
        let grid = TileGrid::new(width, height, tile_size);
        let done = mask_from_hex(&field("snell.tiles")?, grid.len())?;
        Ok(PartInfo {
            scene: field("snell.scene")?,
            scene_hash: field("snell.scene_hash")?,
            settings: field("snell.settings")?,
            camera: field("snell.camera")?,
            width,
            height,
            tile_size,
            part,
            parts,
            version: field("snell.version")?,
            backend: field("snell.backend")?,
            done,
        })
    }
}

/// The EXR header attribute (text) that describes a part: `key=value` lines.
const ATTRIBUTE: &str = "snell";

/// The part-file format this snell writes and reads.
const FORMAT: &str = "snell-part-2";

/// `s` with every character outside printable ASCII escaped (EXR text attributes are
/// bytes; these stay readable by any tool).
fn ascii(s: &str) -> String {
    s.chars()
        .map(|c| if c == ' ' || c.is_ascii_graphic() { c.to_string() } else { c.escape_unicode().to_string() })
        .collect()
}

/// A tile mask as hex digits, four tiles each, first tile in the high bit.
fn mask_to_hex(mask: &[bool]) -> String {
    mask.chunks(4)
        .map(|c| {
            let v = c.iter().enumerate().fold(0u32, |v, (i, b)| v | (u32::from(*b) << (3 - i)));
            char::from_digit(v, 16).unwrap_or('0')
        })
        .collect()
}

fn mask_from_hex(hex: &str, tiles: usize) -> std::result::Result<Vec<bool>, String> {
    if hex.len() != tiles.div_ceil(4) {
        return Err(format!("'snell.tiles' has {} digits for {tiles} tiles", hex.len()));
    }
    let mut mask = Vec::with_capacity(tiles);
    for c in hex.chars() {
        let v = c.to_digit(16).ok_or_else(|| format!("'snell.tiles' has a '{c}', not a hex digit"))?;
        mask.extend((0..4).map(|i| v >> (3 - i) & 1 == 1));
    }
    if mask[tiles..].iter().any(|b| *b) {
        return Err("'snell.tiles' names tiles past the last".into());
    }
    mask.truncate(tiles);
    Ok(mask)
}

/// Writes `film`'s pixels of the tiles `info.done` lists (zero elsewhere) to `path`
/// as a part file, atomically.
///
/// # Errors
/// [`Error::Invalid`] when `info` does not describe `film` or `path` is not `.exr`;
/// [`Error::Io`] when writing fails.
pub fn write_part(film: &Film, info: &PartInfo, path: &Path) -> Result<()> {
    if super::ImageFormat::from_path(path)? != super::ImageFormat::Exr {
        return Err(Error::Invalid(format!("{}: a part file is an OpenEXR image (.exr)", path.display())));
    }
    let grid = info.grid();
    if (film.width(), film.height()) != (info.width, info.height) || info.done.len() != grid.len() {
        return Err(Error::Invalid(format!("{}: the part's description does not fit its image", path.display())));
    }
    let mut held = Film::new(info.width, info.height);
    copy_tiles(&mut held, film, &grid, &info.done);
    // One attribute of `key=value` lines: the header's attributes are a hash map, whose
    // order would change the file's bytes from one run to the next.
    let lines: String = info.attributes().iter().map(|(k, v)| format!("{k}={v}\n")).collect();
    output::write_atomic(path, |w| output::write_exr_with(&held, &[(ATTRIBUTE, &lines)], path, w))
}

/// Reads a part file: its image and what it says of itself.
///
/// # Errors
/// [`Error::Load`] naming the file when it cannot be read, is not an EXR image, or is
/// not a part file snell wrote (a missing or malformed `snell.*` attribute, named).
pub fn read_part(path: &Path) -> Result<(Film, PartInfo)> {
    let bytes = crate::files::read(path).map_err(|e| Error::load(path, e.to_string()))?;
    let (film, text) = super::input::decode_exr(&bytes).map_err(|m| Error::load(path, m))?;
    let lines = text.get(ATTRIBUTE).map(String::as_str).unwrap_or_default();
    let attributes: HashMap<&str, &str> = lines.lines().filter_map(|l| l.split_once('=')).collect();
    let info = PartInfo::from_attributes(&|name| attributes.get(name).map(|v| (*v).to_string()))
        .map_err(|m| Error::load(path, m))?;
    if (film.width(), film.height()) != (info.width, info.height) {
        let m = format!(
            "the image is {}×{} but its header says {}×{}",
            film.width(),
            film.height(),
            info.width,
            info.height
        );
        return Err(Error::load(path, m));
    }
    Ok((film, info))
}

/// Copies the pixels of the tiles `mask` marks from `from` into `into` (two films of
/// `grid`'s size).
pub fn copy_tiles(into: &mut Film, from: &Film, grid: &TileGrid, mask: &[bool]) {
    let width = grid.width as usize;
    for i in (0..grid.len()).filter(|&i| mask.get(i).copied().unwrap_or(false)) {
        let t = grid.tile(i);
        for y in t.y0..t.y1 {
            let row = y as usize * width;
            let range = row + t.x0 as usize..row + t.x1 as usize;
            into.pixels[range.clone()].copy_from_slice(&from.pixels[range]);
        }
    }
}

/// Puts the parts together: the image, when `parts` (each a file's path, image and
/// description) are exactly the N parts of one image, each complete and present once.
///
/// # Errors
/// As [`Merge::add`] and [`Merge::finish`].
pub fn merge(parts: &[(PathBuf, Film, PartInfo)]) -> Result<Film> {
    let mut merge = Merge::default();
    for (path, film, info) in parts {
        merge.add(path, film, info)?;
    }
    merge.finish()
}

/// Parts put together one at a time, so that only the image and one part are in
/// memory however many parts there are.
#[derive(Debug, Default)]
pub struct Merge {
    /// The first part's file and description, and the image so far.
    first: Option<(PathBuf, PartInfo, Film)>,
    /// Which file gave each part.
    seen: Vec<Option<PathBuf>>,
}

impl Merge {
    /// Adds the part in `path` (its image and description).
    ///
    /// # Errors
    /// [`Error::Invalid`], naming the file: a part that does not match the first (and on
    /// what), a part given twice, or an incomplete part (tiles held of tiles wanted).
    pub fn add(&mut self, path: &Path, film: &Film, info: &PartInfo) -> Result<()> {
        let (first_path, first, image) =
            self.first.get_or_insert_with(|| (path.to_path_buf(), info.clone(), Film::new(info.width, info.height)));
        let name = format!("{}: part {}/{}", path.display(), info.part, info.parts);
        if let Some((what, theirs, ours)) = first.mismatch(info) {
            let first = first_path.display();
            return Err(Error::Invalid(format!("{name} does not match {first}: {what} is '{ours}', not '{theirs}'")));
        }
        self.seen.resize(first.parts as usize, None);
        if let Some(other) = &self.seen[info.part as usize] {
            return Err(Error::Invalid(format!("{name} is given twice (also {})", other.display())));
        }
        if !info.is_complete() {
            let (held, wanted) = info.progress();
            return Err(Error::Invalid(format!(
                "{name} is incomplete: {held} of its {wanted} tiles (resume it with --resume)"
            )));
        }
        copy_tiles(image, film, &first.grid(), &info.wanted());
        self.seen[info.part as usize] = Some(path.to_path_buf());
        Ok(())
    }

    /// The image, once every part is in.
    ///
    /// # Errors
    /// [`Error::Invalid`]: no part given, or the parts missing (by number).
    pub fn finish(self) -> Result<Film> {
        let Some((first_path, first, image)) = self.first else {
            return Err(Error::Invalid("merge: no part files given".into()));
        };
        let missing: Vec<String> =
            self.seen.iter().enumerate().filter(|(_, p)| p.is_none()).map(|(k, _)| k.to_string()).collect();
        if !missing.is_empty() {
            return Err(Error::Invalid(format!(
                "merge: part{} {} of {} missing (of the scene in {})",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", "),
                first.parts,
                first_path.display()
            )));
        }
        Ok(image)
    }
}

#[cfg(test)]
#[path = "parts_tests.rs"]
mod tests;
