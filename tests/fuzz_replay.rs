//! The fuzzers' saved corpus and every crash they found, replayed on stable so that CI
//! keeps them fixed: each input goes through the same harness as under `cargo fuzz`
//! (`fuzz/harness.rs`: the files written to a temporary folder, loaded, rendered at
//! 16×16 on every backend). A regression here is a panic, an abort or a NaN pixel.

use std::path::{Path, PathBuf};

mod harness {
    include!("../fuzz/harness.rs");
}

use harness::Format;

/// The inputs of `fuzz/<kind>/<target>/`, sorted.
fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz").join(kind).join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else { return Vec::new() };
    let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect();
    files.sort();
    files
}

/// Replays the regressions and the saved corpus of `target`. The corpus is in git: an
/// empty one means it was lost (a bad checkout, a move), and the test says so rather
/// than pass having replayed nothing.
fn replay(target: &str, format: Format) {
    let mut count = [0; 2];
    for (i, kind) in ["regressions", "corpus"].into_iter().enumerate() {
        for path in inputs(kind, target) {
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            eprintln!("replaying {}", path.display());
            harness::run(format, &bytes);
            count[i] += 1;
        }
    }
    eprintln!("{target}: {} regressions and {} corpus inputs replayed", count[0], count[1]);
    assert!(count[1] >= MIN_CORPUS, "fuzz/corpus/{target} has {} inputs, expected at least {MIN_CORPUS}", count[1]);
}

/// The fewest inputs a saved corpus may have: each holds a few hundred after `cmin`.
const MIN_CORPUS: usize = 50;

#[test]
fn obj_corpus_replays() {
    replay("obj", Format::Obj);
}

#[test]
fn gltf_corpus_replays() {
    replay("gltf", Format::Gltf);
}

#[test]
fn toml_corpus_replays() {
    replay("toml", Format::Toml);
}

/// The container format: three files and back, and a lone file is one part.
#[test]
fn inputs_split_into_their_files() {
    let joined = harness::join(&[b"v 0 0 0", b"newmtl m", b"\x89PNG"]);
    assert_eq!(harness::parts(&joined), vec![&b"v 0 0 0"[..], b"newmtl m", b"\x89PNG"]);
    assert_eq!(harness::parts(b"only"), vec![&b"only"[..]]);
    // A fourth part stays inside the third.
    let four = harness::join(&[b"a", b"b", b"c", b"d"]);
    assert_eq!(harness::parts(&four)[2], harness::join(&[b"c", b"d"]).as_slice());
    assert_eq!(Format::Gltf.names(b"glTF\x02"), ["m.glb", "b.bin", "t.png"]);
    assert_eq!(Format::Gltf.names(b"{"), ["m.gltf", "b.bin", "t.png"]);
}
