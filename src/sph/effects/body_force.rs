//! Body forces: gravity and, for a tank that moves, the fictitious force of its frame.

use crate::theory::sloshing::SineSum;
use glam::DVec2;

/// The acceleration every fluid particle feels, in the tank's frame: g − Ẍ(t) e_x, where X(t) is
/// the tank's horizontal displacement (the frame is non-inertial, so its acceleration enters
/// with a minus sign; Faltinsen & Timokha 2009, §2.2).
#[derive(Clone, Debug, Default)]
pub struct BodyForce {
    pub gravity: DVec2,
    pub tank_motion: Option<SineSum>,
}

impl BodyForce {
    pub fn at(&self, t: f64) -> DVec2 {
        match &self.tank_motion {
            Some(x) => self.gravity - DVec2::new(x.acceleration(t), 0.0),
            None => self.gravity,
        }
    }
}
