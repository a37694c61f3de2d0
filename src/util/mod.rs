//! Small pure helpers that several layers share and that know nothing of SPH: statistics,
//! the lock that keeps one run per output folder, sampled grids and their iso-lines, what the operating system reports about this process, and
//! the parsing of command-line lists.

pub mod args;
pub mod folder_lock;
pub mod grid;
pub mod stats;
pub mod sys;

/// Makes `dir` (and its parents) and checks that files can be written into it, so that a run
/// whose results could not be saved fails before it starts, not after.
pub fn check_writable(dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let probe = dir.join(".sphlab-write-test");
    std::fs::write(&probe, b"")?;
    std::fs::remove_file(probe)
}

/// Writes a line to stderr, ignoring failure: after SIGHUP the terminal is gone, and a message
/// that cannot be shown must not stop a run from saving its results (`eprintln!` would panic).
pub fn say(line: impl std::fmt::Display) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}
