//! Air as a second phase of particles (the seed paper's future work): air particles fill the tank
//! above the water up to a lid, and both phases obey the two-phase form of Colagrossi & Landrini
//! (2003, J. Comput. Phys. 191, eqs. 11 and 13), which stays consistent across a density ratio of
//! a thousand. Everything the air adds is computed here, beside the water's own loops, which do
//! not change: a case without air computes nothing of it.

use super::{DensityEffect, DensityTerm, Effect, EffectInfo, Invalid, MomentumEffect, MomentumTerm};
use super::{EffectsSpec, Pair, Tait, TermContext, positive};
use crate::sph::effects::artificial_viscosity::{ArtificialViscosity, Monaghan};
use crate::sph::effects::density_diffusion::DeltaSph;
use crate::sph::kernel::{AnyKernel, Kernel};
use crate::sph::memory::vec_bytes;
use crate::sph::neighbours::{
    NeighbourLists, NeighbourState, NeighbourView, Neighbourhood, permute, permute_ids,
    permute_pair,
};
use crate::sph::particles::{Exit, Fluid, ParticleArrays, ParticleArraysView, Rates, Walls};
use crate::sph::space::Vector;
use glam::DVec2;
use rayon::prelude::*;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "both phases: dv_i/dt = −Σ_j V_j (P_i + P_j)/ρ_i ∇_i W_ij, dρ_i/dt = ρ_i Σ_j V_j v_ij·∇_i W_ij \
         (Colagrossi & Landrini 2003, eqs. 11, 13), V_j = m_j/ρ_j, P = p + p_b; air: \
         p = c_a² (ρ − ρ_a); walls extrapolate each phase's pressure from that phase alone"
    };
}

#[doc = concat!("`[effects.air]`: ", equation!(), ".")]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Air {
    /// The air's density at rest ρ_a [kg/m³].
    #[serde(default = "default_density")]
    pub density: f64,
    /// The air's speed of sound c_a [m/s]. The default, real air's 343 m/s, gives it real air's
    /// stiffness ρ_a c_a² = 1.41·10⁵ Pa = γ p_atm: a bubble under the dam break's column
    /// (ρ g 2L = 2.9 kPa) is squeezed by 2%. The time step follows it: c_a/c0 times more steps.
    #[serde(default = "default_sound_speed")]
    pub sound_speed: f64,
    /// The background pressure p_b added to both phases [Pa]; default ρ g H, the weight of the
    /// deepest water: the scale of the flow's pressures, so that the air's stays positive unless
    /// it is sucked below that. The two-phase pressure term needs P > 0 (pairs at negative
    /// pressure attract, and the phases mix), but p_b also acts on every mismatch of particle
    /// volumes across the interface: in the still-water tank with air (c0 = 10.85 m/s) the
    /// water creeps into compression at p_b = 14 kPa (+20% at the floor in 0.1 s), holds at
    /// 1 and 3 kPa and at ρ g H (1209 Pa at 1 s, 1211 without air), and creeps again below
    /// (1239 Pa at 0.1 ρ g H). It also drags on the interface: the dam break's front at
    /// t = 0.2 s (L/30) lags the run without air by 0.10 L at ρ g H, 0.05 L at 1 kPa and 0.02 L
    /// at 300 Pa (the data's band is 0.20 L wide there); the air's viscosity changes it by
    /// 0.01 L (α from 0 to the water's).
    #[serde(default)]
    pub background_pressure: Option<f64>,
    /// The height of the lid that closes the air in [m]. Default: the tank's top (its roof, if
    /// it has one), so that the air fills the tank and the run-up meets air, not a lid: in the
    /// single-phase dam break at L/30 the jet up the right wall reaches 1.2 m, 4 times the
    /// column. A lower lid costs fewer air particles (their count is the area under it).
    #[serde(default)]
    pub height: Option<f64>,
    /// Monaghan's α within the air. Default: the water's `artificial_viscosity` α. The viscosity
    /// scales with the sound speed (ν ≈ α h c/8), so at the same α the air's is c_a/c0 times
    /// the water's.
    #[serde(default)]
    pub alpha: Option<f64>,
}

fn default_density() -> f64 {
    1.2
}

fn default_sound_speed() -> f64 {
    343.0
}

impl Air {
    /// p_b [Pa], with `water_weight` = ρ g H of the case's deepest water as the default.
    pub fn background(&self, water_weight: f64) -> f64 {
        self.background_pressure.unwrap_or(water_weight)
    }

    /// Where the lid is, in a tank of height `tank_height`.
    pub fn lid(&self, tank_height: f64) -> f64 {
        self.height.unwrap_or(tank_height)
    }

    /// The air's equation of state.
    pub fn gas(&self) -> Gas {
        Gas {
            rho0: self.density,
            c2: self.sound_speed * self.sound_speed,
        }
    }
}

impl Effect for Air {
    const INFO: EffectInfo = EffectInfo {
        name: "air",
        label: "air (two-phase)",
        short: "air2φ",
        summary: "air particles above the water up to a lid: two-phase SPH",
        equation: equation!(),
        source: "Colagrossi & Landrini 2003, J. Comput. Phys. 191, eqs. 11, 13; walls per phase: \
                 Adami et al. 2012",
        switch: Some('a'),
        required: None,
    };

    fn validate(&self) -> Result<(), Invalid> {
        positive("density", self.density)?;
        positive("sound_speed", self.sound_speed)?;
        if let Some(p) = self.background_pressure {
            positive("background_pressure", p)?;
        }
        if let Some(h) = self.height {
            positive("height", h)?;
        }
        if let Some(a) = self.alpha {
            super::non_negative("alpha", a)?;
        }
        Ok(())
    }

    fn values(&self) -> String {
        let pb = match self.background_pressure {
            Some(p) => format!("{p} Pa"),
            None => "ρ g H".into(),
        };
        let alpha = match self.alpha {
            Some(a) => format!(", α = {a}"),
            None => String::new(),
        };
        format!(
            "ρ_a = {} kg/m³, c_a = {} m/s, p_b = {pb}{alpha}",
            self.density, self.sound_speed
        )
    }
}

/// The air's equation of state, p = c_a² (ρ − ρ_a): linear, stiff (Colagrossi & Landrini use an
/// adiabatic law; at the few per cent of compression the default allows the two agree to 0.5%).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gas {
    pub rho0: f64,
    pub c2: f64,
}

impl Gas {
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.c2 * (rho - self.rho0)
    }

    #[inline(always)]
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 + p / self.c2
    }
}

/// The air particles and everything the second phase adds to a step: their own neighbour search,
/// the lists that join them to the water, the walls' pressure as the air sees it.
pub struct AirPhase<V: Vector = DVec2> {
    pub params: Air,
    /// The air particles (mass ρ_a dx² each).
    pub gas: Fluid<V>,
    rates: Rates<V>,
    gas_eos: Gas,
    water_eos: Tait,
    /// p_b [Pa].
    background: f64,
    kernel: AnyKernel,
    support2: f64,
    /// Volume of a wall particle (its mass over the water's rest density) [m²].
    wall_volume_per_mass: f64,
    viscosity: Option<Monaghan>,
    diffusion: Option<DeltaSph>,
    /// The air's own grid: its sort, the walls by cell, the walls' lists of air.
    nb: Neighbourhood<V>,
    /// Per air particle: air, then walls, within the list radius.
    near: NeighbourLists,
    /// Per air particle: water within the list radius.
    near_water: NeighbourLists,
    /// Per water particle: air within the list radius.
    water_near: NeighbourLists,
    /// P = p + p_b of each air particle, of each water particle, and of each wall particle as
    /// the air sees it, refreshed before each force evaluation.
    pressure: Vec<f64>,
    water_pressure: Vec<f64>,
    wall_pressure: Vec<f64>,
    /// V = m/ρ of each air and water particle, with the pressures (the density does not change
    /// between the force and the density passes of a step).
    volume: Vec<f64>,
    water_volume: Vec<f64>,
    /// What the air adds to the water's dv/dt and dρ/dt.
    water_acc: Vec<V>,
    water_drho: Vec<f64>,
    scratch: Vec<V>,
    /// max |ρ/ρ_a − 1| over the run.
    pub max_density_error: f64,
    /// The largest |v| of the air now.
    pub max_speed: f64,
    max_acc2: f64,
}

/// The air particles' changing state, for a checkpoint (their arrays in their current order).
#[derive(Clone, Debug, PartialEq)]
pub struct AirPhaseState<V: Vector = DVec2> {
    pub gas: ParticleArrays<V>,
    pub neighbours: NeighbourState<V>,
    pub max_density_error: f64,
}

/// [`AirPhaseState`] borrowed, for writing a checkpoint without a copy.
#[derive(Clone, Copy, Debug)]
pub struct AirPhaseView<'a, V: Vector = DVec2> {
    pub gas: ParticleArraysView<'a, V>,
    pub neighbours: NeighbourView<'a, V>,
    pub max_density_error: f64,
}

impl<V: Vector> AirPhaseView<'_, V> {
    pub fn to_state(&self) -> AirPhaseState<V> {
        AirPhaseState {
            gas: self.gas.to_owned(),
            neighbours: self.neighbours.to_state(),
            max_density_error: self.max_density_error,
        }
    }
}

impl<V: Vector> AirPhaseState<V> {
    pub fn view(&self) -> AirPhaseView<'_, V> {
        AirPhaseView {
            gas: self.gas.view(),
            neighbours: self.neighbours.view(),
            max_density_error: self.max_density_error,
        }
    }
}

/// What the air's phase is built from besides its particles.
pub struct AirSetup<'a> {
    pub params: &'a Air,
    pub effects: &'a EffectsSpec,
    pub water_eos: Tait,
    pub kernel: AnyKernel,
    pub h: f64,
    pub support: f64,
    pub skin: f64,
    /// p_b [Pa].
    pub background: f64,
}

impl<V: Vector> AirPhase<V> {
    pub fn new(gas: Fluid<V>, s: AirSetup<'_>) -> Self {
        // The air keeps its P in `pressure`, not in the water's p/ρ² (its `p_term` stays empty).
        let n = gas.len();
        let gas_eos = s.params.gas();
        // The air's own viscosity and diffusion: the water's coefficients with the air's sound
        // speed and density (each phase's terms act within it only).
        let ctx = TermContext {
            h: s.h,
            c0: s.params.sound_speed,
            rho0: s.params.density,
        };
        Self {
            params: s.params.clone(),
            rates: Rates {
                acc: vec![V::ZERO; n],
                drho: vec![0.0; n],
            },
            gas,
            gas_eos,
            water_eos: s.water_eos,
            background: s.background,
            kernel: s.kernel,
            support2: s.support * s.support,
            wall_volume_per_mass: 1.0 / s.water_eos.rho0,
            viscosity: match (s.params.alpha, &s.effects.artificial_viscosity) {
                (Some(alpha), _) if alpha > 0.0 => Some(ArtificialViscosity { alpha }.term(&ctx)),
                (None, Some(water)) => Some(water.term(&ctx)),
                _ => None,
            },
            diffusion: s.effects.density_diffusion.as_ref().map(|d| d.term(&ctx)),
            nb: Neighbourhood::new(s.support, s.skin),
            near: NeighbourLists::default(),
            near_water: NeighbourLists::default(),
            water_near: NeighbourLists::default(),
            pressure: vec![0.0; n],
            volume: vec![0.0; n],
            water_volume: Vec::new(),
            water_pressure: Vec::new(),
            wall_pressure: Vec::new(),
            water_acc: Vec::new(),
            water_drho: Vec::new(),
            scratch: Vec::new(),
            max_density_error: 0.0,
            max_speed: 0.0,
            max_acc2: 0.0,
        }
    }

    /// Whether the lists may miss a pair: within the air, or between air and water (their
    /// displacements add).
    pub fn is_stale(&self, water: &Neighbourhood<V>) -> bool {
        let limit = self.nb.skin() * (1.0 - 1e-4);
        let joint = self.nb.longest_move() + water.longest_move();
        self.nb.is_stale() || joint > limit
    }

    /// Sorts the air by cell and rebuilds its lists and those that join it to the water, whose
    /// lists `water` has just rebuilt.
    pub fn rebuild(&mut self, water: &Fluid<V>, water_nb: &Neighbourhood<V>, walls: &Walls<V>) {
        let f = &mut self.gas;
        let order = self.nb.sort(&f.pos);
        let s = &mut self.scratch;
        permute(&mut f.pos, order, s);
        permute(&mut f.vel, order, s);
        permute(&mut self.rates.acc, order, s);
        permute_pair(&mut f.rho, &mut self.rates.drho, order, s);
        permute_ids(&mut f.id, order, s);
        self.nb.build_lists(&f.pos, &walls.pos, None);
        self.join(water, water_nb, walls);
    }

    /// The state as it is, borrowed.
    pub fn view(&self) -> AirPhaseView<'_, V> {
        AirPhaseView {
            gas: ParticleArraysView::of(&self.gas, &self.rates),
            neighbours: self.nb.view(),
            max_density_error: self.max_density_error,
        }
    }

    /// Takes up a saved state: the air's grid as saved (no re-sort, so that every sum runs in
    /// the order the saved run's did), its lists and those joining it to the water, whose
    /// neighbour search `water_nb` has just been restored.
    pub fn restore(
        &mut self,
        s: AirPhaseState<V>,
        water: &Fluid<V>,
        water_nb: &Neighbourhood<V>,
        walls: &Walls<V>,
    ) -> Result<(), String> {
        let n = self.gas.len();
        if s.gas.len() != n || !s.gas.consistent() {
            return Err(format!(
                "the checkpoint holds {} air particles, the case sets up {n}",
                s.gas.len()
            ));
        }
        s.gas.restore_into(&mut self.gas, &mut self.rates);
        self.max_density_error = s.max_density_error;
        self.nb.restore(s.neighbours, &self.gas.pos, &walls.pos, None)?;
        self.join(water, water_nb, walls);
        Ok(())
    }

    /// The air's lists of air, walls and water, and the water's lists of air, from the grids as
    /// they are (every pair within the support is found in the cells around a particle until
    /// the next rebuild).
    fn join(&mut self, water: &Fluid<V>, water_nb: &Neighbourhood<V>, walls: &Walls<V>) {
        let r2 = self.nb.list_radius().powi(2);
        let (gas, nb) = (&self.gas.pos, &self.nb);
        let mut firsts = Vec::new();
        NeighbourLists::uniform_blocks(gas.len(), &mut firsts);
        // Gathered from the grids' cells (a superset) and kept in ascending order, so that
        // every sum below runs in an order fixed by the particles' order alone.
        let near_in = |x: V, set: &[V], skip: Option<usize>, out: &mut Vec<u32>, j: usize| {
            if Some(j) != skip && (x - set[j]).length_squared() < r2 {
                out.push(j as u32);
            }
        };
        self.near.build(
            &firsts,
            |_: &mut (), _, i, out| {
                let start = out.len();
                nb.for_each_fluid_near(gas[i], |j| near_in(gas[i], gas, Some(i), out, j));
                out[start..].sort_unstable();
            },
            |i, out| {
                let start = out.len();
                nb.for_each_wall_near(gas[i], |w| near_in(gas[i], &walls.pos, None, out, w));
                out[start..].sort_unstable();
            },
        );
        self.near_water.build(
            &firsts,
            |_: &mut (), _, i, out| {
                let start = out.len();
                water_nb.for_each_fluid_near(gas[i], |j| near_in(gas[i], &water.pos, None, out, j));
                out[start..].sort_unstable();
            },
            |_, _| {},
        );
        NeighbourLists::uniform_blocks(water.len(), &mut firsts);
        self.water_near.build(
            &firsts,
            |_: &mut (), _, i, out| {
                let start = out.len();
                let x = water.pos[i];
                nb.for_each_fluid_near(x, |a| near_in(x, gas, None, out, a));
                out[start..].sort_unstable();
            },
            |_, _| {},
        );
    }

    /// x ← x + dt/2 v and ρ ← ρ + dt/2 ρ̇ (the integrator's first half step, for the air).
    pub fn drift_half(&mut self, half: f64) {
        self.gas.drift_half(&self.rates.drho, &mut self.nb, half);
    }

    /// v ← v + dt a, then x ← x + dt/2 v.
    pub fn kick_and_drift(&mut self, dt: f64) {
        // The air is closed in by its lid: none leaves.
        let (max_v2, max_a2, _) =
            self.gas
                .kick_and_drift(&self.rates.acc, &mut self.nb, dt, Exit::NONE);
        self.max_speed = max_v2.sqrt();
        self.max_acc2 = max_a2;
    }

    /// ρ ← ρ + dt/2 ρ̇ (the last half step), watching the air's largest density change.
    pub fn finish_density(&mut self, half: f64) {
        let rho0 = self.gas_eos.rho0;
        let worst = self
            .gas
            .rho
            .par_iter_mut()
            .zip(self.rates.drho.par_iter())
            .map(|(r, d)| {
                *r += half * *d;
                (*r / rho0 - 1.0).abs()
            })
            .reduce(|| 0.0, f64::max);
        self.max_density_error = self.max_density_error.max(worst);
    }

    /// The largest stable step the air allows: the acoustic limit with c_a, and the force limit
    /// with its accelerations (Monaghan 1992 §10, as for the water).
    /// Each air particle's gauge pressure p = c_a² (ρ − ρ_a) [Pa], without p_b, as the water's.
    pub fn gauge_pressures(&self) -> Vec<f64> {
        self.gas.rho.iter().map(|&r| self.gas_eos.pressure(r)).collect()
    }

    pub fn dt_limit(&self, cfl: f64, h: f64) -> f64 {
        let acoustic = cfl * h / (self.params.sound_speed + self.max_speed);
        let force = 0.25 * (h / self.max_acc2.sqrt().max(1e-300)).sqrt();
        acoustic.min(force)
    }

    /// Measures |v| and |a| of a state the step did not just measure (the first one).
    pub fn measure(&mut self) {
        let v2 = self.gas.vel.par_iter().map(|v| v.length_squared());
        self.max_speed = v2.reduce(|| 0.0, f64::max).sqrt();
        let a2 = self.rates.acc.par_iter().map(|a| a.length_squared());
        self.max_acc2 = a2.reduce(|| 0.0, f64::max);
    }

    /// P = p + p_b of both phases, and the walls' pressure as the air sees it: Adami et al.'s
    /// extrapolation (2012, eq. 27) from the air alone, so that the water's hydrostatic pressure
    /// does not leak into the air along a wall.
    pub fn pressures(&mut self, body: V, water: &Fluid<V>, walls: &Walls<V>) {
        let (gas_eos, water_eos, pb) = (self.gas_eos, self.water_eos, self.background);
        self.pressure
            .par_iter_mut()
            .zip(self.gas.rho.par_iter())
            .for_each(|(p, &rho)| *p = gas_eos.pressure(rho) + pb);
        self.water_pressure.resize(water.len(), 0.0);
        self.water_pressure
            .par_iter_mut()
            .zip(water.rho.par_iter())
            .for_each(|(p, &rho)| *p = water_eos.pressure(rho) + pb);
        self.measure_volumes(water);
        self.wall_pressure.resize(walls.len(), 0.0);
        let (gas, kernel, support2) = (&self.gas, &self.kernel, self.support2);
        self.nb.wall_lists.par_map(&mut self.wall_pressure, |w, near, _| {
            let xw = walls.pos[w];
            let (mut sum_w, mut sum_p, mut sum_rho_r) = (0.0, 0.0, V::ZERO);
            near.for_each_within(xw, &gas.pos, support2, |a, r, r2| {
                let wk = kernel.w(r2.sqrt());
                sum_w += wk;
                sum_p += gas_eos.pressure(gas.rho[a]) * wk;
                sum_rho_r += r * (gas.rho[a] * wk);
            });
            if sum_w > 0.0 {
                ((sum_p + body.dot(sum_rho_r)) / sum_w + pb).max(0.0)
            } else {
                pb
            }
        });
    }

    /// V = m/ρ of every air and water particle.
    fn measure_volumes(&mut self, water: &Fluid<V>) {
        let (m_gas, m_water) = (self.gas.mass, water.mass);
        self.volume
            .par_iter_mut()
            .zip(self.gas.rho.par_iter())
            .for_each(|(v, &rho)| *v = m_gas / rho);
        self.water_volume.resize(water.len(), 0.0);
        self.water_volume
            .par_iter_mut()
            .zip(water.rho.par_iter())
            .for_each(|(v, &rho)| *v = m_water / rho);
    }

    /// dv/dt of the air (body force, both phases' pressure, walls, the air's own viscosity), and
    /// what the air adds to the water's: −Σ_a V_a (P_i + P_a)/ρ_i ∇_i W_ia.
    pub fn accelerations(&mut self, body: V, water: &Fluid<V>, walls: &Walls<V>, acc: &mut [V]) {
        // One loop per kernel: a kernel chosen per pair costs a fifth of the loop.
        match self.kernel {
            AnyKernel::CubicSpline(k) => self.accelerations_with(k, body, water, walls, acc),
            AnyKernel::WendlandC2(k) => self.accelerations_with(k, body, water, walls, acc),
        }
    }

    fn accelerations_with<K: Kernel>(
        &mut self,
        kernel: K,
        body: V,
        water: &Fluid<V>,
        walls: &Walls<V>,
        acc: &mut [V],
    ) {
        let (gas, kernel, support2) = (&self.gas, &kernel, self.support2);
        let (p_gas, p_water, p_wall) = (&self.pressure, &self.water_pressure, &self.wall_pressure);
        let (v_gas, v_water) = (&self.volume, &self.water_volume);
        let m_gas = gas.mass;
        let wall_volume = self.wall_volume_per_mass;
        let viscosity = self.viscosity;
        let near_water = &self.near_water;
        self.near.par_map(&mut self.rates.acc, |a, near_gas, near_walls| {
            let (xa, va, rho_a, pa) = (gas.pos[a], gas.vel[a], gas.rho[a], p_gas[a]);
            // Σ_j V_j (P_a + P_j) ∇W, divided by ρ_a once at the end.
            let mut pressure = V::ZERO;
            let mut viscous = V::ZERO;
            near_gas.for_each_within(xa, &gas.pos, support2, |b, r, r2| {
                let grad_factor = kernel.grad_factor(r2.sqrt());
                let grad = r * grad_factor;
                pressure += grad * (v_gas[b] * (pa + p_gas[b]));
                if let Some(v) = &viscosity {
                    viscous += v.acc(&Pair {
                        r,
                        r2,
                        grad,
                        grad_factor,
                        v_ij: va - gas.vel[b],
                        rho_i: rho_a,
                        rho_j: gas.rho[b],
                        mass_j: m_gas,
                    });
                }
            });
            near_water.of(a).0.for_each_within(xa, &water.pos, support2, |i, r, r2| {
                let grad = r * kernel.grad_factor(r2.sqrt());
                pressure += grad * (v_water[i] * (pa + p_water[i]));
            });
            near_walls.for_each_within(xa, &walls.pos, support2, |w, r, r2| {
                let grad = r * kernel.wall_grad_factor(r2.sqrt());
                pressure += grad * (walls.mass[w] * wall_volume * (pa + p_wall[w]));
            });
            body + viscous - pressure / rho_a
        });
        self.water_acc.resize(water.len(), V::ZERO);
        self.water_near.par_map(&mut self.water_acc, |i, near_gas, _| {
            let (xi, pi) = (water.pos[i], p_water[i]);
            let mut pressure = V::ZERO;
            near_gas.for_each_within(xi, &gas.pos, support2, |a, r, r2| {
                let grad = r * kernel.grad_factor(r2.sqrt());
                pressure += grad * (v_gas[a] * (pi + p_gas[a]));
            });
            -pressure / water.rho[i]
        });
        acc.par_iter_mut()
            .zip(self.water_acc.par_iter())
            .for_each(|(a, d)| *a += *d);
    }

    /// dρ/dt of the air, ρ_a Σ_j V_j v_aj·∇_a W_aj over air, water and walls (at rest) plus the
    /// air's own density diffusion, and what the air adds to the water's: ρ_i Σ_a V_a v_ia·∇W.
    pub fn density_rates(&mut self, body: V, water: &Fluid<V>, walls: &Walls<V>, drho: &mut [f64]) {
        // The particles may have been re-sorted since the force pass: volumes of this order.
        self.measure_volumes(water);
        match self.kernel {
            AnyKernel::CubicSpline(k) => self.density_rates_with(k, body, water, walls, drho),
            AnyKernel::WendlandC2(k) => self.density_rates_with(k, body, water, walls, drho),
        }
    }

    fn density_rates_with<K: Kernel>(
        &mut self,
        kernel: K,
        body: V,
        water: &Fluid<V>,
        walls: &Walls<V>,
        drho: &mut [f64],
    ) {
        let (gas, kernel, support2) = (&self.gas, &kernel, self.support2);
        let (v_gas, v_water) = (&self.volume, &self.water_volume);
        let m_gas = gas.mass;
        let wall_volume = self.wall_volume_per_mass;
        let diffusion = self.diffusion;
        let near_water = &self.near_water;
        self.near.par_map(&mut self.rates.drho, |a, near_gas, near_walls| {
            let (xa, va, rho_a) = (gas.pos[a], gas.vel[a], gas.rho[a]);
            let (mut div, mut diffused) = (0.0, 0.0);
            near_gas.for_each_within(xa, &gas.pos, support2, |b, r, r2| {
                let grad_factor = kernel.grad_factor(r2.sqrt());
                let grad = r * grad_factor;
                let v_ab = va - gas.vel[b];
                div += v_gas[b] * v_ab.dot(grad);
                if let Some(d) = &diffusion {
                    let pair = Pair {
                        r,
                        r2,
                        grad,
                        grad_factor,
                        v_ij: v_ab,
                        rho_i: rho_a,
                        rho_j: gas.rho[b],
                        mass_j: m_gas,
                    };
                    diffused += d.drho(&pair, body).0;
                }
            });
            near_water.of(a).0.for_each_within(xa, &water.pos, support2, |i, r, r2| {
                let grad = r * kernel.grad_factor(r2.sqrt());
                div += v_water[i] * (va - water.vel[i]).dot(grad);
            });
            near_walls.for_each_within(xa, &walls.pos, support2, |w, r, r2| {
                let grad = r * kernel.wall_grad_factor(r2.sqrt());
                div += walls.mass[w] * wall_volume * va.dot(grad);
            });
            rho_a * div + diffused
        });
        self.water_drho.resize(water.len(), 0.0);
        self.water_near.par_map(&mut self.water_drho, |i, near_gas, _| {
            let (xi, vi) = (water.pos[i], water.vel[i]);
            let mut div = 0.0;
            near_gas.for_each_within(xi, &gas.pos, support2, |a, r, r2| {
                let grad = r * kernel.grad_factor(r2.sqrt());
                div += v_gas[a] * (vi - gas.vel[a]).dot(grad);
            });
            water.rho[i] * div
        });
        drho.par_iter_mut()
            .zip(self.water_drho.par_iter())
            .for_each(|(d, e)| *d += *e);
    }

    /// (Σ_a p_a V_a W, Σ_a V_a W) at x over the air particles, with p the gauge pressure: the
    /// air's part of a Shepard interpolation.
    pub fn shepard_sums<K: Kernel>(&self, x: V, kernel: &K) -> (f64, f64) {
        let g = &self.gas;
        let (mut p, mut v) = (0.0, 0.0);
        self.nb.for_each_fluid_near(x, |a| {
            let r2 = (x - g.pos[a]).length_squared();
            if r2 < self.support2 {
                let vw = g.mass / g.rho[a] * kernel.w(r2.sqrt());
                p += self.gas_eos.pressure(g.rho[a]) * vw;
                v += vw;
            }
        });
        (p, v)
    }

    /// Bytes its vectors hold.
    pub fn heap_bytes(&self) -> usize {
        let g = &self.gas;
        vec_bytes(&g.pos)
            + vec_bytes(&g.vel)
            + vec_bytes(&g.rho)
            + vec_bytes(&g.id)
            + vec_bytes(&self.rates.acc)
            + vec_bytes(&self.rates.drho)
            + self.nb.heap_bytes()
            + self.near.heap_bytes()
            + self.near_water.heap_bytes()
            + self.water_near.heap_bytes()
            + vec_bytes(&self.pressure)
            + vec_bytes(&self.water_pressure)
            + vec_bytes(&self.wall_pressure)
            + vec_bytes(&self.volume)
            + vec_bytes(&self.water_volume)
            + vec_bytes(&self.water_acc)
            + vec_bytes(&self.water_drho)
            + vec_bytes(&self.scratch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_real_air_and_validate() {
        let air: Air = toml::from_str("").unwrap();
        assert_eq!((air.density, air.sound_speed), (1.2, 343.0));
        // ρ_a c_a² is real air's adiabatic bulk modulus γ p_atm to 0.5%.
        let k = air.density * air.sound_speed * air.sound_speed;
        assert!((k / (1.4 * 101_325.0) - 1.0).abs() < 0.005, "{k}");
        assert_eq!(air.background(2000.0), 2000.0);
        assert!(air.validate().is_ok());
        let gas = air.gas();
        assert_eq!(gas.pressure(1.2), 0.0);
        assert!((gas.density(gas.pressure(1.25)) - 1.25).abs() < 1e-12);
        let bad: Air = toml::from_str("sound_speed = -1.0").unwrap();
        assert_eq!(bad.validate().unwrap_err().0, "sound_speed");
    }
}
