//! Nothing a user keeps is overwritten or mixed: a run holds its output folder (a second run into
//! it is refused at once, a run killed with SIGKILL blocks nothing), and a full disk keeps every
//! sample computed, leaves no temporary file and says how much room the run needs.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A dam break at L/40 to 2 s into `out`, long enough (tens of seconds) to be caught running.
fn start_long_run(out: &Path) -> std::process::Child {
    let child = common::sphlab_command()
        .args([
            "run",
            "dam_break",
            "--until",
            "2",
            "--threads",
            "1",
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Holding the folder is the first thing a run does: its lock file names it once it holds.
    let lock = out.join(sphlab::util::folder_lock::LOCK_FILE);
    let started = Instant::now();
    while !std::fs::read_to_string(&lock).is_ok_and(|t| t.contains("sphlab run")) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

#[test]
fn a_second_run_into_a_held_folder_is_refused_and_a_killed_run_blocks_nothing() {
    let dir = common::scratch("held_folder");
    let out = dir.join("out");
    let mut first = start_long_run(&out);
    for command in [
        vec!["run", "dam_break", "--dx", "0.0073", "--until", "0.05"],
        vec!["render", "dam_break", "--dx", "0.0073", "--times", "0.05"],
        vec!["resume"],
    ] {
        let started = Instant::now();
        let mut args = command.clone();
        if command[0] == "resume" {
            args.push(s(&out));
        } else {
            args.extend(["--out", s(&out)]);
        }
        let o = common::sphlab_command().args(&args).output().unwrap();
        let err = text(&o);
        assert_eq!(o.status.code(), Some(2), "{command:?}: {err}");
        assert!(
            err.contains("is in use by another sphlab run")
                && err.contains(&format!("process {}", first.id()))
                && err.lines().count() == 1,
            "{command:?}: {err}"
        );
        // Refused before it computes anything: the binary's start-up only.
        assert!(started.elapsed() < Duration::from_secs(5), "{command:?}");
    }
    assert!(
        first.try_wait().unwrap().is_none(),
        "the first run was disturbed"
    );
    first.kill().unwrap(); // SIGKILL: no chance to clean up
    first.wait().unwrap();
    let o = common::sphlab_command()
        .args(["run", "dam_break", "--dx", "0.0073", "--until", "0.05"])
        .args(["--out", s(&out)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("replacing the results of an earlier run"),
        "{}",
        text(&o)
    );
    let csv = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    assert_eq!(csv.lines().last().unwrap().split(',').next(), Some("0.05"));
    std::fs::remove_dir_all(dir).ok();
}

/// A 200 kB tmpfs mounted at `dir` (root only: elsewhere None, and the test says it skipped).
fn small_disk(dir: &Path) -> Option<SmallDisk> {
    std::fs::create_dir_all(dir).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=200k", "tmpfs", s(dir)])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success());
    mounted.then(|| SmallDisk(dir.to_path_buf()))
}

struct SmallDisk(std::path::PathBuf);

impl Drop for SmallDisk {
    fn drop(&mut self) {
        Command::new("umount").arg(&self.0).status().ok();
    }
}

/// Every file under `dir`, hidden ones included.
fn files(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        if e.path().is_dir() {
            found.extend(files(&e.path()));
        } else {
            found.push(e.path().display().to_string());
        }
    }
    found
}

#[test]
fn a_full_disk_keeps_every_sample_and_no_temporary_file() {
    let dir = common::scratch("full_disk");
    let Some(disk) = small_disk(&dir.join("disk")) else {
        println!("SKIPPED full disk: cannot mount a tmpfs here (needs root)");
        return;
    };
    // Frames of ~60 kB every 10 ms: the third does not fit.
    let out = disk.0.join("frames");
    let o = common::sphlab_command()
        .args(["run", "dam_break", "--dx", "0.0073", "--until", "1"])
        .args(["--frames-every", "0.01", "--out", s(&out)])
        .output()
        .unwrap();
    let err = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("No space left on device") && err.contains("the run needs about"),
        "{err}"
    );
    let stray: Vec<_> = files(&out)
        .into_iter()
        .filter(|f| f.ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty(), "temporary files left: {stray:?}");
    // Every sample up to the failure, which came at a frame time, the last sample's.
    let csv = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let failed_at: f64 = err
        .split("stopped at t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.parse().ok())
        .expect("the message says when");
    let interval = 0.005;
    assert_eq!(
        times.len(),
        (failed_at / interval).round() as usize + 1,
        "{csv}"
    );
    assert!((times.last().unwrap() - failed_at).abs() < 1e-9);
    std::fs::remove_dir_all(&out).unwrap();

    // A run whose last healthy state (~280 kB at L/40) cannot fit still writes all it computed,
    // and says what it could not keep.
    let out = disk.0.join("healthy");
    let o = common::sphlab_command()
        .args(["run", "dam_break", "--until", "0.2", "--out", s(&out)])
        .output()
        .unwrap();
    let err = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("warning: cannot write") && err.contains(".last_healthy.bin"));
    let csv = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 41, "{csv}");
    assert!(!files(&out).iter().any(|f| f.ends_with(".tmp")));
    drop(disk);
    std::fs::remove_dir_all(dir).ok();
}
