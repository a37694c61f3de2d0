//! Finished study runs, kept so that a repeated or extended study recomputes nothing it already
//! has. A run is identified by everything that determines its numbers: the case file's text,
//! the study's edits to it (dx, a `--vary` value), the end time and the code that ran it. The
//! thread count is left out on purpose: results are bit for bit the same on any count.
//!
//! Each run lives in `<cache>/<case>_<hash>/` as the usual probes.csv and run.json plus key.txt,
//! the text that was hashed, and, for `sphlab compare`, the snapshots it drew
//! (`frame_t0.200.snap`: the frame times are then part of the key, since landing on them
//! changes the steps). key.txt is compared in full on reading, so a hash collision reads as a
//! miss, never as someone else's run. An entry is written whole in a folder of its own and then
//! renamed into place; key.txt ends with a stamp unique to that writing, read again after the
//! other files, so that a reader never takes files of two writings of one entry for one.

use crate::output::RunSummary;
use crate::output::{write_atomic, write_results};
use crate::probes::ProbeSeries;
use crate::snapshot::{Scene, Snapshot};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// 64-bit FNV-1a: tiny, stable across Rust versions and runs (std's hasher is randomised).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The version of the code that computes runs: the package version and a hash of the running
/// executable, so that any rebuild with changed code invalidates the cache. Falls back to the
/// package version alone (with the reason) if the executable cannot be read.
pub fn code_version() -> Result<String, (String, String)> {
    let version = format!("sphlab {}", env!("CARGO_PKG_VERSION"));
    let exe = std::env::current_exe().and_then(std::fs::read);
    match exe {
        Ok(bytes) => Ok(format!("{version}, executable {:016x}", fnv1a(&bytes))),
        Err(e) => Err((version, format!("cannot read the running executable: {e}"))),
    }
}

/// What identifies one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    pub text: String,
}

impl Key {
    /// `edit` describes the study's change to the case besides dx ("" for none).
    pub fn new(code_version: &str, case_source: &str, dx: f64, until: f64, edit: &str) -> Self {
        // `{:?}` prints f64 with round-trip precision: 0.1 and 0.1000000001 differ.
        Self {
            text: format!(
                "sphlab study cache 1\ncode: {code_version}\ndx: {dx:?}\nuntil: {until:?}\n\
                 edit: {edit}\n--- case file ---\n{case_source}"
            ),
        }
    }

    pub fn hash(&self) -> u64 {
        fnv1a(self.text.as_bytes())
    }

    /// The entry's folder under `cache`.
    pub fn dir(&self, cache: &Path, case_name: &str) -> PathBuf {
        cache.join(format!("{}_{:016x}", entry_name(case_name), self.hash()))
    }
}

/// The case's name as the entries' folder names begin with it.
pub fn entry_name(case_name: &str) -> String {
    case_name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// A run read back from the cache.
pub struct Cached {
    pub series: ProbeSeries,
    pub summary: RunSummary,
}

/// The cached run for `key`, if there is a complete entry.
pub fn load(dir: &Path, key: &Key) -> Option<Cached> {
    let stamped = std::fs::read_to_string(dir.join("key.txt")).ok()?;
    let (text, _) = stamped.rsplit_once(STAMP)?;
    if text != key.text {
        return None;
    }
    let series = parse_probes(&std::fs::read_to_string(dir.join("probes.csv")).ok()?)?;
    let summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).ok()?).ok()?;
    // The same entry throughout: a job that replaced it meanwhile wrote another stamp.
    if std::fs::read_to_string(dir.join("key.txt")).ok()? != stamped {
        return None;
    }
    Some(Cached { series, summary })
}

/// What key.txt's last line begins with: the writer and its call, unique to each entry written.
const STAMP: &str = "\n# entry written by ";

/// Stores a finished run and its snapshots as a whole entry: written into a folder of this
/// process's own, then renamed into place, so that a reader (or another job of the same run,
/// under GNU parallel) sees no entry or a complete one, never two runs' files mixed.
pub fn store(
    dir: &Path,
    key: &Key,
    series: &ProbeSeries,
    summary: &RunSummary,
    frames: &[Snapshot],
) -> std::io::Result<()> {
    // This writer's own names beside the entry: the process and, within it, the call.
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = dir.file_name().unwrap_or_default().to_string_lossy();
    let aside =
        |tag: &str| dir.with_file_name(format!(".{name}.{}.{call}.{tag}", std::process::id()));
    let tmp = aside("tmp");
    std::fs::remove_dir_all(&tmp).ok();
    let written = write_results(&tmp, series, summary)
        .and_then(|()| {
            for snap in frames {
                write_atomic(&tmp.join(snapshot_file(snap.t)), &snap.to_bytes())?;
            }
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos());
            let stamp = format!("process {}, call {call}, at {nanos}", std::process::id());
            let stamped = format!("{}{STAMP}{stamp}\n", key.text);
            write_atomic(&tmp.join("key.txt"), stamped.as_bytes())
        })
        .and_then(|()| match std::fs::rename(&tmp, dir) {
            Ok(()) => Ok(()),
            // An entry is there already: an earlier one of this run without the frames now
            // wanted, or another job's. Moved aside, then replaced.
            Err(_) => {
                let old = aside("old");
                std::fs::rename(dir, &old).ok();
                let moved = std::fs::rename(&tmp, dir);
                std::fs::remove_dir_all(&old).ok();
                moved
            }
        });
    if written.is_err() {
        std::fs::remove_dir_all(&tmp).ok();
        // Another job of the same run put its whole entry there in the meantime: that is as good.
        if load(dir, key).is_some() {
            return Ok(());
        }
    }
    written
}

fn snapshot_file(t: f64) -> String {
    format!("frame_t{t:.3}.snap")
}

/// The entry's snapshots at `times` (those the run reached: a run stopped early has fewer), in
/// `scene`; None if one the run reached is missing or unreadable.
pub fn load_frames(
    dir: &Path,
    times: &[f64],
    reached: f64,
    scene: &Arc<Scene>,
) -> Option<Vec<Snapshot>> {
    times
        .iter()
        .filter(|&&t| t <= reached * (1.0 + 1e-12))
        .map(|&t| {
            let bytes = std::fs::read(dir.join(snapshot_file(t))).ok()?;
            Snapshot::from_bytes(scene, &bytes).filter(|s| (s.t - t).abs() <= 1e-9 * t.max(1.0))
        })
        .collect()
}

/// Reads probes.csv as written by [`crate::output::probes_csv`] (round-trip precision, NaN
/// where a probe found no water).
pub fn parse_probes(text: &str) -> Option<ProbeSeries> {
    let mut lines = text.lines();
    let mut header = lines.next()?.split(',');
    if header.next()? != "t" {
        return None;
    }
    let names: Vec<String> = header.map(str::to_string).collect();
    let mut series = ProbeSeries {
        names,
        ..ProbeSeries::default()
    };
    for line in lines {
        let mut cols = line.split(',').map(|c| c.parse::<f64>());
        series.times.push(cols.next()?.ok()?);
        let values: Vec<f64> = cols.collect::<Result<_, _>>().ok()?;
        if values.len() != series.names.len() {
            return None;
        }
        series.values.push(values);
    }
    Some(series)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::probes_csv;

    #[test]
    fn fnv1a_matches_the_reference_values() {
        // Test vectors of the FNV reference implementation (isthe.com/chongo/tech/comp/fnv).
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn keys_differ_in_every_input() {
        let base = Key::new("v1", "case", 0.01, 0.5, "");
        for other in [
            Key::new("v2", "case", 0.01, 0.5, ""),
            Key::new("v1", "case ", 0.01, 0.5, ""),
            Key::new("v1", "case", 0.010000000000000002, 0.5, ""),
            Key::new("v1", "case", 0.01, 0.6, ""),
            Key::new("v1", "case", 0.01, 0.5, "cfl = 0.15"),
        ] {
            assert_ne!(base.hash(), other.hash(), "{}", other.text);
        }
        assert_eq!(base.hash(), Key::new("v1", "case", 0.01, 0.5, "").hash());
    }

    #[test]
    fn probes_round_trip_bit_for_bit() {
        let series = ProbeSeries {
            names: vec!["front".into(), "h".into()],
            times: vec![0.0, 0.005, 0.7000000000000001],
            values: vec![
                vec![0.146, f64::NAN],
                vec![1.0 / 3.0, 2e-17],
                vec![-0.0, 12345.678],
            ],
        };
        let back = parse_probes(&probes_csv(&series)).unwrap();
        assert_eq!(back.names, series.names);
        assert_eq!(back.times, series.times);
        let bits = |s: &ProbeSeries| -> Vec<u64> {
            s.values.iter().flatten().map(|v| v.to_bits()).collect()
        };
        assert_eq!(bits(&back), bits(&series));
        assert!(parse_probes("t,a\n0.0,1.0,2.0\n").is_none());
        assert!(parse_probes("x,a\n").is_none());
    }
}
