//! Density diffusion ("delta-SPH"), which removes the high-frequency pressure noise of plain
//! weakly-compressible SPH.

use super::{DensityTerm, Pair};
use glam::DVec2;

/// Molteni & Colagrossi (2009, Comput. Phys. Commun. 180, eq. 12):
/// dρ_i/dt += 2 δ h c0 Σ_j (ρ_j − ρ_i) (r_ji·∇_i W_ij) / |r_ij|² V_j,
/// with the hydrostatic part of ρ_j − ρ_i removed (Fourtakas et al. 2019, Comput. Fluids 190,
/// eq. 9, linearised: Δρ_H = ρ0 (g·r_ji) / c0²) so that a fluid at rest under gravity stays at
/// rest instead of being diffused towards uniform density.
#[derive(Clone, Copy, Debug)]
pub struct DeltaSph {
    two_delta_h_c0: f64,
    rho0_over_c02: f64,
}

impl DeltaSph {
    pub fn new(delta: f64, h: f64, c0: f64, rho0: f64) -> Self {
        Self {
            two_delta_h_c0: 2.0 * delta * h * c0,
            rho0_over_c02: rho0 / (c0 * c0),
        }
    }
}

impl DensityTerm for DeltaSph {
    #[inline(always)]
    fn drho(&self, p: &Pair, body: DVec2) -> f64 {
        // ρ_j − ρ_i minus its hydrostatic value (ρ0/c0²) g·(r_j − r_i) = −(ρ0/c0²) g·r_ij.
        let dynamic = p.rho_j - p.rho_i + self.rho0_over_c02 * body.dot(p.r);
        // (r_ji·∇_i W_ij) / |r_ij|² = −grad_factor: no division needed.
        self.two_delta_h_c0 * dynamic * (-p.grad_factor) * (p.mass_j / p.rho_j)
    }
}
