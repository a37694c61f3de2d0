//! Bad case files and arguments: one clear line naming the file and field, exit code 2, no panic.

mod common;

use std::path::{Path, PathBuf};

/// Runs sphlab: (exit code, stderr).
fn sphlab(args: &[&str]) -> (i32, String) {
    let (code, _, stderr) = common::sphlab(args);
    (code, stderr)
}

/// The shipped dam_break case with one edit, as a file of its own.
fn edited_case(tag: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab_bad_input_{}", std::process::id()));
    common::write_edited("dam_break", &dir, &format!("{tag}.toml"), edit)
}

fn assert_rejected(path: &Path, field: &str, reason: &str) {
    let (code, stderr) = sphlab(&["run", path.to_str().unwrap(), "--until", "0.001"]);
    assert_eq!(code, 2, "exit code for {}: stderr {stderr}", path.display());
    assert!(!stderr.contains("panicked"), "{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .expect("an error line");
    assert_eq!(
        stderr.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "{stderr}"
    );
    assert!(
        line.contains(&path.display().to_string()),
        "file not named: {line}"
    );
    assert!(line.contains(field), "field {field} not named: {line}");
    assert!(line.contains(reason), "reason {reason:?} not given: {line}");
    // Shown with --nocapture: the list of bad inputs and what each printed.
    eprintln!("{line}");
}

#[test]
fn typo_in_a_key_is_rejected() {
    let p = edited_case("typo", |t| t.replace("h_over_dx = 1.2", "h_over_dz = 1.2"));
    assert_rejected(&p, "resolution", "unknown field `h_over_dz`");
}

#[test]
fn unknown_effect_is_rejected() {
    let p = edited_case("effect", |t| {
        t.replace(
            "[effects.gravity]",
            "[effects.surface_tension]\nsigma = 0.07\n\n[effects.gravity]",
        )
    });
    assert_rejected(&p, "effects", "unknown field `surface_tension`");
}

#[test]
fn missing_effect_parameter_is_rejected() {
    let p = edited_case("missing", |t| t.replace("alpha = 0.1", ""));
    assert_rejected(&p, "effects.artificial_viscosity", "missing field `alpha`");
}

#[test]
fn wrong_type_is_rejected() {
    let p = edited_case("type", |t| t.replace("width = 0.584", "width = \"wide\""));
    assert_rejected(&p, "tank.width", "invalid type");
}

#[test]
fn fluid_outside_the_tank_is_rejected() {
    let p = edited_case("outside", |t| {
        t.replacen("x = [0.0, 0.146]", "x = [0.0, 0.7]", 1)
    });
    assert_rejected(&p, "fluid_block[0].x", "outside the tank");
}

#[test]
fn non_positive_dx_is_rejected() {
    for dx in ["0.0", "-0.001"] {
        let p = edited_case(&format!("dx{dx}"), |t| {
            t.replace("dx = 0.00365", &format!("dx = {dx}"))
        });
        assert_rejected(&p, "resolution.dx", "positive");
    }
    let (code, stderr) = sphlab(&["run", "cases/dam_break.toml", "--dx", "-1"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--dx") && stderr.contains("positive"),
        "{stderr}"
    );
}

#[test]
fn absurd_particle_count_and_cfl_are_rejected() {
    let p = edited_case("huge", |t| t.replace("dx = 0.00365", "dx = 0.00001"));
    assert_rejected(&p, "resolution.dx", "million particles");
    let p = edited_case("cfl", |t| {
        let line = t
            .lines()
            .find(|l| l.starts_with("cfl = "))
            .expect("a cfl line");
        t.replace(line, "cfl = 1.5")
    });
    assert_rejected(&p, "time.cfl", "(0, 1]");
}

#[test]
fn obstacle_overlapping_the_fluid_is_rejected() {
    let p = edited_case("overlap", |t| {
        t.replace(
            "[effects.gravity]",
            "[[obstacle]]\nx = [0.1, 0.2]\ny = [0.0, 0.05]\n\n[effects.gravity]",
        )
    });
    assert_rejected(&p, "obstacle[0]", "overlaps fluid_block[0]");
}

#[test]
fn load_peak_takes_one_window_or_a_list_of_increasing_windows() {
    let with = |tag: &str, peaks: &str| {
        edited_case(tag, |t| {
            t.replace(
                "bubble_at = 0.8",
                &format!("bubble_at = 0.8\nload_peak = {peaks}"),
            )
        })
    };
    let p = with("peak_shape", "[[1.0, 2.0], 3.0]");
    assert_rejected(
        &p,
        "study.load_peak",
        "a window [T0, T1] or a list of windows",
    );
    let p = with("peak_order", "[[1.0, 2.0], [4.0, 3.0]]");
    assert_rejected(
        &p,
        "study.load_peak",
        "[4, 3] is not a window [T0, T1] with T0 < T1",
    );
    for good in ["[1.0, 2.0]", "[[1.0, 2.0], [3.0, 4.0]]"] {
        let p = with("peak_good", good);
        let (code, stderr) = sphlab(&["run", p.to_str().unwrap(), "--until", "0.001"]);
        assert_eq!(code, 0, "load_peak = {good}: {stderr}");
    }
}

#[test]
fn missing_file_is_a_clear_error() {
    let (code, stderr) = sphlab(&["run", "cases/no_such_case.toml"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no_such_case.toml") && stderr.contains("cannot read"),
        "{stderr}"
    );
}

#[test]
fn wendland_with_too_few_neighbours_is_rejected() {
    let p = edited_case("wendland", |t| {
        t.replace("kernel = \"cubic_spline\"", "kernel = \"wendland_c2\"")
    });
    assert_rejected(&p, "resolution.h_over_dx", "Wendland C2");
}

/// The shipped dam_break_gate case with one edit, as a file of its own.
fn edited_gate(tag: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab_bad_input_{}", std::process::id()));
    common::write_edited("dam_break_gate", &dir, &format!("{tag}.toml"), edit)
}

#[test]
fn bad_plates_and_motions_are_rejected_with_their_field() {
    let cases: [(&str, &str, &str, &str, &str); 8] = [
        (
            "law",
            "law = \"constant_velocity\"",
            "law = \"teleport\"",
            "plate",
            "unknown variant `teleport`",
        ),
        (
            "missing",
            "speed = 3.46             # m/s",
            "",
            "plate[0].motion.speed",
            "needs speed",
        ),
        (
            "stray",
            "speed = 3.46             # m/s",
            "speed = 3.46\nperiod = 1.0",
            "plate[0].motion.period",
            "not a parameter of law \"constant_velocity\"",
        ),
        (
            "axis",
            "direction = [0.0, 1.0]",
            "direction = [0.0, 0.0]",
            "plate[0].motion.direction",
            "non-zero",
        ),
        (
            "both",
            "direction = [0.0, 1.0]",
            "direction = [0.0, 1.0]\npivot = [0.1, 0.1]",
            "plate[0].motion.pivot",
            "not both",
        ),
        (
            "thick",
            "thickness = 0.003",
            "thickness = 0.0",
            "plate[0].thickness",
            "above zero",
        ),
        (
            "overlap",
            "from = [0.1475, 0.0] ",
            "from = [0.1, 0.0] ",
            "plate[0]",
            "overlaps fluid_block[0]",
        ),
        (
            "outside",
            "to = [0.1475, 0.40]",
            "to = [0.1475, 1.5]",
            "plate[0].to",
            "outside the tank",
        ),
    ];
    for (tag, from, to, field, reason) in cases {
        let p = edited_gate(&format!("plate_{tag}"), |t| t.replacen(from, to, 1));
        assert_rejected(&p, field, reason);
    }
}

#[test]
fn a_motion_table_must_exist_and_hold_increasing_times() {
    let dir = std::env::temp_dir().join(format!("sphlab_bad_table_{}", std::process::id()));
    let to_table = |t: String| {
        t.replace("law = \"constant_velocity\"", "law = \"table\"")
            .replace(
                "start = 0.0\nspeed = 3.46             # m/s",
                "file = \"lift.csv\"",
            )
    };
    let p = common::write_edited("dam_break_gate", &dir, "table.toml", to_table);
    assert_rejected(&p, "plate[0].motion.file", "lift.csv");
    std::fs::write(dir.join("lift.csv"), "t,y\n0.0,0.0\n0.1,0.3\n0.05,0.4\n").unwrap();
    assert_rejected(&p, "plate[0].motion.file", "times must increase");
    std::fs::write(dir.join("lift.csv"), "t,y\n0.0,0.0\n0.1,zero\n").unwrap();
    assert_rejected(&p, "plate[0].motion.file", "expected two numbers");
}
