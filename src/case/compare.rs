//! What a case's results are compared with, besides the experimental datasets its file names
//! ([`Case::references`]): linear sloshing theory where it applies, and the length scale of the
//! dam-break papers' nondimensional form.

use super::Case;
use super::schema::ProbeSpec;
use crate::sph::bodies::{Motion, Profile};
use crate::theory::sloshing::{LinearSloshing, SineSum, SineTerm};
use crate::theory::waves::PistonWaves;

impl Case {
    /// Linear potential-flow theory of the tank, where it applies: one block of water filling the
    /// width of an unobstructed tank from its floor, at rest or shaken (`still_water`,
    /// `sloshing`). A tank at rest has the trivial solution, a flat surface.
    pub fn linear_theory(&self) -> Option<LinearSloshing> {
        let s = &self.spec;
        let [block] = s.fluid_blocks.as_slice() else {
            return None;
        };
        let fills = block.x[0] <= 1e-12 && (block.x[1] - s.tank.width).abs() <= 1e-12;
        let solids = !s.obstacles.is_empty() || !s.plates.is_empty() || !s.bodies.is_empty();
        if !fills || block.y[0] > 1e-12 || solids {
            return None;
        }
        let terms = self.tank_motion().map_or_else(Vec::new, |m| {
            m.x.iter()
                .map(|t| SineTerm {
                    amplitude: t.amplitude,
                    frequency: t.frequency,
                })
                .collect()
        });
        Some(LinearSloshing {
            length: s.tank.width,
            depth: block.y[1],
            g: self.gravity(),
            motion: SineSum { terms },
            modes: 20,
        })
    }

    /// Linear wavemaker theory, where it applies: one block of water on the floor, starting at
    /// the face of the one moving body, which moves as a horizontal sine (a piston wavemaker).
    pub fn piston_waves(&self) -> Option<PistonWaves> {
        let s = &self.spec;
        let [block] = s.fluid_blocks.as_slice() else {
            return None;
        };
        let moving: Vec<Motion> = self.solids().into_iter().filter_map(|o| o.motion).collect();
        let [
            Motion::Translation {
                direction,
                profile:
                    Profile::Sine {
                        amplitude,
                        period,
                        ramp,
                        ..
                    },
            },
        ] = moving.as_slice()
        else {
            return None;
        };
        if (direction.y).abs() > 1e-12 || block.y[0] > 1e-12 {
            return None;
        }
        Some(PistonWaves {
            depth: block.y[1],
            period: *period,
            stroke: 2.0 * amplitude.abs(),
            g: self.gravity(),
            paddle_x: block.x[0],
            ramp: *ramp,
        })
    }

    /// The normal into the water of a pressure probe's transducer face (None: a point probe).
    pub fn transducer_normal(&self, p: &ProbeSpec) -> Option<[f64; 2]> {
        p.diameter?;
        p.normal
            .or_else(|| super::tank_wall_normal(&self.spec.tank, p.at2().unwrap_or_default()))
    }

    /// Whether the probe's datasets are all other simulations' (none measured): such a probe is
    /// charted on its own, apart from the probes compared with experiments.
    pub fn compared_with_simulations_only(&self, probe: &str) -> bool {
        let mut data = self.references.iter().filter(|d| d.probe == probe);
        data.clone().next().is_some() && data.all(|d| d.numerical)
    }

    /// The length L of the dam-break papers' nondimensional form (z/L against T = t·√(2g/L)):
    /// the experiments' `length_scale`, if the case's data are nondimensional.
    pub fn length_scale(&self) -> Option<f64> {
        self.references.iter().find_map(|r| r.length_scale())
    }

    /// [`Case::length_scale`], else the width of the first water column: how a dam break without
    /// data is made nondimensional.
    pub fn dam_break_length(&self) -> f64 {
        self.length_scale()
            .or_else(|| self.spec.fluid_blocks.first().map(|b| b.x[1] - b.x[0]))
            .unwrap_or(1.0)
    }
}
