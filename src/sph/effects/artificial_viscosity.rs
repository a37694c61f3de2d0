//! Monaghan's artificial viscosity: a bulk viscosity between approaching particles that damps
//! the noise of the pressure force and keeps impacts stable.

use super::{Effect, EffectInfo, Invalid, MomentumEffect, MomentumTerm, Pair, TermContext};
use super::non_negative;
use crate::sph::space::Vector;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "dv_i/dt += −Σ_j m_j Π_ij ∇_i W_ij, Π_ij = −α c0 h (v_ij·r_ij) / (ρ̄_ij (r_ij² + 0.01 h²)) \
         for approaching pairs (v_ij·r_ij < 0), else 0"
    };
}

#[doc = concat!(
    "`[effects.artificial_viscosity]` (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, eq. 4.2): ",
    equation!(),
    "."
)]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosity {
    /// Monaghan's alpha (dimensionless).
    pub alpha: f64,
}

impl Effect for ArtificialViscosity {
    const INFO: EffectInfo = EffectInfo {
        name: "artificial_viscosity",
        label: "artificial viscosity",
        short: "art.visc",
        summary: "Monaghan's viscosity between approaching particles, against noise and for impacts",
        equation: equation!(),
        source: "Monaghan 1992, eq. 4.2",
        switch: Some('v'),
        required: None,
    };

    fn validate(&self) -> Result<(), Invalid> {
        non_negative("alpha", self.alpha)
    }

    fn values(&self) -> String {
        format!("α = {}", self.alpha)
    }
}

impl MomentumEffect for ArtificialViscosity {
    type Term = Monaghan;
    fn term(&self, ctx: &TermContext) -> Monaghan {
        Monaghan {
            alpha_c0_h: self.alpha * ctx.c0 * ctx.h,
            eps2: 0.01 * ctx.h * ctx.h,
        }
    }
}

#[doc = concat!("The artificial viscosity's pair term: ", equation!(), ".")]
#[derive(Clone, Copy, Debug)]
pub struct Monaghan {
    alpha_c0_h: f64,
    eps2: f64,
}

impl MomentumTerm for Monaghan {
    #[inline(always)]
    fn acc<V: Vector>(&self, p: &Pair<V>) -> V {
        // Receding pairs (v·r ≥ 0) contribute an exact zero: min instead of a branch, which
        // the processor would mispredict for about half the pairs.
        let vr = p.v_ij.dot(p.r).min(0.0);
        let pi = -self.alpha_c0_h * vr / ((p.r2 + self.eps2) * 0.5 * (p.rho_i + p.rho_j));
        p.grad * (-p.mass_j * pi)
    }
}
