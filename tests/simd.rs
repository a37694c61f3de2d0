//! The AVX2 build of the neighbour loops does the same operations in the same order as the
//! baseline build (no fused multiply-add), so it must give the same bits. SPHLAB_NO_AVX2 is the
//! seam that selects the baseline build on a processor with AVX2.

mod common;

use sphlab::sph::{Isa, Simulation};

fn bits(sim: &Simulation) -> Vec<u64> {
    let f = &sim.fluid;
    let mut out: Vec<u64> = f
        .pos
        .iter()
        .chain(&f.vel)
        .flat_map(|v| [v.x.to_bits(), v.y.to_bits()])
        .collect();
    out.extend(f.rho.iter().map(|r| r.to_bits()));
    out.push(sim.t.to_bits());
    out
}

#[test]
fn fifty_dam_break_steps_give_the_same_bits_with_and_without_avx2() {
    let case = common::load("dam_break");
    let mut best = case.build().with_isa(Isa::best());
    let mut baseline = case.build().with_isa(Isa::baseline());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        assert_eq!(best.isa().name(), "avx2");
    } else {
        eprintln!("this processor has no AVX2: only the baseline build ran");
    }
    assert_eq!(baseline.isa().name(), "baseline");
    for _ in 0..50 {
        best.step();
        baseline.step();
    }
    assert!(
        best.fluid.vel.iter().any(|v| v.length() > 0.01),
        "the column moves"
    );
    assert!(
        bits(&best) == bits(&baseline),
        "the AVX2 and baseline builds differ"
    );
}

#[test]
fn the_environment_variable_selects_the_baseline_build() {
    let dir = common::scratch("simd");
    let mut probes = Vec::new();
    for (tag, no_avx2) in [("best", false), ("baseline", true)] {
        let out = dir.join(tag);
        let mut cmd = common::sphlab_command();
        cmd.args([
            "run",
            "dam_break",
            "--dx",
            "0.0073",
            "--until",
            "0.05",
            "--out",
            out.to_str().unwrap(),
        ]);
        if no_avx2 {
            cmd.env(sphlab::sph::scheme::NO_AVX2_VARIABLE, "1");
        } else {
            cmd.env_remove(sphlab::sph::scheme::NO_AVX2_VARIABLE);
        }
        let status = cmd.output().unwrap();
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        let expected = if no_avx2 {
            "baseline"
        } else {
            Isa::best().name()
        };
        assert_eq!(summary["isa"], expected, "{tag}");
        probes.push(std::fs::read(out.join("probes.csv")).unwrap());
    }
    assert!(probes[0].len() > 500);
    assert!(
        probes[0] == probes[1],
        "probes.csv differs between the builds"
    );
    std::fs::remove_dir_all(dir).ok();
}
