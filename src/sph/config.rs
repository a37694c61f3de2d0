//! What the solver is told besides the particles: the declared effects and the numerical choices.

use super::effects::{EffectsSpec, Tait, TermContext};
use super::kernel::KernelKind;
use super::space::Vector;
use glam::DVec2;

/// Everything the solver needs besides the particles.
#[derive(Clone, Debug)]
pub struct SolverConfig<V: Vector = DVec2> {
    /// The declared effects with their parameters: the scheme computes exactly these.
    pub effects: EffectsSpec,
    /// The equation of state (from the declared pressure effect).
    pub eos: Tait,
    pub kernel: KernelKind,
    /// Smoothing length h [m].
    pub h: f64,
    /// Speed of sound c0 [m/s].
    pub c0: f64,
    /// Walls also act through the viscous terms (no-slip); otherwise they are free-slip.
    pub no_slip: bool,
    /// Courant number of the acoustic limit dt ≤ cfl · h / (c0 + |v|max).
    pub cfl: f64,
    /// Box the neighbour grid covers (particles outside still work, only slower).
    pub bounds: (V, V),
    /// The tank's inside, [x0, x1, y0, y1] [m], and whether a roof closes it.
    pub tank: [f64; 4],
    pub roof: bool,
    /// Particle spacing [m].
    pub dx: f64,
    /// The background pressure both phases add with air particles [Pa]; 0 without.
    pub background_pressure: f64,
    /// Measure the water's load on every wall particle at every force evaluation (for force
    /// probes on the tank's walls, obstacles and plates), not only on free bodies.
    pub loads_on_walls: bool,
    /// The fixed rectangular obstacles, [x0, x1, y0, y1] each, which free bodies meet by
    /// contact.
    pub obstacles: Vec<[f64; 4]>,
    /// The faces [a, b] of fixed polygons (a bed) that free bodies meet by contact, the water
    /// on their right going from a to b.
    pub faces: Vec<[V; 2]>,
}

impl<V: Vector> SolverConfig<V> {
    /// The two-phase background pressure p_b [Pa] (0 without air particles).
    pub fn background_pressure(&self) -> f64 {
        self.background_pressure
    }

    /// What the effects' pair terms and limits are built from.
    pub fn terms(&self) -> TermContext {
        TermContext {
            h: self.h,
            c0: self.c0,
            rho0: self.eos.rho0,
        }
    }
}
