//! `sphlab bench`: a tiny configuration runs and writes a complete bench.json; bad arguments are
//! refused with one line and exit code 2.

mod common;

use common::sphlab;

fn positive(v: &serde_json::Value, path: &str) -> f64 {
    let x = v
        .pointer(path)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("bench.json lacks the number {path}: {v}"));
    assert!(x.is_finite() && x > 0.0, "{path} = {x}");
    x
}

#[test]
fn tiny_bench_writes_bench_json() {
    let dir = std::env::temp_dir().join(format!("sphlab_bench_{}", std::process::id()));
    let (code, stdout, stderr) = sphlab(&[
        "bench",
        "dam_break",
        "--dx-list",
        "0.02,0.014",
        "--steps",
        "5",
        "--warmup",
        "3",
        "--threads-list",
        "1,2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("parallel efficiency"), "{stdout}");
    assert!(stdout.contains("time per step ∝ N^"), "{stdout}");
    let text = std::fs::read_to_string(dir.join("bench.json")).expect("bench.json written");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["case"], "dam_break");
    let configs = v["configs"].as_array().unwrap();
    assert_eq!(configs.len(), 4, "2 spacings × 2 thread counts");
    for (k, c) in configs.iter().enumerate() {
        assert_eq!(c["steps"], 5);
        assert_eq!(c["threads"], if k % 2 == 0 { 1 } else { 2 });
        for path in [
            "/fluid_particles",
            "/wall_particles",
            "/dt_mean",
            "/seconds_per_step_mean/neighbours",
            "/seconds_per_step_mean/wall_pressure",
            "/seconds_per_step_mean/forces",
            "/seconds_per_step_mean/density_rate",
            "/seconds_per_step_mean/integrate",
            "/seconds_per_step_mean/time_step",
            "/seconds_per_step_median/forces",
            "/step_seconds/mean",
            "/step_seconds/median",
            "/probes/seconds_per_sample",
            "/probes/seconds_per_step",
            "/particle_steps_per_second",
            "/pairs/fluid_fluid",
            "/pairs/fluid_wall",
            "/pairs/evaluations_per_step",
            "/pair_evaluations_per_second",
            "/forces_pairs_per_second",
            "/density_pairs_per_second",
            "/memory/solver_bytes_per_fluid_particle",
        ] {
            positive(c, path);
        }
        // Phase means add up to the mean step.
        let sum: f64 = [
            "neighbours",
            "wall_pressure",
            "forces",
            "density_rate",
            "integrate",
            "time_step",
        ]
        .iter()
        .map(|p| c["seconds_per_step_mean"][p].as_f64().unwrap())
        .sum();
        let mean = c["step_seconds"]["mean"].as_f64().unwrap();
        assert!(
            (sum - mean).abs() <= 1e-9 * mean.max(1.0),
            "{sum} vs {mean}"
        );
    }
    // Same state on 1 and 2 threads: same pair counts.
    assert_eq!(configs[0]["pairs"], configs[1]["pairs"]);
    let exponents = v["exponents"].as_array().unwrap();
    assert_eq!(exponents.len(), 2);
    assert!(exponents[0]["exponent"].as_f64().unwrap().is_finite());
    let eff = v["parallel_efficiency"].as_array().unwrap();
    assert_eq!(eff.len(), 2);
    positive(&eff[0], "/efficiency");
    std::fs::remove_dir_all(dir).ok();
}

/// A case in space benches as one in the plane does: the same report, in three dimensions.
#[test]
fn bench_in_space() {
    let dir = std::env::temp_dir().join(format!("sphlab_bench_3d_{}", std::process::id()));
    let (code, stdout, stderr) = sphlab(&[
        "bench",
        "dam_break_3d",
        "--dx-list",
        "0.08,0.07",
        "--steps",
        "3",
        "--warmup",
        "2",
        "--threads-list",
        "1,2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("parallel efficiency"), "{stdout}");
    let text = std::fs::read_to_string(dir.join("bench.json")).expect("bench.json written");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["dimensions"], 3);
    let configs = v["configs"].as_array().unwrap();
    assert_eq!(configs.len(), 4, "2 spacings × 2 thread counts");
    for c in configs {
        positive(c, "/particle_steps_per_second");
        positive(c, "/memory/solver_bytes_per_fluid_particle");
        positive(c, "/memory/solver_bytes_per_particle");
        // A lattice point has 56 others within the support 2h = 2.4 dx in space (20 in the
        // plane); fewer near the surface and the walls, never more at rest.
        let per_particle = positive(c, "/pairs/fluid_fluid_per_particle");
        assert!(
            (20.0..=56.0).contains(&per_particle),
            "{per_particle} fluid neighbours per particle"
        );
    }
    // The column is 1.228 x 1 x 0.55 m: at dx = 0.08 a lattice of 15 x 12 x 7 (whole spacings).
    assert_eq!(configs[0]["fluid_particles"], 15 * 12 * 7);
    assert_eq!(configs[0]["pairs"], configs[1]["pairs"]);
    std::fs::remove_dir_all(dir).ok();
}

/// `--from T`: every thread count measures the same developed state at t = T.
#[test]
fn bench_from_a_developed_flow() {
    let dir = std::env::temp_dir().join(format!("sphlab_bench_from_{}", std::process::id()));
    let (code, _, stderr) = sphlab(&[
        "bench",
        "dam_break",
        "--dx-list",
        "0.02",
        "--from",
        "0.2",
        "--steps",
        "5",
        "--warmup",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("advancing to t = 0.2 s"), "{stderr}");
    let text = std::fs::read_to_string(dir.join("bench.json")).expect("bench.json written");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let configs = v["configs"].as_array().unwrap();
    assert_eq!(configs.len(), 2);
    for c in configs {
        let t0 = c["t_start"].as_f64().unwrap();
        assert!(t0 > 0.2 && t0 < 0.21, "measured from t = {t0}");
    }
    assert_eq!(configs[0]["t_start"], configs[1]["t_start"]);
    assert_eq!(configs[0]["pairs"], configs[1]["pairs"]);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn bad_bench_arguments_exit_2_with_one_line() {
    for args in [
        &["bench", "--dx-list", "0"][..],
        &["bench", "--dx-list", "-0.01"],
        &["bench", "--dx-list", "0.01,abc"],
        &["bench", "--steps", "0"],
        &["bench", "--steps", "-3"],
        &["bench", "--threads-list", "0"],
        &["bench", "--from", "-1"],
        &["bench", "--from", "soon"],
        &["bench", "--from", "100"],
        &["bench", "no_such_case"],
    ] {
        let (code, _, stderr) = sphlab(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {stderr}");
        assert!(lines[0].starts_with("error: "), "{args:?}: {stderr}");
    }
}
