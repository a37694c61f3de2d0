//! Result files: probes.csv and run.json, written atomically (temporary file, then rename) so
//! that a crash or Ctrl-C never leaves a half-written file behind.

use crate::probes::ProbeSeries;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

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
    /// Air particles (the `air` effect; 0 without).
    #[serde(default)]
    pub air_particles: usize,
    /// The air's sound speed c_a [m/s] (with `air`), which then sets the time step.
    #[serde(default)]
    pub air_sound_speed: Option<f64>,
    pub wall_particles: usize,
    pub steps: u64,
    /// Neighbour-list rebuilds (see src/sph/neighbours.rs), the one at set-up included.
    #[serde(default)]
    pub neighbour_rebuilds: u64,
    pub wall_seconds: f64,
    /// CPU time the process spent during the run, all threads together (Linux; None
    /// elsewhere; the last leg only for a resumed run). On a shared machine a run that waits
    /// for a core adds wall time, not CPU time.
    #[serde(default)]
    pub cpu_seconds: Option<f64>,
    pub sim_seconds: f64,
    /// The first time step, which the health check's min_dt_fraction refers to.
    pub dt_start: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub max_density_error: f64,
    /// Where and when `max_density_error` was reached.
    pub worst_density: WorstDensity,
    pub mass_start: f64,
    /// The water in the tank at the end: mass_start less what left the tank.
    pub mass_end: f64,
    /// The water that left an open tank over its walls (physics: it is no longer simulated).
    #[serde(default)]
    pub left_tank: LeftTank,
    /// Fluid particles outside the tank or inside an obstacle at the end.
    pub particles_outside: usize,
    /// (Water + air particles) × steps / wall-clock seconds.
    pub particle_steps_per_second: f64,
    /// The run was stopped before `until` by a signal; the files hold what was done.
    pub interrupted: bool,
    /// Which signal: Ctrl-C (SIGINT), SIGHUP (the terminal closed) or SIGTERM.
    #[serde(default)]
    pub signal: Option<String>,
    /// Largest growth of kinetic + potential energy beyond the tank motion's work, as a fraction
    /// of the start energy, over the output times (≤ 0 for a dissipative run).
    pub max_energy_growth: f64,
    /// Why a health check stopped the run, if one did; the files hold the healthy part.
    pub failure: Option<String>,
    pub effects: Vec<String>,
    pub threads: usize,
    /// The instruction set of the neighbour loops ("avx2" or "baseline": the same bits).
    #[serde(default)]
    pub isa: String,
    pub version: String,
}

/// Water that left an open tank over the top of its walls, and was dropped from the solver.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LeftTank {
    pub particles: u64,
    /// Their mass [kg per metre of depth], and as a fraction of the water at the start.
    pub mass: f64,
    pub fraction: f64,
    pub over_left_wall: u64,
    pub over_right_wall: u64,
    /// When the first and the last particle left [s] (None if none did).
    pub first_t: Option<f64>,
    pub last_t: Option<f64>,
}

impl LeftTank {
    /// The end-of-run line's words for it; None if no water left.
    pub fn sentence(&self) -> Option<String> {
        let (first, last) = (self.first_t?, self.last_t?);
        Some(format!(
            "{} particles ({:.3} kg/m, {:.3}% of the water) left the tank over its walls between \
             t = {first:.3} and {last:.3} s, {} over the left wall and {} over the right",
            self.particles,
            self.mass,
            100.0 * self.fraction,
            self.over_left_wall,
            self.over_right_wall
        ))
    }
}

/// The particle that reached `max_density_error`: signed ρ/ρ0 − 1 (tension < 0), its id, where
/// and when.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorstDensity {
    pub deviation: f64,
    pub particle: u32,
    pub x: f64,
    pub y: f64,
    /// In space (y is then across).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
    pub t: f64,
}

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |f| f.write_all(bytes)).map(|_| ())
}

/// Writes what `write` produces to `path` through a temporary file in the same folder, buffered,
/// so that a large file streams to disk without being assembled in memory. Returns its size.
/// The temporary file is this process's own (two processes writing one path never mix their
/// bytes) and is removed if anything fails, a full disk included: the file at `path` is then the
/// one that was there before.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<u64> {
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let written = (|| {
        let mut f = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(&tmp)?);
        write(&mut f)?;
        let f = f.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        let size = f.metadata()?.len();
        std::fs::rename(&tmp, path)?;
        Ok(size)
    })();
    if written.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    written
}

/// `t` then one column per probe; values in SI units, printed with round-trip precision.
pub fn probes_csv(series: &ProbeSeries) -> String {
    probes_csv_header(series) + &probes_csv_rows(series, 0)
}

/// The header line of probes.csv.
pub fn probes_csv_header(series: &ProbeSeries) -> String {
    let mut out = String::from("t");
    for name in &series.names {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    out
}

/// The rows of probes.csv from sample `from` on.
pub fn probes_csv_rows(series: &ProbeSeries, from: usize) -> String {
    let mut out = String::new();
    for (t, values) in series.times.iter().zip(&series.values).skip(from) {
        write!(out, "{t}").unwrap();
        for v in values {
            write!(out, ",{v}").unwrap();
        }
        out.push('\n');
    }
    out
}

/// Writes probes.csv and run.json into `dir` (created if needed).
pub fn write_results(
    dir: &Path,
    series: &ProbeSeries,
    summary: &RunSummary,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("probes.csv"), probes_csv(series).as_bytes())?;
    write_summary(dir, summary)
}

/// Writes run.json into `dir`.
pub fn write_summary(dir: &Path, summary: &RunSummary) -> std::io::Result<()> {
    let json = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("run.json"), json.as_bytes())
}
