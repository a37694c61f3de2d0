//! The charts a case calls for, built from a run's probe series, the case's experimental
//! datasets and, where it applies, linear sloshing theory. Probes are picked by their kind and
//! by what they are compared with, never by their names:
//!
//! - in a tank where linear theory applies ([`Case::linear_theory`]): `elevations.png`, every
//!   surface probe's elevation y − H against the theory's curve for the tank's motion (none: a
//!   flat surface);
//! - otherwise, a dam break: `front.png`, the front probes as z/L against T = t·sqrt(2g/L), and
//!   `heights.png`, the surface probes as h/(2L), each with its experimental datasets;
//! - in a flume with a piston wavemaker ([`Case::piston_waves`]): `waves.png`, the surface
//!   probes (gauges) as elevations against linear wavemaker theory, with the wave height each
//!   measured against the theory's and the wavelength from their phases ([`wave_report`]);
//! - with free bodies: `forces.png` (the force probes), `body_motion.png` (surge and heave),
//!   `body_velocity.png` (their rates) and `body_roll.png` (roll), in SI units against t with
//!   the datasets the case names;
//! - `pressures.png`: the pressure probes: in the impact papers' form, p/(ρgH) against
//!   T = t·sqrt(g/H), where the case's pressure data are; p/(ρgL) against T for a dam break;
//!   pascals against seconds otherwise. A pressure probe compared with other simulations only
//!   (no measurement) gets a chart of its own in the same form, `pressure_<name>.png`, so that
//!   a row of sensors does not crowd the measured ones.

use super::chart::{Chart, Mark, PALETTE, Series};
use crate::case::Case;
use crate::case::schema::{FrontFrom, ProbeKind, ProbeSpec};
use crate::probes::ProbeSeries;
use crate::theory::experiments::{FRONT_ALIGNED_AT, G, Scaling, front_delay, time_at};
use crate::theory::waves::{PistonWaves, fit_harmonic};
use crate::util::stats::fit_line;
use std::f64::consts::PI;

/// A chart and the file it goes to.
pub struct Figure {
    pub file: String,
    pub chart: Chart,
}

pub const CHART_WIDTH: u32 = 900;
pub const CHART_HEIGHT: u32 = 560;

/// Every chart the case's probes allow.
pub fn figures(case: &Case, series: &ProbeSeries) -> Vec<Figure> {
    if case.spec.dimensions == 3 {
        return space_figures(case, series);
    }
    let mut out = Vec::new();
    if !case.spec.bodies.is_empty() {
        out.extend(bodies(case, series));
    } else if case.piston_waves().is_some() {
        out.extend(waves(case, series));
    } else if case.linear_theory().is_some() {
        out.extend(elevations(case, series));
    } else {
        out.extend(front(case, series));
        out.extend(heights(case, series));
        out.extend(runup(case, series));
        out.extend(backward_wave(case, series));
    }
    out.extend(bubbles(case, series));
    out.extend(pressures(case, series));
    if case.spec.bodies.is_empty() {
        // Loads on walls, obstacles and plates; a case with bodies has them among its bodies'.
        out.extend(
            bodies(case, series)
                .into_iter()
                .filter(|f| f.file == "forces.png"),
        );
    }
    out
}

/// Most markers a dataset draws: a measurement sampled every millisecond draws as a band
/// otherwise.
const MAX_MARKERS: usize = 150;

/// A case in space, in SI units: `heights.png` (the gauges, m against s) and `pressures.png`
/// (Pa against s), each probe with its datasets, and `pressure_NAME.png` for each pressure
/// probe that has data.
fn space_figures(case: &Case, series: &ProbeSeries) -> Vec<Figure> {
    let panel = |kind: ProbeKind| -> Vec<Series> {
        let mut lines = Vec::new();
        let probes = case.spec.probes.iter().filter(|p| p.kind == kind);
        for (k, p) in probes.enumerate() {
            let Some(column) = series.column(&p.name) else {
                continue;
            };
            lines.push(Series {
                label: sim_label(case, &p.name),
                points: column,
                mark: Mark::Line,
                color: sim_color(k),
            });
            for mut d in datasets(case, &p.name, k, |t, v| (t, v)) {
                let step = d.points.len().div_ceil(MAX_MARKERS).max(1);
                d.points = d.points.into_iter().step_by(step).collect();
                d.label = format!("{} ({})", d.label, p.name);
                lines.push(d);
            }
        }
        lines
    };
    let figure = |file: String, title: String, y_label: &str, series: Vec<Series>| Figure {
        file,
        chart: Chart {
            title,
            x_label: "t [s]".into(),
            y_label: y_label.into(),
            series,
            ..Chart::default()
        },
    };
    let mut out = Vec::new();
    let heights = panel(ProbeKind::Surface);
    if !heights.is_empty() {
        let title = format!("Water heights, {}", case.name());
        out.push(figure("heights.png".into(), title, "h [m]", heights));
    }
    let pressures = panel(ProbeKind::Pressure);
    for sensor in pressures.iter().filter(|s| s.mark != Mark::Line) {
        // The sensor's own line and its data, alone.
        let name = sensor
            .label
            .rsplit('(')
            .next()
            .unwrap_or_default()
            .trim_end_matches(')');
        let own: Vec<Series> = pressures
            .iter()
            .filter(|s| s.label.contains(&format!("({name})")) || s.label == sim_label(case, name))
            .cloned()
            .collect();
        let title = format!("Pressure {name}, {}", case.name());
        out.push(figure(format!("pressure_{name}.png"), title, "p [Pa]", own));
    }
    if !pressures.is_empty() {
        let title = format!("Pressures, {}", case.name());
        out.push(figure("pressures.png".into(), title, "p [Pa]", pressures));
    }
    out
}

/// Several runs' figures merged file by file, for `sphlab compare`: every run's simulated lines
/// (named by the run's label, coloured by run) over the first run's experiments and theory,
/// which the runs share. A figure only some runs have (a probe one run lacks) keeps those.
pub fn overlay(runs: &[(String, Vec<Figure>)]) -> Vec<Figure> {
    // A run's own series: its simulated lines and their aligned copies (in the line's colour).
    let own = |s: &Series| s.mark == Mark::Line || is_aligned(s);
    let mut merged: Vec<Figure> = Vec::new();
    for (count, (label, figures)) in runs.iter().enumerate() {
        for fig in figures {
            let sims: Vec<&Series> = fig.chart.series.iter().filter(|s| own(s)).collect();
            let n = sims.iter().filter(|s| s.mark == Mark::Line).count();
            let mut k = 0;
            let lines: Vec<Series> = sims
                .into_iter()
                .map(|s| {
                    if s.mark == Mark::Line {
                        k += 1;
                    }
                    Series {
                        label: format!("{label}: {}", s.label),
                        color: PALETTE[(count * n + k.max(1) - 1) % PALETTE.len()],
                        ..s.clone()
                    }
                })
                .collect();
            match merged.iter_mut().find(|m| m.file == fig.file) {
                Some(m) => {
                    // Simulated lines before the data, so that the legend reads run by run.
                    let at = m.chart.series.iter().filter(|s| own(s)).count();
                    m.chart.series.splice(at..at, lines);
                }
                None => {
                    let mut chart = fig.chart.clone();
                    chart.series.retain(|s| !own(s));
                    chart.series.splice(0..0, lines);
                    merged.push(Figure {
                        file: fig.file.clone(),
                        chart,
                    });
                }
            }
        }
    }
    merged
}

fn sim_label(case: &Case, what: &str) -> String {
    format!("SPH {what} (dx = {} m)", case.dx())
}

/// A probe of a chart: its index among the chart's probes (for its colour), its spec, and its
/// (t, value) series in SI units.
type Charted<'a> = (usize, &'a ProbeSpec, Vec<(f64, f64)>);

/// Which chart a probe goes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Panel {
    /// The surge front (front probes from the left).
    Front,
    /// A wave travelling back from the right wall (front probes from the right).
    BackWave,
    /// Free-surface heights (surface probes inside the tank).
    Heights,
    /// The leading edge of the water on a side wall (surface probes on its face).
    RunUp,
    Pressures,
    /// A pressure probe whose datasets are all numerical: one chart each.
    PressureAlone,
    Bubbles,
    /// Loads on bodies (force probes).
    Forces,
    /// Surge and heave of bodies (motion probes), and their roll.
    Displacements,
    Velocities,
    Roll,
}

impl Panel {
    fn of(case: &Case, p: &ProbeSpec) -> Self {
        let width = case.spec.tank.width;
        let on_side_wall = |x: f64| x.abs() <= 1e-9 * width || (x - width).abs() <= 1e-9 * width;
        match p.kind {
            ProbeKind::Front if p.from == Some(FrontFrom::Right) => Panel::BackWave,
            ProbeKind::Front => Panel::Front,
            ProbeKind::Surface if on_side_wall(p.x.unwrap_or_default()) => Panel::RunUp,
            ProbeKind::Surface => Panel::Heights,
            ProbeKind::Pressure if case.compared_with_simulations_only(&p.name) => {
                Panel::PressureAlone
            }
            ProbeKind::Pressure => Panel::Pressures,
            ProbeKind::Bubble => Panel::Bubbles,
            ProbeKind::Force => Panel::Forces,
            ProbeKind::Motion => match p.component.as_deref() {
                Some("roll" | "roll_rate") => Panel::Roll,
                Some(c) if c.ends_with("_velocity") => Panel::Velocities,
                _ => Panel::Displacements,
            },
        }
    }
}

/// The case's probes of one chart that the series holds.
fn probes_of<'a>(case: &'a Case, series: &ProbeSeries, panel: Panel) -> Vec<Charted<'a>> {
    case.spec
        .probes
        .iter()
        .filter(|p| Panel::of(case, p) == panel)
        .filter_map(|p| Some((p, series.column(&p.name)?)))
        .enumerate()
        .map(|(k, (p, column))| (k, p, column))
        .collect()
}

/// Where a probe measures, for its legend entry.
fn probe_label(p: &ProbeSpec) -> String {
    match (p.kind, p.x, p.at2()) {
        (ProbeKind::Surface, Some(x), _) => format!("{}, x = {x} m", p.name),
        (ProbeKind::Pressure, _, Some([x, y])) if let Some(d) = p.diameter => {
            format!("{}, {} mm transducer at ({x}, {y}) m", p.name, 1000.0 * d)
        }
        (ProbeKind::Pressure, _, Some([x, y])) => format!("{}, ({x}, {y}) m", p.name),
        (ProbeKind::Force | ProbeKind::Motion, _, _) => {
            let component = p.component.as_deref().unwrap_or_default();
            format!("{}: {component} of {}", p.name, p.target_label())
        }
        _ => p.name.clone(),
    }
}

/// The simulated colour of the k-th probe of a chart; datasets take the colours after the two
/// first ones.
fn sim_color(k: usize) -> [u8; 3] {
    PALETTE[k % PALETTE.len()]
}

/// Experimental datasets of `probe` as marker series, mapped by `scale(t, value)` from SI.
fn datasets(
    case: &Case,
    probe: &str,
    first_marker: usize,
    scale: impl Fn(f64, f64) -> (f64, f64),
) -> Vec<Series> {
    case.references
        .iter()
        .filter(|d| d.probe == probe)
        .enumerate()
        .map(|(k, d)| Series {
            label: d.label.clone(),
            points: d
                .si_points()
                .into_iter()
                .map(|(t, v)| scale(t, v))
                .collect(),
            mark: if d.numerical {
                Mark::DashedLine
            } else {
                Mark::MARKERS[(first_marker + k) % Mark::MARKERS.len()]
            },
            // The first two colours are the simulated lines'.
            color: PALETTE[2 + (first_marker + k) % (PALETTE.len() - 2)],
        })
        .collect()
}

/// The simulated series of `panel` with their datasets, all mapped by `scale`; the datasets cut
/// to `keep`.
fn with_data(
    case: &Case,
    series: &ProbeSeries,
    panel: Panel,
    scale: impl Fn(f64, f64) -> (f64, f64) + Copy,
    keep: impl Fn(&Series, (f64, f64)) -> bool,
) -> Vec<Series> {
    let (mut all, mut markers) = (Vec::new(), 0);
    for probe in probes_of(case, series, panel) {
        let lines = probe_with_data(case, probe, markers, scale, &keep);
        markers += lines.len() - 1;
        all.extend(lines);
    }
    all
}

/// One probe's simulated series and then its datasets, all mapped by `scale`; the datasets cut
/// to `keep`, their markers counted on from `markers`.
fn probe_with_data(
    case: &Case,
    (k, p, column): Charted,
    markers: usize,
    scale: impl Fn(f64, f64) -> (f64, f64) + Copy,
    keep: impl Fn(&Series, (f64, f64)) -> bool,
) -> Vec<Series> {
    let sim = Series {
        label: sim_label(case, &probe_label(p)),
        points: column.into_iter().map(|(t, v)| scale(t, v)).collect(),
        mark: Mark::Line,
        color: sim_color(k),
    };
    let mut data = datasets(case, &p.name, markers, scale);
    for d in &mut data {
        d.points.retain(|&pt| keep(&sim, pt));
    }
    std::iter::once(sim).chain(data).collect()
}

/// The probes of one panel with their datasets in the dam-break papers' form, T = t·sqrt(2g/L)
/// against value / scale(L); the datasets cut to `keep`.
#[allow(clippy::too_many_arguments)]
fn dam_break_chart(
    case: &Case,
    series: &ProbeSeries,
    panel: Panel,
    file: &'static str,
    what: &str,
    y_label: &str,
    scale: impl Fn(f64) -> f64,
    keep: impl Fn(&Series, (f64, f64)) -> bool,
) -> Option<Figure> {
    let l = case.dam_break_length();
    let t_scale = (2.0 * G / l).sqrt();
    let s = scale(l);
    let nondim = |t: f64, v: f64| (t * t_scale, v / s);
    let all = with_data(case, series, panel, nondim, keep);
    (!all.is_empty()).then(|| Figure {
        file: file.into(),
        chart: Chart {
            title: format!("{what}, {} (L = {l} m)", case.name()),
            x_label: "T = t·sqrt(2g/L)".into(),
            y_label: y_label.into(),
            series: all,
            ..Chart::default()
        },
    })
}

/// How the aligned copy of a simulated front is named: its legend entry begins with this.
pub const ALIGNED_LABEL: &str = "aligned at Z = ";

/// An aligned copy of a simulated front ([`front`]), which belongs to its run as its line does.
pub fn is_aligned(s: &Series) -> bool {
    s.mark == Mark::DashedLine && s.label.starts_with(ALIGNED_LABEL)
}

/// The surge front in its moving phase: T up to the wall arrival (the first time a simulated
/// front comes within dx of the end wall) and 15 % more, where a run reaches the wall, with the
/// datasets in that range. Each simulated front also comes aligned with the data, dashed: moved
/// later by ΔT, the mean over the experimental datasets of the delay that aligns it with each
/// at Z = [`FRONT_ALIGNED_AT`] (the study's delay, [`front_delay`]), which takes out the
/// experiments' unknown time origin; the legend gives ΔT and the datasets' range.
fn front(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    // Experiments in longer channels go on past the tank's end wall, and past the run's end:
    // only the part this run can be compared with is drawn.
    let l = case.dam_break_length();
    let z_end = case.spec.tank.width / l;
    let keep = |sim: &Series, (t, z): (f64, f64)| {
        let t_end = sim.points.last().map_or(0.0, |p| p.0);
        t <= t_end * 1.02 && z <= z_end * 1.02
    };
    let file = "front.png";
    let mut fig = dam_break_chart(
        case,
        series,
        Panel::Front,
        file,
        "Surge front",
        "z/L",
        |l| l,
        keep,
    )?;
    let all = &mut fig.chart.series;
    let measured: Vec<Vec<(f64, f64)>> = all
        .iter()
        .filter(|s| s.mark != Mark::Line && s.mark != Mark::DashedLine)
        .map(|s| s.points.clone())
        .collect();
    let mut k = 0;
    while k < all.len() {
        if all[k].mark == Mark::Line
            && let Some(aligned) = aligned_front(&all[k], &measured)
        {
            all.insert(k + 1, aligned);
            k += 1;
        }
        k += 1;
    }
    let arrival = all
        .iter()
        .filter(|s| s.mark == Mark::Line)
        .filter_map(|s| time_at(&s.points, z_end - case.dx() / l))
        .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))));
    if let Some(t_wall) = arrival {
        for s in all.iter_mut() {
            s.points.retain(|p| p.0 <= 1.15 * t_wall);
        }
    }
    Some(fig)
}

/// The simulated front `sim` moved later by the mean of its delays to the `measured` datasets
/// at Z = [`FRONT_ALIGNED_AT`], dashed in its colour; None when no dataset gives a delay.
fn aligned_front(sim: &Series, measured: &[Vec<(f64, f64)>]) -> Option<Series> {
    let z = FRONT_ALIGNED_AT;
    let delays: Vec<f64> = measured
        .iter()
        .filter_map(|d| front_delay(&sim.points, d, z))
        .collect();
    if delays.is_empty() {
        return None;
    }
    let mean = delays.iter().sum::<f64>() / delays.len() as f64;
    let lo = delays.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = delays.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // The mean of the datasets' delays, and their range: "datasets: 0.17-0.23".
    let label = match delays.len() {
        1 => format!("{ALIGNED_LABEL}{z}, ΔT = {mean:.2}"),
        _ => format!("{ALIGNED_LABEL}{z}, ΔT = {mean:.2} (datasets: {lo:.2}-{hi:.2})"),
    };
    Some(Series {
        label,
        points: sim.points.iter().map(|&(t, v)| (t + mean, v)).collect(),
        mark: Mark::DashedLine,
        color: sim.color,
    })
}

fn heights(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    let (what, file) = ("Water heights", "heights.png");
    dam_break_chart(
        case,
        series,
        Panel::Heights,
        file,
        what,
        "h/(2L)",
        |l| 2.0 * l,
        |_, _| true,
    )
}

/// The seed paper's Fig. 7: the leading edge of the water on a side wall, h/(2L) against T.
fn runup(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    let (what, file) = ("Water on the wall, leading edge", "runup.png");
    dam_break_chart(
        case,
        series,
        Panel::RunUp,
        file,
        what,
        "h/(2L)",
        |l| 2.0 * l,
        |_, _| true,
    )
}

/// The seed paper's Fig. 9 as a number: the air enclosed by water, A/L² against T.
fn bubbles(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    let (what, file) = ("Air enclosed by water", "bubble.png");
    dam_break_chart(
        case,
        series,
        Panel::Bubbles,
        file,
        what,
        "A/L^2",
        |l| l * l,
        |_, _| true,
    )
}

/// How a front travelling back from the right wall moved (speeds in m/s, negative: leftward).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackwardWave {
    /// The least-squares slope of x(t) over the whole run.
    pub speed: f64,
    /// Its mean speed between jumps: the bore's own travel (None: it only jumped).
    pub between_jumps: Option<f64>,
    /// Steps faster than any shallow-water wave of the flow (2·sqrt(g·H0), the dam-break
    /// front's speed from the deepest initial water H0): where the plunging jet lands ahead of
    /// the bore, the wet line moves at once.
    pub jumps: usize,
    /// How far [m] the front moved in those jumps.
    pub jump_travel: f64,
}

/// The front travelling back: the stretch of consecutive samples in which it moves left
/// furthest (it never steps back by more than W/50, and stays off the left wall, x > 0), from
/// when it sets off. None when no stretch covers an eighth of the tank.
pub fn measure_backward_wave(case: &Case, front: &[(f64, f64)]) -> Option<BackwardWave> {
    let w = case.spec.tank.width;
    let moving = |x: f64| x.is_finite() && x > 0.0;
    let (mut best, mut start) = (None::<(usize, usize)>, None::<usize>);
    let travel = |(a, b): (usize, usize)| front[a].1 - front[b].1;
    for k in 0..=front.len() {
        let continues = k < front.len()
            && moving(front[k].1)
            && start.is_some_and(|_| front[k].1 <= front[k - 1].1 + 0.02 * w);
        if !continues {
            if let Some(a) = start
                && best.is_none_or(|b| travel((a, k - 1)) > travel(b))
            {
                best = Some((a, k - 1));
            }
            start = (k < front.len() && moving(front[k].1)).then_some(k);
        }
    }
    let (a, b) = best.filter(|&r| travel(r) >= 0.125 * w)?;
    // Where it stood before it set off (within W/50 of its first position) is not the run.
    let set_off = (a..=b)
        .rev()
        .find(|&k| front[k].1 >= front[a].1 - 0.02 * w)
        .unwrap_or(a);
    let run = &front[set_off..=b];
    if run.len() < 3 {
        return None;
    }
    let (speed, _) = fit_line(run)?;
    // Without gravity there are no shallow-water waves to tell a jump from.
    let fastest = match 2.0 * (case.gravity() * case.water_depth()).sqrt() {
        u if u > 0.0 => u,
        _ => f64::INFINITY,
    };
    let (mut jumps, mut jump_travel, mut dx, mut dt) = (0, 0.0, 0.0, 0.0);
    for s in run.windows(2) {
        let (step_t, step_x) = (s[1].0 - s[0].0, s[1].1 - s[0].1);
        if -step_x > fastest * step_t {
            jumps += 1;
            jump_travel -= step_x;
        } else {
            dx += step_x;
            dt += step_t;
        }
    }
    Some(BackwardWave {
        speed,
        between_jumps: (dt > 0.0).then(|| dx / dt),
        jumps,
        jump_travel,
    })
}

/// The seed paper's Fig. 8: the breaking wave travelling back from the right wall, x/L against
/// T, with its speed.
fn backward_wave(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    let l = case.dam_break_length();
    let t_scale = (2.0 * G / l).sqrt();
    let mut all = Vec::new();
    for (k, p, column) in probes_of(case, series, Panel::BackWave) {
        // The fit over everything, and the bore's own speed where the landing jet made the
        // wet line jump (the chart shows how far).
        let speed = measure_backward_wave(case, &column).map_or(String::new(), |b| {
            match (b.jumps, b.between_jumps) {
                (n, Some(u)) if n > 0 => format!(
                    ", {:.2} m/s, {u:.2} between {n} jump{}",
                    b.speed,
                    if n == 1 { "" } else { "s" }
                ),
                _ => format!(", {:.2} m/s", b.speed),
            }
        });
        all.push(Series {
            label: sim_label(
                case,
                &format!("{}, y = {} m{speed}", p.name, p.y.unwrap_or(0.0)),
            ),
            points: column
                .into_iter()
                .map(|(t, x)| (t * t_scale, x / l))
                .collect(),
            mark: Mark::Line,
            color: sim_color(k),
        });
    }
    (!all.is_empty()).then(|| Figure {
        file: "backward_wave.png".into(),
        chart: Chart {
            title: format!("Wave travelling back, {} (L = {l} m)", case.name()),
            x_label: "T = t·sqrt(2g/L)".into(),
            y_label: "x/L".into(),
            series: all,
            ..Chart::default()
        },
    })
}

/// A surface probe's elevation above `depth` in mm and the theory's at the same times: the
/// simulation solid, the theory dashed, in the probe's colour.
fn with_theory(
    k: usize,
    label: String,
    column: &[(f64, f64)],
    depth: f64,
    theory_label: String,
    elevation: impl Fn(f64) -> f64,
) -> [Series; 2] {
    let color = sim_color(k);
    [
        Series {
            label,
            points: column
                .iter()
                .map(|&(t, y)| (t, 1000.0 * (y - depth)))
                .collect(),
            mark: Mark::Line,
            color,
        },
        Series {
            label: theory_label,
            points: column
                .iter()
                .map(|&(t, _)| (t, 1000.0 * elevation(t)))
                .collect(),
            mark: Mark::DashedLine,
            color,
        },
    ]
}

fn elevations(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    let theory = case.linear_theory()?;
    let depth = theory.depth;
    let mm = |t: f64, y: f64| (t, 1000.0 * (y - depth));
    let mut all = Vec::new();
    let mut markers = 0;
    for (k, p, column) in probes_of(case, series, Panel::Heights) {
        let Some(x) = p.x else { continue };
        all.extend(with_theory(
            k,
            sim_label(case, &probe_label(p)),
            &column,
            depth,
            format!("linear theory, x = {x} m"),
            |t| theory.elevation(x, t),
        ));
        let data = datasets(case, &p.name, markers, mm);
        markers += data.len();
        all.extend(data);
    }
    (!all.is_empty()).then(|| Figure {
        file: "elevations.png".into(),
        chart: Chart {
            title: format!("Free-surface elevation near the walls, {}", case.name()),
            x_label: "t [s]".into(),
            y_label: format!("elevation y - H [mm]  (H = {depth} m)"),
            series: all,
            ..Chart::default()
        },
    })
}

/// One gauge of a wave flume: the wave height it measured over its clean window (after the
/// ramp's waves arrived, before a reflection could) and what linear theory says.
#[derive(Clone, Debug, PartialEq)]
pub struct Gauge {
    pub name: String,
    pub x: f64,
    pub window: (f64, f64),
    /// Measured height H [m] (twice the amplitude of the best-fitting sine at the paddle's
    /// frequency) and its phase [rad]; None if the run did not reach the window.
    pub fit: Option<(f64, f64)>,
}

/// What a wave flume's gauges measured against linear wavemaker theory.
#[derive(Clone, Debug)]
pub struct WaveReport {
    pub theory: PistonWaves,
    pub gauges: Vec<Gauge>,
    /// The wavelength from the phase difference of the first and last gauges over their
    /// shared window [m], if they have one.
    pub wavelength: Option<f64>,
}

/// The wave heights at the gauges and the wavelength, for a case with a piston wavemaker.
pub fn wave_report(case: &Case, series: &ProbeSeries) -> Option<WaveReport> {
    let theory = case.piston_waves()?;
    let omega = theory.omega();
    let end = case.spec.tank.width;
    let fit_in = |column: &[(f64, f64)], (a, b): (f64, f64)| {
        let last = column.last().map_or(0.0, |p| p.0);
        if last < b.min(a + theory.period) {
            return None;
        }
        let samples: Vec<(f64, f64)> = column
            .iter()
            .filter(|p| p.0 >= a && p.0 <= b)
            .copied()
            .collect();
        fit_harmonic(&samples, omega)
    };
    let mut gauges = Vec::new();
    let mut columns = Vec::new();
    for (_, p, column) in probes_of(case, series, Panel::Heights) {
        let Some(x) = p.x else { continue };
        let window = theory.clean_window(x, end);
        gauges.push(Gauge {
            name: p.name.clone(),
            x,
            window,
            fit: fit_in(&column, window),
        });
        columns.push(column);
    }
    // η ∝ cos(kx − ωt): the fitted phase grows by k·Δx from one gauge to the next.
    let wavelength = match (gauges.first(), gauges.last()) {
        (Some(a), Some(b)) if gauges.len() > 1 && b.x > a.x => {
            let shared = (a.window.0.max(b.window.0), a.window.1.min(b.window.1));
            let first = fit_in(&columns[0], shared);
            let last = fit_in(&columns[columns.len() - 1], shared);
            match (first, last) {
                (Some((_, pa)), Some((_, pb))) if shared.1 > shared.0 => {
                    // Unwrap with the theory's wavenumber as the guide (the gauges may be more
                    // than a wavelength apart).
                    let dx = b.x - a.x;
                    let guess = theory.wavenumber() * dx;
                    let mut dphi = (pb - pa).rem_euclid(2.0 * PI);
                    dphi += 2.0 * PI * ((guess - dphi) / (2.0 * PI)).round();
                    (dphi > 0.0).then(|| 2.0 * PI * dx / dphi)
                }
                _ => None,
            }
        }
        _ => None,
    };
    Some(WaveReport {
        theory,
        gauges,
        wavelength,
    })
}

fn waves(case: &Case, series: &ProbeSeries) -> Option<Figure> {
    let report = wave_report(case, series)?;
    let theory = report.theory;
    let depth = theory.depth;
    let mut all = Vec::new();
    for (k, p, column) in probes_of(case, series, Panel::Heights) {
        let Some(x) = p.x else { continue };
        let measured = report
            .gauges
            .iter()
            .find(|g| g.name == p.name)
            .and_then(|g| g.fit)
            .map_or(String::new(), |(h, _)| {
                format!(": H = {:.1} mm", 1000.0 * h)
            });
        all.extend(with_theory(
            k,
            sim_label(case, &format!("{}{measured}", probe_label(p))),
            &column,
            depth,
            format!(
                "linear theory, x = {x} m: H = {:.1} mm",
                1000.0 * theory.height()
            ),
            |t| theory.elevation(x, t),
        ));
    }
    let wavelength = report.wavelength.map_or(String::new(), |l| {
        format!(", wavelength {l:.3} m (theory {:.3})", theory.wavelength())
    });
    (!all.is_empty()).then(|| Figure {
        file: "waves.png".into(),
        chart: Chart {
            title: format!("Wave gauges, {}{wavelength}", case.name()),
            x_label: "t [s]".into(),
            y_label: format!("elevation y - d [mm]  (d = {depth} m)"),
            series: all,
            ..Chart::default()
        },
    })
}

/// `pressures.png`, and a `pressure_<name>.png` for each probe compared with simulations only.
fn pressures(case: &Case, series: &ProbeSeries) -> Vec<Figure> {
    let rho_g = case.spec.fluid.density
        * if case.gravity() > 0.0 {
            case.gravity()
        } else {
            G
        };
    // The form of the case's pressure data, if it has any; else a dam break's, else SI.
    let impact = case.references.iter().find_map(|d| match d.scaling {
        s @ Scaling::Impact { height, .. } => Some((s, height)),
        _ => None,
    });
    type Scale = Box<dyn Fn(f64, f64) -> (f64, f64)>;
    let (scale, title, x_label, y_label): (Scale, _, _, _) = if let Some((scaling, height)) = impact
    {
        (
            Box::new(move |t, p| scaling.nondimensional(t, p)),
            format!("Wall pressures, {} (H = {height} m)", case.name()),
            "T = t·sqrt(g/H)",
            "p/(rho g H)",
        )
    } else if case.linear_theory().is_none() {
        let l = case.dam_break_length();
        let t_scale = (2.0 * G / l).sqrt();
        (
            Box::new(move |t, p| (t * t_scale, p / (rho_g * l))),
            format!("Pressures, {} (L = {l} m)", case.name()),
            "T = t·sqrt(2g/L)",
            "p/(rho g L)",
        )
    } else {
        (
            Box::new(|t, p| (t, p)),
            format!("Pressures, {}", case.name()),
            "t [s]",
            "p [Pa]",
        )
    };
    let scale = &*scale;
    let chart = |title: String, series: Vec<Series>| Chart {
        title,
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        series,
        ..Chart::default()
    };
    let mut out = Vec::new();
    let all = with_data(case, series, Panel::Pressures, scale, |_, _| true);
    if !all.is_empty() {
        out.push(Figure {
            file: "pressures.png".into(),
            chart: chart(title.clone(), all),
        });
    }
    for (_, p, column) in probes_of(case, series, Panel::PressureAlone) {
        // Alone in its chart: the first line colour, the data's after it.
        let lines = probe_with_data(case, (0, p, column), 0, scale, |_, _| true);
        out.push(Figure {
            file: format!("pressure_{}.png", p.name),
            chart: chart(format!("{title}: {}", p.name), lines),
        });
    }
    out
}

/// The bodies' charts, in SI units against t with their datasets: `forces.png` (the force
/// probes), `body_motion.png` (surge and heave) and `body_roll.png` (roll).
fn bodies(case: &Case, series: &ProbeSeries) -> Vec<Figure> {
    let charts = [
        (
            Panel::Forces,
            "forces.png",
            "Loads of the water",
            "force [N/m], moment [N m/m]",
        ),
        (
            Panel::Displacements,
            "body_motion.png",
            "Body motion",
            "displacement [m]",
        ),
        (
            Panel::Velocities,
            "body_velocity.png",
            "Body velocity",
            "velocity [m/s]",
        ),
        (
            Panel::Roll,
            "body_roll.png",
            "Body roll",
            "roll [°], roll rate [°/s]",
        ),
    ];
    charts
        .into_iter()
        .filter_map(|(panel, file, what, y_label)| {
            let all = with_data(case, series, panel, |t, v| (t, v), |_, _| true);
            (!all.is_empty()).then(|| Figure {
                file: file.into(),
                chart: Chart {
                    title: format!("{what}, {}", case.name()),
                    x_label: "t [s]".into(),
                    y_label: y_label.into(),
                    series: all,
                    ..Chart::default()
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wave flume's gauges as linear theory says they read, to `until` seconds.
    fn theory_series(case: &Case, until: f64) -> ProbeSeries {
        let w = case.piston_waves().expect("the flume has a piston");
        let gauges: Vec<&ProbeSpec> = case.spec.probes.iter().collect();
        let times: Vec<f64> = (0..=(until / 0.01) as usize)
            .map(|i| i as f64 * 0.01)
            .collect();
        ProbeSeries {
            names: gauges.iter().map(|p| p.name.clone()).collect(),
            values: times
                .iter()
                .map(|&t| {
                    gauges
                        .iter()
                        .map(|p| w.depth + w.elevation(p.x.unwrap(), t))
                        .collect()
                })
                .collect(),
            times,
        }
    }

    #[test]
    fn the_backward_wave_speed_is_that_of_its_longest_run_left() {
        let case = Case::load(std::path::Path::new("cases/dam_break.toml")).unwrap();
        let w = case.spec.tank.width;
        // Standing against the wall, then a run left at 1 m/s over 0.3 m with a step back
        // smaller than W/50 in it, then wet all the way (0) and back at the wall.
        let mut front: Vec<(f64, f64)> = (0..10).map(|k| (0.01 * k as f64, 0.9 * w)).collect();
        front.extend((1..=30).map(|k| {
            let t = 0.09 + 0.01 * k as f64;
            let wobble = if k == 15 { 0.005 } else { 0.0 };
            (t, 0.9 * w - (t - 0.09) + wobble)
        }));
        front.extend([(0.41, 0.0), (0.42, 0.95 * w), (0.43, 0.95 * w)]);
        let b = measure_backward_wave(&case, &front).unwrap();
        assert!((b.speed + 1.0).abs() < 0.01, "{b:?}");
        // No step is faster than 2·sqrt(g·2L) = 3.4 m/s: no jump, the same speed.
        assert_eq!(b.jumps, 0);
        assert!((b.between_jumps.unwrap() + 1.0).abs() < 1e-9, "{b:?}");
        // A front that never travels an eighth of the tank has no speed.
        let still: Vec<(f64, f64)> = (0..10).map(|k| (0.01 * k as f64, 0.9 * w)).collect();
        assert_eq!(measure_backward_wave(&case, &still), None);
    }

    #[test]
    fn a_landing_jet_is_a_jump_apart_from_the_bore() {
        let case = Case::load(std::path::Path::new("cases/dam_break.toml")).unwrap();
        let w = case.spec.tank.width;
        // A bore at 0.5 m/s for 0.4 s, with the wet line thrown 0.1 m left in one 0.01 s
        // sample halfway (10 m/s, faster than any wave of a 0.292 m column).
        let mut front = vec![(0.0, 0.9 * w)];
        let mut x = 0.9 * w;
        for k in 1..=40 {
            x -= if k == 20 { 0.1 } else { 0.005 };
            front.push((0.01 * k as f64, x));
        }
        let b = measure_backward_wave(&case, &front).unwrap();
        assert_eq!(b.jumps, 1);
        assert!((b.jump_travel - 0.1).abs() < 1e-9, "{b:?}");
        assert!((b.between_jumps.unwrap() + 0.5).abs() < 1e-9, "{b:?}");
        // The line through everything is steeper than the bore.
        assert!(b.speed < -0.6, "{b:?}");
    }

    #[test]
    fn the_wave_report_reads_back_the_theory_it_is_given() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wave_flume.toml");
        let case = Case::load(&path).unwrap();
        let theory = case.piston_waves().unwrap();
        let report = wave_report(&case, &theory_series(&case, 8.0)).unwrap();
        assert_eq!(report.gauges.len(), 3);
        for g in &report.gauges {
            let (h, _) = g.fit.expect("the run covers every window");
            assert!(
                (h / theory.height() - 1.0).abs() < 1e-3,
                "{}: H = {h}",
                g.name
            );
            assert!(g.window.1 > g.window.0 + theory.period, "{g:?}");
        }
        let l = report.wavelength.unwrap();
        assert!((l / theory.wavelength() - 1.0).abs() < 1e-3, "L = {l}");
        // A run that stops before the windows has nothing to report, rather than a wrong fit.
        let short = wave_report(&case, &theory_series(&case, 3.0)).unwrap();
        assert!(short.gauges.iter().all(|g| g.fit.is_none()));
        let figures = figures(&case, &theory_series(&case, 8.0));
        assert!(figures.iter().any(|f| f.file == "waves.png"));
    }
}
