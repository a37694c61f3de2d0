//! Over SSH nothing is lost: a run stopped by SIGHUP (the session closing) or SIGTERM writes what
//! it did and a checkpoint, exactly as Ctrl-C does, even when its terminal is gone; a run killed
//! without warning (SIGKILL) leaves the probe samples flushed so far.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Starts a dam break at L/20 to `until` into `out`, its stderr a pipe whose reading end is
/// closed at once: every message after that fails, as on a terminal that has gone away.
fn start(out: &Path, until: &str) -> Child {
    let mut child = common::sphlab_command()
        .args([
            "run",
            "dam_break",
            "--dx",
            "0.0073",
            "--until",
            until,
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    child
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Waits for the child, at most a minute.
fn wait(child: &mut Child) -> i32 {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code().unwrap_or(-1);
        }
        assert!(Instant::now() < deadline, "the run did not stop");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The data rows of probes.csv, each checked to be whole (as many fields as the header).
fn rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let columns = lines.next().expect("a header").split(',').count();
    lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            assert_eq!(fields.len(), columns, "a cut row: {l:?}");
            assert!(fields.iter().all(|f| f.parse::<f64>().is_ok()), "{l:?}");
        })
        .count()
}

#[test]
fn sighup_keeps_the_results_and_a_checkpoint_that_resumes_from_another_folder() {
    let dir = common::scratch("sighup");
    let out = dir.join("out");
    // Long enough (about 4 s here) that the signal comes while it runs, on a fast machine too.
    let mut child = start(&out, "6.0");
    std::thread::sleep(Duration::from_secs(2));
    signal(&child, "HUP");
    assert_eq!(wait(&mut child), 129, "exit code of SIGHUP");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(summary["interrupted"], true);
    assert!(summary["signal"].as_str().unwrap().contains("SIGHUP"));
    let t = summary["sim_seconds"].as_f64().unwrap();
    assert!(t > 0.0 && t < 6.0, "stopped at t = {t}");
    assert!(rows(&out.join("probes.csv")) >= 2);
    assert!(out.join("checkpoint.bin").exists());

    // Resumed from an unrelated folder (a copy of the output folder would do as well) ...
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let resumed = common::sphlab_command()
        .current_dir(&elsewhere)
        .args(["resume", out.to_str().unwrap(), "--until", "6.0"])
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    // ... it ends with the same probes as a run never stopped.
    let whole = dir.join("whole");
    let (code, _, err) = common::sphlab(&[
        "run",
        "dam_break",
        "--dx",
        "0.0073",
        "--until",
        "6.0",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read(out.join("probes.csv")).unwrap()
            == std::fs::read(whole.join("probes.csv")).unwrap(),
        "the resumed run's probes differ from the uninterrupted run's"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn sigterm_is_handled_like_ctrl_c() {
    let dir = common::scratch("sigterm");
    let out = dir.join("out");
    let mut child = start(&out, "6.0");
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "TERM");
    assert_eq!(wait(&mut child), 143, "exit code of SIGTERM");
    assert!(rows(&out.join("probes.csv")) >= 2);
    assert!(out.join("run.json").exists() && out.join("checkpoint.bin").exists());
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn sigkill_leaves_the_samples_flushed_so_far() {
    let dir = common::scratch("sigkill");
    let out = dir.join("out");
    let mut child = start(&out, "20.0");
    // Flushes come every 2 s of wall time: after 5 s there have been two.
    std::thread::sleep(Duration::from_secs(5));
    signal(&child, "KILL");
    wait(&mut child);
    let n = rows(&out.join("probes.csv"));
    assert!(n >= 10, "{n} samples on disk after 5 s");
    assert!(
        !out.join("run.json").exists(),
        "a killed run writes no summary"
    );
    std::fs::remove_dir_all(dir).ok();
}
