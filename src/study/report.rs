//! A study's numbers and its table: which probes are compared with what (the case's
//! experiments, or linear theory for a rectangular tank), in which units, the errors of every
//! run, the cost fit, and study.csv / study.md.

use super::bubbles::{self, BubbleRow, BubbleTarget};
use super::metrics::{
    FRONT_ALIGNED_AT, FrontMatch, Oscillation, band_distance, band_max_distance, first_crossing,
    fit_power_law, front_match, mean_offset, noise, observed_order, oscillation, peak_in,
    rms_difference, rms_to_points,
};
use super::{Outcome, Plan};
use crate::case::Case;
use crate::case::schema::{FrontFrom, ProbeKind};
use crate::probes::ProbeSeries;
use crate::theory::experiments::{Dataset, G, Scaling};
use std::fmt::Write as _;

/// The units a probe is compared in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Units {
    /// The dam-break papers' form: T = t·sqrt(2g/L) and value/L.
    Nondimensional { length: f64 },
    /// Elevation above the still level in mm, against t in seconds (linear sloshing theory).
    ElevationMm { depth: f64 },
    /// The impact papers' form: T = t·sqrt(g/H) and p/(ρ g H).
    Impact { height: f64, rho: f64 },
    /// Seconds and metres (or pascals).
    Si,
}

impl Units {
    /// (t, value) in SI to these units.
    pub fn apply(self, t: f64, v: f64) -> (f64, f64) {
        match self {
            Units::Nondimensional { length } => (t * (2.0 * G / length).sqrt(), v / length),
            Units::ElevationMm { depth } => (t, 1000.0 * (v - depth)),
            Units::Impact { height, rho } => Scaling::Impact { height, rho }.nondimensional(t, v),
            Units::Si => (t, v),
        }
    }

    pub fn time_label(self) -> &'static str {
        match self {
            Units::Nondimensional { .. } => "T = t·sqrt(2g/L)",
            Units::Impact { .. } => "T = t·sqrt(g/H)",
            _ => "t [s]",
        }
    }
}

/// A probe the study compares, with what and how.
#[derive(Clone, Debug)]
pub struct Target {
    pub probe: String,
    pub units: Units,
    /// Name of the compared quantity in `units`, for axes: "z/L" or "y1 - H [mm]".
    pub quantity: String,
    /// Its unit, for the table: "z/L", "mm" or "m".
    pub unit: String,
    /// Experimental datasets (label, points in `units`), cut to what the run can show.
    pub datasets: Vec<(String, Vec<(f64, f64)>)>,
    /// Other simulations' results for the probe (the case's numerical references), the same
    /// way: drawn beside the runs, not measured against.
    pub simulations: Vec<(String, Vec<(f64, f64)>)>,
    /// The probe's x, when it is compared with linear sloshing theory.
    pub theory_x: Option<f64>,
    /// The times (in `units`) over which runs are compared with each other: the data's range,
    /// the theory's validity, or the whole run.
    pub window: (f64, f64),
    /// How a larger value reads ("ahead of" for a front, "above" for a height).
    pub larger: &'static str,
    pub smaller: &'static str,
    /// Loads (pressure probes with data): the level whose first crossing is reported.
    pub rise_level: Option<f64>,
    /// Loads: the windows whose peaks are reported.
    pub peak_windows: Vec<(f64, f64)>,
    /// Loads: the window and the moving mean's span of the noise reported ([`noise`]).
    pub noise: Option<((f64, f64), f64)>,
    /// A surge front with data in the dam-break form: the front position Z at which each run
    /// is aligned in time with each dataset ([`FRONT_ALIGNED_AT`]), for the comparisons that
    /// leave out the experiments' unknown time origin ([`FrontMatch`]).
    pub aligned_at: Option<f64>,
    /// A body's motion with data: compared by its amplitude, period and drift rate
    /// ([`Oscillation`]), which leave out the data's zero and time origin.
    pub oscillates: bool,
}

/// What the case's probes are compared with: each probe that has experimental data; else, in a
/// tank where linear theory applies, each surface probe; else (nothing to compare with) each
/// front and surface probe, between runs only.
pub fn targets(case: &Case, until: f64) -> Vec<Target> {
    let s = &case.spec;
    let mut out = Vec::new();
    for p in &s.probes {
        let refs: Vec<_> = case
            .references
            .iter()
            .filter(|r| r.probe == p.name && !r.numerical)
            .collect();
        let Some(first) = refs.first() else {
            continue;
        };
        let units = match first.scaling {
            Scaling::DamBreak { a } => Units::Nondimensional { length: a },
            Scaling::Impact { height, rho } => Units::Impact { height, rho },
            Scaling::Si => Units::Si,
        };
        // Data beyond the probe's line (a longer channel than this tank) or the run's end
        // cannot be compared.
        let reach = match p.kind {
            ProbeKind::Front => s.tank.width,
            ProbeKind::Surface => s.tank.height,
            _ => f64::INFINITY,
        };
        let shown = |d: &Dataset| {
            let pts = d
                .si_points()
                .into_iter()
                .filter(|&(t, v)| t <= until * (1.0 + 1e-9) && v <= reach * (1.0 + 1e-9))
                .map(|(t, v)| units.apply(t, v))
                .collect();
            (d.label.clone(), pts)
        };
        let datasets: Vec<(String, Vec<(f64, f64)>)> = refs.iter().map(|d| shown(d)).collect();
        let simulations = case
            .references
            .iter()
            .filter(|r| r.probe == p.name && r.numerical)
            .map(shown)
            .collect();
        let times = datasets.iter().flat_map(|d| d.1.iter().map(|p| p.0));
        let window = times.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
        let symbol = match p.kind {
            ProbeKind::Front => "z".to_string(),
            ProbeKind::Surface => "h".to_string(),
            _ => p.name.clone(),
        };
        let (quantity, unit) = match units {
            Units::Nondimensional { .. } => (format!("{symbol}/L"), format!("{symbol}/L")),
            Units::Impact { .. } => (format!("{symbol}/(ρgH)"), "ρgH".to_string()),
            _ if p.kind == ProbeKind::Pressure => (format!("{} [Pa]", p.name), "Pa".to_string()),
            _ if p.kind == ProbeKind::Motion && p.component.as_deref() == Some("roll") => {
                (format!("{} [°]", p.name), "°".to_string())
            }
            _ => (format!("{} [m]", p.name), "m".to_string()),
        };
        let surge_front = p.kind == ProbeKind::Front && p.from != Some(FrontFrom::Right);
        let aligned_at = (surge_front && matches!(units, Units::Nondimensional { .. }))
            .then_some(FRONT_ALIGNED_AT);
        let oscillates = p.kind == ProbeKind::Motion;
        out.push(Target {
            oscillates,
            probe: p.name.clone(),
            units,
            quantity,
            unit,
            datasets,
            simulations,
            theory_x: None,
            aligned_at,
            window,
            larger: if p.kind == ProbeKind::Front {
                "ahead of"
            } else {
                "above"
            },
            smaller: if p.kind == ProbeKind::Front {
                "behind"
            } else {
                "below"
            },
            rise_level: s
                .study
                .as_ref()
                .and_then(|st| st.load_rise)
                .filter(|_| p.kind == ProbeKind::Pressure),
            peak_windows: s
                .study
                .as_ref()
                .filter(|_| p.kind == ProbeKind::Pressure)
                .map_or(Vec::new(), |st| {
                    st.load_peak.0.iter().map(|&[a, b]| (a, b)).collect()
                }),
            noise: s
                .study
                .as_ref()
                .filter(|_| p.kind == ProbeKind::Pressure)
                .and_then(|st| {
                    let [a, b] = st.noise_window?;
                    Some(((a, b), st.noise_mean_over.unwrap_or(0.1)))
                }),
        });
    }
    if !out.is_empty() {
        return out;
    }
    let theory = case.linear_theory();
    let theory_end = s
        .study
        .as_ref()
        .and_then(|st| st.theory_end)
        .unwrap_or(until)
        .min(until);
    for p in &s.probes {
        let (ProbeKind::Surface, Some(x)) = (p.kind, p.x) else {
            continue;
        };
        if let Some(th) = &theory {
            out.push(Target {
                probe: p.name.clone(),
                units: Units::ElevationMm { depth: th.depth },
                quantity: format!("{} - H [mm]", p.name),
                unit: "mm".into(),
                datasets: Vec::new(),
                simulations: Vec::new(),
                theory_x: Some(x),
                aligned_at: None,
                window: (0.0, theory_end),
                larger: "above",
                smaller: "below",
                rise_level: None,
                noise: None,
                peak_windows: Vec::new(),
                oscillates: false,
            });
        }
    }
    if !out.is_empty() {
        return out;
    }
    // A body's motion is what a study of bodies is about: its probes first, and alone if any.
    let bodies = s.probes.iter().any(|p| p.kind == ProbeKind::Motion);
    for p in &s.probes {
        let wanted = if bodies {
            p.kind == ProbeKind::Motion
        } else {
            matches!(p.kind, ProbeKind::Front | ProbeKind::Surface)
        };
        if wanted {
            let unit = if p.component.as_deref() == Some("roll") {
                "°"
            } else {
                "m"
            };
            out.push(Target {
                probe: p.name.clone(),
                units: Units::Si,
                quantity: format!("{} [{unit}]", p.name),
                unit: unit.into(),
                datasets: Vec::new(),
                simulations: Vec::new(),
                theory_x: None,
                aligned_at: None,
                window: (0.0, until),
                larger: "above",
                smaller: "below",
                rise_level: None,
                noise: None,
                peak_windows: Vec::new(),
                oscillates: false,
            });
        }
    }
    out
}

impl Target {
    /// The run's probe series in this target's units.
    pub fn series(&self, series: &ProbeSeries) -> Vec<(f64, f64)> {
        series
            .column(&self.probe)
            .unwrap_or_default()
            .into_iter()
            .map(|(t, v)| self.units.apply(t, v))
            .collect()
    }

    /// Linear theory at the run's sample times up to the window's end, in this target's units.
    pub fn theory(&self, case: &Case, series: &ProbeSeries) -> Option<Vec<(f64, f64)>> {
        let (x, theory) = (self.theory_x?, case.linear_theory()?);
        Some(
            series
                .times
                .iter()
                .filter(|&&t| t <= self.window.1 + 1e-12)
                .map(|&t| (t, 1000.0 * theory.elevation(x, t)))
                .collect(),
        )
    }
}

/// The errors of one run for one target (None: not applicable or nothing to compare).
#[derive(Clone, Debug, Default)]
pub struct Errors {
    /// RMS distance to each dataset of the target.
    pub data: Vec<Option<f64>>,
    /// RMS distance to each of the target's other simulations (numerical references).
    pub simulations: Vec<Option<f64>>,
    /// Mean signed difference to each dataset.
    pub offset: Vec<Option<f64>>,
    /// RMS distance to the band of the datasets (with two or more datasets).
    pub band: Option<f64>,
    /// The largest of those distances.
    pub band_max: Option<f64>,
    /// RMS difference to linear theory over the window.
    pub theory: Option<f64>,
    /// RMS difference to the study's reference run (the finest; for `--vary`, the first).
    pub to_reference: Option<f64>,
    /// Observed order of convergence from this run's and the previous run's `to_reference`.
    pub order: Option<f64>,
    /// Loads: when the probe first reaches the target's `rise_level`.
    pub rise: Option<f64>,
    /// Loads: the (time, value) of its peak in each of the target's `peak_windows`.
    pub peaks: Vec<Option<(f64, f64)>>,
    /// Loads: its noise over the target's noise window.
    pub noise: Option<f64>,
    /// A surge front: against each dataset, its speed ratio, the delay at the target's
    /// `aligned_at` and the largest distance after it (empty for other targets).
    pub fronts: Vec<FrontMatch>,
    /// A body's motion: (this run's, the dataset's) [`Oscillation`] over each dataset's time
    /// range (empty for other targets).
    pub motions: Vec<Option<(Oscillation, Oscillation)>>,
}

impl Errors {
    /// One number for "how far from the reference" (data or theory): the mean over datasets.
    pub fn primary(&self) -> Option<f64> {
        if let Some(t) = self.theory {
            return Some(t);
        }
        let d: Vec<f64> = self.data.iter().flatten().copied().collect();
        (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
    }

    /// The largest distance after alignment, as one number: the mean over the datasets that
    /// have one.
    pub fn aligned_mean(&self) -> Option<f64> {
        let d: Vec<f64> = self.fronts.iter().filter_map(|f| f.aligned_max).collect();
        (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
    }
}

/// A power law fitted to the runs' cost.
#[derive(Clone, Copy, Debug)]
pub struct CostFit {
    /// wall time ∝ N^p, N = fluid particles.
    pub p: f64,
    /// steps ∝ N^q; the time per step then goes like N^(p − q).
    pub q_steps: f64,
    /// CPU time ∝ N^p_cpu, where every run measured its CPU time.
    pub p_cpu: Option<f64>,
    pub runs: usize,
}

/// The study's numbers.
pub struct Analysis<'a> {
    pub plan: &'a Plan,
    pub outcome: &'a Outcome,
    pub targets: Vec<Target>,
    /// errors[record][target].
    pub errors: Vec<Vec<Errors>>,
    /// The record the others are compared with (self-convergence).
    pub reference: Option<usize>,
    pub cost: Option<CostFit>,
    /// The case's bubble probes, and bubble_rows[record][probe] their figures.
    pub bubbles: Vec<BubbleTarget>,
    pub bubble_rows: Vec<Vec<BubbleRow>>,
}

pub fn analyse<'a>(plan: &'a Plan, outcome: &'a Outcome) -> Analysis<'a> {
    let targets = targets(&plan.case, plan.until);
    let records = &outcome.records;
    // Self-convergence against the finest run; a knob study has no finest: its first value
    // is the baseline.
    let reference = match plan.varied {
        Some(_) => (!records.is_empty()).then_some(0),
        None => (0..records.len()).min_by(|&a, &b| {
            let dx = |k: usize| plan.runs[records[k].run].case.dx();
            dx(a).total_cmp(&dx(b))
        }),
    };
    let mut errors: Vec<Vec<Errors>> = records
        .iter()
        .map(|rec| {
            let case = &plan.runs[rec.run].case;
            targets
                .iter()
                .map(|target| {
                    let sim = target.series(&rec.series);
                    let sets: Vec<&[(f64, f64)]> =
                        target.datasets.iter().map(|d| d.1.as_slice()).collect();
                    let to_reference = reference.and_then(|r| {
                        let other = target.series(&records[r].series);
                        rms_difference(&sim, &other, target.window)
                    });
                    Errors {
                        data: sets.iter().map(|d| rms_to_points(&sim, d)).collect(),
                        simulations: target
                            .simulations
                            .iter()
                            .map(|d| rms_to_points(&sim, &d.1))
                            .collect(),
                        offset: sets.iter().map(|d| mean_offset(&sim, d)).collect(),
                        band: (sets.len() >= 2)
                            .then(|| band_distance(&sim, &sets))
                            .flatten(),
                        band_max: (sets.len() >= 2)
                            .then(|| band_max_distance(&sim, &sets))
                            .flatten(),
                        theory: target
                            .theory(case, &rec.series)
                            .and_then(|th| rms_difference(&sim, &th, target.window)),
                        to_reference,
                        order: None,
                        rise: target.rise_level.and_then(|l| first_crossing(&sim, l)),
                        peaks: target
                            .peak_windows
                            .iter()
                            .map(|&w| peak_in(&sim, w))
                            .collect(),
                        noise: target.noise.and_then(|(w, span)| noise(&sim, w, span)),
                        fronts: target.aligned_at.map_or(Vec::new(), |z| {
                            sets.iter().map(|d| front_match(&sim, d, z)).collect()
                        }),
                        motions: if target.oscillates {
                            sets.iter().map(|d| motion_match(&sim, d)).collect()
                        } else {
                            Vec::new()
                        },
                    }
                })
                .collect()
        })
        .collect();
    if plan.varied.is_none() {
        let dx = |k: usize| plan.runs[records[k].run].case.dx();
        for k in 1..records.len() {
            let (before, after) = errors.split_at_mut(k);
            for (prev, this) in before[k - 1].iter().zip(after[0].iter_mut()) {
                if let (Some(e1), Some(e2)) = (prev.to_reference, this.to_reference) {
                    this.order = observed_order(e1, dx(k - 1), e2, dx(k));
                }
            }
        }
    }
    let cost = match plan.varied {
        Some(_) => None,
        None => {
            let pts = |f: &dyn Fn(&crate::output::RunSummary) -> (f64, f64)| -> Vec<(f64, f64)> {
                records.iter().map(|r| f(&r.summary)).collect()
            };
            let fluid = |s: &crate::output::RunSummary| s.fluid_particles as f64;
            let p = fit_power_law(&pts(&|s| (fluid(s), s.wall_seconds)));
            let q = fit_power_law(&pts(&|s| (fluid(s), s.steps as f64)));
            let cpu: Option<Vec<(f64, f64)>> = records
                .iter()
                .map(|r| Some((fluid(&r.summary), r.summary.cpu_seconds?)))
                .collect();
            let p_cpu = cpu.and_then(|c| fit_power_law(&c)).map(|f| f.0);
            match (p, q) {
                (Some(p), Some(q)) => Some(CostFit {
                    p: p.0,
                    q_steps: q.0,
                    p_cpu,
                    runs: records.len(),
                }),
                _ => None,
            }
        }
    };
    let bubbles = bubbles::targets(&plan.case);
    let bubble_rows = records
        .iter()
        .map(|rec| bubbles.iter().map(|b| b.measure(&rec.series)).collect())
        .collect();
    Analysis {
        plan,
        outcome,
        targets,
        errors,
        reference,
        cost,
        bubbles,
        bubble_rows,
    }
}

/// A table cell.
enum Cell {
    Text(String),
    Int(u64),
    /// A number shown in study.md with this many significant digits.
    Num(Option<f64>, usize),
    /// A number shown as given (a dx from the command line or the case file).
    Exact(f64),
}

/// The starts of the aligned-front columns' names in study.csv (speed ratio, delay, largest
/// distance after alignment): study.md gives them a table of their own.
const ALIGNED_COLUMNS: [&str; 3] = ["speed_ratio_", "delay_", "aligned_max_"];

/// A body's motion against data, per dataset: in the CSV, and in a markdown table of its own.
const MOTION_COLUMNS: [&str; 3] = ["amplitude_error_", "period_error_", "drift_error_"];

fn is_aligned_column(csv: &str) -> bool {
    ALIGNED_COLUMNS.iter().any(|p| csv.starts_with(p))
        || MOTION_COLUMNS.iter().any(|p| csv.starts_with(p))
}

/// [`Oscillation`]s of a run and of a dataset over the dataset's time range (cut at the run's
/// end); None where either has under two whole cycles there. A drift counts only where the
/// data's carries the body further than its amplitude over the window (a surge in waves, not a
/// heave or a roll, whose slight trends would give meaningless relative errors): else it is
/// NaN in both, and reads "—".
fn motion_match(sim: &[(f64, f64)], data: &[(f64, f64)]) -> Option<(Oscillation, Oscillation)> {
    let end = sim.last()?.0.min(data.last()?.0);
    let window = (data.first()?.0, end);
    let (mut run, mut measured) = (oscillation(sim, window)?, oscillation(data, window)?);
    if measured.drift.abs() * (window.1 - window.0) <= measured.amplitude {
        (run.drift, measured.drift) = (f64::NAN, f64::NAN);
    }
    Some((run, measured))
}

/// How far a run's value is from the data's, relative to the data's [%].
fn relative_error(run: f64, data: f64) -> f64 {
    100.0 * (run / data - 1.0)
}

struct Column {
    csv: String,
    md: String,
    cells: Vec<Cell>,
}

/// `Koshizuka & Oka (1996), digitisation b` → `koshizuka_oka_1996_digitisation_b`.
fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    out.trim_end_matches('_').to_string()
}

/// `v` with `digits` significant digits, without exponent for ordinary magnitudes.
pub fn significant(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{v:.*e}", digits.saturating_sub(1));
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

impl Analysis<'_> {
    fn reference_name(&self) -> String {
        match self.reference {
            Some(r) => {
                let run = &self.plan.runs[self.outcome.records[r].run];
                match self.plan.varied {
                    Some(_) => run.label.clone(),
                    None => format!("the finest run (dx = {})", run.case.dx()),
                }
            }
            None => "no run".into(),
        }
    }

    fn columns(&self) -> Vec<Column> {
        let recs = &self.outcome.records;
        let runs = |r: &super::Record| &self.plan.runs[r.run];
        let mut cols = Vec::new();
        let mut col = |csv: &str, md: &str, cells: Vec<Cell>| {
            cols.push(Column {
                csv: csv.into(),
                md: md.into(),
                cells,
            })
        };
        col(
            "run",
            "run",
            recs.iter()
                .map(|r| Cell::Text(runs(r).label.clone()))
                .collect(),
        );
        col(
            "dx",
            "dx [m]",
            recs.iter()
                .map(|r| Cell::Exact(runs(r).case.dx()))
                .collect(),
        );
        col(
            "h_over_dx",
            "h/dx",
            recs.iter()
                .map(|r| Cell::Exact(runs(r).case.spec.resolution.h_over_dx))
                .collect(),
        );
        col(
            "kernel",
            "kernel",
            recs.iter()
                .map(|r| Cell::Text(runs(r).case.spec.resolution.kernel.name().into()))
                .collect(),
        );
        col(
            "cfl",
            "CFL",
            recs.iter()
                .map(|r| Cell::Exact(runs(r).case.spec.time.cfl))
                .collect(),
        );
        col(
            "fluid_particles",
            "fluid particles",
            recs.iter()
                .map(|r| Cell::Int(r.summary.fluid_particles as u64))
                .collect(),
        );
        if recs.iter().any(|r| r.summary.air_particles > 0) {
            col(
                "air_particles",
                "air particles",
                recs.iter()
                    .map(|r| Cell::Int(r.summary.air_particles as u64))
                    .collect(),
            );
        }
        col(
            "wall_particles",
            "wall particles",
            recs.iter()
                .map(|r| Cell::Int(r.summary.wall_particles as u64))
                .collect(),
        );
        col(
            "steps",
            "steps",
            recs.iter().map(|r| Cell::Int(r.summary.steps)).collect(),
        );
        col(
            "wall_seconds",
            "wall-clock [s]",
            recs.iter()
                .map(|r| Cell::Num(Some(r.summary.wall_seconds), 3))
                .collect(),
        );
        col(
            "cpu_seconds",
            "CPU [s]",
            recs.iter()
                .map(|r| Cell::Num(r.summary.cpu_seconds, 3))
                .collect(),
        );
        col(
            "particle_steps_per_second",
            "particle-steps/s",
            recs.iter()
                .map(|r| Cell::Num(Some(r.summary.particle_steps_per_second), 3))
                .collect(),
        );
        for (t, target) in self.targets.iter().enumerate() {
            let q = &target.unit;
            let err = |f: &dyn Fn(&Errors) -> Option<f64>, digits| -> Vec<Cell> {
                self.errors
                    .iter()
                    .map(|e| Cell::Num(f(&e[t]), digits))
                    .collect()
            };
            // Several probes with data (P1, P2): say which probe a column is about.
            let whose = if self.targets.len() > 1 {
                format!("{} ", target.probe)
            } else {
                String::new()
            };
            for (d, (label, _)) in target.datasets.iter().enumerate() {
                col(
                    &format!("rms_{}_{}", target.probe, slug(label)),
                    &format!("{whose}RMS to {label} [{q}]"),
                    err(&|e| e.data[d], 3),
                );
            }
            for (d, (label, _)) in target.simulations.iter().enumerate() {
                col(
                    &format!("rms_{}_{}", target.probe, slug(label)),
                    &format!("{whose}RMS to {label} (simulation) [{q}]"),
                    err(&|e| e.simulations[d], 3),
                );
            }
            if target.datasets.len() >= 2 {
                col(
                    &format!("band_distance_{}", target.probe),
                    &format!("distance to the data band [{q}]"),
                    err(&|e| e.band, 3),
                );
                col(
                    &format!("band_max_distance_{}", target.probe),
                    &format!("largest distance to the data band [{q}]"),
                    err(&|e| e.band_max, 3),
                );
            }
            if let Some(z) = target.aligned_at {
                for (d, (label, _)) in target.datasets.iter().enumerate() {
                    let f = |e: &Errors| e.fronts.get(d).copied().unwrap_or_default();
                    let s = slug(label);
                    let p = &target.probe;
                    col(
                        &format!("{}{p}_{s}", ALIGNED_COLUMNS[0]),
                        &format!("{whose}speed ratio to {label}"),
                        err(&|e| f(e).speed_ratio, 3),
                    );
                    col(
                        &format!("{}{p}_{s}", ALIGNED_COLUMNS[1]),
                        &format!("{whose}delay ΔT at Z = {z} to {label}"),
                        err(&|e| f(e).delay, 3),
                    );
                    col(
                        &format!("{}{p}_{s}", ALIGNED_COLUMNS[2]),
                        &format!("{whose}aligned: largest distance to {label} [{q}]"),
                        err(&|e| f(e).aligned_max, 3),
                    );
                }
            }
            if target.oscillates {
                for (d, (label, _)) in target.datasets.iter().enumerate() {
                    let m = |e: &Errors| e.motions.get(d).copied().flatten();
                    let s = slug(label);
                    let p = &target.probe;
                    type Part = fn(&Oscillation) -> f64;
                    let parts: [(&str, Part); 3] = [
                        ("amplitude", |o| o.amplitude),
                        ("period", |o| o.period),
                        ("drift rate", |o| o.drift),
                    ];
                    for (k, (what, part)) in parts.into_iter().enumerate() {
                        col(
                            &format!("{}{p}_{s}", MOTION_COLUMNS[k]),
                            &format!("{whose}{what} error to {label} [%]"),
                            err(
                                &|e| {
                                    m(e).map(|(r, d)| relative_error(part(&r), part(&d)))
                                        .filter(|v| v.is_finite())
                                },
                                3,
                            ),
                        );
                    }
                }
            }
            if let Some(level) = target.rise_level {
                col(
                    &format!("rise_{}", target.probe),
                    &format!("{} first above {level} (T)", target.probe),
                    err(&|e| e.rise, 3),
                );
            }
            // One window keeps the plain names; several are numbered in time order of the file.
            let many = target.peak_windows.len() > 1;
            for (k, &(a, b)) in target.peak_windows.iter().enumerate() {
                let n = if many {
                    (k + 1).to_string()
                } else {
                    String::new()
                };
                col(
                    &format!("peak{n}_{}", target.probe),
                    &format!("{} peak in T {a}-{b} [{q}]", target.probe),
                    err(&|e| e.peaks[k].map(|p| p.1), 3),
                );
                col(
                    &format!("peak{n}_time_{}", target.probe),
                    &format!("{} peak in T {a}-{b} at (T)", target.probe),
                    err(&|e| e.peaks[k].map(|p| p.0), 3),
                );
            }
            if let Some(((a, b), _)) = target.noise {
                col(
                    &format!("noise_{}", target.probe),
                    &format!("{} noise in T {a}-{b} [{q}]", target.probe),
                    err(&|e| e.noise, 3),
                );
            }
            if target.theory_x.is_some() {
                col(
                    &format!("rms_{}_linear_theory", target.probe),
                    &format!("{} RMS to linear theory [mm]", target.probe),
                    err(&|e| e.theory, 3),
                );
            }
            let what = match self.plan.varied {
                Some(_) => "first",
                None => "finest",
            };
            col(
                &format!("diff_to_{what}_{}", target.probe),
                &format!("{} vs {what} [{q}]", target.probe),
                err(&|e| e.to_reference, 3),
            );
            if self.plan.varied.is_none() {
                col(
                    &format!("order_{}", target.probe),
                    &format!("{} order", target.probe),
                    err(&|e| e.order, 2),
                );
            }
        }
        for (b, bubble) in self.bubbles.iter().enumerate() {
            let cells = |f: &dyn Fn(&BubbleRow) -> Option<f64>| -> Vec<Cell> {
                self.bubble_rows
                    .iter()
                    .map(|r| Cell::Num(f(&r[b]), 3))
                    .collect()
            };
            let p = &bubble.probe;
            if let Some(t) = bubble.at {
                col(
                    &format!("{p}_at_{t}_s"),
                    &format!("{p} at t = {t} s [A/L²]"),
                    cells(&|r| r.at),
                );
            }
            col(
                &format!("{p}_largest"),
                &format!("largest {p} [A/L²]"),
                cells(&|r| r.largest.map(|l| l.1)),
            );
            col(
                &format!("{p}_largest_time"),
                &format!("largest {p} at t [s]"),
                cells(&|r| r.largest.map(|l| l.0)),
            );
        }
        col(
            "reused",
            "computed",
            recs.iter()
                .map(|r| Cell::Text(if r.reused { "reused" } else { "now" }.into()))
                .collect(),
        );
        col(
            "failure",
            "health",
            recs.iter()
                .map(|r| Cell::Text(r.summary.failure.clone().unwrap_or_else(|| "ok".into())))
                .collect(),
        );
        cols
    }

    /// study.csv: one row per finished run, numbers at full precision, empty where undefined.
    pub fn csv(&self) -> String {
        let cols = self.columns();
        let quote = |s: &str| {
            if s.contains([',', '"', '\n']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let mut out = cols
            .iter()
            .map(|c| c.csv.clone())
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        for k in 0..self.outcome.records.len() {
            let row: Vec<String> = cols
                .iter()
                .map(|c| match &c.cells[k] {
                    Cell::Text(s) => quote(s),
                    Cell::Int(n) => n.to_string(),
                    Cell::Num(v, _) => v.map_or(String::new(), |v| v.to_string()),
                    Cell::Exact(v) => v.to_string(),
                })
                .collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    /// The markdown table: only the columns that say something for this study (the knob's
    /// columns only when varied, the health column only when a run failed); the aligned-front
    /// columns go to [`Self::markdown_alignment_table`].
    pub fn markdown_table(&self) -> String {
        let recs = &self.outcome.records;
        use super::Knob;
        let varied = self.plan.varied;
        self.table(&|name: &str| match name {
            "run" => varied.is_some(),
            "h_over_dx" => matches!(varied, Some(Knob::Kernel | Knob::HOverDx)),
            "kernel" => matches!(varied, Some(Knob::Kernel)),
            "cfl" => matches!(varied, Some(Knob::Cfl)),
            "failure" => recs.iter().any(|r| r.summary.failure.is_some()),
            n => !is_aligned_column(n),
        })
    }

    /// The surge front judged without the experiments' time origin: one row per run and
    /// dataset, its speed ratio, delay and largest distance after alignment, with the run's
    /// distance to the data band (which includes the origin) on its first row. None without
    /// such a front.
    pub fn markdown_alignment_table(&self) -> Option<String> {
        let recs = &self.outcome.records;
        let mut out = String::new();
        for (t, target) in self.targets.iter().enumerate() {
            let Some(z) = target.aligned_at else {
                continue;
            };
            let q = &target.unit;
            let whose = if self.targets.len() > 1 {
                format!("{} ", target.probe)
            } else {
                String::new()
            };
            let run_head = match self.plan.varied {
                Some(_) => "run",
                None => "dx [m]",
            };
            writeln!(
                out,
                "| {run_head} | {whose}dataset | speed ratio | delay ΔT at Z = {z} | aligned: \
                 largest distance [{q}] | distance to the data band [{q}] |\n\
                 |---|---|---|---|---|---|"
            )
            .unwrap();
            let num = |v: Option<f64>| v.map_or("—".into(), |v| significant(v, 3));
            for (k, rec) in recs.iter().enumerate() {
                let run = &self.plan.runs[rec.run];
                let name = match self.plan.varied {
                    Some(_) => run.label.replace('|', "\\|"),
                    None => run.case.dx().to_string(),
                };
                let e = &self.errors[k][t];
                for (d, (label, _)) in target.datasets.iter().enumerate() {
                    let f = e.fronts.get(d).copied().unwrap_or_default();
                    let (first, band) = match d {
                        0 => (name.as_str(), num(e.band)),
                        _ => ("", String::new()),
                    };
                    writeln!(
                        out,
                        "| {first} | {label} | {} | {} | {} | {band} |",
                        num(f.speed_ratio),
                        num(f.delay),
                        num(f.aligned_max)
                    )
                    .unwrap();
                }
            }
        }
        (!out.is_empty()).then_some(out)
    }

    /// A body's motion against each dataset: one row per run, probe and dataset, with the
    /// run's and the data's amplitude, period and drift rate and the relative errors. None
    /// without such a motion.
    pub fn markdown_motion_table(&self) -> Option<String> {
        let recs = &self.outcome.records;
        let run_head = match self.plan.varied {
            Some(_) => "run",
            None => "dx [m]",
        };
        let mut out = String::new();
        let num = |v: f64| significant(v, 3);
        let pct = |r: f64, d: f64| format!("{:+.1}%", relative_error(r, d));
        for (t, target) in self.targets.iter().enumerate() {
            if !target.oscillates {
                continue;
            }
            if out.is_empty() {
                writeln!(
                    out,
                    "| {run_head} | probe | dataset | amplitude: run, data (error) | period [s] | \
                     drift rate [unit/s] |\n|---|---|---|---|---|---|"
                )
                .unwrap();
            }
            for (k, rec) in recs.iter().enumerate() {
                let run = &self.plan.runs[rec.run];
                let name = match self.plan.varied {
                    Some(_) => run.label.replace('|', "\\|"),
                    None => run.case.dx().to_string(),
                };
                for (d, (label, _)) in target.datasets.iter().enumerate() {
                    let cells = match self.errors[k][t].motions.get(d).copied().flatten() {
                        Some((r, x)) => [
                            (r.amplitude, x.amplitude),
                            (r.period, x.period),
                            (r.drift, x.drift),
                        ]
                        .map(|(r, x)| match x.is_nan() {
                            true => "—".to_string(),
                            false => format!("{}, {} ({})", num(r), num(x), pct(r, x)),
                        }),
                        None => ["—".to_string(), "—".into(), "—".into()],
                    };
                    writeln!(
                        out,
                        "| {name} | {} [{}] | {label} | {} | {} | {} |",
                        target.probe, target.unit, cells[0], cells[1], cells[2]
                    )
                    .unwrap();
                }
            }
        }
        (!out.is_empty()).then_some(out)
    }

    fn table(&self, shown: &dyn Fn(&str) -> bool) -> String {
        let cols = self.columns();
        let recs = &self.outcome.records;
        let cols: Vec<&Column> = cols.iter().filter(|c| shown(&c.csv)).collect();
        let mut out = String::new();
        let header: Vec<&str> = cols.iter().map(|c| c.md.as_str()).collect();
        writeln!(out, "| {} |", header.join(" | ")).unwrap();
        writeln!(out, "|{}", "---|".repeat(cols.len())).unwrap();
        for k in 0..recs.len() {
            let row: Vec<String> = cols
                .iter()
                .map(|c| match &c.cells[k] {
                    Cell::Text(s) => s.replace('|', "\\|"),
                    Cell::Int(n) => n.to_string(),
                    Cell::Num(None, _) => "—".into(),
                    Cell::Num(Some(v), d) if c.csv == "particle_steps_per_second" => {
                        format!("{} M", significant(v / 1e6, *d))
                    }
                    Cell::Num(Some(v), d) => significant(*v, *d),
                    Cell::Exact(v) => v.to_string(),
                })
                .collect();
            writeln!(out, "| {} |", row.join(" | ")).unwrap();
        }
        out
    }

    /// The cost model in one sentence, or why there is none.
    pub fn cost_sentence(&self) -> String {
        let dims = self.plan.runs.first().map_or(2, |r| r.case.spec.dimensions);
        // N ∝ dx^-d and the steps ∝ 1/dx (acoustic CFL): steps ∝ N^(1/d), time ∝ N^(1 + 1/d).
        let steps = 1.0 / dims as f64;
        match self.cost {
            Some(c) => format!(
                "wall time ∝ N^{:.2} (least squares on log–log axes over {} runs, N = fluid \
                 particles). Expected ≈ {:.2} in {dims}D: the number of steps ∝ 1/dx ∝ N^{:.2} \
                 (measured: N^{:.2}) and the work per step ∝ N (measured: time per step \
                 ∝ N^{:.2}).{}",
                c.p,
                c.runs,
                1.0 + steps,
                steps,
                c.q_steps,
                c.p - c.q_steps,
                c.p_cpu.map_or(String::new(), |p| format!(
                    " CPU time (all threads) ∝ N^{p:.2}: on a shared machine a run that waits \
                     for a core adds wall time but not CPU time."
                )),
            ),
            None => match self.plan.varied {
                Some(_) => "no cost fit: every run has the same dx.".into(),
                None => "no cost fit: it needs two runs with different particle counts.".into(),
            },
        }
    }

    /// The closing note: what the numbers show, said from the numbers.
    fn findings(&self) -> Vec<String> {
        let recs = &self.outcome.records;
        let mut out = Vec::new();
        if recs.len() < 2 {
            out.push("Too few runs finished to compare.".into());
            return out;
        }
        let name = |k: usize| self.plan.runs[recs[k].run].label.clone();
        let trend = |values: &[(usize, f64)], what: &str, unit: &str| -> String {
            let list: Vec<String> = values
                .iter()
                .map(|&(k, v)| format!("{} at {}", significant(v, 3), name(k)))
                .collect();
            let falls = values.windows(2).all(|w| w[1].1 < w[0].1);
            let grows = values.windows(2).all(|w| w[1].1 > w[0].1);
            let verdict = if self.plan.varied.is_some() {
                let best = values
                    .iter()
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .expect("non-empty");
                format!("smallest with {}", name(best.0))
            } else if falls {
                "it falls at every refinement".to_string()
            } else if grows {
                "it grows at every refinement".to_string()
            } else {
                let best = values
                    .iter()
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .expect("non-empty");
                format!(
                    "it does not fall steadily with dx: smallest at {}",
                    name(best.0)
                )
            };
            format!("{what} [{unit}]: {}; {verdict}.", list.join(", "))
        };
        for (t, target) in self.targets.iter().enumerate() {
            let series = |f: &dyn Fn(&Errors) -> Option<f64>| -> Vec<(usize, f64)> {
                (0..recs.len())
                    .filter_map(|k| f(&self.errors[k][t]).map(|v| (k, v)))
                    .collect()
            };
            let q = &target.unit;
            let primary = series(&|e| e.primary());
            if primary.len() >= 2 {
                let what = if target.theory_x.is_some() {
                    format!("{}: RMS difference to linear theory", target.probe)
                } else {
                    format!(
                        "{}: RMS distance to the data (mean over {} datasets)",
                        target.probe,
                        target.datasets.len()
                    )
                };
                out.push(trend(&primary, &what, q));
            }
            for (d, (label, _)) in target.simulations.iter().enumerate() {
                let to_sim = series(&|e| e.simulations[d]);
                if to_sim.len() >= 2 {
                    let what = format!("{}: RMS distance to {label} (simulation)", target.probe);
                    out.push(trend(&to_sim, &what, q));
                }
            }
            let band = series(&|e| e.band);
            if band.len() >= 2 {
                out.push(trend(
                    &band,
                    &format!("{}: distance to the band of the data", target.probe),
                    q,
                ));
            }
            if let Some(z) = target.aligned_at {
                let aligned = series(&|e| e.aligned_mean());
                if aligned.len() >= 2 {
                    out.push(trend(
                        &aligned,
                        &format!(
                            "{}: largest distance after alignment at Z = {z} (mean over {} \
                             datasets)",
                            target.probe,
                            target.datasets.len()
                        ),
                        q,
                    ));
                }
                if let Some(r) = self.reference {
                    out.extend(self.alignment_finding(target, &self.errors[r][t], &name(r)));
                }
            }
            let conv = series(&|e| e.to_reference.filter(|&v| v > 0.0));
            if conv.len() >= 2 {
                out.push(trend(
                    &conv,
                    &format!("{}: difference to {}", target.probe, self.reference_name()),
                    q,
                ));
            }
            let orders = series(&|e| e.order);
            if !orders.is_empty() {
                let list: Vec<String> = orders
                    .iter()
                    .map(|&(k, p)| format!("{p:.2} (to {})", name(k)))
                    .collect();
                out.push(format!(
                    "{}: observed order of convergence {}.",
                    target.probe,
                    list.join(", ")
                ));
            }
            // Is what remains an offset (a bias refinement does not remove) or scatter?
            if let Some(r) = self.reference {
                let e = &self.errors[r][t];
                let pairs: Vec<(f64, f64)> = e
                    .offset
                    .iter()
                    .zip(&e.data)
                    .filter_map(|(o, d)| Some(((*o)?, (*d)?)))
                    .collect();
                if !pairs.is_empty() {
                    let offset = pairs.iter().map(|p| p.0).sum::<f64>() / pairs.len() as f64;
                    let rms = pairs.iter().map(|p| p.1).sum::<f64>() / pairs.len() as f64;
                    let side = if offset > 0.0 {
                        target.larger
                    } else {
                        target.smaller
                    };
                    out.push(format!(
                        "{}: {} is on average {} [{q}] {side} the data (mean signed difference \
                         over the datasets) against an RMS distance of {}: {}.",
                        target.probe,
                        name(r),
                        significant(offset.abs(), 2),
                        significant(rms, 2),
                        if offset.abs() >= 0.7 * rms {
                            match self.plan.varied {
                                None => {
                                    "most of the error is a systematic offset, which \
                                         refining does not remove"
                                }
                                Some(_) => "most of the error is a systematic offset",
                            }
                        } else {
                            "the error is more scatter than offset"
                        }
                    ));
                }
            }
        }
        for (b, bubble) in self.bubbles.iter().enumerate() {
            let rows = |f: &dyn Fn(&BubbleRow) -> Option<f64>| -> Vec<(usize, f64)> {
                (0..recs.len())
                    .filter_map(|k| f(&self.bubble_rows[k][b]).map(|v| (k, v)))
                    .collect()
            };
            if let Some(t) = bubble.at {
                out.extend(self.bubble_finding(&rows(&|r| r.at), &format!("t = {t} s")));
            }
            out.extend(self.bubble_finding(&rows(&|r| r.largest.map(|l| l.1)), "its largest"));
        }
        out
    }

    /// One run's front against each dataset without the time origin, in one sentence.
    fn alignment_finding(&self, target: &Target, e: &Errors, run: &str) -> Option<String> {
        let z = target.aligned_at?;
        let each = |f: &dyn Fn(&FrontMatch) -> Option<f64>, digits: usize| -> Option<String> {
            let v: Vec<f64> = e.fronts.iter().filter_map(f).collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (!v.is_empty())
                .then(|| format!("{}-{}", significant(lo, digits), significant(hi, digits)))
        };
        let speed = each(&|f| f.speed_ratio, 3)?;
        let delay = each(&|f| f.delay, 2).unwrap_or("—".into());
        let aligned = each(&|f| f.aligned_max, 2).unwrap_or("—".into());
        let band = e.band.map_or(String::new(), |b| {
            format!(
                ", against {} to the data band at the data's own times",
                significant(b, 3)
            )
        });
        Some(format!(
            "{}: {run} runs {speed} times as fast as the {} datasets (speed ratio); aligned with \
             each at Z = {z} (delay ΔT = {delay}) it stays within {aligned} [{}] of it{band}.",
            target.probe,
            e.fronts.len(),
            target.unit
        ))
    }

    /// The bubble's area at each run and whether refining converges it: the seed paper says it
    /// grows with the number of particles.
    fn bubble_finding(&self, values: &[(usize, f64)], when: &str) -> Option<String> {
        if values.len() < 2 {
            return None;
        }
        let recs = &self.outcome.records;
        let name = |k: usize| self.plan.runs[recs[k].run].label.clone();
        let list: Vec<String> = values
            .iter()
            .map(|&(k, v)| format!("{} at {}", significant(v, 2), name(k)))
            .collect();
        let grows = values.windows(2).all(|w| w[1].1 > w[0].1);
        let falls = values.windows(2).all(|w| w[1].1 < w[0].1);
        let (a, b) = (values[values.len() - 2].1, values[values.len() - 1].1);
        let (from, to) = (
            name(values[values.len() - 2].0),
            name(values[values.len() - 1].0),
        );
        let last = if a > 0.0 {
            format!("{:+.0}% from {from} to {to}", 100.0 * (b - a) / a)
        } else if b > 0.0 {
            format!("none at {from}")
        } else {
            format!("none at {from} and {to}")
        };
        let verdict = match (self.plan.varied, grows, falls) {
            (Some(_), ..) => "",
            (None, true, _) => "; it grows at every refinement",
            (None, _, true) => "; it shrinks at every refinement",
            (None, ..) => "; it does not change steadily with dx",
        };
        Some(format!(
            "Entrapped air ({when}) [A/L²]: {}{verdict} ({last}).",
            list.join(", ")
        ))
    }

    /// study.md: the table, the cost fit, the figures, how the numbers are defined and what
    /// they show.
    pub fn markdown(&self, command: &str) -> String {
        let plan = self.plan;
        let case = &plan.case;
        let recs = &self.outcome.records;
        let mut md = String::new();
        let kind = match plan.varied {
            Some(k) => format!("{k} study"),
            None => "Resolution study".into(),
        };
        writeln!(md, "# {kind}: {}\n", case.name()).unwrap();
        writeln!(md, "{}\n", case.spec.description).unwrap();
        let threads: Vec<String> = {
            let mut t: Vec<usize> = recs.iter().map(|r| r.summary.threads).collect();
            t.sort();
            t.dedup();
            t.iter().map(|t| t.to_string()).collect()
        };
        writeln!(
            md,
            "Made by `{command}` with sphlab {}: {} of {} runs, each to t = {} s, on {} \
             thread(s).{}\n",
            env!("CARGO_PKG_VERSION"),
            recs.len(),
            plan.runs.len(),
            plan.until,
            if threads.is_empty() {
                "—".into()
            } else {
                threads.join("/")
            },
            if self.outcome.interrupted {
                " **Interrupted (Ctrl-C): the table holds the runs finished before.**"
            } else {
                ""
            }
        )
        .unwrap();
        md.push_str(&self.markdown_table());
        if !self.outcome.missing.is_empty() {
            writeln!(md, "\n**Missing from the table:**\n").unwrap();
            for (k, why) in &self.outcome.missing {
                writeln!(md, "- run {} ({}): {why}", k + 1, plan.runs[*k].label).unwrap();
            }
        }
        for target in self.targets.iter().filter(|t| t.aligned_at.is_some()) {
            let z = target.aligned_at.expect("filtered");
            writeln!(
                md,
                "\n**`{}` without the experiments' time origin**, against each dataset: the \
                 speed ratio, the delay ΔT that aligns the run with it at Z = {z} and the largest \
                 distance after that alignment (how each is measured is below); the distance to \
                 the data band, beside them, is measured at the data's own times.\n",
                target.probe
            )
            .unwrap();
        }
        if let Some(table) = self.markdown_alignment_table() {
            md.push_str(&table);
        }
        if let Some(table) = self.markdown_motion_table() {
            writeln!(
                md,
                "\n**The bodies' motion without the data's zero or time origin**: over each \
                 dataset's time range, the drift rate (the slope of the line through the means \
                 of the whole cycles), and about that line the mean period between upward \
                 crossings and the mean amplitude (half of each whole cycle's range). A drift is \
                 compared only where the data's carries the body further than its amplitude.\n"
            )
            .unwrap();
            md.push_str(&table);
        }
        writeln!(md, "\n**Cost:** {}\n", self.cost_sentence()).unwrap();
        if recs.iter().any(|r| r.reused) {
            writeln!(
                md,
                "Runs marked *reused* come from the cache; their wall-clock times are those \
                 measured when they were computed.\n"
            )
            .unwrap();
        }
        writeln!(md, "![error against cost](cost_accuracy.png)\n").unwrap();
        writeln!(md, "![probe curves of all runs](convergence.png)\n").unwrap();
        if !self.bubbles.is_empty() {
            let against = match self.plan.varied {
                Some(_) => "cost",
                None => "resolution",
            };
            writeln!(md, "![entrapped air against {against}](bubble.png)\n").unwrap();
        }
        writeln!(md, "## How the numbers are measured\n").unwrap();
        writeln!(
            md,
            "- *particle-steps/s*: fluid particles (water and air) × steps / wall-clock seconds \
             (setup included)."
        )
        .unwrap();
        for target in &self.targets {
            let (a, b) = target.window;
            match target.units {
                Units::Nondimensional { length } => writeln!(
                    md,
                    "- `{}` is compared in the papers' nondimensional form, {} against {}, \
                     L = {length} m. *RMS to* a dataset: root-mean-square of simulation − data \
                     at the data's times, the simulation interpolated linearly to each; only \
                     data within the run and inside the tank count.",
                    target.probe,
                    target.quantity,
                    target.units.time_label()
                )
                .unwrap(),
                Units::Impact { height, .. } => writeln!(
                    md,
                    "- `{}` is compared in the impact papers' form, {} against {}, H = {height} \
                     m. *RMS to* a dataset: root-mean-square of simulation − data at the data's \
                     times, the simulation interpolated linearly to each; a pressure signal is \
                     noisy, so this measures the level and timing of the load, not its peaks.",
                    target.probe,
                    target.quantity,
                    target.units.time_label()
                )
                .unwrap(),
                Units::ElevationMm { .. } => writeln!(
                    md,
                    "- `{}` is compared as the elevation above the still water level, in mm, \
                     with linear potential-flow theory (`src/theory/sloshing.rs`) at every \
                     probe sample for t ≤ {b} s, while the waves are small.",
                    target.probe
                )
                .unwrap(),
                Units::Si => writeln!(
                    md,
                    "- `{}` has nothing to be compared with but the other runs.",
                    target.probe
                )
                .unwrap(),
            }
            let data = target.datasets.first();
            if let Some(level) = target.rise_level {
                let measured = data
                    .and_then(|(label, d)| Some((label, first_crossing(d, level)?)))
                    .map_or(String::new(), |(label, t)| {
                        format!("; {label} does at T = {}", significant(t, 3))
                    });
                writeln!(
                    md,
                    "- *first above {level}*: the first T at which `{}` reaches {level} {}, \
                     interpolated between samples: when the load arrives{measured}.",
                    target.probe, target.unit
                )
                .unwrap();
            }
            for &w in &target.peak_windows {
                let measured = data
                    .and_then(|(label, d)| Some((label, peak_in(d, w)?)))
                    .map_or(String::new(), |(label, (t, p))| {
                        format!(
                            "; {label} peaks at {} at T = {}",
                            significant(p, 3),
                            significant(t, 3)
                        )
                    });
                writeln!(
                    md,
                    "- *peak in T {}-{}*: the largest value of `{}` in that window and when \
                     (the sample's raw value: the acoustic noise of weakly-compressible SPH \
                     rides on it){measured}.",
                    w.0, w.1, target.probe
                )
                .unwrap();
            }
            if let Some(((a, b), span)) = target.noise {
                writeln!(
                    md,
                    "- *noise in T {a}-{b}*: the standard deviation of `{}` minus its moving mean \
                     over {span} (in T): the high-frequency part that smoothing would remove, the \
                     acoustic noise of weakly-compressible SPH.",
                    target.probe
                )
                .unwrap();
            }
            if target.datasets.len() >= 2 {
                writeln!(
                    md,
                    "- *distance to the data band*: RMS over all the data's times of how far the \
                     simulation lies outside the band the {} datasets span (0 inside it); \
                     digitisations of one experiment disagree, so this is the fairest measure. \
                     *largest distance*: the largest of those distances.",
                    target.datasets.len()
                )
                .unwrap();
            }
            if let Some(z) = target.aligned_at {
                writeln!(
                    md,
                    "- *speed ratio*: the run's front speed over the dataset's, the least-squares \
                     slope dZ/dT of Z against T over the dataset's points in the Z range both \
                     cover, the run's slope taken at the same Z values (the times at which it \
                     first reaches each, interpolated between its samples). No time origin \
                     changes it: a run that is the dataset shifted in time reads 1.\n\
                     - *delay ΔT at Z = {z}*: the dataset's T at Z = {z} minus the run's, each \
                     interpolated linearly between its points (positive: the run is ahead); \
                     measured, never fitted or chosen. Z = {z}: the front has run one column \
                     width, past the first acceleration, and every dataset has points on both \
                     sides of it.\n\
                     - *aligned: largest distance*: the largest |Z_run(T − ΔT) − Z_data| over the \
                     dataset's points in the Z range both cover, the delayed run interpolated to \
                     each.\n\
                     - The distance to the data band and the RMS to a dataset compare the run \
                     with the data at the data's own times, so they include the experiments' \
                     unknown time origin (their gate lifting, and times Martin & Moyce \
                     normalised themselves); the speed ratio and the aligned distance leave it \
                     out."
                )
                .unwrap();
            }
            writeln!(
                md,
                "- *vs {}*: RMS of the difference of `{}` to {} at their shared sample times \
                 for {} in [{}, {}].",
                if plan.varied.is_some() {
                    "first"
                } else {
                    "finest"
                },
                target.probe,
                self.reference_name(),
                target.units.time_label().split(' ').next().unwrap_or("t"),
                significant(a, 3),
                significant(b, 3)
            )
            .unwrap();
        }
        for bubble in &self.bubbles {
            writeln!(
                md,
                "- `{}`: the area of air enclosed by water (a cavity not connected to the open \
                 air, on the fluid-fraction field), over L² with L = {} m; {}its largest over \
                 the run, and when.",
                bubble.probe,
                bubble.length,
                bubble.at.map_or(String::new(), |t| format!(
                    "at t = {t} s (interpolated between samples; — where the run ends \
                     before), and "
                ))
            )
            .unwrap();
        }
        if plan.varied == Some(super::Knob::Kernel) {
            writeln!(
                md,
                "- The Wendland C2 kernel needs h/dx ≥ 1.4 (with less, still water drifts), so \
                 its runs use at least 1.4: see the h/dx column. A larger h also means more \
                 neighbours per particle and a larger time step."
            )
            .unwrap();
        }
        if plan.varied.is_none() {
            writeln!(
                md,
                "- *order*: observed order of convergence ln(e1/e2)/ln(dx1/dx2) from this row's \
                 and the previous row's difference to the finest run. The finest run is not the \
                 exact solution, so the order next to it reads high."
            )
            .unwrap();
        }
        writeln!(md, "\n## What it shows\n").unwrap();
        for line in self.findings() {
            writeln!(md, "- {line}").unwrap();
        }
        if let Some(note) = case.spec.study.as_ref().map(|s| s.note.trim())
            && !note.is_empty()
        {
            writeln!(
                md,
                "\n{}",
                note.split_whitespace().collect::<Vec<_>>().join(" ")
            )
            .unwrap();
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_and_significant_digits() {
        assert_eq!(
            slug("Koshizuka & Oka (1996), digitisation b"),
            "koshizuka_oka_1996_digitisation_b"
        );
        assert_eq!(
            slug("Martin & Moyce (1952), a = 2.25 in"),
            "martin_moyce_1952_a_2_25_in"
        );
        assert_eq!(significant(0.0123456, 3), "0.0123");
        assert_eq!(significant(123.456, 3), "123");
        assert_eq!(significant(1.5, 2), "1.5");
        assert_eq!(significant(0.00365, 4), "0.003650");
        assert_eq!(significant(2.5e-7, 2), "2.5e-7");
    }

    #[test]
    fn units_follow_the_papers() {
        let u = Units::Nondimensional { length: 0.146 };
        let (t, z) = u.apply(0.1, 0.292);
        assert!((t - 0.1 * (2.0 * 9.81 / 0.146f64).sqrt()).abs() < 1e-12);
        assert!((z - 2.0).abs() < 1e-12);
        assert_eq!(Units::ElevationMm { depth: 0.12 }.apply(0.5, 0.125).0, 0.5);
        assert!((Units::ElevationMm { depth: 0.12 }.apply(0.5, 0.125).1 - 5.0).abs() < 1e-9);
    }

    #[test]
    fn targets_of_the_shipped_cases() {
        let load = |n: &str| Case::load(std::path::Path::new(&format!("cases/{n}.toml"))).unwrap();
        let dam = targets(&load("dam_break"), 0.4);
        assert_eq!(dam.len(), 1);
        assert_eq!(dam[0].probe, "front");
        assert_eq!(dam[0].datasets.len(), 4);
        // Data past the end wall (z/L > 4) are not compared.
        assert!(
            dam[0]
                .datasets
                .iter()
                .all(|d| d.1.iter().all(|p| p.1 <= 4.0 + 1e-9))
        );
        let slosh = targets(&load("sloshing"), 2.0);
        let probes: Vec<&str> = slosh.iter().map(|t| t.probe.as_str()).collect();
        assert_eq!(probes, ["y1", "y2"]);
        assert!(
            slosh
                .iter()
                .all(|t| t.theory_x.is_some() && t.window.1 <= 1.0)
        );
        // The obstacle case has no data and no linear theory: runs are only compared with
        // each other.
        let obstacle = targets(&load("dam_break_obstacle"), 0.4);
        assert!(!obstacle.is_empty());
        assert!(
            obstacle
                .iter()
                .all(|t| t.theory_x.is_none() && t.datasets.is_empty())
        );
        // The impact case: P1 and P2 are measured against Buchner's data; the other
        // simulations (Marrone et al.'s δ-SPH, De Courcy et al.'s at 160 mm) are kept apart, in
        // the papers' form. The lower sensors have simulations only: they are no targets.
        let impact = targets(&load("dam_break_impact"), 1.86);
        let probes: Vec<&str> = impact.iter().map(|t| t.probe.as_str()).collect();
        assert_eq!(probes, ["P1", "P2"]);
        assert_eq!(impact[0].datasets.len(), 1);
        let sims: Vec<&str> = impact[0].simulations.iter().map(|d| d.0.as_str()).collect();
        assert_eq!(sims.len(), 2, "{sims:?}");
        assert!(sims.iter().any(|l| l.contains("De Courcy")), "{sims:?}");
        // T = t·sqrt(g/H), p/(ρgH): De Courcy's curve starts near T = 2.4 and stays below 3.
        let dc = &impact[0]
            .simulations
            .iter()
            .find(|d| d.0.contains("De Courcy"))
            .unwrap()
            .1;
        assert!(
            dc.iter()
                .all(|&(t, p)| (2.3..7.1).contains(&t) && p.abs() < 3.0)
        );
    }
}
