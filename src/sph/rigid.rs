//! Free rigid bodies, moved by the water, gravity, springs and contact: Newton's and Euler's
//! equations for the centre of mass and the angle, advanced by the water's own splitting (half
//! drift, kick with the loads of the half step, half drift; see [`crate::sph::integrator`]).
//!
//! The water's load on a body is the reaction to the body's wall terms in the water's momentum
//! equation, summed over its particles, so that the two are equal and opposite: what the water
//! gains, the body loses (Monaghan, Kos & Issa 2003, J. Waterway Port Coastal Ocean Eng. 129,
//! eq. 3.3, with Adami et al. 2012's walls as the body's boundary).
//!
//! In 2D a body has three degrees of freedom, surge (x), heave (y) and roll (the angle); a
//! [`Dofs`] says which are free, a hinge makes roll about a fixed point the only one.

use super::space::Vector;
use glam::DVec2;

/// Which degrees of freedom a body has (true: free).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dofs {
    pub surge: bool,
    pub heave: bool,
    pub roll: bool,
}

impl Dofs {
    pub const ALL: Dofs = Dofs {
        surge: true,
        heave: true,
        roll: true,
    };
}

/// A linear spring (or mooring line) from a fixed anchor to a point of the body, with a dashpot:
/// F = −(k (L − L0) + c dL/dt) along the line, pulling and pushing alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring<V: Vector = DVec2> {
    pub anchor: V,
    /// The body's point at rest (t = 0).
    pub attach: V,
    /// k [N/m per metre of depth].
    pub stiffness: f64,
    /// L0 [m].
    pub rest_length: f64,
    /// c [N s/m per metre of depth].
    pub damping: f64,
}

impl<V: Vector> Spring<V> {
    /// The spring's force on the body at the attachment point `p` moving at `v`.
    pub fn force(&self, p: V, v: V) -> V {
        let d = p - self.anchor;
        let length = d.length();
        if length <= 0.0 {
            return V::ZERO;
        }
        let u = d / length;
        u * -(self.stiffness * (length - self.rest_length) + self.damping * v.dot(u))
    }

    /// k (L − L0)² / 2 at the attachment point `p`.
    pub fn energy(&self, p: V) -> f64 {
        let stretch = (p - self.anchor).length() - self.rest_length;
        0.5 * self.stiffness * stretch * stretch
    }
}

/// Where a body is and how it moves: its centre of mass, its angle (counter-clockwise from its
/// rest orientation), their rates, and the accelerations of the last kick (which the walls'
/// pressure extrapolation reads, Adami et al. 2012 eq. 27).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigidState<V: Vector = DVec2> {
    pub centre: V,
    pub angle: f64,
    pub vel: V,
    pub omega: f64,
    pub acc: V,
    pub alpha: f64,
}

/// A force and its moment about the body's centre of mass [N, N m, per metre of depth].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads<V: Vector = DVec2> {
    pub force: V,
    pub moment: f64,
}

impl<V: Vector> Loads<V> {
    /// The load of `force` acting at `at` on a body whose centre of mass is `centre`.
    pub fn at(force: V, at: V, centre: V) -> Self {
        Loads {
            force,
            moment: (at - centre).perp_dot(force),
        }
    }
}

impl<V: Vector> Loads<V> {
    /// The same load with its moment taken about `to` instead of about `from`.
    pub fn moved(self, from: V, to: V) -> Self {
        Loads {
            force: self.force,
            moment: self.moment + (from - to).perp_dot(self.force),
        }
    }
}

/// The force the fluid exerts on one wall particle [N per metre of depth].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallLoad<V: Vector = DVec2> {
    pub pressure: V,
    pub viscous: V,
}

/// The contact load on a free body (moment about its centre of mass) from the tank's floor,
/// side walls and roof (if `roof`), [x0, x1, y0, y1] = `tank`, from the fixed rectangles
/// `obstacles` ([x0, x1, y0, y1] each) and from the fixed `faces` [a, b] of polygons (the water
/// on their right, going from a to b), on its particles at `pos` moving at `vel`.
pub fn tank_contact<V: Vector>(
    contact: &Contact,
    centre: V,
    pos: &[V],
    vel: &[V],
    (tank, roof): ([f64; 4], bool),
    (obstacles, faces): (&[[f64; 4]], &[[V; 2]]),
) -> Loads<V> {
    let [x0, x1, y0, y1] = tank;
    let mut loads = Loads::default();
    for (&p, &v) in pos.iter().zip(vel) {
        // From the nearest point of each face, on the water's side only.
        for &[a, b] in faces {
            let ab = b - a;
            let q = a + ab * ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            let distance = (p - q).length();
            if distance > 0.0 && distance < contact.reach && (p - a).perp_dot(ab) > 0.0 {
                let n = (p - q) / distance;
                loads += Loads::at(contact.force(contact.reach - distance, n, v), p, centre);
            }
        }
        // From the nearest point of each obstacle; a particle inside one (never, while contact
        // holds) gets nothing rather than a push in an arbitrary direction.
        for &[a0, a1, b0, b1] in obstacles {
            let mut q = p;
            (q[0], q[V::DIM - 1]) = (p[0].clamp(a0, a1), p.up().clamp(b0, b1));
            let distance = (p - q).length();
            if distance > 0.0 && distance < contact.reach {
                let n = (p - q) / distance;
                loads += Loads::at(contact.force(contact.reach - distance, n, v), p, centre);
            }
        }
        // Distance to each face and the face's normal into the tank.
        let (x, up) = (V::along(0, 1.0), V::along(V::DIM - 1, 1.0));
        let faces = [
            (p.up() - y0, up),
            (p[0] - x0, x),
            (x1 - p[0], -x),
            (if roof { y1 - p.up() } else { f64::INFINITY }, -up),
        ];
        for (distance, n) in faces {
            let depth = contact.reach - distance;
            if depth > 0.0 {
                loads += Loads::at(contact.force(depth, n, v), p, centre);
            }
        }
    }
    loads
}

/// One free body's particles now, for contact between bodies.
pub struct ContactSide<'a, V: Vector = DVec2> {
    pub contact: &'a Contact,
    pub centre: V,
    pub pos: &'a [V],
    pub vel: &'a [V],
}

/// The contact loads between two free bodies (each about its own centre of mass), equal and
/// opposite particle pair by particle pair, so that contact conserves momentum as the water
/// does. Two bodies whose particles cannot come within reach are skipped at once.
pub fn pair_contact<V: Vector>(a: &ContactSide<V>, b: &ContactSide<V>) -> (Loads<V>, Loads<V>) {
    let radius = |s: &ContactSide<V>| {
        s.pos
            .iter()
            .map(|p| (*p - s.centre).length())
            .fold(0.0, f64::max)
    };
    let reach = a.contact.pair_reach.max(b.contact.pair_reach);
    let (mut la, mut lb) = (Loads::default(), Loads::default());
    if (a.centre - b.centre).length() > radius(a) + radius(b) + reach {
        return (la, lb);
    }
    // The softer damping and the smaller friction of the two.
    let c = Contact {
        damping: a.contact.damping.min(b.contact.damping),
        friction: a.contact.friction.min(b.contact.friction),
        ..*a.contact
    };
    for (&p, &vp) in a.pos.iter().zip(a.vel) {
        for (&q, &vq) in b.pos.iter().zip(b.vel) {
            let d = p - q;
            let distance = d.length();
            if distance > 0.0 && distance < reach {
                let f = c.force(reach - distance, d / distance, vp - vq);
                la += Loads::at(f, p, a.centre);
                lb += Loads::at(-f, q, b.centre);
            }
        }
    }
    (la, lb)
}

impl<V: Vector> std::ops::Add for Loads<V> {
    type Output = Loads<V>;
    fn add(self, o: Loads<V>) -> Loads<V> {
        Loads {
            force: self.force + o.force,
            moment: self.moment + o.moment,
        }
    }
}

impl<V: Vector> std::ops::AddAssign for Loads<V> {
    fn add_assign(&mut self, o: Loads<V>) {
        *self = *self + o;
    }
}

/// A free body's constants and its state.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidBody<V: Vector = DVec2> {
    /// [kg per metre of depth].
    pub mass: f64,
    /// About the centre of mass [kg m² per metre of depth].
    pub inertia: f64,
    /// The centre of mass at rest (t = 0).
    pub rest_centre: V,
    pub dofs: Dofs,
    /// A fixed point the body turns about (then roll is its only freedom).
    pub hinge: Option<V>,
    pub springs: Vec<Spring<V>>,
    /// Coulomb's coefficient against walls and other bodies.
    pub friction: f64,
    /// Held still until this time [s].
    pub release: f64,
    pub state: RigidState<V>,
}

/// Friction of a body that does not say: wet wood or plastic on glass lies around 0.2-0.4.
pub const DEFAULT_FRICTION: f64 = 0.3;

impl<V: Vector> RigidBody<V> {
    /// A body at rest where it was set up, moving at `vel` and turning at `omega`.
    pub fn new(mass: f64, inertia: f64, centre: V, dofs: Dofs, vel: V, omega: f64) -> Self {
        let mut body = RigidBody {
            mass,
            inertia,
            rest_centre: centre,
            dofs,
            hinge: None,
            springs: Vec::new(),
            friction: DEFAULT_FRICTION,
            release: 0.0,
            state: RigidState {
                centre,
                ..RigidState::default()
            },
        };
        body.state.vel = Self::free_part(dofs, vel);
        body.state.omega = if dofs.roll { omega } else { 0.0 };
        body
    }

    /// Where the body's point at rest position `p0` is now, and its velocity.
    pub fn point(&self, p0: V) -> (V, V) {
        let s = &self.state;
        let r = (p0 - self.rest_centre).turned(DVec2::from_angle(s.angle));
        (s.centre + r, s.vel + r.perp() * s.omega)
    }

    /// x ← x + dt/2 v for the centre and θ ← θ + dt/2 ω (about the hinge, if any).
    pub fn drift(&mut self, half: f64) {
        let s = &mut self.state;
        s.angle += half * s.omega;
        match self.hinge {
            Some(h) => {
                let r = (self.rest_centre - h).turned(DVec2::from_angle(s.angle));
                s.centre = h + r;
                s.vel = r.perp() * s.omega;
            }
            None => s.centre += s.vel * half,
        }
    }

    /// v ← v + dt F/M and ω ← ω + dt T/I for the free degrees of freedom, from the loads of the
    /// half step (Newton and Euler; about a hinge, T and I are taken about it, with I + M r²).
    pub fn kick(&mut self, loads: Loads<V>, dt: f64) {
        let s = &mut self.state;
        match self.hinge {
            Some(h) => {
                let r = s.centre - h;
                let moment = loads.moment + r.perp_dot(loads.force);
                s.alpha = moment / (self.inertia + self.mass * r.length_squared());
                let omega = s.omega;
                s.omega += dt * s.alpha;
                s.acc = r.perp() * s.alpha - r * (omega * omega);
                s.vel = r.perp() * s.omega;
            }
            None => {
                let acc = loads.force / self.mass;
                s.acc = Self::free_part(self.dofs, acc);
                s.alpha = if self.dofs.roll {
                    loads.moment / self.inertia
                } else {
                    0.0
                };
                s.vel += s.acc * dt;
                s.omega += dt * s.alpha;
            }
        }
    }

    /// `v` on the free translations: surge along x, heave up (and none across, in space).
    fn free_part(dofs: Dofs, v: V) -> V {
        let mut free = V::ZERO;
        if dofs.surge {
            free[0] = v[0];
        }
        if dofs.heave {
            free[V::DIM - 1] = v.up();
        }
        free
    }

    /// The springs' loads now.
    pub fn spring_loads(&self) -> Loads<V> {
        let mut loads = Loads::default();
        for s in &self.springs {
            let (p, v) = self.point(s.attach);
            loads += Loads::at(s.force(p, v), p, self.state.centre);
        }
        loads
    }

    /// Kinetic energy, potential energy in the body force `g`, and the springs' elastic energy.
    pub fn energy(&self, g: V) -> f64 {
        let s = &self.state;
        let springs: f64 = self
            .springs
            .iter()
            .map(|sp| sp.energy(self.point(sp.attach).0))
            .sum();
        0.5 * self.mass * s.vel.length_squared() + 0.5 * self.inertia * s.omega * s.omega
            - self.mass * g.dot(s.centre)
            + springs
    }

    /// Momentum [kg m/s per metre of depth].
    pub fn momentum(&self) -> V {
        self.state.vel * self.mass
    }
}

/// How close a body particle's centre comes to a face before contact pushes it back, in dx: a
/// body's particles stand dx/2 inside its surface, so at 1.5 dx one layer of water particles
/// stays between its surface and the face. Closing that last gap would crush the layer: a box
/// of density 1200 settling at reach 0.5 dx compressed the water under it by 11% (the health
/// check's band is 10%).
pub const CONTACT_REACH: f64 = 1.5;

/// Contact between a body's particles and the solids around it: a spring-dashpot along the
/// normal and friction along the face, the discrete-element model of Cundall & Strack (1979,
/// Géotechnique 29) that SPH codes couple to floating bodies (Canelas et al. 2016, Int. J. Numer.
/// Meth. Fluids 80). A body particle touches a face when its centre comes within `reach` of it
/// ([`CONTACT_REACH`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Normal stiffness per particle [N/m per metre of depth]: the water's bulk modulus ρ0 c0²
    /// in the weakly-compressible model, so that a body presses on the floor no softer than on
    /// the water.
    pub stiffness: f64,
    /// Normal damping per particle [N s/m per metre of depth].
    pub damping: f64,
    /// Coulomb's friction coefficient.
    pub friction: f64,
    /// [`CONTACT_REACH`] dx.
    pub reach: f64,
    /// How close the particles of two bodies come before contact pushes them apart:
    /// ([`CONTACT_REACH`] + 1/2) dx, one layer of water between their surfaces as at a face.
    pub pair_reach: f64,
}

impl Contact {
    /// The force on a body particle `depth` into a face (≥ 0) with inward normal `n` (pointing
    /// away from the face, into the water), moving at `v`.
    pub fn force<V: Vector>(&self, depth: f64, n: V, v: V) -> V {
        let vn = v.dot(n);
        let normal = (self.stiffness * depth - self.damping * vn).max(0.0);
        if normal == 0.0 {
            return V::ZERO;
        }
        let vt = v - n * vn;
        let slip = vt.length();
        // Viscous friction up to Coulomb's limit: a body that slides slows, one at rest stays.
        let friction = if slip > 0.0 {
            vt * -(self.damping * slip).min(self.friction * normal) / slip
        } else {
            V::ZERO
        };
        n * normal + friction
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of the water's splitting with constant loads.
    fn step(b: &mut RigidBody, loads: Loads, dt: f64) {
        b.drift(0.5 * dt);
        b.kick(loads, dt);
        b.drift(0.5 * dt);
    }

    #[test]
    fn a_free_body_falls_as_a_stone_and_turns_as_it_is_pushed() {
        let mut b = RigidBody::new(2.0, 0.5, DVec2::new(0.0, 1.0), Dofs::ALL, DVec2::ZERO, 0.0);
        let g = DVec2::new(0.0, -9.81);
        let dt = 1e-3;
        for _ in 0..1000 {
            let loads = Loads {
                force: b.mass * g,
                moment: 0.5,
            };
            step(&mut b, loads, dt);
        }
        // The splitting is exact for constant accelerations: y = 1 − g t²/2, θ = (T/I) t²/2.
        assert!(
            (b.state.centre.y - (1.0 - 0.5 * 9.81)).abs() < 1e-9,
            "{b:?}"
        );
        assert!((b.state.angle - 0.5).abs() < 1e-9, "{b:?}");
    }

    #[test]
    fn held_degrees_of_freedom_do_not_move() {
        let dofs = Dofs {
            surge: false,
            heave: true,
            roll: false,
        };
        let mut b = RigidBody::new(1.0, 1.0, DVec2::ZERO, dofs, DVec2::new(3.0, 1.0), 2.0);
        b.kick(
            Loads {
                force: DVec2::new(5.0, -1.0),
                moment: 4.0,
            },
            0.1,
        );
        b.drift(0.05);
        assert_eq!(b.state.vel.x, 0.0);
        assert_eq!(b.state.omega, 0.0);
        assert!((b.state.vel.y - 0.9).abs() < 1e-12);
    }

    #[test]
    fn a_pendulum_on_its_hinge_keeps_its_length_and_energy() {
        // A point-like bob 1 m below its hinge, released from 10°: period 2π sqrt(L/g).
        let mut b = RigidBody::new(
            1.0,
            1e-9,
            DVec2::new(0.0, -1.0),
            Dofs::ALL,
            DVec2::ZERO,
            0.0,
        );
        b.hinge = Some(DVec2::ZERO);
        b.state.angle = 10f64.to_radians();
        b.drift(0.0);
        let g = DVec2::new(0.0, -9.81);
        let e0 = b.energy(g);
        let dt = 1e-4;
        let period = 2.0 * std::f64::consts::PI * (1.0 / 9.81f64).sqrt();
        let mut crossings = Vec::new();
        let mut t = 0.0;
        while t < 2.0 * period {
            let before = b.state.angle;
            let loads = Loads {
                force: b.mass * g,
                moment: 0.0,
            };
            step(&mut b, loads, dt);
            t += dt;
            if before > 0.0 && b.state.angle <= 0.0 {
                crossings.push(t);
            }
            assert!(((b.state.centre).length() - 1.0).abs() < 1e-12);
        }
        // Small-angle period within 0.2% (10° lengthens it by 0.19%).
        let measured = crossings[1] - crossings[0];
        assert!(
            (measured / period - 1.0).abs() < 0.003,
            "{measured} vs {period}"
        );
        assert!(
            (b.energy(g) - e0).abs() < 1e-6 * e0.abs(),
            "{} vs {e0}",
            b.energy(g)
        );
    }

    #[test]
    fn a_spring_pulls_back_to_its_rest_length() {
        let s = Spring {
            anchor: DVec2::ZERO,
            attach: DVec2::new(2.0, 0.0),
            stiffness: 10.0,
            rest_length: 1.5,
            damping: 0.0,
        };
        let f = s.force(DVec2::new(2.0, 0.0), DVec2::ZERO);
        assert!((f - DVec2::new(-5.0, 0.0)).length() < 1e-12);
        assert!((s.energy(DVec2::new(2.0, 0.0)) - 1.25).abs() < 1e-12);
    }

    #[test]
    fn contact_pushes_out_and_never_pulls() {
        let c = Contact {
            stiffness: 1e5,
            damping: 10.0,
            friction: 0.5,
            reach: 0.001,
            pair_reach: 0.0013,
        };
        let n = DVec2::Y;
        assert!(c.force(1e-4, n, DVec2::ZERO).y > 0.0);
        // Leaving the face fast: the dashpot would pull, the contact does not.
        assert_eq!(c.force(1e-6, n, DVec2::new(0.0, 10.0)), DVec2::ZERO);
        // Friction opposes the slip and stays within μ N.
        let f = c.force(1e-4, n, DVec2::new(100.0, 0.0));
        assert!(f.x < 0.0 && f.x.abs() <= 0.5 * f.y + 1e-12, "{f}");
    }
}
