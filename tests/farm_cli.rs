//! `snell render --part`, `snell merge` and `--resume`, through the command line: the
//! merged file is the single render's file byte for byte; a render stopped by SIGINT,
//! SIGTERM, SIGUSR1 or SIGKILL resumes to the same bytes; mismatched sets are refused by name.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use snell::film::parts;

const SMALL: &[&str] = &["--width", "96", "--height", "54", "--spp", "4"];

fn snell(args: &[&str], cwd: &Path) -> (Option<i32>, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_snell")).args(args).current_dir(cwd).output().expect("snell runs");
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn ok(args: &[&str], cwd: &Path) -> String {
    let (code, out, err) = snell(args, cwd);
    assert_eq!(code, Some(0), "snell {args:?}: {err}");
    out
}

fn with(base: &[&str], more: &[&str]) -> Vec<String> {
    base.iter().chain(more).map(|s| (*s).to_string()).collect()
}

fn run(args: &[String], cwd: &Path) -> String {
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>(), cwd)
}

fn read(path: PathBuf) -> Vec<u8> {
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn merged_parts_are_the_single_render_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(&with(&["render", "showcase", "-o", "local.exr"], SMALL), d);
    run(&with(&["render", "showcase", "-o", "local.png"], SMALL), d);
    for k in 0..3 {
        run(&with(&["render", "showcase", "--part", &format!("{k}/3"), "-o", &format!("p{k}.exr")], SMALL), d);
    }
    // Any order; EXR is the single render's file, PNG its image.
    ok(&["merge", "p2.exr", "p0.exr", "p1.exr", "-o", "merged.exr"], d);
    ok(&["merge", "p1.exr", "p2.exr", "p0.exr", "-o", "merged.png"], d);
    assert!(read(d.join("merged.exr")) == read(d.join("local.exr")), "merged EXR is the single render's file");
    assert!(read(d.join("merged.png")) == read(d.join("local.png")));
    let (_, info) = parts::read_part(&d.join("p1.exr")).unwrap();
    assert_eq!((info.part, info.parts, info.width, info.height, info.tile_size), (1, 3, 96, 54, 16));
    assert_eq!(info.scene, "built-in showcase");
    assert_eq!(info.scene_hash.len(), 64);
    assert!(info.settings.contains("spp: 4") && info.settings.contains("threads: 0"), "{}", info.settings);
    assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
    assert_eq!(info.done, info.wanted());
}

#[test]
fn merge_refuses_sets_that_are_not_one_image() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for k in 0..3 {
        run(&with(&["render", "showcase", "--part", &format!("{k}/3"), "-o", &format!("p{k}.exr")], SMALL), d);
    }
    run(
        &["render", "showcase", "--width", "96", "--height", "54", "--spp", "9", "--part", "1/3", "-o", "q1.exr"]
            .map(String::from),
        d,
    );
    let refused = |args: &[&str]| {
        let (code, _, err) = snell(args, d);
        assert_eq!(code, Some(2), "{args:?}");
        assert!(!d.join("m.exr").exists(), "no image is written");
        err.trim().to_string()
    };
    assert_eq!(
        refused(&["merge", "p0.exr", "p2.exr", "-o", "m.exr"]),
        "snell: merge: part 1 of 3 missing (of the scene in p0.exr)"
    );
    assert_eq!(
        refused(&["merge", "p0.exr", "q1.exr", "p2.exr", "-o", "m.exr"]),
        "snell: q1.exr: part 1/3 does not match p0.exr: a setting is 'spp: 9', not 'spp: 4'"
    );
    assert_eq!(
        refused(&["merge", "p0.exr", "p1.exr", "p1.exr", "p2.exr", "-o", "m.exr"]),
        "snell: p1.exr: part 1/3 is given twice (also p1.exr)"
    );
    run(&with(&["render", "showcase", "-o", "whole.exr"], SMALL), d);
    let e = refused(&["merge", "p0.exr", "whole.exr", "-o", "m.exr"]);
    assert!(e.contains("whole.exr") && e.contains("not a snell part file"), "{e}");
    // A scene file's content is in the hash: the same file name, other content.
    let scene = |spp: &str| {
        format!(
            "[render]\nwidth = 32\nheight = 16\nspp = {spp}\n[material.grey]\ntype = \"phong\"\ndiffuse = 0.5\n\
             [[object]]\ntype = \"sphere\"\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"grey\"\n"
        )
    };
    std::fs::write(d.join("s.toml"), scene("1")).unwrap();
    ok(&["render", "s.toml", "--part", "0/2", "-o", "s0.exr"], d);
    std::fs::write(d.join("s.toml"), scene("1 # edited")).unwrap();
    ok(&["render", "s.toml", "--part", "1/2", "-o", "s1.exr"], d);
    let e = refused(&["merge", "s0.exr", "s1.exr", "-o", "m.exr"]);
    assert!(e.starts_with("snell: s1.exr: part 1/2 does not match s0.exr: scene content is '"), "{e}");
}

/// Starts a render slow enough to be stopped in the middle (checkpointing every
/// second), and waits for its first checkpoint.
fn start_slow(d: &Path, out: &str) -> Child {
    let args = ["render", "showcase", "--width", "480", "--height", "270", "--spp", "36", "--threads", "1"];
    let child = Command::new(env!("CARGO_BIN_EXE_snell"))
        .args(args)
        .args(["--checkpoint", "1", "-o", out])
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = d.join(snell::film::partial_path(Path::new(out)));
    let start = Instant::now();
    while !partial.exists() {
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint after two minutes");
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

fn signal(child: &Child, sig: &str) {
    let status = Command::new("kill").args([sig, &child.id().to_string()]).status().unwrap();
    assert!(status.success());
}

#[test]
fn renders_stopped_by_signals_resume_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let slow = ["render", "showcase", "--width", "480", "--height", "270", "--spp", "36", "--threads", "1"];
    let stops = [
        ("-INT", "int.exr", Some(2)),
        ("-TERM", "term.exr", Some(2)),
        ("-USR1", "usr1.exr", Some(2)),
        ("-KILL", "kill.exr", None),
    ];
    for (sig, out, code) in stops {
        let child = start_slow(d, out);
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), code, "{sig}: {err}");
        assert!(!d.join(out).exists(), "{sig}: no finished image");
        let partial = d.join(snell::film::partial_path(Path::new(out)));
        let (_, info) = parts::read_part(&partial).unwrap();
        let (held, wanted) = info.progress();
        assert!(held > 0 && held < wanted, "{sig}: {held} of {wanted} tiles kept");
        if sig != "-KILL" {
            assert!(err.contains(&format!("interrupted after {held}/{wanted} tiles")), "{sig}: {err}");
        }
        let said = ok(&[&slow[..], &["-o", out, "--resume"]].concat(), d);
        assert!(
            said.contains(&format!(
                "resuming from {}: {held} of {wanted} tiles done",
                snell::film::partial_path(Path::new(out)).display()
            )),
            "{said}"
        );
        assert!(!partial.exists(), "{sig}: the checkpoint is removed once the image is written");
    }
    ok(&[&slow[..], &["-o", "whole.exr"]].concat(), d);
    for out in ["int.exr", "term.exr", "usr1.exr", "kill.exr"] {
        assert!(read(d.join(out)) == read(d.join("whole.exr")), "{out}: resumed render is the uninterrupted one");
    }
}

#[test]
fn resume_refuses_another_renders_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(&with(&["render", "showcase", "--part", "0/2", "-o", "p0.exr"], SMALL), d);
    let (code, _, err) = snell(
        &[&["render", "showcase", "--resume", "p0.exr", "--part", "0/2", "--spp", "9", "-o", "x.exr"][..], &SMALL[..4]]
            .concat(),
        d,
    );
    assert_eq!(code, Some(2));
    assert_eq!(
        err.trim(),
        "snell: p0.exr: cannot resume: it is of another render (a setting is 'spp: 4', not 'spp: 9')"
    );
    let (code, _, err) = snell(
        &with(&["render", "showcase", "--resume", "p0.exr", "--part", "1/2", "-o", "x.exr"], SMALL)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
        d,
    );
    assert_eq!(code, Some(2));
    assert_eq!(err.trim(), "snell: p0.exr: cannot resume: it is of another render (part is '0/2', not '1/2')");
    // A complete part resumed renders nothing and writes the same part.
    let said = run(&with(&["render", "showcase", "--resume", "p0.exr", "--part", "0/2", "-o", "again.exr"], SMALL), d);
    assert!(said.contains("resuming from p0.exr: ") && !said.contains("spp,"), "{said}");
    assert!(read(d.join("again.exr")) == read(d.join("p0.exr")));
    // A bare --resume without a checkpoint renders from the start.
    run(&with(&["render", "showcase", "--resume", "-o", "fresh.exr"], SMALL), d);
    assert!(d.join("fresh.exr").exists());
}

#[test]
fn part_auto_reads_the_schedulers_index() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let auto = |vars: &[(&str, &str)], extra: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_snell"));
        c.args(["render", "showcase", "--part", "auto", "-o", "a-{part}.exr"]).args(SMALL).args(extra).current_dir(d);
        for v in [
            "SLURM_ARRAY_TASK_ID",
            "SLURM_ARRAY_TASK_COUNT",
            "SLURM_ARRAY_TASK_MIN",
            "SLURM_ARRAY_TASK_MAX",
            "JOB_COMPLETION_INDEX",
        ] {
            c.env_remove(v);
        }
        c.envs(vars.iter().copied());
        let o = c.output().unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).trim().to_string())
    };
    assert_eq!(auto(&[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "2")], &[]).0, Some(0));
    assert_eq!(auto(&[("JOB_COMPLETION_INDEX", "0")], &["--parts", "2"]).0, Some(0));
    let (_, info) = parts::read_part(&d.join("a-1.exr")).unwrap();
    assert_eq!((info.part, info.parts), (1, 2));
    ok(&["merge", "a-0.exr", "a-1.exr", "-o", "m.exr"], d);
    run(&with(&["render", "showcase", "-o", "whole.exr"], SMALL), d);
    assert!(read(d.join("m.exr")) == read(d.join("whole.exr")));
    assert_eq!(
        auto(&[], &[]),
        (
            Some(2),
            "snell: --part auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set (give --part K/N)".into()
        )
    );
    let (code, err) = snell(&["render", "showcase", "--part", "0/2", "-o", "p.png"], d).into_code_err();
    assert_eq!((code, err.as_str()), (Some(2), "snell: --part: p.png must be .exr, a part file for snell merge"));
}

trait CodeErr {
    fn into_code_err(self) -> (Option<i32>, String);
}

impl CodeErr for (Option<i32>, String, String) {
    fn into_code_err(self) -> (Option<i32>, String) {
        (self.0, self.2.trim().to_string())
    }
}

/// A scene file with two named cameras.
const TWO_CAMERAS: &str = r#"
[[camera]]
name = "Front"
eye = [0, 1, 5]
target = [0, 0.5, 0]
fov = 40

[[camera]]
name = "Side"
eye = [5, 1, 0]
target = [0, 0.5, 0]
fov = 40

[render]
width = 40
height = 24
spp = 1

[material.red]
type = "phong"
diffuse = [0.8, 0.1, 0.1]

[[object]]
type = "sphere"
center = [0, 0.5, 0]
radius = 0.5
material = "red"

[[object]]
type = "sphere"
center = [1, 0.3, 0]
radius = 0.3
material = "red"
"#;

#[test]
fn frames_and_parts_span_a_job_array() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("two.toml"), TWO_CAMERAS).unwrap();
    ok(&["render", "two.toml", "--camera", "Side", "-o", "side.exr"], d);
    ok(&["render", "two.toml", "--camera", "1", "-o", "one.exr"], d);
    ok(&["render", "two.toml", "-o", "front.exr"], d);
    assert!(read(d.join("side.exr")) == read(d.join("one.exr")), "by name and by index");
    assert!(read(d.join("side.exr")) != read(d.join("front.exr")));
    // 2 cameras × 3 parts: task T renders part T mod 3 of camera T / 3.
    for t in 0..6 {
        let o = Command::new(env!("CARGO_BIN_EXE_snell"))
            .args(["render", "two.toml", "--part", "auto", "--camera", "all", "-o", "f{camera}-p{part}.exr"])
            .env("SLURM_ARRAY_TASK_ID", t.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "6")
            .current_dir(d)
            .output()
            .unwrap();
        assert!(o.status.success(), "task {t}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let (_, info) = parts::read_part(&d.join("f1-p2.exr")).unwrap();
    assert_eq!((info.camera.as_str(), info.part, info.parts), ("1 'Side'", 2, 3));
    ok(&["merge", "f0-p0.exr", "f0-p1.exr", "f0-p2.exr", "-o", "f0.exr"], d);
    ok(&["merge", "f1-p0.exr", "f1-p1.exr", "f1-p2.exr", "-o", "f1.exr"], d);
    assert!(read(d.join("f0.exr")) == read(d.join("front.exr")));
    assert!(read(d.join("f1.exr")) == read(d.join("side.exr")));
    let (code, _, err) = snell(&["merge", "f0-p0.exr", "f1-p1.exr", "f0-p2.exr", "-o", "x.exr"], d);
    assert_eq!(code, Some(2));
    assert_eq!(
        err.trim(),
        "snell: f1-p1.exr: part 1/3 does not match f0-p0.exr: camera is '1 'Side'', not '0 'Front''"
    );
    let (code, _, err) = snell(&["render", "two.toml", "--camera", "Top", "-o", "x.exr"], d);
    assert_eq!(code, Some(2));
    assert_eq!(err.trim(), "snell: --camera Top: no camera 'Top'; the scene's cameras: 0 'Front', 1 'Side'");
    let (_, _, err) = snell(&["render", "two.toml", "--camera", "all", "-o", "x.exr"], d);
    assert_eq!(err.trim(), "snell: --camera all: spreads the cameras over a job array's tasks, with --part auto");
}
