//! `sphlab study`: what accuracy costs in time. A study runs one case several times — at
//! several resolutions, or at one resolution with one knob (kernel, h/dx, density diffusion,
//! Courant number) set to several values — and reports for each run its cost (particles, steps,
//! wall-clock time) next to its error (against the case's experiments or linear theory, and
//! against the finest run), with two figures.
//!
//! The stages are separate so that each can be tested alone: [`Plan`] turns the case and the
//! options into the list of runs, [`execute`] runs them (or takes them from the [`cache`]),
//! [`report`] computes the errors with [`metrics`] and writes the table, and [`figures`] draws.

pub mod bubbles;
pub mod cache;
pub mod compare;
pub mod figures;
pub mod jobs;
pub mod metrics;
pub mod report;

use crate::case::Case;
use crate::output::RunSummary;
use crate::probes::ProbeSeries;
use crate::render::pipeline::Snapshots;
use crate::run::Session;
use crate::run::observer::Hooks;
use crate::snapshot::{Scene, Seen, Snapshot};
use crate::sph::KernelKind;
use crate::sph::effects::{self, EffectInfo};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Instant;

/// A knob that trades accuracy for time, for `--vary KNOB=a,b`: a numerical choice, or an effect
/// of the registry that a case may run without (switched `on` or `off`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knob {
    Kernel,
    HOverDx,
    Cfl,
    /// c0 / max_speed, which sets the sound speed (and so the time step).
    SoundSpeed,
    /// The speed of the moving bodies (a gate's lift speed), or `instant`: no such body at all.
    BodySpeed,
    /// How the air is modelled: `none`, `entrapped_air` (bubbles without particles) or `air`
    /// (air particles): the three rungs of what air costs.
    AirModel,
    /// The density of every free body (`[[body]]`) [kg/m³].
    BodyDensity,
    Effect(&'static EffectInfo),
}

/// The effects that model the air, cheapest first; a case declares at most one.
const AIR_MODELS: [&str; 2] = ["entrapped_air", "air"];

impl Knob {
    /// Every knob: the numerical ones, then the switchable effects of the registry.
    pub fn all() -> Vec<Knob> {
        let mut knobs = vec![
            Knob::Kernel,
            Knob::HOverDx,
            Knob::Cfl,
            Knob::SoundSpeed,
            Knob::BodySpeed,
            Knob::AirModel,
            Knob::BodyDensity,
        ];
        knobs.extend(
            effects::REGISTRY
                .iter()
                .filter(|e| e.switch.is_some())
                .map(|e| Knob::Effect(e)),
        );
        knobs
    }

    pub fn name(self) -> &'static str {
        match self {
            Knob::Kernel => "kernel",
            Knob::HOverDx => "h_over_dx",
            Knob::Cfl => "cfl",
            Knob::SoundSpeed => "sound_speed_factor",
            Knob::BodySpeed => "body_speed",
            Knob::AirModel => "air_model",
            Knob::BodyDensity => "body_density",
            Knob::Effect(e) => e.name,
        }
    }

    /// The case with this knob set to `value`, the run's label, and a description of the
    /// change for the cache key ("" when the case already has that value: the run is then the
    /// same as a resolution study's and shares its cache entry).
    fn apply(self, case: &Case, value: &str) -> Result<(Case, String, String), String> {
        let name = self.name();
        let bad = |e: crate::case::CaseError| format!("--vary {name}={value}: {e}");
        let number = || {
            value.parse::<f64>().map_err(|_| {
                format!("--vary {name} takes numbers like {name}=1.2,1.5, and {value:?} is not one")
            })
        };
        let label = format!("{name} = {value}");
        let spec = &case.spec;
        let (varied, label, unchanged) = match self {
            Knob::Kernel => {
                let kernel = match value {
                    "cubic_spline" => KernelKind::CubicSpline,
                    "wendland_c2" => KernelKind::WendlandC2,
                    _ => {
                        return Err(format!(
                            "--vary kernel: unknown kernel {value:?}: choose cubic_spline or \
                             wendland_c2"
                        ));
                    }
                };
                // A kernel that needs a larger h/dx (Wendland C2: 1.4, see case validation) gets
                // it rather than refusing the comparison, and the label says so, since that is
                // part of its cost.
                let h = spec.resolution.h_over_dx;
                let raise = kernel.min_h_over_dx().filter(|&min| h < min);
                let varied = case
                    .with_spec(|s| {
                        s.resolution.kernel = kernel;
                        if let Some(min) = raise {
                            s.resolution.h_over_dx = min;
                        }
                    })
                    .map_err(bad)?;
                let label = match raise {
                    Some(min) => format!("{label} (h/dx = {min})"),
                    None => label,
                };
                (varied, label, spec.resolution.kernel == kernel)
            }
            Knob::HOverDx => {
                let v = number()?;
                let varied = case
                    .with_spec(|s| s.resolution.h_over_dx = v)
                    .map_err(bad)?;
                (varied, label, spec.resolution.h_over_dx == v)
            }
            Knob::Cfl => {
                let v = number()?;
                let varied = case.with_spec(|s| s.time.cfl = v).map_err(bad)?;
                (varied, label, spec.time.cfl == v)
            }
            Knob::SoundSpeed => {
                let v = number()?;
                let varied = case
                    .with_spec(|s| s.fluid.sound_speed_factor = v)
                    .map_err(bad)?;
                (varied, label, spec.fluid.sound_speed_factor == v)
            }
            Knob::BodySpeed => {
                body_speed(case, value).map_err(|e| format!("--vary {name}: {e}"))?
            }
            Knob::AirModel => air_model(case, value).map_err(|e| format!("--vary {name}: {e}"))?,
            Knob::BodyDensity => {
                let v = number()?;
                if spec.bodies.is_empty() {
                    return Err(format!(
                        "--vary {name}: {} has no [[body]] to give a density",
                        case.path.display()
                    ));
                }
                // A body given by its mass gets the density instead (its mass then follows).
                let varied = case
                    .with_spec(|s| {
                        for b in &mut s.bodies {
                            b.density = Some(v);
                            b.mass = None;
                        }
                    })
                    .map_err(bad)?;
                let same = spec.bodies.iter().all(|b| b.density == Some(v));
                (varied, label, same)
            }
            Knob::Effect(e) => {
                let declared = spec.effects.is_declared(e.name);
                match value {
                    "on" if declared => (case.clone(), label, true),
                    "on" => (
                        case.with_default_effect(name).map_err(|e| {
                            format!(
                                "--vary {name}=on: {} declares no [effects.{name}], and {}",
                                case.path.display(),
                                e.message
                            )
                        })?,
                        format!("{label} (added with its defaults)"),
                        false,
                    ),
                    "off" if !declared => (case.clone(), label, true),
                    "off" => (
                        case.without_effect(name).map_err(bad)?,
                        format!("{label} ({} removed)", e.label),
                        false,
                    ),
                    _ => {
                        return Err(format!("--vary {name} takes on and off, not {value:?}"));
                    }
                }
            }
        };
        let edit = if unchanged {
            String::new()
        } else {
            label.clone()
        };
        Ok((varied, label, edit))
    }
}

/// The case with its air modelled by `value` (`none` or one of [`AIR_MODELS`]): the other air
/// effect removed, the chosen one added with its defaults unless the case declares it already
/// (then with the case's parameters).
fn air_model(case: &Case, value: &str) -> Result<(Case, String, bool), String> {
    if value != "none" && !AIR_MODELS.contains(&value) {
        return Err(format!(
            "unknown air model {value:?}: choose none, {}",
            AIR_MODELS.join(", ")
        ));
    }
    let declared = |m: &str| case.spec.effects.is_declared(m);
    let mut label = format!("air_model = {value}");
    if (value == "none" && !AIR_MODELS.iter().any(|m| declared(m))) || declared(value) {
        return Ok((case.clone(), label, true));
    }
    let mut varied = case.clone();
    for m in AIR_MODELS.iter().filter(|m| declared(m)) {
        varied = varied.without_effect(m).map_err(|e| e.to_string())?;
    }
    if value != "none" {
        varied = varied.with_default_effect(value).map_err(|e| {
            format!(
                "{value} cannot be added to {}: {}",
                case.path.display(),
                e.message
            )
        })?;
        label.push_str(" (added with its defaults)");
    }
    Ok((varied, label, false))
}

/// The case with every moving body's speed (that of a constant-velocity law, the top speed of a
/// constant-acceleration law) set to `value` in m/s, or with its moving bodies removed for
/// `instant` (a gate that is gone at t = 0: the instantaneous release).
fn body_speed(case: &Case, value: &str) -> Result<(Case, String, bool), String> {
    use crate::case::schema::{LawKind, MotionSpec};
    let spec = &case.spec;
    let motions: Vec<&MotionSpec> = spec
        .obstacles
        .iter()
        .filter_map(|o| o.motion.as_ref())
        .chain(spec.plates.iter().filter_map(|p| p.motion.as_ref()))
        .collect();
    if motions.is_empty() {
        return Err(format!(
            "{} has no moving obstacle or plate",
            case.path.display()
        ));
    }
    if value == "instant" {
        let varied = case
            .with_spec(|s| {
                s.obstacles.retain(|o| o.motion.is_none());
                s.plates.retain(|p| p.motion.is_none());
            })
            .map_err(|e| e.to_string())?;
        return Ok((
            varied,
            "instant release (moving bodies removed)".into(),
            false,
        ));
    }
    let v: f64 = value
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite() && *v > 0.0)
        .ok_or_else(|| format!("takes speeds in m/s above zero or instant, not {value:?}"))?;
    let speed_of = |m: &MotionSpec| match m.law {
        LawKind::ConstantVelocity => m.speed,
        LawKind::ConstantAcceleration => m.top_speed,
        _ => None,
    };
    if motions.iter().all(|m| speed_of(m).is_none()) {
        return Err(
            "no moving body has a speed to set (laws constant_velocity and \
                    constant_acceleration have one)"
                .into(),
        );
    }
    let unchanged = motions.iter().all(|m| speed_of(m).is_none_or(|s| s == v));
    let set = |m: &mut Option<MotionSpec>| {
        if let Some(m) = m {
            match m.law {
                LawKind::ConstantVelocity => m.speed = Some(v),
                LawKind::ConstantAcceleration => m.top_speed = Some(v),
                _ => {}
            }
        }
    };
    let varied = case
        .with_spec(|s| {
            s.obstacles.iter_mut().for_each(|o| set(&mut o.motion));
            s.plates.iter_mut().for_each(|p| set(&mut p.motion));
        })
        .map_err(|e| e.to_string())?;
    Ok((varied, format!("body_speed = {v} m/s"), unchanged))
}

impl FromStr for Knob {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let all = Knob::all();
        all.iter().copied().find(|k| k.name() == s).ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|k| k.name()).collect();
            format!("--vary: unknown knob {s:?}: choose {}", names.join(", "))
        })
    }
}

impl fmt::Display for Knob {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `--vary KNOB=a,b`: a knob and the values to run it at.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    pub knob: Knob,
    pub values: Vec<String>,
}

impl FromStr for Vary {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let Some((knob, values)) = s.split_once('=') else {
            return Err(format!(
                "--vary takes KNOB=a,b (e.g. kernel=cubic_spline,wendland_c2), got {s:?}"
            ));
        };
        let knob: Knob = knob.trim().parse()?;
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(String::is_empty) {
            return Err(format!(
                "--vary {knob}: empty value in {s:?}; list values like {knob}=a,b"
            ));
        }
        if let Some(v) = values
            .iter()
            .enumerate()
            .find_map(|(k, v)| values[..k].contains(v).then_some(v))
        {
            return Err(format!("--vary {knob}: {v:?} is listed twice"));
        }
        Ok(Self { knob, values })
    }
}

/// One run of a study.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// How the table and the figures name it: the dx, or the knob's value.
    pub label: String,
    /// A shorter name for the progress bar and the figure labels: "dx = 0.005", "wendland_c2".
    pub short: String,
    pub case: Case,
    /// The study's change to the case file besides dx, for the cache key ("" for none).
    pub edit: String,
}

/// What a study runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The case as loaded from its file.
    pub case: Case,
    /// Coarse to fine for a resolution study; in the order given for `--vary`.
    pub runs: Vec<PlannedRun>,
    /// Every run's end time [s].
    pub until: f64,
    /// The knob a `--vary` study varies; None for a resolution study.
    pub varied: Option<Knob>,
}

pub(crate) fn end_time(case: &Case, until: Option<f64>) -> Result<f64, String> {
    let until = until
        .or_else(|| case.spec.study.as_ref().and_then(|s| s.end))
        .unwrap_or(case.spec.time.end);
    if until.is_finite() && until > 0.0 {
        Ok(until)
    } else {
        Err(format!(
            "--until must be a positive number of seconds, got {until}"
        ))
    }
}

fn at_dx(case: &Case, dx: f64, option: &str) -> Result<Case, String> {
    case.clone()
        .with_dx(dx)
        .map_err(|e| format!("{option} {dx}: {}", e.message))
}

impl Plan {
    /// The plan the command line asks for: `vary`'s values at one dx (the single value of
    /// `dx_list`, else the case's), or else a resolution study.
    pub fn new(
        case: &Case,
        dx_list: Option<&[f64]>,
        vary: Option<&Vary>,
        until: Option<f64>,
    ) -> Result<Self, String> {
        let Some(vary) = vary else {
            return Self::resolutions(case, dx_list, until);
        };
        let dx = match dx_list {
            None => None,
            Some(&[dx]) => Some(dx),
            Some(_) => {
                return Err(
                    "--vary runs at one dx: give --dx-list one value, or none for the \
                            case's resolution.dx"
                        .into(),
                );
            }
        };
        Self::vary(case, vary, dx, until)
    }

    /// A resolution study: the spacings of `dx_list`, else of the case's `[study]` table, run
    /// coarse to fine to `until`, else the table's `end`, else the case's `time.end`.
    pub fn resolutions(
        case: &Case,
        dx_list: Option<&[f64]>,
        until: Option<f64>,
    ) -> Result<Self, String> {
        let (mut list, option) = match (dx_list, &case.spec.study) {
            (Some(list), _) => (list.to_vec(), "--dx-list"),
            (None, Some(study)) => (study.dx.clone(), "study.dx"),
            (None, None) => {
                return Err(format!(
                    "{} has no [study] table: give --dx-list a,b,c or add a [study] table with \
                     dx = [...] to the case",
                    case.path.display()
                ));
            }
        };
        if list.is_empty() {
            return Err(format!("{option} needs at least one spacing"));
        }
        list.sort_by(|a, b| b.total_cmp(a));
        list.dedup();
        let mut runs = Vec::new();
        for dx in list {
            runs.push(PlannedRun {
                label: format!("dx = {dx}"),
                short: format!("dx = {dx}"),
                case: at_dx(case, dx, option)?,
                edit: String::new(),
            });
        }
        Self {
            case: case.clone(),
            runs,
            until: end_time(case, until)?,
            varied: None,
        }
        .checked()
    }

    /// A knob study: `vary`'s values at one spacing, `dx` or the case's `resolution.dx`.
    pub fn vary(
        case: &Case,
        vary: &Vary,
        dx: Option<f64>,
        until: Option<f64>,
    ) -> Result<Self, String> {
        let base = match dx {
            Some(dx) => at_dx(case, dx, "--dx-list")?,
            None => case.clone(),
        };
        let mut runs = Vec::new();
        for value in &vary.values {
            let (case, label, edit) = vary.knob.apply(&base, value)?;
            runs.push(PlannedRun {
                label,
                short: format!("{} = {value}", vary.knob),
                case,
                edit,
            });
        }
        Self {
            case: case.clone(),
            runs,
            until: end_time(case, until)?,
            varied: Some(vary.knob),
        }
        .checked()
    }

    /// The plan, if every run can reach its end time in a sane number of steps.
    pub(crate) fn checked(self) -> Result<Self, String> {
        for r in &self.runs {
            r.case
                .check_until("--until", self.until)
                .map_err(|e| format!("{}: {e}", r.label))?;
        }
        Ok(self)
    }

    /// Relative cost of a run, for the progress bar: particles × steps × neighbours, which is
    /// ∝ N^1.5 at fixed h/dx and Courant number (dt ∝ h).
    pub fn estimated_cost(case: &Case, until: f64) -> f64 {
        Self::estimated_particles(case)
            * Self::estimated_steps(case, until)
            * case.spec.resolution.h_over_dx.powi(2)
    }

    /// Fluid (air included) and wall particles of a run, from the case's areas.
    pub fn estimated_particles(case: &Case) -> f64 {
        case.spec.estimated_particles(case.dx(), case.wall_layers())
    }

    /// Time steps to `until` at the acoustic limit dt = cfl·h/c, c the fastest sound speed
    /// (fewer than a run takes: the flow's speed and the force and viscous limits shorten steps).
    pub fn estimated_steps(case: &Case, until: f64) -> f64 {
        until * case.fastest_sound_speed() / (case.spec.time.cfl * case.h())
    }
}

/// A finished run of a study.
#[derive(Clone, Debug)]
pub struct Record {
    /// Index into [`Plan::runs`].
    pub run: usize,
    pub series: ProbeSeries,
    pub summary: RunSummary,
    /// Taken from the cache rather than computed now.
    pub reused: bool,
    /// The snapshots at [`Options::frames`] that the run reached, with the free surface.
    pub frames: Vec<Snapshot>,
}

/// What [`execute`] did.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The finished runs, in plan order.
    pub records: Vec<Record>,
    /// Ctrl-C stopped the study; `records` holds the runs finished before.
    pub interrupted: bool,
    /// Cache entries that could not be written (the study itself went on).
    pub warnings: Vec<String>,
    /// Runs of the plan not computed, with why (a study collected from jobs, [`Options::compute`]
    /// false, lacks those whose job did not finish).
    pub missing: Vec<(usize, String)>,
}

/// How [`execute`] runs.
pub struct Options<'a> {
    /// Folder of finished runs to reuse and extend; None: compute everything.
    pub cache: Option<PathBuf>,
    /// The code version in cache keys ([`cache::code_version`]).
    pub code_version: String,
    /// Polled between steps: true stops the study, keeping the finished runs (Ctrl-C).
    pub stop: &'a (dyn Fn() -> bool + Sync),
    /// One bar over the whole study ([`progress_bar`], or `ProgressBar::hidden()`).
    pub bar: ProgressBar,
    /// Times [s] at which to keep each run's snapshot (`sphlab compare`); empty for a study.
    pub frames: Vec<f64>,
    /// Compute the runs the cache lacks; false: only read the cache (`--collect`), naming the
    /// runs it lacks in [`Outcome::missing`].
    pub compute: bool,
    /// Only this run of the plan (its index), for one job of `--emit-jobs`; None: all.
    pub only: Option<usize>,
}

impl Options<'_> {
    /// A study that computes every run of the plan, reusing `cache`'s.
    pub fn new<'a>(
        cache: Option<PathBuf>,
        code_version: String,
        stop: &'a (dyn Fn() -> bool + Sync),
        bar: ProgressBar,
    ) -> Options<'a> {
        Options {
            cache,
            code_version,
            stop,
            bar,
            frames: Vec::new(),
            compute: true,
            only: None,
        }
    }
}

/// The study's progress bar: its length is the plan's total estimated cost, so that the ETA
/// counts the fine runs for what they cost.
pub fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new(PROGRESS_UNITS);
    bar.set_style(
        ProgressStyle::with_template("{bar:25.cyan/blue} {msg} [ETA {eta}]")
            .expect("valid template"),
    );
    bar
}

const PROGRESS_UNITS: u64 = 100_000;

/// The scene of `case` in its dimension (what frames restored from the cache are drawn in).
fn scene_of(case: &Case) -> Scene {
    if case.spec.dimensions == 3 {
        let sim = <glam::DVec3 as crate::case::space::Space>::set_up(case);
        <glam::DVec3 as Seen>::scene(case, &sim)
    } else {
        Scene::new(case, &case.build())
    }
}

/// What one run of a study keeps: its probes, its summary and the frames at `frames`.
struct Simulated {
    series: ProbeSeries,
    summary: RunSummary,
}

/// Runs `case` to `until` in dimension `V`, `tick` hearing the time after every step (a
/// `Break` stops the run), with snapshots at `frames`.
fn simulate<V: Seen>(
    case: &Case,
    until: f64,
    frames: &[f64],
    mut tick: impl FnMut(f64) -> ControlFlow<()>,
) -> (Simulated, Vec<Snapshot>) {
    let watch = Hooks {
        after_step: |s: &Session<V>| tick(s.sim().t),
        times: Vec::new(),
        observe: |_: &Session<V>| {},
    };
    let mut snapshots = Snapshots::at(frames, true);
    let out = Session::<V>::set_up(case.clone()).run_to_end(until, &mut (watch, &mut snapshots));
    let run = Simulated {
        series: out.series,
        summary: out.summary,
    };
    (run, snapshots.snaps)
}

/// Runs the plan, reusing cached runs, in the current rayon pool.
pub fn execute(plan: &Plan, opts: &Options) -> Outcome {
    let wanted = |k: usize| opts.only.is_none_or(|o| o == k);
    let costs: Vec<f64> = plan
        .runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            if wanted(k) {
                Plan::estimated_cost(&r.case, plan.until)
            } else {
                0.0
            }
        })
        .collect();
    let total: f64 = costs.iter().sum();
    let units = |done: f64| (PROGRESS_UNITS as f64 * done / total).round() as u64;
    let bar = &opts.bar;
    bar.set_length(PROGRESS_UNITS);
    let log = |line: String| bar.suspend(|| eprintln!("{line}"));
    let mut outcome = Outcome {
        records: Vec::new(),
        interrupted: false,
        warnings: Vec::new(),
        missing: Vec::new(),
    };
    let mut done = 0.0;
    let n = plan.runs.len();
    for (k, run) in plan.runs.iter().enumerate() {
        if !wanted(k) {
            continue;
        }
        if (opts.stop)() {
            outcome.interrupted = true;
            break;
        }
        // Landing on the frame times shortens steps: a run with frames is another run.
        let edit = match &opts.frames[..] {
            [] => run.edit.clone(),
            times => format!("{}\nframes at: {times:?}", run.edit),
        };
        let key = cache::Key::new(
            &opts.code_version,
            &run.case.source,
            run.case.dx(),
            plan.until,
            &edit,
        );
        let dir = opts.cache.as_ref().map(|c| key.dir(c, run.case.name()));
        let hit = dir.as_ref().and_then(|d| {
            let hit = cache::load(d, &key)?;
            let frames = match &opts.frames[..] {
                [] => Vec::new(),
                times => {
                    let scene = Arc::new(scene_of(&run.case));
                    cache::load_frames(d, times, hit.summary.sim_seconds, &scene)?
                }
            };
            Some((hit, frames))
        });
        if let Some((hit, frames)) = hit {
            log(format!(
                "run {}/{n} {}: reused from {} ({} fluid particles, {:.1} s when computed)",
                k + 1,
                run.label,
                dir.as_ref().expect("hit has a dir").display(),
                hit.summary.fluid_particles,
                hit.summary.wall_seconds
            ));
            outcome.records.push(Record {
                run: k,
                series: hit.series,
                summary: hit.summary,
                reused: true,
                frames,
            });
            done += costs[k];
            bar.set_position(units(done));
            continue;
        }
        if !opts.compute {
            let place = dir
                .as_ref()
                .map_or("no cache".into(), |d| d.display().to_string());
            outcome
                .missing
                .push((k, format!("no finished run in {place}")));
            continue;
        }
        bar.set_message(format!("{}/{n} {}: setting up", k + 1, run.short));
        let mut last_draw: Option<Instant> = None;
        let until = plan.until;
        let tick = |t: f64| {
            if last_draw.is_none_or(|t| t.elapsed().as_millis() >= 200) {
                last_draw = Some(Instant::now());
                bar.set_position(units(done + costs[k] * (t / until).min(1.0)));
                bar.set_message(format!("{}/{n} {}: t = {t:.3} s", k + 1, run.short));
            }
            if (opts.stop)() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        let (out, frames) = if run.case.spec.dimensions == 3 {
            simulate::<glam::DVec3>(&run.case, until, &opts.frames, tick)
        } else {
            simulate::<glam::DVec2>(&run.case, until, &opts.frames, tick)
        };
        if out.summary.interrupted {
            outcome.interrupted = true;
            break;
        }
        let s = &out.summary;
        log(format!(
            "run {}/{n} {}: {} fluid particles, {} steps in {:.1} s{}",
            k + 1,
            run.label,
            s.fluid_particles,
            s.steps,
            s.wall_seconds,
            s.failure.as_ref().map_or(String::new(), |f| format!(
                ", stopped by a health check {f}"
            ))
        ));
        if let Some(dir) = &dir
            && let Err(e) = cache::store(dir, &key, &out.series, &out.summary, &frames)
        {
            outcome
                .warnings
                .push(format!("cannot cache the run in {}: {e}", dir.display()));
        }
        outcome.records.push(Record {
            run: k,
            series: out.series,
            summary: out.summary,
            reused: false,
            frames,
        });
        done += costs[k];
        bar.set_position(units(done));
    }
    outcome
}

/// Writes study.csv, study.md, cost_accuracy.png, convergence.png and, with bubble probes,
/// bubble.png into `dir` (each atomically, so that an interrupted write never leaves half a
/// file); returns their paths. `command` is the command line, recorded in study.md.
pub fn write_outputs(
    dir: &std::path::Path,
    analysis: &report::Analysis,
    command: &str,
) -> std::io::Result<Vec<PathBuf>> {
    use crate::output::write_atomic;
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> std::io::Result<()> {
        let path = dir.join(name);
        write_atomic(&path, bytes)?;
        written.push(path);
        Ok(())
    };
    put("study.csv", analysis.csv().as_bytes())?;
    put("study.md", analysis.markdown(command).as_bytes())?;
    let png = |p: tiny_skia::Pixmap| p.encode_png().map_err(std::io::Error::other);
    put(
        "cost_accuracy.png",
        &png(figures::cost_accuracy_png(analysis))?,
    )?;
    put("convergence.png", &png(figures::convergence(analysis))?)?;
    if let Some(bubbles) = figures::bubbles_png(analysis) {
        put("bubble.png", &png(bubbles)?)?;
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn dam_break() -> Case {
        Case::load(Path::new("cases/dam_break.toml")).unwrap()
    }

    #[test]
    fn vary_parses_and_rejects() {
        let v: Vary = "kernel=cubic_spline, wendland_c2".parse().unwrap();
        assert_eq!(v.knob, Knob::Kernel);
        assert_eq!(v.values, ["cubic_spline", "wendland_c2"]);
        for bad in [
            "kernel",
            "colour=red",
            "cfl=0.2,,0.1",
            "cfl=0.2,0.2",
            "cfl=",
        ] {
            assert!(bad.parse::<Vary>().is_err(), "{bad}");
        }
    }

    #[test]
    fn knobs_edit_the_case() {
        let case = dam_break();
        let plan = |s: &str| Plan::vary(&case, &s.parse().unwrap(), Some(0.01), Some(0.1));
        let p = plan("kernel=cubic_spline,wendland_c2").unwrap();
        assert_eq!(p.runs[0].edit, "", "the case's own kernel is no edit");
        let w = &p.runs[1].case.spec.resolution;
        assert_eq!((w.kernel, w.h_over_dx), (KernelKind::WendlandC2, 1.4));
        assert!(
            p.runs[1].label.contains("h/dx = 1.4"),
            "{}",
            p.runs[1].label
        );
        assert_eq!(p.runs[1].case.dx(), 0.01);
        let p = plan("density_diffusion=on,off").unwrap();
        assert!(p.runs[0].case.spec.effects.density_diffusion.is_some());
        assert!(p.runs[1].case.spec.effects.density_diffusion.is_none());
        let p = plan("cfl=0.25,0.15").unwrap();
        assert_eq!(p.runs[1].case.spec.time.cfl, 0.15);
        assert_eq!(plan("h_over_dx=1.5").unwrap().runs[0].case.h(), 0.015);
        for bad in [
            "h_over_dx=5",
            "cfl=2",
            "cfl=fast",
            "kernel=gauss",
            "density_diffusion=x",
        ] {
            let e = plan(bad).unwrap_err();
            assert!(e.starts_with("--vary"), "{bad}: {e}");
        }
        let plain = case.without_effect("density_diffusion").unwrap();
        let on: Vary = "density_diffusion=on".parse().unwrap();
        assert!(Plan::vary(&plain, &on, None, None).is_err());
    }

    #[test]
    fn air_model_keeps_at_most_one_air_effect() {
        let case = dam_break();
        let p = Plan::vary(
            &case,
            &"air_model=none,entrapped_air,air".parse().unwrap(),
            Some(0.01),
            Some(0.1),
        )
        .unwrap();
        let models: Vec<(bool, bool)> = p
            .runs
            .iter()
            .map(|r| {
                let e = &r.case.spec.effects;
                (e.entrapped_air.is_some(), e.air.is_some())
            })
            .collect();
        assert_eq!(models, [(false, false), (true, false), (false, true)]);
        assert_eq!(p.runs[0].edit, "", "the dam break declares no air");
        // A case that declares one of them: the other replaces it, and its own stays as it is.
        let bell = Case::load(Path::new("cases/diving_bell.toml")).unwrap();
        let v = "air_model=entrapped_air,air".parse().unwrap();
        let p = Plan::vary(&bell, &v, None, Some(0.1)).unwrap();
        assert_eq!(p.runs[0].edit, "");
        let e = &p.runs[1].case.spec.effects;
        assert!(e.entrapped_air.is_none() && e.air.is_some());
        let e = Plan::vary(&case, &"air_model=vof".parse().unwrap(), None, None).unwrap_err();
        assert!(e.contains("choose none, entrapped_air, air"), "{e}");
    }

    #[test]
    fn resolutions_run_coarse_to_fine_from_the_case_or_the_list() {
        let case = dam_break();
        let p = Plan::resolutions(&case, None, None).unwrap();
        let dx: Vec<f64> = p.runs.iter().map(|r| r.case.dx()).collect();
        assert_eq!(dx, case.spec.study.as_ref().unwrap().dx);
        assert_eq!(p.until, case.spec.study.as_ref().unwrap().end.unwrap());
        let p = Plan::resolutions(&case, Some(&[0.01, 0.02, 0.01]), Some(0.3)).unwrap();
        let dx: Vec<f64> = p.runs.iter().map(|r| r.case.dx()).collect();
        assert_eq!((dx, p.until), (vec![0.02, 0.01], 0.3));
        for (list, until) in [(vec![], None), (vec![0.0], None), (vec![0.01], Some(-1.0))] {
            assert!(Plan::resolutions(&case, Some(&list), until).is_err());
        }
        // Halving dx doubles the steps and multiplies the particles by 2 (walls) to 4 (fluid).
        let c = |dx| Plan::estimated_cost(&case.clone().with_dx(dx).unwrap(), 0.1);
        let ratio = c(0.005) / c(0.01);
        assert!((4.0..=8.0).contains(&ratio), "{ratio}");
        assert!(
            (c(0.01) * 2.0 - Plan::estimated_cost(&case.clone().with_dx(0.01).unwrap(), 0.2)).abs()
                < 1e-6 * c(0.01)
        );
    }
}
