//! The explorer's state and its update logic: keys in, worker commands out, worker results
//! merged in. Nothing here touches a terminal or a thread, so all of it is testable directly.

use super::colour::ColourMode;
use super::worker::{Command, Outbox, RunState};
use crate::case::catalogue::{self, Source};
use crate::case::schema::ProbeKind;
use crate::case::{Case, CaseError};
use crate::render::frame::{self, FrameStyle};
use crate::render::{ColorRange, Field, save_png};
use crate::snapshot::{AXES, Plane, Snapshot};
use crate::sph::effects::{self, EffectInfo};
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Particle counts the explorer refuses to go beyond with `+`: a terminal cannot show more, and
/// a step would no longer fit between two key presses on a laptop.
pub const MAX_FLUID_PARTICLES: f64 = 60_000.0;
/// Fewest particles across the thinnest fluid block that `-` allows.
pub const MIN_PARTICLES_ACROSS: f64 = 6.0;
/// `+` and `-` multiply the particle count by 2 (dx by 1/√2) or divide it by 2; in space dx
/// goes by 2^(1/3) ([`refinement`]).
pub const REFINE: f64 = std::f64::consts::SQRT_2;

/// The factor `+` divides dx by in `case`'s dimension: the one that doubles the particles.
pub fn refinement(case: &Case) -> f64 {
    if case.spec.dimensions == 3 {
        2f64.cbrt()
    } else {
        REFINE
    }
}

/// Playback speeds in simulated seconds per wall-clock second; None: as fast as possible.
pub const SPEEDS: [Option<f64>; 9] = [
    Some(1.0 / 64.0),
    Some(1.0 / 32.0),
    Some(1.0 / 16.0),
    Some(1.0 / 8.0),
    Some(0.25),
    Some(0.5),
    Some(1.0),
    Some(2.0),
    None,
];

/// A case the explorer lists: a file in the cases folder, or a built-in case.
#[derive(Clone, Debug)]
pub struct CaseEntry {
    pub source: Source,
    pub name: String,
    /// The one-line description, or why the file does not load.
    pub description: String,
    pub broken: bool,
}

impl CaseEntry {
    pub fn read(source: Source) -> Self {
        let case = source.load();
        Self::of(source, case)
    }

    fn of(source: Source, case: Result<Case, CaseError>) -> Self {
        match case {
            Ok(c) => Self {
                name: c.name().to_string(),
                description: c.spec.description.clone(),
                broken: false,
                source,
            },
            Err(e) => Self {
                name: source.stem(),
                description: format!("does not load: {}", e.message),
                broken: true,
                source,
            },
        }
    }
}

/// The case files in `dir`, sorted by file name, then the built-in cases no file replaces
/// ([`catalogue::catalogue`]); only the built-in ones if the folder cannot be read.
pub fn list_cases(dir: &Path) -> Vec<CaseEntry> {
    let all = catalogue::catalogue(dir).unwrap_or_else(|_| catalogue::built_ins());
    all.into_iter().map(|(s, c)| CaseEntry::of(s, c)).collect()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourField {
    Speed,
    Pressure,
}

impl ColourField {
    /// The renderer's name for it.
    pub fn field(self) -> Field {
        match self {
            ColourField::Speed => Field::Speed,
            ColourField::Pressure => Field::Pressure,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overlay {
    None,
    Help,
    Info,
}

/// The case being explored: as loaded (at the chosen dx) and as run (minus switched-off effects).
#[derive(Clone, Debug)]
pub struct Loaded {
    /// Where the case came from (the entry of the list it was loaded from).
    pub source: Source,
    pub base: Case,
    pub case: Case,
    /// Effects switched off, by the keys of the registry ([`EffectInfo::switch`]).
    pub disabled: Vec<&'static EffectInfo>,
}

/// Probe samples of the current run.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
}

pub struct App {
    pub entries: Vec<CaseEntry>,
    pub selected: usize,
    pub loaded: Option<Loaded>,
    pub snapshot: Option<Snapshot>,
    pub series: Series,
    pub state: RunState,
    pub error: Option<String>,
    pub steps_per_second: f64,
    pub wall_per_sim: f64,
    /// Simulated seconds per wall-clock second over the last half second or so.
    pub sim_per_wall: f64,
    pub field: ColourField,
    pub colours: ColourMode,
    /// Index into [`SPEEDS`].
    pub speed: usize,
    pub overlay: Overlay,
    /// Lines scrolled in the overlay (↑/↓ while it is open).
    pub scroll: u16,
    /// Which group of probes the graph shows (`g`): see [`App::graph_groups`].
    pub graph_group: usize,
    /// The last thing the explorer has to tell the user.
    pub message: Option<String>,
    pub quit: bool,
    /// A command in flight: its sequence number, when its key was pressed, and the key.
    pub pending: Option<(u64, Instant, String)>,
    /// Where `p` saves frames: DIR/<case>/snapshots/ (`out`, as `sphlab run` writes to out/).
    pub png_dir: PathBuf,
    /// Draw the air particles (key A), in a case with `air`.
    pub show_air: bool,
    /// A case in space: the plane it is seen in (key o).
    pub plane: Plane,
    /// A case in space: a slice through the tank instead of the projection (key d).
    pub slicing: bool,
    /// Where the slice lies along each axis x, y, z [m] (keys < >): the one along the line of
    /// sight of the plane is used.
    pub slice_at: [f64; 3],
}

impl App {
    pub fn new(entries: Vec<CaseEntry>, colours: ColourMode) -> Self {
        Self {
            entries,
            selected: 0,
            loaded: None,
            snapshot: None,
            series: Series::default(),
            state: RunState::Idle,
            error: None,
            steps_per_second: 0.0,
            wall_per_sim: 0.0,
            sim_per_wall: 0.0,
            field: ColourField::Speed,
            colours,
            speed: SPEEDS.len() - 1,
            overlay: Overlay::None,
            scroll: 0,
            graph_group: 0,
            message: None,
            quit: false,
            pending: None,
            png_dir: PathBuf::from("out"),
            show_air: true,
            plane: Plane::default(),
            slicing: false,
            slice_at: [0.0; 3],
        }
    }

    /// Handles one key; returns the command for the solver, if any.
    pub fn on_key(&mut self, key: KeyEvent) -> Option<Command> {
        if key.kind == KeyEventKind::Release {
            return None;
        }
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        if ctrl && matches!(key.code, KeyCode::Char('c') | KeyCode::Char('q')) {
            self.quit = true;
            return None;
        }
        // An overlay takes the keys that close or scroll it, and lets the others through.
        if self.overlay != Overlay::None {
            // Esc typed quickly before a key arrives as Alt+key: close, then take the key.
            let alt = key.modifiers.contains(KeyModifiers::ALT);
            match key.code {
                KeyCode::Esc | KeyCode::Char('q') => {
                    self.overlay = Overlay::None;
                    return None;
                }
                _ if alt => {
                    self.overlay = Overlay::None;
                    return self.on_key(KeyEvent::new(key.code, KeyModifiers::NONE));
                }
                KeyCode::Up | KeyCode::Char('k') => {
                    self.scroll = self.scroll.saturating_sub(1);
                    return None;
                }
                KeyCode::Down | KeyCode::Char('j') => {
                    self.scroll = self.scroll.saturating_add(1);
                    return None;
                }
                KeyCode::PageUp => {
                    self.scroll = self.scroll.saturating_sub(10);
                    return None;
                }
                KeyCode::PageDown => {
                    self.scroll = self.scroll.saturating_add(10);
                    return None;
                }
                _ => {}
            }
        }
        match key.code {
            KeyCode::Char('q') | KeyCode::Esc => {
                self.quit = true;
                None
            }
            KeyCode::Char('?') | KeyCode::Char('h') | KeyCode::F(1) => {
                self.toggle_overlay(Overlay::Help);
                None
            }
            KeyCode::Char('i') => {
                self.toggle_overlay(Overlay::Info);
                None
            }
            KeyCode::Up | KeyCode::Char('k') => {
                self.selected = self.selected.saturating_sub(1);
                None
            }
            KeyCode::Down | KeyCode::Char('j') => {
                if self.selected + 1 < self.entries.len() {
                    self.selected += 1;
                }
                None
            }
            KeyCode::Enter => self.load_selected(),
            KeyCode::Char(' ') => match self.state {
                RunState::Running => Some(Command::Pause),
                RunState::Paused => Some(Command::Resume),
                RunState::Finished => {
                    self.say("running on beyond the case's end time (Space pauses)");
                    Some(Command::Resume)
                }
                RunState::Failed => {
                    self.say("the run failed: r restarts it, + refines it");
                    None
                }
                _ => self.nothing_loaded(),
            },
            KeyCode::Char('.') | KeyCode::Right => match self.state {
                RunState::Paused => Some(Command::Step),
                RunState::Finished => {
                    self.say("the run reached its end time: Space runs on beyond it, r restarts");
                    None
                }
                RunState::Running => {
                    self.say("Space pauses; then . or → advances one step");
                    None
                }
                _ => self.nothing_loaded(),
            },
            KeyCode::Char('+') | KeyCode::Char('=') => self.refine(true),
            KeyCode::Char('-') | KeyCode::Char('_') => self.refine(false),
            KeyCode::Char('r') => {
                let loaded = self.loaded.clone()?;
                self.say(format!("restarting {}", loaded.case.name()));
                self.start(loaded)
            }
            KeyCode::Char('c') => {
                self.field = match self.field {
                    ColourField::Speed => ColourField::Pressure,
                    ColourField::Pressure => ColourField::Speed,
                };
                None
            }
            KeyCode::Char('A') => {
                if let Some(name) = self.in_space() {
                    self.say(format!(
                        "{name} is a case in space: it has no air particles (the air model is \
                         the plane's only, for now)"
                    ));
                    return None;
                }
                self.show_air = !self.show_air;
                None
            }
            KeyCode::Char('o') => {
                self.space_view()?;
                self.plane = self.plane.next();
                self.say(self.view_label());
                Some(Command::View(self.plane))
            }
            KeyCode::Char('d') => {
                self.space_view()?;
                self.slicing = !self.slicing;
                self.say(self.view_label());
                None
            }
            KeyCode::Char('<') | KeyCode::Char('>') => {
                let (extent, dx) = self.space_view()?;
                let axis = self.plane.axes()[2];
                if self.slicing {
                    let by = if key.code == KeyCode::Char('<') {
                        -2.0 * dx
                    } else {
                        2.0 * dx
                    };
                    self.slice_at[axis] = (self.slice_at[axis] + by).clamp(0.0, extent);
                }
                self.slicing = true;
                self.say(self.view_label());
                None
            }
            KeyCode::Char('g') => {
                let n = self.graph_groups().len().max(1);
                self.graph_group = (self.graph_group + 1) % n;
                None
            }
            KeyCode::Char(c) if effects::switched_by(c).is_some() => {
                self.toggle_effect(effects::switched_by(c)?)
            }
            KeyCode::Char('[') => {
                self.speed = self.speed.saturating_sub(1);
                self.say(format!("playback: {}", speed_label(SPEEDS[self.speed])));
                Some(Command::Speed(SPEEDS[self.speed]))
            }
            KeyCode::Char(']') => {
                self.speed = (self.speed + 1).min(SPEEDS.len() - 1);
                self.say(format!("playback: {}", speed_label(SPEEDS[self.speed])));
                Some(Command::Speed(SPEEDS[self.speed]))
            }
            KeyCode::Char('p') => {
                match (self.shown(), &self.loaded) {
                    (Some(snap), Some(l)) => {
                        match export_png(&snap, &l.case, self.field, &self.png_dir) {
                            Ok(path) => self.say(format!("saved {}", path.display())),
                            Err(e) => self.say(e),
                        }
                    }
                    (None, Some(_)) => self.say("no frame to save yet: the case is being set up"),
                    (_, None) => {
                        self.nothing_loaded();
                    }
                }
                None
            }
            _ => None,
        }
    }

    /// Merges what the worker published.
    pub fn on_update(&mut self, out: Outbox) {
        if out.reset {
            self.series = Series::default();
            self.snapshot = None;
        }
        for (t, v) in out.samples {
            self.series.times.push(t);
            self.series.values.push(v);
        }
        if let Some(s) = out.snapshot {
            self.snapshot = Some(s);
        }
        if out.state == RunState::Failed && self.state != RunState::Failed {
            self.overlay = Overlay::None;
        }
        if out.state == RunState::Finished && self.state != RunState::Finished {
            let t = self.snapshot.as_ref().map_or(0.0, |s| s.t);
            self.say(format!(
                "end of case reached (t = {t} s): Space runs on beyond it, r restarts"
            ));
        }
        self.state = out.state;
        self.error = out.error;
        self.steps_per_second = out.steps_per_second;
        self.wall_per_sim = out.wall_per_sim;
        self.sim_per_wall = out.sim_per_wall;
    }

    /// The key that caused a command; called once the command is sent.
    pub fn sent(&mut self, seq: u64, key: &str, at: Instant) {
        self.pending = Some((seq, at, key.to_string()));
    }

    /// Loads the selected case file at its own resolution.
    pub fn load_selected(&mut self) -> Option<Command> {
        self.load_selected_at(None)
    }

    /// Loads the selected case file at spacing `dx` (None: the case's own).
    pub fn load_selected_at(&mut self, dx: Option<f64>) -> Option<Command> {
        let entry = self.entries.get(self.selected)?;
        let source = entry.source.clone();
        let loaded = entry.source.load().and_then(|c| match dx {
            Some(dx) => c.with_dx(dx),
            None => Ok(c),
        });
        match loaded {
            Ok(case) => {
                self.graph_group = 0;
                let size = tank_size(&case);
                self.slice_at = [0.5 * size[0], 0.5 * size[1], 0.5 * case.water_depth()];
                self.say(format!(
                    "{}: dx = {} → about {} fluid particles",
                    case.name(),
                    format_dx(case.dx()),
                    fluid_particles(&case)
                ));
                self.start(Loaded {
                    source,
                    base: case.clone(),
                    case,
                    disabled: Vec::new(),
                })
            }
            Err(e) => {
                self.say(e.to_string());
                None
            }
        }
    }

    fn start(&mut self, loaded: Loaded) -> Option<Command> {
        let case = Box::new(loaded.case.clone());
        self.loaded = Some(loaded);
        self.state = RunState::Loading;
        self.error = None;
        self.series = Series::default();
        Some(Command::Load {
            case,
            paused: false,
        })
    }

    /// `+` (finer) or `-`: twice or half the particles.
    fn refine(&mut self, finer: bool) -> Option<Command> {
        let Some(loaded) = &self.loaded else {
            return self.nothing_loaded();
        };
        let factor = refinement(&loaded.base);
        self.change_dx(if finer { 1.0 / factor } else { factor })
    }

    fn change_dx(&mut self, factor: f64) -> Option<Command> {
        let Some(loaded) = self.loaded.clone() else {
            return self.nothing_loaded();
        };
        let dx = loaded.base.dx() * factor;
        let particles = estimate_fluid_particles(&loaded.base, dx);
        let thinnest = loaded
            .base
            .spec
            .fluid_blocks
            .iter()
            .map(|b| {
                let across = (b.x[1] - b.x[0]).min(b.y[1] - b.y[0]);
                match b.z {
                    Some(z) if loaded.base.spec.dimensions == 3 => across.min(z[1] - z[0]),
                    _ => across,
                }
            })
            .fold(f64::INFINITY, f64::min);
        if particles > MAX_FLUID_PARTICLES {
            self.say(format!(
                "dx = {} would need ~{:.0} fluid particles, more than the explorer's limit of \
                 {:.0}; use `sphlab run --dx` for that",
                format_dx(dx),
                particles,
                MAX_FLUID_PARTICLES
            ));
            return None;
        }
        if thinnest / dx < MIN_PARTICLES_ACROSS {
            self.say(format!(
                "dx = {} would leave fewer than {MIN_PARTICLES_ACROSS} particles across the water",
                format_dx(dx)
            ));
            return None;
        }
        let apply = |c: &Case| c.clone().with_dx(dx);
        let rebuilt = apply(&loaded.base).and_then(|base| {
            let mut case = base.clone();
            for effect in &loaded.disabled {
                case = case.without_effect(effect.name)?;
            }
            Ok((base, case))
        });
        match rebuilt {
            Ok((base, case)) => {
                self.say(format!(
                    "dx = {} → about {} fluid particles (restarting)",
                    format_dx(dx),
                    fluid_particles(&case)
                ));
                self.start(Loaded {
                    source: loaded.source,
                    base,
                    case,
                    disabled: loaded.disabled,
                })
            }
            Err(e) => {
                self.say(format!("dx = {}: {}", format_dx(dx), e.message));
                None
            }
        }
    }

    fn toggle_effect(&mut self, effect: &'static EffectInfo) -> Option<Command> {
        let Some(mut loaded) = self.loaded.clone() else {
            return self.nothing_loaded();
        };
        if !loaded.base.spec.effects.is_declared(effect.name) {
            self.say(format!(
                "{} declares no {}",
                loaded.base.name(),
                effect.label
            ));
            return None;
        }
        let now_off = if let Some(k) = loaded.disabled.iter().position(|d| *d == effect) {
            loaded.disabled.remove(k);
            false
        } else {
            loaded.disabled.push(effect);
            true
        };
        let mut case = loaded.base.clone();
        for e in &loaded.disabled {
            match case.without_effect(e.name) {
                Ok(c) => case = c,
                Err(e) => {
                    self.say(e.to_string());
                    return None;
                }
            }
        }
        loaded.case = case;
        self.say(format!(
            "{} {} (restarting)",
            effect.label,
            if now_off { "off" } else { "on" }
        ));
        self.start(loaded)
    }

    /// The loaded case's name, if it is a case in space.
    pub fn in_space(&self) -> Option<&str> {
        self.loaded
            .as_ref()
            .filter(|l| l.case.spec.dimensions == 3)
            .map(|l| l.case.name())
    }

    /// For the view keys: the tank's extent along the plane's line of sight and dx, if a case
    /// in space is loaded; else None, having said why.
    fn space_view(&mut self) -> Option<(f64, f64)> {
        let Some(l) = &self.loaded else {
            self.nothing_loaded();
            return None;
        };
        let c = &l.case;
        if c.spec.dimensions != 3 {
            let name = c.name().to_string();
            self.say(format!(
                "{name} is a case in the plane: it has one view (o, d and < > choose the view \
                 of a case in space)"
            ));
            return None;
        }
        Some((tank_size(c)[self.plane.axes()[2]], c.dx()))
    }

    /// What the particle view of a case in space shows, in words.
    pub fn view_label(&self) -> String {
        let [a, u, d] = self.plane.axes();
        let name = self.plane.name();
        let (across, up, along) = (AXES[a], AXES[u], AXES[d]);
        match self.slice() {
            Some((at, half)) => format!(
                "{name} view, {across} across, {up} up: the slice {along} = {at:.3} m ± {} \
                 (< > move it, d: the projection, o: next plane)",
                format_dx(half)
            ),
            None => format!(
                "{name} view, {across} across, {up} up: all the particles, near ones over far \
                 ones, seen along {along} (d: a slice, o: next plane)"
            ),
        }
    }

    /// The slice of a case in space when one is shown: where it lies along the plane's line of
    /// sight and its half thickness [m] (dx: a slab two spacings thick).
    pub fn slice(&self) -> Option<(f64, f64)> {
        self.in_space()?;
        let dx = self.loaded.as_ref()?.case.dx();
        self.slicing
            .then(|| (self.slice_at[self.plane.axes()[2]], dx))
    }

    /// The snapshot as the particle view shows it: whole, or in a case in space seen as a
    /// slice, the particles and walls within it (along the line of sight of the snapshot's
    /// own plane, which the view key changes one snapshot later).
    pub fn shown(&self) -> Option<Cow<'_, Snapshot>> {
        let snap = self.snapshot.as_ref()?;
        let (Some(view), true, Some(l)) = (snap.scene.space, self.slicing, &self.loaded) else {
            return Some(Cow::Borrowed(snap));
        };
        let dx = l.case.dx();
        let depth = view.depth(self.slice_at[view.plane.axes()[2]]);
        Some(Cow::Owned(snap.slab(depth - dx..=depth + dx)))
    }

    fn toggle_overlay(&mut self, o: Overlay) {
        self.overlay = if self.overlay == o { Overlay::None } else { o };
        self.scroll = 0;
    }

    fn nothing_loaded(&mut self) -> Option<Command> {
        if self.loaded.is_none() {
            self.say("no case loaded: pick one with ↑/↓ and press Enter");
        }
        None
    }

    pub fn say(&mut self, m: impl Into<String>) {
        self.message = Some(m.into());
    }

    /// Groups of probes sharing an axis, for one graph each: the fronts, the surface heights,
    /// the pressures (those compared with other simulations only after the measured ones, as
    /// `sphlab render` charts them apart), the bubbles. Indices into the case's probes.
    pub fn graph_groups(&self) -> Vec<Vec<usize>> {
        let Some(l) = &self.loaded else {
            return Vec::new();
        };
        let probes = &l.case.spec.probes;
        let group = |k: usize| match probes[k].kind {
            ProbeKind::Front => 0,
            ProbeKind::Surface => 1,
            ProbeKind::Pressure if l.case.compared_with_simulations_only(&probes[k].name) => 3,
            ProbeKind::Pressure => 2,
            ProbeKind::Bubble => 4,
            ProbeKind::Force => 5,
            ProbeKind::Motion => 6,
        };
        (0..7)
            .map(|g| {
                (0..probes.len())
                    .filter(|&k| group(k) == g)
                    .collect::<Vec<usize>>()
            })
            .filter(|g| !g.is_empty())
            .collect()
    }

    /// The command whose effect the user is waiting for has been carried out by the worker:
    /// returns its key and how long ago it was pressed.
    pub fn acknowledged(&mut self, ack: u64) -> Option<(String, std::time::Duration)> {
        let seq = self.pending.as_ref()?.0;
        if ack < seq {
            return None;
        }
        let (_, at, key) = self.pending.take()?;
        Some((key, at.elapsed()))
    }
}

/// `p`: draws the snapshot the way `sphlab render` draws its frames (its colour scale the one the
/// explorer shows, fixed by the case) into `dir/<case>/snapshots/t<time>_step<n>.png`.
pub fn export_png(
    snap: &Snapshot,
    case: &Case,
    field: ColourField,
    dir: &Path,
) -> Result<PathBuf, String> {
    let field = field.field();
    let style = FrameStyle::new(field, ColorRange::expected(field, case), 800);
    let folder = dir.join(case.name()).join("snapshots");
    std::fs::create_dir_all(&folder)
        .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    let path = folder.join(format!("t{:.5}_step{}.png", snap.t, snap.steps));
    save_png(&frame::frame(snap, &style), &path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

pub fn speed_label(s: Option<f64>) -> String {
    match s {
        None => "max".to_string(),
        Some(x) if x >= 1.0 => format!("{x}× real time"),
        Some(x) => format!("1/{:.0}× real time", 1.0 / x),
    }
}

pub fn format_dx(dx: f64) -> String {
    if dx < 0.1 {
        format!("{:.3} mm", dx * 1e3)
    } else {
        format!("{dx:.3} m")
    }
}

/// Fluid particles the case's blocks hold at dx (ignores overlaps and obstacles); in space
/// the blocks are boxes.
pub fn estimate_fluid_particles(case: &Case, dx: f64) -> f64 {
    let layers = |r: [f64; 2]| ((r[1] - r[0]) / dx).round();
    case.spec
        .fluid_blocks
        .iter()
        .map(|b| {
            let plane = layers(b.x) * layers(b.y);
            match b.z {
                Some(z) if case.spec.dimensions == 3 => plane * layers(z),
                _ => plane,
            }
        })
        .sum()
}

/// The tank's inner extents along x, y and z [m] (in the plane: its width, height and 0).
pub fn tank_size(case: &Case) -> [f64; 3] {
    let t = &case.spec.tank;
    match t.depth {
        Some(depth) if case.spec.dimensions == 3 => [t.width, depth, t.height],
        _ => [t.width, t.height, 0.0],
    }
}

/// About how many fluid particles the case sets up: each block's extents in whole spacings (the
/// set-up's one lattice may hold a layer fewer where a block does not start on it: 10,500, not
/// 10,850, in dam_break_3d at dx = 0.04).
pub fn fluid_particles(case: &Case) -> usize {
    estimate_fluid_particles(case, case.dx()) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crossterm::event::KeyEvent;

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    fn app() -> App {
        App::new(list_cases(Path::new("cases")), ColourMode::TrueColour)
    }

    fn select(app: &mut App, name: &str) {
        app.selected = app.entries.iter().position(|e| e.name == name).unwrap();
    }

    #[test]
    fn lists_every_case_with_its_description() {
        let a = app();
        let names: Vec<&str> = a.entries.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "dam_break",
                "dam_break_3d",
                "dam_break_gate",
                "dam_break_impact",
                "dam_break_obstacle",
                "diving_bell",
                "diving_bell_air",
                "drop_on_pool",
                "floating_box",
                "floating_box_roll_decay",
                "floating_box_waves",
                "sinking_cylinder",
                "sloshing",
                "still_water",
                "wave_flume"
            ]
        );
        assert!(a.entries[0].description.starts_with("Koshizuka & Oka"));
    }

    #[test]
    fn navigation_and_load() {
        let mut a = app();
        a.on_key(key(KeyCode::Up));
        assert_eq!(a.selected, 0);
        a.on_key(key(KeyCode::Char('j')));
        a.on_key(key(KeyCode::Down));
        assert_eq!(a.selected, 2);
        for _ in 0..a.entries.len() {
            a.on_key(key(KeyCode::Down));
        }
        assert_eq!(a.selected, a.entries.len() - 1);
        a.on_key(key(KeyCode::Char('k')));
        a.on_key(key(KeyCode::Char('k')));
        let cmd = a.on_key(key(KeyCode::Enter));
        match cmd {
            Some(Command::Load { case, paused }) => {
                assert_eq!(case.name(), "sloshing");
                assert!(!paused);
            }
            other => panic!("expected a load, got {other:?}"),
        }
        assert_eq!(a.state, RunState::Loading);
    }

    #[test]
    fn refine_and_coarsen_within_limits() {
        let mut a = app();
        select(&mut a, "dam_break");
        a.on_key(key(KeyCode::Enter));
        let Some(Command::Load { case, .. }) = a.on_key(key(KeyCode::Char('+'))) else {
            panic!("+ restarts")
        };
        assert!((case.dx() - 0.00365 / REFINE).abs() < 1e-12);
        assert!(a.message.as_ref().unwrap().contains("fluid particles"));
        // Refining on and on stops at the limit with a message and no command.
        let mut refused = false;
        for _ in 0..20 {
            if a.on_key(key(KeyCode::Char('+'))).is_none() {
                refused = true;
                break;
            }
        }
        assert!(refused);
        assert!(a.message.as_ref().unwrap().contains("limit"));
        let n = fluid_particles(&a.loaded.as_ref().unwrap().case) as f64;
        assert!(n <= MAX_FLUID_PARTICLES);
        for _ in 0..30 {
            if a.on_key(key(KeyCode::Char('-'))).is_none() {
                break;
            }
        }
        assert!(a.message.as_ref().unwrap().contains("fewer than"));
    }

    #[test]
    fn effects_toggle_and_survive_refinement() {
        let mut a = app();
        select(&mut a, "dam_break");
        a.on_key(key(KeyCode::Enter));
        let Some(Command::Load { case, .. }) = a.on_key(key(KeyCode::Char('e'))) else {
            panic!("e restarts")
        };
        assert!(!case.effect_names().contains(&"density_diffusion"));
        let Some(Command::Load { case, .. }) = a.on_key(key(KeyCode::Char('+'))) else {
            panic!("+ restarts")
        };
        assert!(!case.effect_names().contains(&"density_diffusion"));
        let Some(Command::Load { case, .. }) = a.on_key(key(KeyCode::Char('e'))) else {
            panic!("e restarts")
        };
        assert!(case.effect_names().contains(&"density_diffusion"));
        assert!(a.message.as_ref().unwrap().contains("density diffusion on"));
    }

    #[test]
    fn pause_step_speed_and_quit() {
        let mut a = app();
        assert!(a.on_key(key(KeyCode::Char(' '))).is_none());
        assert!(a.message.as_ref().unwrap().contains("no case loaded"));
        a.on_key(key(KeyCode::Enter));
        a.state = RunState::Running;
        assert!(matches!(
            a.on_key(key(KeyCode::Char(' '))),
            Some(Command::Pause)
        ));
        a.state = RunState::Paused;
        assert!(matches!(
            a.on_key(key(KeyCode::Char('.'))),
            Some(Command::Step)
        ));
        assert!(matches!(a.on_key(key(KeyCode::Right)), Some(Command::Step)));
        assert!(matches!(
            a.on_key(key(KeyCode::Char(' '))),
            Some(Command::Resume)
        ));
        assert!(matches!(
            a.on_key(key(KeyCode::Char(']'))),
            Some(Command::Speed(None))
        ));
        assert!(matches!(
            a.on_key(key(KeyCode::Char('['))),
            Some(Command::Speed(Some(x))) if x == 2.0
        ));
        a.on_key(key(KeyCode::Char('p')));
        assert!(a.message.as_ref().unwrap().contains("no frame to save yet"));
        a.on_key(key(KeyCode::Char('?')));
        assert_eq!(a.overlay, Overlay::Help);
        a.on_key(key(KeyCode::Down));
        a.on_key(key(KeyCode::Down));
        assert_eq!(a.scroll, 2, "arrows scroll an open panel");
        a.on_key(key(KeyCode::Esc));
        assert_eq!(a.overlay, Overlay::None);
        // Esc then c typed fast arrives as Alt+c: the panel closes and c still acts.
        a.on_key(key(KeyCode::Char('i')));
        a.on_key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::ALT));
        assert_eq!(a.overlay, Overlay::None);
        assert_eq!(a.field, ColourField::Pressure);
        assert!(!a.quit);
        a.on_key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL));
        assert!(a.quit);
    }

    #[test]
    fn p_saves_the_frame_as_png() {
        let mut a = app();
        select(&mut a, "still_water");
        a.on_key(key(KeyCode::Enter));
        let case = a
            .loaded
            .as_ref()
            .unwrap()
            .case
            .clone()
            .with_dx(0.02)
            .unwrap();
        a.loaded.as_mut().unwrap().case = case.clone();
        let sim = case.build();
        let scene = std::sync::Arc::new(crate::snapshot::Scene::new(&case, &sim));
        a.snapshot = Some(Snapshot::take(&scene, &sim));
        a.png_dir = std::env::temp_dir().join(format!("sphlab_tui_png_{}", std::process::id()));
        a.on_key(key(KeyCode::Char('p')));
        let message = a.message.clone().unwrap();
        let path = message.strip_prefix("saved ").expect(&message);
        assert!(
            path.contains("still_water/snapshots/t0.00000_step0.png"),
            "{path}"
        );
        let png = tiny_skia::Pixmap::load_png(path).unwrap();
        assert_eq!(png.width(), 800);
        std::fs::remove_dir_all(&a.png_dir).ok();
    }

    #[test]
    fn worker_results_merge() {
        let mut a = app();
        a.on_update(Outbox {
            samples: vec![(0.0, vec![1.0]), (0.1, vec![2.0])],
            state: RunState::Running,
            ..Outbox::default()
        });
        assert_eq!(a.series.times, [0.0, 0.1]);
        a.on_update(Outbox {
            reset: true,
            samples: vec![(0.0, vec![3.0])],
            state: RunState::Failed,
            error: Some("blew up".into()),
            ..Outbox::default()
        });
        assert_eq!(a.series.values, [vec![3.0]]);
        assert_eq!(a.state, RunState::Failed);
        assert_eq!(a.error.as_deref(), Some("blew up"));
        // The end of the case is said, not shown as a pause.
        a.on_update(Outbox {
            state: RunState::Finished,
            ..Outbox::default()
        });
        assert!(
            a.message
                .as_ref()
                .unwrap()
                .starts_with("end of case reached")
        );
        assert!(matches!(
            a.on_key(key(KeyCode::Char(' '))),
            Some(Command::Resume)
        ));
        assert!(
            a.message
                .as_ref()
                .unwrap()
                .contains("beyond the case's end time")
        );
    }

    #[test]
    fn a_case_in_space_cycles_its_planes_and_slices() {
        let mut a = app();
        select(&mut a, "dam_break_3d");
        let Some(Command::Load { case, .. }) = a.load_selected_at(Some(0.055)) else {
            panic!("Enter loads")
        };
        assert_eq!(case.spec.dimensions, 3);
        // The count said is about the one the set-up makes (boxes of water in space): within a
        // layer of each block's three extents, 10%.
        let n = crate::run::Session::<glam::DVec3>::set_up(*case)
            .sim()
            .fluid
            .len() as f64;
        let message = a.message.clone().unwrap();
        let said: f64 = message
            .split("about ")
            .nth(1)
            .and_then(|m| m.split(' ').next())
            .and_then(|m| m.parse().ok())
            .unwrap_or_else(|| panic!("{message:?}"));
        assert!((said / n - 1.0).abs() < 0.1, "{message:?}: {n}");
        // o cycles the plane, telling which axes the view shows, and asks the solver for it.
        let mut seen = Vec::new();
        for _ in 0..3 {
            let Some(Command::View(p)) = a.on_key(key(KeyCode::Char('o'))) else {
                panic!("o asks for a view")
            };
            assert_eq!(p, a.plane);
            seen.push((p, a.message.clone().unwrap()));
        }
        assert_eq!(seen[0].0, Plane::End);
        assert!(
            seen[0].1.starts_with("end view, y across, z up"),
            "{}",
            seen[0].1
        );
        assert_eq!(seen[1].0, Plane::Top);
        assert!(
            seen[1].1.starts_with("top view, x across, y up"),
            "{}",
            seen[1].1
        );
        assert_eq!(seen[2].0, Plane::Side);
        assert!(seen[2].1.contains("seen along y"), "{}", seen[2].1);
        // d shows a slice through the middle, < > move it by its thickness, within the tank.
        assert!(a.on_key(key(KeyCode::Char('d'))).is_none());
        assert_eq!(a.slice(), Some((0.5, 0.055)));
        assert!(
            a.message
                .as_ref()
                .unwrap()
                .contains("the slice y = 0.500 m ± 55.000 mm")
        );
        a.on_key(key(KeyCode::Char('>')));
        assert!((a.slice().unwrap().0 - 0.61).abs() < 1e-12);
        for _ in 0..20 {
            a.on_key(key(KeyCode::Char('>')));
        }
        assert_eq!(a.slice().unwrap().0, 1.0);
        a.on_key(key(KeyCode::Char('d')));
        assert_eq!(a.slice(), None);
        // The slice along the line of sight of each plane: x from the end, z from above.
        a.on_key(key(KeyCode::Char('o')));
        a.on_key(key(KeyCode::Char('<')));
        assert_eq!(a.slice(), Some((1.61, 0.055)));
        // + and - double and halve the particles in space too: dx by the cube root of 2.
        let Some(Command::Load { case, .. }) = a.on_key(key(KeyCode::Char('+'))) else {
            panic!("+ restarts")
        };
        assert!((case.dx() - 0.055 / 2f64.cbrt()).abs() < 1e-12);
    }

    #[test]
    fn what_exists_only_in_the_plane_is_refused_in_space_in_one_line() {
        let mut a = app();
        select(&mut a, "dam_break_3d");
        a.load_selected_at(Some(0.055));
        let show_air = a.show_air;
        assert!(a.on_key(key(KeyCode::Char('A'))).is_none());
        assert_eq!(a.show_air, show_air);
        let m = a.message.clone().unwrap();
        assert!(
            m.contains("case in space") && m.contains("no air particles"),
            "{m}"
        );
        // Effects the case does not declare (the plane's air models, shifting) are said so.
        for c in ['a', 'b', 's'] {
            assert!(a.on_key(key(KeyCode::Char(c))).is_none());
            assert!(
                a.message.as_ref().unwrap().contains("declares no"),
                "{:?}",
                a.message
            );
        }
        // ... and the views of space, in the plane.
        select(&mut a, "dam_break");
        a.on_key(key(KeyCode::Enter));
        for c in ['o', 'd', '<', '>'] {
            assert!(a.on_key(key(KeyCode::Char(c))).is_none());
            let m = a.message.clone().unwrap();
            assert!(m.contains("a case in the plane: it has one view"), "{m}");
        }
        assert_eq!(a.plane, Plane::Side);
        assert!(a.slice().is_none());
    }

    #[test]
    fn p_saves_the_view_of_space_as_shown() {
        use crate::snapshot::{Scene, Seen};
        let mut a = app();
        select(&mut a, "dam_break_3d");
        let Some(Command::Load { case, .. }) = a.load_selected_at(Some(0.055)) else {
            panic!("loads")
        };
        let session = crate::run::Session::<glam::DVec3>::set_up(*case);
        let scene = std::sync::Arc::new(Scene::in_space(session.case(), session.sim(), Plane::End));
        a.snapshot = Some(glam::DVec3::take(&scene, session.sim()));
        a.plane = Plane::End;
        a.slice_at[0] = 2.6;
        a.on_key(key(KeyCode::Char('d')));
        // The slice x = 2.6 m through the column: what p saves is what the view shows.
        let shown = a.shown().unwrap();
        assert!(!shown.pos.is_empty() && shown.pos.len() < a.snapshot.as_ref().unwrap().pos.len());
        a.png_dir = std::env::temp_dir().join(format!("sphlab_tui_png3_{}", std::process::id()));
        a.on_key(key(KeyCode::Char('p')));
        let message = a.message.clone().unwrap();
        let path = message.strip_prefix("saved ").expect(&message);
        let png = tiny_skia::Pixmap::load_png(path).unwrap();
        assert_eq!(png.width(), 800);
        std::fs::remove_dir_all(&a.png_dir).ok();
    }
}
