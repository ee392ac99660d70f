//! The lock on an output folder: one `sph run` or `sph mesh` at a time writes into a folder.
//!
//! The lock is an advisory lock (`flock` on Unix, `LockFileEx` on Windows, through
//! `File::try_lock`) on `.sph-run.lock` in the folder, which holds the holder's pid for the
//! message a second run gives. The system drops the lock when its process ends, however it
//! ends, so a lock file that a killed run left (its pid dead) is simply taken over. The holder
//! removes the file when it is done.

use anyhow::{bail, Context, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The lock file's name in the output folder.
pub const LOCK_NAME: &str = ".sph-run.lock";

/// A held lock on an output folder; dropping it removes the lock file and unlocks.
#[derive(Debug)]
pub struct FolderLock {
    path: PathBuf,
    _file: File,
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still locked, so that no other run locks the file being removed.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// True when the open `file` is still the file at `path` (not removed or replaced by the
/// holder that just released it).
fn still_at(file: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        true
    }
}

/// The pid the holder wrote (it writes it just after locking: wait a little for it).
fn holder_pid(path: &Path) -> Option<u32> {
    for _ in 0..50 {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        if let Ok(pid) = text.trim().parse() {
            return Some(pid);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

/// Takes the lock on `dir` (which exists), or refuses naming the run that holds it. Returns
/// the lock and the pid of a gone run whose lock file was taken over.
pub fn lock(dir: &Path) -> Result<(FolderLock, Option<u32>)> {
    let path = dir.join(LOCK_NAME);
    let what = || format!("cannot lock the output folder {}", dir.display());
    // A retry only where the holder removed the file between our open and our lock.
    for _ in 0..100 {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(what)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let pid = holder_pid(&path).map_or_else(|| "unknown".into(), |p| p.to_string());
                bail!(
                    "output folder {} is in use by another sph run or sph mesh (pid {pid}, lock file {}): wait for it to end or choose another output folder",
                    dir.display(),
                    path.display()
                );
            }
            Err(TryLockError::Error(e)) => return Err(e).with_context(what),
        }
        if !still_at(&file, &path) {
            continue;
        }
        let mut before = String::new();
        let _ = file.read_to_string(&mut before);
        let gone = before
            .trim()
            .parse()
            .ok()
            .filter(|&p| p != std::process::id());
        file.set_len(0).with_context(what)?;
        file.rewind().with_context(what)?;
        writeln!(file, "{}", std::process::id()).with_context(what)?;
        file.sync_all().with_context(what)?;
        return Ok((FolderLock { path, _file: file }, gone));
    }
    bail!("{}: its lock file keeps being replaced", what())
}
