//! The physical effects a case can declare, one file each, listed once in the registry at the
//! bottom of this file. An effect's file holds everything about it: its case-file table (a serde
//! struct implementing [`Effect`]), its name, labels and the equation the explorer's teaching
//! panel shows (the same text as the code's doc comment), its validation, and its term in the
//! fused neighbour loops of [`crate::sph::scheme`].
//!
//! The registry line says which part of the solver an effect feeds (its slot):
//! - `momentum`: a pairwise term of dv/dt ([`MomentumEffect`]);
//! - `density`: a pairwise term of dρ/dt ([`DensityEffect`]);
//! - `body`: the body force every particle feels ([`BodyEffect`]);
//! - `state`: the equation of state ([`StateEffect`]);
//! - `particle`: a change of each particle's velocity after every step ([`ParticleEffect`]);
//! - `cavity`: a state of its own, kept on a map of the flow's cavities, that pushes on the
//!   water around them (the solver holds it: [`entrapped_air::TrappedAir`]);
//! - `phase`: a second set of particles with its own equation of state, coupled to the water
//!   (the solver holds it: [`air::AirPhase`]);
//! - `shift`: a move of every particle after each step, from its neighbours (the solver's pass:
//!   [`crate::sph::shifting`]).
//!
//! From the registry come [`EffectsSpec`] (the case file's `[effects]` table, unknown effects
//! rejected), [`REGISTRY`] (what front ends list), and [`with_terms`], which turns the declared
//! pairwise effects into one monomorphised chain of terms per slot: an effect a case leaves out
//! is the unit type `()`, which compiles to nothing, so the hot loop carries no branch for it.
//!
//! Adding an effect: a new file here implementing [`Effect`] and its slot's trait, and one line
//! in `registry!` below.

pub mod body_force;

use super::space::Vector;
use glam::DVec2;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::fmt::Debug;

pub use body_force::BodyForce;

/// What an effect says about itself, for the case parser, run.json, the explorer and studies.
#[derive(Debug, PartialEq, Eq)]
pub struct EffectInfo {
    /// Its table in the case file, `[effects.NAME]`, and its name in run.json.
    pub name: &'static str,
    /// For sentences: "artificial viscosity".
    pub label: &'static str,
    /// For the explorer's status bar: "art.visc".
    pub short: &'static str,
    /// What it does, in one line.
    pub summary: &'static str,
    /// What it adds to the equations, as the code computes it.
    pub equation: &'static str,
    /// Where the equation comes from ("" for textbook physics).
    pub source: &'static str,
    /// The explorer's key that switches it off and on; None: the case is defined by it.
    pub switch: Option<char>,
    /// Why a case cannot do without it, if it cannot.
    pub required: Option<&'static str>,
}

/// A field of an effect's table at fault (relative to the table, "" for the table itself) and
/// what is wrong with it.
pub type Invalid = (String, String);

/// An effect's parameters: its `[effects.NAME]` table.
pub trait Effect: DeserializeOwned + Clone + Debug + PartialEq + Send + Sync {
    const INFO: EffectInfo;
    /// Checks the parameters.
    fn validate(&self) -> Result<(), Invalid>;
    /// The parameters as the teaching panel shows them, e.g. "α = 0.1".
    fn values(&self) -> String;
    /// The largest stable time step this effect allows [s] (e.g. a viscous limit).
    fn dt_limit(&self, _: &TermContext) -> f64 {
        f64::INFINITY
    }
    /// Checks the parameters against what the case's resolution and time step can follow.
    fn validate_numerics(&self, _: &Numerics) -> Result<(), Invalid> {
        Ok(())
    }
}

/// What a case's resolution can follow, for [`Effect::validate_numerics`].
#[derive(Clone, Copy, Debug)]
pub struct Numerics {
    /// The largest time step the run will take, cfl · h / c0 [s].
    pub dt: f64,
    /// The fastest flow the case expects (`fluid.max_speed`, which sets c0) [m/s].
    pub max_speed: f64,
}

/// What the pairwise terms are built from.
#[derive(Clone, Copy, Debug)]
pub struct TermContext {
    /// Smoothing length [m].
    pub h: f64,
    /// Speed of sound [m/s].
    pub c0: f64,
    /// Rest density [kg/m³].
    pub rho0: f64,
}

/// What a fluid particle i sees of one neighbour j (fluid or wall) inside the kernel support.
#[derive(Clone, Copy, Debug)]
pub struct Pair<V: Vector = DVec2> {
    /// r_i − r_j
    pub r: V,
    /// |r_i − r_j|²
    pub r2: f64,
    /// ∇_i W_ij
    pub grad: V,
    /// W'(r)/r: ∇_i W_ij = r · grad_factor
    pub grad_factor: f64,
    /// v_i − v_j (for a wall: its ghost velocity)
    pub v_ij: V,
    pub rho_i: f64,
    pub rho_j: f64,
    pub mass_j: f64,
}

/// A pairwise contribution to dv_i/dt. Between two fluid particles (of equal mass) it must be
/// antisymmetric, as momentum conservation asks: j feels the negative of what i feels, which the
/// fluid loop uses to evaluate each pair once.
pub trait MomentumTerm: Copy + Send + Sync + 'static {
    fn acc<V: Vector>(&self, pair: &Pair<V>) -> V;
}

/// A pairwise contribution to the density rates of two fluid particles (of equal mass): (dρ_i/dt,
/// dρ_j/dt), each pair evaluated once. `body` is the body-force acceleration of this step.
pub trait DensityTerm: Copy + Send + Sync + 'static {
    fn drho<V: Vector>(&self, pair: &Pair<V>, body: V) -> (f64, f64);
}

/// An effect with a term in the momentum equation, summed over neighbours.
pub trait MomentumEffect: Effect {
    type Term: MomentumTerm;
    fn term(&self, ctx: &TermContext) -> Self::Term;
}

/// An effect with a term in the continuity equation, summed over neighbours.
pub trait DensityEffect: Effect {
    type Term: DensityTerm;
    fn term(&self, ctx: &TermContext) -> Self::Term;
}

/// An effect that adds to the acceleration every particle feels.
pub trait BodyEffect: Effect {
    fn apply(&self, body: &mut BodyForce);
}

/// An effect that changes each particle's velocity after every step, from its own state alone.
pub trait ParticleEffect: Effect {
    fn relax<V: Vector>(&self, x: V, v: V, dt: f64) -> V;
}

/// The equation of state.
pub trait StateEffect: Effect {
    fn equation_of_state(&self, rho0: f64, c0: f64) -> Tait;
}

// "Not declared". The terms return −0, the identity of floating-point addition, so that
// `() + term` compiles to `term` exactly (+0 would cost an addition and flip −0 to +0).
impl MomentumTerm for () {
    #[inline(always)]
    fn acc<V: Vector>(&self, _: &Pair<V>) -> V {
        V::splat(-0.0)
    }
}

impl DensityTerm for () {
    #[inline(always)]
    fn drho<V: Vector>(&self, _: &Pair<V>, _: V) -> (f64, f64) {
        (-0.0, -0.0)
    }
}

/// Two momentum terms declared together: their sum, first the earlier one in the registry.
impl<A: MomentumTerm, B: MomentumTerm> MomentumTerm for (A, B) {
    #[inline(always)]
    fn acc<V: Vector>(&self, pair: &Pair<V>) -> V {
        self.0.acc(pair) + self.1.acc(pair)
    }
}

impl<A: DensityTerm, B: DensityTerm> DensityTerm for (A, B) {
    #[inline(always)]
    fn drho<V: Vector>(&self, pair: &Pair<V>, body: V) -> (f64, f64) {
        let (a, b) = (self.0.drho(pair, body), self.1.drho(pair, body));
        (a.0 + b.0, a.1 + b.1)
    }
}

/// What [`with_terms`] hands the declared pairwise terms to: a generic method, called once with
/// the concrete chain types of the case, so that the caller builds its loops for exactly them.
pub trait WithTerms {
    type Output;
    fn apply<M: MomentumTerm, D: DensityTerm>(self, momentum: M, density: D) -> Self::Output;
}

/// Defines [`EffectsSpec`], [`REGISTRY`] and [`with_terms`] from one line per effect:
/// `name: Type => slot`, with the effect in `name.rs`.
macro_rules! registry {
    ($($name:ident : $ty:ident => $slot:ident),* $(,)?) => {
        $(
            pub mod $name;
            pub use $name::$ty;
        )*

        /// The `[effects]` table of a case file: the physics it calls for. Only the effects
        /// declared here are computed; any other key is an error.
        #[derive(Clone, Debug, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct EffectsSpec {
            $( pub $name: Option<$ty>, )*
        }

        /// Every effect a case may declare, in the order of the registry.
        pub const REGISTRY: &[&EffectInfo] = &[$(&<$ty as Effect>::INFO),*];

        impl EffectsSpec {
            /// The declared effects, in the order of the registry.
            pub fn declared(&self) -> Vec<&'static EffectInfo> {
                let mut out = Vec::new();
                $( if self.$name.is_some() { out.push(&<$ty as Effect>::INFO); } )*
                out
            }

            /// Whether the effect named `name` is declared.
            pub fn is_declared(&self, name: &str) -> bool {
                self.declared().iter().any(|e| e.name == name)
            }

            /// Declares the effect `name` with its default parameters; an error if its table
            /// has parameters without defaults, or if no effect has that name.
            pub fn declare_with_defaults(&mut self, name: &str) -> Result<(), String> {
                $(
                    if name == stringify!($name) {
                        let p: $ty = toml::from_str("").map_err(|_| {
                            format!("[effects.{name}] has parameters without defaults")
                        })?;
                        self.$name = Some(p);
                        return Ok(());
                    }
                )*
                Err(format!("no effect is called {name}"))
            }

            /// Removes the declared effect `name`; false if it is not declared.
            pub fn remove(&mut self, name: &str) -> bool {
                $( if name == stringify!($name) { return self.$name.take().is_some(); } )*
                false
            }

            /// The parameters of the declared effect `name`, as the teaching panel shows them.
            pub fn values(&self, name: &str) -> Option<String> {
                $(
                    if name == stringify!($name) {
                        return self.$name.as_ref().map(Effect::values);
                    }
                )*
                None
            }

            /// Checks every declared effect and that the required ones are there; the field at
            /// fault is named in full (`effects.artificial_viscosity.alpha`).
            pub fn validate(&self) -> Result<(), Invalid> {
                $(
                    let table = concat!("effects.", stringify!($name));
                    match &self.$name {
                        Some(p) => p.validate().map_err(|(field, message)| {
                            let field = if field.is_empty() {
                                table.to_string()
                            } else {
                                format!("{table}.{field}")
                            };
                            (field, message)
                        })?,
                        None => {
                            if let Some(why) = <$ty as Effect>::INFO.required {
                                return Err((table.to_string(), format!("is required: {why}")));
                            }
                        }
                    }
                )*
                Ok(())
            }

            /// Checks every declared effect against what the resolution can follow.
            pub fn validate_numerics(&self, numerics: &Numerics) -> Result<(), Invalid> {
                $(
                    if let Some(p) = &self.$name {
                        p.validate_numerics(numerics).map_err(|(field, message)| {
                            (format!(concat!("effects.", stringify!($name), ".{}"), field), message)
                        })?;
                    }
                )*
                Ok(())
            }

            /// The smallest time-step limit of the declared effects [s] (∞ if none has one).
            pub fn dt_limit(&self, ctx: &TermContext) -> f64 {
                let mut limit = f64::INFINITY;
                $( if let Some(p) = &self.$name { limit = limit.min(p.dt_limit(ctx)); } )*
                limit
            }

            /// The body force of the declared `body` effects.
            pub fn body_force(&self) -> BodyForce {
                let mut body = BodyForce::default();
                $( registry!(@body $slot, self.$name, body); )*
                body
            }

            /// Whether any `particle` effect is declared.
            pub fn has_particle_effects(&self) -> bool {
                let mut any = false;
                $( registry!(@any_particle $slot, self.$name, any); )*
                any
            }

            /// The velocity after the declared `particle` effects, in registry order.
            #[inline]
            pub fn relax<V: Vector>(&self, x: V, v: V, dt: f64) -> V {
                let mut v = v;
                $( registry!(@relax $slot, self.$name, x, v, dt); )*
                v
            }

            /// The equation of state of the declared `state` effect, if any.
            pub fn equation_of_state(&self, rho0: f64, c0: f64) -> Option<Tait> {
                $( registry!(@state $slot, self.$name, rho0, c0); )*
                None
            }
        }

        registry!(@sort [] [] ; $($name : $ty => $slot,)*);
    };

    (@body body, $field:expr, $body:ident) => {
        if let Some(p) = &$field {
            BodyEffect::apply(p, &mut $body);
        }
    };
    (@body $other:ident, $field:expr, $body:ident) => {};
    (@state state, $field:expr, $rho0:ident, $c0:ident) => {
        if let Some(p) = &$field {
            return Some(p.equation_of_state($rho0, $c0));
        }
    };
    (@state $other:ident, $field:expr, $rho0:ident, $c0:ident) => {};
    (@any_particle particle, $field:expr, $any:ident) => {
        $any |= $field.is_some();
    };
    (@any_particle $other:ident, $field:expr, $any:ident) => {};
    (@relax particle, $field:expr, $x:ident, $v:ident, $dt:ident) => {
        if let Some(p) = &$field {
            $v = ParticleEffect::relax(p, $x, $v, $dt);
        }
    };
    (@relax $other:ident, $field:expr, $x:ident, $v:ident, $dt:ident) => {};

    // Sort the pairwise effects into their slots, keeping the registry's order.
    (@sort [$($m:tt)*] [$($d:tt)*] ; $name:ident : $ty:ident => momentum, $($rest:tt)*) => {
        registry!(@sort [$($m)* ($name)] [$($d)*] ; $($rest)*);
    };
    (@sort [$($m:tt)*] [$($d:tt)*] ; $name:ident : $ty:ident => density, $($rest:tt)*) => {
        registry!(@sort [$($m)*] [$($d)* ($name)] ; $($rest)*);
    };
    (@sort [$($m:tt)*] [$($d:tt)*] ; $name:ident : $ty:ident => $other:ident, $($rest:tt)*) => {
        registry!(@sort [$($m)*] [$($d)*] ; $($rest)*);
    };
    (@sort [$($m:tt)*] [$($d:tt)*] ; ) => {
        /// Builds the terms of the declared pairwise effects and calls `with` once, with one
        /// chain per slot: `((), a)` for one declared term, `(((), a), b)` for two, `()` for none.
        pub fn with_terms<W: WithTerms>(spec: &EffectsSpec, ctx: &TermContext, with: W) -> W::Output {
            registry!(@chain spec, ctx, with, (), [$($m)*], [$($d)*])
        }
    };

    // One declared-or-not branch per pairwise effect: momentum first, then density.
    (@chain $spec:ident, $ctx:ident, $with:ident, $acc:tt, [($name:ident) $($rest:tt)*], $d:tt) => {
        match &$spec.$name {
            Some($name) => {
                let $name = MomentumEffect::term($name, $ctx);
                registry!(@chain $spec, $ctx, $with, ($acc, $name), [$($rest)*], $d)
            }
            None => registry!(@chain $spec, $ctx, $with, $acc, [$($rest)*], $d),
        }
    };
    (@chain $spec:ident, $ctx:ident, $with:ident, $m:tt, [], $d:tt) => {
        registry!(@density $spec, $ctx, $with, $m, (), $d)
    };
    (@density $spec:ident, $ctx:ident, $with:ident, $m:tt, $acc:tt, [($name:ident) $($rest:tt)*]) => {
        match &$spec.$name {
            Some($name) => {
                let $name = DensityEffect::term($name, $ctx);
                registry!(@density $spec, $ctx, $with, $m, ($acc, $name), [$($rest)*])
            }
            None => registry!(@density $spec, $ctx, $with, $m, $acc, [$($rest)*]),
        }
    };
    (@density $spec:ident, $ctx:ident, $with:ident, $m:tt, $d:tt, []) => {
        $with.apply($m, $d)
    };
}

// The registry: every effect a case can declare, one line each (name: type => slot).
registry! {
    gravity: Gravity => body,
    pressure: Pressure => state,
    artificial_viscosity: ArtificialViscosity => momentum,
    laminar_viscosity: LaminarViscosity => momentum,
    density_diffusion: DensityDiffusion => density,
    tank_motion: TankMotion => body,
    wave_damping: WaveDamping => particle,
    entrapped_air: EntrappedAir => cavity,
    air: Air => phase,
    particle_shifting: ParticleShifting => shift,
}

pub use pressure::Tait;

/// The registry's entry for the effect named `name`.
pub fn find(name: &str) -> Option<&'static EffectInfo> {
    REGISTRY.iter().copied().find(|e| e.name == name)
}

/// The effect the explorer's key `key` switches off and on.
pub fn switched_by(key: char) -> Option<&'static EffectInfo> {
    REGISTRY.iter().copied().find(|e| e.switch == Some(key))
}

/// A number the case file gives: finite and > 0.
pub fn positive(field: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((field.into(), format!("must be a positive number, got {v}")))
    }
}

/// A number the case file gives: finite and ≥ 0.
pub fn non_negative(field: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((field.into(), format!("must be zero or positive, got {v}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_registry_names_each_effect_once_with_its_table() {
        for (k, e) in REGISTRY.iter().enumerate() {
            assert!(
                REGISTRY[..k].iter().all(|o| o.name != e.name),
                "{} twice",
                e.name
            );
            let mut spec = EffectsSpec::default();
            assert!(
                !spec.remove(e.name),
                "{} is not declared by default",
                e.name
            );
            assert!(spec.declared().is_empty());
        }
        let keys: Vec<char> = REGISTRY.iter().filter_map(|e| e.switch).collect();
        for (k, c) in keys.iter().enumerate() {
            assert!(!keys[..k].contains(c), "key {c} switches two effects");
        }
        assert!(
            REGISTRY
                .iter()
                .all(|e| e.required.is_none() || e.switch.is_none()),
            "a required effect cannot be switched off"
        );
    }

    #[test]
    fn declared_effects_parse_validate_and_come_off() {
        let spec: EffectsSpec = toml::from_str(
            "[gravity]\ng = 9.81\n[pressure]\ngamma = 7.0\n[artificial_viscosity]\nalpha = 0.1\n",
        )
        .unwrap();
        let names: Vec<&str> = spec.declared().iter().map(|e| e.name).collect();
        assert_eq!(names, ["gravity", "pressure", "artificial_viscosity"]);
        assert!(spec.validate().is_ok());
        assert_eq!(spec.values("artificial_viscosity").unwrap(), "α = 0.1");
        let mut off = spec.clone();
        assert!(off.remove("artificial_viscosity"));
        assert!(!off.is_declared("artificial_viscosity"));
        let mut bad = spec.clone();
        bad.remove("pressure");
        let (field, message) = bad.validate().unwrap_err();
        assert_eq!(field, "effects.pressure");
        assert!(message.starts_with("is required"), "{message}");
        let negative: EffectsSpec =
            toml::from_str("[pressure]\ngamma = 7.0\n[artificial_viscosity]\nalpha = -1.0\n")
                .unwrap();
        assert_eq!(
            negative.validate().unwrap_err().0,
            "effects.artificial_viscosity.alpha"
        );
        let unknown = toml::from_str::<EffectsSpec>("[surface_tension]\nsigma = 0.07\n");
        assert!(unknown.unwrap_err().to_string().contains("unknown field"));
    }
}
