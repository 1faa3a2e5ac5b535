//! Memory: sizes and how to write them, and the limits a render is held to: by default
//! most of what the machine allows the process ([`MachineMemory`]: physical memory,
//! `ulimit -v`, cgroup), and a budget for decoded textures. What a scene will take is
//! estimated against them by `scene::budget`, whose documentation explains the numbers.

mod machine;

use std::fmt;

pub use machine::{MachineMemory, cgroup_limit_files, parse_address_space, parse_cgroup_limit, parse_meminfo};

/// One kibibyte, 2¹⁰ bytes.
pub const KIB: u64 = 1 << 10;
/// One mebibyte, 2²⁰ bytes.
pub const MIB: u64 = 1 << 20;
/// One gibibyte, 2³⁰ bytes.
pub const GIB: u64 = 1 << 30;

/// Default most one decoded texture may take (see the module's doc).
pub const DEFAULT_TEXTURE_BUDGET: u64 = 2 * GIB;
/// Default most the textures of a scene may take together.
pub const DEFAULT_TEXTURES_TOTAL: u64 = 8 * GIB;
/// The default memory limit is this percentage of what the machine allows.
pub const MEMORY_PERCENT: u64 = 80;
/// A byte count, displayed in binary units with one decimal: `512 B`, `3.5 KiB`,
/// `87.0 MiB`, `2.6 GiB`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Bytes(pub u64);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let b = self.0;
        let (unit, name) = match b {
            _ if b >= 1 << 40 => (1u64 << 40, "TiB"),
            _ if b >= GIB => (GIB, "GiB"),
            _ if b >= MIB => (MIB, "MiB"),
            _ if b >= KIB => (KIB, "KiB"),
            _ => return write!(f, "{b} B"),
        };
        write!(f, "{:.1} {name}", b as f64 / unit as f64)
    }
}

/// A count for messages: exact below 10 000, else `87.0k`, `87.0M`, `1.2 billion`.
#[must_use]
pub fn format_count(n: u64) -> String {
    match n {
        0..10_000 => n.to_string(),
        10_000..1_000_000 => format!("{:.1}k", n as f64 / 1e3),
        1_000_000..1_000_000_000 => format!("{:.1}M", n as f64 / 1e6),
        _ => format!("{:.1} billion", n as f64 / 1e9),
    }
}

/// Parses a size: a number of MiB (`4096`, `0.5`), or a number and a unit, with or
/// without a space, in any case: `B`; binary `KiB`, `MiB`, `GiB`, `TiB` (also `K`,
/// `M`, `G`, `T`, as `ulimit` and `free` count); decimal `KB`, `MB`, `GB`, `TB`.
///
/// # Errors
/// A message for anything else, zero, or more than 2⁶⁴ bytes.
pub fn parse_size(s: &str) -> Result<u64, String> {
    let bad = || {
        format!(
            "'{s}' is not a size: give a number of MiB, or a number with a unit (B, KiB, MiB, GiB, TiB, KB, MB, GB, TB)"
        )
    };
    let t = s.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let x: f64 = number.parse().map_err(|_| bad())?;
    let unit = match unit.trim().to_ascii_lowercase().as_str() {
        "" => MIB as f64,
        "b" => 1.0,
        "k" | "kib" => KIB as f64,
        "m" | "mib" => MIB as f64,
        "g" | "gib" => GIB as f64,
        "t" | "tib" => (1u64 << 40) as f64,
        "kb" => 1e3,
        "mb" => 1e6,
        "gb" => 1e9,
        "tb" => 1e12,
        _ => return Err(bad()),
    };
    let bytes = (x * unit).floor();
    if bytes < 1.0 {
        return Err(format!("'{s}': a size must be at least one byte"));
    }
    if bytes >= u64::MAX as f64 {
        return Err(format!("'{s}': too large (at most 2⁶⁴ bytes)"));
    }
    Ok(bytes as u64)
}

/// The limits a render is held to: its settings, else the defaults.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most bytes the whole render may take.
    pub memory: u64,
    /// Where a default `memory` comes from, for messages ("80% of the 3.8 GiB
    /// address-space limit"); `None` when the settings give it.
    pub memory_source: Option<String>,
    /// Most bytes one decoded texture may take.
    pub per_texture: u64,
    /// Most bytes the decoded textures may take together.
    pub textures: u64,
}

impl Limits {
    /// The limits set as `memory_limit` and `texture_budget` (`None`: the defaults) on
    /// this machine.
    #[must_use]
    pub fn new(memory_limit: Option<u64>, texture_budget: Option<u64>) -> Limits {
        Limits::with_machine(memory_limit, texture_budget, &MachineMemory::get())
    }

    /// [`Limits::new`] on a machine that allows `machine`.
    #[must_use]
    pub fn with_machine(memory_limit: Option<u64>, texture_budget: Option<u64>, machine: &MachineMemory) -> Limits {
        let (memory, memory_source) = match (memory_limit, machine.smallest()) {
            (Some(v), _) => (v, None),
            (None, Some((v, what))) => (
                (u128::from(v) * u128::from(MEMORY_PERCENT) / 100) as u64,
                Some(format!("{MEMORY_PERCENT}% of the {} {what}", Bytes(v))),
            ),
            (None, None) => (u64::MAX, Some("no limit known".into())),
        };
        let per_texture = texture_budget.unwrap_or(DEFAULT_TEXTURE_BUDGET);
        let textures = per_texture.max(DEFAULT_TEXTURES_TOTAL).min(memory);
        Limits { memory, memory_source, per_texture, textures }
    }

    /// "the memory limit of 3.0 GiB (80% of ...); raise it with ...", for messages.
    #[must_use]
    pub fn memory_phrase(&self) -> String {
        let source = self.memory_source.as_ref().map_or(String::new(), |s| format!(" ({s})"));
        format!(
            "the memory limit of {}{source}; raise it with --memory-limit or [render] memory_limit",
            Bytes(self.memory)
        )
    }
}
