//! Probes: what users compare with experiments. Free surfaces are found like the paper's VOF
//! c = 0.5 iso-line: a kernel-interpolated fluid fraction crossing 0.5 along the probe's line,
//! so that an isolated droplet (whose fraction peaks well below 0.5) does not move a front.

use crate::case::Case;
use crate::case::bodies::Shape;
use crate::case::schema::{Dof, FrontFrom, ProbeKind};
use crate::case::space::Space;
use crate::sph::Simulation;
use crate::sph::cavities::{AirMap, Opening, Spread};
use crate::sph::kernel::{Kernel, WithKernel};
use crate::sph::rigid::Loads;
use crate::sph::space::Vector;
use crate::util::grid::ScalarGrid;
use glam::{DVec2, DVec3};

pub mod space;

/// A dimension's probes: what a case's `[[probe]]` tables measure in it.
pub trait Probing: Space {
    type Probes: Clone + std::fmt::Debug + Send + Sync;
    fn probes(case: &Case) -> Self::Probes;
    fn probe_names(probes: &Self::Probes) -> &[String];
    fn sample(probes: &Self::Probes, sim: &Simulation<Self>) -> Vec<f64>;
}

impl Probing for DVec2 {
    type Probes = ProbeSet;
    fn probes(case: &Case) -> ProbeSet {
        ProbeSet::from_case(case)
    }
    fn probe_names(probes: &ProbeSet) -> &[String] {
        &probes.names
    }
    fn sample(probes: &ProbeSet, sim: &Simulation) -> Vec<f64> {
        probes.sample(sim)
    }
}

impl Probing for DVec3 {
    type Probes = space::SpaceProbes;
    fn probes(case: &Case) -> space::SpaceProbes {
        space::SpaceProbes::from_case(case)
    }
    fn probe_names(probes: &space::SpaceProbes) -> &[String] {
        &probes.names
    }
    fn sample(probes: &space::SpaceProbes, sim: &Simulation<DVec3>) -> Vec<f64> {
        probes.sample(sim)
    }
}

/// Probe samples over time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProbeSeries {
    pub names: Vec<String>,
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
}

impl ProbeSeries {
    /// The (t, value) series of one probe.
    pub fn column(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(
            self.times
                .iter()
                .zip(&self.values)
                .map(|(&t, v)| (t, v[k]))
                .collect(),
        )
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Probe {
    /// Largest x where the fraction crosses 0.5 along the horizontal line at height y.
    Front { y: f64 },
    /// Largest y where the fraction crosses 0.5 along the vertical line at x.
    Surface { x: f64 },
    /// Kernel-weighted pressure at a point.
    Pressure { at: DVec2 },
    /// A wall transducer: the mean over its face (these points) of the pressure the water next
    /// to the wall implies there.
    Transducer { face: Vec<DVec2> },
    /// Smallest x from which the line at height y is wet up to the right wall.
    BackFront { y: f64 },
    /// Area of the air enclosed by water in a region, on a grid of square cells.
    Bubble { region: [f64; 4], cell: f64 },
    /// A component of the water's load on `target`, moments about `about` (None: a free body's
    /// centre of mass, or the centroid of the target's wall particles).
    Force {
        target: LoadTarget,
        about: Option<DVec2>,
        component: LoadComponent,
    },
    /// A component of the `body`-th free body's motion, or (`rate`) its rate.
    Motion {
        body: usize,
        component: Dof,
        rate: bool,
    },
}

/// What a force probe sums the load over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoadTarget {
    /// The k-th free body (`[[body]]`).
    Free(usize),
    /// A body of the solver (a moving obstacle, a plate), by its index in the bodies' list.
    Body(usize),
    /// The fixed wall particles (tank walls, obstacles at rest) inside [x0, x1, y0, y1].
    Region([f64; 4]),
}

/// What a force probe reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadComponent {
    /// 0: x, 1: y, 2: the moment.
    pub axis: usize,
    pub pressure: bool,
    pub viscous: bool,
}

impl LoadComponent {
    fn parse(name: &str) -> Self {
        let (axis, part) = name.split_once('_').unwrap_or((name, ""));
        LoadComponent {
            axis: match axis {
                "fx" => 0,
                "fy" => 1,
                _ => 2,
            },
            pressure: part != "viscous",
            viscous: part != "pressure",
        }
    }
}

/// The probes of a case, in the order of its file.
#[derive(Clone, Debug)]
pub struct ProbeSet {
    pub names: Vec<String>,
    pub probes: Vec<Probe>,
    /// Length of the front lines and height of the surface lines.
    width: f64,
    height: f64,
}

impl ProbeSet {
    pub fn from_case(case: &Case) -> Self {
        let dx = case.dx();
        let mut names = Vec::new();
        let mut probes = Vec::new();
        for p in &case.spec.probes {
            names.push(p.name.clone());
            probes.push(match p.kind {
                ProbeKind::Front => {
                    let y = p.y.unwrap_or(0.5 * dx);
                    match p.from.unwrap_or_default() {
                        FrontFrom::Left => Probe::Front { y },
                        FrontFrom::Right => Probe::BackFront { y },
                    }
                }
                ProbeKind::Bubble => Probe::Bubble {
                    region: p.region.unwrap_or_else(|| default_bubble_region(case)),
                    cell: dx,
                },
                ProbeKind::Surface => Probe::Surface {
                    x: p.x.unwrap_or_default(),
                },
                ProbeKind::Force | ProbeKind::Motion => {
                    let body = case
                        .spec
                        .bodies
                        .iter()
                        .position(|b| Some(&b.name) == p.body.as_ref());
                    let component = p.component.as_deref().unwrap_or_default();
                    if p.kind == ProbeKind::Force {
                        Probe::Force {
                            target: load_target(case, p, body),
                            about: p.about.map(DVec2::from),
                            component: LoadComponent::parse(component),
                        }
                    } else {
                        let body = body.expect("a validated motion probe names a body");
                        Probe::Motion {
                            body,
                            component: if component.starts_with("surge") {
                                Dof::Surge
                            } else if component.starts_with("heave") {
                                Dof::Heave
                            } else {
                                Dof::Roll
                            },
                            rate: component.ends_with("_velocity") || component == "roll_rate",
                        }
                    }
                }
                ProbeKind::Pressure => {
                    let at = DVec2::from(p.at2().unwrap_or_default());
                    match (p.diameter, case.transducer_normal(p)) {
                        (Some(d), Some(n)) => Probe::Transducer {
                            face: transducer_face(at, n, d, dx),
                        },
                        _ => Probe::Pressure { at },
                    }
                }
            });
        }
        let t = &case.spec.tank;
        Self {
            names,
            probes,
            width: t.width,
            height: t.height,
        }
    }

    /// One value per probe for the current state.
    pub fn sample(&self, sim: &Simulation) -> Vec<f64> {
        struct Sample<'a>(&'a ProbeSet, &'a Simulation);
        impl WithKernel for Sample<'_> {
            type Output = Vec<f64>;
            fn apply<K: Kernel>(self, kernel: K) -> Vec<f64> {
                self.0.sample_with(self.1, kernel)
            }
        }
        let c = sim.config();
        c.kernel.with(c.h, 2, Sample(self, sim))
    }

    fn sample_with<K: Kernel>(&self, sim: &Simulation, kernel: K) -> Vec<f64> {
        let field = Field::new(sim, kernel);
        let step = 0.25 * (sim.fluid.mass / sim.config().eos.rho0).sqrt();
        self.probes
            .iter()
            .map(|p| match p {
                &Probe::Front { y } => {
                    last_crossing(0.0, self.width, step, |x| field.fraction(DVec2::new(x, y)))
                }
                &Probe::Surface { x } => {
                    last_crossing(0.0, self.height, step, |y| field.fraction(DVec2::new(x, y)))
                }
                &Probe::Pressure { at } => field.pressure(at),
                &Probe::BackFront { y } => {
                    first_dry_from(self.width, 0.0, step, |x| field.fraction(DVec2::new(x, y)))
                }
                &Probe::Bubble { region, cell } => field.enclosed_air(region, cell),
                Probe::Transducer { face } => {
                    let body = sim.body().at(sim.t);
                    let sum: f64 = face.iter().map(|&x| field.wall_pressure(x, body)).sum();
                    sum / face.len() as f64
                }
                &Probe::Force {
                    target,
                    about,
                    component,
                } => load_on(sim, target, about, component),
                &Probe::Motion {
                    body,
                    component,
                    rate,
                } => {
                    let b = sim.walls.bodies.free().nth(body).expect("one per [[body]]");
                    let s = &b.state;
                    match (component, rate) {
                        (Dof::Surge, false) => s.centre.x - b.rest_centre.x,
                        (Dof::Heave, false) => s.centre.y - b.rest_centre.y,
                        (Dof::Roll, false) => s.angle.to_degrees(),
                        (Dof::Surge, true) => s.vel.x,
                        (Dof::Heave, true) => s.vel.y,
                        (Dof::Roll, true) => s.omega.to_degrees(),
                    }
                }
            })
            .collect()
    }
}

/// What a validated force probe reads: a free body, a moving obstacle or a plate (bodies of
/// the solver, numbered as the set-up lists them: the solids that are bodies, in order), or the
/// fixed walls in a region (an obstacle at rest: its rectangle).
fn load_target(case: &Case, p: &crate::case::schema::ProbeSpec, body: Option<usize>) -> LoadTarget {
    if let Some(k) = body {
        return LoadTarget::Free(k);
    }
    if let Some(r) = p.region {
        return LoadTarget::Region(r);
    }
    let s = &case.spec;
    // Solids are the obstacles, then the plates, then the free bodies.
    let k = p
        .obstacle
        .or(p.plate.map(|k| s.obstacles.len() + k))
        .expect("a validated force probe names one target");
    let solids = case.solids();
    let solid = &solids[k];
    if solid.is_body() {
        LoadTarget::Body(solids[..k].iter().filter(|o| o.is_body()).count())
    } else {
        let Shape::Rect(r) = solid.shape else {
            unreachable!("a solid that is not a body is a rectangle")
        };
        // The rectangle's own particles stand inside it; those of a wall it touches do not.
        let e = 1e-9 * (r.x[1] - r.x[0]).max(r.y[1] - r.y[0]);
        LoadTarget::Region([r.x[0] + e, r.x[1] - e, r.y[0] + e, r.y[1] - e])
    }
}

/// A component of the water's load on `target` at the last force evaluation (the half step of
/// the last step), moments about `about` or the target's own centre (see [`Probe::Force`]).
fn load_on(sim: &Simulation, target: LoadTarget, about: Option<DVec2>, c: LoadComponent) -> f64 {
    let bodies = &sim.walls.bodies;
    let (pos, per_wall) = (&sim.walls.pos, sim.wall_loads());
    // (particle indices, the centre a moment is taken about by default)
    let (walls, centre): (Vec<usize>, Option<DVec2>) = match target {
        LoadTarget::Free(k) => {
            let Some((b, free)) = bodies
                .list
                .iter()
                .filter_map(|b| b.free.as_ref().map(|f| (b, f)))
                .nth(k)
            else {
                return f64::NAN;
            };
            (b.range.clone().collect(), Some(free.state.centre))
        }
        LoadTarget::Body(k) => (bodies.list[k].range.clone().collect(), None),
        LoadTarget::Region([x0, x1, y0, y1]) => {
            let inside = |p: DVec2| (x0..=x1).contains(&p.x) && (y0..=y1).contains(&p.y);
            let fixed = if bodies.is_empty() {
                pos.len()
            } else {
                bodies.first
            };
            ((0..fixed).filter(|&w| inside(pos[w])).collect(), None)
        }
    };
    if per_wall.is_empty() || walls.is_empty() {
        return f64::NAN;
    }
    let centre =
        centre.unwrap_or_else(|| walls.iter().map(|&w| pos[w]).sum::<DVec2>() / walls.len() as f64);
    let about = about.unwrap_or(centre);
    // A sequential sum in particle order: the same on any number of threads.
    let mut sum = Loads::default();
    for &w in &walls {
        let l = per_wall[w];
        let force = match (c.pressure, c.viscous) {
            (true, true) => l.pressure + l.viscous,
            (true, false) => l.pressure,
            _ => l.viscous,
        };
        sum += Loads::at(force, pos[w], about);
    }
    match c.axis {
        0 => sum.force.x,
        1 => sum.force.y,
        _ => sum.moment,
    }
}

/// The fluid fraction that the probes use, on the nodes of a grid of `spacing` over `area`
/// ([x0, x1, y0, y1]): its 0.5 iso-line is the free surface that pictures draw.
pub fn fraction_grid(sim: &Simulation, area: [f64; 4], spacing: f64) -> ScalarGrid {
    struct Sample<'a>(&'a Simulation, [f64; 4], f64);
    impl WithKernel for Sample<'_> {
        type Output = ScalarGrid;
        fn apply<K: Kernel>(self, kernel: K) -> ScalarGrid {
            let Sample(sim, area, spacing) = self;
            let field = Field::new(sim, kernel);
            ScalarGrid::sample(area, spacing, |x, y| field.fraction(DVec2::new(x, y)))
        }
    }
    let c = sim.config();
    c.kernel.with(c.h, 2, Sample(sim, area, spacing))
}

/// Points spread evenly over a transducer's face (a segment of length `diameter` across the
/// normal n at its centre), at least four and a quarter spacing apart at most: a real
/// transducer integrates the pressure over its area.
fn transducer_face(centre: DVec2, n: [f64; 2], diameter: f64, dx: f64) -> Vec<DVec2> {
    let along = DVec2::from(n).normalize().perp();
    let count = ((4.0 * diameter / dx).ceil() as usize).max(4);
    (0..count)
        .map(|k| centre + along * diameter * ((k as f64 + 0.5) / count as f64 - 0.5))
        .collect()
}

/// The tank up to the highest water at t = 0: air is trapped where water falls back onto water,
/// below that height.
fn default_bubble_region(case: &Case) -> [f64; 4] {
    let t = &case.spec.tank;
    [0.0, t.width, 0.0, case.water_depth().min(t.height)]
}

/// Walking from `from` towards `to`, the first s where f(s) falls below 0.5 (f ≥ 0.5 from
/// `from` up to there), refined by linear interpolation; NaN where f(from) < 0.5 already; `to`
/// where f never falls.
fn first_dry_from(from: f64, to: f64, step: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = ((from - to).abs() / step).ceil().max(1.0) as usize;
    let at = |k: usize| from + (to - from) * k as f64 / n as f64;
    let mut before = f(at(0));
    if before < 0.5 {
        return f64::NAN;
    }
    for k in 1..=n {
        let c = f(at(k));
        if c < 0.5 {
            let frac = (before - 0.5) / (before - c);
            return at(k - 1) + frac * (at(k) - at(k - 1));
        }
        before = c;
    }
    to
}

/// The largest s in [lo, hi] where f(s) ≥ 0.5, refined by linear interpolation between the
/// samples that straddle 0.5; NaN where f stays below 0.5 (no water on this line).
fn last_crossing(lo: f64, hi: f64, step: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = ((hi - lo) / step).ceil().max(1.0) as usize;
    let at = |k: usize| lo + (hi - lo) * k as f64 / n as f64;
    let mut above = f(at(n));
    if above >= 0.5 {
        return hi;
    }
    for k in (0..n).rev() {
        let c = f(at(k));
        if c >= 0.5 {
            let frac = (c - 0.5) / (c - above);
            return at(k) + frac * (at(k + 1) - at(k));
        }
        above = c;
    }
    f64::NAN
}

struct Field<'a, K> {
    sim: &'a Simulation,
    kernel: K,
    support2: f64,
    rho0: f64,
}

impl<'a, K: Kernel> Field<'a, K> {
    fn new(sim: &'a Simulation, kernel: K) -> Self {
        Self {
            sim,
            kernel,
            support2: 4.0 * sim.config().h * sim.config().h,
            rho0: sim.config().eos.rho0,
        }
    }

    /// The fluid fraction at x ([`Spread::fraction`]).
    fn fraction(&self, x: DVec2) -> f64 {
        self.spread().fraction(self.sim.neighbourhood(), x)
    }

    /// The particles as the kernel spreads them, for the fraction and the map of cavities.
    fn spread(&self) -> Spread<'a, K> {
        let s = self.sim;
        Spread {
            fluid: &s.fluid,
            walls: &s.walls,
            rho0: self.rho0,
            kernel: self.kernel,
            support2: self.support2,
        }
    }

    /// Shepard interpolation of the pressure of fluid and wall particles.
    /// Where x lies in a cavity with trapped air, the air's pressure.
    fn pressure(&self, x: DVec2) -> f64 {
        let s = self.sim;
        if let Some(p) = s.trapped_air().and_then(|a| a.pressure_at(x)) {
            return p;
        }
        let (pf, pw) = self.sums(x, |f| s.pressure(f), |w| s.walls.state[w].p);
        let (vf, vw) = self.sums(x, |_| 1.0, |_| 1.0);
        // Where air particles fill more of the support than water, the air's pressure.
        if let Some((p_air, v_air)) = s.air_phase().map(|a| a.shepard_sums(x, &self.kernel))
            && v_air > vf
        {
            return p_air / v_air;
        }
        if vf + vw > 0.0 {
            (pf + pw) / (vf + vw)
        } else {
            0.0
        }
    }

    /// The area of air enclosed by water in `region`, on square cells of side `cell`: air
    /// connected (through air, side by side) to the region's top edge is open air, the rest is
    /// enclosed (see [`AirMap`]).
    fn enclosed_air(&self, region: [f64; 4], cell: f64) -> f64 {
        let map = AirMap::scan(&self.spread(), region, cell, Opening::Top);
        map.enclosed_cells() as f64 * map.cell.x * map.cell.y
    }

    /// The pressure on a wall's face at x ([`face_pressure`]).
    fn wall_pressure(&self, x: DVec2, body: DVec2) -> f64 {
        face_pressure(self.sim, &self.kernel, x, body)
    }

    /// (Σ_f q_f V_f W, Σ_w q_w V_w W) at x.
    fn sums(&self, x: DVec2, qf: impl Fn(usize) -> f64, qw: impl Fn(usize) -> f64) -> (f64, f64) {
        kernel_sums(self.sim, &self.kernel, x, qf, qw)
    }
}

/// (Σ_f q_f V_f W, Σ_w q_w V_w W) at x, V = m/ρ for the fluid and m/ρ0 for the walls: the sums
/// of a Shepard interpolation.
fn kernel_sums<V: Vector, K: Kernel>(
    sim: &Simulation<V>,
    kernel: &K,
    x: V,
    qf: impl Fn(usize) -> f64,
    qw: impl Fn(usize) -> f64,
) -> (f64, f64) {
    let (f, h) = (&sim.fluid, sim.config().h);
    let support2 = 4.0 * h * h;
    let mut fluid = 0.0;
    sim.neighbourhood().for_each_fluid_near(x, |j| {
        let r2 = (x - f.pos[j]).length_squared();
        if r2 < support2 {
            fluid += qf(j) * f.mass / f.rho[j] * kernel.w(r2.sqrt());
        }
    });
    (fluid, wall_sum(sim, kernel, x, qw))
}

/// The pressure on a wall's face at x, as the wall boundary condition extrapolates it from
/// the water around (Adami, Hu & Adams 2012, eq. 27): p = Σ_f (p_f + ρ_f b·(x − x_f)) W /
/// Σ_f W with the body force b = g − a_tank; zero (the air's gauge pressure) where the face is
/// dry, i.e. where the fluid fraction is below the 0.5 that defines the free surface.
fn face_pressure<V: Vector, K: Kernel>(sim: &Simulation<V>, kernel: &K, x: V, body: V) -> f64 {
    let h = sim.config().h;
    let support2 = 4.0 * h * h;
    let (mut sum_w, mut sum_pw, mut sum_rho_r, mut fluid) = (0.0, 0.0, V::ZERO, 0.0);
    sim.neighbourhood().for_each_fluid_near(x, |f| {
        let r = x - sim.fluid.pos[f];
        let r2 = r.length_squared();
        if r2 < support2 {
            let w = kernel.w(r2.sqrt());
            let rho = sim.fluid.rho[f];
            sum_w += w;
            sum_pw += sim.pressure(f) * w;
            sum_rho_r += r * (rho * w);
            fluid += sim.fluid.mass / rho * w;
        }
    });
    let walls = wall_sum(sim, kernel, x, |_| 1.0);
    let wet = fluid / (1.0 - walls).max(0.2) >= 0.5;
    if wet && sum_w > 0.0 {
        (sum_pw + body.dot(sum_rho_r)) / sum_w
    } else {
        0.0
    }
}

/// Σ_w q_w V_w W at x.
fn wall_sum<V: Vector, K: Kernel>(
    sim: &Simulation<V>,
    kernel: &K,
    x: V,
    qw: impl Fn(usize) -> f64,
) -> f64 {
    let (w, h, rho0) = (&sim.walls, sim.config().h, sim.config().eos.rho0);
    let support2 = 4.0 * h * h;
    let mut walls = 0.0;
    sim.neighbourhood().for_each_wall_near(x, |j| {
        let r2 = (x - w.pos[j]).length_squared();
        if r2 < support2 {
            walls += qw(j) * w.mass[j] / rho0 * kernel.w(r2.sqrt());
        }
    });
    walls
}

#[cfg(test)]
mod tests {
    use super::{first_dry_from, last_crossing};

    #[test]
    fn first_dry_point_walking_left() {
        // Wet from the right end (s = 1) down to a ramp that crosses 0.5 at s = 0.35.
        let f = |s: f64| ((s - 0.3) / 0.1).clamp(0.0, 1.0);
        assert!((first_dry_from(1.0, 0.0, 0.01, f) - 0.35).abs() < 1e-9);
        // Dry at the start: no water against that end.
        assert!(first_dry_from(1.0, 0.0, 0.01, |s| 1.0 - s).is_nan());
        // Wet all the way.
        assert_eq!(first_dry_from(1.0, 0.0, 0.01, |_| 1.0), 0.0);
        // A separate body of water further on (s < 0.2) is not reached.
        let g = |s: f64| f(s) + if s < 0.2 { 1.0 } else { 0.0 };
        assert!((first_dry_from(1.0, 0.0, 0.01, g) - 0.35).abs() < 1e-9);
    }

    #[test]
    fn crossing_of_a_step_profile() {
        // A linear ramp from 1 at s = 0.3 to 0 at s = 0.4 crosses 0.5 at s = 0.35.
        let f = |s: f64| ((0.4 - s) / 0.1).clamp(0.0, 1.0);
        assert!((last_crossing(0.0, 1.0, 0.01, f) - 0.35).abs() < 1e-9);
        assert_eq!(last_crossing(0.0, 1.0, 0.01, |_| 1.0), 1.0);
        assert!(last_crossing(0.0, 1.0, 0.01, |_| 0.3).is_nan());
        // A droplet-sized bump below 0.5 beyond the front does not move it.
        let g = |s: f64| f(s) + if (s - 0.8).abs() < 0.02 { 0.3 } else { 0.0 };
        assert!((last_crossing(0.0, 1.0, 0.01, g) - 0.35).abs() < 1e-9);
    }
}
