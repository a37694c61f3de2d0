//! Case files: parsing (unknown keys rejected), validation that names the file and the field at
//! fault, and the set-up of the initial particles.

pub mod bodies;
pub mod catalogue;
pub mod compare;
pub mod free_bodies;
pub mod schema;
pub mod setup;
pub mod space;

use crate::sph::effects::{EffectInfo, Invalid, Numerics, positive};
use crate::theory::experiments::{Dataset, G, Scaling};
pub use schema::CaseFile;
use std::fmt;
use std::path::{Path, PathBuf};

/// A bad case file: which file, which field, what is wrong. Displays as one line.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    pub file: PathBuf,
    /// Dotted path of the field (e.g. `effects.artificial_viscosity.alpha`), or a line:column.
    pub field: String,
    pub message: String,
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.message)
        } else {
            write!(
                f,
                "{}: {}: {}",
                self.file.display(),
                self.field,
                self.message
            )
        }
    }
}

impl std::error::Error for CaseError {}

/// A validated case, ready to be set up.
#[derive(Debug, Clone)]
pub struct Case {
    pub path: PathBuf,
    /// The file's text, kept so that results can record exactly what produced them.
    pub source: String,
    pub spec: CaseFile,
    pub references: Vec<Dataset>,
    /// The texts of the files the case names (its datasets), by the name it gives them, as read:
    /// a checkpoint keeps them, so that a run resumes anywhere.
    pub data: Vec<(String, String)>,
}

/// The file name [`Case::from_toml`] gives a case that has no file.
pub const CASE_TEXT: &str = "(case text)";

/// Above this many particles a run would not fit comfortably in memory or time.
pub const MAX_PARTICLES: f64 = 20e6;

impl Case {
    /// Reads, parses and validates a case file.
    pub fn load(path: &Path) -> Result<Self, CaseError> {
        let source = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.to_path_buf(),
            field: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_source(path, source)
    }

    /// Parses and validates a case from its text, as if it were a file in `base_dir`: its
    /// reference files are read from there, and errors name it `base_dir/(case text)`.
    pub fn from_toml(text: &str, base_dir: &Path) -> Result<Self, CaseError> {
        Self::from_source(&base_dir.join(CASE_TEXT), text.to_string())
    }

    /// Parses and validates `source`, the text of the case file `path` (which need not exist:
    /// it names the case in errors and results, and its folder holds the reference files).
    pub fn from_source(path: &Path, source: String) -> Result<Self, CaseError> {
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::read_with(path, source, |file| {
            let full = dir.join(file);
            std::fs::read_to_string(&full)
                .map_err(|e| format!("cannot read {}: {e}", full.display()))
        })
    }

    /// A case from its text and the texts of the files it names (a checkpoint's, or a built-in
    /// case's): nothing is read from disk.
    pub fn from_texts(
        path: &Path,
        source: &str,
        data: &[(String, String)],
    ) -> Result<Self, CaseError> {
        Self::read_with(path, source.to_string(), |file| {
            data.iter()
                .find(|(name, _)| name == file)
                .map(|(_, text)| text.clone())
                .ok_or_else(|| format!("{file} is not among the files saved with the case"))
        })
    }

    fn read_with(
        path: &Path,
        source: String,
        read: impl Fn(&str) -> Result<String, String>,
    ) -> Result<Self, CaseError> {
        let err = |field: &str, message: String| CaseError {
            file: path.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let mut spec = parse(path, &source)?;
        free_bodies::gather_free(&mut spec).map_err(|(f, m)| err(&f, m))?;
        let mut references = Vec::new();
        let mut data: Vec<(String, String)> = Vec::new();
        for (k, r) in spec.references.iter().enumerate() {
            let field = format!("reference[{k}].file");
            let text = read(&r.file).map_err(|m| err(&field, m))?;
            let name = path.parent().unwrap_or(Path::new(".")).join(&r.file);
            let scaling = match (r.length_scale, r.pressure_scale) {
                (Some(a), _) => Scaling::DamBreak { a },
                (None, Some(height)) => Scaling::Impact {
                    height,
                    rho: spec.fluid.density,
                },
                (None, None) => Scaling::Si,
            };
            let set = Dataset::parse_column(
                &text,
                &name.display().to_string(),
                r.column.as_deref(),
                &r.label,
                &r.probe,
                scaling,
            )
            .map_err(|m| err(&field, m))?;
            // Data in a form of their own, read back into seconds and SI units.
            let rate = r.gravity_length.map_or(1.0, |l| (G / l).sqrt());
            let (scale, offset) = (r.value_scale.unwrap_or(1.0), r.time_offset.unwrap_or(0.0));
            let shift = r.value_offset.unwrap_or(0.0);
            let points = set
                .points
                .iter()
                .map(|&(t, v)| (t / rate + offset, v * scale + shift))
                .collect();
            references.push(Dataset {
                numerical: r.numerical,
                points,
                ..set
            });
            if !data.iter().any(|(f, _)| f == &r.file) {
                data.push((r.file.clone(), text));
            }
        }
        for (field, file) in bodies::motion_files(&spec.obstacles, &spec.plates) {
            if !data.iter().any(|(f, _)| f == file) {
                let text = read(file).map_err(|m| err(&field, m))?;
                data.push((file.to_string(), text));
            }
        }
        let case = Self {
            path: path.to_path_buf(),
            source,
            spec,
            references,
            data,
        };
        case.validate()?;
        Ok(case)
    }

    /// Checks an end time for a run of this case (`--until`): positive, and not more time steps
    /// than [`MAX_STEPS`] away (1e300 s would otherwise start a run that never ends).
    pub fn check_until(&self, flag: &str, until: f64) -> Result<(), String> {
        check_end(&self.spec, until).map_err(|e| format!("{flag} {e}"))
    }

    /// The same case at another particle spacing.
    pub fn with_dx(mut self, dx: f64) -> Result<Self, CaseError> {
        self.spec.resolution.dx = dx;
        self.validate()?;
        Ok(self)
    }

    /// The same case with its spec edited by `edit` (e.g. another kernel or Courant number for
    /// `sphlab study --vary`), validated again so that an impossible edit is an error.
    pub fn with_spec(&self, edit: impl FnOnce(&mut CaseFile)) -> Result<Self, CaseError> {
        let mut case = self.clone();
        edit(&mut case.spec);
        case.validate()?;
        Ok(case)
    }

    /// The same case with one declared effect switched off (a name from the registry,
    /// [`crate::sph::effects::REGISTRY`]), e.g. to show students what density diffusion or
    /// artificial viscosity does. Errors if the effect is not declared or the case would be
    /// invalid without it (pressure is required).
    pub fn without_effect(&self, name: &str) -> Result<Self, CaseError> {
        let mut case = self.clone();
        if !case.spec.effects.remove(name) {
            return Err(CaseError {
                file: self.path.clone(),
                field: format!("effects.{name}"),
                message: "is not declared by this case".to_string(),
            });
        }
        case.validate()?;
        Ok(case)
    }

    /// The case with the effect `name` declared at its default parameters (for effects whose
    /// parameters all have defaults, such as `entrapped_air`).
    pub fn with_default_effect(&self, name: &str) -> Result<Self, CaseError> {
        let mut case = self.clone();
        case.spec
            .effects
            .declare_with_defaults(name)
            .map_err(|message| CaseError {
                file: self.path.clone(),
                field: format!("effects.{name}"),
                message,
            })?;
        case.validate()?;
        Ok(case)
    }

    /// Where the case came from, for the record: its file's full path where the file exists.
    pub fn origin(&self) -> String {
        std::fs::canonicalize(&self.path)
            .unwrap_or_else(|_| self.path.clone())
            .display()
            .to_string()
    }

    pub fn name(&self) -> &str {
        &self.spec.name
    }

    pub fn dx(&self) -> f64 {
        self.spec.resolution.dx
    }

    pub fn h(&self) -> f64 {
        self.spec.resolution.h_over_dx * self.dx()
    }

    /// Speed of sound c0 = sound_speed_factor × max_speed.
    pub fn c0(&self) -> f64 {
        self.spec.fluid.sound_speed_factor * self.spec.fluid.max_speed
    }

    /// The fastest sound speed of the run, which sets its acoustic time step: the water's c0,
    /// or the air's with air particles.
    pub fn fastest_sound_speed(&self) -> f64 {
        let air = self
            .spec
            .effects
            .air
            .as_ref()
            .map_or(0.0, |a| a.sound_speed);
        self.c0().max(air)
    }

    /// The declared effects, in the order of the registry.
    pub fn effects(&self) -> Vec<&'static EffectInfo> {
        self.spec.effects.declared()
    }

    /// Names of the declared effects, in the order of the registry.
    pub fn effect_names(&self) -> Vec<&'static str> {
        self.effects().iter().map(|e| e.name).collect()
    }

    /// Layers of wall particles: the case's choice or enough to cover the kernel support.
    pub fn wall_layers(&self) -> usize {
        self.spec
            .tank
            .wall_layers
            .unwrap_or_else(|| (2.0 * self.spec.resolution.h_over_dx).ceil() as usize)
    }

    fn validate(&self) -> Result<(), CaseError> {
        let checked = if self.spec.dimensions == 3 {
            validate_basics(&self.spec, self.wall_layers())
                .and_then(|()| space::validate(&self.spec, self.wall_layers()))
        } else {
            validate(&self.spec, self.wall_layers())
                .and_then(|()| bodies::validate(&self.spec, &self.data))
                .and_then(|()| free_bodies::validate(&self.spec))
        };
        checked
            .and_then(|()| validate_study(&self.spec, self.wall_layers()))
            .map_err(|(field, message)| CaseError {
                file: self.path.clone(),
                field,
                message,
            })
    }
}

/// Parses TOML into the schema, naming the field at fault.
fn parse(path: &Path, source: &str) -> Result<CaseFile, CaseError> {
    let located = |e: toml::de::Error, field: String| {
        let at = e.span().map(|s| line_col(source, s.start));
        let field = match (field.is_empty() || field == ".", at) {
            (true, Some((l, c))) => format!("line {l}:{c}"),
            (false, Some((l, _))) => format!("{field} (line {l})"),
            (_, None) => field,
        };
        CaseError {
            file: path.to_path_buf(),
            field,
            message: e.message().trim().replace('\n', " "),
        }
    };
    let de = toml::Deserializer::parse(source).map_err(|e| located(e, String::new()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        located(e.into_inner(), field)
    })
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> Invalid {
    (field.into(), message.into())
}

fn check_rect(field: &str, r: &schema::RectSpec, width: f64, height: f64) -> Result<(), Invalid> {
    check_extent(&format!("{field}.x"), r.x, width)?;
    check_extent(&format!("{field}.y"), r.y, height)
}

/// One extent [lo, hi] of a rectangle or box (the field `field`): ordered, inside [0, top].
fn check_extent(field: &str, [lo, hi]: [f64; 2], top: f64) -> Result<(), Invalid> {
    if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
        return Err(invalid(
            field,
            format!("needs [min, max] with min < max, got [{lo}, {hi}]"),
        ));
    }
    if lo < 0.0 || hi > top + 1e-12 {
        return Err(invalid(
            field,
            format!("[{lo}, {hi}] lies outside the tank, which spans [0, {top}]"),
        ));
    }
    Ok(())
}

fn overlap(a: &schema::RectSpec, b: &schema::RectSpec) -> bool {
    a.x[0] < b.x[1] && b.x[0] < a.x[1] && a.y[0] < b.y[1] && b.y[0] < a.y[1]
}

/// Most time steps a run may be asked for: a billion is weeks of computing even for the smallest
/// case (about 1 ms per step).
pub const MAX_STEPS: f64 = 1e9;

/// `until` as an end time: positive and at most [`MAX_STEPS`] of the largest time step away.
fn check_end(s: &CaseFile, until: f64) -> Result<(), String> {
    if !(until.is_finite() && until > 0.0) {
        return Err(format!("must be a positive number of seconds, got {until}"));
    }
    let dt = s.time.cfl * s.resolution.h_over_dx * s.resolution.dx
        / (s.fluid.sound_speed_factor * s.fluid.max_speed);
    let steps = until / dt;
    if steps > MAX_STEPS {
        return Err(format!(
            "{} s would take about {steps:.1e} time steps of up to {dt:.2e} s (limit \
             {MAX_STEPS:.0e}): choose an earlier end time",
            readable(until)
        ));
    }
    Ok(())
}

/// `v` as typed, or in scientific notation where that would be a wall of digits.
fn readable(v: f64) -> String {
    if v.abs() >= 1e6 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Longest case name: it names the output folder.
pub const MAX_NAME_CHARS: usize = 64;

/// What every case must satisfy in any dimension: a usable name, fluid, resolution, tank
/// size and wall layers.
fn validate_basics(s: &CaseFile, wall_layers: usize) -> Result<(), Invalid> {
    if s.name.trim().is_empty() {
        return Err(invalid("name", "must not be empty"));
    }
    // The name becomes a folder under out/: no separators, no "..", nothing a shell mangles.
    let safe = s
        .name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if !safe || s.name.starts_with('.') || s.name.chars().count() > MAX_NAME_CHARS {
        return Err(invalid(
            "name",
            format!(
                "{:?} cannot name an output folder: use up to {MAX_NAME_CHARS} letters, digits, \
                 '_', '-' and '.', not starting with '.'",
                s.name
            ),
        ));
    }
    positive("fluid.density", s.fluid.density)?;
    positive("fluid.max_speed", s.fluid.max_speed)?;
    if !(s.fluid.sound_speed_factor >= 1.0 && s.fluid.sound_speed_factor.is_finite()) {
        return Err(invalid(
            "fluid.sound_speed_factor",
            format!(
                "must be at least 1 (10 keeps Mach ≤ 0.1), got {}",
                s.fluid.sound_speed_factor
            ),
        ));
    }
    let r = &s.resolution;
    positive("resolution.dx", r.dx)?;
    if !(0.5..=3.0).contains(&r.h_over_dx) {
        return Err(invalid(
            "resolution.h_over_dx",
            format!(
                "must lie in [0.5, 3] (the paper uses 1.2), got {}",
                r.h_over_dx
            ),
        ));
    }
    if let Some(min) = r.kernel.min_h_over_dx()
        && r.h_over_dx < min
    {
        return Err(invalid(
            "resolution.h_over_dx",
            format!(
                "the {} kernel needs at least {min}, got {}",
                r.kernel.label(),
                r.h_over_dx
            ),
        ));
    }
    let t = &s.tank;
    positive("tank.width", t.width)?;
    positive("tank.height", t.height)?;
    if t.width < 4.0 * r.dx || t.height < 4.0 * r.dx {
        return Err(invalid(
            "resolution.dx",
            format!("{} m leaves fewer than 4 particles across the tank", r.dx),
        ));
    }
    if wall_layers == 0 {
        return Err(invalid("tank.wall_layers", "must be at least 1"));
    }
    let support = 2.0 * r.h_over_dx * r.dx;
    if (wall_layers as f64) * r.dx < support - 1e-12 {
        return Err(invalid(
            "tank.wall_layers",
            format!(
                "{wall_layers} layers ({:.4} m) are thinner than the kernel support 2h = {support:.4} m",
                wall_layers as f64 * r.dx
            ),
        ));
    }
    Ok(())
}

/// The end time, output interval, Courant number and what the effects ask of the time step.
fn validate_timing(s: &CaseFile) -> Result<(), Invalid> {
    let r = &s.resolution;
    check_end(s, s.time.end).map_err(|m| invalid("time.end", m))?;
    positive("time.output_interval", s.time.output_interval)?;
    if !(s.time.cfl > 0.0 && s.time.cfl <= 1.0) {
        return Err(invalid(
            "time.cfl",
            format!("must lie in (0, 1], got {}", s.time.cfl),
        ));
    }
    let c0 = s.fluid.sound_speed_factor * s.fluid.max_speed;
    s.effects.validate_numerics(&Numerics {
        dt: s.time.cfl * r.h_over_dx * r.dx / c0,
        max_speed: s.fluid.max_speed,
    })?;
    Ok(())
}

fn validate(s: &CaseFile, wall_layers: usize) -> Result<(), Invalid> {
    validate_basics(s, wall_layers)?;
    if s.dimensions != 2 {
        return Err(invalid(
            "dimensions",
            format!("must be 2 or 3, got {}", s.dimensions),
        ));
    }
    space::refuse_in_plane(s)?;
    let r = &s.resolution;
    let t = &s.tank;
    let support = 2.0 * r.h_over_dx * r.dx;
    if s.fluid_blocks.is_empty() {
        return Err(invalid(
            "fluid_block",
            "the case needs at least one [[fluid_block]]",
        ));
    }
    for (k, b) in s.fluid_blocks.iter().enumerate() {
        check_rect(&format!("fluid_block[{k}]"), b, t.width, t.height)?;
    }
    // Fluid on the two sides of a solid must not see each other through it: they sit at least
    // dx/2 from its faces, so a thickness + dx of at least 2h keeps them apart, and two layers of
    // wall particles keep the wall model whole (a 3 mm plate at dx = 3.65 mm leaked, 2·dx held).
    let min_thickness = (2.0 * r.dx).max(support - r.dx);
    for (k, o) in s.obstacles.iter().enumerate() {
        let o = &o.rect();
        check_rect(&format!("obstacle[{k}]"), o, t.width, t.height)?;
        let thin = (o.x[1] - o.x[0]).min(o.y[1] - o.y[0]);
        if thin < min_thickness * (1.0 - 1e-9) {
            let factor = min_thickness / r.dx;
            return Err(invalid(
                format!("obstacle[{k}]"),
                format!(
                    "is {:.4} m thick, thinner than the {min_thickness:.4} m the wall model needs \
                     at dx = {} m ({factor:.1} dx): water would leak through; use dx ≤ {:.4e} m, \
                     a thicker obstacle, or a [[plate]] (which holds at any thickness)",
                    thin,
                    r.dx,
                    thin / factor
                ),
            ));
        }
        if let Some(b) = s.fluid_blocks.iter().position(|b| overlap(b, o)) {
            return Err(invalid(
                format!("obstacle[{k}]"),
                format!("overlaps fluid_block[{b}]: water cannot start inside a solid"),
            ));
        }
    }
    let particles = s.estimated_particles(r.dx, wall_layers);
    if particles > MAX_PARTICLES {
        return Err(invalid(
            "resolution.dx",
            format!(
                "{} m would need about {} million particles for this tank and fluid (limit {:.0} \
                 million); choose a larger dx",
                r.dx,
                if particles < 1e12 {
                    format!("{:.0}", particles / 1e6)
                } else {
                    format!("{:.1e}", particles / 1e6)
                },
                MAX_PARTICLES / 1e6
            ),
        ));
    }
    s.effects.validate()?;
    if let Some(air) = &s.effects.air {
        validate_air(s, air)?;
    }

    validate_timing(s)?;
    for (k, p) in s.probes.iter().enumerate() {
        let f = |name: &str| format!("probe[{k}].{name}");
        check_probe_name(s, k)?;
        if let Some(at) = &p.at
            && at.len() != 2
        {
            return Err(invalid(
                f("at"),
                format!("give the point as [x, y] in metres (two numbers), got {at:?}"),
            ));
        }
        use schema::ProbeKind::*;
        let (needed, present) = match p.kind {
            Front => ("y", p.y.is_some() || (p.x.is_none() && p.at.is_none())),
            Surface => ("x", p.x.is_some() && p.y.is_none() && p.at.is_none()),
            Pressure => ("at", p.at.is_some() && p.x.is_none() && p.y.is_none()),
            Bubble => ("region", p.x.is_none() && p.y.is_none() && p.at.is_none()),
            Force | Motion => ("body", p.x.is_none() && p.y.is_none() && p.at.is_none()),
        };
        if matches!(p.kind, Force | Motion) {
            let targets = [
                p.body.is_some(),
                p.obstacle.is_some(),
                p.plate.is_some(),
                p.region.is_some() && p.kind == Force,
            ];
            let count = targets.iter().filter(|&&t| t).count();
            if p.kind == Motion && p.body.is_none() {
                return Err(invalid(f("body"), "names the [[body]] the probe reads"));
            }
            if count != 1 {
                return Err(invalid(
                    f("body"),
                    "a force probe reads one thing: a body (its name), an obstacle or a plate \
                     (its index), or the walls in a region [x_min, x_max, y_min, y_max]",
                ));
            }
            if let Some(name) = &p.body
                && !s.bodies.iter().any(|b| &b.name == name)
            {
                let names: Vec<&str> = s.bodies.iter().map(|b| b.name.as_str()).collect();
                return Err(invalid(
                    f("body"),
                    format!("no [[body]] is called {name:?} (the case has {names:?})"),
                ));
            }
            for (field, index, len) in [
                ("obstacle", p.obstacle, s.obstacles.len()),
                ("plate", p.plate, s.plates.len()),
            ] {
                if let Some(k) = index
                    && k >= len
                {
                    return Err(invalid(
                        f(field),
                        format!("the case has {len} {field}s (numbered from 0), not {field} {k}"),
                    ));
                }
            }
            let components: &[&str] = if p.kind == Force {
                schema::FORCE_COMPONENTS
            } else {
                schema::MOTION_COMPONENTS
            };
            match p.component.as_deref() {
                Some(c) if components.contains(&c) => {}
                Some(c) => {
                    return Err(invalid(
                        f("component"),
                        format!("{c:?} is none of {components:?}"),
                    ));
                }
                None => {
                    return Err(invalid(
                        f("component"),
                        format!("say which: one of {components:?}"),
                    ));
                }
            }
        } else if p.body.is_some()
            || p.component.is_some()
            || p.obstacle.is_some()
            || p.plate.is_some()
        {
            return Err(invalid(
                f("body"),
                "only force and motion probes read a body, an obstacle or a plate",
            ));
        }
        if p.about.is_some() && p.kind != Force {
            return Err(invalid(
                f("about"),
                "only a force probe takes a moment about a point",
            ));
        }
        if !present {
            return Err(invalid(
                f(needed),
                format!(
                    "a {:?} probe takes `{needed}` and no other coordinate",
                    p.kind
                )
                .to_lowercase(),
            ));
        }
        if p.from.is_some() && p.kind != Front {
            return Err(invalid(
                f("from"),
                "only a front probe has a side it comes from",
            ));
        }
        if let Some(r) = p.region {
            let [x0, x1, y0, y1] = r;
            if p.kind != Bubble && p.kind != Force {
                return Err(invalid(
                    f("region"),
                    "only a bubble probe searches a region (and a force probe sums its walls)",
                ));
            }
            let inside = |a: f64, b: f64, top: f64| {
                a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= top
            };
            // A force probe's region holds wall particles, which stand outside the tank.
            let ordered = |a: f64, b: f64| a.is_finite() && b.is_finite() && a < b;
            if p.kind == Force && !(ordered(x0, x1) && ordered(y0, y1)) {
                return Err(invalid(
                    f("region"),
                    format!("{r:?} is not a rectangle [x_min, x_max, y_min, y_max]"),
                ));
            }
            if p.kind != Force && !(inside(x0, x1, t.width) && inside(y0, y1, t.height)) {
                return Err(invalid(
                    f("region"),
                    format!(
                        "{r:?} is not a rectangle [x_min, x_max, y_min, y_max] inside the tank \
                         [0, {}] × [0, {}]",
                        t.width, t.height
                    ),
                ));
            }
        }
        if let Some(x) = p.x
            && !(0.0..=t.width).contains(&x)
        {
            return Err(invalid(
                f("x"),
                format!("{x} lies outside the tank [0, {}]", t.width),
            ));
        }
        if let Some(y) = p.y
            && !(0.0..=t.height).contains(&y)
        {
            return Err(invalid(
                f("y"),
                format!("{y} lies outside the tank [0, {}]", t.height),
            ));
        }
        if let Some([x, y]) = p.at2()
            && !((0.0..=t.width).contains(&x) && (0.0..=t.height).contains(&y))
        {
            return Err(invalid(
                f("at"),
                format!("[{x}, {y}] lies outside the tank"),
            ));
        }
        if let Some(d) = p.diameter {
            if p.kind != schema::ProbeKind::Pressure || !(d > 0.0 && d.is_finite()) {
                return Err(invalid(
                    f("diameter"),
                    format!("a pressure probe's transducer needs a diameter > 0 [m], got {d}"),
                ));
            }
            match p.normal {
                Some(n) if !(n[0].is_finite() && n[1].is_finite() && n[0].hypot(n[1]) > 0.0) => {
                    return Err(invalid(f("normal"), format!("{n:?} is not a direction")));
                }
                Some(_) => {}
                None => {
                    let at = p.at2().unwrap_or_default();
                    if tank_wall_normal(t, at).is_none() {
                        return Err(invalid(
                            f("normal"),
                            format!(
                                "the transducer at {at:?} is not on one tank wall (a corner or \
                                 inside the tank): say which way its face looks, e.g. normal = \
                                 [-1.0, 0.0] for a face looking left"
                            ),
                        ));
                    }
                }
            }
        } else if p.normal.is_some() {
            return Err(invalid(
                f("normal"),
                "only a transducer (a pressure probe with a diameter) has a normal",
            ));
        }
        if let Some([x, y]) = p.at2()
            && let Some(j) = s.obstacles.iter().position(|o| {
                o.motion.is_none() && x > o.x[0] && x < o.x[1] && y > o.y[0] && y < o.y[1]
            })
        {
            return Err(invalid(
                f("at"),
                format!(
                    "[{x}, {y}] lies inside obstacle[{j}], where there is no water: put a \
                     pressure probe in the water or on a solid's face"
                ),
            ));
        }
    }
    validate_references(s)
}

/// Probe `k`'s name: a CSV column of its own.
fn check_probe_name(s: &CaseFile, k: usize) -> Result<(), Invalid> {
    let p = &s.probes[k];
    let f = |name: &str| format!("probe[{k}].{name}");
    if p.name.trim().is_empty() || p.name == "t" || p.name.contains(',') {
        return Err(invalid(
            f("name"),
            format!("{:?} cannot be a CSV column name", p.name),
        ));
    }
    if s.probes[..k].iter().any(|q| q.name == p.name) {
        return Err(invalid(
            f("name"),
            format!("{:?} is used by another probe", p.name),
        ));
    }
    Ok(())
}

/// The health limits, and the datasets: each compares with a probe, in one form.
fn validate_references(s: &CaseFile) -> Result<(), Invalid> {
    if !(s.health.density_band > 0.0 && s.health.density_band < 1.0) {
        return Err(invalid(
            "health.density_band",
            format!("must lie in (0, 1), got {}", s.health.density_band),
        ));
    }
    if !(s.health.min_dt_fraction > 0.0 && s.health.min_dt_fraction < 1.0) {
        return Err(invalid(
            "health.min_dt_fraction",
            format!("must lie in (0, 1), got {}", s.health.min_dt_fraction),
        ));
    }
    if !(s.health.energy_growth > 0.0 && s.health.energy_growth.is_finite()) {
        return Err(invalid(
            "health.energy_growth",
            format!(
                "must be a positive fraction, got {}",
                s.health.energy_growth
            ),
        ));
    }
    for (k, r) in s.references.iter().enumerate() {
        if !s.probes.iter().any(|p| p.name == r.probe) {
            return Err(invalid(
                format!("reference[{k}].probe"),
                format!("no probe is named {:?}", r.probe),
            ));
        }
        if let Some(a) = r.length_scale {
            positive(&format!("reference[{k}].length_scale"), a)?;
        }
        let own_form = [
            ("gravity_length", r.gravity_length),
            ("value_scale", r.value_scale),
        ];
        for (name, v) in own_form {
            if let Some(v) = v {
                positive(&format!("reference[{k}].{name}"), v)?;
                if r.length_scale.is_some() || r.pressure_scale.is_some() {
                    return Err(invalid(
                        format!("reference[{k}].{name}"),
                        "a dataset has one form: a paper's (length_scale, pressure_scale) or its \
                         own (gravity_length, value_scale), not both",
                    ));
                }
            }
        }
        if let Some(t) = r.time_offset
            && !t.is_finite()
        {
            return Err(invalid(
                format!("reference[{k}].time_offset"),
                format!("must be a time in seconds, got {t}"),
            ));
        }
        if let Some(v) = r.value_offset
            && !v.is_finite()
        {
            return Err(invalid(
                format!("reference[{k}].value_offset"),
                format!("must be a finite number in the probe's unit, got {v}"),
            ));
        }
        if let Some(h) = r.pressure_scale {
            positive(&format!("reference[{k}].pressure_scale"), h)?;
            if r.length_scale.is_some() {
                return Err(invalid(
                    format!("reference[{k}].pressure_scale"),
                    "a dataset has one form: give length_scale or pressure_scale, not both",
                ));
            }
        }
    }
    Ok(())
}

/// What the air particles need of the rest of the case: room above the water under their lid,
/// and walls that stand still (their lists are built once per rebuild, without plates).
fn validate_air(s: &CaseFile, air: &crate::sph::effects::Air) -> Result<(), Invalid> {
    let top = s.fluid_blocks.iter().map(|b| b.y[1]).fold(0.0, f64::max);
    let lid = air.lid(s.tank.height);
    if !(lid > top && lid <= s.tank.height) {
        return Err(invalid(
            "effects.air.height",
            format!(
                "the lid at {lid} m must lie above the water (its top is at {top} m) and at most \
                 at the tank's height, {} m",
                s.tank.height
            ),
        ));
    }
    if s.effects.entrapped_air.is_some() {
        return Err(invalid(
            "effects.air",
            "declare air particles (air) or trapped air without particles (entrapped_air), not \
             both: both would push on the same water",
        ));
    }
    if s.effects.particle_shifting.is_some() {
        return Err(invalid(
            "effects.particle_shifting",
            "shifts only the water, and would move it across the air particles' interface: \
             declare it without air particles (entrapped_air models the air without them)",
        ));
    }
    if !s.plates.is_empty()
        || !s.bodies.is_empty()
        || s.obstacles.iter().any(|o| o.motion.is_some())
    {
        return Err(invalid(
            "effects.air",
            "air particles are not yet coupled to plates, bodies or moving obstacles: this case has one",
        ));
    }
    Ok(())
}

/// The normal into the water of the one tank wall whose face holds `at` (None: on no wall, or
/// on a corner).
pub fn tank_wall_normal(t: &schema::TankSpec, [x, y]: [f64; 2]) -> Option<[f64; 2]> {
    let tol = 1e-9 * t.width.max(t.height);
    let on = |a: f64, b: f64| (a - b).abs() <= tol;
    let faces = [
        (on(x, 0.0), [1.0, 0.0]),
        (on(x, t.width), [-1.0, 0.0]),
        (on(y, 0.0), [0.0, 1.0]),
        (t.roof && on(y, t.height), [0.0, -1.0]),
    ];
    let mut touching = faces.iter().filter(|(hit, _)| *hit);
    match (touching.next(), touching.next()) {
        (Some(&(_, n)), None) => Some(n),
        _ => None,
    }
}

/// The `[study]` table: every listed dx must make a valid case on its own, so that a study
/// fails at load time, not after its first runs.
fn validate_study(s: &CaseFile, wall_layers: usize) -> Result<(), Invalid> {
    let Some(study) = &s.study else {
        return Ok(());
    };
    if study.dx.is_empty() {
        return Err(invalid("study.dx", "needs at least one spacing"));
    }
    for (k, &dx) in study.dx.iter().enumerate() {
        let field = format!("study.dx[{k}]");
        positive(&field, dx)?;
        if study.dx[..k].contains(&dx) {
            return Err(invalid(field, format!("{dx} is listed twice")));
        }
        let mut at_dx = s.clone();
        at_dx.resolution.dx = dx;
        at_dx.study = None;
        validate(&at_dx, wall_layers).map_err(|(f, m)| {
            if f == "resolution.dx" {
                (field.clone(), m)
            } else {
                (format!("{field} makes {f} invalid"), m)
            }
        })?;
    }
    if let Some(end) = study.end {
        positive("study.end", end)?;
    }
    if let Some(end) = study.theory_end {
        positive("study.theory_end", end)?;
    }
    if let Some(t) = study.bubble_at {
        positive("study.bubble_at", t)?;
    }
    if let Some(level) = study.load_rise
        && !level.is_finite()
    {
        return Err(invalid(
            "study.load_rise",
            format!("{level} is not a number"),
        ));
    }
    if let Some(span) = study.noise_mean_over {
        positive("study.noise_mean_over", span)?;
    }
    let windows = study.noise_window.iter().map(|w| ("study.noise_window", w));
    for (field, &[a, b]) in windows.chain(study.load_peak.0.iter().map(|w| ("study.load_peak", w)))
    {
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(invalid(
                field,
                format!("[{a}, {b}] is not a window [T0, T1] with T0 < T1"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::Case;
    use std::path::Path;

    #[test]
    fn without_effect_removes_only_that_effect() {
        let case = Case::load(Path::new("cases/dam_break.toml")).unwrap();
        let plain = case.without_effect("density_diffusion").unwrap();
        assert!(!plain.effect_names().contains(&"density_diffusion"));
        assert_eq!(plain.effect_names().len(), case.effect_names().len() - 1);
        assert!(plain.without_effect("density_diffusion").is_err());
        assert!(
            case.without_effect("pressure").is_err(),
            "pressure is required"
        );
        assert!(case.without_effect("no_such_effect").is_err());
        let air = case.with_default_effect("entrapped_air").unwrap();
        assert!(air.effect_names().contains(&"entrapped_air"));
        let wave = case.with_default_effect("wave_damping").unwrap_err();
        assert!(
            wave.message.contains("without defaults"),
            "{}",
            wave.message
        );
    }
}
