//! A run session: one case advancing in time with everything a run does around the solver. It
//! sets the case up (or takes up a checkpoint), lands exactly on every output time to sample the
//! probes, checks the run's health there (and the density and time step at every step), and
//! sums up the run in a [`RunSummary`]. Every front end drives a [`Session`]: `sphlab run`,
//! `resume`, `render`, `study`, `bench --from` and the explorer's solver thread. What differs
//! between them is an [`Observer`]: a progress bar, frame and particle-file writers, the
//! checkpoint writer, the explorer's snapshot outbox.

pub mod checkpointing;
pub mod interrupt;
pub mod observer;
pub mod probes_file;
pub mod progress;

pub use checkpointing::CheckpointWriter;
pub use observer::Observer;
pub use probes_file::ProbesFile;

use crate::case::Case;
use crate::checkpoint::{Checkpoint, CheckpointView};
use crate::health::Health;
use crate::output::{LeftTank, RunSummary, WorstDensity};
use crate::probes::{ProbeSeries, Probing};
use crate::sph::Simulation;
use crate::util::sys;
use glam::DVec2;
pub use interrupt::interrupted;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// Why a session stopped advancing.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// It reached the time it was asked to reach.
    Reached,
    /// An observer asked it to stop (Ctrl-C); the state is whole, between two steps.
    Interrupted,
    /// A health check failed (or an observer could not write): what, where, when. The probe
    /// series ends at the last healthy sample.
    Failed(String),
}

/// What a finished run leaves: its probe series, its summary and the solver's last state.
pub struct RunOutput<V: Probing = DVec2> {
    pub series: ProbeSeries,
    pub summary: RunSummary,
    pub sim: Simulation<V>,
}

/// A case in progress: the solver and everything the run accumulates around it.
pub struct Session<V: Probing = DVec2> {
    case: Case,
    sim: Simulation<V>,
    probes: V::Probes,
    health: Health<V>,
    series: ProbeSeries,
    /// Index of the next probe sample, at time next_sample · output_interval.
    next_sample: u64,
    mass_start: f64,
    max_energy_growth: f64,
    /// Wall-clock seconds of earlier legs of a resumed run.
    wall_before: f64,
    /// Time spent advancing in this process.
    busy: Duration,
    /// CPU ticks of the process when this session first advanced.
    cpu_start: Option<Option<u64>>,
    /// The stretch of time being advanced over, to a probe sample or an observed time.
    leg: Option<Leg>,
    /// Times an observer wants to see, not yet reached, in order.
    pending: Vec<f64>,
}

/// Advancing to `target`, within `tolerance` (fixed from dt when the leg starts, so that a
/// resumed run lands where an uninterrupted one does).
#[derive(Clone, Copy, Debug)]
struct Leg {
    target: f64,
    tolerance: f64,
    sample: bool,
}

impl<V: Probing> Session<V> {
    /// Sets `case` up at t = 0 in this session's dimension and records the first probe sample
    /// ([`Session::start`] in the plane).
    pub fn set_up(case: Case) -> Self {
        let sim = V::set_up(&case);
        let probes = V::probes(&case);
        let mut series = ProbeSeries {
            names: V::probe_names(&probes).to_vec(),
            ..ProbeSeries::default()
        };
        series.times.push(sim.t);
        series.values.push(V::sample(&probes, &sim));
        Self {
            health: Health::new(&case, &sim),
            mass_start: sim.fluid.mass * sim.fluid.len() as f64,
            case,
            sim,
            probes,
            series,
            next_sample: 1,
            max_energy_growth: 0.0,
            wall_before: 0.0,
            busy: Duration::ZERO,
            cpu_start: None,
            leg: None,
            pending: Vec::new(),
        }
    }

    pub fn case(&self) -> &Case {
        &self.case
    }

    pub fn sim(&self) -> &Simulation<V> {
        &self.sim
    }

    /// The probe samples so far.
    pub fn series(&self) -> &ProbeSeries {
        &self.series
    }

    /// Wall-clock seconds spent advancing this run, earlier legs of a resumed run included.
    pub fn wall_seconds(&self) -> f64 {
        self.wall_before + self.busy.as_secs_f64()
    }

    /// Wall-clock seconds spent advancing in this process.
    pub fn busy(&self) -> Duration {
        self.busy
    }

    /// Advances to `until`, telling `observer` as it goes, and then why it stopped.
    pub fn run_to(&mut self, until: f64, observer: &mut impl Observer<V>) -> Stop {
        let stop = self.advance_to(until, observer);
        match (observer.stopped(self, &stop), stop) {
            (Ok(()), stop) => stop,
            (Err(e), Stop::Failed(f)) => Stop::Failed(format!("{f}; {e}")),
            (Err(e), _) => Stop::Failed(e),
        }
    }

    /// [`Session::run_to`], then the run's output.
    pub fn run_to_end(mut self, until: f64, observer: &mut impl Observer<V>) -> RunOutput<V> {
        let stop = self.run_to(until, observer);
        self.into_output(&stop)
    }

    fn advance_to(&mut self, until: f64, observer: &mut impl Observer<V>) -> Stop {
        let started = Instant::now();
        self.cpu_start.get_or_insert_with(sys::cpu_ticks);
        let now = self.sim.t;
        let mut times: Vec<f64> = observer
            .times()
            .into_iter()
            .chain(self.pending.drain(..))
            .filter(|t| t.is_finite() && *t >= now && *t <= until)
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        self.pending = times;
        let result = if self.take_observed(now) {
            observer.observe(self)
        } else {
            Ok(())
        };
        self.busy += started.elapsed();
        if let Err(e) = result {
            return Stop::Failed(e);
        }
        loop {
            if let Some(stop) = self.step(until, observer) {
                return stop;
            }
        }
    }

    /// Takes at most one time step towards `until` (shortened to land exactly on the next probe
    /// sample or observed time), and does what is due there: the health check, the probe sample,
    /// the observer's calls. Returns why the session stopped, if it did. The explorer calls this
    /// between its commands; [`Session::run_to`] calls it until it returns a [`Stop`].
    pub fn step(&mut self, until: f64, observer: &mut impl Observer<V>) -> Option<Stop> {
        let started = Instant::now();
        self.cpu_start.get_or_insert_with(sys::cpu_ticks);
        let stop = self.step_inner(until, observer);
        self.busy += started.elapsed();
        stop
    }

    fn step_inner(&mut self, until: f64, observer: &mut impl Observer<V>) -> Option<Stop> {
        let interval = self.case.spec.time.output_interval;
        let leg = match self.leg {
            Some(leg) => leg,
            None => {
                // Output times are k · interval, computed from k so that rounding does not
                // accumulate.
                let sample = round_time(self.next_sample as f64 * interval).min(until);
                if sample <= self.sim.t && self.sim.t >= until {
                    return Some(Stop::Reached);
                }
                let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * interval;
                let observe = self
                    .pending
                    .first()
                    .copied()
                    .filter(|&t| t < sample && !same(t, sample));
                let leg = Leg {
                    target: observe.unwrap_or(sample),
                    tolerance: 1e-9 * self.sim.dt.max(1e-12),
                    sample: observe.is_none(),
                };
                self.leg = Some(leg);
                leg
            }
        };
        let mut flow = ControlFlow::Continue(());
        if self.sim.t < leg.target - leg.tolerance {
            self.sim.dt = self.sim.dt.min(leg.target - self.sim.t);
            self.sim.step();
            if (self.sim.t - leg.target).abs() <= leg.tolerance {
                self.sim.t = leg.target;
            }
            self.health.after_step(&self.sim);
            // A collapsing dt would take forever to reach the target: stop now, the check
            // below says why.
            flow = self.health.stop_if_collapsed(&self.sim);
            if flow.is_continue() {
                flow = observer.after_step(self);
            }
            if flow.is_continue() && self.sim.t < leg.target - leg.tolerance {
                return None;
            }
        }
        // The leg's end (or a stop requested mid-leg): the full health check.
        self.leg = None;
        let growth = self.health.energy_growth(&self.sim);
        self.max_energy_growth = self.max_energy_growth.max(growth);
        if let Err(m) = self.health.check_with_energy_growth(&self.sim, growth) {
            return Some(Stop::Failed(format!("at t = {:.6} s: {m}", self.sim.t)));
        }
        // A stop that comes with the leg's last step still takes the sample due there: a run
        // resumed from here would otherwise take it before its first step, from wall pressures
        // that the checkpoint does not hold (they are recomputed in every step).
        let reached = self.sim.t >= leg.target - leg.tolerance;
        if flow.is_break() && !reached {
            return Some(Stop::Interrupted);
        }
        let mut result = Ok(());
        if leg.sample {
            self.series.times.push(self.sim.t);
            self.series.values.push(V::sample(&self.probes, &self.sim));
            self.next_sample += 1;
            result = observer.sampled(self, until);
        }
        if self.take_observed(self.sim.t) {
            result = result.and(observer.observe(self));
        }
        if let Err(e) = result {
            return Some(Stop::Failed(e));
        }
        if flow.is_break() {
            return Some(Stop::Interrupted);
        }
        (leg.sample && leg.target >= until).then_some(Stop::Reached)
    }

    /// Removes the pending observed times that fall on `t` (within a billionth of the output
    /// interval); whether there was one.
    fn take_observed(&mut self, t: f64) -> bool {
        let tol = 1e-9 * self.case.spec.time.output_interval;
        let n = self
            .pending
            .iter()
            .take_while(|&&p| (p - t).abs() <= tol || p < t)
            .count();
        self.pending.drain(..n);
        n > 0
    }

    /// What run.json records of the run so far, which stopped for `stop`.
    pub fn summary(&self, stop: &Stop) -> RunSummary {
        let (case, sim) = (&self.case, &self.sim);
        let domain = V::domain(case);
        let free = sim.free_placements();
        let particles_outside = sim
            .fluid
            .pos
            .iter()
            .filter(|&&p| V::penetration(&domain, p, sim.t, &free) != 0.0)
            .count();
        let w = sim.stats.worst_density;
        let air_particles = sim.air_phase().map_or(0, |a| a.gas.len());
        let wall_seconds = self.wall_seconds();
        // Whole ticks, subtracted before dividing, so that 23.16 s does not print as 23.159999...
        let cpu_seconds = self
            .cpu_start
            .flatten()
            .zip(sys::cpu_ticks())
            .map(|(a, b)| b.saturating_sub(a) as f64 / 100.0);
        RunSummary {
            case: case.name().to_string(),
            case_file: case.origin(),
            dx: case.dx(),
            h: case.h(),
            c0: case.c0(),
            kernel: format!("{:?}", case.spec.resolution.kernel),
            fluid_particles: sim.fluid.len(),
            air_particles,
            air_sound_speed: case.spec.effects.air.as_ref().map(|a| a.sound_speed),
            wall_particles: sim.walls.len(),
            steps: sim.steps,
            neighbour_rebuilds: sim.neighbourhood().rebuilds(),
            wall_seconds,
            cpu_seconds,
            sim_seconds: sim.t,
            dt_start: self.health.save().dt_start,
            dt_min: sim.stats.dt_min,
            dt_max: sim.stats.dt_max,
            max_density_error: sim.stats.max_density_error,
            worst_density: WorstDensity {
                deviation: w.deviation,
                particle: w.id,
                x: w.pos[0],
                y: w.pos[1],
                z: (V::DIM == 3).then(|| w.pos[2]),
                t: w.t,
            },
            mass_start: self.mass_start,
            mass_end: sim.fluid.mass * sim.fluid.len() as f64,
            left_tank: {
                let l = sim.departures();
                let mass = sim.fluid.mass * l.particles as f64;
                LeftTank {
                    particles: l.particles,
                    mass,
                    fraction: mass / self.mass_start,
                    over_left_wall: l.over_left,
                    over_right_wall: l.particles - l.over_left,
                    first_t: (l.particles > 0).then_some(l.first),
                    last_t: (l.particles > 0).then_some(l.last),
                }
            },
            particles_outside,
            // Water and air particles: both are stepped and both cost pair sums.
            particle_steps_per_second: (sim.fluid.len() + air_particles) as f64 * sim.steps as f64
                / wall_seconds,
            interrupted: *stop == Stop::Interrupted,
            signal: (*stop == Stop::Interrupted)
                .then(interrupt::received)
                .flatten()
                .map(interrupt::name),
            max_energy_growth: self.max_energy_growth,
            failure: match stop {
                Stop::Failed(f) => Some(f.clone()),
                _ => None,
            },
            effects: case.effect_names().iter().map(|s| s.to_string()).collect(),
            threads: rayon::current_num_threads(),
            isa: sim.isa().name().to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// The run's output after it stopped for `stop`.
    pub fn into_output(self, stop: &Stop) -> RunOutput<V> {
        let summary = self.summary(stop);
        RunOutput {
            series: self.series,
            summary,
            sim: self.sim,
        }
    }
}

/// Runs in the plane: started by a name that needs no dimension, and checkpointed.
impl Session<DVec2> {
    /// Sets `case` up at t = 0 and records the first probe sample.
    pub fn start(case: Case) -> Self {
        Self::set_up(case)
    }

    /// Takes up a checkpointed run of `case`: the case file must be the one the checkpoint was
    /// made from, and the run then continues exactly as if it had never stopped.
    pub fn resume(case: Case, checkpoint: Checkpoint) -> Result<Self, String> {
        if checkpoint.case_source != case.source {
            return Err(format!(
                "{} has changed since the checkpoint was written: resuming would mix two cases",
                case.path.display()
            ));
        }
        if checkpoint.dx != case.dx() {
            return Err(format!(
                "the checkpoint was made at dx = {} m, the case now says {} m",
                checkpoint.dx,
                case.dx()
            ));
        }
        let mut session = Self::set_up(case);
        if checkpoint.series.names != session.series.names {
            return Err("the checkpoint's probes differ from the case's".into());
        }
        session.sim.restore(checkpoint.solver)?;
        session.health.restore(checkpoint.health);
        session.series = checkpoint.series;
        session.next_sample = checkpoint.next_sample;
        session.mass_start = checkpoint.mass_start;
        session.max_energy_growth = checkpoint.max_energy_growth;
        session.wall_before = checkpoint.wall_seconds;
        Ok(session)
    }

    /// Everything a resumed run needs, with the probe series so far, borrowed from the session:
    /// writing it copies nothing.
    pub fn checkpoint_view(&self) -> CheckpointView<'_> {
        CheckpointView {
            // Where the case came from, in full: the checkpoint may be resumed elsewhere.
            case_path: self.case.origin().into(),
            case_source: &self.case.source,
            case_data: &self.case.data,
            dx: self.case.dx(),
            solver: self.sim.view(),
            health: self.health.save(),
            next_sample: self.next_sample,
            series: &self.series,
            mass_start: self.mass_start,
            max_energy_growth: self.max_energy_growth,
            wall_seconds: self.wall_seconds(),
        }
    }

    /// [`Session::checkpoint_view`] as an owned copy.
    pub fn checkpoint(&self) -> Checkpoint {
        self.checkpoint_view().to_checkpoint()
    }
}

/// Rounds a sampling time to the nanosecond so that probes.csv reads 0.7, not 0.7000000000000001.
fn round_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}
