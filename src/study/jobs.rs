//! Studies on more than one machine, through the engines people already run: [`emit`] writes one
//! self-contained shell command per run of a plan (`jobs.txt`, for GNU parallel, locally or with
//! `--sshlogin` on several hosts) and a Slurm job-array script (`slurm.sbatch`). Each command
//! runs one run of the plan (`sphlab study … --only K`) into the folder's cache layout; `sphlab
//! study … --collect DIR` then reads them as a local study reads its cache. No scheduler of our
//! own: the runs stay independent processes.
//!
//! The folder:
//!
//! ```text
//! DIR/case/NAME.toml   the case file's text, and the data files it names beside it
//! DIR/jobs.txt         one command per run, longest first, its output in DIR/logs/run_K.log
//! DIR/slurm.sbatch     the same as a job array, resources from the cost of finished runs
//! DIR/runs/            the runs, as the study cache keeps them
//! DIR/README.md        how to run and collect them
//! ```

use super::{Plan, cache};
use crate::case::Case;
use crate::output::{RunSummary, write_atomic};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// What the jobs need besides the plan.
pub struct JobOptions<'a> {
    /// The sphlab executable the jobs call (the one writing them), by absolute path.
    pub exe: PathBuf,
    /// The study's arguments that define its plan, as given (`--dx-list …`, `--vary …`): the
    /// jobs repeat them, with the plan's end time, so that each builds the same plan.
    pub plan_args: Vec<String>,
    /// Threads per run (Slurm's cpus-per-task).
    pub threads: usize,
    /// The study cache whose finished runs of this case give the cost model.
    pub cache: Option<&'a Path>,
}

/// Seconds per particle-step assumed when no finished run gives one: four times what `sphlab
/// bench` measures for the dam break on two cores of a laptop-class machine (5e-8 s), so that
/// a time limit errs long.
const DEFAULT_SECONDS_PER_PARTICLE_STEP: f64 = 2e-7;

/// The run's log file in `dir`.
pub fn log_file(dir: &Path, run: usize) -> PathBuf {
    dir.join("logs").join(format!("run_{}.log", run + 1))
}

/// The folder of the runs in `dir`.
pub fn runs_dir(dir: &Path) -> PathBuf {
    dir.join("runs")
}

/// `s` as one word for a POSIX shell.
fn quoted(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Writes the job folder for `plan` into `dir` (made absolute, since the jobs may run anywhere);
/// returns the files written.
pub fn emit(plan: &Plan, dir: &Path, opts: &JobOptions) -> Result<Vec<PathBuf>, String> {
    let io = |path: &Path, e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let dir = std::path::absolute(dir).map_err(|e| io(dir, e))?;
    let mut written = Vec::new();
    let mut put = |path: PathBuf, text: &str| -> Result<(), String> {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
        }
        write_atomic(&path, text.as_bytes()).map_err(|e| io(&path, e))?;
        written.push(path);
        Ok(())
    };
    let case = &plan.case;
    let case_file = dir.join("case").join(format!("{}.toml", case.name()));
    put(case_file.clone(), &case.source)?;
    for (name, text) in &case.data {
        let relative = Path::new(name);
        if !relative
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(format!(
                "{}: the data file {name:?} lies outside the case's folder; --emit-jobs copies \
                 a case with its data files below it only",
                case.path.display()
            ));
        }
        put(dir.join("case").join(relative), text)?;
    }
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| io(&dir, e))?;
    std::fs::create_dir_all(runs_dir(&dir)).map_err(|e| io(&dir, e))?;
    // Longest first: the last jobs to start are then the short ones, and the slots finish
    // together (the longest-processing-time rule).
    let mut order: Vec<usize> = (0..plan.runs.len()).collect();
    let cost = |k: usize| Plan::estimated_cost(&plan.runs[k].case, plan.until);
    order.sort_by(|&a, &b| cost(b).total_cmp(&cost(a)));
    let mut jobs = String::new();
    for k in order {
        let mut words = vec![
            opts.exe.display().to_string(),
            "study".into(),
            case_file.display().to_string(),
        ];
        words.extend(opts.plan_args.iter().cloned());
        words.extend([
            "--until".into(),
            format!("{:?}", plan.until),
            "--threads".into(),
            opts.threads.to_string(),
            "--cache".into(),
            runs_dir(&dir).display().to_string(),
            "--only".into(),
            (k + 1).to_string(),
        ]);
        let line: Vec<String> = words.iter().map(|w| quoted(w)).collect();
        let log = quoted(&log_file(&dir, k).display().to_string());
        writeln!(jobs, "{} > {log} 2>&1", line.join(" ")).unwrap();
    }
    put(dir.join("jobs.txt"), &jobs)?;
    put(dir.join("slurm.sbatch"), &sbatch(plan, &dir, opts))?;
    put(dir.join("README.md"), &readme(plan, &dir))?;
    Ok(written)
}

/// Seconds per particle-step on one core of this case's finished runs in `cache` (the slowest,
/// so that a limit errs long), and how many runs gave it.
fn measured_rate(case: &Case, cache: Option<&Path>) -> Option<(f64, usize)> {
    let entries = std::fs::read_dir(cache?).ok()?;
    let prefix = format!("{}_", cache::entry_name(case.name()));
    let mut rates = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if !name.starts_with(&prefix) {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(entry.path().join("run.json")) else {
            continue;
        };
        let Ok(s) = serde_json::from_str::<RunSummary>(&text) else {
            continue;
        };
        // Per particle and *estimated* step ([`Plan::estimated_steps`]), the model the limits
        // are computed with, so that the steps it misses are in the rate.
        let c = s.air_sound_speed.map_or(s.c0, |c_a| c_a.max(s.c0));
        let steps = s.sim_seconds * c / (case.spec.time.cfl * s.h);
        let particles = s.fluid_particles + s.air_particles + s.wall_particles;
        let particle_steps = particles as f64 * steps;
        if particle_steps > 0.0 && s.wall_seconds > 0.0 {
            rates.push(s.wall_seconds * s.threads.max(1) as f64 / particle_steps);
        }
    }
    let slowest = rates.iter().copied().fold(f64::NAN, f64::max);
    slowest.is_finite().then_some((slowest, rates.len()))
}

/// The Slurm job array: one task per run, the time limit and memory of the largest run.
fn sbatch(plan: &Plan, dir: &Path, opts: &JobOptions) -> String {
    let (rate, basis) = match measured_rate(&plan.case, opts.cache) {
        Some((rate, n)) => (
            rate,
            format!(
                "the slowest of {n} finished run(s) of this case in {}: {rate:.3e} s per \
                 particle-step on one core",
                opts.cache
                    .map_or(String::new(), |c| c.display().to_string())
            ),
        ),
        None => (
            DEFAULT_SECONDS_PER_PARTICLE_STEP,
            format!(
                "no finished run of this case in the cache; assumed \
                 {DEFAULT_SECONDS_PER_PARTICLE_STEP:e} s per particle-step on one core"
            ),
        ),
    };
    let largest = plan
        .runs
        .iter()
        .map(|r| {
            let particles = Plan::estimated_particles(&r.case);
            let steps = Plan::estimated_steps(&r.case, plan.until);
            (particles, steps)
        })
        .fold(
            (0.0, 0.0),
            |a: (f64, f64), b| {
                if b.0 * b.1 > a.0 * a.1 { b } else { a }
            },
        );
    // Twice the model's time on the task's cores, and at least 5 minutes (start-up, a slow node).
    let seconds = 2.0 * rate * largest.0 * largest.1 / opts.threads.max(1) as f64;
    let limit = (seconds.max(300.0) / 60.0).ceil() as u64;
    // 1 kB per particle (the solver needs a few hundred bytes) and 256 MB for the program.
    let mem_mb = (256.0 + largest.0 * 1e-3).ceil() as u64;
    let n = plan.runs.len();
    let jobs = quoted(&dir.join("jobs.txt").display().to_string());
    format!(
        "#!/bin/bash\n\
         # sphlab study of {case}: {n} runs to t = {until} s, one array task each.\n\
         # Submit: sbatch {script}   Then: sphlab study ... --collect {dir}\n\
         # Time limit: twice the cost model's time of the largest run ({particles:.0} \
         particles, {steps:.0} steps), at least 5 min; cost model: {basis}.\n\
         # Memory: 1 kB per particle + 256 MB.\n\
         #SBATCH --job-name=sphlab-{case}\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={threads}\n\
         #SBATCH --time={hours:02}:{minutes:02}:00\n\
         #SBATCH --mem={mem_mb}M\n\
         #SBATCH --output={logs}/slurm_%a.log\n\
         set -euo pipefail\n\
         line=$(sed -n \"${{SLURM_ARRAY_TASK_ID}}p\" {jobs})\n\
         eval \"$line\"\n",
        case = plan.case.name(),
        until = plan.until,
        script = quoted(&dir.join("slurm.sbatch").display().to_string()),
        dir = quoted(&dir.display().to_string()),
        particles = largest.0,
        steps = largest.1,
        threads = opts.threads.max(1),
        hours = limit / 60,
        minutes = limit % 60,
        logs = dir.join("logs").display(),
    )
}

fn readme(plan: &Plan, dir: &Path) -> String {
    let d = quoted(&dir.display().to_string());
    format!(
        "# Jobs of a sphlab study: {case}\n\n\
         {n} independent runs, one command each in `jobs.txt` (its output goes to \
         `logs/run_K.log`, its results to `runs/`). Run them with any of:\n\n\
         ```sh\n\
         parallel -j 2 < {d}/jobs.txt                        # GNU parallel, this machine\n\
         parallel --sshlogin host1,host2 < {d}/jobs.txt      # several hosts sharing this folder\n\
         sbatch {d}/slurm.sbatch                             # a Slurm job array\n\
         sh {d}/jobs.txt                                     # one after another\n\
         ```\n\n\
         The commands call the sphlab that wrote them by its absolute path; other hosts need \
         the same build there, and this folder at the same path. Then write the study's table \
         and figures with the same study command plus `--collect {d}`: a missing or failed run \
         is named with its log.\n",
        case = plan.case.name(),
        n = plan.runs.len(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(quoted("/tmp/a-b_c.toml"), "/tmp/a-b_c.toml");
        assert_eq!(
            quoted("kernel=cubic_spline,wendland_c2"),
            "kernel=cubic_spline,wendland_c2"
        );
        assert_eq!(quoted("my dir"), "'my dir'");
        assert_eq!(quoted("it's"), r"'it'\''s'");
        assert_eq!(quoted(""), "''");
        assert_eq!(quoted("a;rm -rf"), "'a;rm -rf'");
    }
}
