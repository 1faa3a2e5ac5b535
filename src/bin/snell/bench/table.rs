//! The bench's table: one row per record.

use super::Record;

/// The records as a text table, with the ratios as `1.23×`.
pub(super) fn table(records: &[Record]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<30} {:<17} {:>7} {:>10} {:>8} {:>9} {:>9} {:>8} {:>9} {:>8} {:>8} {:>8}",
        "backend",
        "workload",
        "threads",
        "triangles",
        "build s",
        "Mrays/s",
        "B/tri",
        "vs bvh",
        "Mr/cpu-s",
        "vs (cpu)",
        "vs raw",
        "raw(cpu)"
    );
    let times = |x: Option<f64>| x.map(|x| format!("{x:.2}×")).unwrap_or_default();
    for r in records {
        let _ = writeln!(
            out,
            "{:<30} {:<17} {:>7} {:>10} {:>8.3} {:>9.2} {:>9.1} {:>8} {:>9.2} {:>8} {:>8} {:>8}",
            r.backend,
            r.workload,
            r.threads,
            r.triangles,
            r.build_s,
            r.mrays_per_s,
            r.bytes_per_triangle,
            times(r.vs_bvh),
            r.mrays_per_cpu_s,
            times(r.vs_bvh_cpu),
            times(r.vs_raw),
            times(r.vs_raw_cpu)
        );
    }
    out
}
