//! A scene's cameras: every camera of its file, listed by name, one of them selected
//! (`Scene::select_camera`) before the render rebases the scene on it.

use std::path::Path;

use glam::{DVec3, Vec3};
use snell::film::Film;
use snell::scene::builtin::{baked, showcase};
use snell::scene::{Camera, Fov, Projection, Scene, SceneCamera};
use snell::{Error, RenderOptions};

use crate::util::{self, toml_error};

/// Two spheres on a plane, lit by the default key and fill.
const OBJECTS: &str = "[render]\nwidth = 16\nheight = 16\nspp = 1\n\n\
    [[object]]\ntype = \"plane\"\nsize = 10\n\n\
    [[object]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nradius = 1\n\n\
    [[object]]\ntype = \"sphere\"\ncenter = [2, 0.5, 0]\nradius = 0.5\n";
const FRONT: &str = "eye = [0, 2, 6]\ntarget = [0, 0.5, 0]\n";
const SIDE: &str = "eye = [6, 3, 0]\ntarget = [0, 0.5, 0]\nfov = 50\n";

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn render(scene: &Scene) -> Film {
    snell::render(scene, &RenderOptions::default()).expect("renders").film
}

fn eye(c: &Camera) -> Vec3 {
    c.to_world.w_axis.truncate()
}

fn invalid(r: snell::Result<()>) -> String {
    match r {
        Err(e @ Error::Invalid(_)) => e.to_string(),
        other => panic!("expected Error::Invalid, got {other:?}"),
    }
}

/// `[[camera]]` names several cameras; the first renders unless another is selected,
/// and selecting one renders, bit for bit, the file whose single `[camera]` it is
/// (the default lights placed around it too).
#[test]
fn cameras_of_a_scene_file_render_by_selection() {
    let tmp = tempfile::tempdir().unwrap();
    let two = format!("{OBJECTS}\n[[camera]]\nname = \"Front\"\n{FRONT}\n[[camera]]\nname = \"Side\"\n{SIDE}");
    let scene = util::load(&write(tmp.path(), "two.toml", &two)).unwrap();
    assert_eq!(scene.camera_names(), ["Front", "Side"]);
    assert_eq!(scene.camera_list(), "0 'Front', 1 'Side'");
    assert_eq!(scene.camera.as_ref(), Some(&scene.cameras[0].camera), "the first is the default");
    assert_eq!(eye(&scene.cameras[1].camera), Vec3::new(6.0, 3.0, 0.0));
    assert!(scene.default_lights);
    let front = render(&scene);

    let (mut by_name, mut by_index) = (scene.clone(), scene.clone());
    by_name.select_camera("Side").unwrap();
    by_index.select_camera("1").unwrap();
    assert_eq!(by_name.camera.as_ref(), Some(&scene.cameras[1].camera));
    assert_eq!(by_index.camera, by_name.camera);
    assert_ne!(by_name.lights, scene.lights, "the key and fill follow the camera");
    let side = render(&by_name);
    assert_ne!(side.pixels(), front.pixels());
    assert_eq!(render(&by_index).pixels(), side.pixels());

    let single = util::load(&write(tmp.path(), "side.toml", &format!("{OBJECTS}\n[camera]\n{SIDE}"))).unwrap();
    assert_eq!(single.camera_names(), ["camera 0"], "a single [camera] is listed too");
    assert_eq!(single.camera, by_name.camera);
    assert_eq!(single.lights, by_name.lights);
    assert_eq!(render(&single).pixels(), side.pixels(), "selected = the file's only camera, bit for bit");

    // Selecting the first again gives back the first render.
    by_name.select_camera("0").unwrap();
    assert_eq!(render(&by_name).pixels(), front.pixels());
}

/// Unnamed cameras are `camera N`; a name that is a number wins over the index.
#[test]
fn cameras_default_names_and_names_before_indices() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!("{OBJECTS}\n[[camera]]\n{FRONT}\n[[camera]]\nname = \"0\"\n{SIDE}\n[[camera]]\n{SIDE}");
    let mut scene = util::load(&write(tmp.path(), "s.toml", &text)).unwrap();
    assert_eq!(scene.camera_names(), ["camera 0", "0", "camera 2"]);
    scene.select_camera("0").unwrap();
    assert_eq!(scene.camera.as_ref(), Some(&scene.cameras[1].camera), "the name `0`");
    scene.select_camera("camera 0").unwrap();
    assert_eq!(scene.camera.as_ref(), Some(&scene.cameras[0].camera));
}

/// Unknown names and indices out of range list the cameras, and leave the scene as it
/// was; a scene without cameras says so.
#[test]
fn cameras_selection_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let two = format!("{OBJECTS}\n[[camera]]\nname = \"Front\"\n{FRONT}\n[[camera]]\nname = \"Side\"\n{SIDE}");
    let mut scene = util::load(&write(tmp.path(), "two.toml", &two)).unwrap();
    let before = (scene.camera.clone(), scene.lights.clone());
    assert_eq!(invalid(scene.select_camera("Top")), "no camera 'Top'; the scene's cameras: 0 'Front', 1 'Side'");
    assert_eq!(invalid(scene.select_camera("front")), "no camera 'front'; the scene's cameras: 0 'Front', 1 'Side'");
    assert_eq!(invalid(scene.select_camera("2")), "no camera 2; the scene's cameras: 0 'Front', 1 'Side'");
    assert_eq!((scene.camera.clone(), scene.lights.clone()), before, "unchanged");

    let mut made = showcase();
    assert!(made.camera.is_some() && made.cameras.is_empty());
    assert_eq!(invalid(made.select_camera("0")), "no camera 0: the scene defines no cameras");
    assert_eq!(made.camera_list(), "none");
}

/// Two of a file's cameras of one name are an error at the second; so is a `camera`
/// that is no table.
#[test]
fn cameras_duplicate_names_are_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    assert_eq!(
        toml_error(d, &format!("{OBJECTS}[[camera]]\nname = \"A\"\n{FRONT}[[camera]]\nname = \"A\"\n{SIDE}")),
        "s.toml:24:8: camera 'A': camera 0 has that name already (camera names must be unique)"
    );
    // A given name that is another camera's default one, at the unnamed camera.
    assert_eq!(
        toml_error(d, &format!("{OBJECTS}[[camera]]\nname = \"camera 1\"\n{FRONT}[[camera]]\n{SIDE}")),
        "s.toml:23:1: camera 'camera 1': camera 0 has that name already (camera names must be unique)"
    );
    assert_eq!(
        toml_error(d, &format!("camera = 3\n{OBJECTS}")),
        "s.toml:1:10: `camera` must be a table ([camera]) or an array of tables ([[camera]])"
    );
}

/// The Khronos sample `Cameras`: both camera nodes are listed, and either renders.
#[test]
fn cameras_gltf_lists_every_camera_node() {
    let Some(dir) = util::assets("cameras_gltf_lists_every_camera_node") else { return };
    let file = dir.join("gltf/Cameras/glTF/Cameras.gltf");
    let mut scene = util::load(&file).unwrap();
    assert_eq!(scene.camera_names(), ["camera 0", "camera 1"]);
    let projections: Vec<Projection> = scene.cameras.iter().map(|c| c.camera.projection).collect();
    assert_eq!(
        projections,
        [
            Projection::Perspective { fov: Fov::Vertical(0.7) },
            Projection::Orthographic { half_width: 1.0, half_height: Some(1.0) }
        ]
    );
    assert_eq!(scene.camera.as_ref(), Some(&scene.cameras[0].camera));
    scene.select_camera("camera 1").unwrap();
    assert_eq!(scene.camera.as_ref().map(|c| c.projection), Some(projections[1]));

    // Included: listed after the file's own (a picked one in its entry's place, not
    // again), or not at all with `cameras = false`.
    let tmp = tempfile::tempdir().unwrap();
    let include = format!("[[include]]\nfile = {:?}\n", file.display().to_string());
    let load = |text: String| util::load(&write(tmp.path(), "inc.toml", &text)).unwrap();
    let own = load(format!("[[camera]]\nname = \"mine\"\n{FRONT}\n{include}"));
    assert_eq!(own.camera_names(), ["mine", "camera 1", "camera 2"]);
    assert_eq!(own.cameras[2].camera.projection, projections[1]);
    let picked = load(format!("[camera]\ngltf = 1\nname = \"ortho\"\n{include}"));
    assert_eq!(picked.camera_names(), ["ortho", "camera 1"]);
    assert_eq!(picked.camera.as_ref().map(|c| c.projection), Some(projections[1]));
    assert_eq!(picked.cameras[1].camera.projection, projections[0]);
    let dropped = load(format!("[camera]\n{FRONT}\n{include}cameras = false\n"));
    assert_eq!(dropped.camera_names(), ["camera 0"]);
}

/// Far from the origin: the render rebases the scene on the selected camera, and a
/// rebase moves every listed camera, so selecting after it still shows the same view.
#[test]
fn cameras_far_away_select_before_or_after_the_rebase() {
    let mut near = showcase();
    let side = Camera::look_at(Vec3::new(7.0, 3.0, 1.0), Vec3::new(0.0, 0.7, 0.0), Vec3::Y, 50.0);
    near.cameras = vec![
        SceneCamera { name: "main".into(), camera: near.camera.clone().unwrap() },
        SceneCamera { name: "side".into(), camera: side.clone() },
    ];
    (near.settings.width, near.settings.height, near.settings.spp) = (48, 32, 1);
    let t = DVec3::new(3e5, 1e4, -2e5);
    let far = baked(near, t);
    let side_eye = eye(&far.cameras[1].camera);
    assert_eq!(side_eye, (Vec3::new(7.0, 3.0, 1.0).as_dvec3() + t).as_vec3(), "baking moved the list");

    let mut before = far.clone();
    before.select_camera("side").unwrap();
    assert_eq!(before.camera_relative_target(), Some(side_eye.as_dvec3()), "rebased on the selected camera");
    let selected = render(&before);
    let only = Scene { camera: Some(far.cameras[1].camera.clone()), cameras: Vec::new(), ..far.clone() };
    assert_eq!(render(&only).pixels(), selected.pixels(), "as the scene whose only camera it is, bit for bit");

    let mut after = far.clone();
    let main_eye = eye(after.camera.as_ref().unwrap());
    after.camera_relative().expect("far from its origin");
    assert_eq!(eye(&after.cameras[1].camera), (side_eye.as_dvec3() - main_eye.as_dvec3()).as_vec3());
    after.select_camera("side").unwrap();
    let (rmse, off) = util::compare(&render(&after), &selected);
    assert!(rmse < 0.02 && off < 0.01, "selected after the rebase: rmse {rmse}, {off} of the pixels off");
    let (rmse, _) = util::compare(&render(&far), &selected);
    assert!(rmse > 0.2, "the main camera sees another picture: rmse {rmse}");
}
