//! Laminar (physical) viscosity of the water.

use super::{Effect, EffectInfo, Invalid, MomentumEffect, MomentumTerm, Pair, TermContext};
use super::non_negative;
use crate::sph::space::Vector;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "dv_i/dt += Σ_j m_j 4ν (r_ij·∇_i W_ij) / ((ρ_i + ρ_j)(r_ij² + 0.01 h²)) v_ij"
    };
}

#[doc = concat!(
    "`[effects.laminar_viscosity]` (Morris, Fox & Zhu 1997, J. Comput. Phys. 136, eq. 8, in the \
     form of Lo & Shao 2002): ",
    equation!(),
    "."
)]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaminarViscosity {
    /// Kinematic viscosity [m²/s].
    pub nu: f64,
}

impl Effect for LaminarViscosity {
    const INFO: EffectInfo = EffectInfo {
        name: "laminar_viscosity",
        label: "laminar viscosity",
        short: "lam.visc",
        summary: "the water's physical viscosity (Morris et al. 1997)",
        equation: equation!(),
        source: "Morris, Fox & Zhu 1997, eq. 8; Lo & Shao 2002",
        switch: Some('l'),
        required: None,
    };

    fn validate(&self) -> Result<(), Invalid> {
        non_negative("nu", self.nu)
    }

    fn values(&self) -> String {
        format!("ν = {} m²/s", self.nu)
    }

    /// Morris et al. 1997, eq. 15: dt ≤ 0.125 h²/ν.
    fn dt_limit(&self, ctx: &TermContext) -> f64 {
        0.125 * ctx.h * ctx.h / self.nu
    }
}

impl MomentumEffect for LaminarViscosity {
    type Term = Morris;
    fn term(&self, ctx: &TermContext) -> Morris {
        Morris {
            four_nu: 4.0 * self.nu,
            eps2: 0.01 * ctx.h * ctx.h,
        }
    }
}

#[doc = concat!("The laminar viscosity's pair term: ", equation!(), ".")]
#[derive(Clone, Copy, Debug)]
pub struct Morris {
    four_nu: f64,
    eps2: f64,
}

impl MomentumTerm for Morris {
    #[inline(always)]
    fn acc<V: Vector>(&self, p: &Pair<V>) -> V {
        let f =
            p.mass_j * self.four_nu * p.r.dot(p.grad) / ((p.rho_i + p.rho_j) * (p.r2 + self.eps2));
        p.v_ij * f
    }
}
