//! Run-time health checks, cheap enough to run at every output time: they turn a blow-up, a leak
//! through a wall or a collapsing time step into a clear message instead of silently wrong output.

use crate::case::Case;
use crate::case::schema::HealthSpec;
use crate::case::space::Space;
use crate::sph::bodies::Placement;
use crate::sph::space::Vector;
use crate::sph::{Fluid, Simulation};
use glam::DVec2;
use std::ops::ControlFlow;

/// What the health checks have accumulated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HealthState {
    pub energy_start: f64,
    pub work: f64,
    pub dt_start: f64,
}

pub struct Health<V: Space = DVec2> {
    limits: HealthSpec,
    domain: V::Domain,
    /// Kinetic + potential energy at the start [J per metre of depth].
    energy_start: f64,
    /// Work done on the water so far by the tank's motion (the fictitious force −X''(t) in the
    /// tank's frame) and by moving walls, the only energy sources a case can have.
    work: f64,
    /// Whether walls move (their work is then summed after every step).
    walls_move: bool,
    /// Half a particle spacing: a particle centre may sit that close to a wall's face (its own
    /// volume reaches dx/2 around it); deeper means it went through.
    wall_tolerance: f64,
    dt_start: f64,
}

impl<V: Space> Health<V> {
    pub fn new(case: &Case, sim: &Simulation<V>) -> Self {
        let domain = V::domain(case);
        Self {
            limits: case.spec.health.clone(),
            walls_move: V::walls_move(&domain),
            domain,
            wall_tolerance: 0.5 * case.dx(),
            dt_start: sim.dt,
            energy_start: mechanical_energy(sim),
            work: 0.0,
        }
    }

    /// What the checks have accumulated, for a checkpoint.
    pub fn save(&self) -> HealthState {
        HealthState {
            energy_start: self.energy_start,
            work: self.work,
            dt_start: self.dt_start,
        }
    }

    /// Takes up the accumulated state of a checkpointed run.
    pub fn restore(&mut self, s: HealthState) {
        (self.energy_start, self.work, self.dt_start) = (s.energy_start, s.work, s.dt_start);
    }

    /// Accumulates the work of the tank's motion and of moving walls over the step just taken
    /// (power at its end times dt); call after every step of a forced case.
    pub fn after_step(&mut self, sim: &Simulation<V>) {
        if self.walls_move {
            self.work += sim.moving_wall_power() * sim.dt;
        }
        let body = sim.body();
        if body.tank_motion.is_none() {
            return;
        }
        let frame = V::from_plane(body.at(sim.t) - body.gravity);
        // Sequential sums: the same answer on any number of threads.
        let power: f64 = sim.fluid.vel.iter().map(|v| frame.dot(*v)).sum();
        self.work += sim.fluid.mass * power * sim.dt;
        if let Some(gas) = sim.air_phase().map(|a| &a.gas) {
            let power: f64 = gas.vel.iter().map(|v| frame.dot(*v)).sum();
            self.work += gas.mass * power * sim.dt;
        }
    }

    /// Kinetic + potential energy now minus what the start and the tank's work account for,
    /// as a fraction of the start energy: positive means energy appeared from nowhere.
    /// Water that left an open tank counts with the energy it carried away.
    pub fn energy_growth(&self, sim: &Simulation<V>) -> f64 {
        (mechanical_energy(sim) + sim.departures().energy - self.energy_start - self.work)
            / self.energy_start.abs().max(1e-300)
    }

    /// Whether dt fell below `health.min_dt_fraction` of its start: cheap enough to ask after
    /// every step, which a run must, since a collapsing dt may never reach the next output time.
    pub fn time_step_collapsed(&self, sim: &Simulation<V>) -> bool {
        sim.dt < self.limits.min_dt_fraction * self.dt_start || sim.dt.is_nan()
    }

    /// For a stepping loop's `after_step`: break as soon as dt collapses, so that [`Health::check`]
    /// can say why instead of the loop crawling on.
    pub fn stop_if_collapsed(&self, sim: &Simulation<V>) -> ControlFlow<()> {
        if self.time_step_collapsed(sim) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    /// The first problem found, as a message that says what, where and what to try.
    pub fn check(&self, sim: &Simulation<V>) -> Result<(), String> {
        self.check_with_energy_growth(sim, self.energy_growth(sim))
    }

    /// Every particle of `set` (called `what` in the message) finite and inside the walls.
    fn check_particles(
        &self,
        set: &Fluid<V>,
        what: &str,
        t: f64,
        free: &[Placement<V>],
    ) -> Result<(), String> {
        for i in 0..set.len() {
            let (x, v, rho) = (set.pos[i], set.vel[i], set.rho[i]);
            if !(x.is_finite() && v.is_finite() && rho.is_finite()) {
                return Err(format!(
                    "{what} {} has a non-finite state (position {x}, velocity {v}, density {rho}); \
                     try a smaller time.cfl, a finer dx or more density diffusion",
                    set.id[i]
                ));
            }
            let depth = V::penetration(&self.domain, x, t, free);
            if depth > self.wall_tolerance {
                // Water that leaves an open tank over its walls has been dropped from the solver
                // before it gets here: this one went through a solid.
                return Err(format!(
                    "{what} {} at {} m went {} mm through a wall (the wall did not hold it \
                     back; at a corner a smaller time.cfl lets it push back in time, and a finer dx \
                     puts more wall particles against it)",
                    set.id[i],
                    point(x, |v| readable(v, 4)),
                    readable(1e3 * depth, 2)
                ));
            }
        }
        Ok(())
    }

    /// [`Health::check`] with the energy growth already measured (by a caller that records it).
    pub fn check_with_energy_growth(&self, sim: &Simulation<V>, growth: f64) -> Result<(), String> {
        let free = sim.free_placements();
        self.check_particles(&sim.fluid, "particle", sim.t, &free)?;
        // Air particles (with the `air` effect) must stay in the tank, under the lid, too: air
        // that leaks through a wall is lost to the bubble it belongs to.
        if let Some(a) = sim.air_phase() {
            self.check_particles(&a.gas, "air particle", sim.t, &free)?;
        }
        // Density is watched at every step (the integrator keeps the worst particle seen), so
        // that a short spike between two output times is not missed.
        let worst = sim.stats.worst_density;
        if worst.deviation.abs() > self.limits.density_band {
            return Err(format!(
                "particle {} at {} m had ρ/ρ0 − 1 = {:+.3} at t = {:.4} s, outside the \
                 band ±{} (health.density_band); try a larger fluid.sound_speed_factor or more \
                 density diffusion",
                worst.id,
                point(worst.pos, |v| format!("{v:.4}")),
                worst.deviation,
                worst.t,
                self.limits.density_band
            ));
        }
        if growth > self.limits.energy_growth {
            return Err(format!(
                "kinetic + potential energy grew by {:.2}% more than the motion of the tank and walls put in \
                 (limit {}%, health.energy_growth): the scheme is creating energy; try a smaller \
                 time.cfl or more artificial viscosity",
                100.0 * growth,
                100.0 * self.limits.energy_growth
            ));
        }
        if self.time_step_collapsed(sim) {
            return Err(format!(
                "the time step collapsed to {:.3e} s, below {} of its start value {:.3e} s \
                 (health.min_dt_fraction): forces are growing without bound; try a smaller time.cfl",
                sim.dt, self.limits.min_dt_fraction, self.dt_start
            ));
        }
        Ok(())
    }
}

/// Σ m (|v|²/2 − g·x): kinetic plus gravitational potential energy (per metre of depth in 2D),
/// with the potential zero at the origin (the tank's floor, left wall), plus the elastic energy
/// of trapped air (which gives back what compressing it took) and the air particles' own.
pub fn mechanical_energy<V: Vector>(sim: &Simulation<V>) -> f64 {
    let g = V::from_plane(sim.body().gravity);
    let air = sim.trapped_air().map_or(0.0, |a| a.stored_energy());
    let gas = sim.air_phase().map_or(0.0, |a| energy_of(&a.gas, g));
    let bodies: f64 = sim.walls.bodies.free().map(|b| b.energy(g)).sum();
    energy_of(&sim.fluid, g) + air + gas + bodies
}

/// Σ m (|v|²/2 − g·x) of one set of particles (a sequential sum: the same on any thread count).
fn energy_of<V: Vector>(set: &Fluid<V>, g: V) -> f64 {
    let specific: f64 = set
        .pos
        .iter()
        .zip(&set.vel)
        .map(|(x, v)| 0.5 * v.length_squared() - g.dot(*x))
        .sum();
    set.mass * specific
}

/// `v` with `decimals` decimals, or in scientific notation where that would be a wall of digits
/// (a particle flung to 1e296 m).
/// "(x, y)" or "(x, y, z)", each coordinate as `f` writes it.
fn point<V: Vector>(p: V, f: impl Fn(f64) -> String) -> String {
    let coords: Vec<String> = (0..V::DIM).map(|a| f(p[a])).collect();
    format!("({})", coords.join(", "))
}

fn readable(v: f64, decimals: usize) -> String {
    if v.abs() < 1e6 {
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}
