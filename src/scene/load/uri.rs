//! References from a model file to other files: relative paths confined to the model's
//! folder, glTF URIs (percent-encoded paths and `data:` URIs) and base64.
//!
//! A model may only reach files in its own folder or below it: absolute paths and
//! `..` steps that leave the folder are refused (also through symbolic links), so a
//! downloaded model cannot make the renderer read arbitrary files.

use std::path::{Component, Path, PathBuf};

/// Largest decoded `data:` URI accepted (bytes).
pub(crate) const MAX_DATA_URI_BYTES: usize = 512 << 20;

/// Where a glTF URI points.
#[derive(Debug, PartialEq)]
pub(crate) enum UriTarget {
    /// A file, resolved and confined to the model's folder.
    File(PathBuf),
    /// The bytes of a `data:` URI and its media type (`None` when not given).
    Data(Vec<u8>, Option<String>),
}

/// Resolves the relative reference `reference` against the folder `base`, refusing
/// anything that would leave it. Backslashes count as separators (OBJ files from
/// Windows use them).
pub(crate) fn confined(base: &Path, reference: &str) -> Result<PathBuf, String> {
    let cleaned = reference.trim().replace('\\', "/");
    if cleaned.is_empty() {
        return Err("empty file name".into());
    }
    let as_path = Path::new(&cleaned);
    let has_drive = cleaned.len() >= 2 && cleaned.as_bytes()[1] == b':' && cleaned.as_bytes()[0].is_ascii_alphabetic();
    if as_path.is_absolute() || has_drive {
        // Allowed only when it names a file inside the folder anyway.
        let inside = match (as_path.canonicalize(), base.canonicalize()) {
            (Ok(p), Ok(b)) => p.starts_with(&b),
            _ => false,
        };
        return if inside {
            Ok(as_path.to_path_buf())
        } else {
            Err(format!("'{reference}' is an absolute path outside the model's folder"))
        };
    }
    let mut parts: Vec<&std::ffi::OsStr> = Vec::new();
    for c in as_path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if parts.pop().is_none() {
                    return Err(format!("'{reference}' leaves the model's folder"));
                }
            }
            Component::Normal(p) => parts.push(p),
            Component::RootDir | Component::Prefix(_) => {
                return Err(format!("'{reference}' is an absolute path outside the model's folder"));
            }
        }
    }
    if parts.is_empty() {
        return Err(format!("'{reference}' names the model's folder, not a file"));
    }
    let full = parts.iter().fold(base.to_path_buf(), |p, c| p.join(c));
    // Symbolic links may still lead out: compare real paths when the file exists.
    if let (Ok(real), Ok(real_base)) = (full.canonicalize(), base.canonicalize()) {
        if !real.starts_with(&real_base) {
            return Err(format!("'{reference}' leads outside the model's folder (through a symbolic link)"));
        }
    }
    Ok(full)
}

/// Resolves a glTF `uri`: a `data:` URI, or a percent-encoded relative path.
pub(crate) fn gltf_uri(base: &Path, uri: &str) -> Result<UriTarget, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (meta, payload) = rest.split_once(',').ok_or("data: URI without a ',' before its data")?;
        let (mime, is_base64) = match meta.strip_suffix(";base64") {
            Some(m) => (m, true),
            None => (meta, false),
        };
        let mime = mime.split(';').next().filter(|m| !m.is_empty()).map(str::to_owned);
        let bytes = if is_base64 { base64(payload)? } else { percent_decode(payload)? };
        return Ok(UriTarget::Data(bytes, mime));
    }
    if let Some(colon) = uri.find(':') {
        let scheme = &uri[..colon];
        if colon > 1 && scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)) {
            return Err(format!("'{uri}': {scheme}: URIs are not supported (only relative paths and data:)"));
        }
    }
    let decoded = percent_decode(uri)?;
    let decoded = String::from_utf8(decoded).map_err(|_| format!("'{uri}' is not UTF-8 after percent-decoding"))?;
    confined(base, &decoded).map(UriTarget::File)
}

/// Decodes `%XX` escapes.
fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            let v = hex.and_then(|h| u8::from_str_radix(h, 16).ok()).ok_or("bad %-escape in URI")?;
            out.push(v);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

/// Decodes standard or URL-safe base64, padding optional, whitespace ignored.
pub(crate) fn base64(s: &str) -> Result<Vec<u8>, String> {
    if s.len() / 4 * 3 > MAX_DATA_URI_BYTES {
        return Err(format!("data: URI larger than {} MiB", MAX_DATA_URI_BYTES >> 20));
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let (mut acc, mut bits, mut padding) = (0u32, 0u32, 0usize);
    for (i, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding += 1;
                continue;
            }
            c if c.is_ascii_whitespace() => continue,
            _ => return Err(format!("invalid base64 character at offset {i}")),
        };
        if padding > 0 {
            return Err(format!("base64 data continues after '=' padding (offset {i})"));
        }
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    if bits >= 6 {
        return Err("truncated base64 data".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes() {
        assert_eq!(base64("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64("aGVsbG8").unwrap(), b"hello");
        assert_eq!(base64("AAEC/w==").unwrap(), [0, 1, 2, 255]);
        assert_eq!(base64("").unwrap(), b"");
        assert_eq!(base64("aGV*").unwrap_err(), "invalid base64 character at offset 3");
        assert_eq!(base64("a").unwrap_err(), "truncated base64 data");
    }

    #[test]
    fn uris_resolve_and_stay_inside() {
        let base = Path::new("/nonexistent/model");
        assert_eq!(gltf_uri(base, "a%20b.bin"), Ok(UriTarget::File(base.join("a b.bin"))));
        assert_eq!(gltf_uri(base, "tex/../x.png"), Ok(UriTarget::File(base.join("x.png"))));
        assert_eq!(gltf_uri(base, "../x.png"), Err("'../x.png' leaves the model's folder".to_string()));
        assert_eq!(
            gltf_uri(base, "/etc/passwd"),
            Err("'/etc/passwd' is an absolute path outside the model's folder".to_string())
        );
        assert_eq!(
            gltf_uri(base, "http://example.com/a.bin"),
            Err("'http://example.com/a.bin': http: URIs are not supported (only relative paths and data:)".to_string())
        );
        assert_eq!(
            gltf_uri(base, "data:application/octet-stream;base64,AAEC"),
            Ok(UriTarget::Data(vec![0, 1, 2], Some("application/octet-stream".into())))
        );
        assert_eq!(gltf_uri(base, "data:,a%21"), Ok(UriTarget::Data(b"a!".to_vec(), None)));
        assert_eq!(confined(base, "tex\\wood.png"), Ok(base.join("tex/wood.png")));
        assert_eq!(
            confined(base, "C:\\x.png"),
            Err("'C:\\x.png' is an absolute path outside the model's folder".into())
        );
    }
}
