//! Cases in space (`dimensions = 3`, x along, y across, z up): the tank is a box, blocks of water
//! and fixed obstacles are boxes, all on one lattice of spacing dx. What a 3D case may declare is
//! checked here with the field at fault, and [`Space`] says, once per dimension, how a case is
//! set up and where its water may be.

use super::schema::{CaseFile, ProbeKind, RectSpec, WallCondition};
use super::setup::Domain;
use super::{Case, Invalid, invalid};
use crate::sph::bodies::Placement;
use crate::sph::space::Vector;
use crate::sph::{Fluid, Simulation, SolverConfig, Walls};
use glam::{DVec2, DVec3};

/// A dimension as a case sees it: how the case is set up in it, and the solid geometry that a
/// particle must stay out of.
pub trait Space: Vector {
    type Domain: Clone + std::fmt::Debug + Send + Sync;
    /// The initial particles and the solver's configuration.
    fn set_up(case: &Case) -> Simulation<Self>;
    fn domain(case: &Case) -> Self::Domain;
    /// How deep `p` lies inside a solid or outside the tank at time t [m] (0 where water may
    /// be), the free bodies where `free` places them.
    fn penetration(domain: &Self::Domain, p: Self, t: f64, free: &[Placement<Self>]) -> f64;
    /// Whether a solid moves by prescription (and so works on the water).
    fn walls_move(domain: &Self::Domain) -> bool;
}

impl Space for DVec2 {
    type Domain = Domain;
    fn set_up(case: &Case) -> Simulation {
        case.build()
    }
    fn domain(case: &Case) -> Domain {
        case.domain()
    }
    fn penetration(domain: &Domain, p: DVec2, t: f64, free: &[Placement]) -> f64 {
        domain.penetration(p, t, free)
    }
    fn walls_move(domain: &Domain) -> bool {
        domain.moves()
    }
}

impl Space for DVec3 {
    type Domain = Box3Domain;
    fn set_up(case: &Case) -> Simulation<DVec3> {
        build(case)
    }
    fn domain(case: &Case) -> Box3Domain {
        Box3Domain::of(&case.spec)
    }
    fn penetration(domain: &Box3Domain, p: DVec3, _: f64, _: &[Placement<DVec3>]) -> f64 {
        domain.penetration(p)
    }
    fn walls_move(_: &Box3Domain) -> bool {
        false
    }
}

/// An axis-aligned box [lo, hi].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Box3 {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Box3 {
    /// How deep `p` lies inside the box (negative: how far outside it).
    fn depth(&self, p: DVec3) -> f64 {
        (p - self.lo).min(self.hi - p).min_element()
    }

    fn overlaps(&self, o: &Box3) -> bool {
        (0..3).all(|a| self.lo[a] < o.hi[a] && o.lo[a] < self.hi[a])
    }
}

/// A case's block or obstacle as a box (z from its `z`, which a validated 3D case has).
fn boxed(r: &RectSpec) -> Box3 {
    let z = r.z.unwrap_or_default();
    Box3 {
        lo: DVec3::new(r.x[0], r.y[0], z[0]),
        hi: DVec3::new(r.x[1], r.y[1], z[1]),
    }
}

/// The solid geometry of a case in space: the tank [0, size] (open at the top unless `roof`)
/// and the fixed obstacles.
#[derive(Clone, Debug)]
pub struct Box3Domain {
    pub size: DVec3,
    pub roof: bool,
    pub obstacles: Vec<Box3>,
}

impl Box3Domain {
    pub fn of(s: &CaseFile) -> Self {
        let t = &s.tank;
        Self {
            size: DVec3::new(t.width, t.depth.unwrap_or_default(), t.height),
            roof: t.roof,
            obstacles: s.obstacles.iter().map(|o| boxed(&o.rect())).collect(),
        }
    }

    /// How far `p` lies from the nearest solid face (the tank's, an obstacle's) [m].
    fn clearance(&self, p: DVec3) -> f64 {
        let mut to_tank = p.min(self.size - p);
        if !self.roof {
            to_tank.z = p.z;
        }
        let outside = |b: &Box3| (b.lo - p).max(p - b.hi).max(DVec3::ZERO).length();
        self.obstacles
            .iter()
            .map(outside)
            .fold(to_tank.min_element(), f64::min)
    }

    /// The normal into the water of the solid face that `p` lies on (the tank's walls, floor
    /// and roof, the obstacles' faces), None if it lies on none: where a transducer sits.
    pub fn face_normal(&self, p: DVec3) -> Option<DVec3> {
        const ON: f64 = 1e-6;
        let within = |a: usize, lo: DVec3, hi: DVec3| {
            (0..3).all(|b| b == a || (lo[b] - ON..=hi[b] + ON).contains(&p[b]))
        };
        for a in 0..3 {
            let unit = DVec3::AXES[a];
            let tank_top = a < 2 || self.roof;
            if p[a].abs() < ON && within(a, DVec3::ZERO, self.size) {
                return Some(unit);
            }
            if tank_top && (p[a] - self.size[a]).abs() < ON && within(a, DVec3::ZERO, self.size) {
                return Some(-unit);
            }
            for o in &self.obstacles {
                if (p[a] - o.hi[a]).abs() < ON && within(a, o.lo, o.hi) {
                    return Some(unit);
                }
                if (p[a] - o.lo[a]).abs() < ON && within(a, o.lo, o.hi) {
                    return Some(-unit);
                }
            }
        }
        None
    }

    fn penetration(&self, p: DVec3) -> f64 {
        let below = -p.min_element();
        let beyond = (p - self.size).truncate().max_element();
        let mut depth = below.max(beyond);
        if self.roof {
            depth = depth.max(p.z - self.size.z);
        }
        for o in &self.obstacles {
            depth = depth.max(o.depth(p));
        }
        depth.max(0.0)
    }
}

/// What exists only in the plane, refused in a 2D case that names a 3D field.
pub fn refuse_in_plane(s: &CaseFile) -> Result<(), Invalid> {
    let only = "exists only in a case in space (dimensions = 3)";
    if s.tank.depth.is_some() {
        return Err(invalid("tank.depth", only));
    }
    for (k, b) in s.fluid_blocks.iter().enumerate() {
        if b.z.is_some() {
            return Err(invalid(format!("fluid_block[{k}].z"), only));
        }
    }
    for (k, o) in s.obstacles.iter().enumerate() {
        if o.z.is_some() {
            return Err(invalid(format!("obstacle[{k}].z"), only));
        }
    }
    for (k, p) in s.probes.iter().enumerate() {
        if p.z.is_some() {
            return Err(invalid(format!("probe[{k}].z"), only));
        }
    }
    Ok(())
}

/// Checks a case in space (after the checks every case passes, see `validate_basics`).
pub fn validate(s: &CaseFile, wall_layers: usize) -> Result<(), Invalid> {
    let only_plane = |field: &str, what: &str| {
        Err(invalid(
            field,
            format!("{what} exists only in 2D for now: a case in space cannot declare it"),
        ))
    };
    if s.tank.bed.is_some() {
        return only_plane("tank.bed", "a bed profile");
    }
    if !s.plates.is_empty() {
        return only_plane("plate", "a [[plate]]");
    }
    if !s.bodies.is_empty() {
        return only_plane("body", "a [[body]]");
    }
    let e = &s.effects;
    for (name, declared) in [
        ("air", e.air.is_some()),
        ("entrapped_air", e.entrapped_air.is_some()),
        ("particle_shifting", e.particle_shifting.is_some()),
    ] {
        if declared {
            return only_plane(&format!("effects.{name}"), &format!("the {name} effect"));
        }
    }
    let (r, t) = (&s.resolution, &s.tank);
    let Some(depth) = t.depth else {
        return Err(invalid(
            "tank.depth",
            "a tank in space needs its depth across [m] (y runs from 0 to depth)",
        ));
    };
    super::positive("tank.depth", depth)?;
    if depth < 4.0 * r.dx {
        return Err(invalid(
            "resolution.dx",
            format!(
                "{} m leaves fewer than 4 particles across the tank's depth",
                r.dx
            ),
        ));
    }
    let size = DVec3::new(t.width, depth, t.height);
    let check_box = |field: &str, b: &RectSpec| -> Result<Box3, Invalid> {
        let Some(z) = b.z else {
            return Err(invalid(
                format!("{field}.z"),
                "a box in space needs [z_min, z_max] (z is up; y runs across)",
            ));
        };
        for (axis, extent, top) in [("x", b.x, size.x), ("y", b.y, size.y), ("z", z, size.z)] {
            super::check_extent(&format!("{field}.{axis}"), extent, top)?;
        }
        Ok(boxed(b))
    };
    if s.fluid_blocks.is_empty() {
        return Err(invalid(
            "fluid_block",
            "the case needs at least one [[fluid_block]]",
        ));
    }
    let mut blocks = Vec::new();
    for (k, b) in s.fluid_blocks.iter().enumerate() {
        let field = format!("fluid_block[{k}]");
        let b = check_box(&field, b)?;
        if let Some(j) = blocks.iter().position(|o: &Box3| o.overlaps(&b)) {
            return Err(invalid(field, format!("overlaps fluid_block[{j}]")));
        }
        blocks.push(b);
    }
    // As in the plane: a solid thinner than this lets the water on its two sides see each other.
    let support = 2.0 * r.h_over_dx * r.dx;
    let min_thickness = (2.0 * r.dx).max(support - r.dx);
    for (k, o) in s.obstacles.iter().enumerate() {
        let field = format!("obstacle[{k}]");
        if o.motion.is_some() || o.body.is_some() {
            return only_plane(&format!("{field}.motion"), "a moving obstacle");
        }
        let b = check_box(&field, &o.rect())?;
        let thin = (b.hi - b.lo).min_element();
        if thin < min_thickness * (1.0 - 1e-9) {
            return Err(invalid(
                field,
                format!(
                    "is {thin:.4} m thick, thinner than the {min_thickness:.4} m the wall model \
                     needs at dx = {} m: water would leak through",
                    r.dx
                ),
            ));
        }
        if let Some(j) = blocks.iter().position(|f| f.overlaps(&b)) {
            return Err(invalid(
                field,
                format!("overlaps fluid_block[{j}]: water cannot start inside a solid"),
            ));
        }
    }
    let particles = estimated_particles(s, wall_layers);
    if particles > super::MAX_PARTICLES {
        return Err(invalid(
            "resolution.dx",
            format!(
                "{} m would need about {:.0} million particles for this tank and fluid (limit \
                 {:.0} million); choose a larger dx",
                r.dx,
                particles / 1e6,
                super::MAX_PARTICLES / 1e6
            ),
        ));
    }
    s.effects.validate()?;
    super::validate_timing(s)?;
    for (k, p) in s.probes.iter().enumerate() {
        let f = |name: &str| format!("probe[{k}].{name}");
        super::check_probe_name(s, k)?;
        let inside = |v: f64, top: f64| (0.0..=top).contains(&v);
        match p.kind {
            ProbeKind::Surface => {
                let (Some(x), Some(y)) = (p.x, p.y) else {
                    return Err(invalid(
                        f("x"),
                        "a surface probe in space is a vertical line at (x, y): give both",
                    ));
                };
                if !(inside(x, size.x) && inside(y, size.y)) {
                    return Err(invalid(f("x"), format!("({x}, {y}) lies outside the tank")));
                }
            }
            ProbeKind::Pressure => {
                let Some(&[x, y, z]) = p.at.as_deref() else {
                    return Err(invalid(
                        f("at"),
                        format!(
                            "a pressure probe in space needs its point as [x, y, z] in metres, \
                             got {:?}",
                            p.at
                        ),
                    ));
                };
                if !(inside(x, size.x) && inside(y, size.y) && inside(z, size.z)) {
                    return Err(invalid(
                        f("at"),
                        format!("[{x}, {y}, {z}] lies outside the tank"),
                    ));
                }
                if p.normal.is_some() {
                    return Err(invalid(
                        f("normal"),
                        "in space a transducer's face is the one its point lies on: leave normal \
                         out",
                    ));
                }
                if let Some(d) = p.diameter {
                    if !(d.is_finite() && d > 0.0) {
                        return Err(invalid(
                            f("diameter"),
                            format!("a transducer needs a diameter > 0 [m], got {d}"),
                        ));
                    }
                    if Box3Domain::of(s).face_normal(DVec3::new(x, y, z)).is_none() {
                        return Err(invalid(
                            f("at"),
                            format!(
                                "a transducer sits on a face: [{x}, {y}, {z}] lies on no face of \
                                 the tank or an obstacle"
                            ),
                        ));
                    }
                }
            }
            ProbeKind::Front => {
                if p.x.is_some() || p.at.is_some() {
                    return Err(invalid(
                        f("x"),
                        "a front probe in space runs along x at (y, z): give y and z",
                    ));
                }
                let y = p.y.unwrap_or(0.5 * size.y);
                let z = p.z.unwrap_or(0.5 * r.dx);
                if !(inside(y, size.y) && inside(z, size.z)) {
                    return Err(invalid(
                        f("y"),
                        format!("the line at y = {y}, z = {z} lies outside the tank"),
                    ));
                }
            }
            ProbeKind::Bubble | ProbeKind::Force | ProbeKind::Motion => {
                return only_plane(&f("kind"), &format!("a {:?} probe", p.kind));
            }
        }
    }
    super::validate_references(s)
}

/// About how many particles, fluid and tank walls, a run of case `s` makes.
fn estimated_particles(s: &CaseFile, wall_layers: usize) -> f64 {
    let dx = s.resolution.dx;
    let t = &s.tank;
    let depth = t.depth.unwrap_or_default();
    let layer = wall_layers as f64 * dx;
    let outer = (t.width + 2.0 * layer) * (depth + 2.0 * layer) * (t.height + layer);
    let water: f64 = s
        .fluid_blocks
        .iter()
        .map(|b| {
            let z = b.z.unwrap_or_default();
            (b.x[1] - b.x[0]) * (b.y[1] - b.y[0]) * (z[1] - z[0])
        })
        .sum();
    (outer - t.width * depth * t.height + water) / (dx * dx * dx)
}

/// The particles of a fitted lattice filling `b`: as many cells of about dx as fit along each
/// side (at least one), their centres, and the volume each stands for.
fn lattice_fitted(b: &Box3, dx: f64) -> (Vec<DVec3>, f64) {
    let span = b.hi - b.lo;
    let n = (span / dx).round().max(DVec3::ONE);
    let step = span / n;
    let (nx, ny, nz) = (n.x as usize, n.y as usize, n.z as usize);
    let mut pts = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let c = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5);
                pts.push(b.lo + c * step);
            }
        }
    }
    (pts, step.x * step.y * step.z)
}

/// The initial state of a case in space: water on the tank's lattice (centres at (k + 1/2) dx
/// from the corner at the origin, none nearer than dx/2 to a solid face) in each block at
/// hydrostatic density p = ρ0 g (z_top − z), at rest; wall particles `wall_layers` deep around the tank (floor, four sides, a roof if any)
/// and filling the fixed obstacles, each on a lattice fitted to its box.
fn build(case: &Case) -> Simulation<DVec3> {
    let s = &case.spec;
    let dx = case.dx();
    let eos = case.eos();
    let g = case.gravity();
    let rho0 = s.fluid.density;
    let domain = DVec3::domain(case);
    let mut fluid = Fluid::<DVec3> {
        mass: rho0 * dx * dx * dx,
        ..Fluid::default()
    };
    let first = |v: f64| (v / dx - 0.5 - 1e-9).ceil() as i64;
    for (k, b) in s.fluid_blocks.iter().enumerate() {
        let block = boxed(b);
        let earlier: Vec<Box3> = s.fluid_blocks[..k].iter().map(boxed).collect();
        let range = |a: usize| first(block.lo[a])..first(block.hi[a]);
        for kz in range(2) {
            for ky in range(1) {
                for kx in range(0) {
                    let p = (DVec3::new(kx as f64, ky as f64, kz as f64) + 0.5) * dx;
                    // Water keeps dx/2 from every face, as it does from the tank's corner
                    // faces on its lattice: nearer, the wall would blast it off at t = 0.
                    let clear = domain.penetration(p) == 0.0
                        && domain.clearance(p) >= 0.5 * dx * (1.0 - 1e-9);
                    if earlier.iter().any(|e| e.depth(p) >= 0.0) || !clear {
                        continue;
                    }
                    fluid.id.push(fluid.pos.len() as u32);
                    fluid.pos.push(p);
                    fluid.vel.push(DVec3::ZERO);
                    fluid.rho.push(eos.density(rho0 * g * (block.hi.z - p.z)));
                }
            }
        }
    }
    let t = &s.tank;
    let size = domain.size;
    let l = case.wall_layers() as f64 * dx;
    let top = if t.roof { size.z + l } else { size.z };
    let b = |lo: [f64; 3], hi: [f64; 3]| Box3 {
        lo: DVec3::from(lo),
        hi: DVec3::from(hi),
    };
    let mut boxes = vec![
        // The floor under everything, the walls across x over its whole depth, those across y
        // between them.
        b([-l, -l, -l], [size.x + l, size.y + l, 0.0]),
        b([-l, -l, 0.0], [0.0, size.y + l, top]),
        b([size.x, -l, 0.0], [size.x + l, size.y + l, top]),
        b([0.0, -l, 0.0], [size.x, 0.0, top]),
        b([0.0, size.y, 0.0], [size.x, size.y + l, top]),
    ];
    if t.roof {
        boxes.push(b([0.0, 0.0, size.z], [size.x, size.y, size.z + l]));
    }
    boxes.extend(domain.obstacles.iter().copied());
    let mut walls = Walls::<DVec3>::default();
    for w in &boxes {
        let (pts, volume) = lattice_fitted(w, dx);
        walls
            .mass
            .extend(std::iter::repeat_n(rho0 * volume, pts.len()));
        walls.pos.extend(pts);
    }
    let margin = DVec3::splat(l + 2.0 * case.h());
    let config = SolverConfig {
        effects: s.effects.clone(),
        eos,
        kernel: s.resolution.kernel,
        h: case.h(),
        c0: case.c0(),
        no_slip: t.walls == WallCondition::NoSlip,
        cfl: s.time.cfl,
        bounds: (-margin, size + margin),
        tank: [0.0, size.x, 0.0, size.z],
        roof: t.roof,
        dx,
        background_pressure: 0.0,
        loads_on_walls: false,
        obstacles: Vec::new(),
        faces: Vec::new(),
    };
    Simulation::new(fluid, walls, config)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The MARIN tank with its box: each sensor's face and the way it looks.
    #[test]
    fn a_point_on_a_face_finds_the_normal_into_the_water() {
        let domain = Box3Domain {
            size: DVec3::new(3.22, 1.0, 1.0),
            roof: false,
            obstacles: vec![Box3 {
                lo: DVec3::new(0.6635, 0.2985, 0.0),
                hi: DVec3::new(0.8245, 0.7015, 0.161),
            }],
        };
        for (p, n) in [
            (DVec3::new(0.8245, 0.5, 0.021), Some(DVec3::X)), // P1, the box's face to the water
            (DVec3::new(0.8035, 0.5, 0.161), Some(DVec3::Z)), // P5, its top
            (DVec3::new(0.6635, 0.5, 0.1), Some(-DVec3::X)),  // its back
            (DVec3::new(1.5, 0.5, 0.0), Some(DVec3::Z)),      // the floor
            (DVec3::new(3.22, 0.5, 0.3), Some(-DVec3::X)),    // the far wall
            (DVec3::new(1.5, 1.0, 0.3), Some(-DVec3::Y)),     // a side wall
            (DVec3::new(1.5, 0.5, 1.0), None),                // the open top
            (DVec3::new(1.5, 0.5, 0.3), None),                // in the water
            (DVec3::new(0.8245, 0.9, 0.05), None),            // the box's plane, off the box
        ] {
            assert_eq!(domain.face_normal(p), n, "{p}");
        }
    }
}
