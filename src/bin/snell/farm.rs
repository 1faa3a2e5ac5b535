//! Renders in parts for a scheduler's tasks: which part (and frame) a task renders
//! (`--part K/N`, or `--part auto` from Slurm's or Kubernetes' environment), the
//! description its part file carries, and the checkpoint it resumes from.
//!
//! Task index mapping of `--part auto`: a job array of F×N tasks with index T (0-based
//! from the array's first) renders part T mod N of camera ⌊T / N⌋; F is 1 unless
//! `--camera all` spans every camera of the scene.

use std::path::{Path, PathBuf};

use snell::film::parts::PartInfo;
use snell::shading::environment::{Environment, EnvironmentSource};
use snell::{Scene, film};

/// `--part`: a part given, or `auto` (from the scheduler's environment).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PartArg {
    /// Part K of N, 0-based.
    Given(u32, u32),
    /// From `SLURM_ARRAY_TASK_ID` or `JOB_COMPLETION_INDEX`.
    Auto,
}

/// Parses `K/N` (0 ≤ K < N) or `auto`.
pub fn parse_part(s: &str) -> Result<PartArg, String> {
    if s == "auto" {
        return Ok(PartArg::Auto);
    }
    let bad = || format!("'{s}': expected K/N (part K of N, 0-based) or auto");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u32, u32) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || k >= n {
        return Err(format!("'{s}': part K of N needs 0 ≤ K < N"));
    }
    Ok(PartArg::Given(k, n))
}

/// What one task renders: part `part` of `parts` of camera `frame` (`None`: the
/// scene's camera, or the one `--camera` names).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Task {
    /// The part, 0-based.
    pub part: u32,
    /// Parts per frame.
    pub parts: u32,
    /// The camera's index when `--camera all` spans the scene's cameras.
    pub frame: Option<u32>,
}

/// The task `--part auto` names: its index and the count of tasks from the environment
/// (`get` reads a variable), `parts` from `--parts`, over `frames` cameras when
/// `--camera all` spans them (`None`: one frame).
pub fn task_from_env(
    get: &dyn Fn(&str) -> Option<String>,
    parts: Option<u32>,
    frames: Option<u32>,
) -> anyhow::Result<Task> {
    let number = |name: &str| -> anyhow::Result<Option<u64>> {
        get(name)
            .map(|v| v.trim().parse::<u64>().map_err(|_| anyhow::anyhow!("--part auto: {name} is '{v}', not a number")))
            .transpose()
    };
    let f = u64::from(frames.unwrap_or(1));
    // The array's task id is the index itself, so that re-running some tasks of an
    // array (`sbatch --array=2`) renders the same parts, given --parts.
    let (index, count, from) = if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let count = match (number("SLURM_ARRAY_TASK_MIN")?, number("SLURM_ARRAY_TASK_COUNT")?) {
            (Some(min), _) if min > 0 && parts.is_none() => {
                anyhow::bail!("--part auto: the array starts at {min}, not 0: give --parts N")
            }
            (_, count) => count.or(number("SLURM_ARRAY_TASK_MAX")?.map(|max| max + 1)),
        };
        (id, count, "SLURM_ARRAY_TASK_ID")
    } else if let Some(i) = number("JOB_COMPLETION_INDEX")? {
        (i, None, "JOB_COMPLETION_INDEX")
    } else {
        anyhow::bail!("--part auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set (give --part K/N)")
    };
    let n = match (parts, count) {
        (Some(n), _) => u64::from(n),
        (None, Some(c)) if c % f != 0 => {
            anyhow::bail!("--part auto: the array's {c} tasks are not a whole number of parts for each of {f} frames")
        }
        (None, Some(c)) => c / f,
        (None, None) => anyhow::bail!("--part auto: {from} is set but not the task count: give --parts N"),
    };
    if n == 0 || index >= n * f {
        anyhow::bail!("--part auto: task {index} is outside the {} tasks of {n} parts × {f} frames", n * f);
    }
    let parts = u32::try_from(n).map_err(|_| anyhow::anyhow!("--part auto: {n} parts are too many"))?;
    Ok(Task { part: (index % n) as u32, parts, frame: frames.map(|_| (index / n) as u32) })
}

/// `output` with `{part}`, `{parts}` and `{camera}` replaced by the task's. Every task
/// of an array shares one command line, so there each must name its own file: a task
/// that is one of several parts needs `{part}`, and one of several frames `{camera}`.
pub fn expand_output(output: &Path, task: &Task, auto: bool, frames: u32) -> anyhow::Result<PathBuf> {
    let text = output.to_string_lossy();
    if auto && task.parts > 1 && !text.contains("{part}") {
        anyhow::bail!("--part auto: -o {text} is the same file for every part: put {{part}} in it (part-{{part}}.exr)");
    }
    if auto && frames > 1 && !text.contains("{camera}") {
        anyhow::bail!("--camera all: -o {text} is the same file for every camera: put {{camera}} in it");
    }
    let camera = task.frame.map(|f| f.to_string()).unwrap_or_default();
    let expanded = text.replace("{part}", &task.part.to_string()).replace("{parts}", &task.parts.to_string());
    Ok(PathBuf::from(expanded.replace("{camera}", &camera)))
}

/// The settings that decide the pixels, one line: the scene's render settings without
/// the threads and memory limits (which do not change a pixel), how camera rays are
/// intersected, the environment (an image by its file name; its content is in the
/// scene hash) and the up axis of a bare model.
pub fn settings_line(scene: &Scene, packets: bool, up: Option<snell::scene::load::UpAxis>) -> String {
    let s =
        snell::scene::RenderSettings { threads: 0, memory_limit: None, texture_budget: None, ..scene.settings.clone() };
    let env = scene.environment.as_ref().map(|e| {
        let mut e: Environment = e.clone();
        if let EnvironmentSource::Image(p) = &mut e.source {
            *p = PathBuf::from(p.file_name().unwrap_or_default());
        }
        format!("{e:?}")
    });
    format!("{s:?}; camera packets {packets}; environment {env:?}; up {up:?}")
}

/// The hash of what the scene is made of: `label` (the scene as named, for a built-in
/// one) and every file read since the digest log was turned on, with the environment
/// image (read later, by the render), relative to the scene's folder.
pub fn scene_hash(label: &str, scene: &Scene) -> anyhow::Result<String> {
    let mut files = snell::files::logged_digests();
    if let Some(Environment { source: EnvironmentSource::Image(path), .. }) = &scene.environment {
        let digest = snell::files::digest(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        files.push((std::path::absolute(path)?, digest));
    }
    let folder = scene.source.as_deref().and_then(Path::parent).filter(|p| !p.as_os_str().is_empty());
    let base = std::path::absolute(folder.unwrap_or(Path::new(".")))?;
    Ok(snell::files::content_hash(label, &files, &base))
}

/// The checkpoint a render resumes from: the file `--resume` names, or (for a bare
/// `--resume`) the output's own checkpoint when there is one. Refused, naming the file,
/// when it is not of this render (scene content, settings, part...).
pub fn resume_from(
    resume: Option<&Option<PathBuf>>,
    output: &Path,
    info: &PartInfo,
) -> anyhow::Result<Option<(film::Film, PartInfo, PathBuf)>> {
    let path = match resume {
        None => return Ok(None),
        Some(Some(path)) => path.clone(),
        Some(None) => {
            let own = film::partial_path(output);
            if !own.exists() {
                return Ok(None);
            }
            own
        }
    };
    let (film, found) = film::parts::read_part(&path)?;
    let part = (found.part, found.parts) != (info.part, info.parts);
    let differs = info.mismatch(&found).or_else(|| {
        part.then(|| {
            let show = |i: &PartInfo| format!("{}/{}", i.part, i.parts);
            ("part", show(info), show(&found))
        })
    });
    if let Some((what, ours, theirs)) = differs {
        anyhow::bail!(
            "{}: cannot resume: it is of another render ({what} is '{theirs}', not '{ours}')",
            path.display()
        );
    }
    Ok(Some((film, found, path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let vars: Vec<(String, String)> = vars.iter().map(|(k, v)| ((*k).into(), (*v).into())).collect();
        move |name| vars.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone())
    }

    #[test]
    fn parts_parse() {
        assert_eq!(parse_part("2/4"), Ok(PartArg::Given(2, 4)));
        assert_eq!(parse_part("auto"), Ok(PartArg::Auto));
        assert_eq!(parse_part("4/4").unwrap_err(), "'4/4': part K of N needs 0 ≤ K < N");
        assert_eq!(parse_part("x").unwrap_err(), "'x': expected K/N (part K of N, 0-based) or auto");
    }

    #[test]
    fn slurm_arrays_name_the_part() {
        let e = env(&[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "4")]);
        assert_eq!(task_from_env(&e, None, None).unwrap(), Task { part: 3, parts: 4, frame: None });
        // MIN and MAX, no COUNT.
        let e = env(&[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "3")]);
        assert_eq!(task_from_env(&e, None, None).unwrap(), Task { part: 1, parts: 4, frame: None });
        // A task re-run alone (--array=2) renders its part with --parts; without, refused.
        let e = env(&[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_MIN", "2"), ("SLURM_ARRAY_TASK_COUNT", "1")]);
        assert_eq!(task_from_env(&e, Some(4), None).unwrap(), Task { part: 2, parts: 4, frame: None });
        assert_eq!(
            task_from_env(&e, None, None).unwrap_err().to_string(),
            "--part auto: the array starts at 2, not 0: give --parts N"
        );
        // Frames × parts: 3 cameras × 4 parts, task 9 is part 1 of camera 2.
        let e = env(&[("SLURM_ARRAY_TASK_ID", "9"), ("SLURM_ARRAY_TASK_COUNT", "12")]);
        assert_eq!(task_from_env(&e, None, Some(3)).unwrap(), Task { part: 1, parts: 4, frame: Some(2) });
        assert_eq!(task_from_env(&e, Some(4), Some(3)).unwrap(), Task { part: 1, parts: 4, frame: Some(2) });
        assert_eq!(
            task_from_env(&e, Some(5), None).unwrap_err().to_string(),
            "--part auto: task 9 is outside the 5 tasks of 5 parts × 1 frames"
        );
        assert_eq!(
            task_from_env(&e, None, Some(5)).unwrap_err().to_string(),
            "--part auto: the array's 12 tasks are not a whole number of parts for each of 5 frames"
        );
    }

    #[test]
    fn kubernetes_indexes_need_the_count() {
        let e = env(&[("JOB_COMPLETION_INDEX", "5")]);
        assert_eq!(task_from_env(&e, Some(8), None).unwrap(), Task { part: 5, parts: 8, frame: None });
        assert_eq!(task_from_env(&e, Some(2), Some(3)).unwrap(), Task { part: 1, parts: 2, frame: Some(2) });
        assert_eq!(
            task_from_env(&e, None, None).unwrap_err().to_string(),
            "--part auto: JOB_COMPLETION_INDEX is set but not the task count: give --parts N"
        );
        assert_eq!(
            task_from_env(&e, Some(4), None).unwrap_err().to_string(),
            "--part auto: task 5 is outside the 4 tasks of 4 parts × 1 frames"
        );
        assert_eq!(
            task_from_env(&env(&[]), Some(4), None).unwrap_err().to_string(),
            "--part auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set (give --part K/N)"
        );
        let e = env(&[("JOB_COMPLETION_INDEX", "x")]);
        assert_eq!(
            task_from_env(&e, Some(4), None).unwrap_err().to_string(),
            "--part auto: JOB_COMPLETION_INDEX is 'x', not a number"
        );
    }

    #[test]
    fn outputs_name_their_task() {
        let task = Task { part: 2, parts: 4, frame: Some(1) };
        let out = expand_output(Path::new("out/f{camera}-p{part}of{parts}.exr"), &task, true, 3).unwrap();
        assert_eq!(out, PathBuf::from("out/f1-p2of4.exr"));
        let e = expand_output(Path::new("out/part.exr"), &task, true, 1).unwrap_err().to_string();
        assert_eq!(
            e,
            "--part auto: -o out/part.exr is the same file for every part: put {part} in it (part-{part}.exr)"
        );
        let e = expand_output(Path::new("p{part}.exr"), &task, true, 3).unwrap_err().to_string();
        assert_eq!(e, "--camera all: -o p{part}.exr is the same file for every camera: put {camera} in it");
        let given = Task { part: 2, parts: 4, frame: None };
        assert_eq!(expand_output(Path::new("p.exr"), &given, false, 1).unwrap(), PathBuf::from("p.exr"));
    }
}
