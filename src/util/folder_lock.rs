//! One run per output folder: a run holds an operating-system advisory lock (flock) on
//! `DIR/.sphlab-lock` for as long as it writes there, so that a second run into the same folder
//! is refused before it computes anything instead of mixing its files with the first one's. The
//! kernel releases the lock when the process ends, however it ends: a run killed with SIGKILL
//! never blocks the next one. The file itself stays (removing a lock file while it is held lets
//! two processes lock two different files of one name); it holds the holder's process id and
//! command line, for the message the next run shows.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file's name in an output folder.
pub const LOCK_FILE: &str = ".sphlab-lock";

/// An output folder held by this process until the value is dropped.
#[derive(Debug)]
pub struct HeldFolder {
    dir: PathBuf,
    _file: File,
}

impl HeldFolder {
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Why a folder could not be held.
#[derive(Debug)]
pub enum HoldError {
    /// Another live process holds it; what its lock file says of it ("process 123: sphlab run …").
    Busy(String),
    /// The folder or its lock file cannot be made.
    Io(std::io::Error),
}

/// Makes `dir` if needed and holds it for this process, recording `command` as the holder.
pub fn hold(dir: &Path, command: &str) -> Result<HeldFolder, HoldError> {
    std::fs::create_dir_all(dir).map_err(HoldError::Io)?;
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(dir.join(LOCK_FILE))
        .map_err(HoldError::Io)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let mut holder = String::new();
            file.read_to_string(&mut holder).ok();
            let holder = holder.trim();
            return Err(HoldError::Busy(if holder.is_empty() {
                "a process that has not said which yet".into()
            } else {
                holder.replace('\n', ": ")
            }));
        }
        Err(TryLockError::Error(e)) => return Err(HoldError::Io(e)),
    }
    // Who holds it, for the message a refused run shows. Best effort: on a full disk the lock
    // still holds without it.
    let _ = file
        .set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| write!(file, "process {}\n{command}\n", std::process::id()));
    Ok(HeldFolder {
        dir: dir.to_path_buf(),
        _file: file,
    })
}

/// Whether `dir` holds anything but its lock file: the results of an earlier run, which a new run
/// into it replaces.
pub fn has_results(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .filter_map(Result::ok)
            .any(|e| e.file_name() != LOCK_FILE)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sphlab_lock_{tag}_{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        dir
    }

    #[test]
    fn a_held_folder_is_refused_until_released() {
        let dir = scratch("held");
        let first = hold(&dir, "sphlab run first").unwrap();
        match hold(&dir, "sphlab run second") {
            Err(HoldError::Busy(who)) => {
                assert_eq!(
                    who,
                    format!("process {}: sphlab run first", std::process::id())
                )
            }
            other => panic!("the second hold was not refused: {other:?}"),
        }
        drop(first);
        let again = hold(&dir, "sphlab run third").expect("released on drop");
        assert_eq!(again.dir(), dir);
        drop(again);
        std::fs::remove_dir_all(dir).ok();
    }
}
