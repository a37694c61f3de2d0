//! `sphlab render`: run a case to the requested times and draw it: one PNG frame per time, the
//! frames stacked in sequence.png (like the seed paper's Fig. 9), and the probe charts against
//! experiments or theory ([`super::figures`]), with probes.csv and run.json beside them.

use super::frame::{self, FrameStyle, View};
use super::writer::parse_width;
use super::{ColorRange, Field, chart, figures, frame_file_name, save_png};
use crate::case::Case;
use crate::output::{RunSummary, write_results};
use crate::run::{Observer, Session};
use crate::snapshot::{Scene, Seen, Snapshot};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest sequence.png `render` draws.
pub const MAX_SEQUENCE_PIXELS: f64 = 150e6;

/// What to draw.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Times of the frames [s], sorted, at least 1 ms apart.
    pub times: Vec<f64>,
    pub field: Field,
    /// Width of each frame [px].
    pub width: u32,
    /// Where the run ends (at or after the last frame, so that the charts can cover more).
    pub until: f64,
    pub out: PathBuf,
    /// The part of the tank drawn, [x0, x1, y0, y1] in metres (`--crop`); None: all of it.
    pub crop: Option<[f64; 4]>,
    pub view: View,
    /// Draw the air particles (`--show-air`).
    pub show_air: bool,
}

impl RenderOptions {
    /// Checks the command line's options against `case`; every error is one line.
    pub fn parse(
        case: &Case,
        times: &str,
        color: &str,
        width: &str,
        until: Option<f64>,
        out: Option<PathBuf>,
    ) -> Result<Self, String> {
        let field: Field = color.parse()?;
        let width = parse_width(width)?;
        let max_time = 10.0 * case.spec.time.end;
        let times = parse_times(times, max_time)?;
        // sequence.png holds every frame: keep it to an image a viewer can open.
        let tank = &case.spec.tank;
        let aspect = tank.height / tank.width;
        let pixels = times.len() as f64 * (width as f64).powi(2) * aspect;
        if pixels > MAX_SEQUENCE_PIXELS {
            return Err(format!(
                "{} frames at --width {width} would make a sequence.png of about {:.0} megapixels \
                 (limit {:.0}); ask for fewer times or a smaller width",
                times.len(),
                pixels / 1e6,
                MAX_SEQUENCE_PIXELS / 1e6
            ));
        }
        let last = times.last().copied().unwrap_or(0.0);
        // At least one probe interval, so that `--times 0` still runs and charts something.
        let until = until.unwrap_or_else(|| last.max(case.spec.time.output_interval));
        if !(until.is_finite() && until > 0.0 && until <= max_time) {
            return Err(format!(
                "--until must lie in (0, {max_time}] s (ten times the case's time.end), got {until}"
            ));
        }
        if until < last {
            return Err(format!(
                "--until {until} s ends before the last of --times ({last} s)"
            ));
        }
        Ok(Self {
            times,
            field,
            width,
            until,
            out: out.unwrap_or_else(|| Path::new("renders").join(case.name())),
            crop: None,
            view: View::Particles,
            show_air: false,
        })
    }

    /// With `--crop X0,X1,Y0,Y1`, `--view` and `--show-air`, checked against `case`'s tank.
    pub fn framing(
        mut self,
        case: &Case,
        crop: Option<&str>,
        view: &str,
        show_air: bool,
    ) -> Result<Self, String> {
        self.view = view.parse()?;
        if show_air && case.spec.effects.air.is_none() {
            return Err(format!(
                "--show-air: {} has no air particles (declare [effects.air])",
                case.name()
            ));
        }
        self.show_air = show_air;
        self.crop = crop
            .map(|c| frame::parse_crop(c, tank_box(case)))
            .transpose()?;
        Ok(self)
    }

    /// How the frames are drawn, over `range`.
    pub fn style(&self, range: ColorRange) -> FrameStyle {
        FrameStyle {
            crop: self.crop,
            view: self.view,
            show_air: self.show_air,
            ..FrameStyle::new(self.field, range, self.width)
        }
    }
}

/// The tank with its walls, [x0, x1, y0, y1], as `--crop` may cut it.
pub fn tank_box(case: &Case) -> [f64; 4] {
    let d = case.wall_layers() as f64 * case.dx();
    let t = &case.spec.tank;
    [-d, t.width + d, -d, t.height + d]
}

/// Parses `--times` ("0.2,0.4"): non-empty, each finite and in [0, max], at least 1 ms apart
/// (frame names carry milliseconds).
pub fn parse_times(arg: &str, max: f64) -> Result<Vec<f64>, String> {
    let mut times = Vec::new();
    for item in arg.split(',') {
        let t: f64 = item.trim().parse().map_err(|_| {
            format!(
                "--times takes comma-separated seconds like 0.2,0.4, and {item:?} is not a number"
            )
        })?;
        if !(t.is_finite() && t >= 0.0) {
            return Err(format!("--times: {t} is not a time ≥ 0 s"));
        }
        if t > max {
            return Err(format!(
                "--times: {t} s is beyond {max} s, ten times the case's time.end; \
                 choose earlier times"
            ));
        }
        times.push(t);
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    for pair in times.windows(2) {
        if frame_file_name(pair[0]) == frame_file_name(pair[1]) {
            return Err(format!(
                "--times {} and {} would both be drawn to {}: keep times at least 1 ms apart",
                pair[0],
                pair[1],
                frame_file_name(pair[0])
            ));
        }
    }
    Ok(times)
}

/// What a render did: its run's summary and the files it wrote.
pub struct Rendered {
    pub summary: RunSummary,
    pub written: Vec<PathBuf>,
}

/// Snapshots at the requested times.
pub struct Snapshots {
    times: Vec<f64>,
    /// Sample the fluid fraction too, to draw the free surface.
    surface: bool,
    scene: Option<Arc<Scene>>,
    pub snaps: Vec<Snapshot>,
}

impl Snapshots {
    pub fn at(times: &[f64], surface: bool) -> Self {
        Self {
            times: times.to_vec(),
            surface,
            scene: None,
            snaps: Vec::new(),
        }
    }
}

impl<V: Seen> Observer<V> for Snapshots {
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn observe(&mut self, s: &Session<V>) -> Result<(), String> {
        let scene = self
            .scene
            .get_or_insert_with(|| Arc::new(V::scene(s.case(), s.sim())));
        let snap = V::take(scene, s.sim());
        self.snaps.push(if self.surface {
            V::with_surface(snap, s.sim())
        } else {
            snap
        });
        Ok(())
    }
}

/// Runs `case` to `opts.until` (with `progress` watching), then draws the frames it reached, the
/// sequence and the charts into `opts.out`, and writes probes.csv and run.json. A run stopped
/// early (a health check, Ctrl-C) still draws what it reached; its summary says why. Errors are
/// files that could not be written.
pub fn render<V: Seen>(
    case: &Case,
    opts: &RenderOptions,
    progress: impl Observer<V>,
) -> Result<Rendered, String> {
    let io = |path: &Path, e: std::io::Error| format!("cannot write {}: {e}", path.display());
    std::fs::create_dir_all(&opts.out).map_err(|e| io(&opts.out, e))?;
    // With air particles the interface is drawn over the water, so the frames need it too.
    let surface = opts.view == View::Outline || case.spec.effects.air.is_some();
    let mut snapshots = Snapshots::at(&opts.times, surface);
    let mut session = Session::<V>::set_up(case.clone());
    let stop = session.run_to(opts.until, &mut (progress, &mut snapshots));
    let snaps = snapshots.snaps;
    let style = opts.style(ColorRange::of(opts.field, &snaps));
    let mut written = Vec::new();
    for snap in &snaps {
        let path = opts.out.join(frame_file_name(snap.t));
        save_png(&frame::frame(snap, &style), &path).map_err(|e| io(&path, e))?;
        written.push(path);
    }
    let path = opts.out.join("sequence.png");
    save_png(&frame::sequence(&snaps, &style), &path).map_err(|e| io(&path, e))?;
    written.push(path);
    for fig in figures::figures(case, session.series()) {
        let path = opts.out.join(fig.file);
        let pixmap = chart::draw(&fig.chart, figures::CHART_WIDTH, figures::CHART_HEIGHT);
        save_png(&pixmap, &path).map_err(|e| io(&path, e))?;
        written.push(path);
    }
    let summary = session.summary(&stop);
    write_results(&opts.out, session.series(), &summary).map_err(|e| {
        format!(
            "cannot write results to {}: {e}",
            opts.out.as_path().display()
        )
    })?;
    written.push(opts.out.join("probes.csv"));
    written.push(opts.out.join("run.json"));
    Ok(Rendered { summary, written })
}
