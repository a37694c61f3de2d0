//! Linear (potential-flow) sloshing in a 2D rectangular tank forced horizontally.
//!
//! Tank of length `L`, still depth `H`, moved sideways by `X(t) = Σ_k a_k sin(Ω_k t)`,
//! `Ω_k = 2π f_k`. In the tank frame the fluid feels the body force `−Ẍ(t)` along x. With a
//! velocity potential satisfying Laplace's equation, no flux through the walls and bottom, and
//! the linearised kinematic (`η_t = φ_z`) and dynamic (`φ_t + gη + Ẍ x = C(t)`) free-surface
//! conditions at `z = 0`, the surface `η(x, t) = Σ_n e_n(t) cos(k_n x)`, `k_n = nπ/L`, obeys
//!
//! ```text
//! ë_n + ω_n² e_n = −(ω_n²/g) c_n Ẍ(t),   ω_n² = g k_n tanh(k_n H),
//! ```
//!
//! where `c_n` are the cosine-series coefficients of `x − L/2` on `[0, L]`:
//! `c_n = −4L/(n²π²)` for odd `n` and `0` for even `n` (even modes are not excited).
//! Faltinsen & Timokha, "Sloshing" (2009), ch. 5; Ibrahim, "Liquid Sloshing Dynamics" (2005).
//!
//! Starting from rest (`e_n(0) = ė_n(0) = 0`), the response to a forcing `F sin(Ωt)` is
//! `e(t) = F/(ω² − Ω²) [sin(Ωt) − (Ω/ω) sin(ωt)]`, and at resonance (`Ω = ω`) its limit
//! `e(t) = F/(2ω²) [sin(ωt) − ωt cos(ωt)]`. Sign: since `c_n < 0`, a positive `Ẍ` drives every
//! `e_n` positive, so the water first rises at the left wall (`x = 0`), as it should.

use std::f64::consts::PI;

/// One term `a sin(2π f t)` of a [`SineSum`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SineTerm {
    /// Amplitude in metres.
    pub amplitude: f64,
    /// Frequency in Hz.
    pub frequency: f64,
}

/// A horizontal tank displacement X(t) = Σ_k a_k sin(2π f_k t).
#[derive(Clone, Debug, PartialEq)]
pub struct SineSum {
    pub terms: Vec<SineTerm>,
}

impl SineSum {
    /// X(t) in metres.
    pub fn displacement(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|s| s.amplitude * (2.0 * PI * s.frequency * t).sin())
            .sum()
    }

    /// Ẋ(t) in m/s.
    pub fn velocity(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|s| {
                let w = 2.0 * PI * s.frequency;
                s.amplitude * w * (w * t).cos()
            })
            .sum()
    }

    /// Ẍ(t) in m/s².
    pub fn acceleration(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|s| {
                let w = 2.0 * PI * s.frequency;
                -s.amplitude * w * w * (w * t).sin()
            })
            .sum()
    }
}

/// Linear potential-flow solution of a 2D rectangular tank (length L, still depth H) forced
/// horizontally by X(t), fluid initially at rest in the tank frame, free surface flat.
pub struct LinearSloshing {
    pub length: f64,
    pub depth: f64,
    pub g: f64,
    pub motion: SineSum,
    pub modes: usize,
}

impl LinearSloshing {
    /// Natural angular frequency of mode n (n = 1, 2, ...): ω_n² = g k_n tanh(k_n H), k_n = nπ/L.
    pub fn omega(&self, n: usize) -> f64 {
        let k = self.wavenumber(n);
        (self.g * k * (k * self.depth).tanh()).sqrt()
    }

    /// Free-surface elevation η above the still level at x (metres from the left wall), time t,
    /// in the tank's frame, summing the first `modes` odd modes (even modes are not excited).
    pub fn elevation(&self, x: f64, t: f64) -> f64 {
        (0..self.modes)
            .map(|i| {
                let n = 2 * i + 1;
                self.mode_amplitude(n, t) * (self.wavenumber(n) * x).cos()
            })
            .sum()
    }

    fn wavenumber(&self, n: usize) -> f64 {
        n as f64 * PI / self.length
    }

    /// Cosine-series coefficient c_n of (x − L/2) on [0, L].
    fn wall_coefficient(&self, n: usize) -> f64 {
        if n.is_multiple_of(2) {
            0.0
        } else {
            -4.0 * self.length / (n as f64 * PI).powi(2)
        }
    }

    /// Modal amplitude e_n(t): each sine of Ẍ = Σ −a Ω² sin(Ωt) forces the oscillator with
    /// F = (ω_n²/g) c_n a Ω².
    fn mode_amplitude(&self, n: usize, t: f64) -> f64 {
        let w = self.omega(n);
        let scale = w * w / self.g * self.wall_coefficient(n);
        self.motion
            .terms
            .iter()
            .map(|s| {
                let big_w = 2.0 * PI * s.frequency;
                scale * s.amplitude * big_w * big_w * unit_response(w, big_w, t)
            })
            .sum()
    }
}

/// Solution of ë + ω² e = sin(Ωt) with e(0) = ė(0) = 0 (resonant limit when Ω ≈ ω).
fn unit_response(w: f64, big_w: f64, t: f64) -> f64 {
    if (w - big_w).abs() <= 1e-9 * w {
        ((w * t).sin() - w * t * (w * t).cos()) / (2.0 * w * w)
    } else {
        ((big_w * t).sin() - big_w / w * (w * t).sin()) / (w * w - big_w * big_w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The natural frequencies cases/sloshing.toml quotes to students: 1.20 Hz for the first
    /// mode, 2.41 Hz for the third (the next one a sideways motion excites), the even second
    /// mode at 1.93 Hz in between.
    #[test]
    fn natural_frequencies_of_the_papers_tank() {
        let tank = LinearSloshing {
            length: 0.4,
            depth: 0.12,
            g: 9.81,
            motion: SineSum { terms: Vec::new() },
            modes: 20,
        };
        let f = |n: usize| tank.omega(n) / (2.0 * PI);
        assert!((f(1) - 1.20).abs() < 0.005, "{}", f(1));
        assert!((f(2) - 1.93).abs() < 0.005, "{}", f(2));
        assert!((f(3) - 2.41).abs() < 0.005, "{}", f(3));
        for forcing in [1.307, 1.598] {
            assert!(forcing > f(1) && forcing < f(3));
        }
    }

    fn project_motion() -> SineSum {
        SineSum {
            terms: vec![
                SineTerm {
                    amplitude: 0.0075,
                    frequency: 1.598,
                },
                SineTerm {
                    amplitude: -0.0075,
                    frequency: 1.307,
                },
            ],
        }
    }

    fn project_tank(modes: usize) -> LinearSloshing {
        LinearSloshing {
            length: 0.4,
            depth: 0.12,
            g: 9.81,
            motion: project_motion(),
            modes,
        }
    }

    /// Composite Simpson rule on [a, b] with `n` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let inner: f64 = (1..n)
            .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
            .sum();
        (f(a) + f(b) + inner) * h / 3.0
    }

    #[test]
    fn natural_frequencies() {
        let tank = project_tank(1);
        let f1 = tank.omega(1) / (2.0 * PI);
        let f2 = tank.omega(2) / (2.0 * PI);
        assert!((f1 - 1.20).abs() < 0.01, "f1 = {f1}");
        assert!((f2 - 1.93).abs() < 0.01, "f2 = {f2}");
    }

    #[test]
    fn sine_sum_derivatives_match_finite_differences() {
        let m = project_motion();
        let h = 1e-5;
        for &t in &[0.0, 0.13, 0.5, 0.77, 2.3] {
            let v = (m.displacement(t + h) - m.displacement(t - h)) / (2.0 * h);
            let a = (m.velocity(t + h) - m.velocity(t - h)) / (2.0 * h);
            assert!((v - m.velocity(t)).abs() < 1e-8, "t = {t}");
            assert!((a - m.acceleration(t)).abs() < 1e-7, "t = {t}");
        }
    }

    #[test]
    fn modal_amplitudes_satisfy_their_odes() {
        let tank = project_tank(5);
        let h = 1e-4;
        for n in [1, 3, 5, 9] {
            let w2 = tank.omega(n).powi(2);
            let c = tank.wall_coefficient(n);
            for &t in &[0.1, 0.4, 0.9, 1.7] {
                let e = |t| tank.mode_amplitude(n, t);
                let e_tt = (e(t + h) - 2.0 * e(t) + e(t - h)) / (h * h);
                let forcing = w2 / tank.g * c * tank.motion.acceleration(t);
                let residual = e_tt + w2 * e(t) + forcing;
                let size = forcing.abs() + w2 * e(t).abs();
                assert!(residual.abs() < 1e-4 * size, "n = {n}, t = {t}");
            }
        }
        assert_eq!(tank.mode_amplitude(1, 0.0), 0.0);
        assert_eq!(tank.wall_coefficient(2), 0.0);
    }

    #[test]
    fn volume_is_conserved() {
        let tank = project_tank(20);
        for &t in &[0.2, 0.5, 1.0, 3.3] {
            let volume = simpson(|x| tank.elevation(x, t), 0.0, tank.length, 2000);
            let scale = tank.elevation(0.0, t).abs() * tank.length;
            assert!(volume.abs() < 1e-9 * scale.max(1e-6), "t = {t}: {volume}");
        }
    }

    #[test]
    fn positive_acceleration_raises_left_wall() {
        // X = −a sin(Ωt) gives Ẍ = a Ω² sin(Ωt) > 0 for small t.
        let tank = LinearSloshing {
            motion: SineSum {
                terms: vec![SineTerm {
                    amplitude: -0.005,
                    frequency: 1.0,
                }],
            },
            ..project_tank(20)
        };
        assert!(tank.motion.acceleration(0.05) > 0.0);
        assert!(tank.elevation(0.0, 0.05) > 0.0);
        assert!(tank.elevation(tank.length, 0.05) < 0.0);
    }

    #[test]
    fn matches_rk4_integration_of_modal_odes() {
        let tank = project_tank(20);
        let (x, g, l, depth) = (0.02, tank.g, tank.length, tank.depth);
        // Independent modal data: c_n by quadrature, ω_n from the dispersion relation.
        let modes: Vec<(f64, f64, f64)> = (0..tank.modes)
            .map(|i| {
                let k = (2 * i + 1) as f64 * PI / l;
                let c = 2.0 / l * simpson(|s| (s - l / 2.0) * (k * s).cos(), 0.0, l, 4000);
                (k, g * k * (k * depth).tanh(), c)
            })
            .collect();
        let rhs =
            |t: f64, e: f64, w2: f64, c: f64| -w2 * e - w2 / g * c * tank.motion.acceleration(t);

        let dt = 1e-4;
        let mut state = vec![(0.0_f64, 0.0_f64); modes.len()];
        for step in 1..=10_000 {
            let t0 = (step - 1) as f64 * dt;
            for ((_, w2, c), (e, v)) in modes.iter().zip(state.iter_mut()) {
                let f = |t, e| rhs(t, e, *w2, *c);
                let (k1e, k1v) = (*v, f(t0, *e));
                let (k2e, k2v) = (*v + 0.5 * dt * k1v, f(t0 + 0.5 * dt, *e + 0.5 * dt * k1e));
                let (k3e, k3v) = (*v + 0.5 * dt * k2v, f(t0 + 0.5 * dt, *e + 0.5 * dt * k2e));
                let (k4e, k4v) = (*v + dt * k3v, f(t0 + dt, *e + dt * k3e));
                *e += dt / 6.0 * (k1e + 2.0 * k2e + 2.0 * k3e + k4e);
                *v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            }
            if step % 1000 == 0 {
                let t = step as f64 * dt;
                let eta_rk4: f64 = modes
                    .iter()
                    .zip(&state)
                    .map(|((k, _, _), (e, _))| e * (k * x).cos())
                    .sum();
                let eta = tank.elevation(x, t);
                assert!((eta - eta_rk4).abs() < 1e-6, "t = {t}: {eta} vs {eta_rk4}");
            }
        }
    }

    #[test]
    fn resonance_branch_is_finite_and_continuous() {
        let w = 7.5;
        for &t in &[0.0, 0.3, 1.0, 5.0] {
            let at = unit_response(w, w, t);
            // Detuning δ changes the response physically by O(δ (ωt)²): keep δ small.
            let near = unit_response(w, w * (1.0 + 1e-8), t);
            assert!(at.is_finite());
            assert!(
                (at - near).abs() < 1e-5 * (at.abs() + 1e-3),
                "t = {t}: {at} vs {near}"
            );
        }
        // Driving the tank exactly at ω_1 gives a finite response whose envelope grows.
        let mut tank = project_tank(20);
        let f1 = tank.omega(1) / (2.0 * PI);
        tank.motion = SineSum {
            terms: vec![SineTerm {
                amplitude: 0.001,
                frequency: f1,
            }],
        };
        let peak = |t0: f64| {
            (0..200)
                .map(|i| tank.mode_amplitude(1, t0 + i as f64 / (200.0 * f1)).abs())
                .fold(0.0, f64::max)
        };
        let (early, late) = (peak(0.0), peak(10.0));
        assert!(early.is_finite() && late.is_finite());
        assert!(late > 5.0 * early, "{early} vs {late}");
    }
}
