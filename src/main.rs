//! The `sphlab` command line: parses the arguments (clap), hands them to the library's front
//! ends and turns their results into messages and exit codes (0 done, 1 a failed run or a file
//! that could not be written, 2 bad input, 128 + the signal when one stopped a run: 130 for
//! Ctrl-C, 129 for SIGHUP, 143 for SIGTERM).

use clap::{Args, Parser, Subcommand};
use glam::DVec3;
use sphlab::case::{Case, catalogue};
use sphlab::output::{RunSummary, write_results, write_summary};
use sphlab::render::pipeline::{self, RenderOptions};
use sphlab::render::vtk::Particles;
use sphlab::render::writer::{FrameWriter, WriterOptions};
use sphlab::run::progress::Progress;
use sphlab::run::{CheckpointWriter, Observer, ProbesFile, Session, interrupt};
use sphlab::util::args::{parse_dx_list, parse_threads, positive_seconds};
use sphlab::util::{folder_lock, say};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
    /// Run a case headless and write probes.csv and run.json (and, on request, PNG frames and
    /// ParaView particle files).
    Run {
        /// Case file, or the name of a case in ./cases (e.g. dam_break).
        case: String,
        /// Particle spacing in metres (overrides the case's resolution.dx).
        #[arg(long, allow_hyphen_values = true)]
        dx: Option<f64>,
        /// Simulated end time in seconds (overrides the case's time.end).
        #[arg(long, allow_hyphen_values = true)]
        until: Option<f64>,
        /// Output folder [default: out/<case name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long, allow_hyphen_values = true)]
        threads: Option<String>,
        /// Also write a PNG frame every SECONDS of simulated time into OUT/frames/ (colour
        /// range fixed in advance from the case's max_speed, depth and c0).
        #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
        frames_every: Option<f64>,
        /// Also write the fluid particles every SECONDS as VTK files OUT/vtk/*.vtp, indexed by
        /// OUT/particles.pvd (open that in ParaView); the walls go to OUT/vtk/walls.vtp, and the
        /// air particles (`air`) to OUT/vtk/air_*.vtp, indexed by OUT/air.pvd.
        #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
        vtk_every: Option<f64>,
        /// Field that colours the frames of --frames-every: speed, pressure or density.
        #[arg(long, value_name = "FIELD", default_value = "speed")]
        color: String,
        /// Width of the frames of --frames-every in pixels.
        #[arg(
            long,
            value_name = "PX",
            default_value = "800",
            allow_hyphen_values = true
        )]
        width: String,
        /// Save the full state into OUT/checkpoint.bin every SECONDS of simulated time and at the
        /// end; `sphlab resume OUT` continues from it. Without this option it is written only
        /// when a signal (Ctrl-C, SIGHUP, SIGTERM) stops the run, and as the last healthy state
        /// if a health check fails.
        #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
        checkpoint_every: Option<f64>,
    },
    /// Continue a run from its checkpoint (see run --checkpoint-every), appending to its
    /// probes.csv. The files end the same, bit for bit, as if the run had never stopped.
    Resume {
        /// The run's output folder, holding checkpoint.bin.
        dir: PathBuf,
        /// Simulated end time in seconds [default: the case's time.end].
        #[arg(long, allow_hyphen_values = true)]
        until: Option<f64>,
        /// Keep saving checkpoints every SECONDS and at the end [default: only when a signal
        /// stops the run or a health check fails].
        #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
        checkpoint_every: Option<f64>,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long, allow_hyphen_values = true)]
        threads: Option<String>,
    },
    /// Run a case and draw it: one PNG frame per requested time, the frames stacked in
    /// sequence.png (like the seed paper's Fig. 9), and the probe charts against experiments
    /// or theory (front.png and heights.png for dam breaks, elevations.png for sloshing).
    #[command(long_about = "Run a case and draw it.\n\n\
                      Writes into OUT: frame_t0.200.png, ... (one per --times entry: particles \
                      as discs of diameter dx coloured by --color, walls in grey, a colour bar), \
                      sequence.png (those frames stacked, one shared colour range), the charts \
                      the case's probes allow (front.png and heights.png in the dam break's \
                      nondimensional form, z/L and h/(2L) against T = t·sqrt(2g/L), with \
                      runup.png, the water's leading edge on a wall, backward_wave.png, the \
                      wave travelling back from the far wall, and bubble.png, the air enclosed \
                      by water, where the case has those probes; pressures.png, in p/(ρgH) \
                      against T = t·sqrt(g/H) where the case has impact data; elevations.png \
                      with linear theory for sloshing; waves.png with linear wavemaker theory \
                      for a piston flume), probes.csv and run.json.\n\n\
                      Example: sphlab render dam_break --dx 0.0073 --times 0.2,0.4,0.6,0.8")]
    Render {
        /// Case file, or the name of a case in ./cases (e.g. dam_break).
        case: String,
        /// Particle spacing in metres (overrides the case's resolution.dx).
        #[arg(long, allow_hyphen_values = true)]
        dx: Option<f64>,
        /// Width of each frame in pixels.
        #[arg(
            long,
            value_name = "PX",
            default_value = "800",
            allow_hyphen_values = true
        )]
        width: String,
        /// Output folder [default: renders/<case name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long, allow_hyphen_values = true)]
        threads: Option<String>,
        #[command(flatten)]
        framing: Framing,
    },
    /// Run variants of a case (a knob's values, resolutions, or other case files of the same
    /// tank) and set them side by side: compare.png, outlines.png and the probe charts.
    #[command(long_about = "Run variants of a case and set them side by side.\n\n\
                      Writes into OUT: compare.png (one row per --times entry, one column per \
                      variant headed by what differs, one shared colour scale and colour bar, \
                      axes in metres), outlines.png (at each time the free surface of every \
                      variant, the fluid fraction's 0.5 iso-line that the probes use, in one \
                      panel, one colour-blind-safe colour per variant), the probe charts of \
                      `render` with every variant's curves over the experiments (front.png, \
                      heights.png, pressures.png, ...), and study.csv, study.md, \
                      cost_accuracy.png and convergence.png (cost and error of each variant, \
                      as `sphlab study` reports them).\n\n\
                      The variants: --vary KNOB=a,b[,c...] (the knobs of `sphlab study`) at the \
                      case's dx or --dx; --dx-list a,b (resolutions); or --cases A,B (case \
                      files of the same tank, each at its own dx). Runs already done with the \
                      same frame times are reused from --cache, which `sphlab study` shares.\n\n\
                      Examples:\n  sphlab compare dam_break --vary density_diffusion=on,off\n  \
                      sphlab compare dam_break --dx-list 0.0073,0.00365\n  \
                      sphlab compare --cases dam_break,dam_break_gate --times 0.1,0.2,0.3")]
    Compare {
        /// Case file, or the name of a case in ./cases (e.g. dam_break); or use --cases.
        #[arg(required_unless_present = "cases", conflicts_with = "cases")]
        case: Option<String>,
        /// Run one knob at several values: KNOB=a,b with KNOB as for `sphlab study --vary`.
        #[arg(long, value_name = "KNOB=A,B", conflicts_with_all = ["dx_list", "cases"])]
        vary: Option<String>,
        /// Comma-separated particle spacings in metres, one column each.
        #[arg(
            long,
            value_name = "DX1,DX2,...",
            allow_hyphen_values = true,
            conflicts_with = "cases"
        )]
        dx_list: Option<String>,
        /// Comma-separated case files (or names) of the same tank, one column each.
        #[arg(long, value_name = "A,B,...")]
        cases: Option<String>,
        /// Particle spacing in metres of every variant [default: each case's resolution.dx].
        #[arg(long, allow_hyphen_values = true, conflicts_with = "dx_list")]
        dx: Option<f64>,
        /// Width of each column in pixels (outlines.png is at least twice the narrowest frame).
        #[arg(
            long,
            value_name = "PX",
            default_value = "600",
            allow_hyphen_values = true
        )]
        width: String,
        /// Output folder [default: out/compare_<case name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder of finished runs to reuse (shared with `sphlab study`).
        #[arg(long, value_name = "DIR", default_value = "out/.study-cache")]
        cache: PathBuf,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long, allow_hyphen_values = true)]
        threads: Option<String>,
        #[command(flatten)]
        framing: Framing,
    },
    /// Run a case at several resolutions (or one knob at several values) and show what accuracy
    /// costs: study.csv, study.md, cost_accuracy.png and convergence.png.
    #[command(
        long_about = "Run a case at several resolutions and show what accuracy costs.\n\n\
                      Writes into OUT: study.csv and study.md (per run: dx, particles, steps, \
                      wall-clock time, particle-steps per second, the RMS distance to each \
                      experimental dataset in the papers' nondimensional units or to linear \
                      theory, the distance to the band of the data, the difference to the \
                      finest run and the observed order of convergence; and the fitted cost \
                      exponent, wall time ∝ N^p), cost_accuracy.png (error against wall-clock \
                      time, log–log) and convergence.png (every run's probe curve over the \
                      data); with a bubble probe also its enclosed area at [study] bubble_at \
                      and its largest per run, and bubble.png (both against the particle \
                      count; with --vary, against the wall-clock time).\n\n\
                      The resolutions and end time default to the case's [study] table. Runs \
                      already done (same case file, dx, end time, --vary value and sphlab \
                      build) are reused from --cache. Ctrl-C stops after writing the table \
                      of the runs finished so far.\n\n\
                      --vary KNOB=a,b runs the values of one knob at one dx (the case's \
                      resolution.dx, or a single --dx-list value): kernel=cubic_spline,\
                      wendland_c2 (Wendland gets h/dx raised to 1.4 if below), \
                      h_over_dx=1.2,1.5, cfl=0.25,0.15, sound_speed_factor=10,20 (c0 over the \
                      case's max_speed), body_speed=1.5,3.46,instant (the speed of moving gates \
                      and pistons in m/s; instant removes them), or an effect the case may run \
                      without (see src/sph/effects/): density_diffusion=on,off, \
                      artificial_viscosity=on,off, laminar_viscosity=on,off, \
                      entrapped_air=off,on, air=off,on (on adds an effect the case does not \
                      declare, where its parameters all have defaults); air_model=none,\
                      entrapped_air,air runs the three ways to model the air (none, bubbles \
                      without particles, air particles) for what each buys and costs; \
                      body_density=500,800 sets the density of every [[body]] in kg/m³.\n\n\
                      Examples:\n  sphlab study cases/dam_break.toml\n  \
                      sphlab study dam_break --dx-list 0.0073,0.00365 --until 0.3\n  \
                      sphlab study dam_break --vary kernel=cubic_spline,wendland_c2"
    )]
    Study {
        /// Case file, or the name of a case in ./cases (e.g. dam_break).
        case: String,
        /// Comma-separated particle spacings in metres [default: the case's study.dx].
        #[arg(long, value_name = "DX1,DX2,...", allow_hyphen_values = true)]
        dx_list: Option<String>,
        /// Simulated end time of every run in seconds [default: study.end, else time.end].
        #[arg(long, allow_hyphen_values = true)]
        until: Option<f64>,
        /// Output folder [default: out/study_<case name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder of finished runs to reuse; shared by all studies, so a --vary study reuses
        /// the resolution study's run at the same dx.
        #[arg(long, value_name = "DIR", default_value = "out/.study-cache")]
        cache: PathBuf,
        /// Run one knob at several values instead of several resolutions: KNOB=a,b with KNOB
        /// one of kernel, h_over_dx, cfl, sound_speed_factor, body_speed, or a switchable
        /// effect (density_diffusion, ...).
        #[arg(long, value_name = "KNOB=A,B")]
        vary: Option<String>,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long, allow_hyphen_values = true)]
        threads: Option<String>,
        /// Compute nothing: write DIR/jobs.txt (one command per run, for GNU parallel:
        /// `parallel -j 2 < DIR/jobs.txt`, or `--sshlogin` for several hosts) and
        /// DIR/slurm.sbatch (a Slurm job array), with the case copied into DIR.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["collect", "only"])]
        emit_jobs: Option<PathBuf>,
        /// Write the study from the runs of --emit-jobs DIR's jobs, computing nothing: the same
        /// table and figures as a local study of those runs; missing runs are named with their
        /// logs.
        #[arg(long, value_name = "DIR", conflicts_with = "only")]
        collect: Option<PathBuf>,
        /// Compute only the K-th run of the plan (from 1) into --cache and write no table: what
        /// each job of --emit-jobs runs.
        #[arg(long, value_name = "K")]
        only: Option<usize>,
    },
    /// Explore the cases in the terminal: particles, probes against experiments, live controls.
    Tui {
        /// Case to load at start: a file, or the name of a case in ./cases or built in.
        case: Option<String>,
        /// Particle spacing in metres for that case (overrides its resolution.dx).
        #[arg(long, allow_hyphen_values = true, requires = "case")]
        dx: Option<f64>,
    },
    /// Measure the solver: time per step by phase (neighbour sort, wall pressure, forces, density
    /// rate, integration, dt, probes), particle-steps and neighbour pairs per second, memory per
    /// particle, at each spacing and thread count; then the fitted exponent of time per step
    /// against N and the parallel efficiency. Prints a table and writes OUT/bench.json.
    Bench {
        /// Case file, or the name of a case in ./cases.
        #[arg(default_value = "dam_break")]
        case: String,
        /// Comma-separated particle spacings in metres [default: ~5k, 20k, 80k fluid particles].
        #[arg(long, value_name = "DX1,DX2,...", allow_hyphen_values = true)]
        dx_list: Option<String>,
        /// Measured steps per configuration [default: 10 million particle-steps' worth, 20-2000].
        #[arg(long, value_name = "N", allow_hyphen_values = true)]
        steps: Option<String>,
        /// Untimed steps before measuring.
        #[arg(
            long,
            value_name = "N",
            default_value = "20",
            allow_hyphen_values = true
        )]
        warmup: String,
        /// Start measuring from the case's state at this time [s], computed once per spacing
        /// (untimed): 0.3 measures the dam break's developed flow, with its list rebuilds.
        #[arg(
            long,
            value_name = "SECONDS",
            default_value = "0",
            allow_hyphen_values = true
        )]
        from: String,
        /// Comma-separated thread counts.
        #[arg(
            long,
            value_name = "N1,N2,...",
            default_value = "1,2",
            alias = "threads",
            allow_hyphen_values = true
        )]
        threads_list: String,
        /// Output folder for bench.json [default: out/bench].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the cases: the files in ./cases (or DIR), then the built-in cases no file replaces,
    /// each with the name to type, where it comes from and its one-line description.
    Cases {
        /// Folder of case files [default: ./cases].
        dir: Option<PathBuf>,
    },
}

/// When frames are drawn and how they are cut and coloured, for `render` and `compare`.
#[derive(Args, Debug)]
struct Framing {
    /// Comma-separated times in seconds to draw (frames, or compare's rows), each within
    /// [0, 10 × the case's time.end].
    #[arg(
        long,
        value_name = "T1,T2,...",
        default_value = "0.2,0.4,0.6,0.8",
        allow_hyphen_values = true
    )]
    times: String,
    /// Field that colours the particles: speed, pressure or density.
    #[arg(long, value_name = "FIELD", default_value = "speed")]
    color: String,
    /// Run on to this time so that the charts cover more [default: the last of --times].
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    until: Option<f64>,
    /// Draw only this part of the tank: X0,X1,Y0,Y1 in metres (e.g. the impact corner).
    #[arg(long, value_name = "X0,X1,Y0,Y1", allow_hyphen_values = true)]
    crop: Option<String>,
    /// particles (discs coloured by --color) or outline (the free surface only, in black, for
    /// print in black and white, as the seed paper's figures).
    #[arg(long, value_name = "VIEW", default_value = "particles")]
    view: String,
    /// Draw the air particles too, faintly, under the water (cases with [effects.air]); by
    /// default a frame shows the water and its interface with the air.
    #[arg(long)]
    show_air: bool,
}

impl Framing {
    /// The render options for `case` (`until` the run's end), checked; every error one line.
    fn render_options(
        &self,
        case: &Case,
        width: &str,
        until: Option<f64>,
        out: Option<PathBuf>,
    ) -> Result<RenderOptions, String> {
        RenderOptions::parse(case, &self.times, &self.color, width, until, out)
            .and_then(|o| o.framing(case, self.crop.as_deref(), &self.view, self.show_air))
    }
}

/// Exit code for bad input (a case file or an argument), as opposed to a failed run (1).
const BAD_INPUT: u8 = 2;

/// An error and the exit code it ends the program with.
type Failure = (u8, String);

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Tui {
        case: None,
        dx: None,
    }) {
        Command::Tui { case, dx } => tui(case.as_deref(), dx),
        Command::Run {
            case,
            dx,
            until,
            out,
            threads,
            frames_every,
            vtk_every,
            color,
            width,
            checkpoint_every,
        } => WriterOptions::parse(frames_every, vtk_every, &color, &width)
            .map_err(bad)
            .and_then(|extras| {
                run(
                    &case,
                    dx,
                    until,
                    out,
                    threads.as_deref(),
                    extras,
                    checkpoint_every,
                )
            }),
        Command::Resume {
            dir,
            until,
            checkpoint_every,
            threads,
        } => resume(&dir, until, checkpoint_every, threads.as_deref()),
        Command::Render {
            case,
            dx,
            width,
            out,
            threads,
            framing,
        } => load_case(&case, dx)
            .and_then(|case| {
                let opts = framing.render_options(&case, &width, framing.until, out);
                Ok((case, opts.map_err(bad)?))
            })
            .and_then(|(case, opts)| render(&case, &opts, threads.as_deref())),
        Command::Compare {
            case,
            vary,
            dx_list,
            cases,
            dx,
            width,
            out,
            cache,
            threads,
            framing,
        } => compare(
            Variants {
                case,
                vary,
                dx_list,
                cases,
                dx,
            },
            &width,
            out,
            cache,
            framing,
            threads.as_deref(),
        ),
        Command::Cases { dir } => match dir {
            Some(dir) => list_cases(&dir, true),
            None => list_cases(Path::new(CASES_DIR), false),
        },
        Command::Bench {
            case,
            dx_list,
            steps,
            warmup,
            from,
            threads_list,
            out,
        } => load_case(&case, None).and_then(|c| {
            let o = sphlab::bench::Options::parse(
                &c,
                dx_list.as_deref(),
                steps.as_deref(),
                &warmup,
                &from,
                &threads_list,
                out,
            )
            .map_err(bad)?;
            sphlab::bench::main(&c, &o).map(|()| ExitCode::SUCCESS)
        }),
        Command::Study {
            case,
            dx_list,
            until,
            out,
            cache,
            vary,
            threads,
            emit_jobs,
            collect,
            only,
        } => {
            let mode = match (emit_jobs, collect, only) {
                (Some(dir), _, _) => StudyMode::EmitJobs(dir),
                (_, Some(dir), _) => StudyMode::Collect(dir),
                (_, _, Some(k)) => StudyMode::Only(k),
                _ => StudyMode::Local,
            };
            study(
                &case,
                dx_list,
                until,
                out,
                cache,
                vary,
                threads.as_deref(),
                mode,
            )
        }
    };
    match result {
        Ok(code) => code,
        Err((code, e)) => fail(code, &e),
    }
}

fn bad(e: String) -> Failure {
    (BAD_INPUT, e)
}

/// Where `sphlab` looks for case files named on the command line (before the built-in cases).
const CASES_DIR: &str = "cases";

/// A case argument: a file, or a name looked up in ./cases, then among the built-in cases.
fn find_case(arg: &str) -> Result<catalogue::Source, Failure> {
    catalogue::find(arg, Path::new(CASES_DIR)).map_err(|e| bad(e.to_string()))
}

fn load_case(arg: &str, dx: Option<f64>) -> Result<Case, Failure> {
    let case = find_case(arg)?.load().map_err(|e| bad(e.to_string()))?;
    match dx {
        Some(dx) => case
            .with_dx(dx)
            .map_err(|e| bad(format!("--dx {dx}: {}", e.message))),
        None => Ok(case),
    }
}

fn thread_pool(threads: Option<&str>) -> Result<rayon::ThreadPool, Failure> {
    let n = threads
        .map(|t| parse_threads("--threads", t))
        .transpose()
        .map_err(bad)?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(n.unwrap_or(0))
        .build()
        .map_err(|e| (1, format!("cannot start worker threads: {e}")))
}

/// Makes the run's output folder (and its subfolders) before anything is computed: a folder
/// that cannot be made is bad input (exit 2), found before the run, not after it.
fn make_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| bad(format!("cannot create {}: {e}", dir.display())))
}

/// Holds `dir` for this process (see [`sphlab::util::folder_lock`]): refused, exit 2, while
/// another live sphlab writes there. `replacing` says so in one line when the folder holds an
/// earlier run's files, which this one will replace.
fn hold_folder(dir: &Path, replacing: bool) -> Result<folder_lock::HeldFolder, Failure> {
    let command = std::iter::once("sphlab".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let earlier = replacing && folder_lock::has_results(dir);
    let held = folder_lock::hold(dir, &command).map_err(|e| match e {
        folder_lock::HoldError::Busy(holder) => bad(format!(
            "{} is in use by another sphlab run ({holder}); wait for it to end, or write \
             elsewhere with --out",
            dir.display()
        )),
        folder_lock::HoldError::Io(e) => bad(format!("cannot create {}: {e}", dir.display())),
    })?;
    if earlier {
        say(format!(
            "replacing the results of an earlier run in {}",
            dir.display()
        ));
    }
    Ok(held)
}

/// [`make_dir`], and a file can be written there.
fn writable(dir: &Path) -> Result<(), Failure> {
    sphlab::util::check_writable(dir)
        .map_err(|e| bad(format!("cannot write into {}: {e}", dir.display())))
}

/// What a run or a resumed run hands back: its summary, its probes, the checkpoint it left.
struct Driven {
    summary: RunSummary,
    series: sphlab::probes::ProbeSeries,
    checkpoint: Option<(PathBuf, u64)>,
    /// Whether probes.csv holds every sample (appended as the run went).
    probes_complete: bool,
    /// A file the run could do without but could not write.
    warning: Option<String>,
}

/// Runs the session `start` makes (in `pool`) to `until`, into `out`: probes.csv kept up to
/// date as it goes, checkpoints, the progress bar and `extra`; then writes probes.csv and
/// run.json. Errors of `start` are bad input.
fn drive<V: Particles>(
    pool: &rayon::ThreadPool,
    start: impl FnOnce() -> Result<Session<V>, String> + Send,
    until: f64,
    out: &Path,
    checkpoint_every: Option<f64>,
    extra: &mut (impl Observer<V> + Send),
) -> Result<Driven, Failure> {
    let mut bar = Progress::new(until);
    let driven = pool.install(|| {
        let mut session = start().map_err(bad)?;
        // Written now: a folder that cannot take files fails here, before the run.
        let mut probes = ProbesFile::create(&out.join("probes.csv"), &session)
            .map_err(|e| bad(format!("cannot write into {}: {e}", out.display())))?;
        let mut checkpoints = CheckpointWriter::new(out, checkpoint_every, &session);
        let stop = session.run_to(
            until,
            &mut (&mut bar, (&mut *extra, (&mut probes, &mut checkpoints))),
        );
        let mut summary = session.summary(&stop);
        // A failed health check says when it failed ("at t = …"); any other failure is a file an
        // observer could not write (most often on a full disk): say when, and how much room the
        // run's files take.
        if let Some(f) = &mut summary.failure
            && !f.starts_with("at t = ")
        {
            *f = format!(
                "at t = {:.6} s: {f}; the run needs about {} free in {}",
                session.sim().t,
                space_needed(&session, &probes, until, extra.bytes_needed()),
                out.display()
            );
        }
        Ok(Driven {
            summary,
            series: session.series().clone(),
            checkpoint: checkpoints.written().map(|(p, b)| (p.to_path_buf(), b)),
            probes_complete: probes.complete(&session),
            warning: checkpoints.warning().map(str::to_string),
        })
    });
    bar.finish();
    let driven = driven?;
    // probes.csv holds every sample already (appended as the run went): rewriting it would need
    // room for a second copy, which a full disk does not have.
    let written = if driven.probes_complete {
        write_summary(out, &driven.summary)
    } else {
        write_results(out, &driven.series, &driven.summary)
    };
    written.map_err(|e| (1, format!("cannot write results to {}: {e}", out.display())))?;
    report(&driven.summary);
    if let Some(w) = &driven.warning {
        say(format!(
            "warning: {w}; a failed health check would have left no checkpoint"
        ));
    }
    say(format!(
        "wrote {0}/probes.csv and {0}/run.json",
        out.display()
    ));
    if let Some((path, bytes)) = &driven.checkpoint {
        say(format!(
            "kept {} ({}) for `sphlab resume {}`",
            path.display(),
            human_bytes(*bytes),
            out.display()
        ));
    }
    Ok(driven)
}

/// Roughly the room a run's own files take: the last healthy state (twice, while a new one
/// replaces the old), probes.csv at its end, run.json, and `frames` for the frame and particle
/// files.
fn space_needed<V: Particles>(
    session: &Session<V>,
    probes: &ProbesFile,
    until: f64,
    frames: u64,
) -> String {
    let state = CheckpointWriter::size(session);
    let interval = session.case().spec.time.output_interval;
    let rows = (until / interval).ceil() + 1.0;
    let csv = (probes.bytes_per_row() * rows) as u64;
    let total = 2 * state + csv + frames + 4096;
    let frames = match frames {
        0 => String::new(),
        f => format!(", {} for the frame and particle files", human_bytes(f)),
    };
    format!(
        "{} ({} for each copy of the last healthy state or a checkpoint, {} for probes.csv{frames})",
        human_bytes(total),
        human_bytes(state),
        human_bytes(csv)
    )
}

fn human_bytes(b: u64) -> String {
    match b {
        b if b >= 1 << 30 => format!("{:.1} GB", b as f64 / f64::from(1u32 << 30)),
        b if b >= 1 << 20 => format!("{:.1} MB", b as f64 / f64::from(1u32 << 20)),
        b => format!("{:.1} kB", b as f64 / 1024.0),
    }
}

fn run(
    case_arg: &str,
    dx: Option<f64>,
    until: Option<f64>,
    out: Option<PathBuf>,
    threads: Option<&str>,
    extras: WriterOptions,
    checkpoint_every: Option<f64>,
) -> Result<ExitCode, Failure> {
    let case = load_case(case_arg, dx)?;
    positive_seconds("--checkpoint-every", checkpoint_every).map_err(bad)?;
    if case.spec.dimensions == 3 && checkpoint_every.is_some() {
        return Err(bad(
            "--checkpoint-every: checkpoints hold runs in the plane only, for now; a run in space \
             keeps its probes.csv up to date as it goes"
                .to_string(),
        ));
    }
    let until = until.unwrap_or(case.spec.time.end);
    case.check_until("--until", until).map_err(bad)?;
    let out = out.unwrap_or_else(|| Path::new("out").join(case.name()));
    let mut writer = FrameWriter::new(&case, until, &out, extras).map_err(bad)?;
    let pool = thread_pool(threads)?;
    make_dir(&out)?;
    let _held = hold_folder(&out, true)?;
    for dir in writer.folders() {
        make_dir(&dir)?;
    }
    announce(&case, until, pool.current_num_threads());
    let driven = if case.spec.dimensions == 3 {
        let start = || Ok(Session::<DVec3>::set_up(case.clone()));
        drive(&pool, start, until, &out, None, &mut writer)?
    } else {
        let start = || Ok(Session::start(case.clone()));
        drive(&pool, start, until, &out, checkpoint_every, &mut writer)?
    };
    if writer.written() > 0 {
        let busy = writer.busy().as_secs_f64();
        say(format!(
            "wrote {} frame and particle files under {} in {busy:.2} s ({:.1}% of the run)",
            writer.written(),
            out.display(),
            100.0 * busy / driven.summary.wall_seconds
        ));
    }
    Ok(finish(&case, &driven))
}

fn resume(
    dir: &Path,
    until: Option<f64>,
    checkpoint_every: Option<f64>,
    threads: Option<&str>,
) -> Result<ExitCode, Failure> {
    positive_seconds("--checkpoint-every", checkpoint_every).map_err(bad)?;
    if !dir.is_dir() {
        return Err(bad(format!(
            "{} is not a folder: resume takes the output folder of a run",
            dir.display()
        )));
    }
    let _held = hold_folder(dir, false)?;
    let path = dir.join(sphlab::checkpoint::FILE);
    let bytes = std::fs::read(&path).map_err(|e| {
        bad(format!(
            "cannot read {}: {e} (a run leaves it when a signal stops it, or with \
             --checkpoint-every)",
            path.display()
        ))
    })?;
    let checkpoint = sphlab::checkpoint::Checkpoint::from_bytes(&bytes)
        .map_err(|e| bad(format!("{}: {e}", path.display())))?;
    // The case as the run started it, from the checkpoint: it resumes from any folder.
    let case = checkpoint
        .case()
        .map_err(|e| bad(format!("{}: the case it holds: {e}", path.display())))?;
    if let Ok(now) = std::fs::read_to_string(&checkpoint.case_path)
        && now != checkpoint.case_source
    {
        say(format!(
            "note: {} has changed since the run started; resuming the case as it was then (its \
             text is kept in the checkpoint)",
            checkpoint.case_path
        ));
    }
    let until = until.unwrap_or(case.spec.time.end);
    case.check_until("--until", until).map_err(bad)?;
    let t = checkpoint.solver.t;
    if until < t {
        return Err(bad(format!(
            "{}: --until {until} s is before the checkpoint's time {t} s",
            path.display()
        )));
    }
    let pool = thread_pool(threads)?;
    say(format!("resuming {} at t = {t} s", case.name()));
    announce(&case, until, pool.current_num_threads());
    let start = || {
        Session::resume(case.clone(), checkpoint).map_err(|e| format!("{}: {e}", path.display()))
    };
    let driven = drive(&pool, start, until, dir, checkpoint_every, &mut ())?;
    Ok(finish(&case, &driven))
}

/// Runs the case to the last requested time, then draws the frames it reached, the sequence and
/// the charts. Returns the run's exit code (see [`finish`]).
fn render(case: &Case, opts: &RenderOptions, threads: Option<&str>) -> Result<ExitCode, Failure> {
    let pool = thread_pool(threads)?;
    writable(&opts.out)?;
    let _held = hold_folder(&opts.out, true)?;
    announce(case, opts.until, pool.current_num_threads());
    let mut bar = Progress::new(opts.until);
    let rendered = if case.spec.dimensions == 3 {
        if opts.view == sphlab::render::frame::View::Outline {
            return Err(bad(
                "--view outline: a side view of a case in space is drawn as particles, for now"
                    .to_string(),
            ));
        }
        pool.install(|| pipeline::render::<DVec3>(case, opts, &mut bar))
    } else {
        pool.install(|| pipeline::render::<glam::DVec2>(case, opts, &mut bar))
    };
    bar.finish();
    let rendered = rendered.map_err(|e| (1, e))?;
    report(&rendered.summary);
    for p in &rendered.written {
        say(format!("wrote {}", p.display()));
    }
    Ok(exit_code(case, &rendered.summary, ""))
}

/// How `study` runs its plan.
enum StudyMode {
    /// Every run here (reusing the cache), then the table and figures.
    Local,
    /// Only write the jobs of the runs into the folder.
    EmitJobs(PathBuf),
    /// The table and figures from the jobs' runs in the folder, computing nothing.
    Collect(PathBuf),
    /// Only the K-th run (from 1) into the cache, no table: one job.
    Only(usize),
}

/// The command line as study.md records it: `sphlab` and the options that decide the runs and
/// their numbers, without where files go (--out, --cache) or how the runs were dispatched
/// (--emit-jobs, --collect), so that a collected study reads like the local one.
fn recorded_command() -> String {
    let mut words = vec!["sphlab".to_string()];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let flag = a.split('=').next().unwrap_or_default();
        if ["--out", "--cache", "--emit-jobs", "--collect"].contains(&flag) {
            if !a.contains('=') {
                args.next();
            }
            continue;
        }
        words.push(a);
    }
    words.join(" ")
}

/// Parses the study's options, runs it in a pool of `threads` and writes its files (or its
/// jobs, or one run: see [`StudyMode`]). Exit code 128 + the signal if one stopped it (the files
/// then hold the runs finished before); 1 if a collected study misses runs.
#[allow(clippy::too_many_arguments)]
fn study(
    case_arg: &str,
    dx_list: Option<String>,
    until: Option<f64>,
    out: Option<PathBuf>,
    cache_dir: PathBuf,
    vary: Option<String>,
    threads: Option<&str>,
    mode: StudyMode,
) -> Result<ExitCode, Failure> {
    use sphlab::study::{self, Plan, Vary, cache, jobs, report};
    let case = load_case(case_arg, None)?;
    let parsed_dx = dx_list
        .as_deref()
        .map(parse_dx_list)
        .transpose()
        .map_err(bad)?;
    let parsed_vary: Option<Vary> = vary.as_deref().map(str::parse).transpose().map_err(bad)?;
    let plan = Plan::new(&case, parsed_dx.as_deref(), parsed_vary.as_ref(), until).map_err(bad)?;
    let pool = thread_pool(threads)?;
    if let StudyMode::Only(k) = mode
        && !(1..=plan.runs.len()).contains(&k)
    {
        return Err(bad(format!(
            "--only {k}: the plan has runs 1 to {}",
            plan.runs.len()
        )));
    }
    if let StudyMode::EmitJobs(dir) = &mode {
        let exe = std::env::current_exe()
            .map_err(|e| (1, format!("cannot find the running sphlab to call: {e}")))?;
        let mut plan_args = Vec::new();
        if let Some(d) = dx_list {
            plan_args.extend(["--dx-list".to_string(), d]);
        }
        if let Some(v) = vary {
            plan_args.extend(["--vary".to_string(), v]);
        }
        let opts = jobs::JobOptions {
            exe,
            plan_args,
            // One thread per job unless told: the jobs run side by side.
            threads: threads.map_or(1, |_| pool.current_num_threads()),
            cache: Some(&cache_dir),
        };
        make_dir(dir)?;
        let _held = hold_folder(dir, true)?;
        let written = jobs::emit(&plan, dir, &opts).map_err(|e| (1, e))?;
        for p in &written {
            say(format!("wrote {}", p.display()));
        }
        say(format!(
            "{} jobs: run them with `parallel -j N < {0}/jobs.txt` or `sbatch {0}/slurm.sbatch`, \
             then add `--collect {0}` to this command",
            dir.display()
        ));
        return Ok(ExitCode::SUCCESS);
    }
    let out = out.unwrap_or_else(|| Path::new("out").join(format!("study_{}", case.name())));
    let _held = match mode {
        StudyMode::Only(_) => None,
        _ => {
            writable(&out)?;
            Some(hold_folder(&out, true)?)
        }
    };
    let code_version = cache::code_version().unwrap_or_else(|(version, why)| {
        say(format!(
            "warning: {why}; the cache tells builds of {version} apart by version only"
        ));
        version
    });
    // Installed now, so that a signal during set-up is caught too.
    interrupt::install();
    let stopped = interrupt::interrupted;
    let cache = match &mode {
        StudyMode::Collect(dir) => jobs::runs_dir(dir),
        _ => cache_dir,
    };
    let opts = study::Options {
        compute: !matches!(mode, StudyMode::Collect(_)),
        only: match mode {
            StudyMode::Only(k) => Some(k - 1),
            _ => None,
        },
        ..study::Options::new(Some(cache), code_version, &stopped, study::progress_bar())
    };
    say(format!(
        "{}: {} runs to t = {} s on {} threads, effects: {}",
        case.name(),
        if opts.only.is_some() {
            1
        } else {
            plan.runs.len()
        },
        plan.until,
        pool.current_num_threads(),
        case.effect_names().join(", ")
    ));
    let mut outcome = pool.install(|| study::execute(&plan, &opts));
    opts.bar.finish_and_clear();
    for w in &outcome.warnings {
        say(format!("warning: {w}"));
    }
    if let StudyMode::Only(_) = mode {
        return Ok(if outcome.interrupted {
            ExitCode::from(interrupt::received().map_or(130, interrupt::exit_code))
        } else {
            ExitCode::SUCCESS
        });
    }
    if let StudyMode::Collect(dir) = &mode {
        for (k, why) in &mut outcome.missing {
            let log = jobs::log_file(dir, *k);
            let last = std::fs::read_to_string(&log).ok().and_then(|t| {
                t.lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .map(str::to_string)
            });
            *why = match last {
                Some(line) => format!("{why}; its log {} ends: {line}", log.display()),
                None => format!("{why}; no log at {}: its job has not run", log.display()),
            };
            say(format!(
                "missing: run {} {}: {why}",
                *k + 1,
                plan.runs[*k].label
            ));
        }
    }
    let analysis = report::analyse(&plan, &outcome);
    let written = study::write_outputs(&out, &analysis, &recorded_command()).map_err(|e| {
        (
            1,
            format!("cannot write the study to {}: {e}", out.display()),
        )
    })?;
    println!("{}", analysis.markdown_table());
    if let Some(aligned) = analysis.markdown_alignment_table() {
        println!("{aligned}");
    }
    println!("cost: {}", analysis.cost_sentence());
    for p in &written {
        say(format!("wrote {}", p.display()));
    }
    if outcome.interrupted {
        say(format!(
            "interrupted: {} of {} runs finished; the files hold those",
            outcome.records.len(),
            plan.runs.len()
        ));
        return Ok(ExitCode::from(
            interrupt::received().map_or(130, interrupt::exit_code),
        ));
    }
    if !outcome.missing.is_empty() {
        say(format!(
            "{} of {} runs are missing; the files hold the others",
            outcome.missing.len(),
            plan.runs.len()
        ));
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// What `compare` sets side by side, as given on the command line.
struct Variants {
    case: Option<String>,
    vary: Option<String>,
    dx_list: Option<String>,
    cases: Option<String>,
    dx: Option<f64>,
}

impl Variants {
    /// The runs to compare, as a study plan.
    fn plan(self, until: Option<f64>) -> Result<sphlab::study::Plan, Failure> {
        use sphlab::study::{Plan, Vary, compare};
        if let Some(list) = &self.cases {
            let cases = list
                .split(',')
                .map(|c| load_case(c.trim(), self.dx))
                .collect::<Result<Vec<_>, _>>()?;
            return compare::plan_cases(&cases, until).map_err(bad);
        }
        let name = self.case.as_deref().unwrap_or_default();
        let case = load_case(name, None)?;
        let dx_list = match (self.dx_list.as_deref(), self.dx) {
            (Some(list), _) => Some(parse_dx_list(list).map_err(bad)?),
            (None, Some(dx)) => Some(vec![dx]),
            (None, None) => None,
        };
        let vary: Option<Vary> = self.vary.map(|v| v.parse()).transpose().map_err(bad)?;
        if vary.is_none() && dx_list.as_ref().is_none_or(|l| l.len() < 2) {
            return Err(bad(
                "compare needs variants: --vary KNOB=a,b, --dx-list a,b or --cases A,B".into(),
            ));
        }
        Plan::new(&case, dx_list.as_deref(), vary.as_ref(), until).map_err(bad)
    }
}

/// Runs (or reuses) the variants with their snapshots and writes the comparison's pictures.
fn compare(
    variants: Variants,
    width: &str,
    out: Option<PathBuf>,
    cache_dir: PathBuf,
    framing: Framing,
    threads: Option<&str>,
) -> Result<ExitCode, Failure> {
    use sphlab::study::{self, cache, compare};
    // The runs end at the last frame unless told otherwise (RenderOptions checks the times
    // against the case below).
    let last = pipeline::parse_times(&framing.times, f64::INFINITY)
        .map_err(bad)?
        .last()
        .copied();
    let plan = variants.plan(framing.until.or(last))?;
    let out = out.unwrap_or_else(|| Path::new("out").join(format!("compare_{}", plan.case.name())));
    let opts = framing
        .render_options(&plan.case, width, Some(plan.until), Some(out))
        .map_err(bad)?;
    let pool = thread_pool(threads)?;
    writable(&opts.out)?;
    let _held = hold_folder(&opts.out, true)?;
    let code_version = cache::code_version().unwrap_or_else(|(version, why)| {
        say(format!(
            "warning: {why}; the cache tells builds of {version} apart by version only"
        ));
        version
    });
    interrupt::install();
    let stopped = interrupt::interrupted;
    say(format!(
        "{}: {} variants to t = {} s on {} threads, frames at {:?} s",
        plan.case.name(),
        plan.runs.len(),
        plan.until,
        pool.current_num_threads(),
        opts.times
    ));
    let run_opts = study::Options {
        frames: opts.times.clone(),
        ..study::Options::new(
            Some(cache_dir),
            code_version,
            &stopped,
            study::progress_bar(),
        )
    };
    let outcome = pool.install(|| study::execute(&plan, &run_opts));
    run_opts.bar.finish_and_clear();
    for w in &outcome.warnings {
        say(format!("warning: {w}"));
    }
    let command: Vec<String> = std::env::args()
        .enumerate()
        .map(|(k, a)| if k == 0 { "sphlab".into() } else { a })
        .collect();
    let written =
        compare::write_outputs(&plan, &outcome, &opts, &command.join(" ")).map_err(|e| (1, e))?;
    for p in &written {
        say(format!("wrote {}", p.display()));
    }
    if outcome.interrupted {
        say(format!(
            "interrupted: {} of {} variants finished; the pictures hold those",
            outcome.records.len(),
            plan.runs.len()
        ));
        return Ok(ExitCode::from(
            interrupt::received().map_or(130, interrupt::exit_code),
        ));
    }
    Ok(ExitCode::SUCCESS)
}

fn tui(case: Option<&str>, dx: Option<f64>) -> Result<ExitCode, Failure> {
    use std::io::IsTerminal;
    let initial = case.map(find_case).transpose()?;
    if let (Some(source), Some(dx)) = (&initial, dx) {
        // A spacing the case cannot take is refused here, before the terminal is taken.
        source
            .load()
            .and_then(|c| c.with_dx(dx))
            .map_err(|e| bad(format!("--dx {dx}: {}", e.message)))?;
    }
    if !std::io::stdout().is_terminal() {
        return Err(bad(
            "the explorer needs a terminal; use `sphlab run CASE` for headless runs".into(),
        ));
    }
    sphlab::tui::run(Path::new(CASES_DIR), initial, dx).map_err(|e| (1, e))?;
    Ok(ExitCode::SUCCESS)
}

fn list_cases(dir: &Path, explicit: bool) -> Result<ExitCode, Failure> {
    if explicit && !dir.is_dir() {
        return Err(bad(format!("{}: no such folder of cases", dir.display())));
    }
    let cases = catalogue::catalogue(dir)
        .map_err(|e| bad(format!("{}: cannot list cases: {e}", dir.display())))?;
    if !dir.is_dir() {
        say(format!(
            "(no {} folder here: these are the cases built into sphlab)",
            dir.display()
        ));
    }
    let mut status = ExitCode::SUCCESS;
    println!("{:<22} {:<32} description", "name", "from");
    for (source, case) in cases {
        match case {
            Ok(c) => println!(
                "{:<22} {:<32} {}",
                source.stem(),
                source.describe(),
                c.spec.description
            ),
            Err(e) => {
                say(format!("error: {e}"));
                status = ExitCode::from(BAD_INPUT);
            }
        }
    }
    Ok(status)
}

/// The exit code of a run or resumed run whose files are written (see [`exit_code`]).
fn finish(case: &Case, d: &Driven) -> ExitCode {
    let state = if d.checkpoint.is_some() {
        " (the state in checkpoint.bin)"
    } else {
        ""
    };
    exit_code(case, &d.summary, state)
}

/// 1 if a health check stopped the run, 128 + the signal's number if a signal did (130 for
/// Ctrl-C, 129 for SIGHUP, 143 for SIGTERM). `state` says where the last healthy state went.
fn exit_code(case: &Case, s: &RunSummary, state: &str) -> ExitCode {
    if let Some(failure) = &s.failure {
        return fail(
            1,
            &format!(
                "{}: the run stopped {failure}; the results up to the last healthy sample are \
                 kept{state}",
                case.path.display()
            ),
        );
    }
    if s.interrupted {
        let sig = interrupt::received();
        say(format!(
            "interrupted by {} at t = {:.4} s; the files hold what was done",
            sig.map_or("a signal".into(), interrupt::name),
            s.sim_seconds
        ));
        ExitCode::from(sig.map_or(130, interrupt::exit_code))
    } else {
        ExitCode::SUCCESS
    }
}

fn announce(case: &Case, until: f64, threads: usize) {
    say(format!(
        "{}: dx = {} m, h = {:.5} m, c0 = {:.3} m/s, to t = {until} s, {threads} threads",
        case.name(),
        case.dx(),
        case.h(),
        case.c0(),
    ));
    say(format!("effects: {}", case.effect_names().join(", ")));
}

fn report(s: &RunSummary) {
    let air = if s.air_particles > 0 {
        format!(" + {} air", s.air_particles)
    } else {
        String::new()
    };
    say(format!(
        "done: {} fluid{air} + {} wall particles, {} steps in {:.1} s ({:.2} M particle-steps/s), \
         max density error {:.2}%",
        s.fluid_particles,
        s.wall_particles,
        s.steps,
        s.wall_seconds,
        s.particle_steps_per_second / 1e6,
        100.0 * s.max_density_error
    ));
    if let Some(left) = s.left_tank.sentence() {
        say(left);
    }
}

fn fail(code: u8, message: &str) -> ExitCode {
    say(format!("error: {message}"));
    ExitCode::from(code)
}
