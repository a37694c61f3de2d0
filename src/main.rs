//! The `sphlab` command line.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sphlab::case::Case;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "sphlab",
    version,
    about = "2D weakly-compressible SPH for free-surface flows (dam breaks, sloshing)",
    long_about = "sphlab simulates 2D free-surface water flows with Smoothed Particle Hydrodynamics \
                  and compares them with experiments.\n\n\
                  A case file (cases/*.toml) declares the geometry, the resolution, the physical \
                  effects to simulate and the probes to record. Start with:\n\n  \
                  sphlab            (the terminal explorer)\n  \
                  sphlab cases\n  sphlab run cases/dam_break.toml"
)]
struct Cli {
    /// Without a subcommand, sphlab opens the terminal explorer (`sphlab tui`).
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case headless and write probes.csv and run.json.
    Run {
        /// Case file, or the name of a case in ./cases (e.g. dam_break).
        case: String,
        /// Particle spacing in metres (overrides the case's resolution.dx).
        #[arg(long)]
        dx: Option<f64>,
        /// Simulated end time in seconds (overrides the case's time.end).
        #[arg(long)]
        until: Option<f64>,
        /// Output folder [default: out/<case name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Explore the cases in the terminal: particles, probes against experiments, live controls.
    Tui {
        /// Case to load at start: a file, or the name of a case in ./cases.
        case: Option<String>,
    },
    /// List the cases in a folder with their one-line descriptions.
    Cases {
        /// Folder of case files.
        #[arg(default_value = "cases")]
        dir: PathBuf,
    },
}

/// Exit code for bad input (a case file or an argument), as opposed to a failed run (1).
const BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::Tui { case: None }) {
        Command::Tui { case } => tui(case.as_deref()),
        Command::Run {
            case,
            dx,
            until,
            out,
            threads,
        } => run(&case, dx, until, out, threads),
        Command::Cases { dir } => list_cases(&dir),
    }
}

/// A case argument is a path, or a name looked up in ./cases.
fn resolve_case(arg: &str) -> PathBuf {
    let path = PathBuf::from(arg);
    if path.exists() || arg.ends_with(".toml") {
        return path;
    }
    let named = Path::new("cases").join(format!("{arg}.toml"));
    if named.exists() { named } else { path }
}

fn load_case(arg: &str, dx: Option<f64>) -> Result<Case, String> {
    let case = Case::load(&resolve_case(arg)).map_err(|e| e.to_string())?;
    match dx {
        Some(dx) => case
            .with_dx(dx)
            .map_err(|e| format!("--dx {dx}: {}", e.message)),
        None => Ok(case),
    }
}

fn run(
    case_arg: &str,
    dx: Option<f64>,
    until: Option<f64>,
    out: Option<PathBuf>,
    threads: Option<usize>,
) -> ExitCode {
    let case = match load_case(case_arg, dx) {
        Ok(c) => c,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let until = until.unwrap_or(case.spec.time.end);
    if !(until.is_finite() && until > 0.0) {
        return fail(
            BAD_INPUT,
            &format!("--until must be a positive number of seconds, got {until}"),
        );
    }
    if threads == Some(0) {
        return fail(BAD_INPUT, "--threads must be at least 1");
    }
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
    {
        Ok(p) => p,
        Err(e) => return fail(1, &format!("cannot start worker threads: {e}")),
    };
    let out = out.unwrap_or_else(|| Path::new("out").join(case.name()));
    eprintln!(
        "{}: dx = {} m, h = {:.5} m, c0 = {:.3} m/s, to t = {until} s, {} threads",
        case.name(),
        case.dx(),
        case.h(),
        case.c0(),
        pool.current_num_threads()
    );
    eprintln!("effects: {}", case.effect_names().join(", "));
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{bar:40.cyan/blue} {msg} [{elapsed_precise}, ETA {eta}]")
            .expect("valid template"),
    );
    let started = Instant::now();
    let mut last_draw = Instant::now();
    let result = pool.install(|| {
        sphlab::run::run(&case, until, |sim| {
            if last_draw.elapsed().as_millis() >= 200 {
                last_draw = Instant::now();
                let rate = sim.steps as f64 / started.elapsed().as_secs_f64();
                bar.set_position((1000.0 * sim.t / until) as u64);
                bar.set_message(format!(
                    "t = {:.4} s, dt = {:.2e} s, {:.0} steps/s",
                    sim.t, sim.dt, rate
                ));
            }
        })
    });
    bar.finish_and_clear();
    let output = match result {
        Ok(o) => o,
        Err(e) => return fail(1, &format!("{}: {e}", case.path.display())),
    };
    if let Err(e) = sphlab::output::write_results(&out, &output.series, &output.summary) {
        return fail(
            1,
            &format!("cannot write results to {}: {e}", out.display()),
        );
    }
    let s = &output.summary;
    eprintln!(
        "done: {} fluid + {} wall particles, {} steps in {:.1} s ({:.2} M particle-steps/s), \
         max density error {:.2}%",
        s.fluid_particles,
        s.wall_particles,
        s.steps,
        s.wall_seconds,
        s.particle_steps_per_second / 1e6,
        100.0 * s.max_density_error
    );
    eprintln!(
        "wrote {}/probes.csv and {}/run.json",
        out.display(),
        out.display()
    );
    ExitCode::SUCCESS
}

fn tui(case: Option<&str>) -> ExitCode {
    use std::io::IsTerminal;
    if !std::io::stdout().is_terminal() {
        return fail(
            BAD_INPUT,
            "the explorer needs a terminal; use `sphlab run CASE` for headless runs",
        );
    }
    let initial = case.map(resolve_case);
    if let Some(p) = &initial
        && !p.exists()
    {
        return fail(BAD_INPUT, &format!("{}: no such case file", p.display()));
    }
    match sphlab::tui::run(Path::new("cases"), initial) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(1, &e),
    }
}

fn list_cases(dir: &Path) -> ExitCode {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            return fail(
                BAD_INPUT,
                &format!("{}: cannot list cases: {e}", dir.display()),
            );
        }
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    let mut status = ExitCode::SUCCESS;
    for p in paths {
        match Case::load(&p) {
            Ok(c) => println!("{:<22} {}", c.name(), c.spec.description),
            Err(e) => {
                eprintln!("error: {e}");
                status = ExitCode::from(BAD_INPUT);
            }
        }
    }
    status
}

fn fail(code: u8, message: &str) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(code)
}
