//! `sphlab study`: the error measures on synthetic series with known answers, the cache (reuse,
//! and recomputation when the case file changes), Ctrl-C, and the command line.

mod common;

use common::sphlab;
use sphlab::case::Case;
use sphlab::output::probes_csv;
use sphlab::probes::ProbeSeries;
use sphlab::study::{self, Outcome, Plan, Record, cache, report};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

const L: f64 = 0.146;
/// L/8 and L/10: spacings that divide the water column, coarse enough for tests to be quick.
const DX: [f64; 2] = [0.01825, 0.0146];
const UNTIL: f64 = 0.05;

fn scratch(tag: &str) -> PathBuf {
    common::scratch(&format!("study_{tag}"))
}

/// The shipped dam_break case, edited, as dir/dam_break.toml.
fn case_file(dir: &Path, edit: impl FnOnce(String) -> String) -> PathBuf {
    common::write_edited("dam_break", dir, "dam_break.toml", edit)
}

/// The shipped dam_break case as dir/dam_break.toml.
fn shipped(dir: &Path) -> PathBuf {
    common::write_shipped("dam_break", dir, "dam_break.toml")
}

fn never() -> bool {
    false
}

fn options(cache: &Path, version: &str) -> study::Options<'static> {
    study::Options::new(
        Some(cache.to_path_buf()),
        version.to_string(),
        &never,
        indicatif::ProgressBar::hidden(),
    )
}

/// A record whose summary comes from a tiny real run and whose series is `series`.
fn synthetic_outcome(plan: &Plan, series: Vec<ProbeSeries>) -> Outcome {
    let summary = common::run_case(&plan.runs[0].case, 0.001).summary;
    Outcome {
        records: series
            .into_iter()
            .enumerate()
            .map(|(run, series)| Record {
                run,
                series,
                summary: summary.clone(),
                reused: false,
                frames: Vec::new(),
            })
            .collect(),
        interrupted: false,
        missing: Vec::new(),
        warnings: Vec::new(),
    }
}

#[test]
fn error_against_data_on_a_synthetic_front_with_a_known_offset() {
    let case = common::load("dam_break");
    let plan = Plan::resolutions(&case, Some(&[0.0073]), Some(0.4)).unwrap();
    // A "run" whose front is the first dataset shifted by +0.1 L, sampled at the data's times
    // (in seconds and metres, as a real run records it).
    let data = &case.references[0];
    let scale = (2.0 * 9.81 / L).sqrt();
    let mut series = ProbeSeries {
        names: vec!["front".into()],
        ..ProbeSeries::default()
    };
    for &(t, z) in &data.points {
        series.times.push(t / scale);
        series.values.push(vec![(z + 0.1) * L]);
    }
    let outcome = synthetic_outcome(&plan, vec![series]);
    let a = report::analyse(&plan, &outcome);
    let e = &a.errors[0][0];
    assert!((e.data[0].unwrap() - 0.1).abs() < 1e-9, "{:?}", e.data[0]);
    assert!((e.offset[0].unwrap() - 0.1).abs() < 1e-9);
    // Against itself the run has no difference.
    assert_eq!(e.to_reference, Some(0.0));
}

#[test]
fn self_convergence_and_order_on_a_synthetic_sequence() {
    // Runs that differ from an exact curve by c·dx² (a second-order method): the difference to
    // the finest is c(dx² − dx_f²) at every time, and the observed order follows from it.
    let case = common::load("dam_break");
    let dx = [0.0073, 0.0048667, 0.00365];
    let plan = Plan::resolutions(&case, Some(&dx), Some(0.4)).unwrap();
    let c = 1000.0; // in metres per m² of dx²
    let make = |d: f64| ProbeSeries {
        names: vec!["front".into()],
        times: (0..=80).map(|k| k as f64 * 0.005).collect(),
        values: (0..=80)
            .map(|k| vec![L + 0.5 * (k as f64 * 0.005) + c * d * d])
            .collect(),
    };
    let outcome = synthetic_outcome(&plan, dx.iter().map(|&d| make(d)).collect());
    let a = report::analyse(&plan, &outcome);
    let e: Vec<f64> = (0..3)
        .map(|k| a.errors[k][0].to_reference.unwrap())
        .collect();
    for k in 0..3 {
        let expected = c * (dx[k] * dx[k] - dx[2] * dx[2]) / L; // in z/L
        assert!(
            (e[k] - expected).abs() < 1e-9,
            "run {k}: {} vs {expected}",
            e[k]
        );
    }
    let order = a.errors[1][0].order.unwrap();
    let expected = (e[0] / e[1]).ln() / (dx[0] / dx[1]).ln();
    assert!((order - expected).abs() < 1e-9);
    // Biased high next to the finest run, as study.md warns: above the true 2.
    assert!(order > 2.0, "{order}");
    assert_eq!(a.errors[0][0].order, None);
    assert_eq!(a.errors[2][0].order, None);
}

#[test]
fn entrapped_air_against_resolution_on_synthetic_bubbles() {
    // The shipped dam break reports its bubble at t = 0.8 s (the seed paper's Fig. 9). Runs
    // whose bubble is a triangle in time peaking at 0.9 s, k·0.01 L² high at run k (k = 1, 2).
    let case = common::load("dam_break");
    let dx = [0.0073, 0.00365];
    let plan = Plan::resolutions(&case, Some(&dx), Some(1.0)).unwrap();
    let make = |k: usize| ProbeSeries {
        names: vec!["front".into(), "bubble".into()],
        times: (0..=100).map(|i| i as f64 * 0.01).collect(),
        values: (0..=100)
            .map(|i| {
                let t = i as f64 * 0.01;
                let peak = k as f64 * 0.01 * L * L;
                vec![L, (peak * (1.0 - (t - 0.9).abs() / 0.2)).max(0.0)]
            })
            .collect(),
    };
    let outcome = synthetic_outcome(&plan, vec![make(1), make(2)]);
    let a = report::analyse(&plan, &outcome);
    assert_eq!(a.bubbles.len(), 1);
    for (k, row) in a.bubble_rows.iter().enumerate() {
        let peak = (k + 1) as f64 * 0.01;
        // At 0.8 s the triangle is half its height.
        assert!((row[0].at.unwrap() - peak / 2.0).abs() < 1e-9, "{row:?}");
        let (t, v) = row[0].largest.unwrap();
        assert!((t - 0.9).abs() < 1e-9 && (v - peak).abs() < 1e-9, "{row:?}");
    }
    let csv = a.csv();
    assert!(
        csv.lines().next().unwrap().contains("bubble_at_0.8_s"),
        "{csv}"
    );
    let md = a.markdown("sphlab study dam_break");
    assert!(
        md.contains(
            "Entrapped air (its largest) [A/L²]: 0.010 at dx = 0.0073, 0.020 at dx = \
             0.00365; it grows at every refinement (+100% from dx = 0.0073 to dx = 0.00365)."
        ),
        "{md}"
    );
    assert!(md.contains("![entrapped air against resolution](bubble.png)"));
    // A study that stops before 0.8 s has no area there, and says so with a dash.
    let short = Plan::resolutions(&case, Some(&dx), Some(0.5)).unwrap();
    let cut = |s: ProbeSeries| ProbeSeries {
        times: s.times[..=50].to_vec(),
        values: s.values[..=50].to_vec(),
        ..s
    };
    let outcome = synthetic_outcome(&short, vec![cut(make(1)), cut(make(2))]);
    let a = report::analyse(&short, &outcome);
    assert!(a.bubble_rows.iter().all(|r| r[0].at.is_none()));
    // Its chart then shows the largest bubble only, with no empty "at t = 0.8 s" in the legend.
    let chart = study::figures::bubbles(&a).unwrap();
    let labels: Vec<&str> = chart.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(labels, ["largest bubble"]);
}

#[test]
fn cache_reuses_a_run_and_recomputes_when_the_case_file_changes() {
    let dir = scratch("cache");
    let path = shipped(&dir);
    let cache_dir = dir.join("cache");
    let go = |path: &Path, version: &str| {
        let case = Case::load(path).unwrap();
        let plan = Plan::resolutions(&case, Some(&DX), Some(UNTIL)).unwrap();
        study::execute(&plan, &options(&cache_dir, version))
    };
    let first = go(&path, "test 1");
    assert!(!first.interrupted);
    assert!(first.records.iter().all(|r| !r.reused));
    let second = go(&path, "test 1");
    assert!(second.records.iter().all(|r| r.reused));
    for (a, b) in first.records.iter().zip(&second.records) {
        assert_eq!(probes_csv(&a.series), probes_csv(&b.series));
        let json = |s| serde_json::to_string(s).unwrap();
        assert_eq!(json(&a.summary), json(&b.summary), "run.json bit for bit");
    }
    // A changed case file (a physical parameter) is a new run.
    let path = case_file(&dir, |t| t.replace("alpha = 0.1", "alpha = 0.2"));
    let third = go(&path, "test 1");
    assert!(third.records.iter().all(|r| !r.reused));
    assert_ne!(
        probes_csv(&third.records[1].series),
        probes_csv(&first.records[1].series)
    );
    // So is a new build of the code, and so is a new end time.
    assert!(go(&path, "test 2").records.iter().all(|r| !r.reused));
    let case = Case::load(&path).unwrap();
    let plan = Plan::resolutions(&case, Some(&DX), Some(2.0 * UNTIL)).unwrap();
    let longer = study::execute(&plan, &options(&cache_dir, "test 1"));
    assert!(longer.records.iter().all(|r| !r.reused));
    // A --vary value that leaves the case as it is shares the resolution study's entry; one
    // that changes it does not.
    // The first value is the case's own (cases/dam_break.toml), the second a smaller one.
    let own = case.spec.time.cfl;
    let vary = format!("cfl={own},{}", 0.5 * own).parse().unwrap();
    let plan = Plan::vary(&case, &vary, Some(DX[1]), Some(UNTIL)).unwrap();
    let varied = study::execute(&plan, &options(&cache_dir, "test 1"));
    assert!(varied.records[0].reused && !varied.records[1].reused);
    assert!(varied.records[1].summary.steps > varied.records[0].summary.steps);
    // A damaged entry reads as a miss, not as a run.
    let entries: Vec<PathBuf> = std::fs::read_dir(&cache_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    for e in &entries {
        std::fs::write(e.join("probes.csv"), "t,front\n0,oops\n").unwrap();
    }
    assert!(go(&path, "test 1").records.iter().all(|r| !r.reused));
    assert_eq!(cache::fnv1a(b"a"), 0xaf63dc4c8601ec8c);
}

#[test]
fn ctrl_c_keeps_the_finished_runs_and_writes_their_table() {
    let dir = scratch("interrupt");
    let case = Case::load(&shipped(&dir)).unwrap();
    let plan = Plan::resolutions(&case, Some(&DX), Some(UNTIL)).unwrap();
    // The first run's step count, then a stop some steps into the second run: runs are
    // deterministic, so this lands in the second run every time.
    let steps = common::run_case(&plan.runs[0].case, UNTIL).summary.steps as usize;
    let calls = AtomicUsize::new(0);
    let stop = || calls.fetch_add(1, Ordering::Relaxed) > steps + 50;
    let opts = study::Options::new(None, "test".into(), &stop, indicatif::ProgressBar::hidden());
    let outcome = study::execute(&plan, &opts);
    assert!(outcome.interrupted);
    assert_eq!(outcome.records.len(), 1);
    let a = report::analyse(&plan, &outcome);
    let written = study::write_outputs(&dir.join("out"), &a, "sphlab study test").unwrap();
    // study.csv, study.md, cost_accuracy.png, convergence.png, and bubble.png for the dam
    // break's bubble probe.
    assert_eq!(written.len(), 5);
    let md = std::fs::read_to_string(dir.join("out/study.md")).unwrap();
    assert!(
        md.contains("Interrupted") && md.contains("1 of 2 runs"),
        "{md}"
    );
    let csv = std::fs::read_to_string(dir.join("out/study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
}

#[test]
fn the_command_writes_table_and_figures_and_reuses_on_a_second_call() {
    let dir = scratch("cli");
    let case = shipped(&dir);
    let out = dir.join("out");
    let cache = dir.join("cache");
    let dx = format!("{},{}", DX[0], DX[1]);
    let args = [
        "study",
        case.to_str().unwrap(),
        "--dx-list",
        &dx,
        "--until",
        "0.05",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    let (code, stdout, stderr) = sphlab(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("wall time ∝ N^"), "{stdout}");
    for f in [
        "study.csv",
        "study.md",
        "cost_accuracy.png",
        "convergence.png",
    ] {
        let bytes = std::fs::read(out.join(f)).unwrap();
        assert!(bytes.len() > 100, "{f}");
        if f.ends_with(".png") {
            assert_eq!(&bytes[1..4], b"PNG", "{f}");
        }
    }
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for col in [
        "dx",
        "fluid_particles",
        "steps",
        "wall_seconds",
        "cpu_seconds",
        "particle_steps_per_second",
        "rms_front_koshizuka_oka_1996",
        "band_distance_front",
        "band_max_distance_front",
        "diff_to_finest_front",
        "order_front",
    ] {
        assert!(header.contains(&col), "{col} missing from {header:?}");
    }
    assert_eq!(csv.lines().count(), 3);
    let (code, _, stderr) = sphlab(&args);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stderr.matches("reused").count(), 2, "{stderr}");
    let again = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let numbers = |s: &str| s.replace(",now,", ",reused,");
    assert_eq!(numbers(&csv), again);
}

/// One `error:` line, exit code 2, no panic, and the line says `expected`.
fn assert_bad(args: &[&str], expected: &str) {
    let (code, _, stderr) = sphlab(args);
    assert_eq!(code, 2, "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains(expected), "{args:?}: {}", errors[0]);
}

#[test]
fn bad_study_input_is_one_line_and_exit_code_2() {
    assert_bad(
        &["study", "dam_break", "--vary", "colour=red"],
        "unknown knob",
    );
    assert_bad(
        &["study", "dam_break", "--dx-list", "0.01,-0.01"],
        "positive",
    );
    assert_bad(&["study", "dam_break", "--dx-list", "0.01,0"], "positive");
    assert_bad(&["study", "dam_break", "--dx-list", ""], "at least one");
    assert_bad(
        &["study", "dam_break", "--dx-list", "0.01,a"],
        "not a number",
    );
    assert_bad(&["study", "dam_break", "--until", "0"], "--until");
    assert_bad(&["study", "still_water"], "no [study] table");
    assert_bad(
        &[
            "study",
            "dam_break",
            "--vary",
            "cfl=0.2",
            "--dx-list",
            "0.01,0.02",
        ],
        "one dx",
    );
    assert_bad(
        &["study", "dam_break", "--vary", "h_over_dx=9"],
        "h_over_dx",
    );
    let plain = scratch("plain");
    let case = case_file(&plain, |t| {
        t.replace(
            "[effects.density_diffusion]     # delta-SPH, Molteni & Colagrossi (2009): delta = 0.1\n\
             delta = 0.1\n",
            "",
        )
    });
    assert!(
        !std::fs::read_to_string(&case)
            .unwrap()
            .contains("density_diffusion]")
    );
    assert_bad(
        &[
            "study",
            case.to_str().unwrap(),
            "--vary",
            "density_diffusion=on,off",
        ],
        "declares no [effects.density_diffusion]",
    );
}

#[test]
fn a_bad_study_table_names_the_file_and_the_field() {
    let dir = scratch("table");
    for (edit, field, reason) in [
        ("dx = [0.01, -0.005]", "study.dx[1]", "positive"),
        ("dx = []", "study.dx", "at least one"),
        ("dx = [0.01, 0.01]", "study.dx[1]", "listed twice"),
        ("dx = [0.01, 1.0]", "study.dx[1]", "fewer than 4 particles"),
        ("dxs = [0.01]", "study", "unknown field `dxs`"),
    ] {
        let path = case_file(&dir, |t| {
            t.replace("dx = [0.0073, 0.0048667, 0.00365, 0.00292]", edit)
        });
        let (code, _, stderr) = sphlab(&["study", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{edit}: {stderr}");
        let line = stderr.lines().find(|l| l.starts_with("error:")).unwrap();
        assert!(line.contains(&path.display().to_string()), "{line}");
        assert!(
            line.contains(field) && line.contains(reason),
            "{edit}: {line}"
        );
    }
    let path = case_file(&dir, |t| t.replace("end = 0.4\n", "end = -1.0\n"));
    let (code, _, stderr) = sphlab(&["study", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("study.end"), "{stderr}");
}

/// Two jobs storing the same cache entry at once (as GNU parallel may run them) leave one job's
/// whole entry, never one's probes.csv with the other's run.json; a reader meanwhile sees no
/// entry or a whole one.
#[test]
fn jobs_storing_one_cache_entry_at_once_never_mix_it() {
    let dir = scratch("cache_race");
    let case = common::load("still_water").with_dx(0.02).unwrap();
    let out = sphlab::run::Session::start(case).run_to_end(0.01, &mut ());
    let key = cache::Key::new("v", "case", 0.02, 0.01, "");
    let entry = key.dir(&dir, "still_water");
    // Job j's run: its steps and its first probe value say j.
    let job = |j: usize| {
        let (mut series, mut summary) = (out.series.clone(), out.summary.clone());
        series.values[0][0] = j as f64;
        summary.steps = j as u64;
        (series, summary)
    };
    let whole = |c: &cache::Cached| c.summary.steps as f64 == c.series.values[0][0];
    let stop = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let mut hits = 0;
            while !stop.load(Ordering::Relaxed) {
                if let Some(c) = cache::load(&entry, &key) {
                    assert!(whole(&c), "a mixed entry was read");
                    hits += 1;
                }
            }
            hits
        });
        let writers: Vec<_> = (1..=2)
            .map(|j| {
                let (series, summary) = job(j);
                let (entry, key) = (&entry, &key);
                s.spawn(move || {
                    for _ in 0..30 {
                        cache::store(entry, key, &series, &summary, &[]).unwrap();
                    }
                })
            })
            .collect();
        for w in writers {
            w.join().unwrap();
        }
        stop.store(true, Ordering::Relaxed);
        assert!(reader.join().unwrap() > 0, "the reader never saw an entry");
    });
    let last = cache::load(&entry, &key).expect("an entry stands");
    assert!(whole(&last));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 1, "temporary entries left: {left:?}");
    std::fs::remove_dir_all(dir).ok();
}
