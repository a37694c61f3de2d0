//! Assembles one force evaluation from the effects a case declares. The choice is made once, when
//! the scheme is built: each combination of effects is its own monomorphised loop, so an effect
//! the case does not declare is not even a branch in the hot loop.

use super::effects::{
    ArtificialViscosity, DeltaSph, DensityTerm, LaminarViscosity, MomentumTerm, Pair, Tait,
};
use super::kernel::{CubicSpline, Kernel, WendlandC2};
use super::neighbours::CHUNK;
pub use super::neighbours::{Near, Neighbourhood};
use super::particles::{Fluid, WallState, Walls};
use super::walls;
use glam::DVec2;
use rayon::prelude::*;

/// The kernels a case can choose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelKind {
    CubicSpline,
    WendlandC2,
}

/// The pairwise effects of a case, with their parameters (None: not declared).
#[derive(Clone, Copy, Debug)]
pub struct PairEffects {
    pub kernel: KernelKind,
    pub h: f64,
    pub c0: f64,
    pub rho0: f64,
    /// Monaghan's alpha.
    pub artificial_viscosity: Option<f64>,
    /// Kinematic viscosity ν [m²/s].
    pub laminar_viscosity: Option<f64>,
    /// delta-SPH coefficient δ.
    pub density_diffusion: Option<f64>,
    /// Walls also act through the viscous terms (no-slip); otherwise they are free-slip.
    pub no_slip: bool,
}

/// The two evaluations of a time step: forces (equation of state, wall extrapolation, momentum
/// equation) and the density rate (continuity equation and density diffusion). They are separate
/// passes because a stable time integrator needs the density rate with the velocities the forces
/// have just produced (see [`crate::sph::integrator`]).
pub trait Scheme: Send + Sync {
    /// Refreshes fluid and wall pressures and writes dv/dt of every fluid particle.
    fn forces(
        &self,
        body: DVec2,
        nb: &Neighbourhood,
        fluid: &mut Fluid,
        walls: &mut Walls,
        acc: &mut [DVec2],
    ) {
        self.pressures(body, nb, fluid, walls);
        self.accelerations(body, nb, fluid, walls, acc);
    }
    /// The first part of [`Scheme::forces`]: the fluid's p/ρ² from the equation of state, then wall
    /// pressures (and no-slip ghost velocities) extrapolated from the fluid.
    fn pressures(&self, body: DVec2, nb: &Neighbourhood, fluid: &mut Fluid, walls: &mut Walls);
    /// The second part of [`Scheme::forces`]: dv/dt of every fluid particle from the pressures.
    fn accelerations(
        &self,
        body: DVec2,
        nb: &Neighbourhood,
        fluid: &Fluid,
        walls: &Walls,
        acc: &mut [DVec2],
    );
    /// Writes dρ/dt of every fluid particle.
    fn density_rate(
        &self,
        body: DVec2,
        nb: &Neighbourhood,
        fluid: &Fluid,
        walls: &Walls,
        drho: &mut [f64],
    );
}

/// Builds the loop specialised for exactly the declared effects.
pub fn assemble(effects: PairEffects, eos: Tait) -> Box<dyn Scheme> {
    match effects.kernel {
        KernelKind::CubicSpline => with_viscosity(CubicSpline::new(effects.h), effects, eos),
        KernelKind::WendlandC2 => with_viscosity(WendlandC2::new(effects.h), effects, eos),
    }
}

fn with_viscosity<K: Kernel>(kernel: K, e: PairEffects, eos: Tait) -> Box<dyn Scheme> {
    let artificial = e
        .artificial_viscosity
        .map(|a| ArtificialViscosity::new(a, e.c0, e.h));
    let laminar = e.laminar_viscosity.map(|nu| LaminarViscosity::new(nu, e.h));
    match (artificial, laminar) {
        (None, None) => with_walls(kernel, (), e, eos),
        (Some(a), None) => with_walls(kernel, a, e, eos),
        (None, Some(l)) => with_walls(kernel, l, e, eos),
        (Some(a), Some(l)) => with_walls(kernel, (a, l), e, eos),
    }
}

fn with_walls<K: Kernel, V: MomentumTerm + Copy + 'static>(
    kernel: K,
    viscosity: V,
    e: PairEffects,
    eos: Tait,
) -> Box<dyn Scheme> {
    if e.no_slip {
        with_diffusion(kernel, viscosity, viscosity, e, eos)
    } else {
        with_diffusion(kernel, viscosity, (), e, eos)
    }
}

fn with_diffusion<K: Kernel, V, VW>(
    kernel: K,
    viscosity: V,
    wall_viscosity: VW,
    e: PairEffects,
    eos: Tait,
) -> Box<dyn Scheme>
where
    V: MomentumTerm + 'static,
    VW: MomentumTerm + 'static,
{
    fn boxed<
        K: Kernel,
        V: MomentumTerm + 'static,
        VW: MomentumTerm + 'static,
        D: DensityTerm + 'static,
    >(
        kernel: K,
        h: f64,
        eos: Tait,
        viscosity: V,
        wall_viscosity: VW,
        diffusion: D,
    ) -> Box<dyn Scheme> {
        Box::new(Fused {
            kernel,
            support2: 4.0 * h * h,
            eos,
            viscosity,
            wall_viscosity,
            diffusion,
        })
    }
    match e.density_diffusion {
        Some(delta) => {
            let diffusion = DeltaSph::new(delta, e.h, e.c0, e.rho0);
            boxed(kernel, e.h, eos, viscosity, wall_viscosity, diffusion)
        }
        None => boxed(kernel, e.h, eos, viscosity, wall_viscosity, ()),
    }
}

/// The loops specialised for one combination of effects. Each pass computes, in one sweep over a
/// particle's neighbours, everything its declared effects need.
struct Fused<K, V, VW, D> {
    kernel: K,
    support2: f64,
    eos: Tait,
    viscosity: V,
    wall_viscosity: VW,
    diffusion: D,
}

impl<K, V, VW, D> Scheme for Fused<K, V, VW, D>
where
    K: Kernel,
    V: MomentumTerm,
    VW: MomentumTerm,
    D: DensityTerm,
{
    fn pressures(&self, body: DVec2, nb: &Neighbourhood, fluid: &mut Fluid, walls: &mut Walls) {
        let eos = self.eos;
        fluid
            .p_term
            .par_iter_mut()
            .zip(fluid.rho.par_iter())
            .for_each(|(p_term, &rho)| *p_term = eos.pressure(rho) / (rho * rho));
        walls::extrapolate(&self.kernel, self.support2, &eos, body, nb, fluid, walls);
    }

    fn accelerations(
        &self,
        body: DVec2,
        nb: &Neighbourhood,
        fluid: &Fluid,
        walls: &Walls,
        acc: &mut [DVec2],
    ) {
        // The choice is made once per pass, outside the per-particle closure: deciding per
        // particle made the force pass 5% slower.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            nb.fluid_lists
                .par_map_with(acc, |run: &mut Run, i, near_fluid, near_walls| {
                    // SAFETY: the processor has AVX2 (checked above).
                    body + unsafe {
                        self.acceleration_avx2(run, i, near_fluid, near_walls, fluid, walls)
                    }
                });
            return;
        }
        nb.fluid_lists
            .par_map_with(acc, |run: &mut Run, i, near_fluid, near_walls| {
                body + self.acceleration(run, i, near_fluid, near_walls, fluid, walls)
            });
    }

    fn density_rate(
        &self,
        body: DVec2,
        nb: &Neighbourhood,
        fluid: &Fluid,
        walls: &Walls,
        drho: &mut [f64],
    ) {
        // As in `accelerations`: chosen once per pass.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            nb.fluid_lists
                .par_map_with(drho, |run: &mut Run, i, near_fluid, near_walls| {
                    // SAFETY: the processor has AVX2 (checked above).
                    unsafe {
                        self.density_change_avx2(run, i, near_fluid, near_walls, body, fluid, walls)
                    }
                });
            return;
        }
        nb.fluid_lists
            .par_map_with(drho, |run: &mut Run, i, near_fluid, near_walls| {
                self.density_change(run, i, near_fluid, near_walls, body, fluid, walls)
            });
    }
}

impl<K, V, VW, D> Fused<K, V, VW, D>
where
    K: Kernel,
    V: MomentumTerm,
    VW: MomentumTerm,
    D: DensityTerm,
{
    /// [`Fused::acceleration`] compiled for AVX2: the same operations in the same order (no
    /// fused multiply-add), so the same bits, four lanes wide instead of two.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn acceleration_avx2(
        &self,
        buf: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        fluid: &Fluid,
        walls: &Walls,
    ) -> DVec2 {
        self.acceleration(buf, i, near_fluid, near_walls, fluid, walls)
    }

    /// [`Fused::density_change`] compiled for AVX2, as [`Fused::acceleration_avx2`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    fn density_change_avx2(
        &self,
        buf: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        body: DVec2,
        fluid: &Fluid,
        walls: &Walls,
    ) -> f64 {
        self.density_change(buf, i, near_fluid, near_walls, body, fluid, walls)
    }

    /// Symmetric pressure force (paper eq. 7) plus the declared viscous terms; walls enter with
    /// their extrapolated pressure (Adami et al. 2012) and, if no-slip, their ghost velocity.
    #[inline(always)]
    fn acceleration(
        &self,
        buf: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        fluid: &Fluid,
        walls: &Walls,
    ) -> DVec2 {
        let xi = fluid.pos[i];
        let vi = fluid.vel[i];
        let rho_i = fluid.rho[i];
        let p_term_i = fluid.p_term[i];
        // A wall pushes but never pulls: fluid in tension (p < 0) must not be sucked into it.
        let p_term_i_wall = p_term_i.max(0.0);
        let m = fluid.mass;
        let mut acc = DVec2::ZERO;
        // Gather a run of neighbours, compute every pair's term in lockstep (no branch, so the
        // compiler vectorises it: pairs beyond the support get a zero kernel gradient and add
        // exact zeros), then sum in list order, so that the result does not depend on how the
        // loop was vectorised.
        let Run {
            g,
            indices,
            terms_x,
            terms_y,
            ..
        } = buf;
        let mut start = 0;
        while start < near_fluid.len() {
            let n = (near_fluid.len() - start).min(CHUNK);
            near_fluid.indices(start, &mut indices[..n]);
            start += n;
            g.gather(&indices[..n], xi, vi, fluid);
            g.gather_pressure(&indices[..n], fluid);
            // x and y in separate arrays: an array of DVec2 (interleaved stores) keeps LLVM from
            // vectorising this loop, and it then branches on the kernel's piece for every pair.
            for (k, (tx, ty)) in terms_x[..n].iter_mut().zip(&mut terms_y[..n]).enumerate() {
                let pair = g.pair(k, &self.kernel, rho_i, m);
                let t = self.viscosity.acc(&pair) - m * (p_term_i + g.p_term[k]) * pair.grad;
                (*tx, *ty) = (t.x, t.y);
            }
            for (tx, ty) in terms_x[..n].iter().zip(&terms_y[..n]) {
                acc += DVec2::new(*tx, *ty);
            }
        }
        near_walls.for_each(|w| {
            let r = xi - walls.pos[w];
            let r2 = r.length_squared();
            if r2 >= self.support2 {
                return;
            }
            let grad_factor = self.kernel.wall_grad_factor(r2.sqrt());
            let grad = r * grad_factor;
            let WallState {
                rho: rho_w,
                p_term: p_term_w,
                ghost_vel,
                ..
            } = walls.state[w];
            let m_w = walls.mass[w];
            acc -= m_w * (p_term_i_wall + p_term_w) * grad;
            acc += self.wall_viscosity.acc(&Pair {
                r,
                r2,
                grad,
                grad_factor,
                v_ij: vi - ghost_vel,
                rho_i,
                rho_j: rho_w,
                mass_j: m_w,
            });
        });
        acc
    }

    /// Continuity equation (paper eq. 8; with ∇ taken at particle i the sum carries a + sign)
    /// plus the declared density diffusion. Walls are at rest in the tank frame.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the loop's inputs, kept apart for the hot path
    fn density_change(
        &self,
        buf: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        body: DVec2,
        fluid: &Fluid,
        walls: &Walls,
    ) -> f64 {
        let xi = fluid.pos[i];
        let vi = fluid.vel[i];
        let rho_i = fluid.rho[i];
        let m = fluid.mass;
        let mut drho = 0.0;
        // As in `acceleration`: gather, compute in lockstep, sum in list order.
        let Run {
            g,
            indices,
            scalar_terms: term,
            ..
        } = buf;
        let mut start = 0;
        while start < near_fluid.len() {
            let n = (near_fluid.len() - start).min(CHUNK);
            near_fluid.indices(start, &mut indices[..n]);
            start += n;
            g.gather(&indices[..n], xi, vi, fluid);
            for (k, term) in term[..n].iter_mut().enumerate() {
                let pair = g.pair(k, &self.kernel, rho_i, m);
                *term = m * pair.v_ij.dot(pair.grad) + self.diffusion.drho(&pair, body);
            }
            for t in &term[..n] {
                drho += *t;
            }
        }
        let mut drho_wall = 0.0;
        near_walls.for_each(|w| {
            let r = xi - walls.pos[w];
            let r2 = r.length_squared();
            if r2 < self.support2 {
                drho_wall += walls.mass[w] * vi.dot(r * self.kernel.wall_grad_factor(r2.sqrt()));
            }
        });
        // Water leaving a wall lets air in; it does not stretch. So moving away from a wall may
        // relax a compression but not expand the fluid below ρ0, the density-side twin of the
        // wall that pushes but never pulls (else a bouncing droplet ends in -30% "tension").
        if rho_i < self.eos.rho0 {
            drho_wall = drho_wall.max(0.0);
        }
        drho + drho_wall
    }
}

/// Local buffers of the two loops, made once per block of particles (zeroing them per particle
/// cost more than the arithmetic they serve).
#[derive(Default)]
struct Run {
    g: Gathered,
    indices: [usize; CHUNK],
    terms_x: [f64; CHUNK],
    terms_y: [f64; CHUNK],
    scalar_terms: [f64; CHUNK],
}

/// A run of fluid neighbours of particle i, laid out for lockstep arithmetic: r_ij, v_ij, ρ_j, p_j/ρ_j².
struct Gathered {
    rx: [f64; CHUNK],
    ry: [f64; CHUNK],
    vx: [f64; CHUNK],
    vy: [f64; CHUNK],
    rho: [f64; CHUNK],
    p_term: [f64; CHUNK],
}

impl Default for Gathered {
    #[inline(always)]
    fn default() -> Self {
        Self {
            rx: [0.0; CHUNK],
            ry: [0.0; CHUNK],
            vx: [0.0; CHUNK],
            vy: [0.0; CHUNK],
            rho: [0.0; CHUNK],
            p_term: [0.0; CHUNK],
        }
    }
}

impl Gathered {
    #[inline(always)]
    fn gather(&mut self, run: &[usize], xi: DVec2, vi: DVec2, fluid: &Fluid) {
        for (k, &j) in run.iter().enumerate() {
            let r = xi - fluid.pos[j];
            let v = vi - fluid.vel[j];
            self.rx[k] = r.x;
            self.ry[k] = r.y;
            self.vx[k] = v.x;
            self.vy[k] = v.y;
            self.rho[k] = fluid.rho[j];
        }
    }

    /// The k-th gathered neighbour as a [`Pair`] of fluid particles of mass `mass_j`.
    #[inline(always)]
    fn pair<K: Kernel>(&self, k: usize, kernel: &K, rho_i: f64, mass_j: f64) -> Pair {
        let r = DVec2::new(self.rx[k], self.ry[k]);
        let r2 = r.length_squared();
        let grad_factor = kernel.grad_factor(r2.sqrt());
        Pair {
            r,
            r2,
            grad: r * grad_factor,
            grad_factor,
            v_ij: DVec2::new(self.vx[k], self.vy[k]),
            rho_i,
            rho_j: self.rho[k],
            mass_j,
        }
    }

    /// p_j/ρ_j² too, for the momentum equation (the continuity equation does not need it).
    #[inline(always)]
    fn gather_pressure(&mut self, run: &[usize], fluid: &Fluid) {
        for (k, &j) in run.iter().enumerate() {
            self.p_term[k] = fluid.p_term[j];
        }
    }
}
