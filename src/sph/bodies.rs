//! Rigid bodies made of wall particles whose motion is prescribed (gates, pistons, flaps), and
//! thin plates that keep the water on their two sides apart. A case without bodies has none of
//! this in its walls, and the solver computes nothing of it.
//!
//! Wall particles of bodies come after the tank's fixed walls, body by body. Each step places
//! them at the time the next evaluation needs ([`Bodies::place`]), with the velocity and the
//! acceleration the wall boundary condition reads (Adami, Hu & Adams 2012, eqs. 22 and 27).

use super::memory::vec_bytes;
use super::rigid::RigidBody;
use super::space::Vector;
use glam::DVec2;
use std::f64::consts::PI;
use std::ops::Range;

/// A scalar law of time s(t) with its first two derivatives: a displacement along a direction
/// [m], or an angle about a pivot [rad].
#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    /// s = speed·(t − start) after `start`, 0 before.
    ConstantVelocity { start: f64, speed: f64 },
    /// Uniform acceleration from rest at `start` until `top_speed`, then uniform speed.
    ConstantAcceleration {
        start: f64,
        acceleration: f64,
        top_speed: f64,
    },
    /// s = r(t)·(A sin ωt + A₂ sin 2ωt), ω = 2π/T, where the ramp r(t) = (1 − cos(πt/ramp))/2
    /// rises smoothly from 0 to 1 over `ramp` seconds (r = 1 without ramp), so that the motion
    /// starts from rest. A₂ is a second-order wavemaker's second harmonic (0 for a plain sine).
    Sine {
        amplitude: f64,
        second: f64,
        period: f64,
        ramp: f64,
    },
    /// Linear interpolation between (time, value) points, held constant outside them; the
    /// velocity is each segment's slope and the acceleration is taken as zero.
    Table { points: Vec<(f64, f64)> },
}

/// Value, rate and second rate of a [`Profile`] at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kinematics {
    pub s: f64,
    pub rate: f64,
    pub accel: f64,
}

impl Profile {
    pub fn at(&self, t: f64) -> Kinematics {
        let still = Kinematics::default();
        match *self {
            Profile::ConstantVelocity { start, speed } => {
                let tau = t - start;
                if tau <= 0.0 {
                    return still;
                }
                Kinematics {
                    s: speed * tau,
                    rate: speed,
                    accel: 0.0,
                }
            }
            Profile::ConstantAcceleration {
                start,
                acceleration: a,
                top_speed: v,
            } => {
                let tau = t - start;
                if tau <= 0.0 {
                    return still;
                }
                let tau_top = v / a;
                if tau < tau_top {
                    Kinematics {
                        s: 0.5 * a * tau * tau,
                        rate: a * tau,
                        accel: a,
                    }
                } else {
                    Kinematics {
                        s: 0.5 * a * tau_top * tau_top + v * (tau - tau_top),
                        rate: v,
                        accel: 0.0,
                    }
                }
            }
            Profile::Sine {
                amplitude,
                second,
                period,
                ramp,
            } => {
                let w = 2.0 * PI / period;
                let (sin, cos) = (w * t).sin_cos();
                let (mut base, mut base1, mut base2) = (
                    amplitude * sin,
                    amplitude * w * cos,
                    -amplitude * w * w * sin,
                );
                // Only where there is one, so that a plain sine keeps its bits.
                if second != 0.0 {
                    let (sin2, cos2) = (2.0 * w * t).sin_cos();
                    base += second * sin2;
                    base1 += second * 2.0 * w * cos2;
                    base2 -= second * 4.0 * w * w * sin2;
                }
                if t <= 0.0 {
                    return still;
                }
                if t >= ramp {
                    return Kinematics {
                        s: base,
                        rate: base1,
                        accel: base2,
                    };
                }
                let q = PI / ramp;
                let (rs, rc) = (q * t).sin_cos();
                let (r, r1, r2) = (0.5 * (1.0 - rc), 0.5 * q * rs, 0.5 * q * q * rc);
                Kinematics {
                    s: r * base,
                    rate: r1 * base + r * base1,
                    accel: r2 * base + 2.0 * r1 * base1 + r * base2,
                }
            }
            Profile::Table { ref points } => {
                let (first, last) = (points[0], points[points.len() - 1]);
                if t <= first.0 {
                    return Kinematics {
                        s: first.1,
                        ..still
                    };
                }
                if t >= last.0 {
                    return Kinematics { s: last.1, ..still };
                }
                let k = points.partition_point(|p| p.0 <= t);
                let (a, b) = (points[k - 1], points[k]);
                let slope = (b.1 - a.1) / (b.0 - a.0);
                Kinematics {
                    s: a.1 + slope * (t - a.0),
                    rate: slope,
                    accel: 0.0,
                }
            }
        }
    }
}

/// How a body moves: along a fixed direction, or about a fixed pivot.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion<V: Vector = DVec2> {
    /// x(t) = x(0) + s(t)·direction (a unit vector), s in metres.
    Translation { direction: V, profile: Profile },
    /// x(t) = pivot + R(s(t))·(x(0) − pivot), s in radians, counter-clockwise.
    Rotation { pivot: V, profile: Profile },
}

/// Where a body's point is, how fast it moves and how it accelerates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointState<V: Vector = DVec2> {
    pub pos: V,
    pub vel: V,
    pub acc: V,
}

/// A rigid placement at one time: p ↦ centre + R·(p − centre) + shift, with its rates.
#[derive(Clone, Copy, Debug)]
pub struct Placement<V: Vector = DVec2> {
    kind: PlacementKind<V>,
}

#[derive(Clone, Copy, Debug)]
enum PlacementKind<V: Vector> {
    Shift {
        by: V,
        vel: V,
        acc: V,
    },
    Turn {
        pivot: V,
        rot: DVec2,
        omega: f64,
        alpha: f64,
    },
    /// A free body: turned about its centre of mass and moved with it.
    Rigid {
        rest_centre: V,
        centre: V,
        rot: DVec2,
        vel: V,
        omega: f64,
        acc: V,
        alpha: f64,
    },
}

impl<V: Vector> Motion<V> {
    pub fn at(&self, t: f64) -> Placement<V> {
        let kind = match self {
            Motion::Translation { direction, profile } => {
                let k = profile.at(t);
                PlacementKind::Shift {
                    by: *direction * k.s,
                    vel: *direction * k.rate,
                    acc: *direction * k.accel,
                }
            }
            Motion::Rotation { pivot, profile } => {
                let k = profile.at(t);
                PlacementKind::Turn {
                    pivot: *pivot,
                    rot: DVec2::from_angle(k.s),
                    omega: k.rate,
                    alpha: k.accel,
                }
            }
        };
        Placement { kind }
    }
}

impl<V: Vector> Placement<V> {
    /// Where a free body is now, with its rates.
    pub fn of(body: &RigidBody<V>) -> Self {
        let s = &body.state;
        Placement::rigid(
            body.rest_centre,
            s.centre,
            s.angle,
            (s.vel, s.omega),
            (s.acc, s.alpha),
        )
    }

    /// A free body's placement: its centre of mass moved from `rest_centre` to `centre` and the
    /// body turned by `angle` about it, with the centre's and the angle's rates.
    pub fn rigid(
        rest_centre: V,
        centre: V,
        angle: f64,
        (vel, omega): (V, f64),
        (acc, alpha): (V, f64),
    ) -> Self {
        Placement {
            kind: PlacementKind::Rigid {
                rest_centre,
                centre,
                rot: DVec2::from_angle(angle),
                vel,
                omega,
                acc,
                alpha,
            },
        }
    }

    /// The point at rest position `p0` (its position at t = 0).
    #[inline]
    pub fn point(&self, p0: V) -> PointState<V> {
        match self.kind {
            PlacementKind::Shift { by, vel, acc } => PointState {
                pos: p0 + by,
                vel,
                acc,
            },
            // v = ω × r, a = α × r − ω² r (r from the pivot, ω and α along z).
            PlacementKind::Turn {
                pivot,
                rot,
                omega,
                alpha,
            } => {
                let r = (p0 - pivot).turned(rot);
                PointState {
                    pos: pivot + r,
                    vel: r.perp() * omega,
                    acc: r.perp() * alpha - r * (omega * omega),
                }
            }
            PlacementKind::Rigid {
                rest_centre,
                centre,
                rot,
                vel,
                omega,
                acc,
                alpha,
            } => {
                let r = (p0 - rest_centre).turned(rot);
                PointState {
                    pos: centre + r,
                    vel: vel + r.perp() * omega,
                    acc: acc + r.perp() * alpha - r * (omega * omega),
                }
            }
        }
    }

    /// Where the point now at `p` stood at rest: the inverse of [`Placement::point`].
    pub fn to_rest(&self, p: V) -> V {
        match self.kind {
            PlacementKind::Shift { by, .. } => p - by,
            PlacementKind::Turn { pivot, rot, .. } => {
                pivot + (p - pivot).turned(DVec2::new(rot.x, -rot.y))
            }
            PlacementKind::Rigid {
                rest_centre,
                centre,
                rot,
                ..
            } => rest_centre + (p - centre).turned(DVec2::new(rot.x, -rot.y)),
        }
    }
}

/// A thin plate: the segment midway between its faces, and its thickness. Each face has its own
/// layers of wall particles, deep enough for the kernel support, which act only on water on
/// their side; water on the two sides does not interact through it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate<V: Vector = DVec2> {
    /// Ends of the mid-segment at t = 0.
    pub from: V,
    pub to: V,
    pub thickness: f64,
}

impl<V: Vector> Plate<V> {
    /// The unit normal (the mid-segment's direction turned a quarter counter-clockwise): the
    /// side a face's particles act on is the sign of n·(x − from).
    pub fn normal(&self) -> V {
        (self.to - self.from).normalize().perp()
    }
}

/// One body: its wall particles, how it moves (a prescribed `motion`, moved by the water as a
/// `free` body, or neither: it stands still), whether it is a plate.
#[derive(Clone, Debug, PartialEq)]
pub struct Body<V: Vector = DVec2> {
    /// Its particles, indices into the walls.
    pub range: Range<usize>,
    pub motion: Option<Motion<V>>,
    pub free: Option<RigidBody<V>>,
    pub plate: Option<Plate<V>>,
}

impl<V: Vector> Body<V> {
    /// Whether it moves, by prescription or freely.
    pub fn moves(&self) -> bool {
        self.motion.is_some() || self.free.is_some()
    }

    /// Where it is at time t (None: where it was set up).
    pub fn placement(&self, t: f64) -> Option<Placement<V>> {
        match (&self.motion, &self.free) {
            (Some(m), _) => Some(m.at(t)),
            (None, Some(free)) => Some(Placement::of(free)),
            (None, None) => None,
        }
    }
}

/// The bodies of a case with their particles' rest positions and current kinematics.
#[derive(Clone, Debug)]
pub struct Bodies<V: Vector = DVec2> {
    pub list: Vec<Body<V>>,
    /// Wall index of the first body particle: walls before it are the fixed tank walls.
    pub first: usize,
    /// Rest positions (t = 0) of the walls `first..`.
    pub rest: Vec<V>,
    /// For walls `first..`: +1 or −1, the side of its plate a face particle acts on (the sign of
    /// n·(x − from)); 0 for the particles of a solid body.
    pub side: Vec<i8>,
    /// Velocity and acceleration of every wall particle (fixed ones included, at zero); empty
    /// unless some body moves.
    pub vel: Vec<V>,
    pub acc: Vec<V>,
    /// The plates' mid-segments where they are now (for the visibility test).
    pub segments: Vec<Segment<V>>,
}

impl<V: Vector> Default for Bodies<V> {
    fn default() -> Self {
        Self {
            list: Vec::new(),
            first: 0,
            rest: Vec::new(),
            side: Vec::new(),
            vel: Vec::new(),
            acc: Vec::new(),
            segments: Vec::new(),
        }
    }
}

/// A plate's mid-segment at its current position, with the index of its body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment<V: Vector = DVec2> {
    pub a: V,
    pub b: V,
    pub body: usize,
}

impl<V: Vector> Bodies<V> {
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Bytes its vectors hold.
    pub fn heap_bytes(&self) -> usize {
        vec_bytes(&self.rest)
            + vec_bytes(&self.side)
            + vec_bytes(&self.vel)
            + vec_bytes(&self.acc)
            + vec_bytes(&self.segments)
    }

    /// The bodies, if any is a plate that hides pairs from each other (for the list build).
    pub fn plates(&self) -> Option<&Self> {
        self.has_plates().then_some(self)
    }

    /// Whether any body moves.
    pub fn any_moving(&self) -> bool {
        self.list.iter().any(Body::moves)
    }

    /// Whether any body is free.
    pub fn any_free(&self) -> bool {
        self.list.iter().any(|b| b.free.is_some())
    }

    /// The free bodies, in the order of the list.
    pub fn free(&self) -> impl Iterator<Item = &RigidBody<V>> {
        self.list.iter().filter_map(|b| b.free.as_ref())
    }

    pub fn free_mut(&mut self) -> impl Iterator<Item = &mut RigidBody<V>> {
        self.list.iter_mut().filter_map(|b| b.free.as_mut())
    }

    /// Whether any body is a thin plate.
    pub fn has_plates(&self) -> bool {
        !self.segments.is_empty()
    }

    /// Sets up the kinematic arrays for `walls` wall particles and places the bodies at t = 0.
    pub fn prepare(&mut self, walls: usize, pos: &mut [V]) {
        if self.any_moving() {
            self.vel = vec![V::ZERO; walls];
            self.acc = vec![V::ZERO; walls];
        }
        self.segments = self
            .list
            .iter()
            .enumerate()
            .filter_map(|(k, b)| {
                b.plate.map(|p| Segment {
                    a: p.from,
                    b: p.to,
                    body: k,
                })
            })
            .collect();
        self.place(0.0, pos);
    }

    /// Moves the particles of moving bodies to where they are at time t, with their velocity and
    /// acceleration; returns whether anything moved.
    pub fn place(&mut self, t: f64, pos: &mut [V]) -> bool {
        let mut moved = false;
        for (k, body) in self.list.iter().enumerate() {
            let Some(at) = body.placement(t) else {
                continue;
            };
            moved = true;
            for w in body.range.clone() {
                let p = at.point(self.rest[w - self.first]);
                pos[w] = p.pos;
                self.vel[w] = p.vel;
                self.acc[w] = p.acc;
            }
            if let Some(plate) = body.plate {
                let s = self
                    .segments
                    .iter_mut()
                    .find(|s| s.body == k)
                    .expect("every plate has its segment");
                s.a = at.point(plate.from).pos;
                s.b = at.point(plate.to).pos;
            }
        }
        moved
    }

    /// Whether the segment from `x` to `y` crosses a plate's mid-segment: such a pair of fluid
    /// particles does not interact.
    #[inline]
    pub fn blocked(&self, x: V, y: V) -> bool {
        self.segments.iter().any(|s| crosses(x, y, s.a, s.b))
    }

    /// Whether wall particle `w` acts on water at `x`: a plate's face acts only on its side.
    #[inline]
    pub fn acts_on(&self, w: usize, x: V) -> bool {
        if w < self.first {
            return true;
        }
        let side = self.side[w - self.first];
        if side == 0 {
            return true;
        }
        let s = self.segment_of(w);
        let n = (s.b - s.a).perp();
        let d = n.dot(x - s.a);
        if side > 0 { d > 0.0 } else { d < 0.0 }
    }

    fn segment_of(&self, w: usize) -> &Segment<V> {
        self.segments
            .iter()
            .find(|s| self.list[s.body].range.contains(&w))
            .expect("a face particle belongs to a plate")
    }
}

/// Whether the segments pq and ab cross (touching counts as crossing).
#[inline]
fn crosses<V: Vector>(p: V, q: V, a: V, b: V) -> bool {
    let side = |o: V, u: V, v: V| (u - o).perp_dot(v - o);
    let (d1, d2) = (side(a, b, p), side(a, b, q));
    let (d3, d4) = (side(p, q, a), side(p, q, b));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0 && !(d1 == 0.0 && d2 == 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_rates(p: &Profile, t: f64) -> (f64, f64) {
        let e = 1e-5;
        let (a, b, c) = (p.at(t - e).s, p.at(t).s, p.at(t + e).s);
        ((c - a) / (2.0 * e), (c - 2.0 * b + a) / (e * e))
    }

    #[test]
    fn rates_are_the_derivatives_of_the_laws() {
        let laws = [
            Profile::ConstantVelocity {
                start: 0.1,
                speed: 1.5,
            },
            Profile::ConstantAcceleration {
                start: 0.0,
                acceleration: 20.0,
                top_speed: 1.5,
            },
            Profile::Sine {
                amplitude: 0.01,
                second: 0.0,
                period: 1.0,
                ramp: 2.0,
            },
            Profile::Sine {
                amplitude: 0.04,
                second: -3e-4,
                period: 1.2,
                ramp: 0.0,
            },
        ];
        for law in &laws {
            for t in [0.03, 0.2, 0.37, 1.1, 2.6] {
                let k = law.at(t);
                let (rate, accel) = numeric_rates(law, t);
                assert!(
                    (k.rate - rate).abs() < 1e-6,
                    "{law:?} at {t}: {} vs {rate}",
                    k.rate
                );
                assert!(
                    (k.accel - accel).abs() < 1e-3 * (1.0 + accel.abs()),
                    "{law:?} at {t}: {} vs {accel}",
                    k.accel
                );
            }
        }
    }

    #[test]
    fn constant_acceleration_reaches_its_top_speed_and_keeps_it() {
        let p = Profile::ConstantAcceleration {
            start: 0.01,
            acceleration: 10.0,
            top_speed: 1.0,
        };
        assert_eq!(p.at(0.0).s, 0.0);
        // Top speed at 0.11 s after 0.05 m; 0.1 s later 0.1 m further.
        assert!((p.at(0.11).s - 0.05).abs() < 1e-12);
        let k = p.at(0.21);
        assert!((k.s - 0.15).abs() < 1e-12 && k.rate == 1.0 && k.accel == 0.0);
    }

    #[test]
    fn a_sine_starts_from_rest_and_is_plain_after_its_ramp() {
        let p = Profile::Sine {
            amplitude: 0.01,
            second: 0.0,
            period: 1.0,
            ramp: 2.0,
        };
        let k0 = p.at(1e-9);
        assert!(k0.s.abs() < 1e-12 && k0.rate.abs() < 1e-9);
        let k = p.at(2.25);
        assert!((k.s - 0.01).abs() < 1e-12, "{k:?}");
    }

    #[test]
    fn a_table_interpolates_linearly_and_holds_its_ends() {
        let p = Profile::Table {
            points: vec![(0.0, 0.0), (0.1, 0.05), (0.3, 0.45)],
        };
        assert_eq!(p.at(-1.0).s, 0.0);
        assert!((p.at(0.05).s - 0.025).abs() < 1e-15);
        let k = p.at(0.2);
        assert!((k.s - 0.25).abs() < 1e-12 && (k.rate - 2.0).abs() < 1e-12);
        assert_eq!(p.at(9.0).s, 0.45);
    }

    #[test]
    fn a_rotating_point_moves_on_its_circle_with_centripetal_acceleration() {
        let m = Motion::Rotation {
            pivot: DVec2::new(1.0, 0.0),
            profile: Profile::ConstantVelocity {
                start: 0.0,
                speed: 2.0,
            },
        };
        let p = m.at(PI / 4.0).point(DVec2::new(2.0, 0.0));
        assert!((p.pos - DVec2::new(1.0, 1.0)).length() < 1e-12, "{p:?}");
        assert!((p.vel - DVec2::new(-2.0, 0.0)).length() < 1e-12, "{p:?}");
        assert!((p.acc - DVec2::new(0.0, -4.0)).length() < 1e-12, "{p:?}");
    }

    #[test]
    fn segments_cross_only_where_they_intersect() {
        let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(0.0, 1.0));
        assert!(crosses(DVec2::new(-0.1, 0.5), DVec2::new(0.1, 0.5), a, b));
        assert!(!crosses(DVec2::new(-0.1, 1.1), DVec2::new(0.1, 1.1), a, b));
        assert!(!crosses(DVec2::new(0.1, 0.5), DVec2::new(0.2, 0.5), a, b));
        assert!(!crosses(
            DVec2::new(-0.1, -0.05),
            DVec2::new(0.1, -0.05),
            a,
            b
        ));
    }
}
