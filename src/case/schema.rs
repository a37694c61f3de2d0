//! The case file as written by users (`cases/*.toml`). Every table rejects unknown keys so that a
//! typo is an error, not a silently ignored setting.

use crate::sph::KernelKind;
use crate::sph::effects::EffectsSpec;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Short identifier, used for the default output folder.
    pub name: String,
    /// One line shown by `sphlab cases`.
    pub description: String,
    /// A paragraph for students: what the case is and what to look at.
    #[serde(default)]
    pub about: String,
    /// 2 (the plane: x along, y up) or 3 (space: x along, y across, z up).
    #[serde(default = "two")]
    pub dimensions: usize,
    pub fluid: FluidSpec,
    pub resolution: ResolutionSpec,
    pub tank: TankSpec,
    /// Rectangles filled with water at t = 0.
    #[serde(rename = "fluid_block")]
    pub fluid_blocks: Vec<RectSpec>,
    /// Rigid rectangles in the tank, made of wall particles like the tank walls; they stand
    /// still unless they declare a motion.
    #[serde(default, rename = "obstacle")]
    pub obstacles: Vec<ObstacleSpec>,
    /// Thin plates (gates, baffles) of any thickness, which may move.
    #[serde(default, rename = "plate")]
    pub plates: Vec<PlateSpec>,
    /// Rigid bodies the water moves: boxes, discs and polygons that float, sink and roll.
    #[serde(default, rename = "body")]
    pub bodies: Vec<BodySpec>,
    /// The physics a case calls for (see the registry in src/sph/effects/).
    pub effects: EffectsSpec,
    pub time: TimeSpec,
    #[serde(default, rename = "probe")]
    pub probes: Vec<ProbeSpec>,
    /// Experimental datasets a probe is compared with.
    #[serde(default, rename = "reference")]
    pub references: Vec<ReferenceSpec>,
    #[serde(default)]
    pub health: HealthSpec,
    /// Defaults of `sphlab study`: the resolutions to compare and how long to run them.
    #[serde(default)]
    pub study: Option<StudySpec>,
}

fn two() -> usize {
    2
}

impl CaseFile {
    /// The water's initial area [m²]: the sum of the fluid blocks (which must not overlap).
    /// The water's volume in space (blocks' x × y × z), where the plane's is an area.
    pub fn fluid_volume(&self) -> f64 {
        self.fluid_blocks
            .iter()
            .map(|b| {
                let z = b.z.unwrap_or_default();
                (b.x[1] - b.x[0]) * (b.y[1] - b.y[0]) * (z[1] - z[0])
            })
            .sum()
    }

    pub fn fluid_area(&self) -> f64 {
        self.fluid_blocks
            .iter()
            .map(|b| (b.x[1] - b.x[0]) * (b.y[1] - b.y[0]))
            .sum()
    }

    /// About how many particles, fluid (air particles included) and tank walls, a run at
    /// spacing `dx` makes.
    pub fn estimated_particles(&self, dx: f64, wall_layers: usize) -> f64 {
        let layer = wall_layers as f64 * dx;
        let walls = 2.0 * (self.tank.width + self.tank.height) * layer;
        // The air fills what the water leaves under its lid, which is a wall too.
        let air = self.effects.air.as_ref().map_or(0.0, |a| {
            let under_lid = self.tank.width * a.lid(self.tank.height);
            (under_lid - self.fluid_area()).max(0.0) + self.tank.width * layer
        });
        (self.fluid_area() + walls + air) / (dx * dx)
    }
}

/// The `[study]` table: what `sphlab study CASE` runs when no options are given.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Particle spacings [m], any order; the study runs them coarse to fine.
    pub dx: Vec<f64>,
    /// End time of every study run [s] (default: time.end); `--until` overrides it.
    pub end: Option<f64>,
    /// Compare with linear theory only up to this time [s], while the waves are small
    /// (default: the whole run).
    pub theory_end: Option<f64>,
    /// A sentence for the study's closing note: what limits the agreement with the reference.
    #[serde(default)]
    pub note: String,
    /// Loads: the level (in the pressure data's units, e.g. ρgH) whose first crossing by each
    /// pressure probe with data the study reports, against the data's.
    pub load_rise: Option<f64>,
    /// Loads: the window [T0, T1] (in the data's time units), or a list of windows, whose peak
    /// each pressure probe with data reports, against the data's.
    #[serde(default)]
    pub load_peak: PeakWindows,
    /// Entrapped air: the time [s] at which each bubble probe's area is reported against
    /// resolution (the seed paper's Fig. 9 is at t = 0.8 s); the largest area is always reported.
    pub bubble_at: Option<f64>,
    /// Loads: the window [T0, T1] (in the data's time units) over which each pressure probe with
    /// data reports its high-frequency noise: the standard deviation of the probe minus its
    /// moving mean over `noise_mean_over`.
    pub noise_window: Option<[f64; 2]>,
    /// The span of that moving mean (in the data's time units; default 0.1).
    pub noise_mean_over: Option<f64>,
}

/// `load_peak`: one window `[T0, T1]` or a list `[[T0, T1], ...]` (an impact's first peak and
/// the breaking wave's return are two).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(from = "WindowsInFile")]
pub struct PeakWindows(pub Vec<[f64; 2]>);

#[derive(Deserialize)]
#[serde(
    untagged,
    expecting = "a window [T0, T1] or a list of windows [[T0, T1], ...]"
)]
enum WindowsInFile {
    One([f64; 2]),
    Many(Vec<[f64; 2]>),
}

impl From<WindowsInFile> for PeakWindows {
    fn from(w: WindowsInFile) -> Self {
        match w {
            WindowsInFile::One(w) => Self(vec![w]),
            WindowsInFile::Many(ws) => Self(ws),
        }
    }
}

/// Limits of the run-time health checks; a run that leaves them stops with a message.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HealthSpec {
    /// Largest |ρ/ρ0 − 1| tolerated.
    pub density_band: f64,
    /// The run stops if dt falls below this fraction of its value at t = 0.
    pub min_dt_fraction: f64,
    /// Largest growth of kinetic + potential energy beyond the tank motion's work, as a
    /// fraction of the start energy.
    pub energy_growth: f64,
}

impl Default for HealthSpec {
    fn default() -> Self {
        Self {
            density_band: 0.1,
            min_dt_fraction: 0.01,
            energy_growth: 0.01,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// Rest density rho0 [kg/m³].
    pub density: f64,
    /// Largest speed the flow is expected to reach [m/s]; c0 = sound_speed_factor × max_speed.
    pub max_speed: f64,
    /// Ratio c0 / max_speed; 10 keeps the Mach number ≤ 0.1 (density changes ≤ ~1%).
    #[serde(default = "default_sound_speed_factor")]
    pub sound_speed_factor: f64,
}

fn default_sound_speed_factor() -> f64 {
    10.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolutionSpec {
    /// Initial particle spacing [m]; `--dx` overrides it.
    pub dx: f64,
    /// Smoothing length over spacing, h / dx (paper: 1.2).
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    #[serde(default = "default_kernel")]
    pub kernel: KernelKind,
}

fn default_h_over_dx() -> f64 {
    1.2
}
fn default_kernel() -> KernelKind {
    KernelKind::CubicSpline
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallCondition {
    /// Walls exert no tangential stress on the fluid.
    FreeSlip,
    /// Fluid velocity matches the wall's (Adami et al. 2012 ghost velocity).
    NoSlip,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankSpec {
    /// Inner width [m]; x runs from 0 (left wall) to width.
    pub width: f64,
    /// Height of the side walls [m]; y runs up from 0 (floor).
    pub height: f64,
    /// In space: the inner extent across [m]; y runs from 0 to depth (z runs up).
    #[serde(default)]
    pub depth: Option<f64>,
    /// Whether the tank is closed at y = height.
    #[serde(default)]
    pub roof: bool,
    pub walls: WallCondition,
    /// Layers of wall particles; default: enough to cover the kernel support.
    #[serde(default)]
    pub wall_layers: Option<usize>,
    /// The floor's profile where it is not flat (a beach, a ramp, a step): points [x, y] with x
    /// increasing, joined by straight lines; left of the first point the floor keeps the first
    /// point's height, right of the last the last one's. Default: flat at y = 0.
    #[serde(default)]
    pub bed: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RectSpec {
    /// [x_min, x_max] in metres.
    pub x: [f64; 2],
    /// [y_min, y_max] in metres (in space: across).
    pub y: [f64; 2],
    /// In space: [z_min, z_max] in metres, up.
    #[serde(default)]
    pub z: Option<[f64; 2]>,
}

/// An `[[obstacle]]`: a rectangle of wall particles, at rest or moving.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// [x_min, x_max] in metres (at t = 0).
    pub x: [f64; 2],
    /// [y_min, y_max] in metres (at t = 0; in space: across).
    pub y: [f64; 2],
    /// In space: [z_min, z_max] in metres, up.
    #[serde(default)]
    pub z: Option<[f64; 2]>,
    /// A prescribed motion table, or "free": moved by the water as a [[body]] is, with its
    /// name, density or mass and freedoms in an `[obstacle.body]` table.
    #[serde(default, deserialize_with = "motion_or_free")]
    pub motion: Option<MotionSpec>,
    pub body: Option<BodySpec>,
}

impl ObstacleSpec {
    pub fn rect(&self) -> RectSpec {
        RectSpec {
            x: self.x,
            y: self.y,
            z: self.z,
        }
    }
}

/// A `[[plate]]`: a thin rigid plate given by the segment midway between its faces.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    /// One end of the plate's mid-line [x, y] in metres (at t = 0).
    pub from: [f64; 2],
    /// The other end [x, y] in metres.
    pub to: [f64; 2],
    /// Physical thickness [m]: any value above zero; each face gets the wall layers the kernel
    /// needs whatever the thickness.
    pub thickness: f64,
    /// A prescribed motion table, or "free" (with a `[plate.body]` table, as an obstacle's).
    #[serde(default, deserialize_with = "motion_or_free")]
    pub motion: Option<MotionSpec>,
    pub body: Option<BodySpec>,
}

/// `motion = "free"` or a `motion` table.
fn motion_or_free<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<MotionSpec>, D::Error> {
    struct Either;
    impl<'de> serde::de::Visitor<'de> for Either {
        type Value = MotionSpec;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("\"free\" or a motion table (law = ...)")
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<MotionSpec, E> {
            match v {
                "free" => Ok(MotionSpec::free()),
                _ => Err(E::custom(format!(
                    "expected \"free\" or a motion table (law = ...), got {v:?}"
                ))),
            }
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<MotionSpec, A::Error> {
            MotionSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(Either).map(Some)
}

/// A `[[body]]`: a free rigid body of wall particles, moved by the water's pressure and
/// viscous forces, gravity, its springs and contact with the walls.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// What probes call it.
    pub name: String,
    /// Its shape (an obstacle's or a plate's `body` table takes the solid's own instead).
    pub shape: Option<BodyShape>,
    /// Rectangle: [x_min, x_max] and [y_min, y_max] in metres (at t = 0).
    pub x: Option<[f64; 2]>,
    pub y: Option<[f64; 2]>,
    /// Circle: its centre [x, y] and radius in metres.
    pub centre: Option<[f64; 2]>,
    pub radius: Option<f64>,
    /// Polygon: its corners [[x, y], ...] in order, either way round.
    pub vertices: Option<Vec<[f64; 2]>>,
    /// Plate: its mid-line's ends [x, y] and thickness [m], as a [[plate]]'s.
    pub from: Option<[f64; 2]>,
    pub to: Option<[f64; 2]>,
    pub thickness: Option<f64>,
    /// Density [kg/m³] (uniform), or mass [kg per metre of depth]: one of the two.
    pub density: Option<f64>,
    pub mass: Option<f64>,
    /// Centre of mass [x, y] (default: the shape's centroid).
    pub centre_of_mass: Option<[f64; 2]>,
    /// Moment of inertia about the centre of mass [kg m² per metre of depth] (default: the
    /// shape's, of uniform density).
    pub inertia: Option<f64>,
    /// Degrees of freedom held fixed: any of "surge" (x), "heave" (y), "roll" (the angle).
    #[serde(default)]
    pub fixed: Vec<Dof>,
    /// A fixed point [x, y] the body turns about: roll is then its only freedom.
    pub hinge: Option<[f64; 2]>,
    /// Initial velocity of the centre of mass [m/s] and angular velocity [°/s, counter-clockwise].
    pub velocity: Option<[f64; 2]>,
    pub angular_velocity: Option<f64>,
    /// Coulomb friction coefficient against walls and other bodies (default 0.3).
    pub friction: Option<f64>,
    /// Held still until this time [s] (default 0: free from the start), while the water settles
    /// around it.
    pub release: Option<f64>,
    /// Linear springs or mooring lines to fixed anchors.
    #[serde(default, rename = "spring")]
    pub springs: Vec<SpringSpec>,
}

/// The shape of a `[[body]]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyShape {
    Rectangle,
    Circle,
    Polygon,
    Plate,
}

/// A degree of freedom of a body in the plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    Surge,
    Heave,
    Roll,
}

/// A `[[body.spring]]`: F = −(k (L − L0) + c dL/dt) along the line from `anchor` to `attach`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Fixed end [x, y] in metres.
    pub anchor: [f64; 2],
    /// The body's point [x, y] at t = 0.
    pub attach: [f64; 2],
    /// k [N/m per metre of depth].
    pub stiffness: f64,
    /// L0 [m] (default: the length at t = 0).
    pub rest_length: Option<f64>,
    /// c [N s/m per metre of depth] (default 0).
    pub damping: Option<f64>,
}

/// The law of a prescribed motion, `law = "..."` in a `motion` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// `speed` from time `start` on (at rest before).
    ConstantVelocity,
    /// `acceleration` from rest at `start` up to `top_speed`, then that speed.
    ConstantAcceleration,
    /// `amplitude`·sin(2πt/`period`), brought in smoothly over `ramp` seconds.
    Sine,
    /// Linear interpolation of a CSV `file` of (time [s], displacement) rows.
    Table,
    /// A piston wavemaker that makes regular waves of `wave_height` and `period` in water of
    /// `depth`, to `order` 1 or 2 (default 2) of wavemaker theory; a translation only.
    Wavemaker,
    /// `motion = "free"`: moved by the water (the case turns such a solid into a body).
    Free,
}

/// A `motion` table of an obstacle or a plate. A `direction` makes it a translation along that
/// vector (displacements in metres, speeds in m/s); a `pivot` a rotation about that point
/// (angles in degrees, rates in degrees per second, counter-clockwise positive).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    pub law: LawKind,
    pub direction: Option<[f64; 2]>,
    pub pivot: Option<[f64; 2]>,
    /// Start time [s] of the constant-velocity and constant-acceleration laws (default 0).
    pub start: Option<f64>,
    pub speed: Option<f64>,
    pub acceleration: Option<f64>,
    pub top_speed: Option<f64>,
    pub amplitude: Option<f64>,
    pub period: Option<f64>,
    /// Seconds over which a sine is brought in from rest (default 0: at once).
    pub ramp: Option<f64>,
    /// CSV file relative to the case file: `#` comments, one header line, then time [s] and
    /// displacement [m] (or angle [°]) per row, times increasing.
    pub file: Option<String>,
    /// Wavemaker: the height H [m] of the waves it makes, the still water depth d [m] at the
    /// paddle and the order of the theory (1: a sine; 2: with Madsen's second harmonic).
    pub wave_height: Option<f64>,
    pub depth: Option<f64>,
    pub order: Option<u8>,
}

impl MotionSpec {
    /// What `motion = "free"` reads as.
    pub fn free() -> Self {
        Self {
            law: LawKind::Free,
            direction: None,
            pivot: None,
            start: None,
            speed: None,
            acceleration: None,
            top_speed: None,
            amplitude: None,
            period: None,
            ramp: None,
            file: None,
            wave_height: None,
            depth: None,
            order: None,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Default end time [s]; `--until` overrides it.
    pub end: f64,
    /// Courant number of the acoustic time-step limit.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Interval between probe samples [s].
    pub output_interval: f64,
}

/// For a case that does not say: 0.25, the smallest value the shipped cases use. How large a
/// step a case can take depends on its violence (SPHinXsys runs this integrator, Zhang, Hu & Adams
/// 2017, at 0.6): the shipped dam break declares 0.6, sloshing and still water 0.5, the dam break
/// with an obstacle 0.25, each backed by the stability suite (tests/stability.rs).
fn default_cfl() -> f64 {
    0.25
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeKind {
    /// Surge front: largest x where the fluid fraction crosses 0.5 along the line at height y.
    Front,
    /// Free-surface height: largest y where the fluid fraction crosses 0.5 along the line at x.
    Surface,
    /// Pressure interpolated at a point, or read by a wall transducer of a given `diameter`.
    Pressure,
    /// Area of air enclosed by water (a cavity not connected to the open air) [m²].
    Bubble,
    /// A `component` of the load the water puts on a `body`, an `obstacle`, a `plate` or the
    /// walls in a `region`: "fx", "fy" [N per metre of depth] or "moment" [N m/m] about
    /// `about`, each whole or as its "_pressure" or "_viscous" part ("fx_pressure", ...).
    Force,
    /// A `component` of a `body`'s motion: "surge" or "heave", its centre of mass's
    /// displacement from where it started [m], or "roll", its angle [°, counter-clockwise]; or
    /// their rates, "surge_velocity", "heave_velocity" [m/s] and "roll_rate" [°/s].
    Motion,
}

/// What a force probe can read: the force's components and the moment, whole or in parts.
pub const FORCE_COMPONENTS: &[&str] = &[
    "fx",
    "fy",
    "moment",
    "fx_pressure",
    "fy_pressure",
    "moment_pressure",
    "fx_viscous",
    "fy_viscous",
    "moment_viscous",
];

/// What a motion probe can read.
pub const MOTION_COMPONENTS: &[&str] = &[
    "surge",
    "heave",
    "roll",
    "surge_velocity",
    "heave_velocity",
    "roll_rate",
];

/// Where a front probe's water comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrontFrom {
    /// The surge released from the left: the largest x where the line is wet.
    #[default]
    Left,
    /// Water standing against the right wall: the smallest x from which the line is wet all
    /// the way to that wall (a wave travelling back from it).
    Right,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// Column name in probes.csv.
    pub name: String,
    pub kind: ProbeKind,
    /// Front probe: height of its horizontal line [m] (default: half a spacing above the floor);
    /// in space, where the line lies across (default: the middle). Surface probe in space: the
    /// vertical line's y.
    pub y: Option<f64>,
    /// Front probe in space: the height of its line [m] (default: half a spacing above the
    /// floor).
    pub z: Option<f64>,
    /// Front probe: the side its water comes from (default "left").
    pub from: Option<FrontFrom>,
    /// Bubble probe: the rectangle [x_min, x_max, y_min, y_max] searched for enclosed air [m]
    /// (default: the tank up to twice the initial water height); air reaching its top edge is
    /// open air.
    pub region: Option<[f64; 4]>,
    /// Surface probe: position of its vertical line [m].
    pub x: Option<f64>,
    /// Pressure probe: the point [x, y] in metres (a transducer's centre, on a wall's face); in
    /// space [x, y, z].
    pub at: Option<Vec<f64>>,
    /// Pressure probe: a transducer of this diameter [m] on a wall's face, which reads the mean
    /// pressure over its face instead of the pressure at one point.
    pub diameter: Option<f64>,
    /// Transducer: the face's normal, into the water; found by itself on a tank wall.
    pub normal: Option<[f64; 2]>,
    /// Force and motion probes: the name of the `[[body]]` they read, and which component. A
    /// force probe may read an `obstacle` or a `plate` (by its index in the file, from 0), or
    /// the tank's walls and fixed obstacles within a `region` instead.
    pub body: Option<String>,
    pub obstacle: Option<usize>,
    pub plate: Option<usize>,
    pub component: Option<String>,
    /// Force probe: the point [x, y] the moment is taken about (default: the body's centre of
    /// mass, where it is).
    pub about: Option<[f64; 2]>,
}

impl ProbeSpec {
    /// A pressure probe's point in the plane, [x, y] (None unless `at` holds two numbers).
    pub fn at2(&self) -> Option<[f64; 2]> {
        match self.at.as_deref() {
            Some(&[x, y]) => Some([x, y]),
            _ => None,
        }
    }

    /// What a force or motion probe reads, in words: its body's name, "obstacle 0", "plate 1"
    /// or "the walls in [...]".
    pub fn target_label(&self) -> String {
        match (&self.body, self.obstacle, self.plate, self.region) {
            (Some(b), ..) => b.clone(),
            (_, Some(k), ..) => format!("obstacle {k}"),
            (_, _, Some(k), _) => format!("plate {k}"),
            (.., Some(r)) => format!("the walls in {r:?}"),
            _ => String::new(),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// The probe this dataset is compared with.
    pub probe: String,
    /// CSV file relative to the case file, with `#` header comments (provenance) and two columns.
    pub file: String,
    /// Short label for legends, e.g. "Koshizuka & Oka (1996)".
    pub label: String,
    /// The data are nondimensional: time as t·sqrt(2g/a), value as probe/a with this length a [m].
    /// Absent: the data are in seconds and metres.
    pub length_scale: Option<f64>,
    /// The data are pressures as p/(ρ g H) against T = t·sqrt(g/H), with this height H [m] (the
    /// impact papers' form); ρ is the fluid's density.
    pub pressure_scale: Option<f64>,
    /// The file's column to read, by its header name (default: a file of exactly two columns).
    pub column: Option<String>,
    /// The data's time is T = t·sqrt(g/L) with this length L [m] (read back into seconds).
    pub gravity_length: Option<f64>,
    /// The data's values times this are the probe's SI values (e.g. sqrt(g R) for velocities
    /// given as v/sqrt(g R)).
    pub value_scale: Option<f64>,
    /// The data's time 0 is this run's t [s] (e.g. a body's release).
    pub time_offset: Option<f64>,
    /// Added to the data's values (after value_scale), in the probe's unit: where the data's
    /// zero is not the probe's (e.g. a displacement measured from another point).
    pub value_offset: Option<f64>,
    /// Another code's result rather than a measurement: drawn as a dashed line, and left out of
    /// the study's distance to the experiments.
    #[serde(default)]
    pub numerical: bool,
}
