//! `sphlab compare`: runs of one tank side by side, as the seed paper's Fig. 9 sets experiment,
//! VOF and SPH side by side. The runs are a study's ([`Plan`]: a knob at several values, several
//! resolutions) or several case files of the same tank; they are computed, or taken from the
//! study cache, by [`super::execute`] with their snapshots at the compared times. The pictures:
//!
//! - `compare.png`: one row per time, one column per run, one colour scale ([`frame::grid`]);
//! - `outlines.png`: at each time the free surface of every run in one panel
//!   ([`frame::outlines`]), so that a reader sees where they part (in the plane only: a side
//!   view of space has no one free surface);
//! - the probe charts of the render command with every run's curves ([`figures::overlay`]);
//! - study.csv, study.md, cost_accuracy.png and convergence.png, the runs' costs and errors as
//!   `sphlab study` reports them.

use super::{Outcome, Plan, PlannedRun, report};
use crate::case::Case;
use crate::output::write_atomic;
use crate::render::chart::{self, PALETTE};
use crate::render::frame::{self, FrameStyle};
use crate::render::pipeline::RenderOptions;
use crate::render::{ColorRange, figures};
use crate::snapshot::Snapshot;
use std::path::{Path, PathBuf};

/// A plan of several case files' runs, each at its own resolution: the files must describe the
/// same tank (the pictures share its box), and differ (else there is nothing to compare).
pub fn plan_cases(cases: &[Case], until: Option<f64>) -> Result<Plan, String> {
    let [first, rest @ ..] = cases else {
        return Err("--cases needs at least two case files, like --cases A,B".into());
    };
    if rest.is_empty() {
        return Err("--cases needs at least two case files, like --cases A,B".into());
    }
    let tank = |c: &Case| {
        let t = &c.spec.tank;
        (t.width, t.height, t.roof, t.depth, c.spec.dimensions)
    };
    for c in rest {
        if tank(c) != tank(first) {
            let (w0, h0, ..) = tank(first);
            let (w, h, ..) = tank(c);
            return Err(format!(
                "--cases: {} has a {w} × {h} m tank and {} a {w0} × {h0} m one; compared \
                 pictures need the same tank (as deep, in as many dimensions, and both open or \
                 both closed)",
                c.path.display(),
                first.path.display()
            ));
        }
    }
    for (k, c) in cases.iter().enumerate() {
        if let Some(same) = cases[..k]
            .iter()
            .find(|o| o.source == c.source && o.dx() == c.dx())
        {
            return Err(format!(
                "--cases: {} and {} are the same case; compare different files",
                same.path.display(),
                c.path.display()
            ));
        }
    }
    // Files with the same name (two folders' dam_break.toml) are told apart by their path.
    let label = |c: &Case| {
        let twins = cases.iter().filter(|o| o.name() == c.name()).count() > 1;
        if twins {
            c.path.display().to_string()
        } else {
            c.name().to_string()
        }
    };
    let runs = cases
        .iter()
        .map(|c| PlannedRun {
            label: format!("{} (dx = {} m)", label(c), c.dx()),
            short: label(c),
            case: c.clone(),
            edit: String::new(),
        })
        .collect();
    Plan {
        case: first.clone(),
        runs,
        until: super::end_time(first, until)?,
        varied: None,
    }
    .checked()
}

/// The snapshots of `outcome` as rows (one per time) of cells (one per run of the plan; None
/// where the run did not reach the time, or did not finish).
fn cells<'a>(plan: &Plan, outcome: &'a Outcome, times: &[f64]) -> Vec<Vec<Option<&'a Snapshot>>> {
    times
        .iter()
        .map(|&t| {
            (0..plan.runs.len())
                .map(|k| {
                    let rec = outcome.records.iter().find(|r| r.run == k)?;
                    rec.frames
                        .iter()
                        .find(|s| (s.t - t).abs() <= 1e-9 * t.max(1.0))
                })
                .collect()
        })
        .collect()
}

/// What the runs have in common, for the pictures' titles: the case, and its dx when a knob
/// (not the resolution) varies.
fn title(plan: &Plan) -> String {
    let names: Vec<&str> = plan.runs.iter().map(|r| r.case.name()).collect();
    let mut unique = names.clone();
    unique.dedup();
    match (plan.varied, unique.len()) {
        (Some(knob), 1) => format!(
            "{}, dx = {} m: {knob} varied",
            names[0],
            plan.runs[0].case.dx()
        ),
        (None, 1) => format!("{}: resolutions compared", names[0]),
        _ => format!("{} compared", unique.join(" / ")),
    }
}

/// Writes compare.png, outlines.png, the overlaid probe charts and study.csv/study.md into
/// `opts.out`; returns their paths. `opts` gives the times, colour field, width of one column,
/// crop and view (its `until` was the runs' end). `command` is recorded in study.md.
pub fn write_outputs(
    plan: &Plan,
    outcome: &Outcome,
    opts: &RenderOptions,
    command: &str,
) -> Result<Vec<PathBuf>, String> {
    let out = &opts.out;
    let io = |path: &Path, e: std::io::Error| format!("cannot write {}: {e}", path.display());
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let mut written = Vec::new();
    let mut put = |name: &str, bytes: Result<Vec<u8>, std::io::Error>| -> Result<(), String> {
        let path = out.join(name);
        bytes
            .and_then(|b| write_atomic(&path, &b))
            .map_err(|e| io(&path, e))?;
        written.push(path);
        Ok(())
    };
    let png = |p: tiny_skia::Pixmap| p.encode_png().map_err(std::io::Error::other);
    let cells = cells(plan, outcome, &opts.times);
    let shown = cells.iter().flatten().flatten().copied();
    let style = opts.style(ColorRange::of(opts.field, shown));
    let columns: Vec<String> = plan.runs.iter().map(|r| r.label.clone()).collect();
    let title = title(plan);
    put(
        "compare.png",
        png(frame::grid(&title, &columns, &opts.times, &cells, &style)),
    )?;
    let colours: Vec<[u8; 3]> = (0..columns.len())
        .map(|k| PALETTE[k % PALETTE.len()])
        .collect();
    let wide = FrameStyle {
        width: opts.width.max(2 * frame::MIN_WIDTH),
        ..style
    };
    if plan.case.spec.dimensions == 2 {
        put(
            "outlines.png",
            png(frame::outlines(
                &format!("Free surfaces, {title}"),
                &columns,
                &colours,
                &opts.times,
                &cells,
                &wide,
            )),
        )?;
    }
    let runs: Vec<(String, Vec<figures::Figure>)> = outcome
        .records
        .iter()
        .map(|rec| {
            let run = &plan.runs[rec.run];
            (run.short.clone(), figures::figures(&run.case, &rec.series))
        })
        .collect();
    for fig in figures::overlay(&runs) {
        let pixmap = chart::draw(&fig.chart, figures::CHART_WIDTH, figures::CHART_HEIGHT);
        put(&fig.file, png(pixmap))?;
    }
    let analysis = report::analyse(plan, outcome);
    let study = super::write_outputs(out, &analysis, command).map_err(|e| io(out, e))?;
    written.extend(study);
    Ok(written)
}
