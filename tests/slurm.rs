//! The render-farm scripts on a real single-node Slurm cluster: the test starts its own
//! munged, slurmctld and slurmd (Debian's `munge` and `slurm-wlm`, as root) with every
//! file in a temporary folder and free ports, submits through `scripts/slurm/submit.sh`,
//! waits for the jobs, and stops every daemon it started when it ends, by pid, panic or
//! not. Without root or the packages the tests are skipped with a notice, except under
//! CI (`CI` set and not empty), where that fails them.
//!
//! - the cluster and the scripts, with a stand-in for snell: an array of 4 tasks and the
//!   merge chained after it, each task's arguments and index checked, the checkpoints
//!   left out of the merge, and no merge after a failed task;
//! - the guard: a running job and the daemons end with the cluster;
//! - the real thing: the showcase rendered in 4 parts and merged, byte for byte the file
//!   that one `snell render` writes.

use std::ffi::OsStr;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// What the cluster needs, all from Debian's `slurm-wlm` and `munge`.
const PROGRAMS: &[&str] = &["munged", "slurmctld", "slurmd", "sbatch", "scontrol", "scancel", "sinfo"];

/// How long the daemons may take to come up, and the jobs to run.
const START_TIMEOUT: Duration = Duration::from_secs(30);
const JOB_TIMEOUT: Duration = Duration::from_secs(180);

/// The environment variable that marks every process the cluster starts (daemons and
/// jobs), so that the guard can find what is left of them, and only them.
const MARK: &str = "SNELL_SLURM_TEST";

/// Slurm's states of a job that has ended.
const ENDED: &[&str] = &[
    "COMPLETED",
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "NODE_FAIL",
    "PREEMPTED",
    "OUT_OF_MEMORY",
    "BOOT_FAIL",
    "DEADLINE",
];

/// `program` on PATH or in the sbin folders (the daemons live there).
fn find(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin"].map(PathBuf::from))
        .map(|d| d.join(program))
        .find(|p| p.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
}

fn is_root() -> bool {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status.lines().any(|l| l.split_whitespace().take(2).eq(["Uid:", "0"]))
}

/// Whether the cluster can run here; if not, a notice (or, under CI, a failure).
fn can_run(test: &str) -> bool {
    let missing: Vec<&str> = PROGRAMS.iter().copied().filter(|p| find(p).is_none()).collect();
    let why = if !is_root() {
        "not root".to_string()
    } else if !missing.is_empty() {
        format!("{} not installed", missing.join(", "))
    } else {
        return true;
    };
    let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty());
    assert!(!ci, "{test}: {why}: the Slurm tests need root and `apt-get install slurm-wlm munge`");
    eprintln!("NOTICE: {test} skipped: {why} (needs root and `apt-get install slurm-wlm munge`)");
    false
}

/// This host's short name, which Slurm calls its node and its controller.
fn short_hostname() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname").expect("the hostname");
    name.trim().split('.').next().unwrap_or_default().to_string()
}

/// A TCP port that nothing listens on now.
fn free_port() -> u16 {
    std::net::TcpListener::bind("0.0.0.0:0").and_then(|l| l.local_addr()).expect("a free port").port()
}

/// How one record of a job (one task of an array) ended.
#[derive(Debug, PartialEq)]
struct Ended {
    /// The array task's index, or "" for a job that is no array.
    task: String,
    /// Slurm's state: COMPLETED, FAILED…
    state: String,
    /// Exit code and signal, `0:0`.
    exit: String,
}

/// The value of `key=` in a line of `scontrol -o` ("" if it is missing).
fn field<'a>(line: &'a str, key: &str) -> &'a str {
    line.split_whitespace().find_map(|w| w.strip_prefix(key)?.strip_prefix('=')).unwrap_or_default()
}

/// A running cluster: munged, slurmctld and slurmd, their files in `dir`. Dropping it
/// cancels its jobs and stops its daemons and whatever they left running.
struct Cluster {
    dir: tempfile::TempDir,
    host: String,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn start() -> Cluster {
        let dir = tempfile::Builder::new().prefix("snell-slurm-").tempdir().expect("a temporary folder");
        // munged wants the key's folder closed to others, and the socket's open to all.
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
        let mut cluster = Cluster { dir, host: short_hostname(), daemons: Vec::new() };
        for sub in ["munge", "state", "spool"] {
            std::fs::create_dir(cluster.path(sub)).unwrap();
        }
        std::fs::set_permissions(cluster.path("munge"), std::fs::Permissions::from_mode(0o700)).unwrap();
        cluster.start_munged();
        std::fs::write(cluster.path("slurm.conf"), cluster.conf()).unwrap();
        let conf = cluster.path("slurm.conf");
        cluster.spawn("slurmctld", [OsStr::new("-D"), OsStr::new("-f"), conf.as_os_str()]);
        let host = cluster.host.clone();
        cluster.spawn(
            "slurmd",
            [OsStr::new("-D"), OsStr::new("-f"), conf.as_os_str(), OsStr::new("-N"), OsStr::new(&host)],
        );
        cluster.wait_until("the node is idle", START_TIMEOUT, |c| {
            c.output("sinfo", &["-h", "-o", "%T"]).is_some_and(|s| s.trim() == "idle")
        });
        cluster
    }

    /// `MARK=folder`, as the cluster's processes carry it in their environment.
    fn mark(&self) -> String {
        format!("{MARK}={}", self.dir.path().display())
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn start_munged(&mut self) {
        let key = self.path("munge/munge.key");
        let bytes: Vec<u8> = (0..1024).map(|_| rand::random::<u8>()).collect();
        std::fs::write(&key, bytes).unwrap();
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
        let arg = |flag: &str, name: &str| format!("--{flag}={}", self.path(name).display());
        let args = [
            "-F".to_string(),
            "-f".to_string(),
            arg("key-file", "munge/munge.key"),
            arg("socket", "munge.socket"),
            arg("pid-file", "munged.pid"),
            arg("log-file", "munged.log"),
            arg("seed-file", "munge/munged.seed"),
        ];
        self.spawn("munged", args);
        self.wait_until("munged's socket", START_TIMEOUT, |c| c.path("munge.socket").exists());
    }

    /// A minimal slurm.conf: this host as controller and as the one node, munge
    /// authentication through our socket, no cgroups, no accounting.
    fn conf(&self) -> String {
        let (ctld, slurmd) = (free_port(), free_port());
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let (host, dir) = (&self.host, self.dir.path().display());
        format!(
            "ClusterName=snelltest\nSlurmctldHost={host}(127.0.0.1)\nSlurmctldPort={ctld}\nSlurmdPort={slurmd}\n\
             SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nCredType=cred/munge\n\
             AuthInfo=socket={dir}/munge.socket\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nJobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\nMpiDefault=none\n\
             MailProg=/bin/true\nReturnToService=2\nKillWait=5\nMinJobAge=600\n\
             StateSaveLocation={dir}/state\nSlurmdSpoolDir={dir}/spool\n\
             SlurmctldPidFile={dir}/slurmctld.pid\nSlurmdPidFile={dir}/slurmd.pid\n\
             SlurmctldLogFile={dir}/slurmctld.log\nSlurmdLogFile={dir}/slurmd.log\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
             PartitionName=snelltest Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n"
        )
    }

    /// `program` with this cluster's configuration and mark, run in its folder.
    fn command(&self, program: &str) -> Command {
        let mut command = Command::new(find(program).unwrap_or_else(|| PathBuf::from(program)));
        command.env("SLURM_CONF", self.path("slurm.conf")).env(MARK, self.dir.path()).current_dir(self.dir.path());
        command
    }

    /// Starts daemon `name` in the foreground, its output in `name.out`.
    fn spawn(&mut self, name: &'static str, args: impl IntoIterator<Item = impl AsRef<OsStr>>) {
        let log = std::fs::File::create(self.path(&format!("{name}.out"))).unwrap();
        let child = self
            .command(name)
            .args(args)
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("{name} does not start: {e}"));
        self.daemons.push((name, child));
    }

    /// Runs `program`: its standard output, or None if it failed.
    fn output(&self, program: &str, args: &[&str]) -> Option<String> {
        let o = self.command(program).args(args).stdin(Stdio::null()).output().ok()?;
        o.status.success().then(|| String::from_utf8_lossy(&o.stdout).into_owned())
    }

    /// Polls `done` every 200 ms; past `timeout`, or when a daemon has died, fails the
    /// test with the cluster's logs.
    fn wait_until(&mut self, what: &str, timeout: Duration, mut done: impl FnMut(&Self) -> bool) {
        let start = Instant::now();
        while !done(self) {
            let dead = self.daemons.iter_mut().find_map(|(name, child)| match child.try_wait() {
                Ok(None) => None,
                status => Some(format!("{name} ended ({status:?})")),
            });
            if let Some(dead) = dead {
                self.fail(&format!("waiting for {what}: {dead}"));
            }
            if start.elapsed() > timeout {
                self.fail(&format!("waiting for {what}: timed out after {timeout:?}"));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Fails the test with `message` and the ends of the jobs' logs, then the daemons'.
    fn fail(&self, message: &str) -> ! {
        let listing = |dir: &str, ext: &str| -> Vec<PathBuf> {
            let Ok(entries) = std::fs::read_dir(self.path(dir)) else { return Vec::new() };
            let mut files: Vec<PathBuf> = entries.filter_map(|e| Some(e.ok()?.path())).collect();
            files.retain(|p| p.extension().is_some_and(|x| x == ext));
            files.sort();
            files
        };
        // The daemons' logs, and munged's output (it logs to stderr in the foreground).
        let daemons = listing("", "log").into_iter().chain([self.path("munged.out")]);
        let mut logs = String::new();
        for file in listing("out/logs", "out").into_iter().chain(daemons) {
            let text = std::fs::read_to_string(&file).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(30).collect();
            logs += &format!("\n--- {} (last lines)\n", file.display());
            logs += &tail.into_iter().rev().collect::<Vec<_>>().join("\n");
        }
        panic!("{message}{logs}");
    }

    /// `scripts/slurm/submit.sh SCENE OUTDIR N OUT FLAGS...` with `$SNELL` = `snell` (and
    /// `env`): the ids of the render array and of the merge job.
    fn submit(&self, snell: &Path, env: &[(&str, &str)], args: &[&str]) -> (String, String) {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/submit.sh");
        let o: Output =
            self.command("bash").arg(script).args(args).env("SNELL", snell).envs(env.iter().copied()).output().unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        let ids: Vec<&str> = stdout.lines().collect();
        if !o.status.success() || ids.len() != 2 || ids.iter().any(|id| id.parse::<u32>().is_err()) {
            self.fail(&format!("submit.sh: {}, printed {stdout:?}: {}", o.status, String::from_utf8_lossy(&o.stderr)));
        }
        (ids[0].to_string(), ids[1].to_string())
    }

    /// The lines of `scontrol -o show job ID`: one per record (each task of an array).
    fn records(&self, id: &str) -> Vec<String> {
        let out = self.output("scontrol", &["-o", "show", "job", id]).unwrap_or_default();
        out.lines().map(str::to_string).collect()
    }

    /// Waits until every record of job `id` has ended: how each ended, by task.
    fn wait_ended(&mut self, id: &str) -> Vec<Ended> {
        let ended = |line: &String| ENDED.contains(&field(line, "JobState"));
        self.wait_until(&format!("job {id}"), JOB_TIMEOUT, |c| {
            let records = c.records(id);
            !records.is_empty() && records.iter().all(ended)
        });
        let mut all: Vec<Ended> = self
            .records(id)
            .iter()
            .map(|l| Ended {
                task: field(l, "ArrayTaskId").to_string(),
                state: field(l, "JobState").to_string(),
                exit: field(l, "ExitCode").to_string(),
            })
            .collect();
        all.sort_by_key(|e| e.task.parse::<u32>().unwrap_or(0));
        all
    }

    /// Waits for job `id`'s `tasks` (or one job, for `None`), and fails the test unless
    /// every one completed with exit code 0.
    fn expect_completed(&mut self, id: &str, tasks: Option<u32>) {
        let ended = self.wait_ended(id);
        let expected: Vec<Ended> = match tasks {
            Some(n) => (0..n).map(|k| completed(&k.to_string())).collect(),
            None => vec![completed("")],
        };
        if ended != expected {
            self.fail(&format!("job {id} ended as {ended:?}"));
        }
    }
}

fn completed(task: &str) -> Ended {
    Ended { task: task.to_string(), state: "COMPLETED".to_string(), exit: "0:0".to_string() }
}

impl Drop for Cluster {
    /// Cancels the jobs, stops the daemons (TERM, then KILL after 5 s), then kills any
    /// process still carrying this cluster's mark (a job step a daemon left behind).
    fn drop(&mut self) {
        let controller = self.daemons.iter_mut().find(|(name, _)| *name == "slurmctld");
        if controller.is_some_and(|(_, child)| matches!(child.try_wait(), Ok(None))) {
            let _ = self.command("scancel").args(["--user=root", "--quiet"]).output();
        }
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).output();
            let start = Instant::now();
            while matches!(child.try_wait(), Ok(None)) && start.elapsed() < Duration::from_secs(5) {
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        // Again until none is left: a step being killed may have forked.
        for _ in 0..20 {
            let left = marked_processes(&self.mark());
            if left.is_empty() {
                break;
            }
            let _ = Command::new("kill").arg("-KILL").args(left).output();
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

/// The pids of the processes whose environment holds `mark` (`NAME=value`).
fn marked_processes(mark: &str) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir("/proc") else { return Vec::new() };
    entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|pid| pid.bytes().all(|b| b.is_ascii_digit()))
        .filter(|pid| {
            let environ = std::fs::read(format!("/proc/{pid}/environ")).unwrap_or_default();
            environ.split(|&b| b == 0).any(|var| var == mark.as_bytes())
        })
        .collect()
}

/// A stand-in for snell: `render ... -o OUT` writes its task, the array's size and its
/// arguments to OUT (`{part}` → the task's index) and fails for task
/// `$SNELL_FAKE_FAIL`; `merge PARTS... -o OUT` concatenates the parts.
const FAKE_SNELL: &str = r#"#!/usr/bin/env bash
set -euo pipefail
args=("$@") out=
for ((i = 0; i < $#; i++)); do [[ ${args[i]} == -o ]] && out=${args[i + 1]}; done
case $1 in
render)
    [[ ${SNELL_FAKE_FAIL:-} != "$SLURM_ARRAY_TASK_ID" ]] || { echo "task $SLURM_ARRAY_TASK_ID fails" >&2; exit 3; }
    printf '%s\n' "task $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT" "$@" >"${out//\{part\}/$SLURM_ARRAY_TASK_ID}" ;;
merge) cat "${args[@]:1:$# - 3}" >"$out" ;;
esac
"#;

fn fake_snell(cluster: &Cluster) -> PathBuf {
    let path = cluster.path("fake-snell");
    std::fs::write(&path, FAKE_SNELL).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
fn an_array_and_its_merge_run_on_a_slurm_cluster() {
    if !can_run("slurm::an_array_and_its_merge_run_on_a_slurm_cluster") {
        return;
    }
    let mut cluster = Cluster::start();
    let snell = fake_snell(&cluster);
    let (out, merged) = (cluster.path("out"), cluster.path("merged.exr"));
    std::fs::create_dir(&out).unwrap();
    // A checkpoint that the merge must leave out.
    std::fs::write(out.join("part-9.partial.exr"), "checkpoint\n").unwrap();
    let (o, m) = (out.to_str().unwrap(), merged.to_str().unwrap());
    let (render, merge) = cluster.submit(&snell, &[], &["scene.toml", o, "4", m, "--width", "8"]);
    cluster.expect_completed(&render, Some(4));
    cluster.expect_completed(&merge, None);
    let expected: String = (0..4)
        .map(|k| {
            format!(
                "task {k} of 4\nrender\nscene.toml\n--part\nauto\n-o\n{o}/part-{{part}}.exr\n--resume\n--parts\n4\n--width\n8\n"
            )
        })
        .collect();
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), expected);
    let log = std::fs::read_to_string(out.join(format!("logs/merge-{merge}.out"))).unwrap();
    assert_eq!(log, "", "the merge job's log");
}

#[test]
fn a_failed_task_holds_the_merge_back() {
    if !can_run("slurm::a_failed_task_holds_the_merge_back") {
        return;
    }
    let mut cluster = Cluster::start();
    let snell = fake_snell(&cluster);
    let (out, merged) = (cluster.path("out"), cluster.path("merged.exr"));
    let (o, m) = (out.to_str().unwrap(), merged.to_str().unwrap());
    let (render, merge) = cluster.submit(&snell, &[("SNELL_FAKE_FAIL", "2")], &["scene.toml", o, "3", m]);
    let ended = cluster.wait_ended(&render);
    let failed = Ended { task: "2".to_string(), state: "FAILED".to_string(), exit: "3:0".to_string() };
    assert_eq!(ended, [completed("0"), completed("1"), failed]);
    let log = std::fs::read_to_string(out.join(format!("logs/render-{render}_2.out"))).unwrap();
    assert_eq!(log, "task 2 fails\n");
    cluster.wait_until("the merge to be held", JOB_TIMEOUT, |c| {
        c.records(&merge).iter().any(|l| field(l, "Reason") == "DependencyNeverSatisfied")
    });
    let record = cluster.records(&merge).concat();
    assert_eq!(field(&record, "JobState"), "PENDING", "{record}");
    assert!(!merged.exists(), "a merge ran after a failed task");
}

/// The guard: a job still running and every daemon end with the cluster, and nothing
/// that carries its mark is left.
#[test]
fn dropping_the_cluster_ends_its_jobs_and_daemons() {
    if !can_run("slurm::dropping_the_cluster_ends_its_jobs_and_daemons") {
        return;
    }
    let mut cluster = Cluster::start();
    let mark = cluster.mark();
    let job = cluster.output("sbatch", &["--parsable", "--output=/dev/null", "--wrap", "exec sleep 300"]);
    let job = job.unwrap_or_else(|| cluster.fail("sbatch --wrap failed")).trim().to_string();
    cluster.wait_until("the job to run", JOB_TIMEOUT, |c| {
        c.records(&job).iter().any(|l| field(l, "JobState") == "RUNNING")
    });
    let sleeping = |pid: &String| std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| c == b"sleep\x00300\x00");
    cluster.wait_until("its sleep", JOB_TIMEOUT, |_| marked_processes(&mark).iter().any(sleeping));
    let daemons: Vec<u32> = cluster.daemons.iter().map(|(_, child)| child.id()).collect();
    assert_eq!(daemons.len(), 3);
    drop(cluster);
    assert_eq!(marked_processes(&mark), Vec::<String>::new(), "processes left with {mark}");
    for pid in daemons {
        assert!(!Path::new(&format!("/proc/{pid}")).exists(), "daemon {pid} is still there");
    }
}

/// The showcase rendered in 4 parts on the cluster and merged: the same bytes as one
/// render with the same settings.
#[cfg(feature = "cli")]
#[test]
fn a_render_in_four_parts_merges_to_the_single_render() {
    if !can_run("slurm::a_render_in_four_parts_merges_to_the_single_render") {
        return;
    }
    let snell = Path::new(env!("CARGO_BIN_EXE_snell"));
    let flags = ["--width", "160", "--height", "90", "--spp", "4"];
    let mut cluster = Cluster::start();
    let (out, merged, local) = (cluster.path("out"), cluster.path("merged.exr"), cluster.path("local.exr"));
    let (o, m) = (out.to_str().unwrap(), merged.to_str().unwrap());
    let (render, merge) = cluster.submit(snell, &[], &[["showcase", o, "4", m].as_slice(), &flags].concat());
    cluster.expect_completed(&render, Some(4));
    cluster.expect_completed(&merge, None);
    for k in 0..4 {
        assert!(out.join(format!("part-{k}.exr")).is_file(), "part-{k}.exr");
    }
    let o = Command::new(snell).args(["render", "showcase", "-o"]).arg(&local).args(flags).output().unwrap();
    assert!(o.status.success(), "snell render: {}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (std::fs::read(&merged).unwrap(), std::fs::read(&local).unwrap());
    assert!(a == b, "the merged EXR ({} bytes) differs from the single render's ({} bytes)", a.len(), b.len());
}
