//! Diagnostics shared by the loaders: collected warnings, positions in text files, and
//! a look at a file's first bytes to say what it really is.

use std::path::{Path, PathBuf};

use crate::Error;

/// Most warnings kept per loaded scene; the rest are counted in a last line.
const MAX_WARNINGS: usize = 50;

/// Warnings collected while loading, each one line naming its file.
#[derive(Debug, Default)]
pub(crate) struct Warnings {
    lines: Vec<String>,
    dropped: usize,
}

impl Warnings {
    /// Records `message` about `path`.
    pub(crate) fn add(&mut self, path: &Path, message: impl std::fmt::Display) {
        if self.lines.len() < MAX_WARNINGS {
            self.lines.push(format!("{}: {message}", path.display()));
        } else {
            self.dropped += 1;
        }
    }

    /// The messages recorded about `path` (without the file name).
    pub(crate) fn about(&self, path: &Path) -> Vec<&str> {
        let prefix = format!("{}: ", path.display());
        self.lines.iter().filter_map(|l| l.strip_prefix(prefix.as_str())).collect()
    }

    /// The warnings, with a last line counting those left out.
    pub(crate) fn into_lines(mut self) -> Vec<String> {
        if self.dropped > 0 {
            self.lines.push(format!("... and {} more warnings", self.dropped));
        }
        self.lines
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// A [`Error::Load`] at a position in a text file, compiler style: the error reads
/// `file:line:column: message`.
pub(crate) fn error_at(path: &Path, line: usize, column: Option<usize>, message: impl Into<String>) -> Error {
    let place = match column {
        Some(c) => format!("{}:{line}:{c}", path.display()),
        None => format!("{}:{line}", path.display()),
    };
    Error::load(PathBuf::from(place), message)
}

/// What a file's first bytes say it is, when it is a format we recognise.
pub(crate) fn sniff(bytes: &[u8]) -> Option<&'static str> {
    const MAGIC: &[(&[u8], &str)] = &[
        (b"glTF", "a binary glTF (.glb) file"),
        (b"\x89PNG\r\n\x1a\n", "a PNG image"),
        (b"\xff\xd8\xff", "a JPEG image"),
        (b"PK\x03\x04", "a ZIP archive"),
        (b"\x1f\x8b", "a gzip archive"),
        (b"ply\n", "a PLY file"),
        (b"ply\r\n", "a PLY file"),
        (b"%PDF", "a PDF document"),
        (b"\x7fELF", "an executable"),
    ];
    if let Some((_, what)) = MAGIC.iter().find(|(m, _)| bytes.starts_with(m)) {
        return Some(what);
    }
    match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Some("a JSON file"),
        _ => None,
    }
}

/// True when `bytes` look like text: no NUL bytes and valid UTF-8 in the first 64 KiB
/// (a cut at the end of that window may split a character, which is allowed).
pub(crate) fn looks_like_text(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(1 << 16)];
    if head.contains(&0) {
        return false;
    }
    match std::str::from_utf8(head) {
        Ok(_) => true,
        Err(e) => e.error_len().is_none() && head.len() < bytes.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let t = "ab\ncdé\nf";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 3), (2, 1));
        assert_eq!(line_col(t, 7), (2, 4)); // after "cdé" (é is 2 bytes)
        assert_eq!(line_col(t, 8), (3, 1));
        assert_eq!(line_col(t, 99), (3, 2));
    }

    #[test]
    fn sniff_names_formats() {
        assert_eq!(sniff(b"\x89PNG\r\n\x1a\n...."), Some("a PNG image"));
        assert_eq!(sniff(b"  \n{\"asset\":{}}"), Some("a JSON file"));
        assert_eq!(sniff(b"v 1 2 3\n"), None);
        assert!(looks_like_text(b"v 1 2 3\n"));
        assert!(!looks_like_text(b"v 1\0 2 3\n"));
        assert!(!looks_like_text(b"\xfe\xff\x00v"));
    }

    #[test]
    fn warnings_are_bounded() {
        let mut w = Warnings::default();
        for i in 0..MAX_WARNINGS + 3 {
            w.add(Path::new("a.obj"), i);
        }
        let lines = w.into_lines();
        assert_eq!(lines.len(), MAX_WARNINGS + 1);
        assert_eq!(lines[0], "a.obj: 0");
        assert_eq!(lines[MAX_WARNINGS], "... and 3 more warnings");
    }
}
