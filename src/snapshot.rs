//! Copies of the simulation state for readers that must not hold the solver: the terminal UI,
//! the renderer, file writers. A snapshot is taken in one cheap copy and read at leisure.

use crate::case::Case;
use crate::case::setup::Domain;
use crate::probes::Probing;
use crate::sph::Simulation;
use crate::util::grid::ScalarGrid;
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// What does not change during a run: the geometry and the wall particles.
#[derive(Clone, Debug)]
pub struct Scene {
    pub case_name: String,
    pub dx: f64,
    pub h: f64,
    pub rho0: f64,
    pub domain: Domain,
    /// Height of the tank shown in pictures [m]; see [`view_height`].
    pub view_height: f64,
    /// Wall layers' thickness [m], to draw walls as solid bands around the tank.
    pub wall_thickness: f64,
    /// The wall particles that stand still (those of moving bodies are in each [`Snapshot`]).
    pub wall_pos: Vec<DVec2>,
    /// A run in space: the plane it is seen in (None in the plane).
    pub space: Option<SpaceView>,
    /// A run in space: each of `wall_pos`'s depth behind the picture [m], as
    /// [`Snapshot::depth`] (empty in the plane).
    pub wall_depth: Vec<f64>,
}

impl Scene {
    pub fn new(case: &Case, sim: &Simulation) -> Self {
        Self {
            case_name: case.name().to_string(),
            dx: case.dx(),
            h: case.h(),
            rho0: case.spec.fluid.density,
            domain: case.domain(),
            view_height: view_height(case),
            wall_thickness: case.wall_layers() as f64 * case.dx(),
            wall_pos: walls_that_move(sim, false),
            space: None,
            wall_depth: Vec::new(),
        }
    }

    /// A run in space seen in `plane`: the tank's extents across and up, the walls that do not
    /// stand across the line of sight (those beyond the tank along the depth axis, which would
    /// hide the water), projected, each with its depth.
    pub fn in_space(case: &Case, sim: &Simulation<DVec3>, plane: Plane) -> Self {
        let t = &case.spec.tank;
        let size = [t.width, t.depth.unwrap_or_default(), t.height];
        let [a, u, d] = plane.axes();
        let view = SpaceView {
            plane,
            extent: size[d],
        };
        let walls: Vec<&DVec3> = sim
            .walls
            .pos
            .iter()
            .filter(|p| (0.0..=size[d]).contains(&p[d]))
            .collect();
        Self {
            case_name: case.name().to_string(),
            dx: case.dx(),
            h: case.h(),
            rho0: case.spec.fluid.density,
            domain: case.view_along(a, u),
            // From the side and the end as high as a picture of the plane shows; from above the
            // whole depth across.
            view_height: if u == 2 { view_height(case) } else { size[u] },
            wall_thickness: case.wall_layers() as f64 * case.dx(),
            wall_pos: walls.iter().map(|p| DVec2::new(p[a], p[u])).collect(),
            space: Some(view),
            wall_depth: walls.iter().map(|p| view.depth(p[d])).collect(),
        }
    }
}

/// The plane a run in space is seen in. Each is seen from the side a right-handed picture
/// needs (the axis across to the right, the one up upwards), and the depth of a particle is how
/// far it lies behind the tank's face on that side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Plane {
    /// x across, z up, seen from the face y = 0: depth y.
    #[default]
    Side,
    /// y across, z up, seen from the end x = width: depth width − x.
    End,
    /// x across, y up, seen from above: depth height − z.
    Top,
}

impl Plane {
    pub const ALL: [Plane; 3] = [Plane::Side, Plane::End, Plane::Top];

    /// The next one in [`Plane::ALL`], round.
    pub fn next(self) -> Self {
        match self {
            Plane::Side => Plane::End,
            Plane::End => Plane::Top,
            Plane::Top => Plane::Side,
        }
    }

    /// The axes (0: x, 1: y, 2: z) across, up and along the line of sight.
    pub fn axes(self) -> [usize; 3] {
        match self {
            Plane::Side => [0, 2, 1],
            Plane::End => [1, 2, 0],
            Plane::Top => [0, 1, 2],
        }
    }

    /// "side", "end" or "top".
    pub fn name(self) -> &'static str {
        match self {
            Plane::Side => "side",
            Plane::End => "end",
            Plane::Top => "top",
        }
    }
}

/// The names of the axes of space, by index.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// How a [`Scene`] of a run in space is seen: its plane, and the tank's inner extent along the
/// line of sight [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpaceView {
    pub plane: Plane,
    pub extent: f64,
}

impl SpaceView {
    /// The depth behind the picture of the point at `coordinate` along the line of sight (y,
    /// x or z); also the other way round, the coordinate of a depth.
    pub fn depth(&self, coordinate: f64) -> f64 {
        match self.plane {
            Plane::Side => coordinate,
            Plane::End | Plane::Top => self.extent - coordinate,
        }
    }
}

/// How a run is pictured in its dimension: the plane as it is; space from the side, its
/// particles projected on the (x, z) plane, each with its depth y for shading, and the walls
/// that stand across the view (the front and back ones) left out, which would hide the water.
pub trait Seen: Probing {
    fn scene(case: &Case, sim: &Simulation<Self>) -> Scene;
    fn take(scene: &Arc<Scene>, sim: &Simulation<Self>) -> Snapshot;
    /// The snapshot with the fluid fraction that draws the free surface (in the plane only,
    /// for now: a side view of space is drawn as particles).
    fn with_surface(snap: Snapshot, sim: &Simulation<Self>) -> Snapshot;
}

impl Seen for DVec2 {
    fn scene(case: &Case, sim: &Simulation) -> Scene {
        Scene::new(case, sim)
    }
    fn take(scene: &Arc<Scene>, sim: &Simulation) -> Snapshot {
        Snapshot::take(scene, sim)
    }
    fn with_surface(snap: Snapshot, sim: &Simulation) -> Snapshot {
        snap.with_surface(sim)
    }
}

impl Seen for DVec3 {
    fn scene(case: &Case, sim: &Simulation<DVec3>) -> Scene {
        Scene::in_space(case, sim, Plane::Side)
    }
    /// In the scene's plane ([`Scene::in_space`]; from the side if it has none).
    fn take(scene: &Arc<Scene>, sim: &Simulation<DVec3>) -> Snapshot {
        let f = &sim.fluid;
        let view = scene.space.unwrap_or(SpaceView {
            plane: Plane::Side,
            extent: 0.0,
        });
        let [a, u, d] = view.plane.axes();
        let plane = |v: &DVec3| DVec2::new(v[a], v[u]);
        Snapshot {
            scene: Arc::clone(scene),
            t: sim.t,
            steps: sim.steps,
            dt: sim.dt,
            pos: f.pos.iter().map(plane).collect(),
            vel: f.vel.iter().map(plane).collect(),
            pressure: sim.pressures(),
            density: f.rho.clone(),
            max_density_error: sim.stats.max_density_error,
            moving_walls: Vec::new(),
            fraction: None,
            trapped_air: Vec::new(),
            bubbles: Vec::new(),
            air: Vec::new(),
            free_bodies: Vec::new(),
            depth: f.pos.iter().map(|p| view.depth(p[d])).collect(),
        }
    }
    fn with_surface(snap: Snapshot, _: &Simulation<DVec3>) -> Snapshot {
        snap
    }
}

/// The wall particles that never move (`moving` false), or those of the moving bodies where
/// they are now (`moving` true).
fn walls_that_move(sim: &Simulation, moving: bool) -> Vec<DVec2> {
    let w = &sim.walls;
    let mut is_moving = vec![false; w.len()];
    for b in w.bodies.list.iter().filter(|b| b.moves()) {
        is_moving[b.range.clone()].fill(true);
    }
    w.pos
        .iter()
        .zip(&is_moving)
        .filter(|(_, m)| **m == moving)
        .map(|(p, _)| *p)
        .collect()
}

/// A roofed tank is shown whole, a tank with air particles up to their lid. An open one is shown up to twice its initial water depth (or
/// its top, if lower), so that walls built tall to keep the splash in do not squeeze the water
/// into a strip at the bottom of every picture; spray above that is cropped.
pub fn view_height(case: &Case) -> f64 {
    // Air particles are closed in by a lid: the tank is shown up to it.
    if let Some(lid) = case.air_lid() {
        return lid;
    }
    let tank = &case.spec.tank;
    if tank.roof {
        return tank.height;
    }
    tank.height.min(2.0 * case.water_depth())
}

/// First bytes of [`Snapshot::to_bytes`], with the format's version.
/// 2: and the trapped air. 3: and the air particles. 4: and the free bodies.
/// 5: and the particles' depths (a run in space).
const MAGIC: &[u8] = b"sphlab snapshot 5\n";

/// The fluid at one instant, in the tank's frame, in SI units.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub scene: Arc<Scene>,
    pub t: f64,
    pub steps: u64,
    pub dt: f64,
    pub pos: Vec<DVec2>,
    pub vel: Vec<DVec2>,
    pub pressure: Vec<f64>,
    pub density: Vec<f64>,
    /// max |ρ/ρ0 − 1| seen so far in the run.
    pub max_density_error: f64,
    /// The wall particles of moving bodies, where they are at t (empty if nothing moves).
    pub moving_walls: Vec<DVec2>,
    /// The probes' fluid fraction over the view ([`Snapshot::with_surface`]), whose 0.5
    /// iso-line pictures draw as the free surface; None unless asked for.
    pub fraction: Option<Arc<ScalarGrid>>,
    /// Air the water has trapped (`entrapped_air`): its cells as runs [x0, x1, y0, y1], and
    /// each cavity's centre with its gauge pressure [Pa].
    pub trapped_air: Vec<[f64; 4]>,
    pub bubbles: Vec<(DVec2, f64)>,
    /// The air particles (`air`), where they are at t.
    pub air: Vec<DVec2>,
    /// The free bodies' centres of mass and angles at t, in their order.
    pub free_bodies: Vec<(DVec2, f64)>,
    /// A run in space, seen from the side: each particle's depth y behind the (x, z) plane of
    /// its position [m], for shading (empty in the plane).
    pub depth: Vec<f64>,
}

impl Snapshot {
    pub fn take(scene: &Arc<Scene>, sim: &Simulation) -> Self {
        Self {
            scene: Arc::clone(scene),
            t: sim.t,
            steps: sim.steps,
            dt: sim.dt,
            pos: sim.fluid.pos.clone(),
            vel: sim.fluid.vel.clone(),
            pressure: sim.pressures(),
            density: sim.fluid.rho.clone(),
            max_density_error: sim.stats.max_density_error,
            moving_walls: if sim.walls.bodies.any_moving() {
                walls_that_move(sim, true)
            } else {
                Vec::new()
            },
            fraction: None,
            trapped_air: sim.trapped_air().map_or_else(Vec::new, |a| a.runs()),
            bubbles: sim.trapped_air().map_or_else(Vec::new, |a| {
                a.bubbles().iter().map(|b| (b.centre, b.pressure)).collect()
            }),
            air: sim.air_phase().map_or_else(Vec::new, |a| a.gas.pos.clone()),
            free_bodies: sim
                .walls
                .bodies
                .free()
                .map(|b| (b.state.centre, b.state.angle))
                .collect(),
            depth: Vec::new(),
        }
    }

    /// Where the free bodies are, for [`crate::case::setup::Domain`]'s tests and outlines.
    pub fn free_placements(&self) -> Vec<crate::sph::bodies::Placement> {
        self.scene.domain.free_placements(&self.free_bodies)
    }

    /// The snapshot with the fluid fraction sampled over the tank's view at dx/2, from the
    /// state it was taken from.
    pub fn with_surface(mut self, sim: &Simulation) -> Self {
        let s = &self.scene;
        let area = [0.0, s.domain.width, 0.0, s.view_height];
        self.fraction = Some(Arc::new(crate::probes::fraction_grid(
            sim,
            area,
            0.5 * s.dx,
        )));
        self
    }

    /// The free surface: the fraction's 0.5 iso-line (empty without [`Snapshot::with_surface`]).
    pub fn surface(&self) -> Vec<crate::util::grid::Segment> {
        self.fraction
            .as_ref()
            .map_or_else(Vec::new, |f| f.iso_segments(0.5))
    }

    /// The snapshot as bytes, every number bit for bit, for [`Snapshot::from_bytes`].
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        let mut put = |v: f64| out.extend_from_slice(&v.to_le_bytes());
        put(self.t);
        put(self.steps as f64);
        put(self.dt);
        put(self.max_density_error);
        let points = |put: &mut dyn FnMut(f64), ps: &[DVec2]| {
            put(ps.len() as f64);
            ps.iter().for_each(|p| {
                put(p.x);
                put(p.y)
            });
        };
        let values = |put: &mut dyn FnMut(f64), vs: &[f64]| {
            put(vs.len() as f64);
            vs.iter().for_each(|&v| put(v));
        };
        points(&mut put, &self.pos);
        points(&mut put, &self.vel);
        values(&mut put, &self.pressure);
        values(&mut put, &self.density);
        points(&mut put, &self.moving_walls);
        match &self.fraction {
            None => put(0.0),
            Some(g) => {
                put(1.0);
                [g.x0, g.y0, g.spacing, g.nx as f64, g.ny as f64]
                    .into_iter()
                    .for_each(&mut put);
                values(&mut put, &g.values);
            }
        }
        let corners: Vec<f64> = self.trapped_air.iter().flatten().copied().collect();
        values(&mut put, &corners);
        let centres: Vec<DVec2> = self.bubbles.iter().map(|b| b.0).collect();
        let pressures: Vec<f64> = self.bubbles.iter().map(|b| b.1).collect();
        points(&mut put, &centres);
        values(&mut put, &pressures);
        points(&mut put, &self.air);
        let centres: Vec<DVec2> = self.free_bodies.iter().map(|b| b.0).collect();
        let angles: Vec<f64> = self.free_bodies.iter().map(|b| b.1).collect();
        points(&mut put, &centres);
        values(&mut put, &angles);
        values(&mut put, &self.depth);
        out
    }

    /// Reads [`Snapshot::to_bytes`]'s output back, in `scene`; None if the bytes are not a
    /// whole snapshot.
    pub fn from_bytes(scene: &Arc<Scene>, bytes: &[u8]) -> Option<Self> {
        let body = bytes.strip_prefix(MAGIC)?;
        if body.len() % 8 != 0 {
            return None;
        }
        let mut r = Words(body.chunks_exact(8));
        let (t, steps, dt, max_density_error) = (r.next()?, r.next()?, r.next()?, r.next()?);
        let pos = r.points()?;
        let vel = r.points()?;
        let pressure = r.values()?;
        let density = r.values()?;
        let moving_walls = r.points()?;
        let fraction = match r.next()? {
            0.0 => None,
            1.0 => {
                let (x0, y0, spacing) = (r.next()?, r.next()?, r.next()?);
                let (nx, ny) = (r.count()?, r.count()?);
                let values = r.values()?;
                if nx.checked_mul(ny) != Some(values.len()) {
                    return None;
                }
                Some(Arc::new(ScalarGrid {
                    x0,
                    y0,
                    spacing,
                    nx,
                    ny,
                    values,
                }))
            }
            _ => return None,
        };
        let corners = r.values()?;
        let (centres, pressures) = (r.points()?, r.values()?);
        let air = r.points()?;
        let (body_centres, body_angles) = (r.points()?, r.values()?);
        let depth = r.values()?;
        let n = pos.len();
        if r.next().is_some()
            || !(depth.is_empty() || depth.len() == n)
            || body_centres.len() != body_angles.len()
            || vel.len() != n
            || pressure.len() != n
            || density.len() != n
            || corners.len() % 4 != 0
            || centres.len() != pressures.len()
        {
            return None;
        }
        let trapped_air = corners
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        let bubbles = centres.into_iter().zip(pressures).collect();
        Some(Self {
            scene: Arc::clone(scene),
            t,
            steps: steps as u64,
            dt,
            pos,
            vel,
            pressure,
            density,
            max_density_error,
            moving_walls,
            fraction,
            trapped_air,
            bubbles,
            air,
            free_bodies: body_centres.into_iter().zip(body_angles).collect(),
            depth,
        })
    }

    /// Every wall particle at this instant: those that stand still, then the moving ones.
    pub fn walls(&self) -> impl Iterator<Item = &DVec2> {
        self.scene.wall_pos.iter().chain(&self.moving_walls)
    }

    /// A run in space: the particles and walls whose depth lies in `depths` (a slice through
    /// the tank), in a scene of their own; in the plane, or without depths, a copy.
    pub fn slab(&self, depths: std::ops::RangeInclusive<f64>) -> Self {
        if self.depth.is_empty() {
            return self.clone();
        }
        let keep: Vec<bool> = self.depth.iter().map(|d| depths.contains(d)).collect();
        fn kept<T: Clone>(v: &[T], keep: &[bool]) -> Vec<T> {
            v.iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| x.clone())
                .collect()
        }
        let sc = &self.scene;
        let walls: Vec<bool> = sc.wall_depth.iter().map(|d| depths.contains(d)).collect();
        let scene = Scene {
            case_name: sc.case_name.clone(),
            dx: sc.dx,
            h: sc.h,
            rho0: sc.rho0,
            domain: sc.domain.clone(),
            view_height: sc.view_height,
            wall_thickness: sc.wall_thickness,
            wall_pos: kept(&sc.wall_pos, &walls),
            space: sc.space,
            wall_depth: kept(&sc.wall_depth, &walls),
        };
        Self {
            scene: Arc::new(scene),
            t: self.t,
            steps: self.steps,
            dt: self.dt,
            pos: kept(&self.pos, &keep),
            vel: kept(&self.vel, &keep),
            pressure: kept(&self.pressure, &keep),
            density: kept(&self.density, &keep),
            max_density_error: self.max_density_error,
            moving_walls: self.moving_walls.clone(),
            fraction: self.fraction.clone(),
            trapped_air: self.trapped_air.clone(),
            bubbles: self.bubbles.clone(),
            air: self.air.clone(),
            free_bodies: self.free_bodies.clone(),
            depth: kept(&self.depth, &keep),
        }
    }
}

/// The f64 words of [`Snapshot::to_bytes`]'s output.
struct Words<'a>(std::slice::ChunksExact<'a, u8>);

impl Words<'_> {
    fn next(&mut self) -> Option<f64> {
        let c = self.0.next()?;
        Some(f64::from_le_bytes(c.try_into().expect("8 bytes")))
    }

    /// A length, which cannot exceed the words left.
    fn count(&mut self) -> Option<usize> {
        let n = self.next()?;
        let ok = n >= 0.0 && n.fract() == 0.0 && n <= self.0.len() as f64;
        ok.then_some(n as usize)
    }

    fn values(&mut self) -> Option<Vec<f64>> {
        let n = self.count()?;
        (0..n).map(|_| self.next()).collect()
    }

    fn points(&mut self) -> Option<Vec<DVec2>> {
        let n = self.count()?;
        (0..n)
            .map(|_| Some(DVec2::new(self.next()?, self.next()?)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::space::Space;
    use std::path::Path;

    #[test]
    fn a_run_in_space_is_seen_in_each_plane_and_sliced() {
        let case = Case::load(Path::new("cases/dam_break_3d.toml"))
            .unwrap()
            .with_dx(0.055)
            .unwrap();
        let sim = &DVec3::set_up(&case);
        let case = &case;
        let size = [3.22, 1.0, 1.0];
        for plane in Plane::ALL {
            let scene = Arc::new(Scene::in_space(case, sim, plane));
            let snap = DVec3::take(&scene, sim);
            let [a, u, d] = plane.axes();
            let view = scene.space.unwrap();
            assert_eq!(view.extent, size[d]);
            assert_eq!(scene.domain.width, size[a]);
            // From above the tank is walled at the back as at the front.
            assert_eq!(scene.domain.roof, plane == Plane::Top);
            for (k, p) in sim.fluid.pos.iter().enumerate() {
                assert_eq!(snap.pos[k], DVec2::new(p[a], p[u]));
                assert!((view.depth(snap.depth[k]) - p[d]).abs() < 1e-12);
                assert!((0.0..=size[d]).contains(&snap.depth[k]));
            }
            assert_eq!(scene.wall_pos.len(), scene.wall_depth.len());
            assert!(scene.wall_depth.iter().all(|w| (0.0..=size[d]).contains(w)));
            // No wall across the line of sight: none beyond the tank along it.
            assert!(scene.wall_pos.len() < sim.walls.pos.len());
            // A slice two spacings thick through the middle of the water keeps what lies in it,
            // walls too.
            let mid = snap.depth.iter().sum::<f64>() / snap.depth.len() as f64;
            let slice = snap.slab(mid - case.dx()..=mid + case.dx());
            assert!(!slice.pos.is_empty() && slice.pos.len() < snap.pos.len());
            assert!(slice.depth.iter().all(|x| (x - mid).abs() <= case.dx()));
            assert_eq!(slice.pos.len(), slice.pressure.len());
            assert!(!slice.scene.wall_pos.is_empty());
            assert!(slice.scene.wall_pos.len() < scene.wall_pos.len());
        }
        // The side view is the one frames draw.
        let side = DVec3::scene(case, sim);
        let plane = Scene::in_space(case, sim, Plane::Side);
        assert_eq!(side.wall_pos, plane.wall_pos);
        assert_eq!(side.domain.width, plane.domain.width);
        assert_eq!(Plane::Top.next(), Plane::Side);
    }
}
