//! Models that are not Y-up: `--up` (`LoadOptions::up`) on a bare model and `up` on a
//! scene file's include turn the model's up axis to +Y before it is framed; without
//! them the model stays Y-up, and a model that looks Z-up gets a hint naming the flag.

use std::path::{Path, PathBuf};

use glam::Vec3;
use snell::scene::load::UpAxis;
use snell::scene::{self, LoadOptions, Scene};

/// A "statue" written Z-up: a box 0.4 wide (x), 0.3 deep (y) and 2 tall (z), standing
/// on z = 0.
fn statue(dir: &Path) -> PathBuf {
    let (x, y, z) = (0.2, 0.15, 2.0);
    let mut obj = String::new();
    for (i, j, k) in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)] {
        let c = |b: i32, h: f64, lo: f64| if b == 1 { h } else { lo };
        obj += &format!("v {} {} {}\n", c(i, x, -x), c(j, y, -y), c(k, z, 0.0));
    }
    for f in
        ["1 3 2", "1 4 3", "5 6 7", "5 7 8", "1 2 6", "1 6 5", "2 3 7", "2 7 6", "3 4 8", "3 8 7", "4 1 5", "4 5 8"]
    {
        obj += &format!("f {f}\n");
    }
    let path = dir.join("statue.obj");
    std::fs::write(&path, obj).unwrap();
    path
}

fn load(path: &Path, up: Option<UpAxis>) -> snell::Result<scene::Loaded> {
    scene::load(path, &LoadOptions { up, ..LoadOptions::default() })
}

fn extent(s: &Scene) -> Vec3 {
    let b = s.bounds();
    b.max - b.min
}

#[test]
fn a_z_up_model_stands_up_with_up_z_and_gets_a_hint_without() {
    let dir = tempfile::tempdir().unwrap();
    let path = statue(dir.path());
    let plain = load(&path, None).unwrap();
    assert!((extent(&plain.scene) - Vec3::new(0.4, 0.3, 2.0)).abs().max_element() < 1e-6);
    let hint = plain.warnings.iter().find(|w| w.contains("--up z")).expect("a hint");
    assert!(hint.contains("statue.obj") && hint.contains("6.7 times longer along z than tall along y"), "{hint}");
    let up = load(&path, Some(UpAxis::Z)).unwrap();
    assert!(up.warnings.iter().all(|w| !w.contains("--up")), "{:?}", up.warnings);
    // (x, y, z) → (x, z, −y): 2 tall along y, standing on y = 0, facing the camera.
    let b = up.scene.bounds();
    assert!((extent(&up.scene) - Vec3::new(0.4, 2.0, 0.3)).abs().max_element() < 1e-6);
    assert!(b.min.y.abs() < 1e-6 && (b.max.y - 2.0).abs() < 1e-6);
    // Framed after turning: the default camera looks at the statue's middle from the front.
    let eye = up.scene.camera.as_ref().unwrap().to_world.w_axis.truncate();
    assert!(eye.z > 2.0 && (eye.y - 1.0).abs() < 1.5, "{eye}");
    // -z is the opposite turn.
    let down = load(&path, Some(UpAxis::NegZ)).unwrap();
    assert!((down.scene.bounds().min.y + 2.0).abs() < 1e-6);
}

#[test]
fn a_scene_files_include_takes_up_before_its_transform() {
    let dir = tempfile::tempdir().unwrap();
    statue(dir.path());
    let scene_file = |extra: &str| {
        let path = dir.path().join("s.toml");
        let text =
            format!("[camera]\neye = [0, 1, 6]\ntarget = [0, 1, 0]\n\n[[include]]\nfile = \"statue.obj\"\n{extra}\n");
        std::fs::write(&path, text).unwrap();
        path
    };
    let s = load(&scene_file("up = \"z\"\ntransform = { translate = [5, 0, 0] }"), None).unwrap().scene;
    let b = s.bounds();
    assert!((extent(&s) - Vec3::new(0.4, 2.0, 0.3)).abs().max_element() < 1e-6);
    assert!((b.min - Vec3::new(4.8, 0.0, -0.15)).abs().max_element() < 1e-6, "{b:?}");
    let e = load(&scene_file("up = \"w\""), None).unwrap_err().to_string();
    assert!(e.ends_with("s.toml:7:6: unknown up axis 'w' (expected y, -y, z, -z, x or -x)"), "{e}");
    let e = load(&scene_file(""), Some(UpAxis::Z)).unwrap_err().to_string();
    assert!(
        e.ends_with("s.toml: an up axis (z) is for a bare model; in a scene file give it on the include (up = \"z\")"),
        "{e}"
    );
}

#[cfg(feature = "cli")]
#[test]
fn the_cli_takes_up_for_a_model_and_refuses_it_for_a_built_in_scene() {
    let dir = tempfile::tempdir().unwrap();
    statue(dir.path());
    let snell = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_snell"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .expect("snell runs");
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let small = ["--width", "8", "--height", "8", "--spp", "1"];
    let (code, err) = snell(&[&["render", "statue.obj", "--up", "z", "-o", "s.png"][..], &small].concat());
    assert_eq!(code, Some(0), "{err}");
    assert!(!err.contains("--up z"), "no hint once the axis is given: {err}");
    let (code, err) = snell(&[&["render", "statue.obj", "-o", "s.png"][..], &small].concat());
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("statue.obj: the model is 6.7 times longer along z than tall along y"), "{err}");
    let (code, err) = snell(&["render", "showcase", "--up", "z", "-o", "s.png"]);
    assert_eq!((code, err.as_str()), (Some(2), "snell: --up z: the built-in scene 'showcase' is Y-up already\n"));
    let (code, err) = snell(&["render", "statue.obj", "--up", "w"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("unknown up axis 'w' (expected y, -y, z, -z, x or -x)"), "{err}");
}
