//! Density diffusion ("delta-SPH"), which removes the high-frequency pressure noise of plain
//! weakly-compressible SPH.

use super::{DensityEffect, DensityTerm, Effect, EffectInfo, Invalid, Pair, TermContext};
use super::non_negative;
use crate::sph::space::Vector;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "dρ_i/dt += 2 δ h c0 Σ_j (ρ_j − ρ_i − ρ0 g·r_ji/c0²) (r_ji·∇_i W_ij) / |r_ij|² V_j"
    };
}

#[doc = concat!(
    "`[effects.density_diffusion]` (Molteni & Colagrossi 2009, Comput. Phys. Commun. 180, eq. 12): ",
    equation!(),
    ", with the hydrostatic part of ρ_j − ρ_i removed (Fourtakas et al. 2019, Comput. Fluids 190, \
     eq. 9, linearised: Δρ_H = ρ0 (g·r_ji) / c0²) so that a fluid at rest under gravity stays at \
     rest instead of being diffused towards uniform density."
)]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityDiffusion {
    /// delta-SPH coefficient (Molteni & Colagrossi 2009: 0.1).
    pub delta: f64,
}

impl Effect for DensityDiffusion {
    const INFO: EffectInfo = EffectInfo {
        name: "density_diffusion",
        label: "density diffusion",
        short: "δ-SPH",
        summary: "δ-SPH: diffuses density differences, which removes pressure noise",
        equation: equation!(),
        source: "Molteni & Colagrossi 2009, eq. 12; Fourtakas et al. 2019, eq. 9",
        switch: Some('e'),
        required: None,
    };

    fn validate(&self) -> Result<(), Invalid> {
        non_negative("delta", self.delta)
    }

    fn values(&self) -> String {
        format!("δ = {}", self.delta)
    }
}

impl DensityEffect for DensityDiffusion {
    type Term = DeltaSph;
    fn term(&self, ctx: &TermContext) -> DeltaSph {
        DeltaSph {
            two_delta_h_c0: 2.0 * self.delta * ctx.h * ctx.c0,
            rho0_over_c02: ctx.rho0 / (ctx.c0 * ctx.c0),
        }
    }
}

#[doc = concat!("The density diffusion's pair term: ", equation!(), ".")]
#[derive(Clone, Copy, Debug)]
pub struct DeltaSph {
    two_delta_h_c0: f64,
    rho0_over_c02: f64,
}

impl DensityTerm for DeltaSph {
    #[inline(always)]
    fn drho<V: Vector>(&self, p: &Pair<V>, body: V) -> (f64, f64) {
        // ψ_ij = ρ_j − ρ_i − ρ0 g·r_ji/c0² is antisymmetric and so is r_ji·∇_i W_ij/|r_ij|² =
        // −W'/r: i's term is s/ρ_j and j's −s/ρ_i, with one division for both.
        let dynamic = p.rho_j - p.rho_i + self.rho0_over_c02 * body.dot(p.r);
        let s = self.two_delta_h_c0 * dynamic * (-p.grad_factor) * p.mass_j;
        let inv = 1.0 / (p.rho_i * p.rho_j);
        (s * p.rho_i * inv, -(s * p.rho_j * inv))
    }
}
