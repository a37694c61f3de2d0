//! Run-time health checks, cheap enough to run at every output time: they turn a blow-up, a leak
//! through a wall or a collapsing time step into a clear message instead of silently wrong output.

use crate::case::Case;
use crate::case::schema::HealthSpec;
use crate::case::setup::Domain;
use crate::sph::Simulation;

pub struct Health {
    limits: HealthSpec,
    domain: Domain,
    /// Half a particle spacing: a particle centre may sit that close to a wall's face (its own
    /// volume reaches dx/2 around it); deeper means it went through.
    wall_tolerance: f64,
    dt_start: f64,
}

impl Health {
    pub fn new(case: &Case, sim: &Simulation) -> Self {
        Self {
            limits: case.spec.health.clone(),
            domain: case.domain(),
            wall_tolerance: 0.5 * case.dx(),
            dt_start: sim.dt,
        }
    }

    /// The first problem found, as a message that says what, where and what to try.
    pub fn check(&self, sim: &Simulation) -> Result<(), String> {
        let f = &sim.fluid;
        for i in 0..f.len() {
            let (x, v, rho) = (f.pos[i], f.vel[i], f.rho[i]);
            if !(x.is_finite() && v.is_finite() && rho.is_finite()) {
                return Err(format!(
                    "particle {} has a non-finite state (position {x}, velocity {v}, density {rho}); \
                     try a smaller time.cfl, a finer dx or more density diffusion",
                    f.id[i]
                ));
            }
            let depth = self.domain.penetration(x);
            if depth > self.wall_tolerance {
                return Err(format!(
                    "particle {} at ({:.4}, {:.4}) m went {:.2} mm through a wall or left the tank; \
                     try a smaller time.cfl or a finer dx",
                    f.id[i],
                    x.x,
                    x.y,
                    1e3 * depth
                ));
            }
        }
        // Density is watched at every step (the integrator keeps the worst particle seen), so
        // that a short spike between two output times is not missed.
        let worst = sim.stats.worst_density;
        if worst.deviation.abs() > self.limits.density_band {
            return Err(format!(
                "particle {} at ({:.4}, {:.4}) m had ρ/ρ0 − 1 = {:+.3} at t = {:.4} s, outside the \
                 band ±{} (health.density_band); try a larger fluid.sound_speed_factor or more \
                 density diffusion",
                worst.id,
                worst.pos.x,
                worst.pos.y,
                worst.deviation,
                worst.t,
                self.limits.density_band
            ));
        }
        if sim.dt < self.limits.min_dt_fraction * self.dt_start {
            return Err(format!(
                "the time step collapsed to {:.3e} s, below {} of its start value {:.3e} s \
                 (health.min_dt_fraction): forces are growing without bound; try a smaller time.cfl",
                sim.dt, self.limits.min_dt_fraction, self.dt_start
            ));
        }
        Ok(())
    }
}
