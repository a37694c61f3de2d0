//! Nothing a user asked to save is lost: a checkpointed run resumed later, or stopped by Ctrl-C
//! and resumed, ends with the same probes.csv, bit for bit, as a run never stopped.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn sphlab(args: &[&str]) -> Output {
    common::sphlab_command().args(args).output().unwrap()
}

fn scratch(tag: &str) -> PathBuf {
    common::scratch(&format!("ckpt_{tag}"))
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// run.json without the fields that measure the machine rather than the run.
fn run_json_physics(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("run.json"))
        .unwrap()
        .lines()
        .filter(|l| {
            ![
                "wall_seconds",
                "cpu_seconds",
                "particle_steps_per_second",
                "threads",
            ]
            .iter()
            .any(|k| l.contains(k))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn resumed_runs_match_an_uninterrupted_run_bit_for_bit() {
    resumes_exactly("dam_break", "0.0073");
}

#[test]
fn a_resumed_run_with_a_moving_plate_matches_too() {
    // The gate moves between the legs, and which pairs it separates was decided at the last
    // list build before the checkpoint: a resumed run must decide the same.
    resumes_exactly("dam_break_gate", "0.0073");
}

#[test]
fn a_resumed_run_with_trapped_air_matches_too() {
    // The map of the cavities and the air each holds travel in the checkpoint; the map is
    // redrawn every 10 steps, wherever the legs stop.
    resumes_exactly("diving_bell", "0.005");
}

#[test]
fn a_resumed_run_with_air_particles_matches_too() {
    // The air particles travel with their own grid and displacements; their lists, and those
    // joining them to the water, are rebuilt from the grids without a re-sort.
    resumes_exactly("diving_bell_air", "0.01");
}

fn resumes_exactly(case: &str, dx: &str) {
    let dir = scratch(&format!("legs_{case}"));
    let (legs, whole) = (dir.join("legs"), dir.join("whole"));
    let common = ["--dx", dx];
    ok(&sphlab(
        &[
            &[
                "run",
                case,
                "--until",
                "0.1",
                "--checkpoint-every",
                "0.05",
                "--out",
                s(&legs),
            ],
            &common[..],
        ]
        .concat(),
    ));
    // A second leg on another thread count, checkpointing as it goes, then a third.
    ok(&sphlab(&[
        "resume",
        s(&legs),
        "--until",
        "0.2",
        "--threads",
        "1",
        "--checkpoint-every",
        "0.03",
    ]));
    ok(&sphlab(&["resume", s(&legs), "--until", "0.3"]));
    ok(&sphlab(
        &[
            &["run", case, "--until", "0.3", "--out", s(&whole)],
            &common[..],
        ]
        .concat(),
    ));
    let a = std::fs::read(legs.join("probes.csv")).unwrap();
    let b = std::fs::read(whole.join("probes.csv")).unwrap();
    assert!(a.len() > 1000);
    assert!(a == b, "probes.csv differs after resuming");
    assert_eq!(run_json_physics(&legs), run_json_physics(&whole));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn ctrl_c_keeps_valid_files_and_a_checkpoint_that_resumes_exactly() {
    let dir = scratch("sigint");
    let (stopped, whole) = (dir.join("stopped"), dir.join("whole"));
    let args = ["run", "dam_break", "--dx", "0.0073", "--until", "1.0"];
    let mut child = common::sphlab_command()
        .args(args)
        .args(["--checkpoint-every", "0.1", "--out", s(&stopped)])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Let it get going, then press Ctrl-C.
    let started = Instant::now();
    while !stopped.join("checkpoint.bin").exists() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    // The run needs several seconds and the signal comes after its first checkpoint at
    // t = 0.1 s, so it must have been interrupted.
    assert_eq!(status.code(), Some(130), "Ctrl-C exits with 130");
    let json = std::fs::read_to_string(stopped.join("run.json")).unwrap();
    assert!(json.contains("\"interrupted\": true"), "{json}");
    let csv = std::fs::read_to_string(stopped.join("probes.csv")).unwrap();
    assert!(
        csv.starts_with("t,front,") && csv.ends_with('\n'),
        "valid CSV"
    );
    ok(&sphlab(&["resume", s(&stopped), "--until", "1.0"]));
    ok(&sphlab(&[&args[..], &["--out", s(&whole)]].concat()));
    let a = std::fs::read(stopped.join("probes.csv")).unwrap();
    let b = std::fs::read(whole.join("probes.csv")).unwrap();
    assert!(a == b, "probes.csv differs after Ctrl-C and resume");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn resume_keeps_the_case_it_started_and_refuses_missing_or_damaged_checkpoints() {
    let dir = scratch("refuse");
    let case = common::write_shipped("still_water", &dir, "tank.toml");
    let text = std::fs::read_to_string(&case).unwrap();
    let (out, whole) = (dir.join("out"), dir.join("whole"));
    let run = |until: &str, out: &Path| {
        ok(&sphlab(&[
            "run",
            s(&case),
            "--dx",
            "0.02",
            "--until",
            until,
            "--checkpoint-every",
            "0.05",
            "--out",
            s(out),
        ]))
    };
    run("0.1", &whole);
    run("0.05", &out);
    // The case file is edited, then deleted: the run goes on with the case it started with,
    // kept in its checkpoint, and says so.
    std::fs::write(&case, text.replace("cfl = 0.5", "cfl = 0.4")).unwrap();
    let edited = sphlab(&["resume", s(&out), "--until", "0.075"]);
    let err = String::from_utf8_lossy(&edited.stderr);
    assert!(edited.status.success(), "{err}");
    assert!(err.contains("has changed since the run started"), "{err}");
    std::fs::remove_file(&case).unwrap();
    ok(&sphlab(&["resume", s(&out), "--until", "0.1"]));
    assert!(
        std::fs::read(out.join("probes.csv")).unwrap()
            == std::fs::read(whole.join("probes.csv")).unwrap()
    );
    let missing = sphlab(&["resume", s(&dir), "--until", "0.1"]);
    let err = String::from_utf8_lossy(&missing.stderr);
    assert_eq!(missing.status.code(), Some(2), "{err}");
    assert!(
        err.contains("checkpoint.bin") && err.lines().count() == 1,
        "{err}"
    );
    let bytes = std::fs::read(out.join("checkpoint.bin")).unwrap();
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 3] ^= 0x10;
    for (damage, expected) in [
        (b"SPHLABCK\x01".to_vec(), "not a sphlab checkpoint"),
        (bytes[..bytes.len() - 100].to_vec(), "damaged"),
        (flipped, "damaged"),
    ] {
        std::fs::write(out.join("checkpoint.bin"), damage).unwrap();
        let damaged = sphlab(&["resume", s(&out), "--until", "0.2"]);
        let err = String::from_utf8_lossy(&damaged.stderr);
        assert_eq!(damaged.status.code(), Some(2), "{err}");
        assert!(err.contains(expected) && err.lines().count() == 1, "{err}");
    }
    std::fs::remove_dir_all(dir).ok();
}

/// A stop that comes with the very step that reaches a probe sample's time (a signal can land
/// there: in one of about 25 steps at L/20) must resume like any other. The run once skipped
/// that sample and the resumed run took it before its first step, when the wall pressures that
/// the point pressure probe reads are not yet recomputed: p_right_wall differed.
#[test]
fn a_stop_on_a_sample_step_resumes_exactly() {
    use sphlab::run::Session;
    use sphlab::run::observer::Hooks;
    use std::ops::ControlFlow;
    let case = common::load("dam_break").with_dx(0.0073).unwrap();
    let interval = case.spec.time.output_interval;
    let until = 0.5;
    let whole = Session::start(case.clone()).run_to_end(until, &mut ());
    // Stop on the step that lands on t = 0.46 s (sample 92), where the right wall is wet.
    let stop_at = 92.0 * interval;
    let mut session = Session::start(case.clone());
    let mut stopper = Hooks {
        after_step: |s: &Session| {
            if s.sim().t == stop_at {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
        times: Vec::new(),
        observe: |_: &Session| {},
    };
    let stop = session.run_to(until, &mut stopper);
    assert_eq!(stop, sphlab::run::Stop::Interrupted);
    assert_eq!(
        session.sim().t,
        stop_at,
        "the stop did not come on the sample's step"
    );
    let resumed = Session::resume(case, session.checkpoint())
        .unwrap()
        .run_to_end(until, &mut ());
    let bits = |s: &sphlab::probes::ProbeSeries| -> Vec<u64> {
        s.times
            .iter()
            .chain(s.values.iter().flatten())
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(resumed.series.times.len(), whole.series.times.len());
    assert!(
        bits(&resumed.series) == bits(&whole.series),
        "the probes differ after resuming"
    );
}

/// A checkpoint streams from the running session's own arrays (nothing copied per particle);
/// what it writes is byte for byte the owned copy's file (but for the wall-clock seconds, read
/// at each call), and reads back to the same bytes.
#[test]
fn the_streamed_checkpoint_is_the_owned_one() {
    use sphlab::checkpoint::Checkpoint;
    use sphlab::run::Session;
    let case = common::load("dam_break").with_dx(0.0073).unwrap();
    let mut session = Session::start(case);
    session.run_to(0.02, &mut ());
    let streamed = session.checkpoint_view().to_bytes();
    let mut read = Checkpoint::from_bytes(&streamed).unwrap();
    assert_eq!(read.to_bytes(), streamed);
    let owned = session.checkpoint();
    read.wall_seconds = owned.wall_seconds;
    assert_eq!(read.to_bytes(), owned.to_bytes());
}
