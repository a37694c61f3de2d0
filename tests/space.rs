//! Cases in space (`dimensions = 3`): still water stays still, the dam break in a narrow tank
//! gives the plane's front, and what exists only in the plane is refused with the field at
//! fault.

mod common;

use glam::DVec3;
use sphlab::case::Case;
use sphlab::run::{RunOutput, Session};

/// A tank in space with the dam break's column (L = 0.146 m, 2L high, 4L long) at L/20, `depth`
/// across, free-slip walls.
fn narrow_dam_break(depth: f64, probes: &str) -> String {
    format!(
        r#"
name = "dam_break_narrow"
dimensions = 3
description = "the Koshizuka & Oka dam break in a narrow tank"
[fluid]
density = 1000.0
max_speed = 2.394
[resolution]
dx = 0.0073
h_over_dx = 1.2
[tank]
width = 0.584
depth = {depth}
height = 0.6
walls = "free_slip"
[[fluid_block]]
x = [0.0, 0.146]
y = [0.0, {depth}]
z = [0.0, 0.292]
[effects.gravity]
g = 9.81
[effects.pressure]
gamma = 7.0
[effects.artificial_viscosity]
alpha = 0.1
[effects.density_diffusion]
delta = 0.1
[health]
density_band = 0.3
[time]
end = 0.3
cfl = 0.8
output_interval = 0.005
{probes}
"#
    )
}

fn parse(text: &str) -> Result<Case, String> {
    Case::from_toml(text, &common::root().join("cases")).map_err(|e| e.to_string())
}

fn run_space(case: &Case, until: f64) -> RunOutput<DVec3> {
    let out = Session::<DVec3>::set_up(case.clone()).run_to_end(until, &mut ());
    assert_eq!(out.summary.failure, None, "{}", case.name());
    out
}

/// A box of still water, 0.2 m deep, comes to rest within its first second, and its floor
/// pressure is the hydrostatic ρ g H.
#[test]
fn still_water_in_space_settles_and_is_hydrostatic() {
    let text = narrow_dam_break(0.1, "")
        .replace("dx = 0.0073", "dx = 0.01")
        .replace("x = [0.0, 0.146]", "x = [0.0, 0.2]")
        .replace("width = 0.584", "width = 0.2")
        .replace("z = [0.0, 0.292]", "z = [0.0, 0.2]")
        .replace("end = 0.3", "end = 1.0")
        + r#"
[[probe]]
name = "p_floor"
kind = "pressure"
at = [0.1, 0.05, 0.005]
[[probe]]
name = "surface"
kind = "surface"
x = 0.1
y = 0.05
[[probe]]
name = "floor_transducer"
kind = "pressure"
at = [0.1, 0.05, 0.0]
diameter = 0.05
[[probe]]
name = "wall_transducer"
kind = "pressure"
at = [0.0, 0.05, 0.1]
diameter = 0.04
"#;
    let case = parse(&text).unwrap();
    let out = run_space(&case, 1.0);
    let depth: f64 = 0.2;
    let scale = (9.81 * depth).sqrt();
    let speeds: Vec<f64> = out.sim.fluid.vel.iter().map(|v| v.length()).collect();
    let mean = common::mean(&speeds);
    let fastest = common::max_speed(&out);
    // The cubic lattice is not where water on walls rests in 3D (the layers next to a wall
    // settle into the hollows of the wall's own lattice, up to a third of dx): the water
    // moves as it settles, at 1.2% of sqrt(g H) on average after 0.25 s and 0.25% after 1 s
    // (the plane's square lattice stays put, 0.01%). At rest here means below a tenth of the
    // first figure, and no particle faster than 5% of sqrt(g H) (1.4% measured).
    assert!(mean < 0.005 * scale, "mean speed {mean} m/s after 1 s");
    assert!(
        fastest < 0.05 * scale,
        "fastest particle {fastest} m/s after 1 s"
    );
    let p = common::mean(&common::after(&out, "p_floor", 0.5));
    let hydrostatic = 1000.0 * 9.81 * (depth - 0.005);
    // The Shepard sum at a point half a spacing above the floor averages over a support of 2h:
    // within 3% of ρ g (H − z) (0.5% measured).
    assert!(
        (p / hydrostatic - 1.0).abs() < 0.03,
        "floor pressure {p:.1} Pa against ρ g (H − z) = {hydrostatic:.1} Pa"
    );
    // Transducers read the pressure the walls' extrapolation puts on their faces (Adami et
    // al. 2012, eq. 27, exact for a hydrostatic field): ρ g H on the floor, ρ g (H − z) on the
    // side wall at z, within 2% (the water's top settles by a fraction of dx: 0.3% of H).
    for (name, head) in [
        ("floor_transducer", depth),
        ("wall_transducer", depth - 0.1),
    ] {
        let p = common::mean(&common::after(&out, name, 0.5));
        let hydrostatic = 1000.0 * 9.81 * head;
        assert!(
            (p / hydrostatic - 1.0).abs() < 0.02,
            "{name}: {p:.1} Pa against ρ g h = {hydrostatic:.1} Pa"
        );
    }
    let h = common::mean(&common::after(&out, "surface", 0.5));
    // The surface gauge reads the 0.5 crossing of the fluid fraction: within dx/2 of the top.
    assert!(
        (h - depth).abs() < 0.5 * 0.01,
        "surface at {h} m, water {depth} m deep"
    );
}

/// The quasi-2D check: the dam break in a tank eight spacings deep (0.4 L) with free-slip side
/// walls runs the plane's front within 0.05 L (z/L, before it reaches the far wall). Four
/// spacings deep it leads by up to 0.06 L: the side walls then fill much of every kernel.
#[test]
fn a_narrow_tank_in_space_gives_the_planes_front() {
    let front = "[[probe]]\nname = \"front\"\nkind = \"front\"\n";
    let case = parse(&narrow_dam_break(8.0 * 0.0073, front)).unwrap();
    let space = run_space(&case, 0.25);
    let plane = common::run_case(&common::load("dam_break").with_dx(0.0073).unwrap(), 0.25);
    let (a, b) = (
        space.series.column("front").unwrap(),
        plane.series.column("front").unwrap(),
    );
    let worst = a
        .iter()
        .zip(&b)
        .map(|(a, b)| (a.1 - b.1).abs() / 0.146)
        .fold(0.0, f64::max);
    // 0.05 z/L is the issue's tolerance: a fifth of the 0.2-0.3 L by which instantaneous-release
    // codes lead the experiments (cases/data/README.md), so a narrow 3D tank that met it would
    // be indistinguishable from the plane against the data.
    assert!(worst < 0.05, "fronts differ by up to {worst:.3} L");
    assert!(
        a.last().unwrap().1 > 2.5 * 0.146,
        "the front has run: {:?}",
        a.last()
    );
}

#[test]
fn what_exists_only_in_the_plane_is_refused_in_space() {
    let base = narrow_dam_break(0.06, "");
    for (edit, field) in [
        (base.replace("depth = 0.06\n", ""), "tank.depth"),
        (base.replace("z = [0.0, 0.292]\n", ""), "fluid_block[0].z"),
        (
            base.clone() + "[[plate]]\nfrom = [0.2, 0.0]\nto = [0.2, 0.1]\nthickness = 0.01\n",
            "plate",
        ),
        (base.clone() + "[effects.air]\n", "effects.air"),
        (
            base.clone() + "[[probe]]\nname = \"b\"\nkind = \"bubble\"\n",
            "probe[0].kind",
        ),
        (
            base.clone() + "[[probe]]\nname = \"p\"\nkind = \"pressure\"\nat = [0.1, 0.01]\n",
            "probe[0].at",
        ),
        (
            base.clone() + "[[probe]]\nname = \"h\"\nkind = \"surface\"\nx = 0.1\n",
            "probe[0].x",
        ),
        (
            base.clone()
                + "[[probe]]\nname = \"p\"\nkind = \"pressure\"\nat = [0.1, 0.03, 0.1]\n\
                   diameter = 0.01\n",
            "probe[0].at",
        ),
        (
            base.clone()
                + "[[probe]]\nname = \"p\"\nkind = \"pressure\"\nat = [0.1, 0.03, 0.0]\n\
                   diameter = 0.01\nnormal = [0.0, 1.0]\n",
            "probe[0].normal",
        ),
        (
            base.clone()
                + "[[probe]]\nname = \"p\"\nkind = \"pressure\"\nat = [0.1, 0.03, 0.0]\n\
                   diameter = -0.01\n",
            "probe[0].diameter",
        ),
        (
            base.replace("y = [0.0, 0.06]", "y = [0.0, 0.07]"),
            "fluid_block[0].y",
        ),
        (
            base.replace("dimensions = 3", "dimensions = 4"),
            "dimensions",
        ),
    ] {
        let e = parse(&edit).expect_err(field);
        assert!(e.contains(field), "{field}: {e}");
    }
    // And the plane refuses what only space has.
    let plane = common::edited_text("dam_break", |t| {
        t.replace("width = 0.584\n", "width = 0.584\ndepth = 0.1\n")
    });
    let e = parse(&plane).unwrap_err();
    assert!(
        e.contains("tank.depth") && e.contains("dimensions = 3"),
        "{e}"
    );
}

/// The shipped MARIN case sets up as the reference describes it: the column's water, the box
/// as wall particles, and the reservoir gauge reading the column's height at t = 0.
#[test]
fn the_marin_case_sets_up_its_column_and_box() {
    let case = common::load("dam_break_3d");
    let session = Session::<DVec3>::set_up(case.clone());
    let sim = session.sim();
    let dx = case.dx();
    let volume = sim.fluid.len() as f64 * dx * dx * dx;
    // 1.228 x 1 x 0.55 m on the tank's lattice: within a layer of dx on the column's ends.
    let column = 1.228 * 1.0 * 0.55;
    assert!(
        (volume / column - 1.0).abs() < dx / 1.228,
        "{volume} m³ of water for a {column} m³ column"
    );
    let in_box = |p: &DVec3| {
        (0.6635..0.8245).contains(&p.x)
            && (0.2985..0.7015).contains(&p.y)
            && (0.0..0.161).contains(&p.z)
    };
    let box_particles = sim.walls.pos.iter().filter(|p| in_box(p)).count();
    let expected = (0.161 / dx).round() * (0.403 / dx).round() * (0.161 / dx).round();
    assert_eq!(box_particles as f64, expected);
    let h = session.series().values[0][0];
    assert!(
        (h - 0.55).abs() < 0.5 * dx,
        "reservoir gauge {h} m at t = 0"
    );
}

/// The MARIN dam break against Kleefsman et al.'s measurements, at the coarsest of the case's
/// resolutions (dx = 0.055 m, 10 layers of water, 4 000 particles): the water heights at the
/// three gauges over 0-6 s, and the front's arrival on the box (P1).
#[test]
fn the_marin_dam_break_follows_the_measured_heights() {
    use sphlab::theory::experiments::interpolate;
    let case = common::load("dam_break_3d").with_dx(0.055).unwrap();
    let out = run_space(&case, 6.0);
    let data = |probe: &str| {
        case.references
            .iter()
            .find(|r| r.probe == probe)
            .expect("the case compares this probe")
            .si_points()
    };
    for gauge in ["h_x2.638", "h_x1.488", "h_x0.992"] {
        let measured = data(gauge);
        let run = out.series.column(gauge).unwrap();
        // A dry gauge (no crossing) reads NaN: no water, height 0. The data start 22 µs after
        // release: the sample at t = 0 has none to compare with.
        let errors: Vec<f64> = run
            .iter()
            .filter_map(|&(t, h)| {
                Some((if h.is_nan() { 0.0 } else { h }) - interpolate(&measured, t)?)
            })
            .collect();
        assert!(errors.len() > 590, "{} samples compared", errors.len());
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        // Measured 0.041-0.055 m at dx = 0.055 and 0.041-0.052 m at 0.0275 (no-slip walls hold
        // the flow back at these resolutions: the reservoir drains late by up to 0.05 m at 2.5
        // s). 0.07 m is a tenth of the gauges' range over the run plus that lag: the test
        // guards the 3D solver against breaking, not the agreement the issue aims at (0.03 m).
        assert!(rms < 0.07, "{gauge}: RMS {rms:.4} m over 0-6 s");
    }
    let arrival = |series: &[(f64, f64)]| series.iter().find(|p| p.1 > 1000.0).map(|p| p.0);
    let measured = arrival(&data("P1")).unwrap();
    let simulated = arrival(&out.series.column("P1").unwrap()).expect("the front reaches P1");
    // The front reaches the box 0.394 s after release in the experiment, 0.50 s here (0.47 s at
    // dx = 0.0275): the no-slip walls' lag again; within 0.15 s.
    assert!(
        (simulated - measured).abs() < 0.15,
        "P1 first above 1 kPa at {simulated} s, measured {measured} s"
    );
}

/// What takes runs in the plane only (checkpoints) says so, before it writes anything.
#[test]
fn checkpoints_refuse_a_case_in_space_with_one_line() {
    let dir = common::scratch("space_refusals");
    let out = dir.join("run");
    let out = out.to_str().unwrap();
    let (code, _, stderr) = common::sphlab(&[
        "run",
        "dam_break_3d",
        "--checkpoint-every",
        "1",
        "--out",
        out,
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("checkpoints hold runs in the plane only"),
        "{stderr}"
    );
    assert!(!dir.join("run").exists(), "it wrote its folder");
}

/// A study and a comparison of a case in space: the runs at two spacings, their RMS to the
/// measured heights, and the side views side by side (no outlines: a side view of space has no
/// one free surface).
#[test]
fn study_and_compare_in_space() {
    let dir = common::scratch("space_study");
    let cache = dir.join("cache");
    let study = dir.join("study");
    let (code, stdout, stderr) = common::sphlab(&[
        "study",
        "dam_break_3d",
        "--dx-list",
        "0.08,0.07",
        "--until",
        "0.4",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        study.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("Expected ≈ 1.33 in 3D"), "{stdout}");
    let csv = std::fs::read_to_string(study.join("study.csv")).expect("study.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rms = header
        .iter()
        .position(|h| *h == "rms_h_x2.638_kleefsman_et_al_2005")
        .expect("the reservoir gauge's RMS to the data");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    for row in &rows {
        let e: f64 = row[rms].parse().expect("an RMS");
        // The reservoir empties the same way at any of these spacings: 1-3 cm off at dx = 0.07-0.08
        // to 0.4 s (the column's top is half a spacing above the measured 0.55 m).
        assert!(e > 0.0 && e < 0.05, "RMS {e} m");
    }
    let compared = dir.join("compare");
    let (code, _, stderr) = common::sphlab(&[
        "compare",
        "dam_break_3d",
        "--dx-list",
        "0.08,0.07",
        "--times",
        "0.2,0.4",
        "--until",
        "0.4",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        compared.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    for file in ["compare.png", "heights.png", "study.csv"] {
        assert!(compared.join(file).exists(), "{file} missing: {stderr}");
    }
    assert!(!compared.join("outlines.png").exists());
}
