//! Files written while a run goes: PNG frames every so many simulated seconds (OUT/frames/) and
//! the fluid particles as VTK PolyData for ParaView (OUT/vtk/*.vtp, indexed by OUT/particles.pvd,
//! the walls in OUT/vtk/walls.vtp). An [`Observer`] of the run session.

use super::frame::{self, FrameStyle, MAX_WIDTH, MIN_WIDTH};
use super::{ColorRange, Field, frame_file_name, save_png, vtk};
use crate::case::Case;
use crate::output::write_atomic;
use crate::run::{Observer, Session};
use crate::snapshot::Scene;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vtk::Particles;

/// Most frames or particle files one run may write.
pub const MAX_OUTPUTS: usize = 10_000;

/// What to write during a run, as the command line asks for it.
#[derive(Clone, Copy, Debug)]
pub struct WriterOptions {
    /// A PNG frame every so many simulated seconds.
    pub frames_every: Option<f64>,
    /// A VTK particle file every so many simulated seconds.
    pub vtk_every: Option<f64>,
    /// What colours the frames.
    pub field: Field,
    /// Width of the frames [px].
    pub width: u32,
}

impl WriterOptions {
    /// Checks the options as given on the command line.
    pub fn parse(
        frames_every: Option<f64>,
        vtk_every: Option<f64>,
        color: &str,
        width: &str,
    ) -> Result<Self, String> {
        use crate::util::args::positive_seconds;
        positive_seconds("--frames-every", frames_every)?;
        positive_seconds("--vtk-every", vtk_every)?;
        if let Some(v) = frames_every
            && v < 0.001
        {
            return Err(format!(
                "--frames-every must be at least 0.001 s (frame names carry milliseconds), got {v}"
            ));
        }
        Ok(Self {
            frames_every,
            vtk_every,
            field: color.parse()?,
            width: parse_width(width)?,
        })
    }
}

/// `--width` in pixels, within what a frame can be drawn at.
pub fn parse_width(arg: &str) -> Result<u32, String> {
    match arg.trim().parse::<i64>() {
        Ok(w) if (MIN_WIDTH as i64..=MAX_WIDTH as i64).contains(&w) => Ok(w as u32),
        Ok(w) => Err(format!(
            "--width must lie between {MIN_WIDTH} and {MAX_WIDTH} pixels, got {w}"
        )),
        Err(_) => Err(format!(
            "--width must be a whole number of pixels, got {arg:?}"
        )),
    }
}

/// The times k · every up to `until`, with a cap on their number.
fn times(every: Option<f64>, until: f64, flag: &str) -> Result<Vec<f64>, String> {
    let Some(every) = every else {
        return Ok(Vec::new());
    };
    if every > until {
        return Err(format!(
            "{flag} {every} s is longer than the run ({until} s): nothing but t = 0 would be \
             written; choose a shorter interval"
        ));
    }
    let n = (until / every + 1e-9).floor() as u64;
    if n > MAX_OUTPUTS as u64 {
        return Err(format!(
            "{flag} {every} would write {n} files up to t = {until} s (limit {MAX_OUTPUTS}); \
             choose a longer interval"
        ));
    }
    Ok((0..=n)
        .map(|k| ((k as f64 * every) * 1e9).round() / 1e9)
        .collect())
}

/// Writes frames and particle files as the run reaches their times.
pub struct FrameWriter {
    out: PathBuf,
    options: WriterOptions,
    frame_times: Vec<f64>,
    vtk_times: Vec<f64>,
    /// Fixed in advance from the case, so that all frames share one colour scale.
    range: ColorRange,
    scene: Option<Arc<Scene>>,
    pvd: Vec<(f64, String)>,
    /// The same for the moving bodies' wall particles (empty if nothing moves).
    bodies_pvd: Vec<(f64, String)>,
    /// The same for the air particles (empty without `air`).
    air_pvd: Vec<(f64, String)>,
    written: usize,
    /// Bytes of those files.
    bytes: u64,
    /// Time spent drawing and writing, to report what the files cost the run.
    busy: Duration,
}

impl FrameWriter {
    /// The writer of a run of `case` to `until` into `out` (bad intervals are errors); makes
    /// the folders it will write into.
    pub fn new(
        case: &Case,
        until: f64,
        out: &Path,
        options: WriterOptions,
    ) -> Result<Self, String> {
        let frame_times = times(options.frames_every, until, "--frames-every")?;
        let vtk_times = times(options.vtk_every, until, "--vtk-every")?;
        Ok(Self {
            out: out.to_path_buf(),
            range: ColorRange::expected(options.field, case),
            options,
            frame_times,
            vtk_times,
            scene: None,
            pvd: Vec::new(),
            bodies_pvd: Vec::new(),
            air_pvd: Vec::new(),
            written: 0,
            bytes: 0,
            busy: Duration::ZERO,
        })
    }

    /// The folders the writer will write into (to be made before the run).
    pub fn folders(&self) -> Vec<PathBuf> {
        let mut dirs = Vec::new();
        if !self.frame_times.is_empty() {
            dirs.push(self.out.join("frames"));
        }
        if !self.vtk_times.is_empty() {
            dirs.push(self.out.join("vtk"));
        }
        dirs
    }

    /// Files written so far.
    pub fn written(&self) -> usize {
        self.written
    }

    /// Time spent drawing and writing.
    pub fn busy(&self) -> Duration {
        self.busy
    }

    fn write<V: Particles>(&mut self, session: &Session<V>) -> Result<(), String> {
        let sim = session.sim();
        let scene = self
            .scene
            .get_or_insert_with(|| Arc::new(V::scene(session.case(), sim)));
        let snap = V::take(scene, sim);
        let at = |times: &[f64]| times.iter().any(|&t| (t - sim.t).abs() <= 1e-9);
        if at(&self.frame_times) {
            let style = FrameStyle::new(self.options.field, self.range, self.options.width);
            let path = self.out.join("frames").join(frame_file_name(sim.t));
            save_png(&frame::frame(&snap, &style), &path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            self.written += 1;
            self.bytes += file_size(&path);
        }
        if at(&self.vtk_times) {
            if self.pvd.is_empty() {
                let path = self.out.join("vtk/walls.vtp");
                write_atomic(&path, V::walls_vtp(scene, sim).as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            }
            let name = format!("vtk/particles_{:05}.vtp", self.pvd.len());
            let path = self.out.join(&name);
            write_atomic(&path, V::fluid_vtp(&snap, sim).as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            self.bytes += file_size(&path);
            if !snap.moving_walls.is_empty() {
                let bodies = format!("vtk/bodies_{:05}.vtp", self.pvd.len());
                let path = self.out.join(&bodies);
                write_atomic(&path, vtk::bodies_vtp(&snap).as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                self.bodies_pvd.push((sim.t, bodies));
                let index = self.out.join("bodies.pvd");
                write_atomic(&index, vtk::pvd(&self.bodies_pvd).as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", index.display()))?;
            }
            if let Some(air) = sim.air_phase() {
                let file = format!("vtk/air_{:05}.vtp", self.pvd.len());
                let path = self.out.join(&file);
                write_atomic(&path, vtk::air_vtp(sim.t, air).as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                self.air_pvd.push((sim.t, file));
                let index = self.out.join("air.pvd");
                write_atomic(&index, vtk::pvd(&self.air_pvd).as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", index.display()))?;
            }
            self.pvd.push((sim.t, name));
            let index = self.out.join("particles.pvd");
            write_atomic(&index, vtk::pvd(&self.pvd).as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", index.display()))?;
            self.written += 1;
        }
        Ok(())
    }
}

fn file_size(path: &Path) -> u64 {
    std::fs::metadata(path).map_or(0, |m| m.len())
}

impl<V: Particles> Observer<V> for FrameWriter {
    fn times(&self) -> Vec<f64> {
        let mut t = self.frame_times.clone();
        t.extend(&self.vtk_times);
        t
    }

    fn observe(&mut self, session: &Session<V>) -> Result<(), String> {
        let started = Instant::now();
        let result = self.write(session);
        self.busy += started.elapsed();
        result
    }

    /// The files so far, scaled to all the frame and particle files the run will write (or,
    /// before the first is written, nothing known).
    fn bytes_needed(&self) -> u64 {
        let planned = self.frame_times.len() + self.vtk_times.len();
        (self.bytes as f64 / self.written.max(1) as f64 * planned as f64) as u64
    }
}
