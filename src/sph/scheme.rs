//! Assembles one force evaluation from the effects a case declares. The choice is made once, when
//! the scheme is built: each combination of effects is its own monomorphised loop (the chain of
//! terms comes from the registry, [`effects::with_terms`]), so an effect the case does not
//! declare is not even a branch in the hot loop.

use super::config::SolverConfig;
use super::effects::pressure::{PressureForm, Symmetric, TwoPhase};
use super::effects::{self, DensityTerm, MomentumTerm, Pair, Tait, WithTerms};
use super::kernel::{Kernel, WithKernel};
use super::neighbours::{BlockLists, CHUNK, Near, NeighbourLists, Neighbourhood};
use super::particles::{Fluid, WallState, Walls};
use super::rigid::WallLoad;
use super::space::Vector;
use super::walls::{self, AtRest, Moving, WallKinematics};
use rayon::prelude::*;

macro_rules! continuity {
    () => {
        "dρ_i/dt = Σ_j m_j v_ij·∇_i W_ij (paper eq. 8)"
    };
}

/// The equation every scheme solves besides the declared effects, as [`Fused::density_change`]
/// computes it (for the explorer's teaching panel).
pub const CONTINUITY: &str = continuity!();

/// The two evaluations of a time step: forces (equation of state, wall extrapolation, momentum
/// equation) and the density rate (continuity equation and density diffusion). They are separate
/// passes because a stable time integrator needs the density rate with the velocities the forces
/// have just produced (see [`crate::sph::integrator`]).
pub trait Scheme<V: Vector>: Send + Sync {
    /// The first part of the force evaluation: the fluid's p/ρ² from the equation of state, then
    /// wall pressures (and no-slip ghost velocities) extrapolated from the fluid.
    fn pressures(&self, body: V, nb: &Neighbourhood<V>, fluid: &mut Fluid<V>, walls: &mut Walls<V>);
    /// The second part: dv/dt of every fluid particle from the pressures.
    fn accelerations(
        &self,
        body: V,
        nb: &Neighbourhood<V>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        acc: &mut [V],
    );
    /// Writes dρ/dt of every fluid particle; `work` (one per particle) holds the pass's sums.
    fn density_rate(
        &self,
        body: V,
        nb: &Neighbourhood<V>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        work: &mut [DensitySums],
        drho: &mut [f64],
    );
    /// The force the fluid exerts on each wall particle from `from` on, in its pressure and
    /// viscous parts (zero before `from`): the exact reaction to the wall terms of
    /// [`Scheme::accelerations`] with the same state, so that bodies and water exchange momentum
    /// without loss; also the work moving walls do.
    fn wall_loads(
        &self,
        nb: &Neighbourhood<V>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        from: usize,
        out: &mut [WallLoad<V>],
    );
    /// The instruction set its loops run on.
    fn isa(&self) -> Isa;
}

/// The instruction set the neighbour loops are compiled for, chosen once when a scheme is
/// assembled. Both give the same bits: the AVX2 build does the same operations in the same order
/// (no fused multiply-add), four lanes wide instead of two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Isa(IsaKind);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum IsaKind {
    Baseline,
    /// Only made where the processor has AVX2 (see [`Isa::best`]).
    Avx2,
}

/// Set (to anything) to run the baseline loops on a processor with AVX2.
pub const NO_AVX2_VARIABLE: &str = "SPHLAB_NO_AVX2";

impl Isa {
    /// The baseline of the target (SSE2 on x86-64).
    pub fn baseline() -> Self {
        Isa(IsaKind::Baseline)
    }

    /// AVX2 where the processor has it, else the baseline.
    pub fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa(IsaKind::Avx2);
        }
        Isa::baseline()
    }

    /// [`Isa::best`], unless the environment variable [`NO_AVX2_VARIABLE`] is set: the seam
    /// that lets a test compare the two builds.
    pub fn from_env() -> Self {
        if std::env::var_os(NO_AVX2_VARIABLE).is_some() {
            Isa::baseline()
        } else {
            Isa::best()
        }
    }

    pub fn name(self) -> &'static str {
        match self.0 {
            IsaKind::Baseline => "baseline",
            IsaKind::Avx2 => "avx2",
        }
    }
}

/// Builds the loops specialised for exactly the declared effects, for the instruction set `isa`.
pub fn assemble<V: Vector>(config: &SolverConfig<V>, isa: Isa) -> Box<dyn Scheme<V>> {
    config
        .kernel
        .with(config.h, V::DIM, Assembly { config, isa })
}

/// The scheme being assembled: first the kernel is fixed, then the chain of terms.
struct Assembly<'a, V: Vector> {
    config: &'a SolverConfig<V>,
    isa: Isa,
}

impl<V: Vector> WithKernel for Assembly<'_, V> {
    type Output = Box<dyn Scheme<V>>;
    fn apply<K: Kernel>(self, kernel: K) -> Box<dyn Scheme<V>> {
        effects::with_terms(
            &self.config.effects,
            &self.config.terms(),
            WithKernelAndTerms {
                kernel,
                config: self.config,
                isa: self.isa,
            },
        )
    }
}

struct WithKernelAndTerms<'a, K, V: Vector> {
    kernel: K,
    config: &'a SolverConfig<V>,
    isa: Isa,
}

impl<K: Kernel, V: Vector> WithTerms for WithKernelAndTerms<'_, K, V> {
    type Output = Box<dyn Scheme<V>>;
    fn apply<M: MomentumTerm, D: DensityTerm>(
        self,
        viscosity: M,
        diffusion: D,
    ) -> Box<dyn Scheme<V>> {
        // With air particles both phases take the two-phase pressure form.
        if self.config.effects.air.is_some() {
            self.fused(TwoPhase, viscosity, diffusion)
        } else {
            self.fused(Symmetric, viscosity, diffusion)
        }
    }
}

impl<K: Kernel, V: Vector> WithKernelAndTerms<'_, K, V> {
    fn fused<F: PressureForm, M: MomentumTerm, D: DensityTerm>(
        self,
        form: F,
        viscosity: M,
        diffusion: D,
    ) -> Box<dyn Scheme<V>> {
        let h = self.config.h;
        let eos = self.config.eos;
        let isa = self.isa;
        let background = self.config.background_pressure();
        // No-slip walls also act through the viscous terms; free-slip walls do not.
        if self.config.no_slip {
            Box::new(Fused {
                kernel: self.kernel,
                support2: 4.0 * h * h,
                eos,
                viscosity,
                wall_viscosity: viscosity,
                diffusion,
                background,
                form,
                isa,
            })
        } else {
            Box::new(Fused {
                kernel: self.kernel,
                support2: 4.0 * h * h,
                eos,
                viscosity,
                wall_viscosity: (),
                diffusion,
                background,
                form,
                isa,
            })
        }
    }
}

/// The loops specialised for one combination of effects. Each pass computes, in one sweep over a
/// particle's neighbours, everything its declared effects need.
struct Fused<K, Vis, VisW, D, F> {
    kernel: K,
    support2: f64,
    eos: Tait,
    viscosity: Vis,
    wall_viscosity: VisW,
    diffusion: D,
    /// The background pressure p_b both phases add to p (0 for water alone).
    background: f64,
    /// How the momentum equation pairs pressures.
    #[allow(dead_code)] // a marker: its type chooses the form
    form: F,
    isa: Isa,
}

impl<V, K, Vis, VisW, D, F> Scheme<V> for Fused<K, Vis, VisW, D, F>
where
    V: Vector,
    K: Kernel,
    Vis: MomentumTerm,
    VisW: MomentumTerm,
    D: DensityTerm,
    F: PressureForm,
{
    fn pressures(
        &self,
        body: V,
        nb: &Neighbourhood<V>,
        fluid: &mut Fluid<V>,
        walls: &mut Walls<V>,
    ) {
        let (eos, pb) = (self.eos, self.background);
        // p + 0 is p, bit for bit (p is never −0): water alone computes what it always did.
        fluid
            .p_term
            .par_iter_mut()
            .zip(fluid.rho.par_iter())
            .for_each(|(p_term, &rho)| *p_term = F::carried(eos.pressure(rho) + pb, rho));
        walls::extrapolate::<V, K, F>(
            &self.kernel,
            self.support2,
            &eos,
            pb,
            body,
            nb,
            fluid,
            walls,
        );
    }

    fn accelerations(
        &self,
        body: V,
        nb: &Neighbourhood<V>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        acc: &mut [V],
    ) {
        let inputs = Inputs { body, fluid, walls };
        run_pass(
            self.isa,
            &nb.fluid_lists,
            acc,
            &Accelerations(self),
            &inputs,
        );
    }

    fn density_rate(
        &self,
        body: V,
        nb: &Neighbourhood<V>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        work: &mut [DensitySums],
        drho: &mut [f64],
    ) {
        let inputs = Inputs { body, fluid, walls };
        let lists = &nb.fluid_lists;
        match Moving::of(&walls.bodies) {
            None => run_pass(self.isa, lists, work, &DensityRates(self, AtRest), &inputs),
            Some(kin) => run_pass(self.isa, lists, work, &DensityRates(self, kin), &inputs),
        }
        drho.par_iter_mut()
            .zip(work.par_iter())
            .for_each(|(d, s)| *d = s.rate(V::DIM));
    }

    fn wall_loads(
        &self,
        nb: &Neighbourhood<V>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        from: usize,
        out: &mut [WallLoad<V>],
    ) {
        let m = fluid.mass;
        nb.wall_lists.par_map(out, |w, near_fluid, _| {
            let mut load = WallLoad::<V>::default();
            if w < from {
                return load;
            }
            let xw = walls.pos[w];
            let WallState {
                rho: rho_w,
                p_term: p_term_w,
                ghost_vel,
                ..
            } = walls.state[w];
            let m_w = walls.mass[w];
            near_fluid.for_each(|f| {
                // The terms of the fluid particle's acceleration (see `acceleration`), negated
                // and times its mass.
                let r = fluid.pos[f] - xw;
                let r2 = r.length_squared();
                if r2 < self.support2 {
                    let grad_factor = self.kernel.wall_grad_factor(r2.sqrt());
                    let grad = r * grad_factor;
                    let (p_term_f, rho_f) = (wall_side_p_term(fluid.p_term[f]), fluid.rho[f]);
                    load.pressure += F::pair(m_w, p_term_f, p_term_w, rho_f, rho_w, grad) * m;
                    load.viscous -= self.wall_viscosity.acc(&Pair {
                        r,
                        r2,
                        grad,
                        grad_factor,
                        v_ij: fluid.vel[f] - ghost_vel,
                        rho_i: rho_f,
                        rho_j: rho_w,
                        mass_j: m_w,
                    }) * m;
                }
            });
            load
        });
    }

    fn isa(&self) -> Isa {
        self.isa
    }
}

/// The fluid's p/ρ² as the wall terms of the momentum equation read it: a wall pushes but never
/// pulls, so fluid in tension (p < 0) must not be sucked into it.
#[inline(always)]
fn wall_side_p_term(p_term: f64) -> f64 {
    p_term.max(0.0)
}

/// What both passes read besides the neighbour lists.
struct Inputs<'a, V: Vector> {
    body: V,
    fluid: &'a Fluid<V>,
    walls: &'a Walls<V>,
}

/// Where a block's terms go: its own particles' sums followed by those of the next block, which
/// its particles' lists reach into (see [`NeighbourLists::par_pairs_with`]).
struct Sums<'a, T> {
    all: &'a mut [T],
    /// Index of the block's first particle.
    first: usize,
}

impl<T> Sums<'_, T> {
    #[inline(always)]
    fn of(&mut self, j: usize) -> &mut T {
        &mut self.all[j - self.first]
    }
}

/// A pass over the fluid, one particle at a time, each fluid pair evaluated once (by the pair's
/// lower index, which adds the pair's term to both sums); the dispatch below compiles it for the
/// chosen instruction set. The inputs travel as separate arguments so that the compiler knows
/// they do not alias the scratch buffers the loops write.
trait Pass<V: Vector>: Sync {
    type Out: Send + Sync + Copy;
    /// What a sum starts from.
    fn init(&self, body: V) -> Self::Out;
    #[allow(clippy::too_many_arguments)]
    fn particle(
        &self,
        run: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        body: V,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        sums: &mut Sums<'_, Self::Out>,
    );
}

/// dv/dt, the body force included.
struct Accelerations<'a, S>(&'a S);
/// dρ/dt, with the walls moving as `M` says.
struct DensityRates<'a, S, M>(&'a S, M);

impl<V, K, Vis, VisW, D, F> Pass<V> for Accelerations<'_, Fused<K, Vis, VisW, D, F>>
where
    V: Vector,
    K: Kernel,
    Vis: MomentumTerm,
    VisW: MomentumTerm,
    D: DensityTerm,
    F: PressureForm,
{
    type Out = V;
    fn init(&self, body: V) -> V {
        body
    }
    #[inline(always)]
    fn particle(
        &self,
        run: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        _: V,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        sums: &mut Sums<'_, V>,
    ) {
        self.0
            .acceleration(run, i, near_fluid, near_walls, fluid, walls, sums)
    }
}

impl<V, K, Vis, VisW, D, F, M> Pass<V> for DensityRates<'_, Fused<K, Vis, VisW, D, F>, M>
where
    V: Vector,
    K: Kernel,
    Vis: MomentumTerm,
    VisW: MomentumTerm,
    D: DensityTerm,
    F: PressureForm,
    M: WallKinematics<V>,
{
    type Out = DensitySums;
    fn init(&self, _: V) -> DensitySums {
        DensitySums::default()
    }
    #[inline(always)]
    fn particle(
        &self,
        run: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        body: V,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        sums: &mut Sums<'_, DensitySums>,
    ) {
        self.0.density_change(
            run, i, near_fluid, near_walls, body, fluid, walls, self.1, sums,
        )
    }
}

/// Runs `pass` for every fluid particle into `out`, compiled for `isa`. The choice is made once
/// per pass, outside the per-block closure: deciding per particle made the force pass 5% slower.
fn run_pass<V: Vector, P: Pass<V>>(
    isa: Isa,
    lists: &NeighbourLists,
    out: &mut [P::Out],
    pass: &P,
    inputs: &Inputs<'_, V>,
) {
    let Inputs { body, fluid, walls } = *inputs;
    let init = pass.init(body);
    #[cfg(target_arch = "x86_64")]
    if isa.0 == IsaKind::Avx2 {
        lists.par_pairs_with(out, init, |run: &mut Run, block, sums| {
            // SAFETY: an Isa of kind Avx2 is only made where the processor has AVX2 (Isa::best).
            unsafe { block_avx2(pass, run, block, sums, body, fluid, walls) }
        });
        return;
    }
    let _ = isa;
    lists.par_pairs_with(out, init, |run: &mut Run, block, sums| {
        block_of(pass, run, block, sums, body, fluid, walls)
    });
}

/// [`Pass::particle`] for each particle of a block.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block_of<V: Vector, P: Pass<V>>(
    pass: &P,
    run: &mut Run,
    block: BlockLists<'_>,
    sums: &mut [P::Out],
    body: V,
    fluid: &Fluid<V>,
    walls: &Walls<V>,
) {
    let mut sums = Sums {
        all: sums,
        first: block.first,
    };
    for k in 0..block.particles() {
        let (i, near_fluid, near_walls) = block.particle(k);
        pass.particle(
            run, i, near_fluid, near_walls, body, fluid, walls, &mut sums,
        );
    }
}

/// [`block_of`] compiled for AVX2: the same operations in the same order as the baseline build
/// (no fused multiply-add), so the same bits, four lanes wide instead of two.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn block_avx2<V: Vector, P: Pass<V>>(
    pass: &P,
    run: &mut Run,
    block: BlockLists<'_>,
    sums: &mut [P::Out],
    body: V,
    fluid: &Fluid<V>,
    walls: &Walls<V>,
) {
    block_of(pass, run, block, sums, body, fluid, walls)
}

impl<K, Vis, VisW, D, F> Fused<K, Vis, VisW, D, F>
where
    K: Kernel,
    Vis: MomentumTerm,
    VisW: MomentumTerm,
    D: DensityTerm,
    F: PressureForm,
{
    /// Symmetric pressure force (paper eq. 7) plus the declared viscous terms; walls enter with
    /// their extrapolated pressure (Adami et al. 2012) and, if no-slip, their ghost velocity.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the loop's inputs, kept apart for the hot path
    fn acceleration<V: Vector>(
        &self,
        buf: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        sums: &mut Sums<'_, V>,
    ) {
        let xi = fluid.pos[i];
        let vi = fluid.vel[i];
        let rho_i = fluid.rho[i];
        let p_term_i = fluid.p_term[i];
        let p_term_i_wall = wall_side_p_term(p_term_i);
        let m = fluid.mass;
        let mut acc = V::ZERO;
        // Gather a run of neighbours, compute every pair's term in lockstep (no branch, so the
        // compiler vectorises it: pairs beyond the support get a zero kernel gradient and add
        // exact zeros), then sum in list order, so that the result does not depend on how the
        // loop was vectorised. Each neighbour j feels the opposite term (the terms are
        // antisymmetric; the particles have equal masses).
        let Run {
            g,
            indices,
            terms_x,
            terms_y,
            terms_z,
            ..
        } = buf;
        let mut start = 0;
        while start < near_fluid.len() {
            let n = (near_fluid.len() - start).min(CHUNK);
            near_fluid.indices(start, &mut indices[..n]);
            start += n;
            g.gather(&indices[..n], xi, vi, fluid);
            g.gather_pressure(&indices[..n], fluid);
            let lanes = g.pad(n, rho_i);
            // x, y (and z) in separate arrays: an array of vectors (interleaved stores) keeps
            // LLVM from vectorising this loop, and it then branches on the kernel's piece for
            // every pair. In the plane the z array is neither written nor read.
            for (k, ((tx, ty), tz)) in terms_x[..lanes]
                .iter_mut()
                .zip(&mut terms_y[..lanes])
                .zip(&mut terms_z[..lanes])
                .enumerate()
            {
                let pair = g.pair::<V, K>(k, &self.kernel, rho_i, m);
                let t = self.viscosity.acc(&pair)
                    - F::pair(m, p_term_i, g.p_term[k], rho_i, pair.rho_j, pair.grad);
                let [x, y, z] = t.to_array3();
                (*tx, *ty) = (x, y);
                if V::DIM == 3 {
                    *tz = z;
                }
            }
            for (((tx, ty), tz), &j) in terms_x[..n]
                .iter()
                .zip(&terms_y[..n])
                .zip(&terms_z[..n])
                .zip(&indices[..n])
            {
                let t = V::from_array3([*tx, *ty, *tz]);
                acc += t;
                *sums.of(j) -= t;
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
            acc -= F::pair(m_w, p_term_i_wall, p_term_w, rho_i, rho_w, grad);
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
        *sums.of(i) += acc;
    }

    #[doc = concat!(
        "Continuity equation, ",
        continuity!(),
        " (with ∇ taken at particle i the sum carries a + sign), plus the declared density \
         diffusion. A wall particle enters with its own velocity, v_ij = v_i − v_w (Adami et al. \
         2012); walls at rest in the tank frame have v_w = 0."
    )]
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the loop's inputs, kept apart for the hot path
    fn density_change<V: Vector, M: WallKinematics<V>>(
        &self,
        buf: &mut Run,
        i: usize,
        near_fluid: Near<'_>,
        near_walls: Near<'_>,
        body: V,
        fluid: &Fluid<V>,
        walls: &Walls<V>,
        kin: M,
        sums: &mut Sums<'_, DensitySums>,
    ) {
        let xi = fluid.pos[i];
        let vi = fluid.vel[i];
        let rho_i = fluid.rho[i];
        let m = fluid.mass;
        let rho0 = self.eos.rho0;
        // The divergence of position, ∇·r_i = −Σ_j V_j r_ij·∇_i W_ij (≈ 2 in 2D, 3 in 3D where the support
        // is full), with V_j = m_j/ρ0: the free-surface indicator of Lee et al. 2008 (JCP 227).
        let volume = m / rho0;
        let mut drho = 0.0;
        let mut div_r = 0.0;
        // As in `acceleration`: gather, compute in lockstep, sum in list order. The continuity
        // term is symmetric (v_ji·∇_j W_ji = v_ij·∇_i W_ij), and so is r_ij·∇_i W_ij.
        let Run {
            g,
            indices,
            terms_x: term_i,
            terms_y: term_j,
            terms_r: term_r,
            ..
        } = buf;
        let mut start = 0;
        while start < near_fluid.len() {
            let n = (near_fluid.len() - start).min(CHUNK);
            near_fluid.indices(start, &mut indices[..n]);
            start += n;
            g.gather(&indices[..n], xi, vi, fluid);
            let lanes = g.pad(n, rho_i);
            for (k, ((ti, tj), tr)) in term_i[..lanes]
                .iter_mut()
                .zip(&mut term_j[..lanes])
                .zip(&mut term_r[..lanes])
                .enumerate()
            {
                let pair = g.pair::<V, K>(k, &self.kernel, rho_i, m);
                let continuity = m * pair.v_ij.dot(pair.grad);
                let (di, dj) = self.diffusion.drho(&pair, body);
                (*ti, *tj) = (continuity + di, continuity + dj);
                *tr = -volume * pair.r2 * pair.grad_factor;
            }
            for (((ti, tj), tr), &j) in term_i[..n]
                .iter()
                .zip(&term_j[..n])
                .zip(&term_r[..n])
                .zip(&indices[..n])
            {
                drho += *ti;
                div_r += *tr;
                let s = sums.of(j);
                s.rate += *tj;
                s.div_r += *tr;
            }
        }
        let mut drho_wall = 0.0;
        // Σ_w m_w r_iw·∇W_iw: the walls' part of ∇·r, divided by ρ0 once below.
        let mut wall_r_grad = 0.0;
        near_walls.for_each(|w| {
            let r = xi - walls.pos[w];
            let r2 = r.length_squared();
            if r2 < self.support2 {
                let v_iw = kin.relative(w, vi);
                let grad_factor = self.kernel.wall_grad_factor(r2.sqrt());
                drho_wall += walls.mass[w] * v_iw.dot(r * grad_factor);
                wall_r_grad += walls.mass[w] * r2 * grad_factor;
            }
        });
        let s = sums.of(i);
        s.rate += drho + drho_wall;
        s.div_r += div_r - wall_r_grad / rho0;
        // Water leaving a wall where air can reach it lets the air in; it does not stretch. So
        // there moving away from the wall may relax a compression but not expand the fluid below
        // ρ0 (else it comes away in tension: -52% in cases/drop_on_pool.toml at dx = 2 mm). Where
        // the support is full the water is attached and the term stays whole: clipping it there
        // biased the dam break's wall heights (issue 14). [`DensitySums::rate`] decides which.
        // Tension beyond the model's own compressibility is not attached water but a separation
        // whose gap has not opened yet: there the term is clipped whatever the support.
        if rho_i < rho0 {
            let pull = (-drho_wall).max(0.0);
            if rho_i < rho0 * (1.0 - ATTACHED_TENSION) {
                s.rate += pull;
            } else {
                s.wall_tension = pull;
            }
        }
    }
}

/// What the density pass sums for one particle, finished by [`DensitySums::rate`] once every pair
/// has added its part.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensitySums {
    /// dρ/dt from the continuity equation and the density diffusion, walls included.
    rate: f64,
    /// The expansion the walls cause in fluid already below ρ0 (≥ 0), removed at a free surface.
    wall_tension: f64,
    /// ∇·r, the free-surface indicator.
    div_r: f64,
}

/// The largest density deficit, 1 − ρ/ρ0, of water attached to a wall: the weakly compressible
/// model's own scale, the 1% density variation its sound speed c0 = 10·U_max is chosen for
/// (Monaghan 1994). Attached flow stays inside it (the dam break's front and wall heights do not
/// move at three digits with it); water separating from a corner goes beyond it. Without this
/// limit the stability suite's taller obstacle at L/40 let a particle 1.85 mm into the
/// obstacle's corner at 0.81 s: water in tension next to a wall feels no wall pressure, so
/// nothing stopped it.
pub const ATTACHED_TENSION: f64 = 0.01;

/// ∇·r below which a particle's support is cut by a free surface, by dimension: 1.5 in 2D and
/// 2.5 in 3D (Lee et al. 2008), against 2 and 3 in the bulk, about 1 and 1.5 on a flat surface.
pub const FREE_SURFACE_DIV_R: [f64; 4] = [f64::NAN, f64::NAN, 1.5, 2.5];

impl DensitySums {
    /// dρ/dt, the walls' pull removed where the particle is at a free surface (in `dims`
    /// dimensions).
    #[inline(always)]
    pub fn rate(&self, dims: usize) -> f64 {
        if self.div_r < FREE_SURFACE_DIV_R[dims] {
            self.rate + self.wall_tension
        } else {
            self.rate
        }
    }
}

/// Pairs a vector of the lockstep loops holds: four f64 under AVX2 (two under SSE2, which four
/// divides). [`CHUNK`] is a whole number of them.
const LANES: usize = 4;
const _: () = assert!(CHUNK.is_multiple_of(LANES));

/// A distance beyond any kernel's support [m], for the padding of [`Gathered::pad`].
const FAR: f64 = 1.0e3;

/// Local buffers of the two loops, made once per block of particles (zeroing them per particle
/// cost more than the arithmetic they serve).
#[derive(Default)]
struct Run {
    g: Gathered,
    indices: [usize; CHUNK],
    terms_x: [f64; CHUNK],
    terms_y: [f64; CHUNK],
    terms_z: [f64; CHUNK],
    terms_r: [f64; CHUNK],
}

/// A run of fluid neighbours of particle i, laid out for lockstep arithmetic: r_ij, v_ij, ρ_j,
/// p_j/ρ_j² (z only in space).
struct Gathered {
    rx: [f64; CHUNK],
    ry: [f64; CHUNK],
    rz: [f64; CHUNK],
    vx: [f64; CHUNK],
    vy: [f64; CHUNK],
    vz: [f64; CHUNK],
    rho: [f64; CHUNK],
    p_term: [f64; CHUNK],
}

impl Default for Gathered {
    #[inline(always)]
    fn default() -> Self {
        Self {
            rx: [0.0; CHUNK],
            ry: [0.0; CHUNK],
            rz: [0.0; CHUNK],
            vx: [0.0; CHUNK],
            vy: [0.0; CHUNK],
            vz: [0.0; CHUNK],
            rho: [0.0; CHUNK],
            p_term: [0.0; CHUNK],
        }
    }
}

impl Gathered {
    #[inline(always)]
    fn gather<V: Vector>(&mut self, run: &[usize], xi: V, vi: V, fluid: &Fluid<V>) {
        for (k, &j) in run.iter().enumerate() {
            let [rx, ry, rz] = (xi - fluid.pos[j]).to_array3();
            let [vx, vy, vz] = (vi - fluid.vel[j]).to_array3();
            self.rx[k] = rx;
            self.ry[k] = ry;
            self.vx[k] = vx;
            self.vy[k] = vy;
            if V::DIM == 3 {
                self.rz[k] = rz;
                self.vz[k] = vz;
            }
            self.rho[k] = fluid.rho[j];
        }
    }

    /// The k-th gathered neighbour as a [`Pair`] of fluid particles of mass `mass_j`.
    #[inline(always)]
    fn pair<V: Vector, K: Kernel>(&self, k: usize, kernel: &K, rho_i: f64, mass_j: f64) -> Pair<V> {
        let r = V::from_array3([self.rx[k], self.ry[k], self.rz[k]]);
        let r2 = r.length_squared();
        let grad_factor = kernel.grad_factor(r2.sqrt());
        Pair {
            r,
            r2,
            grad: r * grad_factor,
            grad_factor,
            v_ij: V::from_array3([self.vx[k], self.vy[k], self.vz[k]]),
            rho_i,
            rho_j: self.rho[k],
            mass_j,
        }
    }

    /// Fills the run from `n` up to a whole number of [`LANES`] with neighbours beyond the support
    /// (at rest, of density `rho`, so every term is finite and zero) and returns that length. The
    /// lockstep loops then run only whole vectors: a scalar remainder of up to three pairs, each
    /// waiting on its own square root and divisions, took as long as the vectorised pairs before
    /// it (a quarter of the density pass, perf on the L/80 dam break). Only the first `n` terms
    /// are summed, so the padding changes no bit of the result.
    #[inline(always)]
    fn pad(&mut self, n: usize, rho: f64) -> usize {
        let lanes = n.next_multiple_of(LANES);
        for k in n..lanes {
            self.rx[k] = FAR;
            self.ry[k] = 0.0;
            self.rz[k] = 0.0;
            self.vx[k] = 0.0;
            self.vy[k] = 0.0;
            self.vz[k] = 0.0;
            self.rho[k] = rho;
            self.p_term[k] = 0.0;
        }
        lanes
    }

    /// p_j/ρ_j² too, for the momentum equation (the continuity equation does not need it).
    #[inline(always)]
    fn gather_pressure<V: Vector>(&mut self, run: &[usize], fluid: &Fluid<V>) {
        for (k, &j) in run.iter().enumerate() {
            self.p_term[k] = fluid.p_term[j];
        }
    }
}
