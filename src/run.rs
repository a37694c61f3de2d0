//! A headless run: set up a case, advance it to an end time, sample its probes at a fixed
//! interval and summarise what happened.

use crate::case::Case;
use crate::health::Health;
use crate::probes::ProbeSet;
use crate::sph::Simulation;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::time::Instant;

/// Probe samples over time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProbeSeries {
    pub names: Vec<String>,
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
}

impl ProbeSeries {
    /// The (t, value) series of one probe.
    pub fn column(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(
            self.times
                .iter()
                .zip(&self.values)
                .map(|(&t, v)| (t, v[k]))
                .collect(),
        )
    }
}

/// What run.json records.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunSummary {
    pub case: String,
    pub case_file: String,
    pub dx: f64,
    pub h: f64,
    pub c0: f64,
    pub kernel: String,
    pub fluid_particles: usize,
    pub wall_particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    /// CPU time the process spent during the run, all threads together (Linux; None
    /// elsewhere). On a shared machine a run that waits for a core adds wall time, not CPU time.
    #[serde(default)]
    pub cpu_seconds: Option<f64>,
    pub sim_seconds: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub max_density_error: f64,
    /// Where and when `max_density_error` was reached.
    pub worst_density: WorstDensity,
    pub mass_start: f64,
    pub mass_end: f64,
    /// Fluid particles outside the tank or inside an obstacle at the end.
    pub particles_outside: usize,
    pub particle_steps_per_second: f64,
    /// The run was stopped before `until` (Ctrl-C); the files hold what was done.
    pub interrupted: bool,
    /// Why a health check stopped the run, if one did; the files hold the healthy part.
    pub failure: Option<String>,
    pub effects: Vec<String>,
    pub threads: usize,
    pub version: String,
}

/// The particle that reached `max_density_error`: signed ρ/ρ0 − 1 (tension < 0), its id, where
/// and when.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorstDensity {
    pub deviation: f64,
    pub particle: u32,
    pub x: f64,
    pub y: f64,
    pub t: f64,
}

pub struct RunOutput {
    pub series: ProbeSeries,
    pub summary: RunSummary,
    pub sim: Simulation,
}

/// Runs `case` to `until` seconds. `progress` is called after every step; returning
/// `ControlFlow::Break` stops the run there, keeping what was done. A failed health check also
/// stops it, with `summary.failure` saying why; the series then ends at the last healthy sample.
pub fn run(
    case: &Case,
    until: f64,
    progress: impl FnMut(&Simulation) -> ControlFlow<()>,
) -> RunOutput {
    run_observed(case, until, &[], progress, |_| {})
}

/// Like [`run`], and `observe` sees the state exactly at each of the times `observe_at` (within
/// [0, until]; unsorted and repeated times are fine), for frames and particle files. Landing on
/// a time between probe samples shortens one step, so an observed run's probes differ from an
/// unobserved one's at round-off level; with no times the run is the same step for step.
pub fn run_observed(
    case: &Case,
    until: f64,
    observe_at: &[f64],
    mut progress: impl FnMut(&Simulation) -> ControlFlow<()>,
    mut observe: impl FnMut(&Simulation),
) -> RunOutput {
    let started = Instant::now();
    let cpu_started = process_cpu_ticks();
    let mut sim = case.build();
    let probes = ProbeSet::from_case(case);
    let domain = case.domain();
    let interval = case.spec.time.output_interval;
    let mass_start = sim.fluid.mass * sim.fluid.len() as f64;
    let mut series = ProbeSeries {
        names: probes.names.clone(),
        ..ProbeSeries::default()
    };
    let mut record = |sim: &Simulation| {
        series.times.push(sim.t);
        series.values.push(probes.sample(sim));
    };
    let mut pending: Vec<f64> = observe_at
        .iter()
        .copied()
        .filter(|t| t.is_finite() && *t >= 0.0 && *t <= until)
        .collect();
    pending.sort_by(f64::total_cmp);
    pending.dedup();
    let mut pending = pending.into_iter().peekable();
    // Times closer than this to a probe sample are observed at that sample.
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * interval;
    record(&sim);
    while let Some(&t) = pending.peek() {
        if !same(t, 0.0) {
            break;
        }
        observe(&sim);
        pending.next();
    }
    let health = Health::new(case, &sim);
    let mut failure = None;
    let mut k = 1u64;
    let interrupted = 'run: loop {
        // Output times are k · interval, computed from k so that rounding does not accumulate.
        let target = round_time(k as f64 * interval).min(until);
        while let Some(&t) = pending.peek() {
            if t >= target || same(t, target) {
                break;
            }
            let stopped = sim.advance_to(t, &mut progress).is_break();
            if let Err(message) = health.check(&sim) {
                failure = Some(format!("at t = {:.6} s: {message}", sim.t));
                break 'run false;
            }
            if stopped {
                break 'run true;
            }
            observe(&sim);
            pending.next();
        }
        let stopped = sim.advance_to(target, &mut progress).is_break();
        if let Err(message) = health.check(&sim) {
            failure = Some(format!("at t = {:.6} s: {message}", sim.t));
            break false;
        }
        if stopped {
            break true;
        }
        record(&sim);
        while let Some(&t) = pending.peek() {
            if !same(t, target) {
                break;
            }
            observe(&sim);
            pending.next();
        }
        if target >= until {
            break false;
        }
        k += 1;
    };
    let wall_seconds = started.elapsed().as_secs_f64();
    // Whole ticks, subtracted before dividing, so that 23.16 s does not print as 23.159999...
    let cpu_seconds = cpu_started
        .zip(process_cpu_ticks())
        .map(|(a, b)| b.saturating_sub(a) as f64 / 100.0);
    let particles_outside = sim
        .fluid
        .pos
        .iter()
        .filter(|&&p| !domain.contains(p))
        .count();
    let summary = RunSummary {
        case: case.name().to_string(),
        case_file: case.path.display().to_string(),
        dx: case.dx(),
        h: case.h(),
        c0: case.c0(),
        kernel: format!("{:?}", case.spec.resolution.kernel),
        fluid_particles: sim.fluid.len(),
        wall_particles: sim.walls.len(),
        steps: sim.steps,
        wall_seconds,
        cpu_seconds,
        sim_seconds: sim.t,
        dt_min: sim.stats.dt_min,
        dt_max: sim.stats.dt_max,
        max_density_error: sim.stats.max_density_error,
        worst_density: {
            let w = sim.stats.worst_density;
            WorstDensity {
                deviation: w.deviation,
                particle: w.id,
                x: w.pos.x,
                y: w.pos.y,
                t: w.t,
            }
        },
        mass_start,
        mass_end: sim.fluid.mass * sim.fluid.len() as f64,
        particles_outside,
        particle_steps_per_second: sim.fluid.len() as f64 * sim.steps as f64 / wall_seconds,
        interrupted,
        failure,
        effects: case.effect_names().iter().map(|s| s.to_string()).collect(),
        threads: rayon::current_num_threads(),
        version: env!("CARGO_PKG_VERSION").to_string(),
    };
    RunOutput {
        series,
        summary,
        sim,
    }
}

/// User + system CPU time of this process so far, from /proc/self/stat (Linux), in ticks.
fn process_cpu_ticks() -> Option<u64> {
    parse_cpu_ticks(&std::fs::read_to_string("/proc/self/stat").ok()?)
}

/// utime and stime are fields 14 and 15 of /proc/PID/stat, in clock ticks of 1/100 s (USER_HZ,
/// 100 on Linux's mainstream architectures). The command name (field 2) is in parentheses and
/// may itself hold spaces and parentheses, so fields are counted after the last ')'.
fn parse_cpu_ticks(stat: &str) -> Option<u64> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace().skip(11);
    let utime: u64 = fields.next()?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    Some(utime + stime)
}

/// Rounds a sampling time to the nanosecond so that probes.csv reads 0.7, not 0.7000000000000001.
fn round_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_time_is_read_after_the_command_name() {
        let stat =
            "4511 (my (odd) prog) R 4507 4507 9579 0 -1 4194304 125 0 0 0 1234 56 0 0 20 0 1";
        assert_eq!(parse_cpu_ticks(stat), Some(1290));
        assert_eq!(parse_cpu_ticks("garbage"), None);
        if cfg!(target_os = "linux") {
            assert!(process_cpu_ticks().is_some());
        }
    }
}
