//! Particle storage as structure of arrays: each field is one contiguous vector, so the hot
//! loops stream through memory.

use super::bodies::Bodies;
use super::neighbours::{Extent, Neighbourhood};
use super::space::Vector;
use glam::DVec2;
use rayon::prelude::*;

/// The water. All fluid particles carry the same mass ρ0·dx².
#[derive(Clone, Debug, Default)]
pub struct Fluid<V: Vector = DVec2> {
    pub pos: Vec<V>,
    pub vel: Vec<V>,
    pub rho: Vec<f64>,
    /// p/ρ² with p from the equation of state, the pressure term of the momentum equation,
    /// refreshed before each force evaluation (it is only read by the force pass, so a re-sort
    /// does not carry it along). The pressure itself is not stored: whoever needs it takes it
    /// from ρ ([`crate::sph::Simulation::pressures`]), which also keeps it current.
    pub p_term: Vec<f64>,
    /// Identity given at set-up, kept through the re-sorting by cell.
    pub id: Vec<u32>,
    pub mass: f64,
}

impl<V: Vector> Fluid<V> {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// x ← x + dt/2 v and ρ ← ρ + dt/2 ρ̇ of one set of particles (the water, or the air), in one
    /// pass, adding the move to the displacements that say when its neighbour lists are stale.
    pub fn drift_half(&mut self, drho: &[f64], nb: &mut Neighbourhood<V>, half: f64) {
        let Fluid { pos, vel, rho, .. } = self;
        let moved = pos
            .par_iter_mut()
            .zip(rho.par_iter_mut())
            .zip(vel.par_iter().zip(drho.par_iter()))
            .zip(nb.displacements_mut().par_iter_mut())
            .map(|(((x, r), (v, drho)), d)| {
                let step = *v * half;
                *x += step;
                *r += half * *drho;
                *d += step.as_narrow();
                Extent::of(*d)
            })
            .reduce(|| Extent::EMPTY, Extent::merge);
        nb.moved(moved);
    }

    /// The kick v ← v + dt a and the second half drift x ← x + dt/2 v of one set of particles, in
    /// one pass, measuring the largest |v|² and |a|² (for the next dt) and the displacements, and
    /// whether a particle went out over the top of the tank's walls (see [`Exit`]).
    pub fn kick_and_drift(
        &mut self,
        acc: &[V],
        nb: &mut Neighbourhood<V>,
        dt: f64,
        exit: Exit,
    ) -> (f64, f64, bool) {
        let half = 0.5 * dt;
        let Fluid { pos, vel, .. } = self;
        let (max_v2, max_a2, moved, out) = pos
            .par_iter_mut()
            .zip(vel.par_iter_mut())
            .zip(acc.par_iter())
            .zip(nb.displacements_mut().par_iter_mut())
            .map(|(((x, v), a), d)| {
                *v += *a * dt;
                let step = *v * half;
                *x += step;
                *d += step.as_narrow();
                let out = exit.passed(*x);
                (v.length_squared(), a.length_squared(), Extent::of(*d), out)
            })
            .reduce(
                || (0.0, 0.0, Extent::EMPTY, false),
                |a, b| {
                    let moved = Extent::merge(a.2, b.2);
                    (a.0.max(b.0), a.1.max(b.1), moved, a.3 || b.3)
                },
            );
        nb.moved(moved);
        (max_v2, max_a2, out)
    }

    /// Keeps the particles whose flag in `keep` is set, in their order, in the set and in
    /// `rates`. Sequential: the same on any number of threads.
    pub fn retain(&mut self, rates: &mut Rates<V>, keep: &[bool]) {
        fn retain<T>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().expect("one flag per particle"));
        }
        retain(&mut self.pos, keep);
        retain(&mut self.vel, keep);
        retain(&mut self.rho, keep);
        retain(&mut self.p_term, keep);
        retain(&mut self.id, keep);
        retain(&mut rates.acc, keep);
        retain(&mut rates.drho, keep);
    }
}

/// Where water leaves a tank that has no roof: over the top of one of its side walls. A particle
/// above the walls' top and beyond a wall's inner face has left the tank (it flies over the wall,
/// or lies on its top): physics, not a numerical failure. One that goes through a wall below its
/// top stays a failure of the health check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exit {
    /// The side walls' inner faces [m].
    pub left: f64,
    pub right: f64,
    /// The walls' top [m]; ∞ for a closed tank, which no water leaves.
    pub top: f64,
}

impl Exit {
    /// A closed tank.
    pub const NONE: Exit = Exit {
        left: f64::NEG_INFINITY,
        right: f64::INFINITY,
        top: f64::INFINITY,
    };

    /// Whether a particle at `x` has left the tank.
    #[inline(always)]
    pub fn passed<V: Vector>(&self, x: V) -> bool {
        x.up() > self.top && (x[0] < self.left || x[0] > self.right)
    }
}

/// The water that has left the tank over its walls so far (see [`Exit`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Departures {
    pub particles: u64,
    /// Of those, how many went over the left wall (the others over the right one).
    pub over_left: u64,
    /// Their kinetic + potential energy when they left, Σ m (|v|²/2 − g·x) [J per metre].
    pub energy: f64,
    /// When the first and the last left [s] (0 while none has).
    pub first: f64,
    pub last: f64,
}

/// Time derivatives of the fluid state, from one force evaluation.
#[derive(Clone, Debug, Default)]
pub struct Rates<V: Vector = DVec2> {
    pub acc: Vec<V>,
    pub drho: Vec<f64>,
}

/// One particle set's changing arrays (the water's, or the air's) in their current cell-sorted
/// order, with the rates of the last force evaluation: what a checkpoint keeps of each set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleArrays<V: Vector = DVec2> {
    pub pos: Vec<V>,
    pub vel: Vec<V>,
    pub rho: Vec<f64>,
    pub id: Vec<u32>,
    pub acc: Vec<V>,
    pub drho: Vec<f64>,
}

/// [`ParticleArrays`] borrowed, from a running simulation or a saved state.
#[derive(Clone, Copy, Debug)]
pub struct ParticleArraysView<'a, V: Vector = DVec2> {
    pub pos: &'a [V],
    pub vel: &'a [V],
    pub rho: &'a [f64],
    pub id: &'a [u32],
    pub acc: &'a [V],
    pub drho: &'a [f64],
}

impl<'a, V: Vector> ParticleArraysView<'a, V> {
    pub fn of(set: &'a Fluid<V>, rates: &'a Rates<V>) -> Self {
        Self {
            pos: &set.pos,
            vel: &set.vel,
            rho: &set.rho,
            id: &set.id,
            acc: &rates.acc,
            drho: &rates.drho,
        }
    }

    pub fn to_owned(&self) -> ParticleArrays<V> {
        ParticleArrays {
            pos: self.pos.to_vec(),
            vel: self.vel.to_vec(),
            rho: self.rho.to_vec(),
            id: self.id.to_vec(),
            acc: self.acc.to_vec(),
            drho: self.drho.to_vec(),
        }
    }
}

impl<V: Vector> ParticleArrays<V> {
    pub fn view(&self) -> ParticleArraysView<'_, V> {
        ParticleArraysView {
            pos: &self.pos,
            vel: &self.vel,
            rho: &self.rho,
            id: &self.id,
            acc: &self.acc,
            drho: &self.drho,
        }
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Whether every array holds one entry per particle.
    pub fn consistent(&self) -> bool {
        let n = self.len();
        let lengths = [
            self.vel.len(),
            self.rho.len(),
            self.id.len(),
            self.acc.len(),
        ];
        lengths.iter().chain([&self.drho.len()]).all(|&l| l == n)
    }

    /// Puts the arrays back into the set and its rates.
    pub fn restore_into(self, set: &mut Fluid<V>, rates: &mut Rates<V>) {
        (set.pos, set.vel, set.rho, set.id) = (self.pos, self.vel, self.rho, self.id);
        (rates.acc, rates.drho) = (self.acc, self.drho);
    }
}

/// Wall particles (tank walls, obstacles, plates), several layers deep. Their pressure, density
/// and ghost velocity are extrapolated from the fluid before each force evaluation. The tank's
/// walls come first; the particles of bodies (which may move) follow, see [`Bodies`].
#[derive(Clone, Debug, Default)]
pub struct Walls<V: Vector = DVec2> {
    pub pos: Vec<V>,
    pub mass: Vec<f64>,
    /// What the fluid around each wall particle implies, read together by the force loop.
    pub state: Vec<WallState<V>>,
    /// Obstacles and plates with their motions; empty for a plain tank.
    pub bodies: Bodies<V>,
}

/// A wall particle's extrapolated values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallState<V: Vector = DVec2> {
    pub p: f64,
    pub rho: f64,
    /// p/ρ², what the momentum equation reads.
    pub p_term: f64,
    /// Velocity the fluid sees in viscous terms (no-slip: mirrored fluid velocity).
    pub ghost_vel: V,
}

impl<V: Vector> WallState<V> {
    /// No fluid near: no pressure, reference density, at rest.
    pub fn at_rest(rho0: f64) -> Self {
        Self {
            p: 0.0,
            rho: rho0,
            p_term: 0.0,
            ghost_vel: V::ZERO,
        }
    }
}

impl<V: Vector> Walls<V> {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}
