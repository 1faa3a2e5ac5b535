//! The buffers of a glTF document: the GLB binary chunk, `data:` URIs and files in the
//! model's folder, each source read once.
//!
//! Buffers naming the same source share its bytes instead of copying them: the BIN
//! chunk (only buffer 0 may use it, but files giving it to more are read anyway) and
//! the same file, known by its identity on disk, so also through links. Without this a
//! few kilobytes of JSON naming one large file a thousand times read it a thousand
//! times, and a GLB with a thousand buffers copied its BIN chunk a thousand times.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::scene::load::uri::{UriTarget, gltf_uri};
use crate::{Error, Result, files};

/// The buffers of a document, indexed like its `buffers`.
pub(crate) struct Buffers {
    /// Each buffer's bytes (shared between buffers with one source).
    pub data: Vec<Arc<Vec<u8>>>,
    /// The bytes of the distinct sources, in all.
    pub distinct_bytes: usize,
}

/// What identifies a file, so that two names for it are read once.
#[derive(PartialEq, Eq, Hash)]
enum FileId {
    /// Device and inode.
    #[cfg(unix)]
    Inode(u64, u64),
    /// The canonical path, where there are no inodes.
    #[cfg_attr(unix, allow(dead_code))]
    Path(PathBuf),
}

fn file_id(file: &Path, meta: &std::fs::Metadata) -> FileId {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let _ = file;
        FileId::Inode(meta.dev(), meta.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        FileId::Path(file.canonicalize().unwrap_or_else(|_| file.to_path_buf()))
    }
}

/// Loads the buffers of `document` (the file `path` in folder `dir`), `bin` being the
/// GLB binary chunk if any.
///
/// # Errors
/// [`Error::Load`] naming the buffer: a source that is missing, outside the folder,
/// not a regular file or unreadable, or that holds fewer bytes than `byteLength`.
pub(crate) fn load(path: &Path, dir: &Path, document: &gltf::Document, bin: Option<Vec<u8>>) -> Result<Buffers> {
    let mut out = Buffers { data: Vec::new(), distinct_bytes: 0 };
    let bin = bin.map(Arc::new);
    let mut bin_used = false;
    let mut read: HashMap<FileId, Arc<Vec<u8>>> = HashMap::new();
    for buffer in document.buffers() {
        let i = buffer.index();
        let err = |m: String| Error::load(path, format!("buffer {i}: {m}"));
        let (data, fresh) = match buffer.source() {
            gltf::buffer::Source::Bin => match &bin {
                Some(b) => (b.clone(), !std::mem::replace(&mut bin_used, true)),
                None => return Err(err("has no uri and the file has no GLB binary chunk".into())),
            },
            gltf::buffer::Source::Uri(uri) => match gltf_uri(dir, uri).map_err(err)? {
                UriTarget::Data(bytes, _) => (Arc::new(bytes), true),
                UriTarget::File(file) => {
                    let read_err = |e: files::ReadError| err(format!("'{uri}' {e}"));
                    files::check_regular(&file).map_err(read_err)?;
                    let meta = std::fs::metadata(&file).map_err(|e| read_err(e.into()))?;
                    if meta.len() < buffer.length() as u64 {
                        return Err(err(format!(
                            "'{uri}' has {} bytes, but byteLength is {}",
                            meta.len(),
                            buffer.length()
                        )));
                    }
                    match read.entry(file_id(&file, &meta)) {
                        std::collections::hash_map::Entry::Occupied(e) => (e.get().clone(), false),
                        std::collections::hash_map::Entry::Vacant(e) => {
                            (e.insert(Arc::new(files::read(&file).map_err(read_err)?)).clone(), true)
                        }
                    }
                }
            },
        };
        if data.len() < buffer.length() {
            return Err(err(format!("holds {} bytes, but byteLength is {}", data.len(), buffer.length())));
        }
        if fresh {
            out.distinct_bytes += data.len();
        }
        out.data.push(data);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::load::diag::Warnings;
    use crate::scene::load::gltf::doc as gltf_doc;

    #[cfg(unix)]
    #[test]
    fn buffers_on_one_source_share_its_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("a.bin"), [7u8; 40]).unwrap();
        std::os::unix::fs::symlink(d.join("a.bin"), d.join("link.bin")).unwrap();
        std::fs::write(d.join("b.bin"), [1u8; 8]).unwrap();
        let doc = serde_json::json!({
            "asset": { "version": "2.0" },
            "buffers": [
                { "uri": "a.bin", "byteLength": 40 }, { "uri": "b.bin", "byteLength": 8 },
                { "uri": "a.bin", "byteLength": 36 }, { "uri": "link.bin", "byteLength": 40 },
                { "uri": "data:application/octet-stream;base64,AAEC", "byteLength": 3 }
            ]
        });
        let path = d.join("m.gltf");
        std::fs::write(&path, doc.to_string()).unwrap();
        let doc = gltf_doc::open(&path, &mut Warnings::default()).unwrap();
        let b = &doc.buffers;
        assert!(Arc::ptr_eq(&b[0], &b[2]) && Arc::ptr_eq(&b[0], &b[3]), "a.bin read once");
        assert!(!Arc::ptr_eq(&b[0], &b[1]));
        assert_eq!(doc.buffer_bytes, 40 + 8 + 3);
    }

    #[test]
    fn buffers_on_the_glb_chunk_share_it() {
        let json = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":8},{"byteLength":4},{"byteLength":8}]}"#;
        let mut j = json.to_vec();
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(((12 + 8 + j.len() + 8 + 8) as u32).to_le_bytes());
        glb.extend((j.len() as u32).to_le_bytes());
        glb.extend(b"JSON");
        glb.extend(j);
        glb.extend(8u32.to_le_bytes());
        glb.extend(b"BIN\0");
        glb.extend([5u8; 8]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.glb");
        std::fs::write(&path, glb).unwrap();
        let doc = gltf_doc::open(&path, &mut Warnings::default()).unwrap();
        let b = &doc.buffers;
        assert!(Arc::ptr_eq(&b[0], &b[1]) && Arc::ptr_eq(&b[0], &b[2]));
        assert_eq!((b[0].len(), doc.buffer_bytes), (8, 8));
    }
}
