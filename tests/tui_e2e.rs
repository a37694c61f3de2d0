//! End to end: the real `sphlab` binary driven in a tmux pane as a user would drive it. Load the
//! dam break, watch time advance, pause, refine, quit, and check that the terminal is restored.
//! Skipped (with a message) where tmux is not installed.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    socket: String,
}

impl Tmux {
    /// A 100×30 tmux server of its own (named `socket`) with a plain shell in `dir`, at its prompt.
    fn start(socket: String, dir: &str) -> Self {
        let t = Tmux { socket };
        t.cmd(&[
            "new-session",
            "-d",
            "-s",
            "e2e",
            "-x",
            "100",
            "-y",
            "30",
            "-c",
            dir,
            "env -u NO_COLOR PS1='E2E$ ' bash --norc --noprofile",
        ]);
        t.wait("the shell prompt", 5.0, |s| s.contains("E2E$"));
        t
    }

    fn cmd(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "e2e"];
        args.extend_from_slice(keys);
        self.cmd(&args);
    }

    fn screen(&self) -> String {
        self.cmd(&["capture-pane", "-p", "-t", "e2e"])
    }

    /// Waits until the screen satisfies `ok`; panics with the screen after `secs`.
    fn wait(&self, what: &str, secs: f64, ok: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs_f64(secs);
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            if Instant::now() > deadline {
                panic!("timed out waiting for {what}; screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["-L", &self.socket, "kill-server"])
            .output();
    }
}

/// The number after `key` in the status bar, e.g. `t=` or `N=`.
fn field(screen: &str, key: &str) -> Option<f64> {
    let line = screen
        .lines()
        .rev()
        .find(|l| l.contains(key) && (l.contains("dx=") || key.contains("step")))?;
    let rest = &line[line.find(key)? + key.len()..];
    let num: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    num.parse().ok()
}

#[test]
fn explore_the_dam_break_in_tmux() {
    if Command::new("tmux").arg("-V").output().is_err() {
        println!("SKIPPED tui_e2e: tmux is not installed");
        return;
    }
    let started = Instant::now();
    let t = Tmux::start(
        format!("sphlab-e2e-{}", std::process::id()),
        common::workdir().to_str().unwrap(),
    );
    t.keys(&[env!("CARGO_BIN_EXE_sphlab"), "Enter"]);
    t.wait("the case list", 10.0, |s| {
        s.contains("Cases") && s.contains("dam_break") && s.contains("Pick a case")
    });
    assert_eq!(
        t.cmd(&["display", "-p", "-t", "e2e", "#{alternate_on}"])
            .trim(),
        "1"
    );

    // dam_break is the first case: Enter loads it and it runs.
    t.keys(&["Enter"]);
    let s = t.wait("the dam break running", 10.0, |s| {
        s.contains("running") && field(s, "t=").is_some_and(|x| x > 0.0)
    });
    let t1 = field(&s, "t=").unwrap();
    let n1 = field(&s, "N=").unwrap();
    assert_eq!(n1, 3200.0, "L/40 column: 40 × 80 particles\n{s}");
    let s = t.wait("time to advance", 10.0, |s| {
        field(s, "t=").is_some_and(|x| x > t1)
    });
    assert!(s.contains("dam_break · speed"), "{s}");

    // Space pauses: time stops.
    t.keys(&["Space"]);
    let s = t.wait("paused", 5.0, |s| s.contains("paused"));
    let paused_at = field(&s, "t=").unwrap();
    std::thread::sleep(Duration::from_millis(600));
    let s = t.screen();
    assert_eq!(
        field(&s, "t=").unwrap(),
        paused_at,
        "time moved while paused\n{s}"
    );

    // . steps once while paused.
    let step = field(&s, "· step ").unwrap();
    t.keys(&["."]);
    t.wait("one step", 5.0, |s| {
        field(s, "· step ") == Some(step + 1.0) && s.contains("paused")
    });

    // + refines: the particle count roughly doubles and the run restarts.
    t.keys(&["+"]);
    let s = t.wait("the finer run", 15.0, |s| {
        field(s, "N=").is_some_and(|n| n > n1) && s.contains("running")
    });
    let n2 = field(&s, "N=").unwrap();
    assert!((n2 / n1 - 2.0).abs() < 0.1, "N {n1} → {n2}\n{s}");
    assert!(
        s.contains("fluid particles"),
        "the message tells the new count\n{s}"
    );

    // q quits and the terminal is restored: main screen, prompt, cooked mode with echo.
    t.keys(&["q"]);
    t.wait("the prompt after quitting", 10.0, |s| {
        s.lines().last().is_some_and(|l| l.starts_with("E2E$")) || s.trim_end().ends_with("E2E$")
    });
    assert_eq!(
        t.cmd(&["display", "-p", "-t", "e2e", "#{alternate_on}"])
            .trim(),
        "0"
    );
    assert_eq!(
        t.cmd(&["display", "-p", "-t", "e2e", "#{cursor_flag}"])
            .trim(),
        "1"
    );
    t.keys(&[
        "stty -a | tr ' ' '\\n' | grep -xE -- '-?(icanon|echo)' | tr '\\n' ' '; echo",
        "Enter",
    ]);
    let s = t.wait("stty output", 5.0, |s| {
        s.contains("icanon echo") || s.contains("-icanon") || s.contains("-echo ")
    });
    assert!(s.contains("icanon echo"), "terminal left in raw mode:\n{s}");
    assert!(!s.contains("-icanon") && !s.contains("-echo "), "{s}");
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "took {:?}",
        started.elapsed()
    );
}

/// From a folder without cases: the built-in cases are listed, `--dx` sets the spacing, and the
/// end of the case is said, not shown as a pause; Space runs on.
#[test]
fn a_built_in_case_at_a_given_dx_runs_to_its_end_in_tmux() {
    if Command::new("tmux").arg("-V").output().is_err() {
        println!("SKIPPED tui_e2e: tmux is not installed");
        return;
    }
    let empty = std::env::temp_dir().join(format!("sphlab_e2e_empty_{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let t = Tmux::start(
        format!("sphlab-e2e-end-{}", std::process::id()),
        empty.to_str().unwrap(),
    );
    let command = format!("{} tui still_water --dx 0.02", env!("CARGO_BIN_EXE_sphlab"));
    t.keys(&[&command, "Enter"]);
    let s = t.wait("the end of the case", 60.0, |s| s.contains("finished"));
    assert!(s.contains("sloshing (built in)"), "{s}");
    assert_eq!(
        field(&s, "N=").unwrap(),
        120.0,
        "0.4 × 0.12 m at dx = 0.02 m\n{s}"
    );
    assert!(s.contains("end of case reached (t = 1 s)"), "{s}");
    t.keys(&["Space"]);
    t.wait("running on", 10.0, |s| {
        s.contains("running") && field(s, "t=").is_some_and(|x| x > 1.0)
    });
    t.keys(&["q"]);
    t.wait("the prompt after quitting", 10.0, |s| {
        s.trim_end().ends_with("E2E$")
    });
    std::fs::remove_dir_all(empty).ok();
}
