//! probes.csv kept up to date while a run goes: the samples are appended at most every
//! [`FLUSH_EVERY`] of wall time, so that even a run killed without warning (SIGKILL, a power cut)
//! leaves the samples up to the last flush readable. The samples come first: when the disk is
//! full, the side file of the last healthy state (the largest file a run keeps) is given up to
//! make room for them.

use super::checkpointing::HEALTHY_FILE;
use super::{Observer, Session, Stop};
use crate::output::{probes_csv, probes_csv_rows, write_atomic};
use crate::probes::Probing;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How often the samples reach the disk while a run goes.
pub const FLUSH_EVERY: Duration = Duration::from_secs(2);

pub struct ProbesFile {
    path: PathBuf,
    /// Samples already in the file, and its length with them.
    written: usize,
    bytes: u64,
    last_flush: Instant,
    /// Why the last flush failed, if it did: the file then lacks samples.
    error: Option<String>,
}

impl ProbesFile {
    /// Writes `path` with the session's samples so far (replacing an older file, atomically): an
    /// error here means that the run's folder cannot be written, before any time is spent.
    pub fn create<V: Probing>(path: &Path, session: &Session<V>) -> std::io::Result<Self> {
        let text = probes_csv(session.series());
        write_atomic(path, text.as_bytes())?;
        Ok(Self {
            path: path.to_path_buf(),
            written: session.series().times.len(),
            bytes: text.len() as u64,
            last_flush: Instant::now(),
            error: None,
        })
    }

    /// Whether the file holds every sample of the run so far (false after a failed write).
    pub fn complete<V: Probing>(&self, s: &Session<V>) -> bool {
        self.error.is_none() && self.written == s.series().times.len()
    }

    /// The mean size of a row so far [bytes].
    pub fn bytes_per_row(&self) -> f64 {
        self.bytes as f64 / self.written.max(1) as f64
    }

    fn flush<V: Probing>(&mut self, s: &Session<V>) -> Result<(), String> {
        let series = s.series();
        if series.times.len() > self.written {
            let rows = probes_csv_rows(series, self.written);
            let mut appended = self.append(rows.as_bytes());
            if appended.is_err() {
                // Room for the samples first: the last healthy state goes (see checkpointing).
                let dir = self.path.parent().unwrap_or(Path::new("."));
                std::fs::remove_file(dir.join(HEALTHY_FILE)).ok();
                appended = self.append(rows.as_bytes());
            }
            if let Err(e) = appended {
                let e = format!("cannot write {}: {e}", self.path.display());
                self.error = Some(e.clone());
                return Err(e);
            }
            self.written = series.times.len();
            self.bytes += rows.len() as u64;
            self.error = None;
        }
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Appends `rows`; if that fails part way, cuts the file back to its last whole row.
    fn append(&self, rows: &[u8]) -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new().append(true).open(&self.path)?;
        let written = f.write_all(rows).and_then(|()| f.flush());
        if written.is_err() {
            f.set_len(self.bytes).ok();
        }
        written
    }
}

impl<V: Probing> Observer<V> for ProbesFile {
    fn sampled(&mut self, s: &Session<V>, _: f64) -> Result<(), String> {
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.flush(s)?;
        }
        Ok(())
    }

    fn stopped(&mut self, s: &Session<V>, _: &Stop) -> Result<(), String> {
        self.flush(s)
    }
}
