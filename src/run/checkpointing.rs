//! The checkpoint writer: a run's full state in OUT/checkpoint.bin, so that `sphlab resume`
//! continues it exactly. Always when a signal stops the run (Ctrl-C, SIGHUP, SIGTERM) and, as the
//! last healthy state, when a health check fails; every so many simulated seconds and at the end
//! only when asked (`--checkpoint-every`): the file holds every particle, 90 bytes each.
//!
//! Checkpoints stream from the solver's arrays to the file: writing one allocates nothing per
//! particle. The healthy state kept against a failure lives on disk too (OUT/.last_healthy.bin),
//! not as a copy in memory: it is written at healthy samples, at most as often as keeps its cost
//! (with the file's sync) to a hundredth of the run, and at least two seconds of computing apart.

use super::{Observer, Session, Stop};
use crate::checkpoint::{self, CheckpointView};
use crate::output::write_atomic_with;
use crate::probes::Probing;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The shortest time between two writes of the last healthy state.
const HEALTHY_EVERY: Duration = Duration::from_secs(2);
/// Computing time per time spent writing the last healthy state, at least.
const HEALTHY_COST_RATIO: u32 = 100;

pub struct CheckpointWriter {
    path: PathBuf,
    /// Simulated seconds between checkpoints; None: only on a signal or a failure.
    every: Option<f64>,
    next_due: f64,
    /// Size of the last checkpoint written [bytes].
    written: Option<u64>,
    /// Where the last healthy state is kept, to become the checkpoint if a check fails.
    healthy: PathBuf,
    /// When the last healthy state may next be written (None: at the next sample).
    healthy_due: Option<Instant>,
    /// An error writing the last healthy state, reported when the run stops.
    healthy_error: Option<String>,
}

impl CheckpointWriter {
    /// Writes into `dir` every `every` simulated seconds and at the end (None: only on a signal
    /// or a failure), starting from `session`'s present state, which is also the first healthy
    /// state kept.
    pub fn new<V: Probing>(dir: &Path, every: Option<f64>, session: &Session<V>) -> Self {
        let mut writer = Self {
            path: dir.join(checkpoint::FILE),
            every,
            next_due: every.map_or(f64::INFINITY, |e| next_multiple(session.sim().t, e)),
            written: None,
            healthy: dir.join(HEALTHY_FILE),
            healthy_due: None,
            healthy_error: None,
        };
        if let Some(session) = planar(session) {
            writer.keep_healthy(session);
        }
        writer
    }

    /// The file and its size, if a checkpoint was written.
    pub fn written(&self) -> Option<(&Path, u64)> {
        self.written.map(|bytes| (self.path.as_path(), bytes))
    }

    /// Why the last healthy state could not be kept, if it could not.
    pub fn warning(&self) -> Option<&str> {
        self.healthy_error.as_deref()
    }

    /// The size of `session`'s checkpoint [bytes], measured by streaming it to nowhere.
    pub fn size<V: Probing>(session: &Session<V>) -> u64 {
        let Some(session) = planar(session) else {
            return 0;
        };
        struct Count(u64);
        impl std::io::Write for Count {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                self.0 += b.len() as u64;
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut count = Count(0);
        session.checkpoint_view().write_to(&mut count).ok();
        count.0
    }

    fn write(&mut self, c: &CheckpointView) -> Result<(), String> {
        let size = write_atomic_with(&self.path, |f| c.write_to(f))
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))?;
        self.written = Some(size);
        Ok(())
    }

    /// Writes the session's (healthy) state to the side file, if it is due.
    fn keep_healthy(&mut self, s: &Session) {
        let now = Instant::now();
        if self.healthy_due.is_some_and(|due| now < due) {
            return;
        }
        match write_atomic_with(&self.healthy, |f| s.checkpoint_view().write_to(f)) {
            Ok(_) => {
                let cost = now.elapsed() * HEALTHY_COST_RATIO;
                self.healthy_due = Some(Instant::now() + cost.max(HEALTHY_EVERY));
                self.healthy_error = None;
            }
            Err(e) => {
                self.healthy_error = Some(format!("cannot write {}: {e}", self.healthy.display()))
            }
        }
    }

    /// Removes the side file of the last healthy state.
    fn forget_healthy(&self) {
        std::fs::remove_file(&self.healthy).ok();
    }
}

/// The side file of the last healthy state, in the output folder.
pub const HEALTHY_FILE: &str = ".last_healthy.bin";

/// The first multiple of `every` after `t`.
fn next_multiple(t: f64, every: f64) -> f64 {
    ((t / every + 1e-9).floor() + 1.0) * every
}

/// The session as one in the plane, which checkpoints hold; None in space (a run there keeps
/// its probes, flushed as it goes, but no checkpoint yet).
fn planar<V: Probing>(s: &Session<V>) -> Option<&Session> {
    (s as &dyn std::any::Any).downcast_ref()
}

impl<V: Probing> Observer<V> for CheckpointWriter {
    fn sampled(&mut self, s: &Session<V>, until: f64) -> Result<(), String> {
        let Some(s) = planar(s) else {
            return Ok(());
        };
        self.keep_healthy(s);
        let Some(every) = self.every else {
            return Ok(());
        };
        let t = s.sim().t;
        let interval = s.case().spec.time.output_interval;
        if t >= self.next_due - 1e-9 * interval || t >= until {
            self.write(&s.checkpoint_view())?;
            self.next_due = next_multiple(t, every);
        }
        Ok(())
    }

    fn stopped(&mut self, s: &Session<V>, stop: &Stop) -> Result<(), String> {
        let Some(s) = planar(s) else {
            return Ok(());
        };
        let done = match stop {
            // Ctrl-C comes between two whole steps, so a checkpoint taken now resumes exactly.
            Stop::Interrupted => self.write(&s.checkpoint_view()),
            Stop::Failed(_) => {
                if let Some(e) = self.healthy_error.take() {
                    return Err(e);
                }
                std::fs::rename(&self.healthy, &self.path)
                    .map_err(|e| format!("cannot keep the last healthy state: {e}"))?;
                self.written = std::fs::metadata(&self.path).ok().map(|m| m.len());
                return Ok(());
            }
            Stop::Reached => Ok(()),
        };
        self.forget_healthy();
        done
    }
}
