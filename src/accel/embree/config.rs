//! Embree's device configuration: `verbose=0`, then what `SNELL_EMBREE_CONFIG` adds,
//! e.g. `isa=avx2` or `isa=sse4.2,threads=2`; and the ISAs Embree can run here.
//!
//! Embree's own parser (`State::parse`, `kernels/common/state.cpp`) skips keys it does
//! not know and reads an ISA it does not know as SSE2, so a typo would silently give
//! another configuration. This module checks the string first, and accepts only the
//! keys that choose how Embree runs, not what it builds (snell's conventions depend
//! on the latter, e.g. `scene_flags`, `tri_accel`):
//!
//! | key | values |
//! |---|---|
//! | `isa`, `max_isa` | `sse2`, `sse4.2`, `avx`, `avx2`, `avx512` |
//! | `threads`, `user_threads`, `verbose` | a number |
//! | `set_affinity`, `start_threads`, `hugepages` | `0` or `1` |
//! | `frequency_level` | `simd128`, `simd256`, `simd512` |

use crate::{Error, Result};

/// The environment variable whose value is added to Embree's configuration string.
pub const CONFIG_VAR: &str = "SNELL_EMBREE_CONFIG";

/// The instruction sets Embree 3.13 and 4 have kernels for, as its `isa=` names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// SSE2: 4-wide.
    Sse2,
    /// SSE4.2 (with SSE3, SSSE3, SSE4.1, POPCNT): 4-wide.
    Sse42,
    /// AVX: 8-wide.
    Avx,
    /// AVX2 (with FMA3, F16C, BMI1, BMI2, LZCNT): 8-wide.
    Avx2,
    /// AVX-512 (F, DQ, CD, BW, VL, Skylake-X's set): 16-wide.
    Avx512,
}

impl Isa {
    /// All of them, narrowest first.
    pub const ALL: [Isa; 5] = [Isa::Sse2, Isa::Sse42, Isa::Avx, Isa::Avx2, Isa::Avx512];

    /// The name in Embree's configuration string.
    #[must_use]
    pub fn config_name(self) -> &'static str {
        match self {
            Isa::Sse2 => "sse2",
            Isa::Sse42 => "sse4.2",
            Isa::Avx => "avx",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// The usual name, for people.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Isa::Sse2 => "SSE2",
            Isa::Sse42 => "SSE4.2",
            Isa::Avx => "AVX",
            Isa::Avx2 => "AVX2",
            Isa::Avx512 => "AVX-512",
        }
    }

    /// The ISA a configuration name selects.
    #[must_use]
    pub fn from_config_name(name: &str) -> Option<Isa> {
        Isa::ALL.into_iter().find(|i| i.config_name() == name)
    }

    /// The packet width Embree reports as native at this ISA
    /// (`RTC_DEVICE_PROPERTY_NATIVE_RAY{4,8,16}_SUPPORTED`).
    #[must_use]
    pub fn native_width(self) -> usize {
        match self {
            Isa::Sse2 | Isa::Sse42 => 4,
            Isa::Avx | Isa::Avx2 => 8,
            Isa::Avx512 => 16,
        }
    }

    /// Whether this CPU (and OS) has every feature Embree requires for the ISA, as its
    /// `common/sys/sysinfo.h` defines them.
    #[must_use]
    pub fn on_cpu(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            match self {
                Isa::Sse2 => has!("sse2"),
                Isa::Sse42 => has!("sse3") && has!("ssse3") && has!("sse4.1") && has!("sse4.2") && has!("popcnt"),
                Isa::Avx => Isa::Sse42.on_cpu() && has!("avx"),
                Isa::Avx2 => {
                    Isa::Avx.on_cpu()
                        && has!("f16c")
                        && has!("avx2")
                        && has!("fma")
                        && has!("bmi1")
                        && has!("bmi2")
                        && has!("lzcnt")
                }
                Isa::Avx512 => {
                    Isa::Avx2.on_cpu()
                        && has!("avx512f")
                        && has!("avx512dq")
                        && has!("avx512cd")
                        && has!("avx512bw")
                        && has!("avx512vl")
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// The ISAs of [`Isa::ALL`] this CPU has, narrowest first.
    #[must_use]
    pub fn on_this_cpu() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| i.on_cpu()).collect()
    }
}

/// A checked Embree configuration.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Config {
    /// What the user added (trimmed; empty for nothing).
    user: String,
    /// `isa=` and `max_isa=` entries, in order.
    isa_entries: Vec<(IsaKey, Isa)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum IsaKey {
    Isa,
    MaxIsa,
}

impl Config {
    /// The configuration `SNELL_EMBREE_CONFIG` asks for (none when unset or empty).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the variable, for a value that is not UTF-8 or that
    /// [`Config::parse`] rejects.
    pub fn from_env() -> Result<Config> {
        match std::env::var(CONFIG_VAR) {
            Ok(value) => Config::parse(&value),
            Err(std::env::VarError::NotPresent) => Config::parse(""),
            Err(std::env::VarError::NotUnicode(v)) => {
                Err(Error::Invalid(format!("{CONFIG_VAR}={}: not UTF-8", v.to_string_lossy())))
            }
        }
    }

    /// Checks `user`, a comma-separated list of `key=value` (see the module's table).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the variable, the entry and what is allowed.
    pub fn parse(user: &str) -> Result<Config> {
        let user = user.trim();
        let bad = |entry: &str, what: String| Err(Error::Invalid(format!("{CONFIG_VAR}={user}: '{entry}': {what}")));
        let mut isa_entries = Vec::new();
        for entry in user.split(',').map(str::trim).filter(|e| !e.is_empty()) {
            let Some((key, value)) = entry.split_once('=').map(|(k, v)| (k.trim(), v.trim())) else {
                return bad(entry, "expected key=value".into());
            };
            let number = value.parse::<u32>().is_ok();
            let ok = match key {
                "isa" | "max_isa" => {
                    let Some(isa) = Isa::from_config_name(value) else {
                        let names: Vec<_> = Isa::ALL.iter().map(|i| i.config_name()).collect();
                        return bad(entry, format!("unknown ISA (expected {})", names.join(", ")));
                    };
                    isa_entries.push((if key == "isa" { IsaKey::Isa } else { IsaKey::MaxIsa }, isa));
                    true
                }
                "threads" | "user_threads" | "verbose" => number,
                "set_affinity" | "start_threads" | "hugepages" => matches!(value, "0" | "1"),
                "frequency_level" => matches!(value, "simd128" | "simd256" | "simd512"),
                _ => {
                    return bad(
                        entry,
                        "unknown key (snell passes isa, max_isa, threads, user_threads, verbose, \
                         set_affinity, start_threads, hugepages, frequency_level)"
                            .into(),
                    );
                }
            };
            if !ok {
                return bad(entry, format!("'{value}' is not a valid value for {key}"));
            }
        }
        Ok(Config { user: user.to_string(), isa_entries })
    }

    /// What the user added, empty for nothing.
    #[must_use]
    pub fn user(&self) -> &str {
        &self.user
    }

    /// The string given to `rtcNewDevice`: `verbose=0`, then the user's entries (a
    /// later entry wins in Embree's parser, so `verbose=1` there turns its report on).
    #[must_use]
    pub fn device_string(&self) -> String {
        if self.user.is_empty() { "verbose=0".into() } else { format!("verbose=0,{}", self.user) }
    }

    /// `SNELL_EMBREE_CONFIG=...`, or "the default configuration".
    #[must_use]
    pub fn describe(&self) -> String {
        if self.user.is_empty() { "the default configuration".into() } else { format!("{CONFIG_VAR}={}", self.user) }
    }

    /// The ISA a device with this configuration runs, and why: as Embree's parser
    /// does, starting from the widest ISA this CPU has, `isa=` sets it and `max_isa=`
    /// caps it. (A device made with an ISA the CPU lacks fails instead.) `None` on a
    /// CPU with none of them.
    #[must_use]
    pub fn isa(&self) -> Option<(Isa, String)> {
        let mut current = Isa::on_this_cpu().last().map(|&i| (i, "the widest this CPU has".to_string()))?;
        for &(key, isa) in &self.isa_entries {
            match key {
                IsaKey::Isa => current = (isa, format!("forced by isa={}", isa.config_name())),
                IsaKey::MaxIsa if isa < current.0 => {
                    current = (isa, format!("capped by max_isa={}", isa.config_name()));
                }
                IsaKey::MaxIsa => {}
            }
        }
        Some(current)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_configurations_pass_through() {
        let c = Config::parse("").unwrap();
        assert_eq!((c.device_string(), c.describe()), ("verbose=0".into(), "the default configuration".into()));
        let c = Config::parse(" isa=sse4.2, threads=2 ").unwrap();
        assert_eq!(c.device_string(), "verbose=0,isa=sse4.2, threads=2");
        assert_eq!(c.isa().unwrap(), (Isa::Sse42, "forced by isa=sse4.2".to_string()));
        for isa in Isa::ALL {
            assert_eq!(Isa::from_config_name(isa.config_name()), Some(isa));
            assert!(Config::parse(&format!("max_isa={}", isa.config_name())).is_ok());
        }
        let widest = *Isa::on_this_cpu().last().unwrap();
        let capped = Config::parse("max_isa=sse2").unwrap().isa().unwrap();
        assert_eq!(capped.0, Isa::Sse2);
        assert_eq!(Config::parse("max_isa=avx512").unwrap().isa().unwrap().0, widest, "a cap above changes nothing");
        assert_eq!(Config::parse("verbose=1,hugepages=0,set_affinity=1").unwrap().isa().unwrap().0, widest);
    }

    #[test]
    fn bad_configurations_say_what_is_wrong() {
        for (config, says) in [
            ("isa=avx3", "'isa=avx3': unknown ISA (expected sse2, sse4.2, avx, avx2, avx512)"),
            ("iso=avx2", "'iso=avx2': unknown key"),
            ("isa", "'isa': expected key=value"),
            ("threads=two", "'two' is not a valid value for threads"),
            ("hugepages=2", "'2' is not a valid value for hugepages"),
            ("scene_flags=robust", "unknown key"),
        ] {
            let e = Config::parse(config).unwrap_err().to_string();
            assert!(e.starts_with(&format!("SNELL_EMBREE_CONFIG={config}: ")), "{e}");
            assert!(e.contains(says), "{config}: {e}");
        }
    }

    #[test]
    fn this_cpu_has_sse2_at_least() {
        // Every x86-64 CPU has SSE2, and Embree needs nothing less.
        assert_eq!(Isa::on_this_cpu().first(), Some(&Isa::Sse2));
        let on = Isa::on_this_cpu();
        assert!(on.windows(2).all(|w| w[0] < w[1]), "each ISA includes the narrower ones: {on:?}");
    }
}
