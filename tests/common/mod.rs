//! Helpers shared by the integration tests.
#![allow(dead_code)]

use sphlab::case::Case;
use sphlab::run::{RunOutput, run};
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(format!("{name}.toml"))
}

pub fn load(name: &str) -> Case {
    Case::load(&case_path(name)).expect("shipped case files are valid")
}

pub fn run_case(case: &Case, until: f64) -> RunOutput {
    let out = run(case, until, |_| std::ops::ControlFlow::Continue(()));
    assert_eq!(
        out.summary.failure,
        None,
        "{}: a health check failed",
        case.name()
    );
    out
}

/// Checks shared by every validation run: no particle lost or outside the walls, mass exact.
pub fn assert_conserved(out: &RunOutput) {
    let s = &out.summary;
    assert_eq!(
        s.particles_outside, 0,
        "{}: particles left the fluid domain",
        s.case
    );
    assert_eq!(s.mass_start, s.mass_end, "{}: mass changed", s.case);
    assert!(out.sim.fluid.pos.iter().all(|p| p.is_finite()));
}

/// The largest fluid speed at the end of a run [m/s].
pub fn max_speed(out: &RunOutput) -> f64 {
    out.sim
        .fluid
        .vel
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max)
}

/// Runs the sphlab binary from the project root: (exit code, stdout, stderr).
pub fn sphlab(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sphlab"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
