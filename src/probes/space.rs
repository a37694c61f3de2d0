//! Probes in space: the plane's probes along lines through the box. A surface probe is a
//! water-height gauge, the vertical line at (x, y); a front probe runs along x at (y, z); a
//! pressure probe reads the kernel-weighted pressure at a point (on a face, as a transducer).

use super::{face_pressure, first_dry_from, kernel_sums, last_crossing};
use crate::case::Case;
use crate::case::schema::{FrontFrom, ProbeKind};
use crate::case::space::Box3Domain;
use crate::sph::Simulation;
use crate::sph::kernel::{Kernel, WithKernel};
use crate::sph::space::Vector;
use glam::DVec3;

#[derive(Clone, Debug, PartialEq)]
pub enum SpaceProbe {
    /// Largest x where the fraction crosses 0.5 along the line at (y, z).
    Front { y: f64, z: f64 },
    /// Smallest x from which the line at (y, z) is wet up to the far wall.
    BackFront { y: f64, z: f64 },
    /// Largest z where the fraction crosses 0.5 along the vertical line at (x, y).
    Gauge { x: f64, y: f64 },
    /// Shepard-interpolated pressure at a point, fluid and wall particles.
    Pressure { at: DVec3 },
    /// A transducer: the mean of the pressure extrapolated onto a face at these points.
    Transducer { face: Vec<DVec3> },
}

/// The probes of a case in space, in the order of its file.
#[derive(Clone, Debug)]
pub struct SpaceProbes {
    pub names: Vec<String>,
    pub probes: Vec<SpaceProbe>,
    /// The tank's inside.
    size: DVec3,
}

impl SpaceProbes {
    pub fn from_case(case: &Case) -> Self {
        let dx = case.dx();
        let t = &case.spec.tank;
        let size = DVec3::new(t.width, t.depth.unwrap_or_default(), t.height);
        let probes = case
            .spec
            .probes
            .iter()
            .map(|p| match p.kind {
                ProbeKind::Front => {
                    let (y, z) = (p.y.unwrap_or(0.5 * size.y), p.z.unwrap_or(0.5 * dx));
                    match p.from.unwrap_or_default() {
                        FrontFrom::Left => SpaceProbe::Front { y, z },
                        FrontFrom::Right => SpaceProbe::BackFront { y, z },
                    }
                }
                ProbeKind::Surface => SpaceProbe::Gauge {
                    x: p.x.unwrap_or_default(),
                    y: p.y.unwrap_or_default(),
                },
                ProbeKind::Pressure => {
                    let at = DVec3::from_slice(p.at.as_deref().unwrap_or_default());
                    let normal = Box3Domain::of(&case.spec).face_normal(at);
                    match (p.diameter, normal) {
                        (Some(d), Some(n)) => SpaceProbe::Transducer {
                            face: transducer_face(at, n, d, dx),
                        },
                        _ => SpaceProbe::Pressure { at },
                    }
                }
                _ => unreachable!("a validated case in space has no {:?} probe", p.kind),
            })
            .collect();
        Self {
            names: case.spec.probes.iter().map(|p| p.name.clone()).collect(),
            probes,
            size,
        }
    }

    pub fn sample(&self, sim: &Simulation<DVec3>) -> Vec<f64> {
        struct Sample<'a>(&'a SpaceProbes, &'a Simulation<DVec3>);
        impl WithKernel for Sample<'_> {
            type Output = Vec<f64>;
            fn apply<K: Kernel>(self, kernel: K) -> Vec<f64> {
                self.0.sample_with(self.1, &kernel)
            }
        }
        let c = sim.config();
        c.kernel.with(c.h, 3, Sample(self, sim))
    }

    fn sample_with<K: Kernel>(&self, sim: &Simulation<DVec3>, kernel: &K) -> Vec<f64> {
        let step = 0.25 * sim.config().dx;
        let fraction = |x: DVec3| {
            let (fluid, walls) = kernel_sums(sim, kernel, x, |_| 1.0, |_| 1.0);
            fluid / (1.0 - walls).max(0.2)
        };
        let size = self.size;
        self.probes
            .iter()
            .map(|p| match *p {
                SpaceProbe::Front { y, z } => {
                    last_crossing(0.0, size.x, step, |x| fraction(DVec3::new(x, y, z)))
                }
                SpaceProbe::BackFront { y, z } => {
                    first_dry_from(size.x, 0.0, step, |x| fraction(DVec3::new(x, y, z)))
                }
                SpaceProbe::Gauge { x, y } => {
                    last_crossing(0.0, size.z, step, |z| fraction(DVec3::new(x, y, z)))
                }
                SpaceProbe::Pressure { at } => {
                    let (pf, pw) = kernel_sums(
                        sim,
                        kernel,
                        at,
                        |f| sim.pressure(f),
                        |w| sim.walls.state[w].p,
                    );
                    let (vf, vw) = kernel_sums(sim, kernel, at, |_| 1.0, |_| 1.0);
                    if vf + vw > 0.0 {
                        (pf + pw) / (vf + vw)
                    } else {
                        0.0
                    }
                }
                SpaceProbe::Transducer { ref face } => {
                    let body = DVec3::from_plane(sim.body().at(sim.t));
                    let sum: f64 = face
                        .iter()
                        .map(|&x| face_pressure(sim, kernel, x, body))
                        .sum();
                    sum / face.len() as f64
                }
            })
            .collect()
    }
}

/// Points spread evenly over a transducer's face, the disc of `diameter` across the normal n at
/// its centre: the cell centres of a square grid over the disc, a quarter spacing apart at most
/// and at least four to a side (as in the plane, where the face is a segment).
fn transducer_face(centre: DVec3, n: DVec3, diameter: f64, dx: f64) -> Vec<DVec3> {
    let (u, v) = n.any_orthonormal_pair();
    let count = ((4.0 * diameter / dx).ceil() as usize).max(4);
    let at = |k: usize| diameter * ((k as f64 + 0.5) / count as f64 - 0.5);
    let mut face = Vec::new();
    for i in 0..count {
        for j in 0..count {
            let (a, b) = (at(i), at(j));
            if a * a + b * b <= 0.25 * diameter * diameter {
                face.push(centre + u * a + v * b);
            }
        }
    }
    face
}
