//! `snell info`: the version, the backends of this build, the linked Embree and its
//! configuration, and the CPU's instruction sets.

use snell::accel::Backend;

pub fn run() -> anyhow::Result<()> {
    use std::fmt::Write as _;
    let mut out = String::new();
    writeln!(out, "snell {}", snell::VERSION)?;
    let names: Vec<_> = Backend::available().iter().map(|b| b.name()).collect();
    writeln!(out, "backends: {} (default {})", names.join(", "), Backend::default_for_build())?;
    #[cfg(feature = "embree")]
    embree_info(&mut out)?;
    #[cfg(not(feature = "embree"))]
    writeln!(out, "Embree: not built in (rebuild with default features to link it)")?;
    writeln!(out, "CPU: {}", cpu_features())?;
    crate::print_stdout(&out)
}

/// `snell info`'s Embree lines: the library, the configuration its devices get, the
/// ISA that configuration runs, and what the device's packet properties say.
#[cfg(feature = "embree")]
fn embree_info(out: &mut String) -> anyhow::Result<()> {
    use snell::accel::embree::{self, Config};
    use std::fmt::Write as _;
    let config = Config::from_env()?;
    let d = anyhow::Context::context(embree::library_info(), "cannot start Embree")?;
    writeln!(out, "Embree {} (API {}, tasking {})", d.version, d.api_major, d.tasking_system)?;
    writeln!(out, "  configuration: \"{}\" ({})", config.device_string(), config.describe())?;
    if let Some((isa, why)) = config.isa() {
        writeln!(out, "  ISA: {} ({why})", isa.name())?;
        if isa.native_width() != d.native_width() {
            writeln!(
                out,
                "  note: {} runs {}-wide packets, but the device reports {}",
                isa.name(),
                isa.native_width(),
                d.native_width()
            )?;
        }
    }
    writeln!(
        out,
        "  native packets: 4 {}, 8 {}, 16 {}: {} (set from the ISA the device enabled: 4 from SSE2, 8 from AVX, 16 from AVX-512)",
        yes_no(d.native_ray4),
        yes_no(d.native_ray8),
        yes_no(d.native_ray16),
        d.packet_isa()
    )?;
    writeln!(
        out,
        "  ray masks {}, back-face culling {}, ignores invalid rays {}, spheres {}",
        yes_no(d.ray_mask),
        yes_no(d.backface_culling),
        yes_no(d.ignore_invalid_rays),
        yes_no(d.point_geometry)
    )?;
    Ok(())
}

#[cfg(feature = "embree")]
fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The CPU's instruction sets: with Embree, those of Embree's ISAs it has (as Embree
/// defines them); without, the ones our BVH's kernels care about.
fn cpu_features() -> String {
    #[cfg(feature = "embree")]
    {
        use snell::accel::embree::Isa;
        let on: Vec<_> = Isa::on_this_cpu().iter().map(|i| i.name()).collect();
        let off: Vec<_> = Isa::ALL.iter().filter(|i| !i.on_cpu()).map(|i| i.name()).collect();
        let lacks = if off.is_empty() { String::new() } else { format!("; not {}", off.join(", ")) };
        format!("{} (Embree's ISAs{lacks})", on.join(" "))
    }
    #[cfg(all(not(feature = "embree"), target_arch = "x86_64"))]
    {
        let mut f = Vec::new();
        if std::arch::is_x86_feature_detected!("sse4.2") {
            f.push("SSE4.2");
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            f.push("AVX2");
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            f.push("AVX-512F");
        }
        f.join(" ")
    }
    #[cfg(all(not(feature = "embree"), not(target_arch = "x86_64")))]
    std::env::consts::ARCH.to_string()
}
