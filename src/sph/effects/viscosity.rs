//! Viscous forces.

use super::{MomentumTerm, Pair};
use glam::DVec2;

/// Monaghan's artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, eq. 4.2):
/// a_i += −Σ m_j Π_ij ∇_i W_ij, Π_ij = −α c0 h (v_ij·r_ij) / (ρ̄_ij (r² + 0.01 h²)) when the pair
/// approaches (v_ij·r_ij < 0), zero otherwise.
#[derive(Clone, Copy, Debug)]
pub struct ArtificialViscosity {
    alpha_c0_h: f64,
    eps2: f64,
}

impl ArtificialViscosity {
    pub fn new(alpha: f64, c0: f64, h: f64) -> Self {
        Self {
            alpha_c0_h: alpha * c0 * h,
            eps2: 0.01 * h * h,
        }
    }
}

impl MomentumTerm for ArtificialViscosity {
    #[inline(always)]
    fn acc(&self, p: &Pair) -> DVec2 {
        // Receding pairs (v·r ≥ 0) contribute an exact zero: min instead of a branch, which
        // the processor would mispredict for about half the pairs.
        let vr = p.v_ij.dot(p.r).min(0.0);
        let pi = -self.alpha_c0_h * vr / ((p.r2 + self.eps2) * 0.5 * (p.rho_i + p.rho_j));
        -p.mass_j * pi * p.grad
    }
}

/// Laminar viscosity (Morris, Fox & Zhu 1997, J. Comput. Phys. 136, eq. 8, in the form of Lo &
/// Shao 2002): a_i += Σ m_j 4ν (r_ij·∇_i W_ij) / ((ρ_i + ρ_j)(r² + 0.01 h²)) v_ij.
#[derive(Clone, Copy, Debug)]
pub struct LaminarViscosity {
    four_nu: f64,
    eps2: f64,
}

impl LaminarViscosity {
    pub fn new(nu: f64, h: f64) -> Self {
        Self {
            four_nu: 4.0 * nu,
            eps2: 0.01 * h * h,
        }
    }
}

impl MomentumTerm for LaminarViscosity {
    #[inline(always)]
    fn acc(&self, p: &Pair) -> DVec2 {
        let f =
            p.mass_j * self.four_nu * p.r.dot(p.grad) / ((p.rho_i + p.rho_j) * (p.r2 + self.eps2));
        f * p.v_ij
    }
}
