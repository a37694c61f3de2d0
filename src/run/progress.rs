//! A run as a person at a terminal sees it: a progress bar with the simulated time, the time step
//! and the step rate; and the signals of [`super::interrupt`] (Ctrl-C, SIGHUP, SIGTERM), which
//! stop the run between two steps keeping what was done.

use super::{Observer, Session, interrupt};
use indicatif::{ProgressBar, ProgressStyle};
use std::ops::ControlFlow;
use std::time::Instant;

/// The progress bar of one run to `until`, redrawn at most five times a second; stops the run
/// once a signal asked it to.
pub struct Progress {
    bar: ProgressBar,
    until: f64,
    started: Instant,
    last_draw: Instant,
    first_step: Option<u64>,
}

impl Progress {
    pub fn new(until: f64) -> Self {
        interrupt::install();
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("{bar:40.cyan/blue} {msg} [{elapsed_precise}, ETA {eta}]")
                .expect("valid template"),
        );
        Self {
            bar,
            until,
            started: Instant::now(),
            last_draw: Instant::now(),
            first_step: None,
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl<V: crate::probes::Probing> Observer<V> for Progress {
    fn after_step(&mut self, s: &Session<V>) -> ControlFlow<()> {
        let sim = s.sim();
        let first = *self.first_step.get_or_insert(sim.steps);
        if self.last_draw.elapsed().as_millis() >= 200 {
            self.last_draw = Instant::now();
            let rate = (sim.steps - first) as f64 / self.started.elapsed().as_secs_f64();
            self.bar
                .set_position((1000.0 * sim.t / self.until).clamp(0.0, 1000.0) as u64);
            self.bar.set_message(format!(
                "t = {:.4} s, dt = {:.2e} s, {:.0} steps/s",
                sim.t, sim.dt, rate
            ));
        }
        if interrupt::interrupted() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}
