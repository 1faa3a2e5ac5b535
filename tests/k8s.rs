//! The Kubernetes manifests (`scripts/k8s/`), checked without a cluster by
//! `scripts/k8s/check.py`: the API schemas that the `kubernetes-validate` package
//! bundles (strict, offline), and the render and merge jobs against each other and
//! snell's farm interface. Without Python or the package (`scripts/setup-deps.sh
//! --test` installs it) the tests are skipped with a notice, except under CI (`CI` set
//! and not empty), where that fails them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn k8s_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/k8s")
}

/// Whether `python3` can import kubernetes_validate; if not, a notice (or, under CI, a
/// failure).
fn can_run(test: &str) -> bool {
    let found = Command::new("python3").args(["-c", "import kubernetes_validate"]).output();
    if found.is_ok_and(|o| o.status.success()) {
        return true;
    }
    let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty());
    assert!(!ci, "{test}: python3 cannot import kubernetes_validate (pip install kubernetes-validate)");
    eprintln!("NOTICE: {test} skipped: python3 cannot import kubernetes_validate (pip install kubernetes-validate)");
    false
}

fn check(render: &Path, merge: &Path) -> Output {
    Command::new("python3").arg(k8s_dir().join("check.py")).arg(render).arg(merge).output().expect("python3 runs")
}

#[test]
fn the_render_and_merge_jobs_are_valid() {
    if !can_run("k8s::the_render_and_merge_jobs_are_valid") {
        return;
    }
    let (render, merge) = (k8s_dir().join("render-job.yaml"), k8s_dir().join("merge-job.yaml"));
    let o = check(&render, &merge);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && stderr.is_empty(), "check.py: {stderr}");
    let expected = format!("k8s manifests: {} and {} valid for Kubernetes", render.display(), merge.display());
    assert!(String::from_utf8_lossy(&o.stdout).starts_with(&expected), "{o:?}");
}

/// A part count that differs from the completions, an unknown field and a misspelt
/// claim are each found, one line apiece.
#[test]
fn the_check_finds_what_is_wrong() {
    if !can_run("k8s::the_check_finds_what_is_wrong") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let render = std::fs::read_to_string(k8s_dir().join("render-job.yaml")).unwrap();
    let merge = k8s_dir().join("merge-job.yaml");
    let cases = [
        ("completions: 4", "completions: 5", "job snell-render: completions (5) differs from --parts (4)"),
        (
            "parallelism: 4",
            "paralelism: 4",
            "spec: Additional properties are not allowed ('paralelism' was unexpected)",
        ),
        (
            "claimName: snell-out",
            "claimName: snell-output",
            "job snell-render: the pod does not mount the claim snell-out at /out",
        ),
    ];
    for (from, to, message) in cases {
        assert_eq!(render.matches(from).count(), 1, "{from}");
        let path = dir.path().join("render-job.yaml");
        std::fs::write(&path, render.replace(from, to)).unwrap();
        let o = check(&path, &merge);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{to}: {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert!(!lines.is_empty() && lines.iter().all(|l| l.contains(message)), "{to}: {stderr}");
    }
}
