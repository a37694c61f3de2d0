//! The renderer checked on real pixels: water where the water is, walls where the case puts
//! them, labels present; the VTK files parse back; bad command lines fail cleanly.

mod common;

use sphlab::case::Case;
use sphlab::render::chart::Mark;
use sphlab::render::figures::is_aligned;
use sphlab::render::frame::{
    self, AXIS_BOTTOM, BACKGROUND, FrameStyle, HEADER, View, WALL, frame_layout,
};
use sphlab::render::{ColorRange, Field, vtk};
use sphlab::run::Session;
use sphlab::snapshot::{Scene, Snapshot};
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::Arc;
use tiny_skia::Pixmap;

const WIDTH: u32 = 800;

fn case(name: &str, dx: f64) -> Case {
    Case::load(Path::new(&format!("cases/{name}.toml")))
        .unwrap()
        .with_dx(dx)
        .unwrap()
}

/// The case's state at t = 0, and its frame coloured by `field`.
fn initial(name: &str, dx: f64, field: Field) -> (Snapshot, Pixmap) {
    let case = case(name, dx);
    let sim = case.build();
    let scene = Arc::new(Scene::new(&case, &sim));
    let snap = Snapshot::take(&scene, &sim);
    let style = FrameStyle::new(
        field,
        ColorRange::of(field, std::slice::from_ref(&snap)),
        WIDTH,
    );
    let pixmap = frame::frame(&snap, &style);
    (snap, pixmap)
}

/// A particle frame `width` wide of the whole tank (the layout does not depend on the range).
fn plain(width: u32) -> FrameStyle {
    FrameStyle::new(Field::Speed, ColorRange { lo: 0.0, hi: 1.0 }, width)
}

fn rgb(p: &Pixmap, x: u32, y: u32) -> [u8; 3] {
    let c = p.pixel(x, y).unwrap();
    [c.red(), c.green(), c.blue()]
}

/// Fraction of the pixels inside the world rectangle (shrunk by `inset` pixels) that pass `test`.
fn fraction(
    snap: &Snapshot,
    p: &Pixmap,
    x: [f64; 2],
    y: [f64; 2],
    inset: f32,
    test: impl Fn([u8; 3]) -> bool,
) -> f64 {
    let layout = frame_layout(&snap.scene, &plain(p.width()));
    let (l, t) = layout.to_pixel(x[0], y[1]);
    let (r, b) = layout.to_pixel(x[1], y[0]);
    let (l, t, r, b) = (
        (l + inset) as u32,
        (t + inset) as u32,
        (r - inset) as u32,
        (b - inset) as u32,
    );
    assert!(r > l && b > t, "empty rectangle");
    let mut hits = 0;
    for py in t..b {
        for px in l..r {
            hits += test(rgb(p, px, py)) as usize;
        }
    }
    hits as f64 / ((r - l) * (b - t)) as f64
}

fn is_water(c: [u8; 3]) -> bool {
    c != BACKGROUND && c != WALL
}

#[test]
fn water_fills_the_column_and_nothing_else() {
    let (snap, p) = initial("dam_break", 0.0073, Field::Speed);
    let column = fraction(&snap, &p, [0.0, 0.146], [0.0, 0.292], 1.0, is_water);
    assert!(column > 0.9, "column {column}");
    let empty = fraction(&snap, &p, [0.146, 0.584], [0.0, 0.584], 2.0, |c| {
        c != BACKGROUND
    });
    assert!(empty < 0.01, "empty part {empty}");
    let above = fraction(&snap, &p, [0.0, 0.146], [0.3, 0.584], 2.0, |c| {
        c != BACKGROUND
    });
    assert!(above < 0.01, "above the column {above}");
}

#[test]
fn walls_and_obstacle_are_where_the_case_puts_them() {
    let (snap, p) = initial("dam_break_obstacle", 0.0073, Field::Speed);
    let d = snap.scene.wall_thickness;
    let obstacle = fraction(&snap, &p, [0.292, 0.316], [0.0, 0.048], 2.0, |c| c == WALL);
    assert_eq!(obstacle, 1.0, "obstacle");
    let floor = fraction(&snap, &p, [-d, 0.584 + d], [-d, 0.0], 2.0, |c| c == WALL);
    assert_eq!(floor, 1.0, "floor");
    let right = fraction(&snap, &p, [0.584, 0.584 + d], [0.0, 0.584], 2.0, |c| {
        c == WALL
    });
    assert_eq!(right, 1.0, "right wall");
    // Just beside the obstacle there is neither wall nor water at t = 0.
    let beside = fraction(&snap, &p, [0.25, 0.285], [0.0, 0.048], 2.0, |c| {
        c == BACKGROUND
    });
    assert_eq!(beside, 1.0, "beside the obstacle");
}

#[test]
fn a_closed_tank_has_a_roof() {
    let (snap, p) = initial("sloshing", 0.01, Field::Speed);
    let d = snap.scene.wall_thickness;
    let roof = fraction(&snap, &p, [0.0, 0.4], [0.2, 0.2 + d], 2.0, |c| c == WALL);
    assert_eq!(roof, 1.0);
}

#[test]
fn the_colour_field_changes_the_image() {
    // At rest the speed is zero everywhere but the pressure grows with depth.
    let (snap, speed) = initial("dam_break", 0.0073, Field::Speed);
    let (_, pressure) = initial("dam_break", 0.0073, Field::Pressure);
    let (_, density) = initial("dam_break", 0.0073, Field::Density);
    let differ = |a: &Pixmap, b: &Pixmap| {
        a.pixels()
            .iter()
            .zip(b.pixels())
            .filter(|(x, y)| x != y)
            .count()
    };
    assert!(differ(&speed, &pressure) > 5000);
    assert!(differ(&pressure, &density) > 1000);
    // Hydrostatic pressure: the bottom of the column is brighter (higher in viridis) than its top.
    let layout = frame_layout(&snap.scene, &plain(WIDTH));
    let luma = |c: [u8; 3]| c.iter().map(|&v| v as u32).sum::<u32>();
    let at = |y: f64| {
        let (x, y) = layout.to_pixel(snap.scene.dx * 5.5, y);
        rgb(&pressure, x as u32, y as u32)
    };
    assert!(luma(at(snap.scene.dx * 0.5)) > luma(at(0.292 - snap.scene.dx * 0.5)));
}

#[test]
fn labels_and_colour_bar_are_drawn() {
    let (snap, p) = initial("dam_break", 0.0073, Field::Speed);
    let layout = frame_layout(&snap.scene, &plain(WIDTH));
    let ink = |x0: u32, x1: u32, y0: u32, y1: u32| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| rgb(&p, x, y) != BACKGROUND)
            .count()
    };
    // The time label at the top left, the case name and dx at the top right.
    assert!(ink(0, 200, 0, HEADER as u32) > 100, "time label");
    assert!(
        ink(WIDTH - 250, WIDTH, 0, HEADER as u32) > 100,
        "case label"
    );
    let right = (layout.left + layout.width) as u32;
    // The colour bar and its labels, right of the scene.
    let bar = ink(
        right + 1,
        WIDTH,
        layout.top as u32,
        (layout.top + layout.height) as u32,
    );
    assert!(bar > 2000, "colour bar {bar}");
}

#[test]
fn narrow_frames_keep_the_case_label_on_a_second_line() {
    let case = case("dam_break_obstacle", 0.0073);
    let sim = case.build();
    let snap = Snapshot::take(&Arc::new(Scene::new(&case, &sim)), &sim);
    let style = FrameStyle::new(
        Field::Speed,
        ColorRange::of(Field::Speed, std::slice::from_ref(&snap)),
        frame::MIN_WIDTH,
    );
    let p = frame::frame(&snap, &style);
    let layout = frame_layout(&snap.scene, &style);
    assert!(layout.top > HEADER);
    let second_line = (HEADER as u32 - 6..layout.top as u32)
        .flat_map(|y| (0..150).map(move |x| (x, y)))
        .filter(|&(x, y)| rgb(&p, x, y) != BACKGROUND)
        .count();
    assert!(second_line > 100, "{second_line}");
}

#[test]
fn sequence_stacks_frames_with_one_colour_bar() {
    let case = case("dam_break", 0.0146);
    let mut sim = case.build();
    let scene = Arc::new(Scene::new(&case, &sim));
    let first = Snapshot::take(&scene, &sim);
    let _ = sim.advance_to(0.02, |_| ControlFlow::Continue(()));
    let second = Snapshot::take(&scene, &sim);
    let snaps = [first, second];
    let style = FrameStyle::new(Field::Speed, ColorRange::of(Field::Speed, &snaps), 500);
    let one = frame::frame(&snaps[0], &style);
    let both = frame::sequence(&snaps, &style);
    assert_eq!(both.width(), 500);
    assert!(
        both.height() > 2 * one.height() - 40,
        "{} vs {}",
        both.height(),
        one.height()
    );
}

#[test]
fn frames_have_axes_in_metres() {
    let (snap, p) = initial("dam_break", 0.0073, Field::Speed);
    let layout = frame_layout(&snap.scene, &plain(WIDTH));
    let ink = |x0: f32, x1: f32, y0: f32, y1: f32| {
        let mut n = 0;
        for y in y0 as u32..y1 as u32 {
            for x in x0 as u32..x1 as u32 {
                n += (rgb(&p, x, y) != BACKGROUND) as usize;
            }
        }
        n
    };
    let (left, top) = (layout.left, layout.top);
    let (right, bottom) = (left + layout.width, top + layout.height);
    // Tick labels below the scene (x in m) and left of it (y in m).
    assert!(ink(left, right, bottom + 2.0, bottom + AXIS_BOTTOM) > 300);
    assert!(ink(0.0, left - 2.0, top, bottom) > 300);
    // The x axis' first tick (0 m, a 1 px line, anti-aliased) is where the tank's left wall
    // meets the floor.
    let (x0, _) = layout.to_pixel(0.0, 0.0);
    let darkest = (x0 as u32 - 1..=x0 as u32 + 1)
        .map(|x| {
            rgb(&p, x, (bottom + 2.0) as u32)
                .iter()
                .map(|&v| v as u32)
                .sum::<u32>()
        })
        .min()
        .unwrap();
    assert!(darkest < 400, "no tick at x = 0: {darkest}");
}

#[test]
fn a_crop_draws_only_its_region() {
    let case = case("dam_break", 0.0073);
    let sim = case.build();
    let snap = Snapshot::take(&Arc::new(Scene::new(&case, &sim)), &sim);
    // The column alone, 0.146 × 0.292 m: water fills the scene.
    let style = FrameStyle {
        crop: Some([0.0, 0.146, 0.0, 0.292]),
        ..plain(WIDTH)
    };
    let p = frame::frame(&snap, &style);
    let layout = frame_layout(&snap.scene, &style);
    let (w, h) = (layout.width as u32, layout.height as u32);
    assert!(
        h > 2 * w - 4 && h < 2 * w + 4,
        "aspect of the crop: {w} x {h}"
    );
    let mut water = 0;
    for y in 2..h - 2 {
        for x in 2..w - 2 {
            let c = rgb(&p, layout.left as u32 + x, layout.top as u32 + y);
            water += (c != BACKGROUND && c != WALL) as usize;
        }
    }
    // Discs of diameter dx on the square lattice of the initial column cover π/4 of it.
    let share = water as f64 / ((w - 4) * (h - 4)) as f64;
    assert!(share > 0.75, "{share}");
    assert!(frame::parse_crop("0,1,2", [0.0, 1.0, 0.0, 1.0]).is_err());
    assert!(frame::parse_crop("2,3,0,1", [0.0, 1.0, 0.0, 1.0]).is_err());
    assert!(frame::parse_crop("0.5,0.2,0,1", [0.0, 1.0, 0.0, 1.0]).is_err());
    assert_eq!(
        frame::parse_crop("0.2, 0.5,0,1", [0.0, 1.0, 0.0, 1.0]),
        Ok([0.2, 0.5, 0.0, 1.0])
    );
}

#[test]
fn the_outline_view_draws_the_free_surface_only() {
    let case = case("dam_break", 0.0073);
    let sim = case.build();
    let snap = Snapshot::take(&Arc::new(Scene::new(&case, &sim)), &sim).with_surface(&sim);
    let style = FrameStyle {
        view: View::Outline,
        ..plain(WIDTH)
    };
    let p = frame::frame(&snap, &style);
    let layout = frame_layout(&snap.scene, &style);
    let dark = |x: f64, y: f64| {
        // The darkest pixel within 3 px of the point.
        let (px, py) = layout.to_pixel(x, y);
        let mut darkest = 255 * 3;
        for dy in -3..=3 {
            for dx in -3..=3 {
                let c = rgb(&p, (px as i32 + dx) as u32, (py as i32 + dy) as u32);
                darkest = darkest.min(c.iter().map(|&v| v as u32).sum::<u32>());
            }
        }
        darkest
    };
    // The column's top (y = 0.292 m, within dx of it) and its side (x = 0.146 m) are drawn;
    // its inside and the air are not.
    for (x, y) in [(0.07, 0.292), (0.146, 0.15)] {
        let near = (-2..=2)
            .map(|k| {
                let d = k as f64 * 0.25 * case.dx();
                if x == 0.146 {
                    dark(x + d, y)
                } else {
                    dark(x, y + d)
                }
            })
            .min()
            .unwrap();
        assert!(near < 100, "no line near ({x}, {y}): {near}");
    }
    for (x, y) in [(0.07, 0.15), (0.35, 0.15), (0.07, 0.45)] {
        assert_eq!(dark(x, y), 255 * 3, "ink at ({x}, {y})");
    }
    // Grey walls and black lines only: no colours, no colour bar.
    let coloured = p
        .pixels()
        .iter()
        .filter(|c| !(c.red() == c.green() && c.green() == c.blue()))
        .count();
    assert_eq!(coloured, 0);
}

#[test]
fn snapshots_round_trip_bit_for_bit() {
    let case = case("dam_break_gate", 0.0146);
    let mut sim = case.build();
    let scene = Arc::new(Scene::new(&case, &sim));
    let _ = sim.advance_to(0.03, |_| ControlFlow::Continue(()));
    let snap = Snapshot::take(&scene, &sim).with_surface(&sim);
    assert!(!snap.moving_walls.is_empty(), "the gate moves");
    let bytes = snap.to_bytes();
    let back = Snapshot::from_bytes(&scene, &bytes).expect("reads back");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let xy = |v: &[glam::DVec2]| v.iter().flat_map(|p| [p.x, p.y]).collect::<Vec<_>>();
    assert_eq!(
        (back.t.to_bits(), back.steps, back.dt.to_bits()),
        (snap.t.to_bits(), snap.steps, snap.dt.to_bits())
    );
    assert_eq!(bits(&xy(&back.pos)), bits(&xy(&snap.pos)));
    assert_eq!(bits(&xy(&back.vel)), bits(&xy(&snap.vel)));
    assert_eq!(bits(&back.pressure), bits(&snap.pressure));
    assert_eq!(bits(&back.density), bits(&snap.density));
    assert_eq!(bits(&xy(&back.moving_walls)), bits(&xy(&snap.moving_walls)));
    assert_eq!(back.fraction, snap.fraction);
    assert_eq!(back.surface(), snap.surface());
    assert!(!snap.surface().is_empty());
    // Cut short, lengthened or from another file: not a snapshot.
    assert!(Snapshot::from_bytes(&scene, &bytes[..bytes.len() - 8]).is_none());
    assert!(Snapshot::from_bytes(&scene, &[&bytes[..], &[0; 8]].concat()).is_none());
    assert!(Snapshot::from_bytes(&scene, b"t,front\n0,1\n").is_none());
}

/// The numbers of the DataArray named `name` in a VTK XML file.
fn data_array(xml: &str, name: &str) -> Vec<f64> {
    let tag = format!("Name=\"{name}\"");
    let start = xml.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
    let body = &xml[start..];
    let open = body.find('>').unwrap() + 1;
    let close = body.find("</DataArray>").unwrap();
    body[open..close]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

fn attribute(xml: &str, name: &str) -> String {
    let key = format!("{name}=\"");
    let start = xml.find(&key).unwrap() + key.len();
    xml[start..].split('"').next().unwrap().to_string()
}

#[test]
fn vtp_parses_back_with_the_same_particles() {
    let case = case("still_water", 0.02);
    let mut sim = case.build();
    let scene = Arc::new(Scene::new(&case, &sim));
    let _ = sim.advance_to(0.01, |_| ControlFlow::Continue(()));
    let snap = Snapshot::take(&scene, &sim);
    let xml = vtk::vtp(&snap);
    let n = snap.pos.len();
    assert!(n > 50);
    assert_eq!(attribute(&xml, "NumberOfPoints"), n.to_string());
    let pos = data_array(&xml, "position");
    let vel = data_array(&xml, "velocity");
    assert_eq!(pos.len(), 3 * n);
    assert_eq!(vel.len(), 3 * n);
    for i in 0..n {
        assert_eq!(
            [pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]],
            [snap.pos[i].x, snap.pos[i].y, 0.0]
        );
        assert_eq!([vel[3 * i], vel[3 * i + 1]], [snap.vel[i].x, snap.vel[i].y]);
    }
    assert_eq!(data_array(&xml, "pressure"), snap.pressure);
    assert_eq!(data_array(&xml, "density"), snap.density);
    assert_eq!(data_array(&xml, "TimeValue"), vec![snap.t]);
    let connectivity = data_array(&xml, "connectivity");
    let offsets = data_array(&xml, "offsets");
    assert_eq!(connectivity, (0..n).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(offsets, (1..=n).map(|i| i as f64).collect::<Vec<_>>());
    let pvd = vtk::pvd(&[(0.0, "vtk/a.vtp".into()), (0.5, "vtk/b.vtp".into())]);
    assert_eq!(pvd.matches("<DataSet ").count(), 2);
    assert!(pvd.contains("timestep=\"0.5\"") && pvd.contains("file=\"vtk/b.vtp\""));
}

#[test]
fn air_vtp_carries_the_air_particles_at_gauge_pressure() {
    let case = case("diving_bell_air", 0.01);
    let mut sim = case.build();
    let _ = sim.advance_to(0.01, |_| ControlFlow::Continue(()));
    let air = sim.air_phase().expect("the bell has air particles");
    let xml = vtk::air_vtp(sim.t, air);
    let n = air.gas.pos.len();
    assert!(n > 50);
    assert_eq!(attribute(&xml, "NumberOfPoints"), n.to_string());
    let pos = data_array(&xml, "position");
    assert_eq!(pos.len(), 3 * n);
    for i in 0..n {
        assert_eq!(
            [pos[3 * i], pos[3 * i + 1]],
            [air.gas.pos[i].x, air.gas.pos[i].y]
        );
    }
    assert_eq!(data_array(&xml, "density"), air.gas.rho);
    // Gauge pressure, as the water's: p = c_a² (ρ − ρ_a), without the background pressure.
    let p = data_array(&xml, "pressure");
    for (p, rho) in p.iter().zip(&air.gas.rho) {
        assert_eq!(*p, 343.0 * 343.0 * (rho - 1.2));
    }
}

#[test]
fn observed_runs_land_on_the_requested_times() {
    let case = case("still_water", 0.02);
    let mut seen = Vec::new();
    let mut observer = sphlab::run::observer::Hooks {
        after_step: |_: &Session| ControlFlow::Continue(()),
        times: vec![0.033, 0.0, 0.02, 0.033, 0.9],
        observe: |s: &Session| seen.push(s.sim().t),
    };
    let observed = Session::start(case.clone()).run_to_end(0.05, &mut observer);
    assert_eq!(seen, vec![0.0, 0.02, 0.033]);
    let plain = Session::start(case).run_to_end(0.05, &mut ());
    assert_eq!(observed.series.times, plain.series.times);
}

fn sphlab(args: &[&str]) -> std::process::Output {
    common::sphlab_command().args(args).output().unwrap()
}

#[test]
fn bad_render_arguments_are_one_line_errors() {
    for (args, needle) in [
        (vec!["--color", "vorticity"], "vorticity"),
        (vec!["--times", "0.2,abc"], "abc"),
        (vec!["--times", ""], "--times"),
        (vec!["--times", "-1"], "-1"),
        (vec!["--times", "1e6"], "beyond"),
        (vec!["--times", "nan"], "NaN"),
        (vec!["--width", "-5"], "-5"),
        (vec!["--width", "wide"], "wide"),
        (vec!["--times", "0.2001,0.2004"], "1 ms"),
        (
            vec!["--width", "8000", "--times", "0.1,0.2,0.3"],
            "megapixels",
        ),
        (vec!["--until", "0.1"], "--until"),
        (vec!["--dx", "-1"], "dx"),
    ] {
        let mut all = vec!["render", "dam_break"];
        all.extend(&args);
        let out = sphlab(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(needle),
            "{args:?}: {err}"
        );
    }
    for args in [
        vec!["run", "still_water", "--frames-every", "-1"],
        vec!["run", "still_water", "--vtk-every", "0"],
        vec![
            "run",
            "still_water",
            "--frames-every",
            "0.1",
            "--color",
            "heat",
        ],
        vec!["run", "still_water", "--frames-every", "1e-9"],
        vec![
            "run",
            "still_water",
            "--frames-every",
            "0.0005",
            "--until",
            "0.01",
        ],
        vec!["run", "still_water", "--until", "0.1", "--vtk-every", "5"],
        vec![
            "run",
            "still_water",
            "--frames-every",
            "0.1",
            "--width",
            "0",
        ],
    ] {
        let out = sphlab(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn render_and_run_write_their_files() {
    let dir = std::env::temp_dir().join(format!("sphlab-render-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let render_dir = dir.join("render");
    let out = sphlab(&[
        "render",
        "dam_break",
        "--dx",
        "0.0146",
        "--times",
        "0.05,0",
        "--width",
        "400",
        "--out",
        render_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "frame_t0.000.png",
        "frame_t0.050.png",
        "sequence.png",
        "front.png",
        "heights.png",
        "probes.csv",
    ] {
        let path = render_dir.join(f);
        assert!(path.exists(), "{} missing", path.display());
    }
    let frame = Pixmap::load_png(render_dir.join("frame_t0.050.png")).unwrap();
    assert_eq!(frame.width(), 400);

    let run_dir = dir.join("run");
    let out = sphlab(&[
        "run",
        "sloshing",
        "--dx",
        "0.02",
        "--until",
        "0.05",
        "--frames-every",
        "0.025",
        "--vtk-every",
        "0.02",
        "--out",
        run_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "frames/frame_t0.000.png",
        "frames/frame_t0.025.png",
        "frames/frame_t0.050.png",
    ] {
        assert!(run_dir.join(f).exists(), "{f} missing");
    }
    let walls = std::fs::read_to_string(run_dir.join("vtk/walls.vtp")).unwrap();
    let wall_count: usize = attribute(&walls, "NumberOfPoints").parse().unwrap();
    assert!(wall_count > 100);
    assert_eq!(data_array(&walls, "position").len(), 3 * wall_count);
    let pvd = std::fs::read_to_string(run_dir.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet ").count(), 3, "{pvd}");
    for k in 0..3 {
        let vtp =
            std::fs::read_to_string(run_dir.join(format!("vtk/particles_{k:05}.vtp"))).unwrap();
        assert_eq!(data_array(&vtp, "TimeValue"), vec![[0.0, 0.02, 0.04][k]]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A probe's name and its value as a function of time.
type Column<'a> = (&'a str, fn(f64) -> f64);

/// A probe series with the given columns, sampled at 0, 0.1, ..., 1 s.
fn series(columns: &[Column]) -> sphlab::probes::ProbeSeries {
    let times: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
    sphlab::probes::ProbeSeries {
        names: columns.iter().map(|c| c.0.to_string()).collect(),
        values: times
            .iter()
            .map(|&t| columns.iter().map(|c| c.1(t)).collect())
            .collect(),
        times,
    }
}

#[test]
fn dam_break_charts_are_nondimensional_and_carry_every_dataset() {
    use sphlab::render::figures::figures;
    let case = case("dam_break", 0.0073);
    let s = series(&[
        ("front", |t| 0.146 + 0.5 * t),
        ("height_left", |_| 0.292),
        ("height_right", |_| 0.0),
    ]);
    let figs = figures(&case, &s);
    let files: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(files, ["front.png", "heights.png"]);
    let front = &figs[0].chart;
    // One simulated line, its copy aligned with the data in time, and every experimental
    // dataset, each with its own label.
    assert_eq!(front.series.len(), 2 + case.references.len());
    for d in &case.references {
        assert!(
            front.series.iter().any(|s| s.label == d.label),
            "{}",
            d.label
        );
    }
    // T = t·sqrt(2g/L), z/L: the simulated front starts at (0, 1).
    assert_eq!(front.series[0].points[0], (0.0, 1.0));
    // (t = 1 s is T = sqrt(2g/L); the chart's line stops earlier, at the wall, see below.)
    let t1 = (2.0 * 9.81 / 0.146f64).sqrt();
    assert!((front.series[0].points[1].0 - 0.1 * t1).abs() < 1e-12);
    // Heights as h/(2L): the full column is 1.
    assert_eq!(figs[1].chart.series[0].points[0].1, 1.0);
    // Experimental points beyond the run or the tank's end wall are left out.
    for d in front.series[1..].iter().filter(|s| !is_aligned(s)) {
        assert!(
            d.points
                .iter()
                .all(|&(t, z)| t <= 1.02 * t1 && z <= 4.0 * 1.02)
        );
    }
    // The aligned copy is the simulated line moved later by the mean over the datasets of the
    // delay at Z = 2: each dataset's T there, interpolated between its points, minus the
    // line's (Z = 1 + 0.5 t/L reaches 2 at t = L).
    let aligned = &front.series[1];
    assert!(is_aligned(aligned), "{}", aligned.label);
    assert_eq!(aligned.mark, Mark::DashedLine);
    assert_eq!(aligned.color, front.series[0].color);
    let t_sim = 0.146 / 0.5 * (2.0 * 9.81 / 0.146f64).sqrt();
    let delays: Vec<f64> = front.series[2..]
        .iter()
        .map(|d| {
            let w = d
                .points
                .windows(2)
                .find(|w| w[0].1 < 2.0 && w[1].1 >= 2.0)
                .unwrap();
            let (a, b) = (w[0], w[1]);
            a.0 + (b.0 - a.0) * (2.0 - a.1) / (b.1 - a.1) - t_sim
        })
        .collect();
    let mean = delays.iter().sum::<f64>() / delays.len() as f64;
    for (a, s) in aligned.points.iter().zip(&front.series[0].points) {
        assert!((a.0 - s.0 - mean).abs() < 1e-9 && a.1 == s.1, "{a:?} {s:?}");
    }
    assert!(
        aligned.label.contains(&format!("{mean:.2}")),
        "{}",
        aligned.label
    );
    // The moving phase only: this front comes within dx of the end wall (Z = 4 - dx/L) at
    // t = 0.292 (3 - dx/L) s, and the chart stops 15 % later.
    let t_wall = 0.292 * (3.0 - 0.0073 / 0.146) * (2.0 * 9.81 / 0.146f64).sqrt();
    let last = front.series[0].points.last().unwrap().0;
    assert!(last <= 1.15 * t_wall && last > t_wall, "{last} {t_wall}");
    assert!(
        front
            .series
            .iter()
            .all(|s| s.points.iter().all(|p| p.0 <= 1.15 * t_wall))
    );
}

#[test]
fn sloshing_chart_has_linear_theory() {
    use sphlab::render::figures::figures;
    let case = case("sloshing", 0.01);
    let s = series(&[("y1", |_| 0.12), ("y2", |_| 0.125)]);
    let figs = figures(&case, &s);
    assert_eq!(figs.len(), 1);
    assert_eq!(figs[0].file, "elevations.png");
    let chart = &figs[0].chart;
    assert_eq!(chart.series.len(), 4);
    // Elevation above the still depth, in millimetres.
    assert_eq!(chart.series[0].points[3].1, 0.0);
    assert!((chart.series[2].points[3].1 - 5.0).abs() < 1e-9);
    let theory = &chart.series[1];
    assert!(theory.label.contains("theory"));
    assert_eq!(theory.points[0].1, 0.0);
    assert!(
        theory.points.iter().any(|p| p.1.abs() > 1.0),
        "the forced tank sloshes"
    );
}

#[test]
fn still_water_is_compared_with_a_flat_surface() {
    let case = case("still_water", 0.02);
    let s = series(&[("y1", |_| 0.12), ("y2", |_| 0.12)]);
    let figs = sphlab::render::figures::figures(&case, &s);
    assert_eq!(figs.len(), 1);
    let theory = &figs[0].chart.series[1];
    assert!(theory.points.iter().all(|p| p.1 == 0.0));
}

/// The render pipeline and the frame/VTK writer are library code: run in-process here.
#[test]
fn the_render_pipeline_runs_in_process() {
    use sphlab::render::pipeline::{RenderOptions, render};
    let case = case("still_water", 0.02);
    let dir = std::env::temp_dir().join(format!("sphlab_pipeline_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts =
        RenderOptions::parse(&case, "0.05,0", "pressure", "400", None, Some(dir.clone())).unwrap();
    assert_eq!(opts.times, [0.0, 0.05]);
    let rendered = render::<glam::DVec2>(&case, &opts, ()).unwrap();
    assert_eq!(rendered.summary.failure, None);
    assert!((rendered.summary.sim_seconds - 0.05).abs() < 1e-12);
    for f in [
        "frame_t0.000.png",
        "frame_t0.050.png",
        "sequence.png",
        "elevations.png",
        "probes.csv",
        "run.json",
    ] {
        let path = dir.join(f);
        assert!(rendered.written.contains(&path), "{f} not reported");
        assert!(path.exists(), "{f} missing");
    }
    assert_eq!(
        Pixmap::load_png(dir.join("frame_t0.050.png"))
            .unwrap()
            .width(),
        400
    );
    // Bad options are one-line errors before anything runs.
    for (times, color, width) in [
        ("x", "speed", "400"),
        ("0.1", "heat", "400"),
        ("0.1", "speed", "9"),
    ] {
        assert!(RenderOptions::parse(&case, times, color, width, None, None).is_err());
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_frame_writer_observes_a_session_in_process() {
    use sphlab::render::writer::{FrameWriter, WriterOptions};
    let sloshing = case("sloshing", 0.02);
    let dir = std::env::temp_dir().join(format!("sphlab_writer_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let options = WriterOptions::parse(Some(0.025), Some(0.05), "speed", "320").unwrap();
    let mut writer = FrameWriter::new(&sloshing, 0.05, &dir, options).unwrap();
    for folder in writer.folders() {
        std::fs::create_dir_all(folder).unwrap();
    }
    let out = Session::start(sloshing).run_to_end(0.05, &mut writer);
    assert_eq!(out.summary.failure, None);
    for f in [
        "frames/frame_t0.000.png",
        "frames/frame_t0.025.png",
        "frames/frame_t0.050.png",
        "vtk/walls.vtp",
        "vtk/particles_00000.vtp",
        "vtk/particles_00001.vtp",
        "particles.pvd",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    assert_eq!(writer.written(), 5, "3 frames and 2 particle files");
    // Intervals that cannot be honoured are refused before the run.
    let bad = WriterOptions::parse(Some(1.0), None, "speed", "320").unwrap();
    assert!(FrameWriter::new(&case("still_water", 0.02), 0.05, &dir, bad).is_err());
    std::fs::remove_dir_all(dir).ok();
}

/// Charts pick probes by their kind and what they are compared with, not by their names.
#[test]
fn charts_do_not_depend_on_probe_names() {
    use sphlab::render::figures::figures;
    let text = std::fs::read_to_string("cases/dam_break.toml")
        .unwrap()
        .replace("name = \"height_left\"", "name = \"h_wall_a\"")
        .replace("name = \"height_right\"", "name = \"h_wall_b\"")
        .replace("name = \"front\"", "name = \"surge\"")
        .replace("probe = \"front\"", "probe = \"surge\"");
    let renamed = Case::from_toml(&text, Path::new("cases")).unwrap();
    let s = series(&[
        ("surge", |t| 0.146 + 0.5 * t),
        ("h_wall_a", |_| 0.292),
        ("h_wall_b", |_| 0.01),
        ("p_right_wall", |t| 1000.0 * t),
    ]);
    let figs = figures(&renamed, &s);
    let files: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(files, ["front.png", "heights.png", "pressures.png"]);
    // The front, its aligned copy, and the datasets.
    assert_eq!(figs[0].chart.series.len(), 2 + renamed.references.len());
    assert_eq!(figs[1].chart.series.len(), 2);
    assert!(figs[1].chart.series[0].label.contains("h_wall_a"));
}

/// A pressure probe compared with other simulations only gets a chart of its own, in the
/// impact papers' form; the probes with measurements share pressures.png with their data.
#[test]
fn sensors_with_only_numerical_references_are_charted_apart() {
    use sphlab::render::figures::figures;
    let case = case("dam_break_impact", 0.03);
    let rho_g_h = 1000.0 * 9.81 * 0.6;
    let s = series(&[
        ("front", |t| 1.2 + t),
        ("P1", |t| 5886.0 * t),
        ("P2", |_| 0.0),
        ("P_6mm", |_| 5886.0),
        ("P_30mm", |_| 0.0),
        ("P_60mm", |_| 0.0),
        ("bubble", |_| 0.0),
    ]);
    let figs = figures(&case, &s);
    let files: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
    for f in [
        "pressures.png",
        "pressure_P_6mm.png",
        "pressure_P_30mm.png",
        "pressure_P_60mm.png",
    ] {
        assert!(files.contains(&f), "{f} missing from {files:?}");
    }
    let chart = |file: &str| &figs.iter().find(|f| f.file == file).unwrap().chart;
    // pressures.png: P1 and P2, each with all its datasets (measured, and the simulations').
    let shared = chart("pressures.png");
    let lines: Vec<&str> = shared
        .series
        .iter()
        .filter(|s| s.mark == sphlab::render::chart::Mark::Line)
        .map(|s| s.label.as_str())
        .collect();
    assert_eq!(lines.len(), 2, "{lines:?}");
    let datasets = |probe: &str| case.references.iter().filter(|d| d.probe == probe).count();
    assert_eq!(shared.series.len(), 2 + datasets("P1") + datasets("P2"));
    // The 6 mm sensor alone with De Courcy et al.'s curve, in p/(ρgH): 5886 Pa reads 1.
    let alone = chart("pressure_P_6mm.png");
    assert_eq!(alone.series.len(), 1 + datasets("P_6mm"));
    assert!(alone.series[1].label.contains("De Courcy"));
    assert!((alone.series[0].points[0].1 - 5886.0 / rho_g_h).abs() < 1e-3);
    // Each chart tells its line from its data by colour, whichever probe it shows.
    for f in &figs {
        let (line, data): (Vec<_>, Vec<_>) = f
            .chart
            .series
            .iter()
            .partition(|s| s.mark == sphlab::render::chart::Mark::Line);
        for s in &data {
            assert!(
                line.iter().all(|l| l.color != s.color),
                "{}: {}",
                f.file,
                s.label
            );
        }
    }
    assert_eq!(alone.y_label, "p/(rho g H)");
}
