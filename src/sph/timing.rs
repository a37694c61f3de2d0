//! Opt-in timing of a time step by phase, for `sphlab bench`. The step is written once, generic
//! over a [`StepClock`]; the plain [`Simulation::step`](super::Simulation::step) uses `()`, whose
//! laps are empty inline functions, so an untimed step is the same machine code as before and
//! gives the same numbers bit for bit.

use std::time::Instant;

/// The parts of a time step, in the order they first run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Neighbour search: when the lists are stale (particles may have closed in by the lists'
    /// skin), the counting sort of the fluid by cell, the permutation of its fields and the
    /// rebuild of the lists.
    Neighbours,
    /// Equation of state for every fluid particle and the Adami extrapolation of wall pressure
    /// (and ghost velocity): the first half of the force pass.
    WallPressure,
    /// The momentum equation: the loop over fluid and wall neighbours that writes dv/dt.
    Forces,
    /// The continuity equation and density diffusion: the loop that writes dρ/dt.
    DensityRate,
    /// Half drifts of position and density and the velocity kick.
    Integrate,
    /// Choice of the next dt and the running statistics (speed, acceleration, density extremes).
    TimeStep,
}

impl Phase {
    pub const COUNT: usize = 6;
    pub const ALL: [Phase; Phase::COUNT] = [
        Phase::Neighbours,
        Phase::WallPressure,
        Phase::Forces,
        Phase::DensityRate,
        Phase::Integrate,
        Phase::TimeStep,
    ];

    /// Name used in bench.json and the bench table.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Neighbours => "neighbours",
            Phase::WallPressure => "wall_pressure",
            Phase::Forces => "forces",
            Phase::DensityRate => "density_rate",
            Phase::Integrate => "integrate",
            Phase::TimeStep => "time_step",
        }
    }
}

/// Something that is told when each phase of a step ends.
pub trait StepClock {
    /// The step begins.
    fn start(&mut self);
    /// The time since the previous mark belongs to `phase`.
    fn lap(&mut self, phase: Phase);
}

/// No clock: the untimed step.
impl StepClock for () {
    #[inline(always)]
    fn start(&mut self) {}
    #[inline(always)]
    fn lap(&mut self, _phase: Phase) {}
}

/// Seconds spent in each phase, summed over the steps timed with it.
#[derive(Clone, Debug, Default)]
pub struct PhaseTimes {
    seconds: [f64; Phase::COUNT],
    last: Option<Instant>,
}

impl PhaseTimes {
    pub fn seconds(&self, phase: Phase) -> f64 {
        self.seconds[phase as usize]
    }

    /// All phases together.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }
}

impl StepClock for PhaseTimes {
    fn start(&mut self) {
        self.last = Some(Instant::now());
    }

    fn lap(&mut self, phase: Phase) {
        let now = Instant::now();
        if let Some(last) = self.last {
            self.seconds[phase as usize] += (now - last).as_secs_f64();
        }
        self.last = Some(now);
    }
}
