// One fuzz input, from bytes to a render: shared by the `cargo fuzz` targets in
// `fuzz_targets/` and by the replay test on stable (`tests/fuzz_replay.rs`), which
// both `include!` this file.
//
// An input is up to three files joined by `PART`: the main file (an OBJ, a glTF or
// GLB, or a TOML scene file), then a second file (the OBJ's `m.mtl`, the glTF's `b.bin`
// buffer, the scene file's `m.obj` model), then an image (`t.png`), which the first two
// may name. They are written into a fresh temporary folder and the main file is loaded
// as a user's file would be, then rendered at 16×16, 1 spp, at most 8 bounces, on every
// backend of the build. Any outcome but a panic or an abort is fine (a load error is
// the right answer to most inputs), except a NaN in the image.

/// What separates the files of one input.
pub const PART: &[u8] = b"\n--snell-fuzz-part--\n";

/// The memory limit of a fuzzed scene, and its texture budget (bytes).
pub const MEMORY_LIMIT: u64 = 1 << 30;
/// See [`MEMORY_LIMIT`].
pub const TEXTURE_BUDGET: u64 = 64 << 20;

/// Which loader an input is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `m.obj`, `m.mtl`, `t.png`.
    Obj,
    /// `m.gltf` (or `m.glb` when it starts with the GLB magic), `b.bin`, `t.png`.
    Gltf,
    /// `scene.toml`, `m.obj`, `t.png`.
    Toml,
}

impl Format {
    /// The file names of the three parts (the main file's depends on its bytes).
    pub fn names(self, main: &[u8]) -> [&'static str; 3] {
        match self {
            Format::Obj => ["m.obj", "m.mtl", "t.png"],
            Format::Gltf if main.starts_with(b"glTF") => ["m.glb", "b.bin", "t.png"],
            Format::Gltf => ["m.gltf", "b.bin", "t.png"],
            Format::Toml => ["scene.toml", "m.obj", "t.png"],
        }
    }
}

/// Splits `data` into at most three parts at `PART`.
pub fn parts(data: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut rest = data;
    while out.len() < 2 {
        match rest.windows(PART.len()).position(|w| w == PART) {
            Some(at) => {
                out.push(&rest[..at]);
                rest = &rest[at + PART.len()..];
            }
            None => break,
        }
    }
    out.push(rest);
    out
}

/// Joins files into one input (for making seeds).
pub fn join(files: &[&[u8]]) -> Vec<u8> {
    let mut out = Vec::new();
    for (i, f) in files.iter().enumerate() {
        if i > 0 {
            out.extend_from_slice(PART);
        }
        out.extend_from_slice(f);
    }
    out
}

/// Loads and renders one input; panics (a crash, to the fuzzer) only on a bug.
pub fn run(format: Format, data: &[u8]) {
    let Ok(dir) = tempfile::tempdir() else { return };
    let parts = parts(data);
    let names = format.names(parts[0]);
    for (part, name) in parts.iter().zip(names) {
        if std::fs::write(dir.path().join(name), part).is_err() {
            return;
        }
    }
    let Ok(snell::scene::Loaded { mut scene, .. }) =
        snell::scene::load(&dir.path().join(names[0]), &Default::default())
    else {
        return;
    };
    // Small budgets, so that a scene asking for gigabytes is refused quickly (the
    // refusal is what is being tested), not slowly granted.
    let s = &mut scene.settings;
    s.width = 16;
    s.height = 16;
    s.spp = 1;
    s.max_depth = s.max_depth.min(8);
    s.threads = 1;
    s.memory_limit = Some(MEMORY_LIMIT);
    s.texture_budget = Some(TEXTURE_BUDGET);
    for &backend in snell::accel::Backend::available() {
        scene.settings.accel = Some(backend);
        let Ok(render) = snell::integrator::render(&scene, &Default::default()) else { continue };
        let nan = render.film.pixels().iter().position(|p| p.is_nan());
        assert!(nan.is_none(), "{backend}: pixel {nan:?} is NaN");
    }
}
