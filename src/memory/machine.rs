//! How much memory the machine lets this process have: the smallest of the physical
//! memory (`MemTotal` in `/proc/meminfo`), the address-space limit (`RLIMIT_AS`, as
//! `ulimit -v` sets it, read from the "Max address space" line of `/proc/self/limits`)
//! and the cgroup's memory limit (v2 `memory.max`, v1 `memory.limit_in_bytes`, of the
//! process's cgroup and every cgroup above it).
//!
//! Everything is read from text files, so no `unsafe` and no libc call is needed, and
//! each format has a parsing function of its own that tests feed sample text to.
//! Where a file is missing (not Linux, no cgroup mounted) that limit is unknown.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// v1 cgroups report "no limit" as a huge number (`PAGE_COUNTER_MAX` pages,
/// 9223372036854771712 with 4 KiB pages); anything from 2⁶² bytes up is no limit.
const NO_LIMIT_FROM: u64 = 1 << 62;

/// The memory limits of this process that the machine imposes, in bytes (`None`: not
/// known, or no limit).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MachineMemory {
    /// Physical memory (`MemTotal`).
    pub physical: Option<u64>,
    /// The soft address-space limit (`RLIMIT_AS`).
    pub address_space: Option<u64>,
    /// The smallest memory limit of the process's cgroup and its ancestors.
    pub cgroup: Option<u64>,
}

impl MachineMemory {
    /// The limits of this process, read once and remembered.
    #[must_use]
    pub fn get() -> MachineMemory {
        static MACHINE: OnceLock<MachineMemory> = OnceLock::new();
        *MACHINE.get_or_init(MachineMemory::read)
    }

    /// Reads the limits from `/proc` and `/sys/fs/cgroup`.
    #[must_use]
    pub fn read() -> MachineMemory {
        let text = |p: &Path| std::fs::read_to_string(p).ok();
        let physical = text(Path::new("/proc/meminfo")).as_deref().and_then(parse_meminfo);
        let address_space = text(Path::new("/proc/self/limits")).as_deref().and_then(parse_address_space);
        let own = text(Path::new("/proc/self/cgroup")).unwrap_or_default();
        let cgroup = cgroup_limit_files(&own, Path::new("/sys/fs/cgroup"))
            .iter()
            .filter_map(|f| text(f).as_deref().and_then(parse_cgroup_limit))
            .min();
        MachineMemory { physical, address_space, cgroup }
    }

    /// The smallest limit and what it is ("physical memory", "address-space limit",
    /// "cgroup memory limit"); `None` when none is known.
    #[must_use]
    pub fn smallest(&self) -> Option<(u64, &'static str)> {
        [
            (self.physical, "physical memory"),
            (self.address_space, "address-space limit"),
            (self.cgroup, "cgroup memory limit"),
        ]
        .into_iter()
        .filter_map(|(v, name)| Some((v?, name)))
        .min_by_key(|&(v, _)| v)
    }
}

/// `MemTotal` of `/proc/meminfo` text (`MemTotal:       24683536 kB`), in bytes.
#[must_use]
pub fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let mut words = line["MemTotal:".len()..].split_whitespace();
    let value: u64 = words.next()?.parse().ok()?;
    let unit = match words.next() {
        None => 1,
        Some("kB") => 1024,
        Some(_) => return None,
    };
    value.checked_mul(unit)
}

/// The soft limit of the "Max address space" line of `/proc/self/limits` text
/// (`Max address space   4096000000   4096000000   bytes`), in bytes; `None` when it is
/// `unlimited` or missing.
#[must_use]
pub fn parse_address_space(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..].split_whitespace().next()?;
    soft.parse().ok()
}

/// A cgroup memory limit file's content (`memory.max`: a number or `max`;
/// `memory.limit_in_bytes`: a number), in bytes; `None` for no limit.
#[must_use]
pub fn parse_cgroup_limit(text: &str) -> Option<u64> {
    let v: u64 = text.trim().parse().ok()?;
    (v < NO_LIMIT_FROM).then_some(v)
}

/// The memory limit files that apply to a process whose `/proc/self/cgroup` says
/// `own`, under the cgroup mount `root`: for the v2 hierarchy (`0::/path`),
/// `root/path/memory.max` and that of every cgroup above it; for the v1 memory
/// controller (`N:memory:/path`), `root/memory/path/memory.limit_in_bytes` and above.
#[must_use]
pub fn cgroup_limit_files(own: &str, root: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for line in own.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(id), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next()) else {
            continue;
        };
        let (base, file) = if id == "0" && controllers.is_empty() {
            (root.to_path_buf(), "memory.max")
        } else if controllers.split(',').any(|c| c == "memory") {
            (root.join("memory"), "memory.limit_in_bytes")
        } else {
            continue;
        };
        let mut dir = base.join(path.trim_start_matches('/'));
        loop {
            files.push(dir.join(file));
            if dir == base || !dir.pop() {
                break;
            }
        }
    }
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_total_in_bytes() {
        let text = "MemTotal:       24683536 kB\nMemFree:        16871588 kB\nMemAvailable:   22549308 kB\n";
        assert_eq!(parse_meminfo(text), Some(24_683_536 * 1024));
        assert_eq!(parse_meminfo("MemFree: 1 kB\n"), None);
        assert_eq!(parse_meminfo("MemTotal: lots kB\n"), None);
    }

    #[test]
    fn address_space_soft_limit() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
            Max cpu time              unlimited            unlimited            seconds   \n\
            Max address space         4096000000           unlimited            bytes     \n\
            Max file locks            unlimited            unlimited            locks     \n";
        assert_eq!(parse_address_space(limits), Some(4_096_000_000));
        let unlimited = "Max address space         unlimited            unlimited            bytes     \n";
        assert_eq!(parse_address_space(unlimited), None);
        assert_eq!(parse_address_space("Max stack size 8388608 unlimited bytes\n"), None);
    }

    #[test]
    fn cgroup_limits_and_files() {
        assert_eq!(parse_cgroup_limit("max\n"), None);
        assert_eq!(parse_cgroup_limit("4294967296\n"), Some(4 << 30));
        assert_eq!(parse_cgroup_limit("9223372036854771712\n"), None, "v1's 'unlimited'");
        let root = Path::new("/sys/fs/cgroup");
        assert_eq!(
            cgroup_limit_files("0::/user.slice/app.scope\n", root),
            [
                "/sys/fs/cgroup/user.slice/app.scope/memory.max",
                "/sys/fs/cgroup/user.slice/memory.max",
                "/sys/fs/cgroup/memory.max"
            ]
            .map(PathBuf::from)
        );
        assert_eq!(cgroup_limit_files("0::/\n", root), [PathBuf::from("/sys/fs/cgroup/memory.max")]);
        let v1 = "5:devices:/\n4:memory:/process_api/52c8\n3:cpu,cpuacct:/\n";
        assert_eq!(
            cgroup_limit_files(v1, root),
            [
                "/sys/fs/cgroup/memory/process_api/52c8/memory.limit_in_bytes",
                "/sys/fs/cgroup/memory/process_api/memory.limit_in_bytes",
                "/sys/fs/cgroup/memory/memory.limit_in_bytes"
            ]
            .map(PathBuf::from)
        );
    }

    #[test]
    fn the_smallest_limit_wins() {
        let m = MachineMemory { physical: Some(24 << 30), address_space: Some(4_096_000_000), cgroup: None };
        assert_eq!(m.smallest(), Some((4_096_000_000, "address-space limit")));
        let m = MachineMemory { cgroup: Some(2 << 30), ..m };
        assert_eq!(m.smallest(), Some((2 << 30, "cgroup memory limit")));
        assert_eq!(MachineMemory::default().smallest(), None);
        // Every Linux has a /proc/meminfo.
        #[cfg(target_os = "linux")]
        assert!(MachineMemory::read().physical.is_some_and(|p| p > 1 << 20));
    }
}
