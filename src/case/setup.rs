//! From a case to its initial particles and solver configuration.

use super::Case;
use super::bodies::{Shape, Solid, bed, segment_distance, solids};
use super::free_bodies::free_solids;
use super::schema::{ProbeKind, RectSpec, WallCondition};
use crate::sph::bodies::{Bodies, Body, Placement};
use crate::sph::effects::{Tait, TankMotion};
use crate::sph::{Fluid, Simulation, SolverConfig, Walls};
use glam::DVec2;

/// The solid geometry, for checks that a particle is where water may be.
#[derive(Clone, Debug)]
pub struct Domain {
    pub width: f64,
    pub height: f64,
    pub roof: bool,
    /// Obstacles, then plates, with their motions.
    pub solids: Vec<Solid>,
}

impl Domain {
    /// How deep `p` lies inside a solid (where it stands at time t; the free bodies where
    /// `free` places them, in their order) or outside the tank [m]; 0 where water may be.
    pub fn penetration(&self, p: DVec2, t: f64, free: &[Placement]) -> f64 {
        let mut depth = (-p.x).max(p.x - self.width).max(-p.y);
        if self.roof {
            depth = depth.max(p.y - self.height);
        }
        let mut free = free.iter();
        for o in &self.solids {
            let at = o.free.as_ref().and_then(|_| free.next().copied());
            depth = depth.max(o.depth(p, t, at));
        }
        depth.max(0.0)
    }

    /// Whether `p` lies in the water's space at time t: inside the tank walls (above the side
    /// walls too if the tank is open) and outside every solid (`free` as for
    /// [`Domain::penetration`]).
    pub fn contains(&self, p: DVec2, t: f64, free: &[Placement]) -> bool {
        self.penetration(p, t, free) == 0.0
    }

    /// Whether any solid moves by prescription (and so works on the water).
    pub fn moves(&self) -> bool {
        self.solids.iter().any(|s| s.motion.is_some())
    }

    /// The placements of the free bodies whose centres of mass are at `states` (centre, angle),
    /// in their order: what a snapshot keeps of them.
    pub fn free_placements(&self, states: &[(DVec2, f64)]) -> Vec<Placement> {
        self.solids
            .iter()
            .filter_map(|o| o.free.as_ref())
            .zip(states)
            .map(|(b, &(centre, angle))| {
                Placement::rigid(
                    b.rest_centre,
                    centre,
                    angle,
                    (DVec2::ZERO, 0.0),
                    (DVec2::ZERO, 0.0),
                )
            })
            .collect()
    }
}

impl Case {
    pub fn domain(&self) -> Domain {
        let t = &self.spec.tank;
        // Air particles are closed in by a lid, which is a roof to the water too.
        let lid = self.air_lid();
        Domain {
            width: t.width,
            height: lid.unwrap_or(t.height),
            roof: t.roof || lid.is_some(),
            solids: self.solids(),
        }
    }

    /// The obstacles, plates and free bodies, with their motions.
    pub fn solids(&self) -> Vec<Solid> {
        let s = &self.spec;
        let mut out = solids(&s.obstacles, &s.plates, &self.data, self.gravity());
        out.extend(
            free_solids(&s.bodies, &s.tank, self.dx())
                .expect("a validated case's bodies are valid"),
        );
        out.extend(bed(&s.tank));
        out
    }

    /// Where the lid closing the air particles in lies [m] (None without the `air` effect).
    pub fn air_lid(&self) -> Option<f64> {
        let height = self.spec.tank.height;
        self.spec.effects.air.as_ref().map(|a| a.lid(height))
    }

    /// The tank's horizontal motion X(t), if the case declares one.
    pub fn tank_motion(&self) -> Option<&TankMotion> {
        self.spec.effects.tank_motion.as_ref()
    }

    /// g [m/s²], 0 without gravity.
    pub fn gravity(&self) -> f64 {
        self.spec.effects.gravity.as_ref().map_or(0.0, |g| g.g)
    }

    /// The deepest initial water [m]: the highest top of the fluid blocks.
    pub fn water_depth(&self) -> f64 {
        // Up is y in the plane, z in space.
        let top = |b: &RectSpec| match b.z {
            Some(z) if self.spec.dimensions == 3 => z[1],
            _ => b.y[1],
        };
        self.spec.fluid_blocks.iter().map(top).fold(0.0, f64::max)
    }

    /// The case as its side view shows it: in space the (x, z) plane, the obstacles' extents
    /// along x and z; in the plane the case itself.
    pub fn side_view(&self) -> Domain {
        self.view_along(0, 2)
    }

    /// The case in space seen in the plane of the axes `across` and `up` (0: x, 1: y, 2: z):
    /// the tank's inner extents along them, the obstacles' extents along them. Seen from above
    /// (up = y) the tank is closed at the back as at the front, so it has a "roof". In the
    /// plane the case itself.
    pub fn view_along(&self, across: usize, up: usize) -> Domain {
        if self.spec.dimensions != 3 {
            return self.domain();
        }
        let t = &self.spec.tank;
        let size = [t.width, t.depth.unwrap_or_default(), t.height];
        let obstacles: Vec<_> = self
            .spec
            .obstacles
            .iter()
            .map(|o| {
                let extent = [o.x, o.y, o.z.unwrap_or_default()];
                super::schema::ObstacleSpec {
                    x: extent[across],
                    y: extent[up],
                    z: None,
                    ..o.clone()
                }
            })
            .collect();
        Domain {
            width: size[across],
            height: size[up],
            roof: t.roof || up != 2,
            solids: solids(&obstacles, &[], &self.data, self.gravity()),
        }
    }

    /// The equation of state of the declared pressure effect.
    pub fn eos(&self) -> Tait {
        self.spec
            .effects
            .equation_of_state(self.spec.fluid.density, self.c0())
            .expect("a validated case declares its equation of state (effects.pressure)")
    }

    /// Builds the initial state: fluid on a square lattice, at hydrostatic density, at rest.
    pub fn build(&self) -> Simulation {
        let s = &self.spec;
        let dx = self.dx();
        let eos = self.eos();
        let g = self.gravity();
        let mut fluid = Fluid {
            mass: s.fluid.density * dx * dx,
            ..Fluid::default()
        };
        let solids = self.solids();
        let air_weight = |top: f64| {
            s.effects.air.as_ref().map_or(0.0, |a| {
                a.density * g * (self.air_lid().unwrap_or(top) - top)
            })
        };
        let domain = self.domain();
        let blocks: Vec<Cells> = s.fluid_blocks.iter().map(|b| Cells::of(b, dx)).collect();
        for (k, (b, cells)) in s.fluid_blocks.iter().zip(&blocks).enumerate() {
            for (ij, p) in cells.points() {
                let earlier = blocks[..k].iter().any(|e| e.holds(ij));
                if earlier || too_close(&domain, p, dx) {
                    continue;
                }
                // Hydrostatic start, p = ρ0 g (y_top − y), so no pressure wave is launched at t = 0
                // (plus the weight of the air above, with air particles).
                let top = surface_above(p.x, b.y[1], &s.fluid_blocks, &domain, dx);
                let rho = eos.density(s.fluid.density * g * (top - p.y) + air_weight(top));
                fluid.id.push(fluid.pos.len() as u32);
                fluid.pos.push(p);
                fluid.vel.push(DVec2::ZERO);
                fluid.rho.push(rho);
            }
        }
        let walls = self.wall_particles(&solids);
        let air = s.effects.air.as_ref().map(|air| self.air_particles(air));
        let layers = self.wall_layers() as f64 * dx;
        let margin = DVec2::splat(layers + 2.0 * self.h());
        let config = SolverConfig {
            effects: s.effects.clone(),
            eos,
            kernel: s.resolution.kernel,
            h: self.h(),
            c0: self.c0(),
            no_slip: s.tank.walls == WallCondition::NoSlip,
            cfl: s.time.cfl,
            bounds: (-margin, DVec2::new(s.tank.width, s.tank.height) + margin),
            tank: [0.0, s.tank.width, 0.0, s.tank.height],
            roof: s.tank.roof,
            dx,
            background_pressure: s.effects.air.as_ref().map_or(0.0, |a| {
                a.background(s.fluid.density * g * self.water_depth())
            }),
            loads_on_walls: s
                .probes
                .iter()
                .any(|p| p.kind == ProbeKind::Force && p.body.is_none()),
            obstacles: solids
                .iter()
                .filter(|o| !o.is_body())
                .filter_map(|o| match o.shape {
                    Shape::Rect(r) => Some([r.x[0], r.x[1], r.y[0], r.y[1]]),
                    _ => None,
                })
                .collect(),
            faces: solids
                .iter()
                .filter(|o| !o.is_body())
                .filter_map(|o| match &o.shape {
                    Shape::Polygon(v) => Some(v),
                    _ => None,
                })
                .flat_map(|v| {
                    // Counter-clockwise corners: inside on each edge's left, water on its right.
                    (0..v.len())
                        .map(|k| (v[k], v[(k + 1) % v.len()]))
                        .filter(|&(a, b)| !on_tank(a, b, s.tank.width))
                        .map(|(a, b)| [a, b])
                })
                .collect(),
        };
        Simulation::two_phase(fluid, air, walls, config)
    }

    /// Air particles on the lattice of the water, filling the tank up to the lid wherever there
    /// is neither water nor a solid, at the air's hydrostatic density: the cells of the tank's
    /// lattice that no block of water holds, so that the phases neither overlap nor leave a gap
    /// whatever dx is.
    fn air_particles(&self, air: &crate::sph::effects::Air) -> Fluid {
        let s = &self.spec;
        let dx = self.dx();
        let g = self.gravity();
        let lid = self.air_lid().unwrap_or(s.tank.height);
        let gas = air.gas();
        let mut out = Fluid {
            mass: air.density * dx * dx,
            ..Fluid::default()
        };
        let room = RectSpec {
            x: [0.0, s.tank.width],
            y: [0.0, lid],
            z: None,
        };
        let domain = self.domain();
        let water: Vec<Cells> = s.fluid_blocks.iter().map(|b| Cells::of(b, dx)).collect();
        for (ij, p) in Cells::of(&room, dx).points() {
            if water.iter().any(|b| b.holds(ij)) || too_close(&domain, p, dx) {
                continue;
            }
            out.id.push(out.pos.len() as u32);
            out.pos.push(p);
            out.vel.push(DVec2::ZERO);
            out.rho.push(gas.density(air.density * g * (lid - p.y)));
        }
        out
    }

    /// Tank walls (floor, sides, roof if any) and obstacles that stand still as fixed particles,
    /// `wall_layers` deep; then moving obstacles and plates, each as a body.
    fn wall_particles(&self, solids: &[Solid]) -> Walls {
        let s = &self.spec;
        let dx = self.dx();
        let depth = self.wall_layers() as f64 * dx;
        let (w, h) = (s.tank.width, s.tank.height);
        let top = if s.tank.roof { h + depth } else { h };
        let mut fixed = vec![
            // Floor, with the corners.
            RectSpec {
                x: [-depth, w + depth],
                y: [-depth, 0.0],
                z: None,
            },
            // Left and right walls.
            RectSpec {
                x: [-depth, 0.0],
                y: [0.0, top],
                z: None,
            },
            RectSpec {
                x: [w, w + depth],
                y: [0.0, top],
                z: None,
            },
        ];
        if s.tank.roof {
            fixed.push(RectSpec {
                x: [0.0, w],
                y: [h, h + depth],
                z: None,
            });
        }
        // Air particles are closed in by a lid (the roof, where it is the lid).
        if let Some(air) = &s.effects.air {
            let lid = air.lid(h);
            if !(s.tank.roof && lid == h) {
                // Below the top of the side walls the lid spans the tank; at their top it also
                // covers the walls' corners, as a roof's side walls do.
                let x = if lid < h {
                    [0.0, w]
                } else {
                    [-depth, w + depth]
                };
                fixed.push(RectSpec {
                    x,
                    y: [lid, lid + depth],
                    z: None,
                });
            }
        }
        let is_body = Solid::is_body;
        for o in solids.iter().filter(|o| !is_body(o)) {
            if let Shape::Rect(r) = o.shape {
                fixed.push(r);
            }
        }
        let mut walls = Walls::default();
        for r in &fixed {
            let (pts, area) = lattice_fitted(r, dx);
            walls
                .mass
                .extend(std::iter::repeat_n(s.fluid.density * area, pts.len()));
            walls.pos.extend(pts);
        }
        for o in solids.iter().filter(|o| !is_body(o)) {
            if let Shape::Polygon(v) = &o.shape {
                let (pts, areas) = polygon_shell(v, dx, self.wall_layers(), (w, h));
                walls.mass.extend(areas.iter().map(|a| s.fluid.density * a));
                walls.pos.extend(pts);
            }
        }
        let mut bodies = Bodies {
            first: walls.len(),
            ..Bodies::default()
        };
        for o in solids.iter().filter(|o| is_body(o)) {
            let start = walls.len();
            let (pts, area, sides) = match &o.shape {
                Shape::Rect(r) => {
                    let (pts, area) = lattice_fitted(r, dx);
                    let n = pts.len();
                    (pts, area, vec![0; n])
                }
                Shape::Plate(p) => plate_faces(p, dx, self.wall_layers()),
                Shape::Circle { centre, radius } => {
                    let (pts, areas) = disc(*centre, *radius, dx);
                    let n = pts.len();
                    walls.mass.extend(areas.iter().map(|a| s.fluid.density * a));
                    (pts, f64::NAN, vec![0; n])
                }
                Shape::Polygon(_) => {
                    let pts = polygon_fill(&o.shape, dx);
                    let n = pts.len();
                    (pts, dx * dx, vec![0; n])
                }
            };
            // A disc's rings each have their own area (set above).
            if !area.is_nan() {
                walls
                    .mass
                    .extend(std::iter::repeat_n(s.fluid.density * area, pts.len()));
            }
            walls.pos.extend(&pts);
            bodies.rest.extend(pts);
            bodies.side.extend(sides);
            bodies.list.push(Body {
                range: start..walls.len(),
                motion: o.motion.clone(),
                free: o.free.clone(),
                plate: match o.shape {
                    Shape::Plate(p) => Some(p),
                    _ => None,
                },
            });
        }
        walls.bodies = bodies;
        walls
    }
}

/// The wall particles of a thin plate: for each face, `layers` rows parallel to the plate
/// starting dx/2 inside that face and reaching through the plate and beyond (however thin it is,
/// the kernel sees a full wall), each row acting only on the water on its face's side. Returns
/// the points, the area each stands for, and their sides (+1: the side the normal points to).
fn plate_faces(
    p: &crate::sph::bodies::Plate,
    dx: f64,
    layers: usize,
) -> (Vec<DVec2>, f64, Vec<i8>) {
    let length = (p.to - p.from).length();
    let along = (length / dx).round().max(1.0) as usize;
    let step = length / along as f64;
    let u = (p.to - p.from) / length;
    let n = p.normal();
    let mut pts = Vec::new();
    let mut sides = Vec::new();
    for side in [1i8, -1] {
        for k in 0..layers {
            let offset = f64::from(side) * (0.5 * p.thickness - (k as f64 + 0.5) * dx);
            for i in 0..along {
                pts.push(p.from + (i as f64 + 0.5) * step * u + offset * n);
                sides.push(side);
            }
        }
    }
    (pts, step * dx, sides)
}

/// The cells of the tank's lattice (spacing dx, from the tank's corner at the origin, so that the
/// floor and the left wall lie dx/2 from the first particles) whose centres lie in a rectangle:
/// columns `i` and rows `j` of the lattice. Every fluid block and the air take their particles
/// from this one lattice, so that where two blocks meet, or the water meets the air, the
/// particles keep dx apart whatever dx is: a block filled from its own corner with a rounded
/// number of cells overlapped the next one by up to dx/2 where dx did not divide it (0.7 dx
/// apart at the diving bell's y = 0.1 m with dx = 7.3 mm), or left a gap of 2 dx to the air.
#[derive(Clone, Debug)]
struct Cells {
    i: std::ops::Range<i64>,
    j: std::ops::Range<i64>,
    /// Per axis, where the numbering starts and at which cell: (the block's corner, its first
    /// cell) where the corner lies on the lattice, else (0, 0), the tank's corner.
    x: (f64, i64),
    y: (f64, i64),
    dx: f64,
}

impl Cells {
    fn of(r: &RectSpec, dx: f64) -> Self {
        // Cells whose centre (k + 1/2) dx lies in [lo, hi): a centre on an edge belongs to the
        // block above or to the right of it, whichever block asks.
        let first = |x: f64| (x / dx - 0.5 - 1e-9).ceil() as i64;
        let (i, j) = (first(r.x[0])..first(r.x[1]), first(r.y[0])..first(r.y[1]));
        // A corner on the lattice (as in every block of a dx that divides it) counts from the
        // corner itself, as each block's own lattice did before: the same points to the bit.
        let origin = |lo: f64, k: i64| {
            if (k as f64 * dx - lo).abs() <= 1e-9 * dx {
                (lo, k)
            } else {
                (0.0, 0)
            }
        };
        Self {
            x: origin(r.x[0], i.start),
            y: origin(r.y[0], j.start),
            i,
            j,
            dx,
        }
    }

    fn holds(&self, (i, j): (i64, i64)) -> bool {
        self.i.contains(&i) && self.j.contains(&j)
    }

    /// The cells and their centres, row by row.
    fn points(&self) -> impl Iterator<Item = ((i64, i64), DVec2)> + '_ {
        let at = |(lo, k0): (f64, i64), k: i64| lo + ((k - k0) as f64 + 0.5) * self.dx;
        self.j.clone().flat_map(move |j| {
            self.i
                .clone()
                .map(move |i| ((i, j), DVec2::new(at(self.x, i), at(self.y, j))))
        })
    }
}

/// The free surface over the water column at `x` whose block ends at `top` [m]. The column goes
/// on up through a block that starts where it ends and through a solid into the water on top of
/// it: the water under a submerged block carries the weight of the water above, so that it does
/// not start under-pressured (by 12% on the Archimedes test's block, which then took 1 s to
/// settle). It stops at air: the water under a floating body or a trapped bubble keeps its own top.
fn surface_above(x: f64, top: f64, blocks: &[RectSpec], domain: &Domain, dx: f64) -> f64 {
    let solid = |y: f64| {
        let q = DVec2::new(x, y);
        domain.solids.iter().any(|o| o.depth(q, 0.0, None) > 0.0)
    };
    let step = 0.25 * dx;
    let mut top = top;
    loop {
        let mut y = top;
        while solid(y + step) && y < domain.height {
            y += step;
        }
        let next = blocks
            .iter()
            .find(|b| b.x[0] < x && x < b.x[1] && b.y[0] <= y + dx && b.y[1] > top);
        match next {
            Some(b) => top = b.y[1],
            None => return top,
        }
    }
}

/// Whether a lattice point cannot hold a particle: inside a solid, or in a corner cell, one whose
/// centre lies within dx/2 of a face across x and one across y (tank walls, the lid, fixed
/// obstacles; plates, which are not rectangles, count as neither), as where dx divides
/// neither the tank's width nor the lid's height. Near one flat face the wall pushes a particle
/// off at any distance below dx/2 (the sum over its wall particles outweighs the missing fluid
/// neighbours: Adami et al. 2012's walls are fitted to the face). In a corner the two walls'
/// particles are fitted each to its own length and stand askew around the cell, and the sum does
/// not: with dx = 7.07 mm the diving bell's air particle 0.005 dx under the lid and 0.08 dx from
/// the right wall was pushed out through the corner at 5.6 m/s within 0.5 ms. Leaving out one
/// particle per corner costs little volume; leaving out a whole row along a face would not (the
/// two-phase background pressure p_b would expand into the gap and release p_b ΔV of energy,
/// Colagrossi & Landrini 2003), and keeping it is the lattice's own share of the domain.
fn too_close(domain: &Domain, p: DVec2, dx: f64) -> bool {
    if domain.solids.iter().any(|o| o.depth(p, 0.0, None) > 0.0) {
        return true;
    }
    let half = 0.5 * dx * (1.0 - 1e-9);
    // A fixed polygon's faces are not on the lattice: water keeps dx/2 from them, as from the
    // tank's (its wall particles start dx/2 inside them).
    for o in domain.solids.iter().filter(|o| !o.is_body()) {
        if let Shape::Polygon(v) = &o.shape {
            let near = (0..v.len()).any(|k| {
                let (a, b) = (v[k], v[(k + 1) % v.len()]);
                !on_tank(a, b, domain.width) && segment_distance(p, a, b) < half
            });
            if near {
                return true;
            }
        }
    }
    // Faces across x and across y within dx/2: a corner needs one of each. A face of a solid
    // counts only beside it (not beyond its ends), so that two solids that meet in one flat face
    // (the bell's side walls under its lid) make no corner.
    let mut across_x = p.x < half || domain.width - p.x < half;
    let mut across_y = p.y < half || (domain.roof && domain.height - p.y < half);
    for o in &domain.solids {
        if let Shape::Rect(r) = o.shape {
            let out_x = (r.x[0] - p.x).max(p.x - r.x[1]);
            let out_y = (r.y[0] - p.y).max(p.y - r.y[1]);
            across_x |= (0.0..half).contains(&out_x) && out_y <= 0.0;
            across_y |= (0.0..half).contains(&out_y) && out_x <= 0.0;
        }
    }
    across_x && across_y
}

/// Whether the edge a → b lies on the tank's floor or side walls (x = 0, x = `width`).
fn on_tank(a: DVec2, b: DVec2, width: f64) -> bool {
    (a.y == 0.0 && b.y == 0.0) || (a.x == 0.0 && b.x == 0.0) || (a.x == width && b.x == width)
}

/// The wall particles of a fixed polygon (corners counter-clockwise) in the tank of `width` and
/// `height`: under each edge that faces the water, `layers` rows parallel to it, (k + 1/2) dx
/// deep, as the tank's walls stand to their faces, so that the water sees a straight wall
/// whatever the edge's slope. Edges on the tank's floor and side walls get none (the tank's
/// walls are there), and a point is kept only inside the polygon and the tank and under the
/// water-facing edge nearest to it, so that rows do not pile up where two such edges meet (where
/// one meets the floor at an acute angle, as a beach does, its rows fill the wedge down to the
/// floor: the water above the wedge's thin end needs a full wall under it). Returns the points
/// and the area each stands for.
fn polygon_shell(
    corners: &[DVec2],
    dx: f64,
    layers: usize,
    (width, height): (f64, f64),
) -> (Vec<DVec2>, Vec<f64>) {
    let edges: Vec<(DVec2, DVec2)> = (0..corners.len())
        .map(|k| (corners[k], corners[(k + 1) % corners.len()]))
        .collect();
    let distance = |p: DVec2, (a, b): (DVec2, DVec2)| segment_distance(p, a, b);
    let shape = Shape::Polygon(corners.to_vec());
    let (mut pts, mut areas) = (Vec::new(), Vec::new());
    for (e, &(a, b)) in edges.iter().enumerate() {
        if on_tank(a, b, width) {
            continue;
        }
        let length = (b - a).length();
        let along = (length / dx).round().max(1.0) as usize;
        let step = length / along as f64;
        let u = (b - a) / length;
        let inward = u.perp();
        for k in 0..layers {
            for i in 0..along {
                let p = a + (i as f64 + 0.5) * step * u + (k as f64 + 0.5) * dx * inward;
                let mine = distance(p, (a, b));
                let nearest = edges.iter().enumerate().all(|(f, &(c, d))| {
                    f == e || on_tank(c, d, width) || distance(p, (c, d)) > mine - 1e-9 * dx
                });
                let in_tank = p.x > 0.0 && p.x < width && p.y > 0.0 && p.y < height;
                if nearest && in_tank && shape.depth(p) > 0.0 {
                    pts.push(p);
                    areas.push(step * dx);
                }
            }
        }
    }
    (pts, areas)
}

/// A disc filled with rings of particles, dx apart from dx/2 inside its rim inwards, each ring
/// with as many particles as fit dx apart along it; returns the points and the area of the ring
/// each one stands for (the rings' areas sum to π R²).
fn disc(centre: DVec2, radius: f64, dx: f64) -> (Vec<DVec2>, Vec<f64>) {
    let rings = (radius / dx).round().max(1.0) as usize;
    let step = radius / rings as f64;
    let (mut pts, mut areas) = (Vec::new(), Vec::new());
    for k in 0..rings {
        let (outer, inner) = (radius - k as f64 * step, radius - (k + 1) as f64 * step);
        let r = 0.5 * (outer + inner);
        let n = ((std::f64::consts::TAU * r / step).round() as usize).max(1);
        let area = std::f64::consts::PI * (outer * outer - inner * inner) / n as f64;
        for j in 0..n {
            // Alternate rings are turned by half a spacing, as bricks are laid.
            let phi = (j as f64 + 0.5 * (k % 2) as f64) * std::f64::consts::TAU / n as f64;
            pts.push(if n == 1 {
                centre
            } else {
                centre + r * DVec2::from_angle(phi)
            });
            areas.push(area);
        }
    }
    (pts, areas)
}

/// A polygon filled from a lattice of spacing dx over its bounding box: the points inside it.
fn polygon_fill(shape: &Shape, dx: f64) -> Vec<DVec2> {
    let (lo, hi) = shape.bounds();
    let (nx, ny) = (
        ((hi.x - lo.x) / dx).ceil() as usize,
        ((hi.y - lo.y) / dx).ceil() as usize,
    );
    (0..ny)
        .flat_map(|j| (0..nx).map(move |i| lo + dx * DVec2::new(i as f64 + 0.5, j as f64 + 0.5)))
        .filter(|&p| shape.depth(p) > 0.0)
        .collect()
}

/// A lattice that exactly fills the rectangle with spacings as close to dx as possible; returns
/// the points and the area each one stands for.
fn lattice_fitted(r: &RectSpec, dx: f64) -> (Vec<DVec2>, f64) {
    let (nx, ny) = cells(r, dx);
    let (sx, sy) = ((r.x[1] - r.x[0]) / nx as f64, (r.y[1] - r.y[0]) / ny as f64);
    (grid(r, (nx, ny), (sx, sy)), sx * sy)
}

/// How many cells of about dx fit along each side of the rectangle (at least one).
fn cells(r: &RectSpec, dx: f64) -> (usize, usize) {
    let n = |len: f64| (len / dx).round().max(1.0) as usize;
    (n(r.x[1] - r.x[0]), n(r.y[1] - r.y[0]))
}

/// The centres of an nx × ny grid of cells of size sx × sy from the rectangle's lower-left
/// corner, row by row.
fn grid(r: &RectSpec, (nx, ny): (usize, usize), (sx, sy): (f64, f64)) -> Vec<DVec2> {
    (0..ny)
        .flat_map(|j| {
            (0..nx).map(move |i| {
                DVec2::new(
                    r.x[0] + (i as f64 + 0.5) * sx,
                    r.y[0] + (j as f64 + 0.5) * sy,
                )
            })
        })
        .collect()
}
