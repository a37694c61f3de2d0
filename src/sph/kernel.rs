//! Smoothing kernels, normalised in two or three dimensions, both with support radius 2h.

use serde::Deserialize;
use std::f64::consts::PI;

/// The kernels a case can choose (`resolution.kernel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Monaghan's cubic spline (paper eq. 4).
    CubicSpline,
    /// Wendland C2 (Wendland 1995).
    WendlandC2,
}

impl KernelKind {
    /// Its name in case files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::CubicSpline => "cubic_spline",
            KernelKind::WendlandC2 => "wendland_c2",
        }
    }

    /// For sentences: "Wendland C2".
    pub fn label(self) -> &'static str {
        match self {
            KernelKind::CubicSpline => "cubic spline",
            KernelKind::WendlandC2 => "Wendland C2",
        }
    }

    /// The smallest h/dx it needs beyond the general range, if any. Wendland kernels need more
    /// neighbours than the cubic spline (Dehnen & Aly 2012, §4): at h/dx = 1.2 still water
    /// drifts at 4 cm/s here, at 1.4 it stays at rest.
    pub fn min_h_over_dx(self) -> Option<f64> {
        match self {
            KernelKind::CubicSpline => None,
            KernelKind::WendlandC2 => Some(1.4),
        }
    }

    /// Calls `with` with this kernel for smoothing length h in `dims` dimensions, as a concrete
    /// type.
    pub fn with<W: WithKernel>(self, h: f64, dims: usize, with: W) -> W::Output {
        match self {
            KernelKind::CubicSpline => with.apply(CubicSpline::new(h, dims)),
            KernelKind::WendlandC2 => with.apply(WendlandC2::new(h, dims)),
        }
    }
}

impl KernelKind {
    /// This kernel for smoothing length h, chosen at run time: for the few evaluations outside
    /// the neighbour loops, where a branch per call costs nothing that matters.
    pub fn any(self, h: f64, dims: usize) -> AnyKernel {
        match self {
            KernelKind::CubicSpline => AnyKernel::CubicSpline(CubicSpline::new(h, dims)),
            KernelKind::WendlandC2 => AnyKernel::WendlandC2(WendlandC2::new(h, dims)),
        }
    }
}

/// One of the kernels, chosen at run time ([`KernelKind::any`]).
#[derive(Clone, Copy, Debug)]
pub enum AnyKernel {
    CubicSpline(CubicSpline),
    WendlandC2(WendlandC2),
}

impl Kernel for AnyKernel {
    fn w(&self, r: f64) -> f64 {
        match self {
            AnyKernel::CubicSpline(k) => k.w(r),
            AnyKernel::WendlandC2(k) => k.w(r),
        }
    }
    fn grad_factor(&self, r: f64) -> f64 {
        match self {
            AnyKernel::CubicSpline(k) => k.grad_factor(r),
            AnyKernel::WendlandC2(k) => k.grad_factor(r),
        }
    }
    fn peak_radius(&self) -> f64 {
        match self {
            AnyKernel::CubicSpline(k) => k.peak_radius(),
            AnyKernel::WendlandC2(k) => k.peak_radius(),
        }
    }
}

/// What [`KernelKind::with`] hands the concrete kernel to.
pub trait WithKernel {
    type Output;
    fn apply<K: Kernel>(self, kernel: K) -> Self::Output;
}

/// A radial smoothing kernel W(r, h) with compact support 2h.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// W(r).
    fn w(&self, r: f64) -> f64;
    /// W'(r) / r, so that ∇_i W_ij = (r_i − r_j) · grad_factor(|r_ij|).
    fn grad_factor(&self, r: f64) -> f64;
    /// Radius where |W'(r)| is largest.
    fn peak_radius(&self) -> f64;

    /// [`Kernel::grad_factor`] with |∇W| held at its peak inside [`Kernel::peak_radius`], for
    /// fluid–wall pairs: a wall's push must not fade as a particle is driven into a wall
    /// particle (with the plain gradient it vanishes at r → 0 and lets particles through
    /// corners). Pairs that close only occur when a particle is already inside a wall's face.
    #[inline(always)]
    fn wall_grad_factor(&self, r: f64) -> f64 {
        let peak = self.peak_radius();
        if r < peak && r > 0.0 {
            self.grad_factor(peak) * peak / r
        } else {
            self.grad_factor(r)
        }
    }
}

/// Monaghan's cubic spline, paper eq. 4: W = C { 2/3 − q² + q³/2 (q < 1); (2 − q)³/6 (q < 2) },
/// q = r/h, with C = 15 / (7π h²) in 2D and 3 / (2π h³) in 3D so that ∫W = 1 (Monaghan 1992's
/// σ = 10/7π and 1/π for his form of the same spline, which is ours times 3/2).
#[derive(Clone, Copy, Debug)]
pub struct CubicSpline {
    inv_h: f64,
    norm: f64,
}

impl CubicSpline {
    /// For smoothing length h in `dims` (2 or 3) dimensions.
    pub fn new(h: f64, dims: usize) -> Self {
        Self {
            inv_h: 1.0 / h,
            norm: if dims == 3 {
                3.0 / (2.0 * PI * h * h * h)
            } else {
                15.0 / (7.0 * PI * h * h)
            },
        }
    }
}

impl Kernel for CubicSpline {
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.norm * (2.0 / 3.0 - q * q + 0.5 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.norm * t * t * t / 6.0
        } else {
            0.0
        }
    }

    /// d²W/dq² = −2 + 3q = 0 at q = 2/3.
    fn peak_radius(&self) -> f64 {
        2.0 / (3.0 * self.inv_h)
    }

    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        // dW/dq = C { −2q + 1.5 q² ; −(2 − q)²/2 ; 0 }, dW/dr = dW/dq / h. Branch-free (both
        // pieces computed, one selected) because neighbour lists mix pairs inside and outside
        // the support unpredictably; outside, (2 − q) clamps to 0 and so does the factor.
        let q = r * self.inv_h;
        let t = (2.0 - q).max(0.0);
        let dwdq = if q < 1.0 {
            (-2.0 + 1.5 * q) * q
        } else {
            -0.5 * t * t
        };
        // At r = 0 (a particle with itself) dW/dq = 0 too: the factor is 0, not 0/0.
        self.norm * dwdq * self.inv_h / r.max(f64::MIN_POSITIVE)
    }
}

/// Wendland C2 (Wendland 1995; Dehnen & Aly 2012, table 1): W = C (1 − q/2)⁴ (1 + 2q), q = r/h
/// < 2, with C = 7 / (4π h²) in 2D and 21 / (16π h³) in 3D.
#[derive(Clone, Copy, Debug)]
pub struct WendlandC2 {
    inv_h: f64,
    norm: f64,
}

impl WendlandC2 {
    /// For smoothing length h in `dims` (2 or 3) dimensions.
    pub fn new(h: f64, dims: usize) -> Self {
        Self {
            inv_h: 1.0 / h,
            norm: if dims == 3 {
                21.0 / (16.0 * PI * h * h * h)
            } else {
                7.0 / (4.0 * PI * h * h)
            },
        }
    }
}

impl Kernel for WendlandC2 {
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t2 = t * t;
            self.norm * t2 * t2 * (1.0 + 2.0 * q)
        } else {
            0.0
        }
    }

    /// d/dq [q (1 − q/2)³] = (1 − q/2)² (1 − 2q) = 0 at q = 1/2.
    fn peak_radius(&self) -> f64 {
        0.5 / self.inv_h
    }

    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        // dW/dq = C · (−5 q) (1 − q/2)³, so W'/r = −5 C (1 − q/2)³ / h².
        let t = (1.0 - 0.5 * r * self.inv_h).max(0.0);
        -5.0 * self.norm * t * t * t * self.inv_h * self.inv_h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dA over the plane (`dims` = 2) or ∫ W dV over space (3), by the midpoint rule on a
    /// fine radial grid.
    fn integral<K: Kernel>(k: &K, h: f64, dims: usize) -> f64 {
        let n = 20_000;
        let dr = 2.0 * h / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                let shell = if dims == 3 {
                    4.0 * PI * r * r
                } else {
                    2.0 * PI * r
                };
                k.w(r) * shell * dr
            })
            .sum()
    }

    fn check_gradient<K: Kernel>(k: &K, h: f64) {
        for i in 1..40 {
            let r = i as f64 * 0.05 * h;
            let e = 1e-7 * h;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let analytic = k.grad_factor(r) * r;
            assert!(
                (fd - analytic).abs() <= 1e-5 * k.w(0.0) / h,
                "r/h = {}: finite difference {fd}, analytic {analytic}",
                r / h
            );
        }
    }

    #[test]
    fn peak_radius_is_where_the_gradient_is_steepest() {
        fn check<K: Kernel>(k: K, h: f64) {
            let slope = |r: f64| (k.grad_factor(r) * r).abs();
            let best = (1..2000)
                .map(|i| i as f64 * 1e-3 * h)
                .max_by(|a, b| slope(*a).total_cmp(&slope(*b)))
                .unwrap();
            assert!((best - k.peak_radius()).abs() < 2e-3 * h, "{best}");
            // Inside the peak the wall gradient keeps the peak's magnitude.
            let r = 0.1 * k.peak_radius();
            assert!(
                (k.wall_grad_factor(r) * r - k.grad_factor(k.peak_radius()) * k.peak_radius())
                    .abs()
                    < 1e-9 * slope(best)
            );
            assert_eq!(k.wall_grad_factor(1.5 * h), k.grad_factor(1.5 * h));
        }
        for dims in [2, 3] {
            check(CubicSpline::new(0.01, dims), 0.01);
            check(WendlandC2::new(0.01, dims), 0.01);
        }
    }

    #[test]
    fn kernels_are_normalised() {
        let h = 0.0123;
        for dims in [2, 3] {
            assert!((integral(&CubicSpline::new(h, dims), h, dims) - 1.0).abs() < 1e-6);
            assert!((integral(&WendlandC2::new(h, dims), h, dims) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let h = 0.004;
        for dims in [2, 3] {
            check_gradient(&CubicSpline::new(h, dims), h);
            check_gradient(&WendlandC2::new(h, dims), h);
        }
    }

    #[test]
    fn kernels_vanish_outside_support() {
        let h = 0.5;
        assert_eq!(CubicSpline::new(h, 2).w(2.0 * h), 0.0);
        assert_eq!(WendlandC2::new(h, 3).w(2.0 * h + 1e-12), 0.0);
        assert_eq!(CubicSpline::new(h, 3).grad_factor(2.5 * h), 0.0);
    }
}
