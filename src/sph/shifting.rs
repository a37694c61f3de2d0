//! The particle-shifting pass ([`crate::sph::effects::ParticleShifting`]): after a step, from the
//! step's end positions and neighbour lists, each particle's shift δr_i, and the move with its
//! density's correction. Two sweeps over the pairs (each pair once, in the order the lists fix, so the
//! same bits on any number of threads), then one over the particles.

use super::effects::ParticleShifting;
use super::kernel::{Kernel, KernelKind, WithKernel};
use super::neighbours::{Extent, Neighbourhood};
use super::particles::{Fluid, Walls};
use glam::{DMat2, DVec2};
use rayon::prelude::*;

/// What one sweep gathers for a particle: Σ_j over fluid and wall neighbours, V_j = m_j/ρ_j.
#[derive(Clone, Copy, Debug)]
pub struct ShiftSums {
    /// B_i = Σ_j (r_j − r_i) ⊗ ∇_i W_ij V_j, the inverse of the renormalisation matrix
    /// (Marrone et al. 2010): the identity inside the water, rank-deficient at its edge.
    b: DMat2,
    /// Σ_j ∇_i W_ij V_j, the gradient of the kernel sum: it points into the water.
    into: DVec2,
    /// ∇C_i = Σ_j [1 + R (W_ij/W(Δx))ⁿ] ∇_i W_ij V_j (Lind et al. 2012).
    concentration: DVec2,
    /// Σ_j (ρ_j − ρ_i) ∇_i W_ij V_j over the fluid neighbours.
    grad_rho: DVec2,
    /// A wall particle lies within the support.
    by_wall: bool,
}

impl Default for ShiftSums {
    fn default() -> Self {
        Self {
            b: DMat2::ZERO,
            into: DVec2::ZERO,
            concentration: DVec2::ZERO,
            grad_rho: DVec2::ZERO,
            by_wall: false,
        }
    }
}

/// Where a particle stands, from λ_i, the smallest eigenvalue of B_i (Marrone et al. 2010).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    /// λ ≤ `surface` or a neighbour of such a particle: shifted along the surface only.
    Surface,
    /// Not shifted: λ < `spray` (too few neighbours for a gradient to mean anything), or at the
    /// surface where it meets a wall.
    Spray,
    Inside,
}

/// The shifting pass's buffers, kept between steps to avoid reallocating them.
#[derive(Clone, Debug, Default)]
pub struct Shifting {
    sums: Vec<ShiftSums>,
    /// m / ρ_i, once per step rather than once per pair.
    volumes: Vec<f64>,
    at_surface: Vec<bool>,
    near_surface: Vec<bool>,
    /// The longest shift so far, in units of dx: what a user checks the shifting's size by.
    pub longest: f64,
}

/// What one application of the shift needs besides the particles.
#[derive(Clone, Copy, Debug)]
pub struct ShiftStep<'a> {
    pub law: &'a ParticleShifting,
    pub kernel: KernelKind,
    pub h: f64,
    pub dx: f64,
    /// The step just taken [s].
    pub dt: f64,
}

impl Shifting {
    /// Shifts the water: x_i += δr_i and ρ_i += δr_i·∇ρ_i, the density the water has where the
    /// particle now stands, by a first-order Taylor step (Lind et al. 2012 correct all variables
    /// so). The velocity keeps its value: its Taylor step is no pairwise exchange, and changed a
    /// closed system's momentum by 1.4% of a thrown body's in 0.2 s (kept, the shift moves none)
    /// without quieting the impact's pressure (P1's noise 0.141 with it, 0.136 without). The
    /// lists must hold the present positions.
    pub fn apply(
        &mut self,
        step: &ShiftStep,
        nb: &mut Neighbourhood,
        fluid: &mut Fluid,
        walls: &Walls,
    ) {
        let n = fluid.len();
        self.sums.resize(n, ShiftSums::default());
        self.volumes.resize(n, 0.0);
        let m = fluid.mass;
        self.volumes
            .par_iter_mut()
            .zip(fluid.rho.par_iter())
            .for_each(|(v, &rho)| *v = m / rho);
        self.at_surface.resize(n, false);
        self.near_surface.resize(n, false);
        step.kernel.with(
            step.h,
            2,
            Gather {
                step,
                nb,
                fluid,
                walls,
                volumes: &self.volumes,
                out: &mut self.sums,
            },
        );
        let law = step.law;
        self.at_surface
            .par_iter_mut()
            .zip(self.sums.par_iter())
            .for_each(|(at, s)| *at = lambda(s.b) <= law.surface);
        spread_surface(
            nb,
            fluid,
            4.0 * step.h * step.h,
            &self.at_surface,
            &mut self.near_surface,
        );
        // Skillen et al. 2013: D = A h |v_i| Δt, so that water at rest is not stirred.
        let a_h_dt = law.a * step.h * step.dt;
        let Fluid { pos, vel, rho, .. } = fluid;
        let (moved, longest2) = pos
            .par_iter_mut()
            .zip(vel.par_iter())
            .zip(rho.par_iter_mut())
            .zip(self.sums.par_iter().zip(self.near_surface.par_iter()))
            .zip(nb.displacements_mut().par_iter_mut())
            .map(|((((x, v), r), (s, &near)), d)| {
                let region = classify(lambda(s.b), near, s.by_wall, law);
                let shift = shift_of(s, region, a_h_dt * v.length());
                *x += shift;
                *r += shift.dot(s.grad_rho);
                *d += shift.as_vec2();
                (Extent::of(*d), shift.length_squared())
            })
            .reduce(
                || (Extent::EMPTY, 0.0),
                |a, b| (Extent::merge(a.0, b.0), a.1.max(b.1)),
            );
        nb.moved(moved);
        self.longest = self.longest.max(longest2.sqrt() / step.dx);
    }
}

/// The smallest eigenvalue of B's symmetric part (B is symmetric up to the particles' disorder).
fn lambda(b: DMat2) -> f64 {
    let (a, d) = (b.x_axis.x, b.y_axis.y);
    let c = 0.5 * (b.x_axis.y + b.y_axis.x);
    let mean = 0.5 * (a + d);
    let half_gap = (0.25 * (a - d) * (a - d) + c * c).sqrt();
    mean - half_gap
}

/// Where the free surface meets a wall (a contact line, a sheet running up a wall) the surface's
/// normal is not defined: the walls' particles fill one side of the support, the air another.
/// Shifted along a normal tilted by the wall, such particles crept into the tank's corners
/// (still water, in 1.4 s) and the dam break's run-up sheet came off the wall; they are not
/// shifted.
fn classify(lambda: f64, near_surface: bool, by_wall: bool, law: &ParticleShifting) -> Region {
    if lambda < law.spray || (near_surface && by_wall) {
        Region::Spray
    } else if near_surface {
        Region::Surface
    } else {
        Region::Inside
    }
}

/// δr_i = −D ∇C_i inside; at the surface without its part along the outward normal
/// n_i = −B_i⁻¹ Σ_j ∇_i W_ij V_j / |…| (Marrone et al. 2010), so that no particle is pushed
/// out of the water or drawn in from its surface; none in spray.
fn shift_of(s: &ShiftSums, region: Region, coefficient: f64) -> DVec2 {
    let shift = -coefficient * s.concentration;
    match region {
        Region::Inside => shift,
        Region::Spray => DVec2::ZERO,
        Region::Surface => {
            let outward = if s.b.determinant().abs() > 1e-12 {
                -(s.b.inverse() * s.into)
            } else {
                -s.into
            };
            match outward.try_normalize() {
                Some(n) => shift - shift.dot(n) * n,
                None => DVec2::ZERO,
            }
        }
    }
}

/// The first sweep, for the concrete kernel.
struct Gather<'a, 'b> {
    step: &'a ShiftStep<'a>,
    nb: &'a Neighbourhood,
    fluid: &'a Fluid,
    walls: &'a Walls,
    volumes: &'a [f64],
    out: &'b mut [ShiftSums],
}

impl WithKernel for Gather<'_, '_> {
    type Output = ();
    fn apply<K: Kernel>(self, kernel: K) {
        let Gather {
            step,
            nb,
            fluid,
            walls,
            volumes,
            out,
        } = self;
        let support2 = 4.0 * step.h * step.h;
        let (r_law, n_law) = (step.law.r, step.law.n);
        let w_dx = kernel.w(step.dx);
        // 1 + R (W/W(Δx))ⁿ, Monaghan's (2000) anti-clustering factor as Lind et al. use it.
        let clustering = |w: f64| {
            // (W/W(Δx))ⁿ by multiplication: powi is a library call here, 4% of the step.
            let ratio = w / w_dx;
            let mut power = ratio;
            for _ in 1..n_law {
                power *= ratio;
            }
            1.0 + r_law * power
        };
        nb.fluid_lists
            .par_pairs_with(out, ShiftSums::default(), |_: &mut (), block, sums| {
                let first = block.first;
                for (i, near_fluid, near_walls) in block.iter() {
                    let (xi, rho_i) = (fluid.pos[i], fluid.rho[i]);
                    let vol_i = volumes[i];
                    let mut own = sums[i - first];
                    near_fluid.for_each_within(xi, &fluid.pos, support2, |j, r, r2| {
                        let dist = r2.sqrt();
                        let grad = r * kernel.grad_factor(dist);
                        let c = clustering(kernel.w(dist)) * grad;
                        let vol_j = volumes[j];
                        // (r_j − r_i) ⊗ ∇_i W_ij: the same for j (both factors change sign).
                        let outer = DMat2::from_cols(-r * grad.x, -r * grad.y);
                        let drho = fluid.rho[j] - rho_i;
                        own.b += outer * vol_j;
                        own.into += grad * vol_j;
                        own.concentration += c * vol_j;
                        own.grad_rho += grad * (drho * vol_j);
                        let other = &mut sums[j - first];
                        other.b += outer * vol_i;
                        other.into -= grad * vol_i;
                        other.concentration -= c * vol_i;
                        other.grad_rho += grad * (drho * vol_i);
                    });
                    // Walls fill the support (Adami et al. 2012's particles): a wall is neither a
                    // free surface nor a void to shift into. Their ρ and v are not the water's.
                    near_walls.for_each_within(xi, &walls.pos, support2, |w, r, r2| {
                        let dist = r2.sqrt();
                        let grad = r * kernel.grad_factor(dist);
                        let vol_w = walls.mass[w] / walls.state[w].rho;
                        own.b += DMat2::from_cols(-r * grad.x, -r * grad.y) * vol_w;
                        own.into += grad * vol_w;
                        own.concentration += clustering(kernel.w(dist)) * grad * vol_w;
                        own.by_wall = true;
                    });
                    sums[i - first] = own;
                }
            });
    }
}

/// near[i] = at[i] or at[j] for some fluid neighbour j within the support: the surface and its
/// vicinity, where the concentration's gradient is the kernel's truncation, not disorder.
fn spread_surface(
    nb: &Neighbourhood,
    fluid: &Fluid,
    support2: f64,
    at: &[bool],
    near: &mut [bool],
) {
    nb.fluid_lists
        .par_pairs_with(near, false, |_: &mut (), block, flags| {
            let first = block.first;
            for (i, near_fluid, _) in block.iter() {
                let mut own = flags[i - first] || at[i];
                near_fluid.for_each_within(fluid.pos[i], &fluid.pos, support2, |j, _, _| {
                    own |= at[j];
                    flags[j - first] |= at[i];
                });
                flags[i - first] = own;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambda_is_one_for_the_identity_and_the_smaller_eigenvalue_otherwise() {
        assert!((lambda(DMat2::IDENTITY) - 1.0).abs() < 1e-15);
        let half = DMat2::from_cols(DVec2::new(1.0, 0.0), DVec2::new(0.0, 0.5));
        assert!((lambda(half) - 0.5).abs() < 1e-15);
        // A rotated diag(1, 0.3) has the same eigenvalues.
        let (c, s) = (0.6_f64, 0.8_f64);
        let q = DMat2::from_cols(DVec2::new(c, s), DVec2::new(-s, c));
        let d = DMat2::from_cols(DVec2::new(1.0, 0.0), DVec2::new(0.0, 0.3));
        assert!((lambda(q * d * q.transpose()) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn a_surface_particle_moves_only_along_the_surface_and_spray_not_at_all() {
        // The water below (the kernel sum grows downwards) and a push up and to the right.
        let s = ShiftSums {
            b: DMat2::from_cols(DVec2::new(1.0, 0.0), DVec2::new(0.0, 0.5)),
            into: DVec2::new(0.0, -3.0),
            concentration: DVec2::new(-1.0, -2.0),
            ..ShiftSums::default()
        };
        let inside = shift_of(&s, Region::Inside, 0.1);
        assert!((inside - DVec2::new(0.1, 0.2)).length() < 1e-15);
        let along = shift_of(&s, Region::Surface, 0.1);
        assert!((along - DVec2::new(0.1, 0.0)).length() < 1e-15, "{along}");
        assert_eq!(shift_of(&s, Region::Spray, 0.1), DVec2::ZERO);
    }
}
