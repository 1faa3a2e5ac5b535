//! The bench's own tests: the configurations it measures and its figures.

use super::*;

/// A whole run on a small generated mesh: every backend has every workload it
/// should (packets only camera rays), all on the same rays, with the BVH's ratio 1.
#[test]
fn a_run_measures_every_backend_on_the_same_rays() {
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("bench.json");
    let args = BenchArgs {
        meshes: vec!["soup:3000".into()],
        threads: vec![1],
        reps: 2,
        width: 24,
        workloads: Vec::new(),
        quality: vec!["medium".into()],
        robust: vec![true, false],
        bvh_bins: BvhOptions::default().bins,
        bvh_leaf: BvhOptions::default().max_leaf_size,
        bvh_traversal_cost: BvhOptions::default().traversal_cost,
        area_samples: 5,
        packet_width: Vec::new(),
        json: Some(json.clone()),
        render: false,
        spp: None,
        size: None,
        backends: Vec::new(),
        record_limit: 1 << 30,
    };
    run(&args).expect("bench run");
    let records: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json written")).expect("valid json");
    let all = ["primary", "shadow", "incoherent", "secondary", "area-shadow", "area-shadow-batch"];
    let mut expected: Vec<(&str, &str)> = all.iter().map(|&w| ("bvh", w)).collect();
    expected.push(("bvh-packets", "primary"));
    if Backend::available().contains(&Backend::Embree) {
        expected.extend(all.iter().map(|&w| ("embree-medium-robust", w)));
        expected.extend(all.iter().map(|&w| ("embree-medium", w)));
        expected.push(("embree-medium-robust-packets", "primary"));
        expected.push(("embree-medium-robust-packets", "area-shadow-batch"));
        for raw in ["embree-raw", "embree-raw-robust"] {
            expected.extend(all[..4].iter().map(|&w| (raw, w)));
        }
    }
    let mut got: Vec<(&str, &str)> =
        records.iter().map(|r| (r["backend"].as_str().unwrap(), r["workload"].as_str().unwrap())).collect();
    got.sort_unstable();
    expected.sort_unstable();
    assert_eq!(got, expected);
    for r in &records {
        assert_eq!(r["triangles"], 3000);
        assert_eq!(r["threads"], 1);
        assert!(r["mrays_per_s"].as_f64().unwrap() > 0.0, "{r}");
        let same = records.iter().find(|b| b["backend"] == "bvh" && b["workload"] == r["workload"]).unwrap();
        assert_eq!(r["rays"], same["rays"], "{r}");
        if r["backend"] == "bvh" {
            assert_eq!(r["vs_bvh"], 1.0);
        }
        // Packets over our packets where they ran, all else over single rays.
        let rate = |r: &serde_json::Value| r["mrays_per_s"].as_f64().unwrap();
        let packets = r["backend"].as_str().unwrap().contains("-packets") && r["backend"] != "bvh-packets";
        let ours = records.iter().find(|b| b["backend"] == "bvh-packets" && b["workload"] == r["workload"]);
        let base = if packets { ours.unwrap_or(same) } else { same };
        assert!((r["vs_bvh"].as_f64().unwrap() / (rate(r) / rate(base)) - 1.0).abs() < 1e-12, "{r}");
        let backend = r["backend"].as_str().unwrap();
        if backend.starts_with("embree-raw") {
            assert_eq!(r["vs_raw"], 1.0, "{r}");
        } else if backend == "embree-medium" || backend == "embree-medium-robust" {
            let raw = if backend == "embree-medium" { "embree-raw" } else { "embree-raw-robust" };
            let base = records.iter().find(|b| b["backend"] == raw && b["workload"] == r["workload"]);
            let rate = |r: &serde_json::Value| r["mrays_per_s"].as_f64().unwrap();
            match (r["vs_raw"].as_f64(), base.map(|b| rate(r) / rate(b))) {
                // Within the rounding of the rates' trip through JSON.
                (Some(got), Some(expected)) => assert!((got / expected - 1.0).abs() < 1e-12, "{r}"),
                (got, expected) => assert_eq!(got, expected, "{r}"),
            }
        } else {
            assert!(r["vs_raw"].is_null(), "{r}");
        }
    }
    let primary = records.iter().find(|r| r["workload"] == "primary").unwrap();
    assert_eq!(primary["rays"], 24 * 24);
    let hits = records.iter().find(|r| r["workload"] == "incoherent").unwrap()["rays"].as_u64().unwrap();
    let area = records.iter().find(|r| r["workload"] == "area-shadow").unwrap();
    assert_eq!(area["rays"].as_u64().unwrap(), 5 * hits, "five shadow rays per camera hit");
}

#[test]
fn workloads_are_named_as_in_the_table() {
    for kind in Kind::ALL {
        assert!(parse_kind(kind.name()).is_ok_and(|k| k == kind), "{}", kind.name());
    }
    let err = parse_kind("primaries").err().expect("an unknown name");
    assert!(err.starts_with("unknown workload `primaries` (expected one of primary, shadow,"), "{err}");
}
