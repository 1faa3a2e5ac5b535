//! Which files are read, how text in other encodings is read, what the messages say,
//! and what a write leaves behind: only regular files are read (a FIFO is refused, not
//! waited on), Latin-1 OBJ and MTL files load, binary files are refused naming what they
//! are, an output that cannot be written is found before the render with one line
//! naming it, killed writes' temporary files are cleaned up, and IORs that leave n ≥ 1
//! somewhere in 360–830 nm are load errors naming the material and the wavelength.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, SystemTime};

use snell::film::{Film, output};
use snell::scene::Scene;

use crate::util::load_warned;
use snell::shading::material::Model;

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().expect("mkfifo runs").success();
    assert!(ok, "mkfifo {}", path.display());
}

/// Loads `path` on another thread: a loader that blocks on a FIFO fails the test after
/// 10 s instead of hanging it.
fn load(path: &Path) -> Result<(Scene, Vec<String>), String> {
    let (send, receive) = std::sync::mpsc::channel();
    let p = path.to_path_buf();
    std::thread::spawn(move || {
        let _ = send.send(load_warned(&p).map_err(|e| e.to_string()));
    });
    receive.recv_timeout(Duration::from_secs(10)).unwrap_or_else(|_| panic!("loading {} hung", path.display()))
}

fn loads(path: &Path) -> (Scene, Vec<String>) {
    load(path).unwrap_or_else(|e| panic!("{e}"))
}

fn error(path: &Path) -> String {
    match load(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e,
    }
}

/// Sorted file names in `dir`.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

const QUAD: &str = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";

#[test]
fn obj_inputs_that_are_not_regular_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An mtllib that is a FIFO: a warning, the default material.
    let obj = write(d, "fifo-mtl.obj", format!("mtllib f.mtl\nusemtl m\n{QUAD}"));
    mkfifo(&d.join("f.mtl"));
    let (s, w) = loads(&obj);
    assert_eq!(s.materials.len(), 1);
    let o = obj.display();
    assert_eq!(
        w,
        [
            format!("{o}: line 1: mtllib 'f.mtl' is not a regular file (it is a FIFO); default material used"),
            format!("{o}: line 2: usemtl 'm': no such material; default material used"),
        ]
    );
    // A texture that is a FIFO: a warning naming it, the texture dropped.
    let mtl = write(d, "tex.mtl", "newmtl m\nKd 1 1 1\nmap_Kd t.png\n");
    mkfifo(&d.join("t.png"));
    let (s, w) = loads(&write(d, "fifo-tex.obj", format!("mtllib tex.mtl\nusemtl m\n{QUAD}")));
    assert_eq!(
        w,
        [format!(
            "{}: texture 't.png' is not a regular file (it is a FIFO); texture dropped (untextured)",
            mtl.display()
        )]
    );
    let Model::Phong(p) = &s.materials[0].model else { panic!("phong") };
    assert!(p.diffuse_texture.is_none());
    // A texture that is a folder, and one that is missing.
    std::fs::create_dir(d.join("dir.png")).unwrap();
    let mtl = write(d, "dir.mtl", "newmtl m\nmap_Kd dir.png\nnewmtl n\nmap_Kd gone.png\n");
    let (_, w) = loads(&write(d, "dir-tex.obj", format!("mtllib dir.mtl\nusemtl m\n{QUAD}usemtl n\n{QUAD}")));
    let m = mtl.display();
    assert_eq!(
        w,
        [
            format!("{m}: texture 'dir.png' is not a regular file (it is a folder); texture dropped (untextured)"),
            format!("{m}: texture 'gone.png' not found; texture dropped (untextured)"),
        ]
    );
    // The OBJ itself: a character device, a FIFO.
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    let p = d.join("zero.obj");
    assert_eq!(error(&p), format!("{}: is not a regular file (it is a character device)", p.display()));
    let p = d.join("fifo.obj");
    mkfifo(&p);
    assert_eq!(error(&p), format!("{}: is not a regular file (it is a FIFO)", p.display()));
    assert_eq!(error(&d.join("none.obj")), format!("{}: not found", d.join("none.obj").display()));
}

#[test]
fn mtllib_names_with_spaces_and_lists_still_resolve() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "my lib.mtl", "newmtl a\nKd 1 0 0\n");
    write(d, "b.mtl", "newmtl b\nKd 0 1 0\n");
    write(d, "c.mtl", "newmtl c\nKd 0 0 1\n");
    let (s, w) = loads(&write(d, "m.obj", format!("mtllib my lib.mtl\nmtllib b.mtl c.mtl\nusemtl c\n{QUAD}")));
    assert_eq!(w, Vec::<String>::new());
    assert_eq!(s.materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>(), ["c"]);
    let Model::Phong(p) = &s.materials[0].model else { panic!("phong") };
    assert_eq!(p.diffuse, glam::Vec3::new(0.0, 0.0, 1.0));
}

#[test]
fn latin1_obj_and_mtl_files_load_with_their_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // "Créé par Blender" and "Matériau" in Latin-1: é is the single byte 0xE9.
    let mtl = write(d, "m.mtl", b"# Mat\xe9riaux\nnewmtl Mat\xe9riau\nKd 1 0.5 0\n");
    let mut obj = b"# Cr\xe9\xe9 par Blender\nmtllib m.mtl\no Objet_\xe9\nusemtl Mat\xe9riau\n".to_vec();
    obj.extend_from_slice(QUAD.as_bytes());
    let p = write(d, "m.obj", &obj);
    let (s, w) = loads(&p);
    assert_eq!(
        w,
        [
            format!("{}: line 1: not UTF-8; non-UTF-8 bytes read as Latin-1", p.display()),
            format!("{}: line 1: not UTF-8; non-UTF-8 bytes read as Latin-1", mtl.display()),
        ]
    );
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].name, "Matériau");
    let Model::Phong(ph) = &s.materials[0].model else { panic!("phong") };
    assert_eq!(ph.diffuse, glam::Vec3::new(1.0, 0.5, 0.0));
    assert_eq!(s.surfaces.len(), 1);
    assert_eq!(s.surfaces[0].material, 0);
    // The same in UTF-8: no warning, the same name.
    write(d, "u.mtl", "newmtl Matériau\nKd 1 0.5 0\n");
    let (s, w) = loads(&write(d, "u.obj", format!("# Créé par Blender\nmtllib u.mtl\nusemtl Matériau\n{QUAD}")));
    assert_eq!((s.materials[0].name.as_str(), w), ("Matériau", vec![]));
    // A Latin-1 byte after the first 64 KiB: the same, with its line.
    let mut late = "# padding\n".repeat(7000).into_bytes();
    late.extend_from_slice(b"# \xe9\n");
    late.extend_from_slice(QUAD.as_bytes());
    let p = write(d, "late.obj", &late);
    assert_eq!(loads(&p).1, [format!("{}: line 7001: not UTF-8; non-UTF-8 bytes read as Latin-1", p.display())]);
}

#[test]
fn the_stored_latin1_reproduction_loads() {
    // As tests/repro.rs finds it: SNELL_REPRO, else repro/ beside SNELL_ASSETS.
    let dir =
        std::env::var_os("SNELL_REPRO").map(PathBuf::from).unwrap_or_else(|| match std::env::var_os("SNELL_ASSETS") {
            Some(a) => PathBuf::from(a).join("../repro"),
            None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/repro"),
        });
    let p = dir.join("f_latin1_comment/m.obj");
    if !p.is_file() {
        assert!(std::env::var_os("CI").is_none(), "{} is missing", p.display());
        eprintln!("NOTICE: the_stored_latin1_reproduction_loads skipped: {} not found", p.display());
        return;
    }
    let (s, w) = loads(&p);
    assert_eq!(w, [format!("{}: line 1: not UTF-8; non-UTF-8 bytes read as Latin-1", p.display())]);
    let snell::geom::Shape::Triangles(mesh) = &s.shapes[0] else { panic!("triangles") };
    assert_eq!(mesh.len(), 2);
}

#[test]
fn binary_files_are_still_refused_as_obj_and_mtl() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: [(&str, &[u8], &str); 6] = [
        ("png", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR", "a PNG image"),
        ("glb", b"glTF\x02\0\0\0", "a binary glTF (.glb) file"),
        ("zip", b"PK\x03\x04\x14\0\0\0", "a ZIP archive"),
        ("elf", b"\x7fELF\x02\x01\x01\0", "an executable"),
        ("gz", b"\x1f\x8b\x08\x08v 1 2 3", "a gzip archive"),
        ("nul", b"v 1 2 3\nv\0\0\0", "binary data"),
    ];
    for (name, bytes, what) in cases {
        let p = write(d, &format!("{name}.obj"), bytes);
        assert_eq!(error(&p), format!("{}: not an OBJ file: it looks like {what}", p.display()));
    }
    // No NUL and no magic, but a control byte in nine: random or compressed bytes.
    let noise: Vec<u8> = (1..=255u8).cycle().take(4096).collect();
    let p = write(d, "noise.obj", &noise);
    assert_eq!(error(&p), format!("{}: not an OBJ file: it looks like binary data", p.display()));
    // An mtllib that is a PNG: a warning saying so.
    write(d, "p.mtl", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
    let p = write(d, "m.obj", format!("mtllib p.mtl\n{QUAD}"));
    assert_eq!(
        loads(&p).1,
        [format!(
            "{}: line 1: mtllib 'p.mtl' is not an MTL file: it looks like a PNG image; default material used",
            p.display()
        )]
    );
}

/// A scene file with one dielectric whose `ior` is `ior` (line 3, column 7).
fn ior_scene(dir: &Path, ior: &str) -> PathBuf {
    let text = format!(
        "[material.glass]\ntype = \"dielectric\"\nior = {ior}\n\
         [[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"glass\"\n\
         [[light]]\ntype = \"point\"\nposition = [0, 3, 0]\nintensity = 10\n"
    );
    write(dir, "scene.toml", text)
}

fn ior_error(dir: &Path, ior: &str) -> String {
    let p = ior_scene(dir, ior);
    error(&p).replacen(&p.display().to_string(), "scene.toml", 1)
}

#[test]
fn bad_iors_in_scene_files_are_errors_naming_material_and_wavelength() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_eq!(
        ior_error(d, "{ sellmeier = { b = [1.0, 0.2, 1.0], c = [0.006, 0.1697, 100.0] } }"),
        "scene.toml:3:7: material `glass`: ior: Sellmeier IOR has a pole at 412 nm (C₂ = 0.1697 µm²), inside 360–830 nm"
    );
    // n(830 nm) = 0.9 + 0.01/0.83² = 0.9145.
    assert_eq!(
        ior_error(d, "{ cauchy = { a = 0.9, b = 0.01, c = 0.0 } }"),
        "scene.toml:3:7: material `glass`: ior: Cauchy IOR gives n = 0.9145 < 1 at 830 nm \
         (n must be at least 1 over 360–830 nm)"
    );
    assert_eq!(
        ior_error(d, "{ abbe = { n_d = 0.9, v_d = 20.0 } }"),
        "scene.toml:3:7: material `glass`: ior: Abbe IOR has n_d = 0.9 < 1 (n must be at least 1 over 360–830 nm)"
    );
    // Real glasses, the presets and a relative index load.
    for good in
        ["\"bk7\"", "\"diamond\"", "\"water\"", "\"fused_silica\"", "0.75", "{ abbe = { n_d = 1.5168, v_d = 64.17 } }"]
    {
        let (s, _) = loads(&ior_scene(d, good));
        assert_eq!(s.materials.iter().filter(|m| m.name == "glass").count(), 1, "{good}");
    }
}

#[test]
fn unwritable_and_odd_outputs_are_named_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let film = Film::new(2, 2);
    // A folder that does not exist, a folder in the way, a FIFO in the way (not waited on).
    let p = d.join("missing/out.png");
    let e = film.write(&p).unwrap_err().to_string();
    assert_eq!(e, format!("cannot write {}: folder {} does not exist", p.display(), d.join("missing").display()));
    std::fs::create_dir(d.join("dir.png")).unwrap();
    let e = output::check_writable(&d.join("dir.png")).unwrap_err().to_string();
    assert_eq!(e, format!("cannot write {}: is not a regular file (it is a folder)", d.join("dir.png").display()));
    mkfifo(&d.join("fifo.png"));
    let e = film.write(&d.join("fifo.png")).unwrap_err().to_string();
    assert_eq!(e, format!("cannot write {}: is not a regular file (it is a FIFO)", d.join("fifo.png").display()));
    // A place the OS refuses: named as given, never the temporary file.
    if Path::new("/sys/kernel").is_dir() {
        let e = output::check_writable(Path::new("/sys/snell-out.png")).unwrap_err();
        assert_eq!(e.to_string(), "cannot write /sys/snell-out.png: Permission denied (os error 13)");
        // The OS error is in the message, not also a source that would print it twice.
        assert!(std::error::Error::source(&e).is_none());
        let e = film.write(Path::new("/sys/snell-out.png")).unwrap_err().to_string();
        assert_eq!(e, "cannot write /sys/snell-out.png: Permission denied (os error 13)");
    }
    assert_eq!(listing(d), ["dir.png", "fifo.png"], "nothing left behind");
    // A symbolic link is kept, and its target replaced.
    std::fs::create_dir(d.join("renders")).unwrap();
    std::os::unix::fs::symlink("renders/latest.png", d.join("link.png")).unwrap();
    film.write(&d.join("link.png")).unwrap();
    assert!(std::fs::symlink_metadata(d.join("link.png")).unwrap().file_type().is_symlink());
    assert!(d.join("renders/latest.png").is_file());
    film.write(&d.join("link.png")).unwrap();
    assert_eq!(listing(&d.join("renders")), ["latest.png"]);
}

#[cfg(feature = "cli")]
/// `snell ARGS` in `cwd`: exit code, stdout, stderr.
fn snell(args: &[&str], cwd: &Path) -> (Option<i32>, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_snell")).args(args).current_dir(cwd).output().expect("snell runs");
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[cfg(feature = "cli")]
#[test]
fn the_cli_names_files_once_and_checks_the_output_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "quad.obj", QUAD);
    let small = ["--width", "8", "--height", "8", "--spp", "1"];
    let run = |scene: &str, out: &str| {
        let mut args = vec!["render", scene, "-o", out];
        args.extend(small);
        snell(&args, d)
    };
    // An unwritable output: refused before loading or rendering, one line.
    if Path::new("/sys/kernel").is_dir() {
        assert_eq!(
            run("quad.obj", "/sys/snell-cli-out.png"),
            (
                Some(2),
                String::new(),
                "snell: cannot write /sys/snell-cli-out.png: Permission denied (os error 13)\n".into()
            )
        );
    }
    assert_eq!(
        run("quad.obj", "nope/out.png"),
        (Some(2), String::new(), "snell: cannot write nope/out.png: folder nope does not exist\n".into())
    );
    // A load error names its file once, at its place; the existing output is untouched
    // and the output check left nothing behind.
    write(d, "out.png", "what the user had");
    write(d, "bad.obj", "v 0 0 0\nv 1 0\nf 1 2 3\n");
    assert_eq!(
        run("bad.obj", "out.png"),
        (Some(2), String::new(), "snell: bad.obj:2: bad vertex position (v needs 3 numbers)\n".into())
    );
    assert_eq!(run("gone.obj", "out.png").2, "snell: gone.obj: not found\n");
    assert_eq!(std::fs::read_to_string(d.join("out.png")).unwrap(), "what the user had");
    assert_eq!(listing(d), ["bad.obj", "out.png", "quad.obj"]);
    // And a render replaces it, leaving nothing else.
    let (code, stdout, stderr) = run("quad.obj", "out.png");
    assert_eq!((code, stderr.as_str()), (Some(0), ""));
    assert!(stdout.ends_with("wrote out.png\n"), "{stdout}");
    assert_eq!(listing(d), ["bad.obj", "out.png", "quad.obj"]);
    // The render's warnings are printed, one line each.
    let (code, stdout, stderr) = snell(&["render", "quad.obj", "-o", "out.png", "--height", "6", "--spp", "5"], d);
    assert_eq!(
        (code, stderr.as_str()),
        (Some(0), "warning: spp 5 is not a square: 9 samples per pixel are taken (3×3 stratified)\n")
    );
    assert!(stdout.starts_with("640×6, 5 spp, "), "{stdout}");
}

/// A process ID no process can have: above Linux's PID_MAX_LIMIT (2²²).
const DEAD_PID: u32 = (1 << 22) + 1;

/// Makes an empty file `name` in `dir`, last modified `age` ago.
fn aged(dir: &Path, name: &str, age: Duration) {
    let file = std::fs::File::create(dir.join(name)).unwrap();
    file.set_modified(SystemTime::now() - age).unwrap();
}

#[test]
fn stale_temporaries_of_dead_processes_are_removed_and_others_kept() {
    if !Path::new("/proc/self").is_dir() {
        eprintln!("NOTICE: stale_temporaries_of_dead_processes_are_removed_and_others_kept skipped: no /proc");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let old = Duration::from_secs(3600);
    let me = std::process::id();
    aged(d, &format!(".out.png.tmp-{DEAD_PID}-0"), old); // removed: dead and idle
    aged(d, &format!(".out.png.tmp-{DEAD_PID}-1"), Duration::ZERO); // kept: fresh (a writer elsewhere?)
    aged(d, &format!(".out.png.tmp-{me}-7"), old); // kept: this process
    aged(d, ".out.png.tmp-1-3", old); // kept: PID 1 lives
    for other in [
        format!(".out.png.tmp-{DEAD_PID}-0.bak"),
        format!(".out.png.tmp-0{DEAD_PID}-0"),
        format!(".out.png.tmp-{DEAD_PID}"),
        format!(".out.png.tmp-{DEAD_PID}-x"),
        format!("out.png.tmp-{DEAD_PID}-0"),
        format!(".other.png.tmp-{DEAD_PID}-0"),
    ] {
        aged(d, &other, old); // kept: not our pattern for out.png
    }
    std::fs::create_dir(d.join(format!(".out.png.tmp-{DEAD_PID}-2"))).unwrap(); // kept: a folder
    let before = listing(d);
    Film::new(2, 2).write(&d.join("out.png")).unwrap();
    let mut expected: Vec<String> = before.into_iter().filter(|n| *n != format!(".out.png.tmp-{DEAD_PID}-0")).collect();
    expected.push("out.png".into());
    expected.sort();
    assert_eq!(listing(d), expected);
    // The check before a render cleans up too.
    aged(d, &format!(".out.png.tmp-{DEAD_PID}-9"), old);
    output::check_writable(&d.join("out.png")).unwrap();
    assert_eq!(listing(d), expected);
}

/// The environment variable that runs [`abandoned_writes_leave_no_temporary_file`]'s
/// body, in a child process: `abandon_writes` is process-wide, and other tests write.
const ABANDON_IN: &str = "SNELL_TEST_ABANDON_IN";

#[test]
fn abandoned_writes_leave_no_temporary_file() {
    let Some(dir) = std::env::var_os(ABANDON_IN).map(PathBuf::from) else {
        let dir = tempfile::tempdir().unwrap();
        let name = "files_and_messages::abandoned_writes_leave_no_temporary_file";
        let o = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", name, "--test-threads=1", "--nocapture"])
            .env(ABANDON_IN, dir.path())
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success() && out.contains("1 passed"), "{out}\n{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(listing(dir.path()), ["out.png"]);
        return;
    };
    // What a second Ctrl-C during the write does: the write fails, the output the user
    // had is untouched, and no temporary file is left.
    let path = dir.join("out.png");
    std::fs::write(&path, "what the user had").unwrap();
    let e = output::write_atomic(&path, |w| {
        std::io::Write::write_all(w, b"half an image").unwrap();
        assert_eq!(listing(&dir).len(), 2, "the temporary file is there");
        output::abandon_writes();
        Ok(())
    })
    .unwrap_err();
    assert_eq!(e.to_string(), format!("cannot write {}: the write was abandoned", path.display()));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "what the user had");
    assert_eq!(listing(&dir), ["out.png"]);
    // The next write works.
    Film::new(2, 2).write(&path).unwrap();
    assert_eq!(image::open(&path).unwrap().width(), 2);
}

#[cfg(feature = "cli")]
#[test]
fn compare_reports_the_error_and_the_mean_colours_of_a_region() {
    use snell::color::Rgb;
    use snell::film::Film;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (mut a, mut b) = (Film::new(4, 2), Film::new(4, 2));
    for x in 0..4 {
        for y in 0..2 {
            a.set_pixel(x, y, Rgb::splat(0.5));
            b.set_pixel(x, y, Rgb::splat(if x < 2 { 0.5 } else { 0.25 }));
        }
    }
    a.write(&d.join("a.exr")).unwrap();
    b.write(&d.join("b.exr")).unwrap();
    // The left half is the same: no error, mean colours equal.
    let (code, out, _) = snell(&["compare", "a.exr", "b.exr", "--crop", "0,0,2,2"], d);
    assert_eq!(code, Some(0));
    assert!(out.starts_with("mean ꟻLIP 0.0000, visible-error pixels 0.000%"), "{out}");
    assert!(out.contains("(ratio 1.0000 1.0000 1.0000)"), "{out}");
    // The whole image: the right half is twice as bright in the test, so the mean is
    // 0.5 against 0.375, RMSE √(½·0.25²) = 0.1768.
    let (code, out, _) = snell(&["compare", "a.exr", "b.exr"], d);
    assert_eq!(code, Some(0));
    assert!(out.contains("RMSE 1.7678e-1") && out.contains("(ratio 1.3333 1.3333 1.3333)"), "{out}");
    // A region outside the image, and a missing file, are one-line errors naming it.
    let (code, _, err) = snell(&["compare", "a.exr", "b.exr", "--crop", "0,0,5,2"], d);
    assert_eq!(code, Some(2));
    assert!(err.contains("a.exr: --crop 0,0,5,2 is outside its 4×2 pixels"), "{err}");
    let (code, _, err) = snell(&["compare", "a.exr", "missing.exr"], d);
    assert_eq!((code, err.lines().count()), (Some(2), 1), "{err}");
    assert!(err.contains("missing.exr"), "{err}");
}

#[cfg(feature = "cli")]
#[test]
fn environment_light_from_the_command_line_replaces_the_default_lights() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "quad.obj", QUAD);
    let rays = |extra: &[&str]| {
        let mut args = vec!["render", "quad.obj", "-o", "out.exr", "--width", "8", "--height", "8", "--spp", "1"];
        args.extend(extra);
        let (code, out, err) = snell(&args, d);
        assert_eq!(code, Some(0), "{err}");
        let line = out.lines().find(|l| l.starts_with("rays: ")).expect("a rays line").to_string();
        let number = |what: &str| -> u64 {
            let before = line.split(&format!(" {what}")).next().unwrap();
            before.rsplit([' ', ',']).next().unwrap().parse().unwrap()
        };
        (number("camera"), number("shadow"))
    };
    // The default key and fill: at most two shadow rays per camera ray; the sky lighting
    // the quad instead: 5 per hit, so a multiple of 5, and more than the rig's.
    let (camera, rig) = rays(&[]);
    let (_, sky) = rays(&["--environment", "0.5", "--environment-light", "5"]);
    assert!(rig <= 2 * camera && rig > 0 && sky % 5 == 0 && sky > rig, "rig {rig}, sky {sky}");
    let (_, backdrop) = rays(&["--environment", "0.5"]);
    assert_eq!(backdrop, rig, "a backdrop alone keeps the key and fill");
    let (code, _, err) = snell(&["render", "quad.obj", "-o", "o.png", "--environment-light"], d);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.trim(), "snell: --environment-light: the scene has no environment (give --environment FILE|COLOR)");
}
