//! Pictures of a run: particle frames coloured by a field, a stacked sequence of frames like the
//! seed paper's Fig. 9, and time-series charts of the probes against experiments and theory.
//!
//! Everything here reads [`Snapshot`]s and [`Scene`](crate::snapshot::Scene)s only, never the
//! live solver, and draws with tiny-skia and an embedded bitmap font, so the images are the same
//! on any machine.

pub mod chart;
pub mod colormap;
pub mod figures;
pub mod font;
pub mod frame;
pub mod pipeline;
pub mod vtk;
pub mod writer;

use crate::case::Case;
use crate::snapshot::Snapshot;
use std::path::Path;
use std::str::FromStr;
use tiny_skia::Pixmap;

/// The quantity that colours the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    Speed,
    Pressure,
    Density,
}

impl FromStr for Field {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "speed" => Ok(Field::Speed),
            "pressure" => Ok(Field::Pressure),
            "density" => Ok(Field::Density),
            _ => Err(format!(
                "unknown colour field {s:?}: choose speed, pressure or density"
            )),
        }
    }
}

impl Field {
    /// Name and unit, for colour bars.
    pub fn label(self) -> &'static str {
        match self {
            Field::Speed => "speed |v| [m/s]",
            Field::Pressure => "pressure [Pa]",
            Field::Density => "density [kg/m³]",
        }
    }

    /// The field's value for every fluid particle of `snap`.
    pub fn values(self, snap: &Snapshot) -> Vec<f64> {
        match self {
            Field::Speed => snap.vel.iter().map(|v| v.length()).collect(),
            Field::Pressure => snap.pressure.clone(),
            Field::Density => snap.density.clone(),
        }
    }
}

/// The values mapped onto the colour map's ends; values beyond saturate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorRange {
    pub lo: f64,
    pub hi: f64,
}

impl ColorRange {
    /// A range that covers the snapshots' values up to the 99.5 % quantile (a few impact spikes
    /// would otherwise wash out the whole picture). Speed starts at 0, pressure at 0 or its 5 %
    /// quantile if that is negative; density is centred on the rest density and covers its
    /// 0.5 % to 99.5 % quantiles.
    pub fn of<'a>(field: Field, snaps: impl IntoIterator<Item = &'a Snapshot>) -> Self {
        let snaps: Vec<&Snapshot> = snaps.into_iter().collect();
        let mut all: Vec<f64> = snaps
            .iter()
            .flat_map(|s| field.values(s))
            .filter(|v| v.is_finite())
            .collect();
        all.sort_by(f64::total_cmp);
        let quantile = |q: f64| {
            if all.is_empty() {
                0.0
            } else {
                all[((all.len() - 1) as f64 * q).round() as usize]
            }
        };
        let (lo, hi) = (quantile(0.005), quantile(0.995));
        let range = match field {
            Field::Speed => Self { lo: 0.0, hi },
            // A handful of strongly negative pressures (particles torn off a wall) would
            // otherwise squeeze the whole water body into the middle of the map.
            Field::Pressure => Self {
                lo: quantile(0.05).min(0.0),
                hi,
            },
            Field::Density => {
                let rho0 = snaps.first().map_or(1000.0, |s| s.scene.rho0);
                let d = (lo - rho0).abs().max((hi - rho0).abs()).max(1e-4 * rho0);
                Self {
                    lo: rho0 - d,
                    hi: rho0 + d,
                }
            }
        };
        range.widened()
    }

    /// A range fixed before a run, from what the case expects: speeds up to its `max_speed`,
    /// pressures up to the hydrostatic pressure of its deepest water, densities within the
    /// (max_speed / c0)² that weak compressibility allows.
    pub fn expected(field: Field, case: &Case) -> Self {
        let rho0 = case.spec.fluid.density;
        let depth = case.water_depth();
        let range = match field {
            Field::Speed => Self {
                lo: 0.0,
                hi: case.spec.fluid.max_speed,
            },
            Field::Pressure => Self {
                lo: 0.0,
                hi: rho0 * case.gravity() * depth,
            },
            Field::Density => {
                let d = rho0 * (case.spec.fluid.max_speed / case.c0()).powi(2);
                Self {
                    lo: rho0 - d,
                    hi: rho0 + d,
                }
            }
        };
        range.widened()
    }

    /// Guards against an empty range (all values equal, e.g. speed at t = 0).
    fn widened(self) -> Self {
        if self.hi > self.lo && (self.hi - self.lo).is_finite() {
            self
        } else {
            let lo = if self.lo.is_finite() { self.lo } else { 0.0 };
            Self {
                lo,
                hi: lo + (lo.abs() * 1e-3).max(1.0),
            }
        }
    }

    /// `v` as a fraction of the range, clamped to [0, 1].
    pub fn unit(&self, v: f64) -> f64 {
        ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
    }
}

/// Encodes `pixmap` as PNG and writes it atomically.
pub fn save_png(pixmap: &Pixmap, path: &Path) -> std::io::Result<()> {
    let bytes = pixmap.encode_png().map_err(std::io::Error::other)?;
    crate::output::write_atomic(path, &bytes)
}

/// File name of the frame at time t, e.g. `frame_t0.200.png`.
pub fn frame_file_name(t: f64) -> String {
    format!("frame_t{t:.3}.png")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_parse_and_reject() {
        assert_eq!("speed".parse::<Field>(), Ok(Field::Speed));
        assert_eq!("density".parse::<Field>(), Ok(Field::Density));
        let e = "vorticity".parse::<Field>().unwrap_err();
        assert!(e.contains("vorticity") && e.contains("speed"), "{e}");
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        let r = ColorRange { lo: 0.0, hi: 0.0 }.widened();
        assert!(r.hi > r.lo);
        assert_eq!(r.unit(0.0), 0.0);
        let r = ColorRange {
            lo: 1000.0,
            hi: 1000.0,
        }
        .widened();
        assert!(r.hi > r.lo && r.hi - r.lo < 10.0, "{r:?}");
    }
}
