//! Diagnostics shared by the loaders: collected warnings, positions in text files, and
//! a look at a file's first bytes to say what it really is.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use crate::Error;
use crate::files::ReadError;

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

/// Formats `sniff` recognises by their first bytes: (magic, name, is the format binary).
const MAGIC: &[(&[u8], &str, bool)] = &[
    (b"glTF", "a binary glTF (.glb) file", true),
    (b"\x89PNG\r\n\x1a\n", "a PNG image", true),
    (b"\xff\xd8\xff", "a JPEG image", true),
    (b"PK\x03\x04", "a ZIP archive", true),
    (b"\x1f\x8b", "a gzip archive", true),
    (b"ply\n", "a PLY file", false),
    (b"ply\r\n", "a PLY file", false),
    (b"%PDF", "a PDF document", true),
    (b"\x7fELF", "an executable", true),
];

/// What a file's first bytes say it is, when it is a format we recognise.
pub(crate) fn sniff(bytes: &[u8]) -> Option<&'static str> {
    if let Some((_, what, _)) = MAGIC.iter().find(|(m, ..)| bytes.starts_with(m)) {
        return Some(what);
    }
    match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Some("a JSON file"),
        _ => None,
    }
}

/// How many bytes [`looks_like_text`] looks at.
const SNIFF_BYTES: usize = 1 << 16;

/// True for the control bytes text does not hold: all below 0x20 but tab, line feed,
/// form feed, carriage return and 0x1A (the DOS end-of-file mark), and DEL.
fn is_binary_control(b: u8) -> bool {
    (b < 0x20 && !matches!(b, b'\t' | b'\n' | 0x0c | b'\r' | 0x1a)) || b == 0x7f
}

/// True when `bytes` look like text, judged on their first 64 KiB: no NUL byte, no
/// binary format's magic, and at most one byte in 32 a control byte.
///
/// Bytes that are not UTF-8 do not make a file binary: exporters (Blender's, 3ds Max's)
/// write names and comments in Latin-1 or Windows-1252, and such a file is text with a
/// few high bytes. Binary data is told apart by what text never holds: PNG, GLB, ZIP,
/// ELF, gzip and JPEG all have NUL bytes or a magic up front, and random or compressed
/// bytes are one in eight a control byte.
pub(crate) fn looks_like_text(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(SNIFF_BYTES)];
    if head.contains(&0) || MAGIC.iter().any(|(m, _, binary)| *binary && head.starts_with(m)) {
        return false;
    }
    let control = head.iter().filter(|&&b| is_binary_control(b)).count();
    control * 32 <= head.len()
}

/// `bytes` as text: UTF-8 where it is valid, and every byte that is not as its Latin-1
/// (ISO 8859-1) character, U+0080 to U+00FF. Also the line of the first such byte.
///
/// Latin-1 rather than U+FFFD: a material name written in Latin-1 in both the OBJ and
/// its MTL (`usemtl Matériau`, `newmtl Matériau`) decodes to the same, readable name on
/// both sides, and a file name decodes to the UTF-8 name an unpacker most likely gave
/// the file. Windows-1252's printable characters at 0x80–0x9F (€, curly quotes) come
/// out as C1 control characters: distinct names stay distinct.
pub(crate) fn decode_text(bytes: &[u8]) -> (Cow<'_, str>, Option<usize>) {
    let e = match std::str::from_utf8(bytes) {
        Ok(text) => return (Cow::Borrowed(text), None),
        Err(e) => e,
    };
    let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
    let mut text = String::with_capacity(bytes.len() + bytes.len() / 8);
    for chunk in bytes.utf8_chunks() {
        text.push_str(chunk.valid());
        text.extend(chunk.invalid().iter().map(|&b| char::from(b)));
    }
    (Cow::Owned(text), Some(line))
}

/// The warning for a file that [`decode_text`] found not UTF-8 from `line` on.
pub(crate) fn latin1_warning(line: usize) -> String {
    format!("line {line}: not UTF-8; non-UTF-8 bytes read as Latin-1")
}

/// `'name' not found`, `'name' is not a regular file (it is a FIFO)` or
/// `'name': cannot read: ...`: a file a model names, and why it cannot be read.
pub(crate) fn file_problem(name: &str, e: &ReadError) -> String {
    match e {
        ReadError::NotFound | ReadError::NotRegular(_) => format!("'{name}' {e}"),
        ReadError::Io(_) => format!("'{name}': {e}"),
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
        assert_eq!(sniff(b"ply\nformat ascii 1.0\n"), Some("a PLY file"));
    }

    #[test]
    fn text_with_latin1_bytes_is_text_and_binary_data_is_not() {
        assert!(looks_like_text(b"v 1 2 3\n"));
        assert!(looks_like_text(b"# Cr\xe9\xe9 par Blender\nv 1 2 3\n"), "Latin-1 in a comment");
        assert!(looks_like_text(b"newmtl Mat\xe9riau\r\n\tKd 1 1 1\x0c\n\x1a"), "CR, tab, FF, DOS EOF");
        assert!(looks_like_text(b"ply\nformat ascii 1.0\n"), "ASCII PLY is text (not an OBJ, but text)");
        assert!(looks_like_text(b""));
        assert!(!looks_like_text(b"v 1\0 2 3\n"), "NUL");
        assert!(!looks_like_text(b"\xfe\xff\x00v"), "UTF-16");
        // Binary magics, even without a NUL byte in what follows.
        for magic in
            [&b"glTF"[..], b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff", b"PK\x03\x04", b"\x1f\x8b", b"%PDF", b"\x7fELF"]
        {
            let mut bytes = magic.to_vec();
            bytes.extend_from_slice(b" some text after it\n");
            assert!(!looks_like_text(&bytes), "{magic:?}");
        }
        // Bytes 1..=255 over and over: no NUL, but 28 control bytes in 255 (1 in 9.1).
        let noise: Vec<u8> = (1..=255u8).cycle().take(10_000).collect();
        assert!(!looks_like_text(&noise));
        // One control byte in 32 is still text, one more is not.
        let mut edge = vec![b'a'; 64];
        edge[0] = 0x01;
        edge[1] = 0x02;
        assert!(looks_like_text(&edge));
        edge[2] = 0x03;
        assert!(!looks_like_text(&edge));
        // Only the first 64 KiB count.
        let mut late = vec![b'#'; SNIFF_BYTES];
        late.push(0);
        assert!(looks_like_text(&late));
    }

    #[test]
    fn non_utf8_bytes_decode_as_latin1() {
        assert_eq!(decode_text(b"v 1\nKd\n"), (Cow::Borrowed("v 1\nKd\n"), None));
        let (text, line) = decode_text(b"# ok \xc3\xa9\n# Cr\xe9\xe9\nusemtl Mat\xe9riau\n\x80\xff");
        assert_eq!(text, "# ok é\n# Créé\nusemtl Matériau\n\u{80}ÿ");
        assert_eq!(line, Some(2));
        // A cut UTF-8 sequence is a Latin-1 character per byte.
        assert_eq!(decode_text(b"\xc3 \xe2\x82").0, "Ã â\u{82}");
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
