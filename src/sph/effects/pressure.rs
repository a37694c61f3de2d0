//! Pressure: Tait's equation of state (paper eq. 3) with the symmetric pressure gradient of the
//! momentum equation (paper eq. 7), applied in the fused loop of the scheme.

/// p = B ((ρ/ρ0)^γ − 1), B = ρ0 c0² / γ so that c0 is the sound speed at rest (paper eq. 3).
#[derive(Clone, Copy, Debug)]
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
