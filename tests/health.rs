//! A run that leaves its health limits stops with a message saying what, where and what to try,
//! keeps the healthy part of its results on disk and exits non-zero.

mod common;

use std::path::PathBuf;

/// A shipped case with `from` replaced by `to` as a file in a fresh folder named after `tag`;
/// returns the folder and the case file.
fn edited_case(case: &str, from: &str, to: &str, tag: &str) -> (PathBuf, PathBuf) {
    let dir = common::scratch(tag);
    let file = common::write_edited(case, &dir, &format!("{tag}.toml"), |t| t.replace(from, to));
    (dir, file)
}

#[test]
fn leaving_the_density_band_stops_the_run_and_keeps_results() {
    // Static water is already compressed by ~0.5% at the bottom: a 0.6% band fails when the
    // collapsing column first squeezes the corner, a few output intervals in.
    let (dir, case) = edited_case(
        "dam_break",
        "density_band = 0.3",
        "density_band = 0.006",
        "tight",
    );
    let out = common::sphlab_command()
        .args([
            "run",
            case.to_str().unwrap(),
            "--dx",
            "0.0073",
            "--until",
            "0.3",
        ])
        .args(["--out", dir.join("out").to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("health.density_band") && stderr.contains("particle"),
        "{stderr}"
    );
    let csv = std::fs::read_to_string(dir.join("out/probes.csv")).unwrap();
    let rows = csv.lines().count();
    assert!(rows > 2 && rows < 61, "{rows} rows: the healthy part only");
    let json = std::fs::read_to_string(dir.join("out/run.json")).unwrap();
    assert!(json.contains("\"failure\": \"at t ="), "{json}");
    // A healthy state is on disk (the last one kept, a few seconds of computing before the
    // failure), at one of the samples written, with the series up to it; the side file it was
    // kept in is gone.
    let bytes = std::fs::read(dir.join("out/checkpoint.bin")).unwrap();
    let state = sphlab::checkpoint::Checkpoint::from_bytes(&bytes).unwrap();
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let kept = state.series.times.len();
    assert!(kept >= 1 && kept <= times.len(), "{kept} samples kept");
    assert_eq!(state.series.times, times[..kept]);
    assert_eq!(state.solver.t, times[kept - 1]);
    assert!(!dir.join("out/.last_healthy.bin").exists());
    std::fs::remove_dir_all(dir).ok();
}

/// Absurd artificial viscosity makes dt collapse within the first output interval. The run must
/// stop there, not crawl towards the next output time for ever (as it once did: the collapse was
/// only checked at output times).
#[test]
fn a_collapsing_time_step_stops_the_run_at_once() {
    let (dir, case) = edited_case("still_water", "alpha = 0.1", "alpha = 1e300", "viscous");
    let mut child = common::sphlab_command()
        .args(["run", case.to_str().unwrap(), "--until", "1.0"])
        .args(["--out", dir.join("out").to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // It stops in well under a second; a minute means it is stepping with dt ≈ 0.
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().ok();
            panic!("the run did not stop within 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("the run stopped at t = 0.000"), "{stderr}");
    // Numbers stay readable even for a particle flung to 1e290 m.
    assert!(stderr.lines().all(|l| l.len() < 400), "{stderr}");
    std::fs::remove_dir_all(dir).ok();
}
