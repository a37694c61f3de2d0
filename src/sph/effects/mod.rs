//! The physical effects a case can declare. Each pairwise effect is a small type implementing
//! [`MomentumTerm`] or [`DensityTerm`]; the unit type `()` stands for "not declared" and compiles
//! to nothing, so the fused neighbour loop of [`crate::sph::scheme`] carries no branch for
//! effects a case does not ask for.

pub mod body_force;
pub mod density_diffusion;
pub mod pressure;
pub mod viscosity;

use glam::DVec2;

pub use body_force::BodyForce;
pub use density_diffusion::DeltaSph;
pub use pressure::Tait;
pub use viscosity::{ArtificialViscosity, LaminarViscosity};

/// What a fluid particle i sees of one neighbour j (fluid or wall) inside the kernel support.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// r_i − r_j
    pub r: DVec2,
    /// |r_i − r_j|²
    pub r2: f64,
    /// ∇_i W_ij
    pub grad: DVec2,
    /// W'(r)/r: ∇_i W_ij = r · grad_factor
    pub grad_factor: f64,
    /// v_i − v_j (for a wall: its ghost velocity)
    pub v_ij: DVec2,
    pub rho_i: f64,
    pub rho_j: f64,
    pub mass_j: f64,
}

/// A pairwise contribution to dv_i/dt.
pub trait MomentumTerm: Send + Sync {
    fn acc(&self, pair: &Pair) -> DVec2;
}

/// A pairwise contribution to dρ_i/dt; `body` is the body-force acceleration of this step.
pub trait DensityTerm: Send + Sync {
    fn drho(&self, pair: &Pair, body: DVec2) -> f64;
}

impl MomentumTerm for () {
    #[inline(always)]
    fn acc(&self, _: &Pair) -> DVec2 {
        DVec2::ZERO
    }
}

impl DensityTerm for () {
    #[inline(always)]
    fn drho(&self, _: &Pair, _: DVec2) -> f64 {
        0.0
    }
}

/// Two momentum terms declared together.
impl<A: MomentumTerm, B: MomentumTerm> MomentumTerm for (A, B) {
    #[inline(always)]
    fn acc(&self, pair: &Pair) -> DVec2 {
        self.0.acc(pair) + self.1.acc(pair)
    }
}
