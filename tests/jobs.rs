//! A study beyond one machine, as a user runs it: `--emit-jobs` writes the jobs, GNU parallel
//! runs them on 2 job slots (CI installs it and sets SPHLAB_REQUIRE_PARALLEL; elsewhere the
//! jobs run one after another through `sh` when parallel is missing), `--collect` writes the
//! study. Its numbers must be those of the local study bit for bit, and its files those of a
//! local study of the same runs; a missing run is named with its log.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PLAN: [&str; 4] = [
    "dam_break",
    "--dx-list",
    "0.0146,0.0122,0.0097,0.0073",
    "--until",
];
const UNTIL: &str = "0.2";

fn sphlab(args: &[&str]) -> Output {
    common::sphlab_command().args(args).output().unwrap()
}

/// `sphlab study` of the plan with `extra` options.
fn study(extra: &[&str]) -> Output {
    let mut args = vec!["study"];
    args.extend(PLAN);
    args.push(UNTIL);
    args.extend(extra);
    sphlab(&args)
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab-jobs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn has_parallel() -> bool {
    Command::new("parallel")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs every line of jobs.txt: with GNU parallel on 2 slots if it is there.
fn run_jobs(jobs: &Path) {
    let file = std::fs::File::open(jobs).unwrap();
    let out = if has_parallel() {
        Command::new("parallel")
            .args(["--will-cite", "-j", "2"])
            .stdin(file)
            .output()
            .unwrap()
    } else {
        assert!(
            std::env::var_os("SPHLAB_REQUIRE_PARALLEL").is_none(),
            "GNU parallel is required here (apt-get install parallel)"
        );
        eprintln!("GNU parallel is not installed: running the jobs with sh");
        Command::new("sh").stdin(file).output().unwrap()
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// study.csv's rows as (column, value) pairs, without the columns that time the runs or say
/// where they came from, which no two executions share.
fn physics(csv: &Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let timing = [
        "wall_seconds",
        "cpu_seconds",
        "particle_steps_per_second",
        "reused",
    ];
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .filter(|(h, _)| !timing.contains(&h.as_str()))
                .collect()
        })
        .collect()
}

#[test]
fn jobs_run_with_gnu_parallel_and_collect_into_the_local_study() {
    let dir = scratch();
    let jobs = dir.join("jobs");
    let path = |p: &Path| p.to_str().unwrap().to_string();
    let emitted = study(&[
        "--emit-jobs",
        &path(&jobs),
        "--cache",
        &path(&dir.join("c")),
    ]);
    ok(&emitted);
    let lines = std::fs::read_to_string(jobs.join("jobs.txt")).unwrap();
    assert_eq!(lines.lines().count(), 4, "{lines}");
    assert!(jobs.join("case/dam_break.toml").exists());
    assert!(jobs.join("case/data/koshizuka_oka_1996_front.csv").exists());
    run_jobs(&jobs.join("jobs.txt"));
    let collected = dir.join("collected");
    ok(&study(&[
        "--collect",
        &path(&jobs),
        "--out",
        &path(&collected),
    ]));

    // The same numbers as a study computed here, in a cache of its own.
    let local = dir.join("local");
    let fresh = dir.join("fresh");
    ok(&study(&["--cache", &path(&fresh), "--out", &path(&local)]));
    let rows = physics(&collected.join("study.csv"));
    assert_eq!(rows.len(), 4);
    assert_eq!(rows, physics(&local.join("study.csv")));
    // And the same files, bit for bit, as a local study of the jobs' runs.
    let again = dir.join("again");
    ok(&study(&[
        "--cache",
        &path(&jobs.join("runs")),
        "--out",
        &path(&again),
    ]));
    for f in [
        "study.csv",
        "study.md",
        "cost_accuracy.png",
        "convergence.png",
    ] {
        assert!(
            std::fs::read(collected.join(f)).unwrap() == std::fs::read(again.join(f)).unwrap(),
            "{f} differs"
        );
    }

    // A Slurm array task runs its line of jobs.txt: check the script as bash reads it, then
    // run run 2's task as Slurm would (the #SBATCH lines are comments to bash).
    let script = std::fs::read_to_string(jobs.join("slurm.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=1-4\n"), "{script}");
    let time = script
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --time="))
        .unwrap();
    let parts: Vec<u32> = time.split(':').map(|p| p.parse().unwrap()).collect();
    assert!(parts.len() == 3 && parts[1] < 60 && parts[2] < 60, "{time}");
    assert!(parts[0] * 60 + parts[1] >= 5, "{time}");
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(jobs.join("slurm.sbatch"))
        .output()
        .unwrap();
    assert!(
        syntax.status.success(),
        "{}",
        String::from_utf8_lossy(&syntax.stderr)
    );
    std::fs::remove_dir_all(jobs.join("runs")).unwrap();
    std::fs::create_dir_all(jobs.join("runs")).unwrap();
    // The jobs come longest first: run 2 (the second coarsest of four) is on line 3.
    let line = lines.lines().position(|l| l.contains("--only 2 ")).unwrap() + 1;
    assert_eq!(line, 3, "{lines}");
    let task = Command::new("bash")
        .arg(jobs.join("slurm.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", line.to_string())
        .output()
        .unwrap();
    assert!(
        task.status.success(),
        "{}",
        String::from_utf8_lossy(&task.stderr)
    );
    let log = std::fs::read_to_string(jobs.join("logs/run_2.log")).unwrap();
    assert!(log.contains("run 2/4 dx = 0.0122"), "{log}");

    // Only run 2 has run now; the others' old logs say how they ended, or there is none.
    std::fs::write(jobs.join("logs/run_3.log"), "setting up\nKilled\n").unwrap();
    std::fs::remove_file(jobs.join("logs/run_4.log")).unwrap();
    let partial = dir.join("partial");
    let o = study(&["--collect", &path(&jobs), "--out", &path(&partial)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("missing: run 3 dx = 0.0097") && err.contains("ends: Killed"),
        "{err}"
    );
    assert!(
        err.contains("missing: run 4") && err.contains("has not run"),
        "{err}"
    );
    let md = std::fs::read_to_string(partial.join("study.md")).unwrap();
    assert!(md.contains("1 of 4 runs"), "{md}");
    assert!(
        md.contains("- run 1 (dx = 0.0146): no finished run in"),
        "{md}"
    );
    assert_eq!(physics(&partial.join("study.csv")).len(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_job_options_are_one_line_errors() {
    for (extra, needle) in [
        (vec!["--only", "9"], "runs 1 to 4"),
        (vec!["--only", "0"], "runs 1 to 4"),
        (
            vec!["--emit-jobs", "/tmp/x", "--collect", "/tmp/y"],
            "cannot be used with",
        ),
    ] {
        let o = study(&extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
    }
}
