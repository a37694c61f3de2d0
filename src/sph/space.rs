//! The dimension switch. The solver is generic over its vector type: [`DVec2`] in the plane
//! (x along, y up), [`DVec3`] in space (x along, y across, z up). The last axis is always up.
//! Everything that differs between two and three dimensions is said here, once: how many axes
//! there are, the narrow (f32) vector of the neighbour search's displacement bounds, and a few
//! constructors; the kernels read [`Vector::DIM`] for their normalisation.

use glam::{DVec2, DVec3, Vec2, Vec3};
use std::fmt::Debug;
use std::iter::Sum;
use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign};

/// A position, velocity or force in the solver's space. glam's own methods, named as glam names
/// them, so that code written for one dimension reads the same for the other.
pub trait Vector:
    Copy
    + Debug
    + std::fmt::Display
    + Default
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
    + Sum
    + Index<usize, Output = f64>
    + IndexMut<usize>
{
    /// Axes: 2 or 3.
    const DIM: usize;
    const ZERO: Self;
    const ONE: Self;
    const INFINITY: Self;
    const NEG_INFINITY: Self;
    /// The f32 vector in which the neighbour search bounds the particles' displacements.
    type Narrow: NarrowVector;

    fn splat(v: f64) -> Self;
    /// `a` and `b` on the first two axes, 0 on the third: a pair of scalars carried through a
    /// permutation buffer of vectors.
    fn pair(a: f64, b: f64) -> Self;
    /// `v` on axis `axis`, 0 elsewhere.
    fn along(axis: usize, v: f64) -> Self;
    fn dot(self, other: Self) -> f64;
    fn length_squared(self) -> f64;
    fn length(self) -> f64;
    fn min(self, other: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn abs(self) -> Self;
    fn is_finite(self) -> bool;
    fn is_nan(self) -> bool;
    fn as_narrow(self) -> Self::Narrow;
    fn from_narrow(n: Self::Narrow) -> Self;

    fn normalize(self) -> Self;
    /// The components on x, y and z (0 on z in the plane), and back (z ignored in the plane):
    /// for loops that keep a vector's components in separate arrays.
    fn to_array3(self) -> [f64; 3];
    fn from_array3(a: [f64; 3]) -> Self;
    /// The vector whose x and up components are `p`'s (0 across, in space): how a vector of the
    /// vertical plane (the body force, a body's motion) lives in this space.
    fn from_plane(p: DVec2) -> Self;
    /// The x and up components.
    fn to_plane(self) -> DVec2;

    /// The vertical component (the last axis).
    #[inline(always)]
    fn up(self) -> f64 {
        self[Self::DIM - 1]
    }

    // Bodies turn in the vertical plane through the first axis (x, up): about the axis out of
    // the plane, or in space about the y axis. An angle's cosine and sine are a `DVec2` in both.

    /// The vector turned a quarter counter-clockwise in the (x, up) plane (seen with x to the
    /// right and up up): ω × r for a unit rate of turn.
    fn perp(self) -> Self;
    /// The turn's moment of `other` about the origin at `self`: self × other along the axis of
    /// turning.
    fn perp_dot(self, other: Self) -> f64;
    /// The vector turned by the angle whose (cos, sin) is `rot`, in the (x, up) plane.
    fn turned(self, rot: DVec2) -> Self;
}

/// The f32 vector of [`Vector::Narrow`].
pub trait NarrowVector:
    Copy + Debug + Default + PartialEq + Send + Sync + 'static + AddAssign + Sub<Output = Self>
{
    const ZERO: Self;
    const INFINITY: Self;
    const NEG_INFINITY: Self;
    fn length_squared(self) -> f32;
    fn length(self) -> f32;
    fn min(self, other: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn is_finite(self) -> bool;
}

macro_rules! narrow {
    ($t:ty) => {
        impl NarrowVector for $t {
            const ZERO: Self = <$t>::ZERO;
            const INFINITY: Self = <$t>::INFINITY;
            const NEG_INFINITY: Self = <$t>::NEG_INFINITY;
            #[inline(always)]
            fn length_squared(self) -> f32 {
                <$t>::length_squared(self)
            }
            #[inline(always)]
            fn length(self) -> f32 {
                <$t>::length(self)
            }
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                <$t>::min(self, other)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                <$t>::max(self, other)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
        }
    };
}

narrow!(Vec2);
narrow!(Vec3);

/// The methods both glam types have under the same names.
macro_rules! common {
    ($t:ty) => {
        const ZERO: Self = <$t>::ZERO;
        const ONE: Self = <$t>::ONE;
        const INFINITY: Self = <$t>::INFINITY;
        const NEG_INFINITY: Self = <$t>::NEG_INFINITY;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            <$t>::splat(v)
        }
        #[inline(always)]
        fn along(axis: usize, v: f64) -> Self {
            let mut a = <$t>::ZERO;
            a[axis] = v;
            a
        }
        #[inline(always)]
        fn dot(self, other: Self) -> f64 {
            <$t>::dot(self, other)
        }
        #[inline(always)]
        fn length_squared(self) -> f64 {
            <$t>::length_squared(self)
        }
        #[inline(always)]
        fn length(self) -> f64 {
            <$t>::length(self)
        }
        #[inline(always)]
        fn min(self, other: Self) -> Self {
            <$t>::min(self, other)
        }
        #[inline(always)]
        fn max(self, other: Self) -> Self {
            <$t>::max(self, other)
        }
        #[inline(always)]
        fn abs(self) -> Self {
            <$t>::abs(self)
        }
        #[inline(always)]
        fn is_finite(self) -> bool {
            <$t>::is_finite(self)
        }
        #[inline(always)]
        fn is_nan(self) -> bool {
            <$t>::is_nan(self)
        }
        #[inline(always)]
        fn normalize(self) -> Self {
            <$t>::normalize(self)
        }
    };
}

impl Vector for DVec2 {
    const DIM: usize = 2;
    type Narrow = Vec2;
    common!(DVec2);
    #[inline(always)]
    fn to_array3(self) -> [f64; 3] {
        [self.x, self.y, 0.0]
    }
    #[inline(always)]
    fn from_array3(a: [f64; 3]) -> Self {
        DVec2::new(a[0], a[1])
    }
    #[inline(always)]
    fn from_plane(p: DVec2) -> Self {
        p
    }
    #[inline(always)]
    fn to_plane(self) -> DVec2 {
        self
    }
    #[inline(always)]
    fn perp(self) -> Self {
        DVec2::perp(self)
    }
    #[inline(always)]
    fn perp_dot(self, other: Self) -> f64 {
        DVec2::perp_dot(self, other)
    }
    #[inline(always)]
    fn turned(self, rot: DVec2) -> Self {
        rot.rotate(self)
    }
    #[inline(always)]
    fn pair(a: f64, b: f64) -> Self {
        DVec2::new(a, b)
    }
    #[inline(always)]
    fn as_narrow(self) -> Vec2 {
        self.as_vec2()
    }
    #[inline(always)]
    fn from_narrow(n: Vec2) -> Self {
        n.as_dvec2()
    }
}

impl Vector for DVec3 {
    const DIM: usize = 3;
    type Narrow = Vec3;
    common!(DVec3);
    #[inline(always)]
    fn to_array3(self) -> [f64; 3] {
        self.to_array()
    }
    #[inline(always)]
    fn from_array3(a: [f64; 3]) -> Self {
        DVec3::from_array(a)
    }
    #[inline(always)]
    fn from_plane(p: DVec2) -> Self {
        DVec3::new(p.x, 0.0, p.y)
    }
    #[inline(always)]
    fn to_plane(self) -> DVec2 {
        DVec2::new(self.x, self.z)
    }
    #[inline(always)]
    fn perp(self) -> Self {
        DVec3::new(-self.z, 0.0, self.x)
    }
    #[inline(always)]
    fn perp_dot(self, other: Self) -> f64 {
        self.x * other.z - self.z * other.x
    }
    #[inline(always)]
    fn turned(self, rot: DVec2) -> Self {
        DVec3::new(
            rot.x * self.x - rot.y * self.z,
            self.y,
            rot.y * self.x + rot.x * self.z,
        )
    }
    #[inline(always)]
    fn pair(a: f64, b: f64) -> Self {
        DVec3::new(a, b, 0.0)
    }
    #[inline(always)]
    fn as_narrow(self) -> Vec3 {
        self.as_vec3()
    }
    #[inline(always)]
    fn from_narrow(n: Vec3) -> Self {
        n.as_dvec3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_axis_is_up() {
        assert_eq!(DVec2::new(1.0, 2.0).up(), 2.0);
        assert_eq!(DVec3::new(1.0, 2.0, 3.0).up(), 3.0);
        assert_eq!(<DVec3 as Vector>::along(2, 5.0), DVec3::new(0.0, 0.0, 5.0));
        assert_eq!(<DVec2 as Vector>::pair(1.0, 2.0), DVec2::new(1.0, 2.0));
    }

    /// In space a body turns in the (x, z) plane exactly as it turns in the plane.
    #[test]
    fn turning_in_space_is_turning_in_the_vertical_plane() {
        let rot = DVec2::from_angle(0.3);
        let (p, q) = (DVec2::new(0.4, -1.1), DVec2::new(2.0, 0.7));
        let lift = |v: DVec2| DVec3::new(v.x, 0.25, v.y);
        let same = |a: DVec3, b: DVec2| (a - lift(b)).length() < 1e-15;
        assert!(same(lift(p).turned(rot), p.turned(rot)));
        assert!((Vector::perp(lift(p)) - DVec3::new(-p.y, 0.0, p.x)).length() == 0.0);
        assert_eq!(lift(p).perp_dot(lift(q)), p.perp_dot(q));
        // ω × r with ω along −y: the counter-clockwise sense seen with x right and z up.
        let w = DVec3::new(0.0, -1.0, 0.0);
        assert!((w.cross(lift(p)) - Vector::perp(lift(p))).length() < 1e-15);
        assert!(same(lift(p), p));
    }
}
