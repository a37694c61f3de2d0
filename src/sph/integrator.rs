//! Time integration: a second-order symmetric splitting in which positions and densities are
//! advanced by half steps around a full velocity step (Zhang, Hu & Adams 2017, J. Comput. Phys.
//! 335, §3.3, the scheme of SPHinXsys):
//!
//! ```text
//! ρ ← ρ + dt/2 ρ̇,  x ← x + dt/2 v        (ρ̇ from the end of the previous step)
//! v ← v + dt a(x, ρ)                      (forces at the half step)
//! x ← x + dt/2 v,  ρ̇ = ρ̇(x, v),  ρ ← ρ + dt/2 ρ̇
//! ```
//!
//! Each half uses derivatives of the freshest state, which keeps the acoustic coupling between
//! density and velocity stable; updating both from one stale evaluation would amount to forward
//! Euler for sound waves and grow without bound.

use super::bodies::Placement;
use super::cavities::{Opening, Spread};
use super::config::SolverConfig;
use super::effects::BodyForce;
use super::effects::air::{AirPhase, AirPhaseState, AirPhaseView, AirSetup};
use super::effects::entrapped_air::{TrappedAir, TrappedAirState};
use super::kernel::AnyKernel;
use super::memory::vec_bytes;
use super::neighbours::{
    CellGrid, Extent, NeighbourState, NeighbourView, Neighbourhood, permute, permute_ids,
    permute_pair,
};
use super::particles::{
    Departures, Exit, Fluid, ParticleArrays, ParticleArraysView, Rates, WallState, Walls,
};
use super::rigid::{self, Contact, Loads, RigidState, WallLoad};
use super::scheme::{self, DensitySums, Isa, Scheme};
use super::shifting::{ShiftStep, Shifting};
use super::space::Vector;
use super::timing::{Phase, PhaseTimes, StepClock};
use glam::DVec2;
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Running extremes over a run, for run.json and the health checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStats<V: Vector = DVec2> {
    pub dt_min: f64,
    pub dt_max: f64,
    /// max |ρ/ρ0 − 1| over all fluid particles and all steps.
    pub max_density_error: f64,
    /// Where and when that maximum was reached.
    pub worst_density: DensityExtreme<V>,
}

/// The particle with the largest |ρ/ρ0 − 1| seen so far, for a health report that says where.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensityExtreme<V: Vector = DVec2> {
    /// ρ/ρ0 − 1, signed: compression or tension.
    pub deviation: f64,
    pub id: u32,
    pub pos: V,
    pub t: f64,
}

/// Bytes held by the solver's vectors (capacities), by owner: what a simulation costs in memory
/// besides the allocator's and the process's overheads.
#[derive(Clone, Copy, Debug, Default)]
pub struct MemoryUse {
    /// Positions, velocities, densities, p/ρ² and ids of the fluid.
    pub fluid: usize,
    /// Wall particles: positions, masses, pressures, densities, ghost velocities.
    pub walls: usize,
    /// dv/dt and dρ/dt.
    pub rates: usize,
    /// Grid cells, neighbour lists, and the sort's keys and order.
    pub neighbours: usize,
    /// Permutation buffers.
    pub scratch: usize,
    /// The air particles and their lists (with the `air` effect).
    pub air: usize,
}

impl MemoryUse {
    pub fn total(&self) -> usize {
        self.fluid + self.walls + self.rates + self.neighbours + self.scratch + self.air
    }
}

/// The part of a [`Simulation`] that changes during a run, for a checkpoint. Walls are rebuilt
/// from the case; arrays keep their current (cell-sorted) order and the neighbour search its
/// grid, so that the next sort, and every sum after it, is the same as in an uninterrupted run.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState<V: Vector = DVec2> {
    /// The water.
    pub fluid: ParticleArrays<V>,
    pub t: f64,
    pub dt: f64,
    pub steps: u64,
    pub max_speed: f64,
    pub stats: RunStats<V>,
    pub neighbours: NeighbourState<V>,
    /// The map of the trapped air (empty without the `entrapped_air` effect).
    pub air: TrappedAirState,
    /// The air particles (with the `air` effect).
    pub air_phase: Option<AirPhaseState<V>>,
    /// The water that has left an open tank.
    pub left: Departures,
    /// The free bodies now, and where they were when the lists were last built.
    pub bodies: Vec<RigidState<V>>,
    pub bodies_at_build: Vec<RigidState<V>>,
}

/// [`SolverState`] borrowed, from a running simulation or a saved state: what a checkpoint writes.
#[derive(Clone, Debug)]
pub struct SolverView<'a, V: Vector = DVec2> {
    pub fluid: ParticleArraysView<'a, V>,
    pub t: f64,
    pub dt: f64,
    pub steps: u64,
    pub max_speed: f64,
    pub stats: RunStats<V>,
    pub neighbours: NeighbourView<'a, V>,
    pub air_labels: &'a [u32],
    pub air_a0: &'a [f64],
    pub air_phase: Option<AirPhaseView<'a, V>>,
    pub left: Departures,
    pub bodies: Vec<RigidState<V>>,
    pub bodies_at_build: &'a [RigidState<V>],
}

impl<V: Vector> SolverView<'_, V> {
    /// An owned copy.
    pub fn to_state(&self) -> SolverState<V> {
        SolverState {
            fluid: self.fluid.to_owned(),
            t: self.t,
            dt: self.dt,
            steps: self.steps,
            max_speed: self.max_speed,
            stats: self.stats,
            neighbours: self.neighbours.to_state(),
            air: TrappedAirState {
                labels: self.air_labels.to_vec(),
                a0: self.air_a0.to_vec(),
            },
            air_phase: self.air_phase.map(|a| a.to_state()),
            left: self.left,
            bodies: self.bodies.clone(),
            bodies_at_build: self.bodies_at_build.to_vec(),
        }
    }
}

impl<V: Vector> SolverState<V> {
    pub fn view(&self) -> SolverView<'_, V> {
        SolverView {
            fluid: self.fluid.view(),
            t: self.t,
            dt: self.dt,
            steps: self.steps,
            max_speed: self.max_speed,
            stats: self.stats,
            neighbours: self.neighbours.view(),
            air_labels: &self.air.labels,
            air_a0: &self.air.a0,
            air_phase: self.air_phase.as_ref().map(AirPhaseState::view),
            left: self.left,
            bodies: self.bodies.clone(),
            bodies_at_build: &self.bodies_at_build,
        }
    }
}

/// Skin of the neighbour lists as a fraction of the kernel support. A wider skin means rebuilds
/// further apart but longer lists to walk at every step; 0.15 ran the L/80 dam break fastest of
/// 0.1, 0.12, 0.15, 0.2, 0.25 and 0.3 (1-thread runs to t = 0.2 s).
pub const LIST_SKIN: f64 = 0.15;

/// A fluid and its walls advancing in time.
pub struct Simulation<V: Vector = DVec2> {
    pub fluid: Fluid<V>,
    pub walls: Walls<V>,
    pub t: f64,
    pub dt: f64,
    pub steps: u64,
    pub stats: RunStats<V>,
    /// Speed and acceleration extremes of the current state.
    pub max_speed: f64,
    config: SolverConfig<V>,
    /// The body force of the declared effects.
    body: BodyForce,
    /// The smallest time-step limit the declared effects impose (∞ if none).
    effects_dt_limit: f64,
    scheme: Box<dyn Scheme<V>>,
    rates: Rates<V>,
    nb: Neighbourhood<V>,
    /// Permutation buffer of the re-sort.
    scratch: Vec<V>,
    /// The density pass's per-particle sums, before they become [`Rates::drho`].
    density_sums: Vec<DensitySums>,
    /// Where the particles of moving bodies stood when the lists were last built.
    walls_at_build: Vec<V>,
    /// The air that cavities hold, with the `entrapped_air` effect.
    air: Option<TrappedAir>,
    /// The air particles, with the `air` effect.
    air_phase: Option<AirPhase<V>>,
    /// Where water leaves the tank (nowhere for a closed one), and what has.
    exit: Exit,
    left: Departures,
    /// With free bodies (or force probes on walls): the water's load on each wall particle at
    /// the last force evaluation; each free body's contact; and the free bodies' states when
    /// the lists were last built.
    wall_loads: Vec<WallLoad<V>>,
    contacts: Vec<Contact>,
    free_at_build: Vec<RigidState<V>>,
    /// The `particle_shifting` pass's buffers (empty unless the effect is declared).
    shifting: Shifting,
}

impl<V: Vector> Simulation<V> {
    pub fn new(fluid: Fluid<V>, walls: Walls<V>, config: SolverConfig<V>) -> Self {
        Self::two_phase(fluid, None, walls, config)
    }

    /// A simulation of the water and, with the `air` effect, of the air particles `gas`.
    pub fn two_phase(
        mut fluid: Fluid<V>,
        gas: Option<Fluid<V>>,
        mut walls: Walls<V>,
        config: SolverConfig<V>,
    ) -> Self {
        let support = 2.0 * config.h;
        // The tank's walls do not move in its frame: sort them by cell once, for locality (the
        // bodies' particles after them keep their order, body by body).
        let fixed = if walls.bodies.is_empty() {
            walls.len()
        } else {
            walls.bodies.first
        };
        let grid = CellGrid::new(config.bounds.0, config.bounds.1, support);
        let (mut keys, mut starts, mut order) = (Vec::new(), Vec::new(), Vec::new());
        grid.bin(&walls.pos[..fixed], &mut keys, &mut starts, &mut order);
        let mut sv = Vec::new();
        let mut sf = Vec::new();
        permute(&mut walls.pos[..fixed], &order, &mut sv);
        permute(&mut walls.mass[..fixed], &order, &mut sf);
        walls.state = vec![WallState::at_rest(config.eos.rho0); walls.len()];
        let n_walls = walls.len();
        walls.bodies.prepare(n_walls, &mut walls.pos);
        let n = fluid.len();
        fluid.p_term = vec![0.0; n];
        // Set-up grew these by pushing; from here on they never change length.
        for v in [&mut fluid.pos, &mut fluid.vel, &mut walls.pos] {
            v.shrink_to_fit();
        }
        fluid.rho.shrink_to_fit();
        fluid.id.shrink_to_fit();
        walls.mass.shrink_to_fit();
        let scheme = scheme::assemble(&config, Isa::from_env());
        let body = config.effects.body_force();
        let contacts = contacts(&walls, &config);
        let effects_dt_limit = config
            .effects
            .dt_limit(&config.terms())
            .min(contact_dt_limit(&walls, &contacts));
        let opening = if config.roof {
            Opening::Closed
        } else {
            Opening::Top
        };
        // Water leaves a tank with neither a roof nor the air particles' lid over its walls.
        let exit = if config.roof || config.effects.air.is_some() {
            Exit::NONE
        } else {
            let [left, right, _, top] = config.tank;
            Exit { left, right, top }
        };
        let reach = (4.0 * config.h * config.h).sqrt();
        let air = config
            .effects
            .entrapped_air
            .clone()
            .map(|a| TrappedAir::new(a, config.tank, opening, config.dx, reach));
        let air_phase = match (&config.effects.air, gas) {
            (Some(params), Some(gas)) => Some(AirPhase::new(
                gas,
                AirSetup {
                    params,
                    effects: &config.effects,
                    water_eos: config.eos,
                    kernel: config.kernel.any(config.h, V::DIM),
                    h: config.h,
                    support,
                    skin: LIST_SKIN * support,
                    background: config.background_pressure,
                },
            )),
            _ => None,
        };
        let mut sim = Self {
            fluid,
            walls,
            t: 0.0,
            dt: 0.0,
            steps: 0,
            stats: RunStats {
                dt_min: f64::INFINITY,
                dt_max: 0.0,
                max_density_error: 0.0,
                worst_density: DensityExtreme::default(),
            },
            max_speed: 0.0,
            config,
            body,
            effects_dt_limit,
            scheme,
            rates: Rates {
                acc: vec![V::ZERO; n],
                drho: vec![0.0; n],
            },
            nb: Neighbourhood::new(support, LIST_SKIN * support),
            scratch: sv,
            density_sums: vec![DensitySums::default(); n],
            walls_at_build: Vec::new(),
            air,
            air_phase,
            exit,
            left: Departures::default(),
            wall_loads: Vec::new(),
            contacts,
            free_at_build: Vec::new(),
            shifting: Shifting::default(),
        };
        if sim.walls.bodies.any_free() || sim.config.loads_on_walls {
            sim.wall_loads = vec![WallLoad::default(); n_walls];
        }
        sim.rebuild_neighbours();
        sim.forces();
        sim.measure_loads();
        sim.density_rate();
        sim.finish_step();
        sim
    }

    /// The changing part of the state, borrowed: what a checkpoint writes, without a copy.
    pub fn view(&self) -> SolverView<'_, V> {
        SolverView {
            fluid: ParticleArraysView::of(&self.fluid, &self.rates),
            t: self.t,
            dt: self.dt,
            steps: self.steps,
            max_speed: self.max_speed,
            stats: self.stats,
            neighbours: self.nb.view(),
            air_labels: self.air.as_ref().map_or(&[], |a| &a.map().labels),
            air_a0: self.air.as_ref().map_or(&[], |a| a.a0()),
            air_phase: self.air_phase.as_ref().map(AirPhase::view),
            left: self.left,
            bodies: self.walls.bodies.free().map(|b| b.state).collect(),
            bodies_at_build: &self.free_at_build,
        }
    }

    /// The changing part of the state, for a checkpoint.
    pub fn save(&self) -> SolverState<V> {
        self.view().to_state()
    }

    /// Takes up a state saved from a simulation of the same case (same particle count); the
    /// next step is then the one the saved run would have taken.
    pub fn restore(&mut self, s: SolverState<V>) -> Result<(), String> {
        if s.fluid.len() as u64 + s.left.particles != self.fluid.len() as u64
            || !s.fluid.consistent()
        {
            return Err(format!(
                "the checkpoint holds {} fluid particles ({} more left the tank), the case sets up {}",
                s.fluid.len(),
                s.left.particles,
                self.fluid.len()
            ));
        }
        let free = self.walls.bodies.free().count();
        if s.bodies.len() != free || s.bodies_at_build.len() != free {
            return Err(format!(
                "the checkpoint holds {} free bodies, the case sets up {free}",
                s.bodies.len()
            ));
        }
        self.left = s.left;
        let n = s.fluid.len();
        self.fluid.p_term.truncate(n);
        self.density_sums.truncate(n);
        s.fluid.restore_into(&mut self.fluid, &mut self.rates);
        (self.t, self.dt, self.steps) = (s.t, s.dt, s.steps);
        self.max_speed = s.max_speed;
        self.stats = s.stats;
        // The lists are rebuilt with the bodies where they stood at the last build (the fluid
        // there too, for what a plate hides), then the bodies go to where they are now.
        let built_at = s.neighbours.built_at;
        let moving = self.walls.bodies.any_moving();
        if moving {
            self.set_free_states(&s.bodies_at_build);
            self.walls.bodies.place(built_at, &mut self.walls.pos);
            self.walls_at_build = self.walls.pos[self.walls.bodies.first..].to_vec();
            self.free_at_build = s.bodies_at_build;
        }
        let plates = self.walls.bodies.plates();
        self.nb
            .restore(s.neighbours, &self.fluid.pos, &self.walls.pos, plates)?;
        if moving {
            self.set_free_states(&s.bodies);
            self.walls.bodies.place(self.t, &mut self.walls.pos);
            self.measure_wall_moves();
        }
        match (&mut self.air, s.air.labels.is_empty()) {
            (Some(air), false) => {
                air.restore(s.air)?;
                self.with_air(|air, spread, nb, _| air.measure(spread, nb));
            }
            (None, true) => {}
            (Some(_), true) => return Err("the checkpoint holds no map of trapped air".into()),
            (None, false) => return Err("the checkpoint holds trapped air the case lacks".into()),
        }
        match (&mut self.air_phase, s.air_phase) {
            (Some(gas), Some(saved)) => gas.restore(saved, &self.fluid, &self.nb, &self.walls)?,
            (None, None) => {}
            (Some(_), None) => return Err("the checkpoint holds no air particles".into()),
            (None, Some(_)) => {
                return Err("the checkpoint holds air particles the case lacks".into());
            }
        }
        Ok(())
    }

    fn set_free_states(&mut self, states: &[RigidState<V>]) {
        for (b, s) in self.walls.bodies.free_mut().zip(states) {
            b.state = *s;
        }
    }

    /// The water's load on each wall particle at the last force evaluation (the bodies' always
    /// with free bodies, every one with `loads_on_walls`; empty otherwise).
    pub fn wall_loads(&self) -> &[WallLoad<V>] {
        &self.wall_loads
    }

    /// Where the free bodies are now, in their order.
    pub fn free_placements(&self) -> Vec<Placement<V>> {
        self.walls.bodies.free().map(Placement::of).collect()
    }

    /// Momentum of the water and of the free bodies [kg m/s per metre of depth] (sequential
    /// sums: the same on any number of threads).
    pub fn momentum(&self) -> V {
        let water: V = self.fluid.vel.iter().copied().sum();
        let bodies: V = self.walls.bodies.free().map(|b| b.momentum()).sum();
        water * self.fluid.mass + bodies
    }

    /// The water's load on the bodies' wall particles (on every wall particle with
    /// `loads_on_walls`) from the force pass just made; nothing without free bodies or force
    /// probes on walls.
    fn measure_loads(&mut self) {
        if self.wall_loads.is_empty() {
            return;
        }
        // Every wall particle for force probes on walls, else the bodies' alone.
        let first = if self.config.loads_on_walls {
            0
        } else {
            self.walls.bodies.first
        };
        self.scheme.wall_loads(
            &self.nb,
            &self.fluid,
            &self.walls,
            first,
            &mut self.wall_loads,
        );
    }

    /// The free bodies' kick with the loads of the half step (the water's, gravity with the
    /// frame's acceleration, springs, contact with the tank), then their second half drift.
    fn kick_bodies(&mut self, dt: f64) {
        if self.wall_loads.is_empty() {
            return;
        }
        self.measure_loads();
        let body_force = V::from_plane(self.body.at(self.t));
        let c = &self.config;
        let (tank, fixed) = ((c.tank, c.roof), (&c.obstacles[..], &c.faces[..]));
        let Walls { pos, bodies, .. } = &mut self.walls;
        // The free bodies' indices in the list. Their particles' velocities are those the
        // bodies were placed with for this half step (Bodies::place).
        let free: Vec<usize> = (0..bodies.list.len())
            .filter(|&k| bodies.list[k].free.is_some())
            .collect();
        let side = |i: usize| {
            let b = &bodies.list[free[i]];
            rigid::ContactSide {
                contact: &self.contacts[i],
                centre: b.free.as_ref().expect("free").state.centre,
                pos: &pos[b.range.clone()],
                vel: &bodies.vel[b.range.clone()],
            }
        };
        let mut loads: Vec<Loads<V>> = (0..free.len())
            .map(|i| {
                let s = side(i);
                let b = &bodies.list[free[i]];
                let body = b.free.as_ref().expect("free");
                water_load(b.range.clone(), pos, &self.wall_loads, s.centre)
                    + Loads::at(body_force * body.mass, s.centre, s.centre)
                    + body.spring_loads()
                    + rigid::tank_contact(s.contact, s.centre, s.pos, s.vel, tank, fixed)
            })
            .collect();
        for i in 0..free.len() {
            for j in i + 1..free.len() {
                let (a, b) = rigid::pair_contact(&side(i), &side(j));
                loads[i] += a;
                loads[j] += b;
            }
        }
        for (&k, loads) in free.iter().zip(loads) {
            let body = bodies.list[k].free.as_mut().expect("free");
            // Held until its release: the water's load is measured, nothing moves it.
            if self.t < body.release {
                continue;
            }
            body.kick(loads, dt);
            body.drift(0.5 * dt);
        }
    }

    /// The air particles (with the `air` effect).
    pub fn air_phase(&self) -> Option<&AirPhase<V>> {
        self.air_phase.as_ref()
    }

    /// The air that cavities hold (with the `entrapped_air` effect).
    pub fn trapped_air(&self) -> Option<&TrappedAir> {
        self.air.as_ref()
    }

    /// Calls `f` with the trapped air, the particles as the kernel spreads them, the neighbour
    /// search and dv/dt, if the case declares `entrapped_air`.
    fn with_air(
        &mut self,
        f: impl FnOnce(&mut TrappedAir, &Spread<AnyKernel>, &Neighbourhood, &mut [DVec2]),
    ) {
        // Trapped air exists only in the plane (a case in space cannot declare it).
        let Some(plane) = self.planar() else { return };
        let Some(air) = &mut plane.air else { return };
        let c = &plane.config;
        let spread = Spread {
            fluid: &plane.fluid,
            walls: &plane.walls,
            rho0: c.eos.rho0,
            kernel: c.kernel.any(c.h, 2),
            support2: 4.0 * c.h * c.h,
        };
        f(air, &spread, &plane.nb, &mut plane.rates.acc);
    }

    /// This simulation as a planar one, if it is one: the way to the effects that exist only in
    /// two dimensions (trapped air, particle shifting), which a case in space cannot declare.
    fn planar(&mut self) -> Option<&mut Simulation<DVec2>> {
        (self as &mut dyn std::any::Any).downcast_mut()
    }

    /// Places the moving bodies at the current time and tells the neighbour search how far their
    /// particles have moved since the lists were built.
    fn place_bodies(&mut self) {
        if self.walls.bodies.place(self.t, &mut self.walls.pos) {
            self.measure_wall_moves();
        }
    }

    fn measure_wall_moves(&mut self) {
        let first = self.walls.bodies.first;
        if self.walls_at_build.is_empty() {
            return;
        }
        let extent = self.walls.pos[first..]
            .iter()
            .zip(&self.walls_at_build)
            .map(|(p, p0)| Extent::of((*p - *p0).as_narrow()))
            .fold(Extent::EMPTY, Extent::merge);
        self.nb.walls_moved(extent);
    }

    pub fn config(&self) -> &SolverConfig<V> {
        &self.config
    }

    /// The body force of the declared effects (gravity, the tank's motion).
    pub fn body(&self) -> &BodyForce {
        &self.body
    }

    /// The instruction set the neighbour loops run on.
    pub fn isa(&self) -> Isa {
        self.scheme.isa()
    }

    /// The same simulation with its loops compiled for `isa` (the same bits: for tests and
    /// measurements of the two builds).
    pub fn with_isa(mut self, isa: Isa) -> Self {
        self.scheme = scheme::assemble(&self.config, isa);
        self
    }

    pub fn neighbourhood(&self) -> &Neighbourhood<V> {
        &self.nb
    }

    /// What the solver's vectors hold in memory now.
    pub fn memory_use(&self) -> MemoryUse {
        let f = &self.fluid;
        let w = &self.walls;
        MemoryUse {
            fluid: vec_bytes(&f.pos)
                + vec_bytes(&f.vel)
                + vec_bytes(&f.rho)
                + vec_bytes(&f.p_term)
                + vec_bytes(&f.id),
            walls: vec_bytes(&w.pos)
                + vec_bytes(&w.mass)
                + vec_bytes(&w.state)
                + w.bodies.heap_bytes()
                + vec_bytes(&self.walls_at_build),
            rates: vec_bytes(&self.rates.acc) + vec_bytes(&self.rates.drho),
            neighbours: self.nb.heap_bytes(),
            scratch: vec_bytes(&self.scratch) + vec_bytes(&self.density_sums),
            air: self.air_phase.as_ref().map_or(0, AirPhase::heap_bytes),
        }
    }

    /// Each fluid particle's pressure from the equation of state at its current density.
    pub fn pressures(&self) -> Vec<f64> {
        (0..self.fluid.len()).map(|i| self.pressure(i)).collect()
    }

    /// Fluid particle i's pressure from the equation of state at its current density.
    pub fn pressure(&self, i: usize) -> f64 {
        self.config.eos.pressure(self.fluid.rho[i])
    }

    /// The power the moving walls deliver to the fluid through pressure [W per metre of depth]:
    /// −Σ_w F_w·v_w over the wall particles (0 if nothing moves).
    pub fn moving_wall_power(&self) -> f64 {
        let bodies = &self.walls.bodies;
        if bodies.vel.is_empty() || !bodies.list.iter().any(|b| b.motion.is_some()) {
            return 0.0;
        }
        // Free bodies exchange energy with the water, counted in theirs: only the prescribed
        // ones work on the system, through pressure (the last force evaluation's, at the
        // particles' positions now). A sequential sum: the same answer on any number of threads.
        let mut loads = vec![WallLoad::default(); self.walls.len()];
        self.scheme
            .wall_loads(&self.nb, &self.fluid, &self.walls, bodies.first, &mut loads);
        -bodies
            .list
            .iter()
            .filter(|b| b.motion.is_some())
            .flat_map(|b| b.range.clone())
            .map(|w| loads[w].pressure.dot(bodies.vel[w]))
            .sum::<f64>()
    }

    /// dv/dt and dρ/dt of the current state's last evaluation.
    pub fn rates(&self) -> &Rates<V> {
        &self.rates
    }

    /// Advances one time step dt (chosen at the end of the previous step).
    pub fn step(&mut self) {
        self.step_with(&mut ());
    }

    /// [`Simulation::step`], adding the time spent in each phase to `times` (for `sphlab bench`).
    /// The numbers are the same as an untimed step's, bit for bit.
    pub fn step_timed(&mut self, times: &mut PhaseTimes) {
        self.step_with(times);
    }

    #[inline(always)]
    fn step_with<C: StepClock>(&mut self, clock: &mut C) {
        clock.start();
        let dt = self.dt;
        let half = 0.5 * dt;
        self.drift_half(half);
        self.t += half;
        self.place_bodies();
        clock.lap(Phase::Integrate);
        self.ensure_neighbours();
        clock.lap(Phase::Neighbours);
        self.forces_with(clock);
        self.kick_bodies(dt);
        // Kick and second half drift in one pass, measuring |v|² and |a|² for the next dt, and
        // how far the particles have moved since the neighbour lists were built.
        let (max_v2, max_a2, out) =
            self.fluid
                .kick_and_drift(&self.rates.acc, &mut self.nb, dt, self.exit);
        if let Some(gas) = &mut self.air_phase {
            gas.kick_and_drift(dt);
        }
        if out {
            self.remove_departed();
        }
        self.relax_velocities(dt);
        self.t += half;
        self.place_bodies();
        clock.lap(Phase::Integrate);
        self.ensure_neighbours();
        clock.lap(Phase::Neighbours);
        self.density_rate();
        clock.lap(Phase::DensityRate);
        let rho0 = self.config.eos.rho0;
        let worst = self
            .fluid
            .rho
            .par_iter_mut()
            .zip(self.rates.drho.par_iter())
            .enumerate()
            .map(|(i, (r, d))| {
                *r += half * *d;
                ((*r / rho0 - 1.0).abs(), i)
            })
            .reduce(|| (0.0, 0), worse_density);
        if let Some(gas) = &mut self.air_phase {
            gas.finish_density(half);
        }
        self.shift(dt);
        self.steps += 1;
        clock.lap(Phase::Integrate);
        self.choose_dt(max_v2, max_a2, worst);
        clock.lap(Phase::TimeStep);
    }

    /// Steps until t reaches `target`, shortening the last step to land on it exactly.
    /// `after_step` sees the state after every step and may stop early with `Break`.
    pub fn advance_to(
        &mut self,
        target: f64,
        mut after_step: impl FnMut(&Simulation<V>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let tolerance = 1e-9 * self.dt.max(1e-12);
        while self.t < target - tolerance {
            self.dt = self.dt.min(target - self.t);
            self.step();
            if (self.t - target).abs() <= tolerance {
                self.t = target;
            }
            after_step(self)?;
        }
        ControlFlow::Continue(())
    }

    /// x ← x + dt/2 v and ρ ← ρ + dt/2 ρ̇, in one pass, adding the move to the displacements
    /// that say when the neighbour lists are stale.
    fn drift_half(&mut self, half: f64) {
        self.fluid.drift_half(&self.rates.drho, &mut self.nb, half);
        if let Some(gas) = &mut self.air_phase {
            gas.drift_half(half);
        }
        let t = self.t;
        for b in self.walls.bodies.free_mut().filter(|b| t >= b.release) {
            b.drift(half);
        }
    }

    /// Drops the particles that have left the tank over its walls from the solver, counting them
    /// and the energy they carry away; the lists are rebuilt without them.
    fn remove_departed(&mut self) {
        let (exit, g) = (self.exit, V::from_plane(self.body.gravity));
        let t = self.t + 0.5 * self.dt;
        let (f, l) = (&self.fluid, &mut self.left);
        let keep: Vec<bool> = f.pos.iter().map(|&x| !exit.passed(x)).collect();
        for i in (0..f.len()).filter(|&i| !keep[i]) {
            if l.particles == 0 {
                l.first = t;
            }
            l.particles += 1;
            l.over_left += u64::from(f.pos[i][0] < exit.left);
            l.energy += f.mass * (0.5 * f.vel[i].length_squared() - g.dot(f.pos[i]));
            l.last = t;
        }
        self.fluid.retain(&mut self.rates, &keep);
        self.density_sums.truncate(self.fluid.len());
        self.rebuild_neighbours();
    }

    /// The water that has left the tank so far.
    pub fn departures(&self) -> Departures {
        self.left
    }

    /// The declared `particle` effects (a damping zone) act on the velocities just kicked.
    fn relax_velocities(&mut self, dt: f64) {
        let effects = &self.config.effects;
        if !effects.has_particle_effects() {
            return;
        }
        let Fluid { pos, vel, .. } = &mut self.fluid;
        pos.par_iter()
            .zip(vel.par_iter_mut())
            .for_each(|(x, v)| *v = effects.relax(*x, *v, dt));
    }

    /// The declared particle shifting, at the step's end (its lists hold the end positions).
    fn shift(&mut self, dt: f64) {
        if self.config.effects.particle_shifting.is_none() {
            return;
        }
        // Particle shifting exists only in the plane (a case in space cannot declare it).
        let Some(plane) = self.planar() else { return };
        let Some(law) = &plane.config.effects.particle_shifting else {
            return;
        };
        let c = &plane.config;
        let step = ShiftStep {
            law,
            kernel: c.kernel,
            h: c.h,
            dx: c.dx,
            dt,
        };
        plane
            .shifting
            .apply(&step, &mut plane.nb, &mut plane.fluid, &plane.walls);
    }

    /// The longest particle shift so far, in units of dx (None without particle shifting).
    pub fn longest_shift(&self) -> Option<f64> {
        let declared = self.config.effects.particle_shifting.is_some();
        declared.then_some(self.shifting.longest)
    }

    /// Rebuilds the neighbour lists if particles may have moved too far since the last build.
    fn ensure_neighbours(&mut self) {
        let air_stale = |g: &AirPhase<V>| g.is_stale(&self.nb);
        if self.nb.is_stale() || self.air_phase.as_ref().is_some_and(air_stale) {
            self.rebuild_neighbours();
        }
    }

    /// Re-sorts the fluid by cell, so that neighbours sit close in memory, and rebuilds the
    /// neighbour lists. Every per-particle array follows its particles. Steps do this themselves
    /// when needed; calling it (as `sphlab bench` does, to time it) changes only the order.
    pub fn rebuild_neighbours(&mut self) {
        let f = &mut self.fluid;
        let order = self.nb.sort(&f.pos);
        // One scratch vector of pairs serves every field: scalars go through it two at a time.
        let s = &mut self.scratch;
        permute(&mut f.pos, order, s);
        permute(&mut f.vel, order, s);
        permute(&mut self.rates.acc, order, s);
        permute_pair(&mut f.rho, &mut self.rates.drho, order, s);
        permute_ids(&mut f.id, order, s);
        let b = &self.walls.bodies;
        self.nb.build_lists(&f.pos, &self.walls.pos, b.plates());
        if b.any_moving() {
            self.nb.built_at = self.t;
            self.walls_at_build.clear();
            self.walls_at_build
                .extend_from_slice(&self.walls.pos[b.first..]);
            self.free_at_build.clear();
            self.free_at_build.extend(b.free().map(|f| f.state));
        }
        if let Some(gas) = &mut self.air_phase {
            gas.rebuild(&self.fluid, &self.nb, &self.walls);
        }
    }

    fn forces(&mut self) {
        self.forces_with(&mut ());
    }

    /// Pressures (fluid and walls), then accelerations: the scheme's force pass in two timed parts.
    #[inline(always)]
    fn forces_with<C: StepClock>(&mut self, clock: &mut C) {
        let body = V::from_plane(self.body.at(self.t));
        self.scheme
            .pressures(body, &self.nb, &mut self.fluid, &mut self.walls);
        if let Some(gas) = &mut self.air_phase {
            gas.pressures(body, &self.fluid, &self.walls);
        }
        clock.lap(Phase::WallPressure);
        self.scheme.accelerations(
            body,
            &self.nb,
            &self.fluid,
            &self.walls,
            &mut self.rates.acc,
        );
        if let Some(gas) = &mut self.air_phase {
            gas.accelerations(body, &self.fluid, &self.walls, &mut self.rates.acc);
        }
        let step = self.steps;
        self.with_air(|air, spread, nb, acc| air.act(step, spread, nb, acc));
        clock.lap(Phase::Forces);
    }

    fn density_rate(&mut self) {
        let body = V::from_plane(self.body.at(self.t));
        self.scheme.density_rate(
            body,
            &self.nb,
            &self.fluid,
            &self.walls,
            &mut self.density_sums,
            &mut self.rates.drho,
        );
        if let Some(gas) = &mut self.air_phase {
            gas.density_rates(body, &self.fluid, &self.walls, &mut self.rates.drho);
        }
    }

    /// [`Simulation::choose_dt`] for a state that a step did not just measure (the first one).
    fn finish_step(&mut self) {
        let rho0 = self.config.eos.rho0;
        let max_v2 = self
            .fluid
            .vel
            .par_iter()
            .map(|v| v.length_squared())
            .reduce(|| 0.0, f64::max);
        let max_a2 = self
            .rates
            .acc
            .par_iter()
            .map(|a| a.length_squared())
            .reduce(|| 0.0, f64::max);
        let worst = self
            .fluid
            .rho
            .par_iter()
            .enumerate()
            .map(|(i, &r)| ((r / rho0 - 1.0).abs(), i))
            .reduce(|| (0.0, 0), worse_density);
        if let Some(gas) = &mut self.air_phase {
            gas.measure();
        }
        self.choose_dt(max_v2, max_a2, worst);
    }

    /// Chooses the next dt (Monaghan 1992 §10: acoustic and force limits) from the state's
    /// largest |v|², |a|² and |ρ/ρ0 − 1| (with its particle), and updates the statistics.
    fn choose_dt(&mut self, max_v2: f64, max_a2: f64, (max_err, worst): (f64, usize)) {
        let rho0 = self.config.eos.rho0;
        let (h, c0) = (self.config.h, self.config.c0);
        self.max_speed = max_v2.sqrt();
        let acoustic = self.config.cfl * h / (c0 + self.max_speed);
        let force = 0.25 * (h / max_a2.sqrt().max(1e-300)).sqrt();
        let air = self
            .air_phase
            .as_ref()
            .map_or(f64::INFINITY, |g| g.dt_limit(self.config.cfl, h));
        self.dt = acoustic.min(force).min(self.effects_dt_limit).min(air);
        self.stats.dt_min = self.stats.dt_min.min(self.dt);
        self.stats.dt_max = self.stats.dt_max.max(self.dt);
        if max_err > self.stats.max_density_error {
            self.stats.max_density_error = max_err;
            self.stats.worst_density = DensityExtreme {
                deviation: self.fluid.rho[worst] / rho0 - 1.0,
                id: self.fluid.id[worst],
                pos: self.fluid.pos[worst],
                t: self.t,
            };
        }
    }
}

/// The water's load on the wall particles `range` (at `pos`), its moment about `centre`: the
/// pressure and viscous parts each summed in particle order about the origin (the same answer
/// on any number of threads), then added and moved.
fn water_load<V: Vector>(
    range: std::ops::Range<usize>,
    pos: &[V],
    per_wall: &[WallLoad<V>],
    centre: V,
) -> Loads<V> {
    let (mut pressure, mut viscous) = (Loads::default(), Loads::default());
    for w in range {
        pressure += Loads::at(per_wall[w].pressure, pos[w], V::ZERO);
        viscous += Loads::at(per_wall[w].viscous, pos[w], V::ZERO);
    }
    (pressure + viscous).moved(V::ZERO, centre)
}

/// Each free body's contact with the tank: as stiff as the water (ρ0 c0², see [`Contact`]), and
/// damped critically for one particle's share of the body's mass.
fn contacts<V: Vector>(walls: &Walls<V>, config: &SolverConfig<V>) -> Vec<Contact> {
    let k = config.eos.rho0 * config.c0 * config.c0;
    walls
        .bodies
        .list
        .iter()
        .filter_map(|b| {
            b.free.as_ref().map(|f| Contact {
                stiffness: k,
                damping: 2.0 * (k * f.mass / b.range.len() as f64).sqrt(),
                friction: f.friction,
                reach: rigid::CONTACT_REACH * config.dx,
                pair_reach: (rigid::CONTACT_REACH + 0.5) * config.dx,
            })
        })
        .collect()
}

/// The step that resolves a free body's bounce on a face: half of 1/ω, ω² = k n / M with n ≈
/// 2 √N of its N particles touching (one face of a compact body), so that a contact lasts some
/// six steps.
fn contact_dt_limit<V: Vector>(walls: &Walls<V>, contacts: &[Contact]) -> f64 {
    walls
        .bodies
        .list
        .iter()
        .filter(|b| b.free.is_some())
        .zip(contacts)
        .map(|(b, c)| {
            let f = b.free.as_ref().expect("filtered");
            let touching = 2.0 * (b.range.len() as f64).sqrt();
            0.5 * (f.mass / (c.stiffness * touching)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The larger |ρ/ρ0 − 1| of two (value, particle) pairs, ties to the lower index so that the
/// answer does not depend on how the reduction was split between threads.
fn worse_density(a: (f64, usize), b: (f64, usize)) -> (f64, usize) {
    if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
        b
    } else {
        a
    }
}
