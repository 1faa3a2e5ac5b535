//! The bad-input reproductions of `../shared/repro/` (`SNELL_REPRO`), and those that
//! cannot be stored there (FIFOs, devices, large images), made here: each is rendered by
//! the `snell` binary as a user would, under a 4 GB address-space limit and a 20 s
//! timeout, and must end with exit 0 or with exit 2 and one error line naming the file.
//! Never a panic (101), an abort (134), a signal, a hang or unbounded memory.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The address-space limit, in KiB, as `ulimit -v` takes it.
const ADDRESS_SPACE_KIB: u64 = 4_000_000;
/// Longest a case may run.
const TIMEOUT: Duration = Duration::from_secs(20);

/// The repro folder: `SNELL_REPRO`, else `repro/` beside the asset folder
/// (`SNELL_ASSETS`), else `../shared/repro`. Missing: an error under CI, else a notice.
fn repro_dir(test: &str) -> Option<PathBuf> {
    let dir =
        std::env::var_os("SNELL_REPRO").map(PathBuf::from).unwrap_or_else(|| match std::env::var_os("SNELL_ASSETS") {
            Some(a) => PathBuf::from(a).join("../repro"),
            None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/repro"),
        });
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(std::env::var_os("CI").is_none(), "{test}: repro folder {} is missing (set SNELL_REPRO)", dir.display());
    eprintln!("NOTICE: {test} skipped: repro folder {} not found (set SNELL_REPRO)", dir.display());
    None
}

/// How a run of the binary ended.
#[derive(Debug)]
pub struct Outcome {
    /// The exit code (`None`: killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
    /// Wall-clock time.
    pub elapsed: Duration,
}

/// Runs `snell ARGS` with the address-space limit, killing it after [`TIMEOUT`].
pub fn run_limited(args: &[&str], cwd: &Path) -> Outcome {
    let start = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_snell"))
        .args(args)
        .current_dir(cwd)
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = pipe.read_to_string(&mut s);
            s
        })
    };
    let out_reader = drain(Box::new(child.stdout.take().expect("stdout piped")));
    let reader = drain(Box::new(child.stderr.take().expect("stderr piped")));
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let elapsed = start.elapsed();
    let stderr = reader.join().unwrap_or_default();
    let stdout = out_reader.join().unwrap_or_default();
    assert!(status.is_some(), "snell {} hung: killed after {TIMEOUT:?}\n{stderr}", args.join(" "));
    Outcome { code: status.and_then(|s| s.code()), stdout, stderr, elapsed }
}

/// The lines of `stderr` that are not warnings.
fn error_lines(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| !l.starts_with("warning:") && !l.starts_with("snell: warning:")).collect()
}

/// What a case must end with.
#[derive(Clone, Copy, Debug)]
pub enum Expect {
    /// Exit 0: the image is written (warnings allowed).
    Renders,
    /// Exit 2 with one error line holding every one of these strings.
    Fails(&'static [&'static str]),
    /// Either of the above.
    Either,
}

/// Renders `scene` at 32×32, 1 spp to `out` (in `cwd`) and checks that it ends well:
/// exit 0, or exit 2 with exactly one error line that names `names` (the file at
/// fault), as `expect` says. Returns the outcome.
pub fn check_case(scene: &Path, names: &str, cwd: &Path, out: &str, expect: Expect) -> Outcome {
    let scene_arg = scene.to_str().expect("UTF-8 path");
    let args = ["render", scene_arg, "-o", out, "--width", "32", "--height", "32", "--spp", "1"];
    let o = run_limited(&args, cwd);
    let label = scene.display();
    match (o.code, expect) {
        (Some(0), Expect::Renders | Expect::Either) => {
            assert!(cwd.join(out).is_file(), "{label}: exit 0 but {out} was not written");
        }
        (Some(2), Expect::Fails(_) | Expect::Either) => {
            let errors = error_lines(&o.stderr);
            assert_eq!(errors.len(), 1, "{label}: expected one error line, got:\n{}", o.stderr);
            let line = errors[0];
            assert!(line.starts_with("snell: "), "{label}: {line}");
            assert!(line.contains(names), "{label}: the error does not name {names}: {line}");
            assert!(!line.contains(".tmp-"), "{label}: the error names a temporary file: {line}");
            if let Expect::Fails(parts) = expect {
                for part in parts {
                    assert!(line.contains(part), "{label}: the error does not say '{part}': {line}");
                }
            }
        }
        (code, expect) => panic!(
            "{label}: exit {code:?}, expected {expect:?} (101 is a panic, 134 an abort, None a signal)\n{}",
            o.stderr
        ),
    }
    o
}

/// Every stored reproduction, by the file the README names, and what it must do.
const STORED: &[(&str, Expect)] = &[
    // An accessor index that points nowhere is a load error naming it.
    ("f_pos_oob/m.gltf", Expect::Fails(&["accessor"])),
    // An embedded image without mimeType: the format is read from its bytes.
    ("f_img_nomime/m.gltf", Expect::Renders),
    // An image with no source at all is a missing texture: a warning, untextured.
    ("f_img_nouri/m.gltf", Expect::Renders),
    // 22000×22000 texels are over the texture budget.
    ("g_img_bomb_gray/m.gltf", Expect::Fails(&["22000×22000"])),
    // A texCoord set the primitive does not have.
    ("g_texcoord_u32max/m.gltf", Expect::Fails(&["texCoord"])),
    // 1000 meshes over the same accessors are one mesh drawn 1000 times.
    ("g_amp_1000meshes/m.gltf", Expect::Renders),
    ("g_amp_instanced_1000/m.gltf", Expect::Renders),
    // An include keeps the model's instances.
    ("t_include_instanced.toml", Expect::Renders),
    // Beyond the coordinates Embree accepts: named, with the limit.
    ("f_cam_2e18.toml", Expect::Fails(&["camera"])),
    ("f_5e17/m.obj", Expect::Either),
    ("o_1e20/m.obj", Expect::Fails(&["extent"])),
    // Latin-1 bytes in a comment (Blender and 3ds Max exporters write them).
    ("f_latin1_comment/m.obj", Expect::Renders),
];

#[test]
fn stored_reproductions_end_cleanly() {
    let Some(dir) = repro_dir("stored_reproductions_end_cleanly") else { return };
    let out = tempfile::tempdir().unwrap();
    let mut seen = Vec::new();
    for &(case, expect) in STORED {
        let path = dir.join(case);
        assert!(path.is_file(), "{} is missing from the repro folder", path.display());
        let o = check_case(&path, case, out.path(), "out.png", expect);
        seen.push(format!("{case}: exit {:?} in {:.1} s", o.code, o.elapsed.as_secs_f64()));
    }
    eprintln!("{}", seen.join("\n"));
    // Every case the folder holds is in the list above, so a new one cannot be missed.
    let mut listed: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "README.md")
        .collect();
    listed.sort();
    for name in listed {
        let tested = STORED.iter().any(|(c, _)| c.split('/').next() == Some(name.as_str()));
        assert!(tested, "repro case {name} is not tested");
    }
}

/// `mkfifo path`.
fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().expect("mkfifo runs").success();
    assert!(ok, "mkfifo {}", path.display());
}

const QUAD_OBJ: &str = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";

/// A FIFO or a device where a file is expected is "not a regular file", at once.
#[test]
fn fifos_and_devices_are_not_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An mtllib that is a FIFO: the material library is skipped with a warning.
    std::fs::write(d.join("fifo-mtl.obj"), format!("mtllib f.mtl\nusemtl m\n{QUAD_OBJ}")).unwrap();
    mkfifo(&d.join("f.mtl"));
    let o = check_case(&d.join("fifo-mtl.obj"), "fifo-mtl.obj", d, "a.png", Expect::Renders);
    assert!(o.stderr.contains("is not a regular file"), "{}", o.stderr);
    // A texture that is a FIFO, from an MTL inside the model's folder.
    std::fs::write(d.join("tex.mtl"), "newmtl m\nKd 1 1 1\nmap_Kd t.png\n").unwrap();
    std::fs::write(d.join("fifo-tex.obj"), format!("mtllib tex.mtl\nusemtl m\n{QUAD_OBJ}")).unwrap();
    mkfifo(&d.join("t.png"));
    let o = check_case(&d.join("fifo-tex.obj"), "t.png", d, "b.png", Expect::Either);
    assert!(o.stderr.contains("is not a regular file"), "{}", o.stderr);
    // A scene file that is a FIFO, and a model that is a character device.
    mkfifo(&d.join("scene.toml"));
    let o = check_case(&d.join("scene.toml"), "scene.toml", d, "c.png", Expect::Fails(&["is not a regular file"]));
    assert!(o.elapsed < Duration::from_secs(5), "took {:?}", o.elapsed);
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    check_case(&d.join("zero.obj"), "zero.obj", d, "d.png", Expect::Fails(&["is not a regular file"]));
    // A scene file whose texture is /dev/zero.
    let toml = "[camera]\neye = [0, 3, 3]\ntarget = [0, 0, 0]\nfov = 40\n\
        [material.m]\ntype = \"phong\"\ntexture = { file = \"/dev/zero\" }\n\
        [[object]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nsize = 2\nmaterial = \"m\"\n\
        [[light]]\ntype = \"point\"\nposition = [0, 3, 0]\nintensity = 10\n";
    std::fs::write(d.join("devtex.toml"), toml).unwrap();
    let o = check_case(&d.join("devtex.toml"), "/dev/zero", d, "e.png", Expect::Either);
    assert!(o.stderr.contains("is not a regular file"), "{}", o.stderr);
}

/// A glTF quad textured with `png` (a file beside it).
fn textured_quad(dir: &Path, name: &str, png: &[u8]) -> PathBuf {
    let positions: [[f32; 3]; 4] = [[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]];
    let uvs: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend(uvs.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend([0u16, 2, 1, 0, 3, 2].iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    std::fs::write(dir.join(format!("{name}.png")), png).unwrap();
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "scene": 0, "scenes": [{ "nodes": [0] }], "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "indices": 2, "material": 0 }] }],
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": format!("{name}.png") }],
        "buffers": [{ "uri": format!("{name}.bin"), "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 32 },
            { "buffer": 0, "byteOffset": 80, "byteLength": 12 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1] },
            { "bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2" },
            { "bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR" }
        ]
    });
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

/// An all-zero PNG of `width`×`height` in `color` (small: zeros compress).
fn zero_png(width: u32, height: u32, color: image::ExtendedColorType) -> Vec<u8> {
    use image::ImageEncoder;
    let bytes_per_pixel = color.bits_per_pixel() as usize / 8;
    let row = vec![0u8; width as usize * bytes_per_pixel];
    let raw: Vec<u8> = row.repeat(height as usize);
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::NoFilter,
    )
    .write_image(&raw, width, height, color)
    .unwrap();
    out
}

/// Small files that decode to huge images: over the budget they are refused with their
/// size; under it they render within the address-space limit.
#[test]
fn image_bombs_are_budgeted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rgba = textured_quad(d, "rgba", &zero_png(11500, 11500, image::ExtendedColorType::Rgba8));
    check_case(&rgba, "rgba.png", d, "a.png", Expect::Fails(&["11500×11500"]));
    let grey = textured_quad(d, "grey", &zero_png(8192, 8192, image::ExtendedColorType::L8));
    check_case(&grey, "grey.png", d, "b.png", Expect::Either);
}

/// An output that cannot be written is refused before the render, naming the output
/// once, with the OS error once, and no temporary file.
#[test]
fn unwritable_output_fails_before_rendering() {
    let Some(dir) = repro_dir("unwritable_output_fails_before_rendering") else { return };
    if !Path::new("/sys/kernel").is_dir() {
        eprintln!("NOTICE: unwritable_output_fails_before_rendering skipped: no /sys");
        return;
    }
    let cwd = tempfile::tempdir().unwrap();
    let scene = dir.join("g_amp_instanced_1000/m.gltf");
    let out = "/sys/snell-test-out.png";
    let o = run_limited(&["render", scene.to_str().unwrap(), "-o", out, "--width", "32", "--height", "32"], cwd.path());
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    let errors = error_lines(&o.stderr);
    assert_eq!(errors.len(), 1, "{}", o.stderr);
    assert_eq!(errors[0].matches(out).count(), 1, "{}", errors[0]);
    assert!(!errors[0].contains(".tmp-"), "{}", errors[0]);
    assert!(!o.stdout.contains("wrote") && !o.stdout.contains("spp"), "rendered first:\n{}", o.stdout);
}
