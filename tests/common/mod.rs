//! Helpers shared by the integration tests.
#![allow(dead_code)]

use sphlab::case::Case;
use sphlab::probes::Probing;
use sphlab::run::{RunOutput, Session};
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

pub fn case_path(name: &str) -> PathBuf {
    root().join("cases").join(format!("{name}.toml"))
}

pub fn load(name: &str) -> Case {
    Case::load(&case_path(name)).expect("shipped case files are valid")
}

/// The text of a shipped case with `edit` applied; the edit must change it (a shipped case that
/// no longer has what the edit replaces would otherwise make the test pass vacuously).
pub fn edited_text(name: &str, edit: impl FnOnce(String) -> String) -> String {
    let text = std::fs::read_to_string(case_path(name)).unwrap();
    let edited = edit(text.clone());
    assert_ne!(
        edited, text,
        "the edit of {name} changed nothing: update this test"
    );
    edited
}

/// A shipped case with `edit` applied, parsed in place (its reference files resolve from
/// cases/, as the original's do).
pub fn edited(name: &str, edit: impl FnOnce(String) -> String) -> Case {
    Case::from_toml(&edited_text(name, edit), &root().join("cases")).expect("a valid edit")
}

/// A fresh, empty scratch folder for one test.
pub fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab_{tag}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes a shipped case with `edit` applied into `dir/file`, its reference files pointed at
/// cases/data/ so that they resolve from there, for tests that run the binary on a file.
pub fn write_edited(
    name: &str,
    dir: &Path,
    file: &str,
    edit: impl FnOnce(String) -> String,
) -> PathBuf {
    write_text(dir, file, &edited_text(name, edit))
}

/// [`write_edited`] without an edit: a shipped case as a file of its own.
pub fn write_shipped(name: &str, dir: &Path, file: &str) -> PathBuf {
    write_text(
        dir,
        file,
        &std::fs::read_to_string(case_path(name)).unwrap(),
    )
}

fn write_text(dir: &Path, file: &str, text: &str) -> PathBuf {
    let data = root().join("cases").join("data");
    let text = text.replace("file = \"data/", &format!("file = \"{}/", data.display()));
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `case` to `until` and asserts that no health check failed.
pub fn run_case(case: &Case, until: f64) -> RunOutput {
    let out = Session::start(case.clone()).run_to_end(until, &mut ());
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
    // Water that left an open tank over its walls is counted apart; none of it may be lost.
    if s.left_tank.particles == 0 {
        assert_eq!(s.mass_start, s.mass_end, "{}: mass changed", s.case);
    } else {
        // m·n summed two ways: equal to rounding.
        let kept = s.mass_end + s.left_tank.mass;
        assert!(
            (kept - s.mass_start).abs() <= 1e-12 * s.mass_start,
            "{}: mass changed",
            s.case
        );
    }
    assert!(out.sim.fluid.pos.iter().all(|p| p.is_finite()));
}

/// The largest fluid speed at the end of a run [m/s].
pub fn max_speed<V: Probing>(out: &RunOutput<V>) -> f64 {
    out.sim
        .fluid
        .vel
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max)
}

/// A fresh working folder for one run of the binary, in the system's temporary folder, in which
/// `cases/` is the project's (a link): a test names shipped case files by their relative path as
/// a user would, and whatever the run writes by default (`out/…`, the study cache) lands here,
/// never in the project.
pub fn workdir() -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = scratch(&format!("cwd{n}"));
    std::os::unix::fs::symlink(root().join("cases"), dir.join("cases")).expect("link to cases/");
    dir
}

/// The sphlab binary, to be run in a fresh [`workdir`].
pub fn sphlab_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sphlab"));
    command.current_dir(workdir());
    command
}

/// Runs the sphlab binary in a fresh [`workdir`]: (exit code, stdout, stderr).
pub fn sphlab(args: &[&str]) -> (i32, String, String) {
    let out = sphlab_command().args(args).output().expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The values of probe `name` for t ≥ from.
pub fn after<V: Probing>(out: &RunOutput<V>, name: &str, from: f64) -> Vec<f64> {
    let column = out.series.column(name).expect("the case has this probe");
    column
        .into_iter()
        .filter(|&(t, _)| t >= from - 1e-9)
        .map(|(_, v)| v)
        .collect()
}

/// Every probe value of a series as its bits, for comparisons bit for bit.
pub fn bits(series: &sphlab::probes::ProbeSeries) -> Vec<u64> {
    series
        .values
        .iter()
        .flatten()
        .map(|v| v.to_bits())
        .collect()
}

/// The mean of `v`.
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}
