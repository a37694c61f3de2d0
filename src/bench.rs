//! `sphlab bench`: what a time step costs, phase by phase, at several particle counts and thread
//! counts, with throughput (particle-steps and neighbour pairs per second), the probes' share, and
//! memory per fluid particle. It prints a table and writes bench.json.
//!
//! Every configuration starts from the case's initial state (or, with `--from T`, from its state
//! at t = T, computed once per resolution), so that the 1- and 2-thread runs of
//! one resolution do exactly the same arithmetic (the solver is bit-for-bit thread-independent)
//! and their times compare work for work. After a warm-up each measured step is timed by phase
//! ([`Simulation::step_timed`]). Throughput, scaling exponents and parallel efficiencies use the
//! median step time, which a busy shared machine disturbs less than the mean; the per-phase means
//! (which add up to the mean step) are in the table and bench.json as well.

use crate::case::Case;
use crate::health::Health;
use crate::output::write_atomic;
use crate::probes::Probing;
use crate::run::{Session, Stop};
use crate::sph::space::Vector;
use crate::sph::{Phase, PhaseTimes, Simulation, SolverState};
use crate::util::args::{parse_count, parse_dx_list, parse_threads};
use crate::util::stats::{fit_power_law, median};
use crate::util::sys;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Fluid particle counts of the default resolutions.
pub const DEFAULT_SIZES: [f64; 3] = [5e3, 20e3, 80e3];

/// Default measured work per configuration, in particle-steps: 2000 steps at 5k particles, 500 at
/// 20k, 125 at 80k (the whole default bench takes about a minute and a half on 2 cores today).
pub const DEFAULT_PARTICLE_STEPS: f64 = 10e6;

/// Exit code for bad arguments.
const BAD_INPUT: u8 = 2;

/// What to measure.
#[derive(Clone, Debug)]
pub struct Options {
    pub dx_list: Vec<f64>,
    /// Measured steps for every resolution; None: [`default_steps`].
    pub steps: Option<u64>,
    pub warmup: u64,
    /// Simulated time to advance, untimed, before the warm-up [s]: 0 measures from rest, later
    /// times a developed flow (with its list rebuilds and wall impacts).
    pub from: f64,
    pub threads: Vec<usize>,
    pub out: PathBuf,
}

impl Options {
    /// Parses the command line's strings; every error is one line (exit code 2).
    pub fn parse(
        case: &Case,
        dx_list: Option<&str>,
        steps: Option<&str>,
        warmup: &str,
        from: &str,
        threads: &str,
        out: Option<PathBuf>,
    ) -> Result<Self, String> {
        let from: f64 = from
            .trim()
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| format!("--from takes a time in seconds ≥ 0, got {from:?}"))?;
        if from > case.spec.time.end {
            return Err(format!(
                "--from {from} s lies beyond the case's end time, {} s (time.end)",
                case.spec.time.end
            ));
        }
        let dx_list = match dx_list {
            None => default_dx_list(case),
            Some(list) => parse_dx_list(list)?,
        };
        for &dx in &dx_list {
            case.clone()
                .with_dx(dx)
                .map_err(|e| format!("--dx-list {dx}: {}", e.message))?;
        }
        let count = parse_count;
        let steps = steps.map(|s| count("--steps", s, 1)).transpose()?;
        let warmup = count("--warmup", warmup, 0)?;
        let mut thread_counts = Vec::new();
        for item in threads.split(',') {
            let n = parse_threads("--threads-list", item)?;
            if !thread_counts.contains(&n) {
                thread_counts.push(n);
            }
        }
        Ok(Self {
            dx_list,
            steps,
            warmup,
            from,
            threads: thread_counts,
            out: out.unwrap_or_else(|| Path::new("out").join("bench")),
        })
    }
}

/// Spacings giving about [`DEFAULT_SIZES`] fluid particles: dx = sqrt(fluid area / N) in the
/// plane, cbrt(fluid volume / N) in space, rounded to 3 significant digits (dam_break: 0.00292,
/// 0.00146, 0.00073, i.e. L/50, L/100, L/200; dam_break_3d: 0.0524, 0.033, 0.0208).
pub fn default_dx_list(case: &Case) -> Vec<f64> {
    let spec = &case.spec;
    let (size, dims) = if spec.dimensions == 3 {
        (spec.fluid_volume(), 3.0)
    } else {
        (spec.fluid_area(), 2.0)
    };
    DEFAULT_SIZES
        .iter()
        .map(|n| round_sig((size / n).powf(1.0 / dims), 3))
        .collect()
}

/// Measured steps for a resolution: [`DEFAULT_PARTICLE_STEPS`] of work, 20 to 2000 steps.
pub fn default_steps(fluid_particles: usize) -> u64 {
    (DEFAULT_PARTICLE_STEPS / fluid_particles.max(1) as f64)
        .round()
        .clamp(20.0, 2000.0) as u64
}

fn round_sig(x: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// One value per phase of a step, in the order they run.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PerPhase {
    pub neighbours: f64,
    pub wall_pressure: f64,
    pub forces: f64,
    pub density_rate: f64,
    pub integrate: f64,
    pub time_step: f64,
}

impl PerPhase {
    fn from_fn(mut f: impl FnMut(Phase) -> f64) -> Self {
        Self {
            neighbours: f(Phase::Neighbours),
            wall_pressure: f(Phase::WallPressure),
            forces: f(Phase::Forces),
            density_rate: f(Phase::DensityRate),
            integrate: f(Phase::Integrate),
            time_step: f(Phase::TimeStep),
        }
    }

    fn get(&self, phase: Phase) -> f64 {
        match phase {
            Phase::Neighbours => self.neighbours,
            Phase::WallPressure => self.wall_pressure,
            Phase::Forces => self.forces,
            Phase::DensityRate => self.density_rate,
            Phase::Integrate => self.integrate,
            Phase::TimeStep => self.time_step,
        }
    }
}

/// Step time statistics over the measured steps [s].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StepSeconds {
    pub mean: f64,
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

/// Neighbour pairs within the kernel support (i ≠ j, each ordered pair once: i's neighbour j),
/// counted once after the warm-up, and the candidates the cell search visits to find them.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Pairs {
    pub fluid_fluid: u64,
    pub fluid_wall: u64,
    pub fluid_fluid_per_particle: f64,
    pub fluid_wall_per_particle: f64,
    /// Entries of the neighbour lists, fluid and wall: what the loops visit.
    pub candidates: u64,
    /// Share of candidates within the support: what the lists' skin does not waste.
    pub hit_ratio: f64,
    /// Pair evaluations per step: forces (each fluid pair once, for both particles, and the wall
    /// neighbours), wall pressure (each fluid–wall pair seen from the wall), density rate (as the
    /// forces): fluid_fluid + 3·fluid_wall.
    pub evaluations_per_step: u64,
}

/// One probe sample (all the case's probes) and one health check, which a run does once per
/// output interval, and their cost spread over the steps of an interval.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Probes {
    pub count: usize,
    pub seconds_per_sample: f64,
    pub health_seconds_per_check: f64,
    pub output_interval: f64,
    /// output_interval / mean dt of the measured steps.
    pub steps_per_sample: f64,
    /// (sample + check) / steps_per_sample.
    pub seconds_per_step: f64,
}

/// Memory, two ways. `solver_*`: the capacities of the solver's vectors (exact, what the data
/// structures cost). `rss_*`: the process's resident memory, from /proc/self/status, around the
/// build and run of this configuration (includes the set-up's temporaries, the allocator's slack
/// and the thread stacks touched; `peak_*` needs the kernel's peak reset, else it is null).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Memory {
    pub solver_fluid_bytes: usize,
    pub solver_wall_bytes: usize,
    pub solver_rates_bytes: usize,
    pub solver_neighbour_bytes: usize,
    pub solver_scratch_bytes: usize,
    pub solver_bytes: usize,
    pub solver_bytes_per_fluid_particle: f64,
    /// The same over fluid and wall particles together (walls outnumber the water in space).
    pub solver_bytes_per_particle: f64,
    /// VmRSS after the measured steps minus VmRSS before the build.
    pub rss_growth_bytes: Option<i64>,
    pub rss_growth_bytes_per_fluid_particle: Option<f64>,
    /// VmHWM after the measured steps (the peak having been reset before the build) minus VmRSS
    /// before the build.
    pub peak_rss_growth_bytes: Option<i64>,
    pub peak_rss_bytes_per_fluid_particle: Option<f64>,
}

/// One resolution on one thread count.
#[derive(Clone, Debug, Serialize)]
pub struct Config {
    pub dx: f64,
    pub fluid_particles: usize,
    pub wall_particles: usize,
    pub threads: usize,
    pub warmup_steps: u64,
    pub steps: u64,
    /// Simulated time at the start and end of the measured steps [s].
    pub t_start: f64,
    pub t_end: f64,
    pub dt_mean: f64,
    pub seconds_per_step_mean: PerPhase,
    pub seconds_per_step_median: PerPhase,
    pub step_seconds: StepSeconds,
    pub probes: Probes,
    /// From the median step.
    pub particle_steps_per_second: f64,
    pub pairs: Pairs,
    /// pairs.evaluations_per_step / median step.
    pub pair_evaluations_per_second: f64,
    /// (fluid_fluid + fluid_wall) / mean forces phase.
    pub forces_pairs_per_second: f64,
    /// (fluid_fluid + fluid_wall) / mean density-rate phase.
    pub density_pairs_per_second: f64,
    pub memory: Memory,
    /// Neighbour-list rebuilds during the measured steps (they happen when particles may have
    /// closed in by the lists' skin: rarely near t = 0, every few steps in a developed flow).
    pub neighbour_rebuilds: u64,
    /// One rebuild (sort by cell, permutation, lists), forced after the measured steps: the
    /// median of a few [s].
    pub rebuild_seconds: f64,
    /// CPU time this process got during the measured steps over threads × wall time: well below
    /// 1 means other work on the machine took our cores (rayon's idle threads also spin, so
    /// near 1 does not prove that every thread worked). None when the measured steps took under
    /// half a second (too short for 10 ms CPU ticks).
    pub cpu_share: Option<f64>,
    /// CPU time of the process per measured step (same condition). On 1 thread this is the
    /// step's work undisturbed by waiting for the core, whatever else runs on the machine.
    pub cpu_seconds_per_step: Option<f64>,
    /// The machine's 1-minute load average before and after the measured steps.
    pub load_average: Option<[f64; 2]>,
}

/// Time per step against N, T ∝ N^exponent, least squares in log–log over the resolutions.
#[derive(Clone, Debug, Serialize)]
pub struct Exponent {
    pub threads: usize,
    /// From the median steps.
    pub exponent: f64,
    /// From the fastest step of each size: the least disturbed by other work.
    pub exponent_fastest_steps: f64,
    /// From the CPU time per step (1 thread only: with more, idle threads' spinning counts too).
    pub exponent_cpu_time: Option<f64>,
    pub sizes: usize,
}

/// T1 / (p · Tp) at one resolution.
#[derive(Clone, Debug, Serialize)]
pub struct Efficiency {
    pub dx: f64,
    pub fluid_particles: usize,
    pub threads: usize,
    /// Of the median step.
    pub efficiency: f64,
    /// Of the fastest step.
    pub efficiency_fastest_steps: f64,
    /// Of each phase's mean.
    pub per_phase: PerPhase,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub case: String,
    /// 2 in the plane, 3 in space.
    pub dimensions: usize,
    pub case_file: String,
    pub version: String,
    /// Cores the process may use (std::thread::available_parallelism).
    pub cpus: usize,
    pub statistic: String,
    pub configs: Vec<Config>,
    pub exponents: Vec<Exponent>,
    pub parallel_efficiency: Vec<Efficiency>,
}

/// Runs every configuration in the case's dimension; `log` hears what is being measured.
pub fn run(
    case: &Case,
    opts: &Options,
    log: impl FnMut(&str) + Send,
) -> Result<Report, (u8, String)> {
    if case.spec.dimensions == 3 {
        run_in::<glam::DVec3>(case, opts, log)
    } else {
        run_in::<glam::DVec2>(case, opts, log)
    }
}

fn run_in<V: Probing>(
    case: &Case,
    opts: &Options,
    mut log: impl FnMut(&str) + Send,
) -> Result<Report, (u8, String)> {
    let mut pools = Vec::new();
    for &n in &opts.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| (1, format!("cannot start {n} worker threads: {e}")))?;
        pools.push(pool);
    }
    let mut configs = Vec::new();
    for &dx in &opts.dx_list {
        let case = case
            .clone()
            .with_dx(dx)
            .map_err(|e| (BAD_INPUT, format!("--dx-list {dx}: {}", e.message)))?;
        // A developed flow is computed once, on the most threads, and every thread count
        // starts from it (a checkpoint's state: the same bits as an uninterrupted run).
        let start = if opts.from > 0.0 {
            log(&format!(
                "dx = {dx} m: advancing to t = {} s (untimed) ...",
                opts.from
            ));
            let pool = pools.iter().max_by_key(|p| p.current_num_threads());
            Some(
                pool.expect("at least one thread count")
                    .install(|| developed::<V>(&case, opts.from))?,
            )
        } else {
            None
        };
        for pool in &pools {
            configs.push(pool.install(|| measure::<V>(&case, opts, start.as_ref(), &mut log))?);
        }
    }
    let exponents = opts
        .threads
        .iter()
        .filter_map(|&threads| {
            let points = |f: fn(&StepSeconds) -> f64| -> Vec<(f64, f64)> {
                configs
                    .iter()
                    .filter(|c| c.threads == threads)
                    .map(|c| (c.fluid_particles as f64, f(&c.step_seconds)))
                    .collect()
            };
            let median = points(|s| s.median);
            let cpu: Option<Vec<(f64, f64)>> = configs
                .iter()
                .filter(|c| c.threads == threads)
                .map(|c| Some((c.fluid_particles as f64, c.cpu_seconds_per_step?)))
                .collect();
            Some(Exponent {
                threads,
                exponent: fit_exponent(&median)?,
                exponent_fastest_steps: fit_exponent(&points(|s| s.min))?,
                exponent_cpu_time: cpu
                    .filter(|_| threads == 1)
                    .and_then(|pts| fit_exponent(&pts)),
                sizes: median.len(),
            })
        })
        .collect();
    let mut parallel_efficiency = Vec::new();
    for one in configs.iter().filter(|c| c.threads == 1) {
        for c in configs.iter().filter(|c| c.dx == one.dx && c.threads > 1) {
            let p = c.threads as f64;
            parallel_efficiency.push(Efficiency {
                dx: c.dx,
                fluid_particles: c.fluid_particles,
                threads: c.threads,
                efficiency: one.step_seconds.median / (p * c.step_seconds.median),
                efficiency_fastest_steps: one.step_seconds.min / (p * c.step_seconds.min),
                per_phase: PerPhase::from_fn(|ph| {
                    one.seconds_per_step_mean.get(ph) / (p * c.seconds_per_step_mean.get(ph))
                }),
            });
        }
    }
    Ok(Report {
        case: case.name().to_string(),
        dimensions: V::DIM,
        case_file: case.path.display().to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        cpus: std::thread::available_parallelism().map_or(0, |n| n.get()),
        statistic: "throughput, exponents and parallel efficiency use the median step time; \
                    per-phase figures are means (they add up to the mean step)"
            .to_string(),
        configs,
        exponents,
        parallel_efficiency,
    })
}

/// The case's state at time `t`, after a healthy run there.
fn developed<V: Probing>(case: &Case, t: f64) -> Result<SolverState<V>, (u8, String)> {
    let mut session = Session::<V>::set_up(case.clone());
    match session.run_to(t, &mut ()) {
        Stop::Failed(m) => Err((1, format!("{}: {m}", case.name()))),
        _ => Ok(session.sim().save()),
    }
}

/// Builds the case (from `start` if given), warms up, times the measured steps, then the
/// probes, and takes stock of the memory. Runs on the current rayon pool.
fn measure<V: Probing>(
    case: &Case,
    opts: &Options,
    start: Option<&SolverState<V>>,
    log: &mut impl FnMut(&str),
) -> Result<Config, (u8, String)> {
    release_free_memory();
    let rss_before = sys::status_bytes("VmRSS");
    // Linux: writing 5 to clear_refs resets VmHWM to the current RSS.
    let peak_reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
    let mut sim = V::set_up(case);
    if let Some(state) = start {
        sim.restore(state.clone()).map_err(|e| (1, e))?;
    }
    let health = Health::new(case, &sim);
    let n = sim.fluid.len();
    let steps = opts.steps.unwrap_or_else(|| default_steps(n));
    let threads = rayon::current_num_threads();
    log(&format!(
        "dx = {} m, {threads} thread(s): {n} fluid + {} wall particles, from t = {} s, {} \
         warm-up + {steps} measured steps",
        case.dx(),
        sim.walls.len(),
        sim.t,
        opts.warmup
    ));
    for _ in 0..opts.warmup {
        sim.step();
    }
    let pairs = count_pairs(&sim);
    let t_start = sim.t;
    let rebuilds_before = sim.neighbourhood().rebuilds();
    let mut per_step = Vec::with_capacity(steps as usize);
    let load_before = sys::load_average();
    let cpu_before = sys::cpu_seconds();
    let started = Instant::now();
    for _ in 0..steps {
        let mut times = PhaseTimes::default();
        sim.step_timed(&mut times);
        per_step.push(times);
    }
    let wall = started.elapsed().as_secs_f64();
    // CPU time comes in 10 ms ticks: only say something over half a second or more.
    let cpu = cpu_before
        .zip(sys::cpu_seconds())
        .filter(|_| wall >= 0.5)
        .map(|(a, b)| b - a);
    let cpu_share = cpu.map(|c| c / (wall * threads as f64));
    let load = load_before.zip(sys::load_average()).map(|(a, b)| [a, b]);
    let t_end = sim.t;
    let neighbour_rebuilds = sim.neighbourhood().rebuilds() - rebuilds_before;
    health
        .check(&sim)
        .map_err(|m| (1, format!("{}: at t = {:.6} s: {m}", case.name(), sim.t)))?;
    let rebuild_seconds = median((0..3).map(|_| {
        let started = Instant::now();
        sim.rebuild_neighbours();
        started.elapsed().as_secs_f64()
    }));
    let probes = time_probes(case, &sim, &health, (t_end - t_start) / steps as f64);
    let solver = sim.memory_use();
    let rss_after = sys::status_bytes("VmRSS");
    let hwm_after = sys::status_bytes("VmHWM");
    let per_particle = |b: i64| b as f64 / n as f64;
    let rss_growth = rss_before.zip(rss_after).map(|(a, b)| b - a);
    let peak_growth = if peak_reset {
        rss_before.zip(hwm_after).map(|(a, b)| b - a)
    } else {
        None
    };
    let memory = Memory {
        solver_fluid_bytes: solver.fluid,
        solver_wall_bytes: solver.walls,
        solver_rates_bytes: solver.rates,
        solver_neighbour_bytes: solver.neighbours,
        solver_scratch_bytes: solver.scratch,
        solver_bytes: solver.total(),
        solver_bytes_per_fluid_particle: solver.total() as f64 / n as f64,
        solver_bytes_per_particle: solver.total() as f64 / (n + sim.walls.len()) as f64,
        rss_growth_bytes: rss_growth,
        rss_growth_bytes_per_fluid_particle: rss_growth.map(per_particle),
        peak_rss_growth_bytes: peak_growth,
        peak_rss_bytes_per_fluid_particle: peak_growth.map(per_particle),
    };
    let mean =
        PerPhase::from_fn(|ph| per_step.iter().map(|t| t.seconds(ph)).sum::<f64>() / steps as f64);
    let median_phase = PerPhase::from_fn(|ph| median(per_step.iter().map(|t| t.seconds(ph))));
    let totals: Vec<f64> = per_step.iter().map(PhaseTimes::total).collect();
    let step_seconds = StepSeconds {
        mean: totals.iter().sum::<f64>() / steps as f64,
        median: median(totals.iter().copied()),
        min: totals.iter().copied().fold(f64::INFINITY, f64::min),
        max: totals.iter().copied().fold(0.0, f64::max),
    };
    let local = (pairs.fluid_fluid + pairs.fluid_wall) as f64;
    Ok(Config {
        dx: case.dx(),
        fluid_particles: n,
        wall_particles: sim.walls.len(),
        threads,
        warmup_steps: opts.warmup,
        steps,
        t_start,
        t_end,
        dt_mean: (t_end - t_start) / steps as f64,
        seconds_per_step_mean: mean,
        seconds_per_step_median: median_phase,
        step_seconds,
        probes,
        particle_steps_per_second: n as f64 / step_seconds.median,
        pairs,
        pair_evaluations_per_second: pairs.evaluations_per_step as f64 / step_seconds.median,
        forces_pairs_per_second: local / mean.forces,
        density_pairs_per_second: local / mean.density_rate,
        memory,
        neighbour_rebuilds,
        rebuild_seconds,
        cpu_share,
        cpu_seconds_per_step: cpu.map(|c| c / steps as f64),
        load_average: load,
    })
}

/// Times one probe sample and one health check (the median of a few of each).
fn time_probes<V: Probing>(
    case: &Case,
    sim: &Simulation<V>,
    health: &Health<V>,
    dt_mean: f64,
) -> Probes {
    const REPEATS: usize = 5;
    let set = V::probes(case);
    let mut sample = Vec::new();
    let mut check = Vec::new();
    for _ in 0..REPEATS {
        let started = Instant::now();
        std::hint::black_box(V::sample(&set, sim));
        sample.push(started.elapsed().as_secs_f64());
        let started = Instant::now();
        std::hint::black_box(health.check(sim)).ok();
        check.push(started.elapsed().as_secs_f64());
    }
    let seconds_per_sample = median(sample.into_iter());
    let health_seconds_per_check = median(check.into_iter());
    let output_interval = case.spec.time.output_interval;
    let steps_per_sample = (output_interval / dt_mean).max(1.0);
    Probes {
        count: V::probe_names(&set).len(),
        seconds_per_sample,
        health_seconds_per_check,
        output_interval,
        steps_per_sample,
        seconds_per_step: (seconds_per_sample + health_seconds_per_check) / steps_per_sample,
    }
}

/// Counts the neighbour pairs within the kernel support and the candidates the loops visit to
/// find them: the entries of the solver's neighbour lists.
pub fn count_pairs<V: Vector>(sim: &Simulation<V>) -> Pairs {
    let nb = sim.neighbourhood();
    let h = sim.config().h;
    let support2 = 4.0 * h * h;
    let (fluid, walls) = (&sim.fluid, &sim.walls);
    let mut counts = vec![(0u64, 0u64, 0u64); fluid.len()];
    nb.fluid_lists
        .par_map(&mut counts, |i, near_fluid, near_walls| {
            let x = fluid.pos[i];
            let within = |set: &[V], list: crate::sph::neighbours::Near<'_>| {
                let mut count = 0;
                list.for_each(|j| count += u64::from((x - set[j]).length_squared() < support2));
                count
            };
            (
                within(&fluid.pos, near_fluid),
                within(&walls.pos, near_walls),
                (near_fluid.len() + near_walls.len()) as u64,
            )
        });
    let (ff, fw, candidates) = counts
        .iter()
        .fold((0, 0, 0), |a, c| (a.0 + c.0, a.1 + c.1, a.2 + c.2));
    let n = fluid.len().max(1) as f64;
    // The lists hold each fluid pair once: i's neighbours j and j's neighbour i.
    let listed = ff;
    let ff = 2 * listed;
    Pairs {
        fluid_fluid: ff,
        fluid_wall: fw,
        fluid_fluid_per_particle: ff as f64 / n,
        fluid_wall_per_particle: fw as f64 / n,
        candidates,
        hit_ratio: (listed + fw) as f64 / candidates.max(1) as f64,
        evaluations_per_step: ff + 3 * fw,
    }
}

/// Slope of ln y against ln x by least squares; None with fewer than two distinct x.
pub fn fit_exponent(points: &[(f64, f64)]) -> Option<f64> {
    fit_power_law(points).map(|(p, _)| p)
}

/// Hands the allocator's free pages back to the system, so that resident memory measured next
/// is not hidden in what an earlier configuration freed (glibc keeps freed heap memory).
fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> std::ffi::c_int;
        }
        // SAFETY: malloc_trim only returns free memory of glibc's arenas to the kernel.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// The table `sphlab bench` prints: one row per configuration, then the scaling.
pub fn table(r: &Report) -> String {
    let mut s = String::new();
    let ms = |x: f64| 1e3 * x;
    writeln!(
        s,
        "{} ({}), {} cores available; times in ms per step (phase means; probes = one sample \
         and health check per output interval, spread over its steps)",
        r.case, r.case_file, r.cpus
    )
    .unwrap();
    writeln!(
        s,
        "{:>8} {:>6} {:>6} {:>3} {:>5} | {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7} \
         | {:>7} {:>7} {:>7} | {:>5} {:>5} | {:>4} | {:>7} {:>4}",
        "dx",
        "fluid",
        "walls",
        "thr",
        "steps",
        "neighb",
        "walls",
        "forces",
        "density",
        "integr",
        "dt",
        "probes",
        "total",
        "median",
        "Mpst/s",
        "Mpair/s",
        "nb/part",
        "B/p",
        "B/pRSS",
        "cpu%",
        "rebuild",
        "#rb"
    )
    .unwrap();
    for c in &r.configs {
        let m = &c.seconds_per_step_mean;
        let rss = c
            .memory
            .peak_rss_bytes_per_fluid_particle
            .or(c.memory.rss_growth_bytes_per_fluid_particle)
            .map_or("-".to_string(), |b| format!("{b:.0}"));
        writeln!(
            s,
            "{:>8} {:>6} {:>6} {:>3} {:>5} | {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>7.3} | \
             {:>7.3} {:>7.3} {:>7.3} | {:>7.2} {:>7.1} {:>7.1} | {:>5.0} {:>5} | {:>4} | \
             {:>7.3} {:>4}",
            format!("{}", c.dx),
            c.fluid_particles,
            c.wall_particles,
            c.threads,
            c.steps,
            ms(m.neighbours),
            ms(m.wall_pressure),
            ms(m.forces),
            ms(m.density_rate),
            ms(m.integrate),
            ms(m.time_step),
            ms(c.probes.seconds_per_step),
            ms(c.step_seconds.mean),
            ms(c.step_seconds.median),
            c.particle_steps_per_second / 1e6,
            c.pair_evaluations_per_second / 1e6,
            c.pairs.fluid_fluid_per_particle + c.pairs.fluid_wall_per_particle,
            c.memory.solver_bytes_per_fluid_particle,
            rss,
            c.cpu_share
                .map_or("-".to_string(), |x| format!("{:.0}", 100.0 * x)),
            ms(c.rebuild_seconds),
            c.neighbour_rebuilds
        )
        .unwrap();
    }
    writeln!(
        s,
        "(total excludes probes; Mpst/s = million particle-steps/s and Mpair/s = million pair \
         evaluations/s, both from the median step; nb/part = neighbours per fluid particle; B/p = \
         bytes per fluid particle in the solver's vectors, B/pRSS = peak resident growth; cpu% = \
         CPU time we got / (threads × wall): well below 100, other work took our cores; rebuild = \
         one neighbour-list rebuild (sort + lists) in ms, #rb = rebuilds during the measured steps, \
         counted in neighb: few near t = 0, where the water has not started moving, one every few \
         steps in a developed flow)"
    )
    .unwrap();
    for e in &r.exponents {
        let cpu = e.exponent_cpu_time.map_or(String::new(), |x| {
            format!(", N^{x:.3} from CPU time per step")
        });
        writeln!(
            s,
            "time per step ∝ N^{:.3} on {} thread(s) (least squares in log-log over {} sizes; \
             N^{:.3} from the fastest steps{cpu})",
            e.exponent, e.threads, e.sizes, e.exponent_fastest_steps
        )
        .unwrap();
    }
    for e in &r.parallel_efficiency {
        let p = &e.per_phase;
        writeln!(
            s,
            "parallel efficiency T1/({}·T{}) at {} particles: {:.2} (fastest steps {:.2}; phase \
             means: neighbours {:.2}, walls {:.2}, forces {:.2}, density {:.2}, integrate {:.2}, dt {:.2})",
            e.threads,
            e.threads,
            e.fluid_particles,
            e.efficiency,
            e.efficiency_fastest_steps,
            p.neighbours,
            p.wall_pressure,
            p.forces,
            p.density_rate,
            p.integrate,
            p.time_step
        )
        .unwrap();
    }
    s
}

/// `sphlab bench` once its arguments are parsed: progress on stderr, the table on stdout,
/// OUT/bench.json. Errors carry the exit code.
pub fn main(case: &Case, opts: &Options) -> Result<(), (u8, String)> {
    let report = run(case, opts, |m| eprintln!("{m}"))?;
    print!("{}", table(&report));
    let path = write_json(&opts.out, &report).map_err(|e| {
        (
            1,
            format!("cannot write {}/bench.json: {e}", opts.out.display()),
        )
    })?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// Writes DIR/bench.json atomically and returns its path.
pub fn write_json(dir: &Path, report: &Report) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join("bench.json");
    let json = serde_json::to_string_pretty(report).map_err(std::io::Error::other)?;
    write_atomic(&path, json.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponent_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [5e3, 2e4, 8e4].iter().map(|&n| (n, 3e-7 * n)).collect();
        assert!((fit_exponent(&pts).unwrap() - 1.0).abs() < 1e-12);
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 4.0].iter().map(|&n| (n, n * n)).collect();
        assert!((fit_exponent(&pts).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(fit_exponent(&[(5e3, 1.0)]), None);
        assert_eq!(fit_exponent(&[(5e3, 1.0), (5e3, 2.0)]), None);
    }

    #[test]
    fn rounding() {
        assert_eq!(round_sig(0.0029199999, 3), 0.00292);
        assert_eq!(round_sig(0.00073001, 3), 0.00073);
    }
}
