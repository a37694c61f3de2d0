//! The study's two figures, drawn with the renderer's charts: error against wall-clock time
//! (log–log, one point per run and error measure, each run labelled; a surge front's distance
//! after alignment in time is a measure of its own), and the probe curves of
//! all runs over the experimental points or linear theory; with bubble probes, the entrapped air
//! against the particle count.

use super::report::{Analysis, Errors};
use crate::render::chart::{self, Chart, Mark, PALETTE, PointLabel, Series};
use tiny_skia::{Pixmap, PixmapPaint, Transform};

pub const COST_WIDTH: u32 = 1000;
pub const COST_HEIGHT: u32 = 640;
pub const PANEL_WIDTH: u32 = 1000;
pub const PANEL_HEIGHT: u32 = 560;

/// Greys for experimental points, so that colours stay with the runs.
const DATA_GREYS: [[u8; 3]; 4] = [
    [60, 60, 60],
    [150, 150, 150],
    [100, 100, 100],
    [200, 200, 200],
];

/// How the cost chart names a run: its dx, or the knob's value, and its particle count.
fn point_label(a: &Analysis, k: usize) -> String {
    let rec = &a.outcome.records[k];
    let run = &a.plan.runs[rec.run];
    format!("{}, N = {}", run.short, rec.summary.fluid_particles)
}

/// Error against wall-clock time on log–log axes.
pub fn cost_accuracy(a: &Analysis) -> Chart {
    let recs = &a.outcome.records;
    let mut series = Vec::new();
    let mut colour = 0;
    let mut add = |label: String, mark: Mark, f: &dyn Fn(&Errors) -> Option<f64>, t: usize| {
        let points: Vec<(f64, f64)> = (0..recs.len())
            .filter_map(|k| Some((recs[k].summary.wall_seconds, f(&a.errors[k][t])?)))
            .filter(|p| p.1 > 0.0)
            .collect();
        if !points.is_empty() {
            series.push(Series {
                label,
                points,
                mark,
                color: PALETTE[colour % PALETTE.len()],
            });
            colour += 1;
        }
    };
    let reference = match a.plan.varied {
        Some(_) => "the first run",
        None => "the finest run",
    };
    for (t, target) in a.targets.iter().enumerate() {
        let what = if target.theory_x.is_some() {
            "RMS to linear theory".to_string()
        } else if target.datasets.len() > 1 {
            format!(
                "RMS to the data (mean of {} datasets)",
                target.datasets.len()
            )
        } else {
            "RMS to the data".to_string()
        };
        let p = &target.probe;
        add(format!("{p}: {what}"), Mark::Circle, &|e| e.primary(), t);
        for (d, (label, _)) in target.simulations.iter().enumerate() {
            add(
                format!("{p}: RMS to {label}"),
                Mark::Diamond,
                &|e| e.simulations[d],
                t,
            );
        }
        add(
            format!("{p}: distance to the band of the data"),
            Mark::Square,
            &|e| e.band,
            t,
        );
        if let Some(z) = target.aligned_at {
            add(
                format!(
                    "{p}: aligned at Z = {z}, largest distance (mean of {} datasets)",
                    target.datasets.len()
                ),
                Mark::Diamond,
                &|e| e.aligned_mean(),
                t,
            );
        }
        add(
            format!("{p}: difference to {reference}"),
            Mark::Triangle,
            &|e| e.to_reference,
            t,
        );
    }
    // One label per run, beside its highest point (the labels then sit above the others).
    let labels = (0..recs.len())
        .filter_map(|k| {
            let x = recs[k].summary.wall_seconds;
            let y = series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| p.0 == x)
                .map(|p| p.1)
                .fold(f64::NAN, f64::max);
            y.is_finite().then(|| PointLabel {
                x,
                y,
                text: point_label(a, k),
            })
        })
        .collect();
    let mut quantities: Vec<&str> = a.targets.iter().map(|t| t.unit.as_str()).collect();
    quantities.dedup();
    let title = match varied_at(a) {
        Some(v) => format!("What accuracy costs, {}: {v}", a.plan.case.name()),
        None => format!("What accuracy costs, {}", a.plan.case.name()),
    };
    Chart {
        title,
        x_label: "wall-clock time [s]".into(),
        y_label: format!("error [{}]", quantities.join(", ")),
        series,
        x_log: true,
        y_log: true,
        labels,
    }
}

/// One chart per compared probe: every run's curve, with the data or theory.
pub fn convergence_charts(a: &Analysis) -> Vec<Chart> {
    let recs = &a.outcome.records;
    a.targets
        .iter()
        .map(|target| {
            // The curves over the compared range and a little beyond (a dam-break front stays
            // at the end wall after T ≈ 3, which says nothing more).
            let (w0, w1) = target.window;
            let x_end = w1 + 0.1 * (w1 - w0).max(0.0);
            let mut series: Vec<Series> = recs
                .iter()
                .enumerate()
                .map(|(k, rec)| {
                    let run = &a.plan.runs[rec.run];
                    let label = match a.plan.varied {
                        Some(_) => format!("{} (N = {})", run.label, rec.summary.fluid_particles),
                        None => format!(
                            "SPH, dx = {} m (N = {})",
                            run.case.dx(),
                            rec.summary.fluid_particles
                        ),
                    };
                    Series {
                        label,
                        points: target
                            .series(&rec.series)
                            .into_iter()
                            .filter(|p| p.0 <= x_end)
                            .collect(),
                        mark: Mark::Line,
                        color: PALETTE[k % PALETTE.len()],
                    }
                })
                .collect();
            if let Some(rec) = recs.last()
                && let Some(theory) = target.theory(&a.plan.runs[rec.run].case, &rec.series)
            {
                series.push(Series {
                    label: "linear theory".into(),
                    points: theory,
                    mark: Mark::DashedLine,
                    color: [0, 0, 0],
                });
            }
            for (d, (label, points)) in target.simulations.iter().enumerate() {
                series.push(Series {
                    label: label.clone(),
                    points: points.clone(),
                    mark: Mark::DashedLine,
                    color: DATA_GREYS[(d + 1) % DATA_GREYS.len()],
                });
            }
            for (d, (label, points)) in target.datasets.iter().enumerate() {
                series.push(Series {
                    label: label.clone(),
                    points: points.clone(),
                    mark: Mark::MARKERS[d % Mark::MARKERS.len()],
                    color: DATA_GREYS[d % DATA_GREYS.len()],
                });
            }
            let title = match a.plan.varied {
                Some(k) => format!(
                    "{} for each {k}, {} (dx = {} m)",
                    target.probe,
                    a.plan.case.name(),
                    a.plan.runs.first().map_or(0.0, |r| r.case.dx())
                ),
                None => format!(
                    "{} at {} resolutions, {}",
                    target.probe,
                    recs.len(),
                    a.plan.case.name()
                ),
            };
            Chart {
                title,
                x_label: target.units.time_label().into(),
                y_label: target.quantity.clone(),
                series,
                ..Chart::default()
            }
        })
        .collect()
}

/// The convergence charts stacked in one image.
pub fn convergence(a: &Analysis) -> Pixmap {
    let charts = convergence_charts(a);
    let panels = charts.len().max(1) as u32;
    let mut out = Pixmap::new(PANEL_WIDTH, PANEL_HEIGHT * panels).expect("non-zero size");
    out.fill(tiny_skia::Color::WHITE);
    for (k, c) in charts.iter().enumerate() {
        let panel = chart::draw(c, PANEL_WIDTH, PANEL_HEIGHT);
        out.draw_pixmap(
            0,
            (k as u32 * PANEL_HEIGHT) as i32,
            panel.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
    out
}

/// "KNOB at dx = … m" for a `--vary` study: what its runs share and what they vary.
fn varied_at(a: &Analysis) -> Option<String> {
    let dx = a.plan.runs.first().map_or(0.0, |r| r.case.dx());
    a.plan.varied.map(|k| format!("{k} at dx = {dx} m"))
}

/// The cost chart as an image.
pub fn cost_accuracy_png(a: &Analysis) -> Pixmap {
    chart::draw(&cost_accuracy(a), COST_WIDTH, COST_HEIGHT)
}

/// The entrapped air of each run against its particle count (log x), or for a `--vary` study
/// (one dx, so one particle count) against its wall-clock time, what each value buys and costs:
/// at the study's `bubble_at` and the largest, one pair of series per bubble probe. None
/// without bubble probes.
pub fn bubbles(a: &Analysis) -> Option<Chart> {
    if a.bubbles.is_empty() {
        return None;
    }
    let recs = &a.outcome.records;
    let x_of = |k: usize| match a.plan.varied {
        Some(_) => recs[k].summary.wall_seconds,
        None => recs[k].summary.fluid_particles as f64,
    };
    let mut series = Vec::new();
    let mut labels = Vec::new();
    for (b, bubble) in a.bubbles.iter().enumerate() {
        let mut add = |label: String, value: &dyn Fn(usize) -> Option<f64>| {
            let points: Vec<(f64, f64)> = (0..recs.len())
                .filter_map(|k| Some((x_of(k), value(k)?)))
                .collect();
            // No run has a value (runs that end before `bubble_at`): no legend entry either.
            if points.is_empty() {
                return;
            }
            series.push(Series {
                label,
                points,
                mark: Mark::MARKERS[series.len() % Mark::MARKERS.len()],
                color: PALETTE[series.len() % PALETTE.len()],
            });
        };
        if let Some(t) = bubble.at {
            add(format!("{} at t = {t} s", bubble.probe), &|k| {
                a.bubble_rows[k][b].at
            });
        }
        add(format!("largest {}", bubble.probe), &|k| {
            a.bubble_rows[k][b].largest.map(|l| l.1)
        });
        if b == 0 {
            for (k, rec) in recs.iter().enumerate() {
                if let Some((t, v)) = a.bubble_rows[k][b].largest {
                    labels.push(PointLabel {
                        x: x_of(k),
                        y: v,
                        text: format!("{}, at t = {t:.2} s", a.plan.runs[rec.run].short),
                    });
                }
            }
        }
    }
    let (case, length) = (a.plan.case.name(), a.bubbles[0].length);
    let (title, x_label) = match varied_at(a) {
        Some(v) => (
            format!("Air enclosed by water, {case}: {v} (L = {length} m)"),
            "wall-clock time [s]",
        ),
        None => (
            format!("Air enclosed by water against resolution, {case} (L = {length} m)"),
            "fluid particles N",
        ),
    };
    Some(Chart {
        title,
        x_label: x_label.into(),
        y_label: "enclosed air A/L²".into(),
        series,
        x_log: true,
        y_log: false,
        labels,
    })
}

/// The bubble chart as an image.
pub fn bubbles_png(a: &Analysis) -> Option<Pixmap> {
    Some(chart::draw(&bubbles(a)?, COST_WIDTH, COST_HEIGHT))
}
