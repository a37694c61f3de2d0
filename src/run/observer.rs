//! What a front end adds to a run: an observer the [`Session`] tells about its steps, its probe
//! samples, the times the observer asked to see, and its end.

use super::{Session, Stop};
use crate::probes::Probing;
use glam::DVec2;
use std::ops::ControlFlow;

/// Hooks into a running [`Session`]; every one has a default that does nothing. Errors stop the
/// run as a failure, with the probes up to the last sample kept.
pub trait Observer<V: Probing = DVec2> {
    /// Times [s] at which [`Observer::observe`] sees the state: the run lands on each exactly.
    /// (Landing between probe samples shortens a step, so an observed run's probes differ from
    /// an unobserved one's at round-off level.)
    fn times(&self) -> Vec<f64> {
        Vec::new()
    }

    /// After every time step; `Break` stops the run there (Ctrl-C), keeping what was done.
    fn after_step(&mut self, _: &Session<V>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    /// After each probe sample was recorded, the run heading for `until`.
    fn sampled(&mut self, _: &Session<V>, _until: f64) -> Result<(), String> {
        Ok(())
    }

    /// At each of the times of [`Observer::times`].
    fn observe(&mut self, _: &Session<V>) -> Result<(), String> {
        Ok(())
    }

    /// Roughly how many bytes of files it will have written by the run's end (for the message of
    /// a full disk); 0 for an observer that writes none.
    fn bytes_needed(&self) -> u64 {
        0
    }

    /// Once, when [`Session::run_to`] stops.
    fn stopped(&mut self, _: &Session<V>, _: &Stop) -> Result<(), String> {
        Ok(())
    }
}

/// No observer: a bare run.
impl<V: Probing> Observer<V> for () {}

/// Two observers, told in order; the first `Break` or error wins, and both hear every sample.
impl<V: Probing, A: Observer<V>, B: Observer<V>> Observer<V> for (A, B) {
    fn times(&self) -> Vec<f64> {
        let mut t = self.0.times();
        t.extend(self.1.times());
        t
    }

    fn after_step(&mut self, s: &Session<V>) -> ControlFlow<()> {
        self.0.after_step(s)?;
        self.1.after_step(s)
    }

    fn sampled(&mut self, s: &Session<V>, until: f64) -> Result<(), String> {
        let a = self.0.sampled(s, until);
        a.and(self.1.sampled(s, until))
    }

    fn observe(&mut self, s: &Session<V>) -> Result<(), String> {
        let a = self.0.observe(s);
        a.and(self.1.observe(s))
    }

    fn bytes_needed(&self) -> u64 {
        self.0.bytes_needed() + self.1.bytes_needed()
    }

    fn stopped(&mut self, s: &Session<V>, stop: &Stop) -> Result<(), String> {
        let a = self.0.stopped(s, stop);
        a.and(self.1.stopped(s, stop))
    }
}

impl<V: Probing, O: Observer<V> + ?Sized> Observer<V> for &mut O {
    fn times(&self) -> Vec<f64> {
        (**self).times()
    }
    fn after_step(&mut self, s: &Session<V>) -> ControlFlow<()> {
        (**self).after_step(s)
    }
    fn sampled(&mut self, s: &Session<V>, until: f64) -> Result<(), String> {
        (**self).sampled(s, until)
    }
    fn observe(&mut self, s: &Session<V>) -> Result<(), String> {
        (**self).observe(s)
    }
    fn bytes_needed(&self) -> u64 {
        (**self).bytes_needed()
    }

    fn stopped(&mut self, s: &Session<V>, stop: &Stop) -> Result<(), String> {
        (**self).stopped(s, stop)
    }
}

/// An observer made of closures, for tests and small front ends.
pub struct Hooks<S, O> {
    /// Called after every step (see [`Observer::after_step`]).
    pub after_step: S,
    /// Times to observe and what to do there.
    pub times: Vec<f64>,
    pub observe: O,
}

impl<V: Probing, S, O> Observer<V> for Hooks<S, O>
where
    S: FnMut(&Session<V>) -> ControlFlow<()>,
    O: FnMut(&Session<V>),
{
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn after_step(&mut self, s: &Session<V>) -> ControlFlow<()> {
        (self.after_step)(s)
    }
    fn observe(&mut self, s: &Session<V>) -> Result<(), String> {
        (self.observe)(s);
        Ok(())
    }
}
