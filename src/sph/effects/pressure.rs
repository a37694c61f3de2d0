//! Pressure: Tait's equation of state (paper eq. 3) and the symmetric pressure gradient of the
//! momentum equation (paper eq. 7), which the fused loop of the scheme sums over neighbours.

use super::{Effect, EffectInfo, Invalid, StateEffect};
use crate::sph::space::Vector;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "dv_i/dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij (paper eq. 7), \
         p = B ((ρ/ρ0)^γ − 1) with B = ρ0 c0²/γ (paper eq. 3)"
    };
}

#[doc = concat!("`[effects.pressure]`: ", equation!(), ".")]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pressure {
    /// Tait exponent (paper eq. 3: 7).
    pub gamma: f64,
}

impl Effect for Pressure {
    const INFO: EffectInfo = EffectInfo {
        name: "pressure",
        label: "pressure",
        short: "pressure",
        summary: "weakly-compressible pressure from the density (Tait) and its force",
        equation: equation!(),
        source: "Doring et al., eqs. 3 and 7; Tait in SPH: Monaghan 1994",
        switch: None,
        required: Some("a weakly-compressible fluid needs its equation of state"),
    };

    fn validate(&self) -> Result<(), Invalid> {
        if self.gamma >= 1.0 && self.gamma.is_finite() {
            Ok(())
        } else {
            Err(("gamma".into(), format!("must be ≥ 1, got {}", self.gamma)))
        }
    }

    fn values(&self) -> String {
        format!("γ = {}", self.gamma)
    }
}

impl StateEffect for Pressure {
    fn equation_of_state(&self, rho0: f64, c0: f64) -> Tait {
        Tait::new(rho0, c0, self.gamma)
    }
}

/// One neighbour's share of −dv_i/dt from pressure, m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij (paper
/// eq. 7), with `p_term` = p/ρ².
#[inline(always)]
pub fn pair_force<V: Vector>(mass_j: f64, p_term_i: f64, p_term_j: f64, grad: V) -> V {
    grad * (mass_j * (p_term_i + p_term_j))
}

/// How the momentum equation pairs two particles' pressures. What each particle carries into
/// the pair term is computed once per particle ([`PressureForm::carried`]).
pub trait PressureForm: Copy + Send + Sync + 'static {
    /// What a particle of pressure p (background included) and density ρ carries.
    fn carried(p: f64, rho: f64) -> f64;
    /// One neighbour's share of −dv_i/dt from what i and j carry.
    fn pair<V: Vector>(
        mass_j: f64,
        carried_i: f64,
        carried_j: f64,
        rho_i: f64,
        rho_j: f64,
        grad: V,
    ) -> V;
}

/// The paper's form for one phase: m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij (eq. 7).
#[derive(Clone, Copy, Debug)]
pub struct Symmetric;

impl PressureForm for Symmetric {
    #[inline(always)]
    fn carried(p: f64, rho: f64) -> f64 {
        p / (rho * rho)
    }
    #[inline(always)]
    fn pair<V: Vector>(mass_j: f64, p_term_i: f64, p_term_j: f64, _: f64, _: f64, grad: V) -> V {
        pair_force(mass_j, p_term_i, p_term_j, grad)
    }
}

/// The two-phase form of Colagrossi & Landrini (2003, eq. 11): m_j (P_i + P_j)/(ρ_i ρ_j) ∇_i W_ij
/// = V_j (P_i + P_j)/ρ_i ∇_i W_ij. With a background pressure p_b in P it is the form that stays
/// right: the symmetric one adds 2 p_b ∇ρ/ρ² to dv/dt, which under gravity makes the water
/// softer by 2 p_b/(ρ c0²) (24% in the still-water tank with air's default p_b).
#[derive(Clone, Copy, Debug)]
pub struct TwoPhase;

impl PressureForm for TwoPhase {
    #[inline(always)]
    fn carried(p: f64, _: f64) -> f64 {
        p
    }
    #[inline(always)]
    fn pair<V: Vector>(mass_j: f64, p_i: f64, p_j: f64, rho_i: f64, rho_j: f64, grad: V) -> V {
        grad * (mass_j * (p_i + p_j) / (rho_i * rho_j))
    }
}

/// p = B ((ρ/ρ0)^γ − 1), B = ρ0 c0² / γ so that c0 is the sound speed at rest (paper eq. 3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    pub rho0: f64,
    pub gamma: f64,
    pub b: f64,
}

impl Tait {
    pub fn new(rho0: f64, c0: f64, gamma: f64) -> Self {
        Self {
            rho0,
            gamma,
            b: rho0 * c0 * c0 / gamma,
        }
    }

    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        let ratio = rho / self.rho0;
        // γ = 7 (the paper's) by repeated multiplication: powf costs several times more.
        let pow = if self.gamma == 7.0 {
            let r2 = ratio * ratio;
            r2 * r2 * r2 * ratio
        } else {
            ratio.powf(self.gamma)
        };
        self.b * (pow - 1.0)
    }

    /// The inverse of [`Tait::pressure`].
    #[inline(always)]
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.b).max(0.0).powf(1.0 / self.gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_and_sound_speed() {
        let eos = Tait::new(1000.0, 20.0, 7.0);
        assert_eq!(eos.pressure(1000.0), 0.0);
        for p in [-500.0, 0.0, 1234.5, 1e5] {
            assert!((eos.pressure(eos.density(p)) - p).abs() < 1e-6 * (1.0 + p.abs()));
        }
        // dp/dρ at ρ0 is c0².
        let e = 1e-4;
        let c2 = (eos.pressure(1000.0 + e) - eos.pressure(1000.0 - e)) / (2.0 * e);
        assert!((c2 - 400.0).abs() < 1e-3);
        // The γ = 7 shortcut agrees with the general power.
        let general = Tait::new(1000.0, 20.0, 7.000_000_000_001);
        assert!((eos.pressure(1013.0) - general.pressure(1013.0)).abs() < 1e-3);
    }
}
