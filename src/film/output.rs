//! Image files: PNG (8-bit sRGB, clamped) and OpenEXR (linear 32-bit float RGB),
//! written atomically: into a temporary file in the destination's folder, synced, then
//! renamed over the destination, so a reader never sees a half-written image and a
//! failed write leaves nothing behind.
//!
//! The temporary file is `.NAME.tmp-PID-N` beside `NAME`. It is removed when the write
//! fails (also by a panic), when [`abandon_writes`] is called (the CLI's second Ctrl-C),
//! and, for a process that was killed, by the next write to the same output
//! ([`write_atomic`]). [`check_writable`] makes and removes one before a render, so an
//! output that cannot be written is found before the work, not after it.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use image::ImageEncoder;
use image::codecs::png::PngEncoder;

use super::Film;
use crate::files::{self, ReadError};
use crate::{Error, Result};

/// How long a temporary file of a process that no longer exists must have gone
/// unmodified before a write removes it: the process ID is only known on this machine
/// and in this PID namespace, and a live writer elsewhere (a container sharing the
/// folder, another host over NFS) keeps its file's modification time fresh.
pub const STALE_AFTER: Duration = Duration::from_secs(60);

/// The temporary files this process is writing, for [`abandon_writes`].
static IN_PROGRESS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn in_progress() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    IN_PROGRESS.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes the temporary files of the writes in progress in this process, which then
/// fail. For a handler that is about to exit (a second Ctrl-C during a write): a write
/// that is already renaming its file finishes first, so the output is whole or untouched.
/// A write stuck in a file-system call for over a second (a hung network mount) is left
/// alone rather than keeping the caller from exiting; the next write cleans up after it.
pub fn abandon_writes() {
    use std::sync::TryLockError;
    for _ in 0..100 {
        let mut registry = match IN_PROGRESS.try_lock() {
            Ok(r) => r,
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => {
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
        };
        for tmp in registry.drain(..) {
            let _ = fs::remove_file(tmp);
        }
        return;
    }
}

/// A temporary file beside the output, removed when dropped unless renamed.
struct Temporary {
    path: PathBuf,
}

/// The N of the next temporary file's name.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Names [`Temporary::create`] tries before it gives up on a folder whose every name it
/// tried is taken.
const NAME_TRIES: u32 = 1000;

impl Temporary {
    /// Creates `.NAME.tmp-PID-N` in `dir`; registered for [`abandon_writes`]. A name
    /// that is taken (left by a dead process that had this one's PID, or by anything
    /// else) is skipped for the next N.
    fn create(dir: &Path, name: &str) -> std::io::Result<(Temporary, File)> {
        let mut registry = in_progress();
        for _ in 0..NAME_TRIES {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    registry.push(path.clone());
                    return Ok((Temporary { path }, file));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(e),
            }
        }
        Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{NAME_TRIES} temporary names .{name}.tmp-{}-N in a row are taken", std::process::id()),
        ))
    }

    /// Renames the file to `to`, unless [`abandon_writes`] removed it first.
    fn persist(self, to: &Path) -> std::io::Result<()> {
        let mut registry = in_progress();
        let Some(at) = registry.iter().position(|p| *p == self.path) else {
            return Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "the write was abandoned"));
        };
        fs::rename(&self.path, to)?;
        registry.swap_remove(at);
        drop(registry);
        std::mem::forget(self);
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut registry = in_progress();
        if let Some(at) = registry.iter().position(|p| *p == self.path) {
            registry.swap_remove(at);
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Where a write to an output path goes.
struct Destination {
    /// The file to replace: the path, or where its symbolic link points.
    file: PathBuf,
    /// Its folder.
    dir: PathBuf,
    /// Its file name, for the temporary file's.
    name: String,
}

impl Destination {
    /// Resolves `path` (following a symbolic link, so that the link is kept and its
    /// target replaced) and checks what a write needs: a folder that exists, and no
    /// folder, FIFO or device at the path. Removes stale temporary files beside it.
    fn of(path: &Path) -> Result<Destination> {
        let io = |error| Error::Io { path: path.to_path_buf(), error };
        let other = |message: String| io(std::io::Error::other(message));
        let mut file = path.to_path_buf();
        if fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            file = match fs::canonicalize(path) {
                Ok(target) => target,
                // A dangling link: write where it points.
                Err(_) => match fs::read_link(path) {
                    Ok(target) => path.parent().map_or(target.clone(), |d| d.join(&target)),
                    Err(e) => return Err(io(e)),
                },
            };
        }
        let name = match file.file_name() {
            Some(n) => n.to_string_lossy().into_owned(),
            None => return Err(Error::Invalid(format!("{}: not a file name", path.display()))),
        };
        let dir = match file.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        match fs::metadata(&dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(other(format!("{} is not a folder", dir.display()))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(other(format!("folder {} does not exist", dir.display())));
            }
            Err(e) => return Err(io(e)),
        }
        if let Err(e @ ReadError::NotRegular(_)) = files::check_regular(&file) {
            return Err(other(e.to_string()));
        }
        remove_stale_temporaries(&dir, &name);
        Ok(Destination { file, dir, name })
    }
}

/// The process ID in the rest of a temporary file's name after `.NAME.tmp-`, when that
/// rest is exactly `PID-N` (decimal, no sign, no leading zero, PID > 0).
fn temporary_pid(rest: &str) -> Option<u32> {
    let (pid, n) = rest.split_once('-')?;
    let pid: u32 = pid.parse().ok().filter(|p: &u32| *p > 0 && p.to_string() == pid)?;
    n.parse::<u64>().ok().filter(|v| v.to_string() == n)?;
    Some(pid)
}

/// Removes the temporary files beside `dir/name` that a killed process left: exactly
/// `.NAME.tmp-PID-N`, a regular file, PID not this process and not in `/proc`, and
/// unmodified for [`STALE_AFTER`]. Without `/proc` (not Linux) nothing is removed.
fn remove_stale_temporaries(dir: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else { return };
    let prefix = format!(".{name}.tmp-");
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(pid) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)).and_then(temporary_pid) else {
            continue;
        };
        if pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        // `DirEntry::metadata` does not follow symbolic links: only our own kind of file.
        let Ok(meta) = entry.metadata() else { continue };
        let idle = meta.modified().ok().and_then(|t| t.elapsed().ok());
        if meta.is_file() && idle.is_some_and(|d| d >= STALE_AFTER) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// Checks, before a render, that `path` can be written: its folder exists and takes a
/// temporary file (made and removed at once), and nothing but a regular file is at the
/// path. Stale temporary files beside it are removed.
///
/// # Errors
/// [`Error::Io`] naming `path`, with the reason: the OS error (`Permission denied`,
/// `Read-only file system`), `folder F does not exist`, `is not a regular file (it is
/// a folder)`.
pub fn check_writable(path: &Path) -> Result<()> {
    let to = Destination::of(path)?;
    Temporary::create(&to.dir, &to.name).map(drop).map_err(|error| Error::Io { path: path.to_path_buf(), error })
}

/// Writes `path` atomically: `write` fills a temporary file next to it, which is then
/// synced and renamed to `path`. On any error the temporary file is removed.
///
/// # Errors
/// [`Error::Io`] naming `path` (never the temporary file) when a step fails, or what
/// `write` returns.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> Result<()>) -> Result<()> {
    let io = |error| Error::Io { path: path.to_path_buf(), error };
    let to = Destination::of(path)?;
    let (tmp, file) = Temporary::create(&to.dir, &to.name).map_err(io)?;
    let mut w = BufWriter::new(file);
    write(&mut w)?;
    let file = w.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    drop(file);
    tmp.persist(&to.file).map_err(io)
}

/// Encodes `film` as an 8-bit sRGB PNG ([`super::srgb::to_u8`] per channel).
///
/// # Errors
/// [`Error::Io`] when encoding or writing fails.
pub fn write_png(film: &Film, path: &Path, w: &mut impl Write) -> Result<()> {
    let bytes = film.to_srgb8();
    PngEncoder::new(w)
        .write_image(&bytes, film.width(), film.height(), image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::Io { path: path.to_path_buf(), error: std::io::Error::other(e) })
}

/// Encodes `film` as a linear float RGB OpenEXR image (the exr crate's defaults:
/// 32-bit float channels R, G, B).
///
/// # Errors
/// [`Error::Io`] when encoding or writing fails.
pub fn write_exr(film: &Film, path: &Path, w: &mut (impl Write + Seek)) -> Result<()> {
    write_exr_with(film, &[], path, w)
}

/// [`write_exr`] with text attributes (name, value) in the header.
///
/// # Errors
/// [`Error::Invalid`] for an attribute that is not latin-1; [`Error::Io`] when encoding
/// or writing fails.
pub fn write_exr_with(film: &Film, text: &[(&str, &str)], path: &Path, w: &mut (impl Write + Seek)) -> Result<()> {
    use exr::prelude::{AttributeValue, Image, SpecificChannels, Text, Vec2, WritableImage};
    let width = film.width() as usize;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = film.pixels()[y * width + x];
        (p.x, p.y, p.z)
    });
    let mut image = Image::from_channels((width, film.height() as usize), channels);
    for (name, value) in text {
        let latin1 = |s: &str| {
            Text::new_or_none(s).ok_or_else(|| Error::Invalid(format!("{}: {name}: not latin-1", path.display())))
        };
        image.attributes.other.insert(latin1(name)?, AttributeValue::Text(latin1(value)?));
    }
    image
        .write()
        .non_parallel()
        .to_buffered(w)
        .map_err(|e| Error::Io { path: path.to_path_buf(), error: std::io::Error::other(e.to_string()) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    #[test]
    fn a_temporary_name_that_is_taken_is_skipped() {
        // Names this process would try next, taken (as a dead process with the same PID
        // would leave them): the write goes on under the first free one.
        let dir = tempfile::tempdir().unwrap();
        let next = COUNTER.load(Ordering::Relaxed);
        let taken: Vec<PathBuf> =
            (next..next + 50).map(|n| dir.path().join(format!(".a.png.tmp-{}-{n}", std::process::id()))).collect();
        for t in &taken {
            std::fs::write(t, b"").unwrap();
        }
        let (t, _file) = Temporary::create(dir.path(), "a.png").unwrap();
        assert!(!taken.contains(&t.path), "{} was taken", t.path.display());
        for t in &taken {
            assert!(t.exists(), "{} is kept", t.display());
        }
    }

    fn film_of(values: &[Rgb], width: u32) -> Film {
        let mut f = Film::new(width, values.len() as u32 / width);
        for (i, v) in values.iter().enumerate() {
            f.set_pixel(i as u32 % width, i as u32 / width, *v);
        }
        f
    }

    #[test]
    fn png_is_srgb_encoded_and_clamped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        // sRGB(0.5) = 1.055·0.5^(1/2.4) − 0.055 = 0.735357, ·255 = 187.516, rounded to 188.
        let f = film_of(
            &[Rgb::new(0.0, 1.0, 0.5), Rgb::new(-1.0, 7.0, 0.18), Rgb::new(0.0031308, 0.001, 1e-9), Rgb::ONE],
            2,
        );
        f.write(&path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (2, 2));
        assert_eq!(img.as_raw().as_slice(), &[0, 255, 188, 0, 255, 118, 10, 3, 0, 255, 255, 255]);
    }

    #[test]
    fn exr_round_trips_linear_floats_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.exr");
        let mut rng = crate::geom::SplitMix64(3);
        let values: Vec<Rgb> = (0..35)
            .map(|i| match i {
                0 => Rgb::new(0.0, 1e-30, 65504.0),
                1 => Rgb::new(1e6, 0.5, 0.1),
                _ => Rgb::new(rng.next_f32(), 10.0 * rng.next_f32(), 1e-3 * rng.next_f32()),
            })
            .collect();
        let f = film_of(&values, 7);
        f.write(&path).unwrap();
        let read = exr::prelude::read_first_rgba_layer_from_file(
            &path,
            |res, _| vec![Rgb::ZERO; res.width() * res.height()],
            |px: &mut Vec<Rgb>, pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * 7 + pos.x()] = Rgb::new(r, g, b),
        )
        .unwrap();
        let got = &read.layer_data.channel_data.pixels;
        assert_eq!(got.len(), values.len());
        for (a, b) in got.iter().zip(&values) {
            assert_eq!(a.to_array().map(f32::to_bits), b.to_array().map(f32::to_bits));
        }
    }

    #[test]
    fn writes_are_atomic_and_leave_no_temporary_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.png");
        let f = film_of(&[Rgb::splat(0.5); 4], 2);
        f.write(&path).unwrap();
        f.write(&path).unwrap(); // overwrite
        film_of(&[Rgb::ONE; 4], 2).write(&dir.path().join("out.exr")).unwrap();
        let mut names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        names.sort();
        assert_eq!(names, ["out.exr", "out.png"]);
        // Failures leave nothing: an unknown format is refused before any file is made, and
        // a missing folder fails to create the temporary file.
        let e = f.write(&dir.path().join("out.bmp")).unwrap_err().to_string();
        assert!(e.contains("unknown image format"), "{e}");
        assert!(f.write(&dir.path().join("missing/out.png")).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        assert_eq!(crate::film::partial_path(&path), dir.path().join("out.partial.exr"));
    }

    #[test]
    fn only_our_exact_temporary_names_give_a_pid() {
        assert_eq!(temporary_pid("123-0"), Some(123));
        assert_eq!(temporary_pid("4194305-18446744073709551615"), Some(4_194_305));
        for not_ours in [
            "0-1",
            "0123-1",
            "12-01",
            "12",
            "12-",
            "-1",
            "+12-1",
            "12-+1",
            "12-1-2",
            "12-1.png",
            "4294967296-1",
            "12 -1",
        ] {
            assert_eq!(temporary_pid(not_ours), None, "{not_ours}");
        }
    }
}
