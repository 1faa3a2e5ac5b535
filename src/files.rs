//! Reading the files a scene names: only regular files.
//!
//! A FIFO blocks a reader until something writes to it, and `/dev/zero` never ends, so
//! every input file (scene, model, buffer, material library, texture) is read through
//! [`read`], which refuses anything but a regular file before reading a byte. The
//! file is opened without blocking (`O_NONBLOCK`, which regular files ignore) and
//! checked on the open handle, so a path swapped for a FIFO after the check cannot
//! hang the loader either.
//!
//! A process that needs to know what it read (a render in parts, whose parts must come
//! from the same scene) turns on the [digest log](log_digests): from then on every file
//! read is hashed (SHA-256) and listed by path, and [`content_hash`] sums the list up.

use std::collections::BTreeMap;
use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use sha2::{Digest, Sha256};

/// Why a file could not be read. Its `Display` is one line, without the path: callers
/// put the path in front (`Error::Load` does).
#[derive(Debug)]
pub enum ReadError {
    /// Nothing exists at the path.
    NotFound,
    /// The path exists but is a folder, a FIFO, a socket or a device.
    NotRegular(&'static str),
    /// Any other I/O error (permissions, I/O failure).
    Io(std::io::Error),
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::NotFound => f.write_str("not found"),
            ReadError::NotRegular(kind) => write!(f, "is not a regular file (it is {kind})"),
            ReadError::Io(e) => write!(f, "cannot read: {e}"),
        }
    }
}

impl std::error::Error for ReadError {}

impl From<std::io::Error> for ReadError {
    fn from(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::NotFound { ReadError::NotFound } else { ReadError::Io(e) }
    }
}

/// What `metadata` describes, for messages: "a folder", "a FIFO", ...
fn kind_of(file_type: std::fs::FileType) -> Option<&'static str> {
    if file_type.is_file() {
        return None;
    }
    if file_type.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return Some("a FIFO");
        }
        if file_type.is_char_device() {
            return Some("a character device");
        }
        if file_type.is_block_device() {
            return Some("a block device");
        }
        if file_type.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a file")
}

/// Checks that `path` is a regular file (following symbolic links), without opening it.
///
/// # Errors
/// [`ReadError::NotFound`], [`ReadError::NotRegular`] or [`ReadError::Io`].
pub fn check_regular(path: &Path) -> Result<(), ReadError> {
    let meta = std::fs::metadata(path)?;
    match kind_of(meta.file_type()) {
        None => Ok(()),
        Some(kind) => Err(ReadError::NotRegular(kind)),
    }
}

/// True when `path` names a regular file (following symbolic links).
#[must_use]
pub fn is_regular(path: &Path) -> bool {
    check_regular(path).is_ok()
}

/// Reads the whole of the regular file `path`.
///
/// # Errors
/// [`ReadError::NotFound`], [`ReadError::NotRegular`] (before anything is read, and
/// without blocking on a FIFO) or [`ReadError::Io`].
pub fn read(path: &Path) -> Result<Vec<u8>, ReadError> {
    check_regular(path)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::OpenOptionsExt;
        /// `O_NONBLOCK` on Linux: opening a FIFO for reading returns at once.
        const O_NONBLOCK: i32 = 0o4000;
        options.custom_flags(O_NONBLOCK);
    }
    let mut file = options.open(path)?;
    let meta = file.metadata()?;
    if let Some(kind) = kind_of(meta.file_type()) {
        return Err(ReadError::NotRegular(kind));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.read_to_end(&mut bytes)?;
    if logging() {
        let digest: [u8; 32] = Sha256::digest(&bytes).into();
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some(log) = log().as_mut() {
            log.insert(path, digest);
        }
    }
    Ok(bytes)
}

/// The digest log: every file [`read`] since [`log_digests`], by absolute path
/// (`None`: off).
static LOG: Mutex<Option<BTreeMap<PathBuf, [u8; 32]>>> = Mutex::new(None);

fn log() -> std::sync::MutexGuard<'static, Option<BTreeMap<PathBuf, [u8; 32]>>> {
    LOG.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn logging() -> bool {
    log().is_some()
}

/// Turns on the process's digest log (emptying it): every file [`read`] from now on
/// is hashed with SHA-256 and listed, for [`logged_digests`]. It costs one hash per
/// file read, so only a process that needs the list turns it on.
pub fn log_digests() {
    *log() = Some(BTreeMap::new());
}

/// The files [`read`] since [`log_digests`], by absolute path, with their SHA-256;
/// empty when the log is off.
#[must_use]
pub fn logged_digests() -> Vec<(PathBuf, [u8; 32])> {
    log().as_ref().map(|l| l.iter().map(|(p, d)| (p.clone(), *d)).collect()).unwrap_or_default()
}

/// The SHA-256 of the file `path`, read as [`read`] reads it.
///
/// # Errors
/// As [`read`].
pub fn digest(path: &Path) -> Result<[u8; 32], ReadError> {
    Ok(Sha256::digest(read(path)?).into())
}

/// One hash of a set of files and a label: SHA-256 over the label and, sorted, each
/// file's path relative to `base` (absolute when it is not under it) and its digest, as
/// 64 hex digits. Files moved together with their base, as a scene's folder copied to
/// another machine, keep the hash; a file changed, added, or renamed changes it.
#[must_use]
pub fn content_hash(label: &str, files: &[(PathBuf, [u8; 32])], base: &Path) -> String {
    let mut entries: Vec<(String, [u8; 32])> =
        files.iter().map(|(p, d)| (p.strip_prefix(base).unwrap_or(p).to_string_lossy().into_owned(), *d)).collect();
    entries.sort();
    entries.dedup();
    let mut h = Sha256::new();
    h.update(label.as_bytes());
    h.update([0]);
    for (path, digest) in &entries {
        h.update(path.as_bytes());
        h.update([0]);
        h.update(digest);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_hashes_see_contents_and_relative_names() {
        let d = |b: &[u8]| -> [u8; 32] { Sha256::digest(b).into() };
        let a = vec![(PathBuf::from("/x/s.toml"), d(b"a")), (PathBuf::from("/x/m/t.png"), d(b"t"))];
        let moved = vec![(PathBuf::from("/y/m/t.png"), d(b"t")), (PathBuf::from("/y/s.toml"), d(b"a"))];
        let h = content_hash("s.toml", &a, Path::new("/x"));
        assert_eq!(h.len(), 64);
        assert_eq!(h, content_hash("s.toml", &moved, Path::new("/y")), "the folder moved, in another order");
        let changed = vec![(PathBuf::from("/x/s.toml"), d(b"a")), (PathBuf::from("/x/m/t.png"), d(b"u"))];
        assert_ne!(h, content_hash("s.toml", &changed, Path::new("/x")));
        let renamed = vec![(PathBuf::from("/x/s.toml"), d(b"a")), (PathBuf::from("/x/m/u.png"), d(b"t"))];
        assert_ne!(h, content_hash("s.toml", &renamed, Path::new("/x")));
        assert_ne!(h, content_hash("other", &a, Path::new("/x")));
        // SHA-256 of "" is the well-known e3b0c442…
        assert_eq!(&Sha256::digest(b"").iter().map(|b| format!("{b:02x}")).collect::<String>()[..8], "e3b0c442");
    }

    #[test]
    fn regular_files_are_read_and_others_refused() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.txt");
        std::fs::write(&file, b"hello").unwrap();
        assert_eq!(read(&file).unwrap(), b"hello");
        assert!(is_regular(&file));
        assert_eq!(read(dir.path()).unwrap_err().to_string(), "is not a regular file (it is a folder)");
        assert_eq!(read(&dir.path().join("missing")).unwrap_err().to_string(), "not found");
        #[cfg(target_os = "linux")]
        assert_eq!(
            read(Path::new("/dev/zero")).unwrap_err().to_string(),
            "is not a regular file (it is a character device)"
        );
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("f.mtl");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
        assert!(made.success(), "mkfifo {}", fifo.display());
        assert!(!is_regular(&fifo));
        assert_eq!(read(&fifo).unwrap_err().to_string(), "is not a regular file (it is a FIFO)");
    }
}
