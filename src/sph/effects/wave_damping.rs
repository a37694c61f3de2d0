//! A damping zone at the far end of a wave flume: it takes the waves' energy out so that they do
//! not reflect back onto the gauges (Altomare et al. 2017, Coastal Eng. 127, the scheme of
//! DualSPHysics' damping zones).

use super::{Effect, EffectInfo, Invalid, ParticleEffect, positive};
use crate::sph::space::Vector;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "v_i ← v_i · max(0, 1 − Δt β f²) every step, f = (x_i − x0)/(x1 − x0) clamped to [0, 1]"
    };
}

#[doc = concat!("`[effects.wave_damping]`: ", equation!(), ".")]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveDamping {
    /// [x0, x1]: the zone starts at x0 [m] and damps fully from x1 on.
    pub x: [f64; 2],
    /// The damping rate at full strength β [1/s] (DualSPHysics' default: 10).
    #[serde(default = "default_beta")]
    pub beta: f64,
}

fn default_beta() -> f64 {
    10.0
}

impl Effect for WaveDamping {
    const INFO: EffectInfo = EffectInfo {
        name: "wave_damping",
        label: "wave damping zone",
        short: "damping",
        summary: "slows the water down at the far end of a flume, so that waves do not reflect",
        equation: equation!(),
        source: "Altomare et al. (2017), Coastal Engineering 127, 37–54",
        switch: Some('w'),
        required: None,
    };

    fn validate(&self) -> Result<(), Invalid> {
        let [x0, x1] = self.x;
        if !(x0.is_finite() && x1.is_finite() && x0 < x1) {
            return Err((
                "x".into(),
                format!("needs [start, end] with start < end, got [{x0}, {x1}]"),
            ));
        }
        positive("beta", self.beta)
    }

    fn values(&self) -> String {
        format!(
            "x = {}–{} m, β = {} 1/s",
            self.x[0], self.x[1], self.beta
        )
    }
}

impl ParticleEffect for WaveDamping {
    #[inline]
    fn relax<V: Vector>(&self, x: V, v: V, dt: f64) -> V {
        let [x0, x1] = self.x;
        if x[0] <= x0 {
            return v;
        }
        let f = ((x[0] - x0) / (x1 - x0)).min(1.0);
        v * (1.0 - dt * self.beta * f * f).max(0.0)
    }
}
