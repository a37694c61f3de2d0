//! Wall boundary condition of Adami, Hu & Adams (2012, J. Comput. Phys. 231, eqs. 22, 27, 28):
//! each wall particle takes the pressure the fluid around it implies, including the hydrostatic
//! part along the wall's own acceleration, so that the wall pushes back exactly as hard as the
//! fluid presses and no particle crosses it.

use super::bodies::Bodies;
use super::effects::Tait;
use super::effects::pressure::PressureForm;
use super::kernel::Kernel;
use super::neighbours::Neighbourhood;
use super::particles::{Fluid, WallState, Walls};
use super::space::Vector;
use glam::DVec2;

/// How the wall particles move, as the boundary condition needs it: at rest in the tank frame
/// (the tank's own acceleration is part of the body force), or with prescribed velocities and
/// accelerations. Each evaluation is compiled for one of the two, so that walls at rest cost
/// nothing of the moving ones.
pub trait WallKinematics<V: Vector>: Copy + Sync {
    /// The body force the wall feels relative to the fluid, g − a_w (Adami eq. 27).
    fn body_force(self, w: usize, body: V) -> V;
    /// The no-slip ghost velocity 2 v_w − ṽ_f from the fluid's smoothed velocity (Adami eq. 22).
    fn ghost(self, w: usize, fluid_mean: V) -> V;
    /// v_i − v_w, the velocity of fluid particle i relative to the wall particle.
    fn relative(self, w: usize, vi: V) -> V;
    /// The wall particle's own velocity.
    fn velocity(self, w: usize) -> V;
}

/// Walls at rest (v_w = a_w = 0).
#[derive(Clone, Copy)]
pub struct AtRest;

impl<V: Vector> WallKinematics<V> for AtRest {
    #[inline(always)]
    fn body_force(self, _: usize, body: V) -> V {
        body
    }
    #[inline(always)]
    fn ghost(self, _: usize, fluid_mean: V) -> V {
        -fluid_mean
    }
    #[inline(always)]
    fn relative(self, _: usize, vi: V) -> V {
        vi
    }
    #[inline(always)]
    fn velocity(self, _: usize) -> V {
        V::ZERO
    }
}

/// Walls with a velocity and an acceleration each (those of fixed walls are zero).
#[derive(Clone, Copy)]
pub struct Moving<'a, V: Vector = DVec2> {
    pub vel: &'a [V],
    pub acc: &'a [V],
}

impl<'a, V: Vector> Moving<'a, V> {
    /// The walls' kinematics, if any body moves (None: every wall is at rest).
    pub fn of(bodies: &'a Bodies<V>) -> Option<Self> {
        (!bodies.vel.is_empty()).then_some(Moving {
            vel: &bodies.vel,
            acc: &bodies.acc,
        })
    }
}

impl<V: Vector> WallKinematics<V> for Moving<'_, V> {
    #[inline(always)]
    fn body_force(self, w: usize, body: V) -> V {
        body - self.acc[w]
    }
    #[inline(always)]
    fn ghost(self, w: usize, fluid_mean: V) -> V {
        self.vel[w] * 2.0 - fluid_mean
    }
    #[inline(always)]
    fn relative(self, w: usize, vi: V) -> V {
        vi - self.vel[w]
    }
    #[inline(always)]
    fn velocity(self, w: usize) -> V {
        self.vel[w]
    }
}

/// p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf) / Σ_f W_wf (Adami eq. 27), with the frame's
/// acceleration part of `body` and a_w that of a moving body.
/// No-slip ghost velocity: v_w = 2 v_wall − Σ_f v_f W_wf / Σ_f W_wf (Adami eq. 22).
/// Negative wall pressure is clipped to zero: a wall must not pull fluid towards itself. The
/// momentum equation reads p_w + `background` (the two-phase background pressure, else 0).
#[allow(clippy::too_many_arguments)]
pub fn extrapolate<V: Vector, K: Kernel, F: PressureForm>(
    kernel: &K,
    support2: f64,
    eos: &Tait,
    background: f64,
    body: V,
    nb: &Neighbourhood<V>,
    fluid: &Fluid<V>,
    walls: &mut Walls<V>,
) {
    let Walls {
        pos, state, bodies, ..
    } = walls;
    match Moving::of(bodies) {
        None => extrapolate_with::<V, K, F, _>(
            kernel, support2, eos, background, body, nb, fluid, pos, state, AtRest,
        ),
        Some(kin) => extrapolate_with::<V, K, F, _>(
            kernel, support2, eos, background, body, nb, fluid, pos, state, kin,
        ),
    }
}

#[allow(clippy::too_many_arguments)]
fn extrapolate_with<V: Vector, K: Kernel, F: PressureForm, M: WallKinematics<V>>(
    kernel: &K,
    support2: f64,
    eos: &Tait,
    background: f64,
    body: V,
    nb: &Neighbourhood<V>,
    fluid: &Fluid<V>,
    pos: &[V],
    state: &mut [WallState<V>],
    kin: M,
) {
    nb.wall_lists.par_map(state, |w, near_fluid, _| {
        let xw = pos[w];
        let mut sum_w = 0.0;
        let mut sum_pw = 0.0;
        let mut sum_rho_r = V::ZERO;
        let mut sum_v = V::ZERO;
        near_fluid.for_each(|f| {
            let r = xw - fluid.pos[f];
            let r2 = r.length_squared();
            if r2 < support2 {
                let w = kernel.w(r2.sqrt());
                sum_w += w;
                // The pressure the equation of state gave the force pass, recomputed.
                sum_pw += eos.pressure(fluid.rho[f]) * w;
                sum_rho_r += r * (fluid.rho[f] * w);
                sum_v += fluid.vel[f] * w;
            }
        });
        if sum_w > 0.0 {
            let p = ((sum_pw + kin.body_force(w, body).dot(sum_rho_r)) / sum_w).max(0.0);
            // Most wall particles see no compression (p clipped to 0): skip the powf.
            let rho = if p > 0.0 { eos.density(p) } else { eos.rho0 };
            WallState {
                p,
                rho,
                p_term: F::carried(p + background, rho),
                ghost_vel: kin.ghost(w, sum_v / sum_w),
            }
        } else {
            WallState {
                ghost_vel: kin.velocity(w),
                ..WallState::at_rest(eos.rho0)
            }
        }
    });
}
