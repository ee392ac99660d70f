//! Writing a file so that readers see either the old file or the complete new one.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// A file that could not be written; any earlier file at `path` is left as it was.
#[derive(Debug, Error)]
#[error("cannot write {path}: {stage}: {error}", path = path.display())]
pub struct WriteError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// What failed: "create temporary file", "write", "sync", "rename".
    pub stage: &'static str,
    /// The cause (already part of the message, so not repeated as `source()`).
    pub error: io::Error,
}

/// Removes the temporary file unless the write completed (also on a panic in the writer).
struct TempFile {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The start of every temporary file name [`atomic_write`] makes: `.sph-tmp.NAME.PID-N`. Only
/// names with this prefix are ever swept ([`stale_temporaries`]), so that a user's own file
/// (`.notes.123-4.tmp`, say) is never taken for one of ours.
pub const TEMP_PREFIX: &str = ".sph-tmp.";

/// Writes `path` atomically: `write` fills a temporary file in the same folder, which is then
/// flushed, synced to disk and renamed onto `path`. On any error (or a panic in `write`) the
/// temporary file is removed and an earlier file at `path` is left intact.
///
/// ```
/// use std::io::Write;
/// let path = std::env::temp_dir().join(format!("sph-atomic-doc-{}.txt", std::process::id()));
/// sph_core::io::atomic_write(&path, |w| w.write_all(b"hello")).unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello");
/// # std::fs::remove_file(&path).unwrap();
/// ```
pub fn atomic_write<F>(path: &Path, write: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let err = |stage: &'static str| {
        move |error: io::Error| WriteError {
            path: path.to_owned(),
            stage,
            error,
        }
    };
    let name = path.file_name().ok_or_else(|| {
        err("file name")(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp_name = format!(
        "{TEMP_PREFIX}{}.{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let mut tmp = TempFile {
        path: dir.join(tmp_name),
        armed: false,
    };
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.path)
        .map_err(err("create temporary file"))?;
    tmp.armed = true;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    write(&mut w).map_err(err("write"))?;
    let file = w.into_inner().map_err(|e| err("write")(e.into_error()))?;
    file.sync_all().map_err(err("sync"))?;
    drop(file);
    fs::rename(&tmp.path, path).map_err(err("rename"))?;
    tmp.armed = false;
    // Make the rename itself durable; not every platform can open a folder, so best effort.
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The temporary files that [`atomic_write`] left in `dir` when its process died mid-write (a
/// kill, a second Ctrl-C): names `.sph-tmp.NAME.PID-N` ([`TEMP_PREFIX`]) whose process is
/// gone. Only where
/// `/proc` tells which processes live (Linux); elsewhere none is reported, as none can be
/// told apart from another process's write in progress.
pub fn stale_temporaries(dir: &Path) -> Vec<PathBuf> {
    let proc_dir = Path::new("/proc");
    if !proc_dir.join("self").exists() {
        return Vec::new();
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let me = std::process::id();
    let mut stale: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name();
            let Some(name) = name.to_str() else {
                return false;
            };
            // ".sph-tmp.NAME.PID-N": the PID is between the last '.' before "-N" and the '-'.
            let Some(rest) = name.strip_prefix(TEMP_PREFIX) else {
                return false;
            };
            let Some((before, counter)) = rest.rsplit_once('-') else {
                return false;
            };
            let Some((target, pid)) = before.rsplit_once('.') else {
                return false;
            };
            let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
            if target.is_empty() || !digits(pid) || !digits(counter) {
                return false;
            }
            match pid.parse::<u32>() {
                Ok(pid) => pid != me && !proc_dir.join(pid.to_string()).exists(),
                Err(_) => true,
            }
        })
        .map(|e| e.path())
        .collect();
    stale.sort();
    stale
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sph-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_and_replaces() {
        let d = scratch("replace");
        let p = d.join("a.txt");
        atomic_write(&p, |w| w.write_all(b"one")).unwrap();
        atomic_write(&p, |w| w.write_all(b"two, longer")).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two, longer");
        assert_eq!(entries(&d), ["a.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failing_writer_leaves_the_old_file_and_no_temporary() {
        let d = scratch("fail");
        let p = d.join("a.txt");
        fs::write(&p, b"old").unwrap();
        let e = atomic_write(&p, |w| {
            w.write_all(b"half of the new")?;
            Err(io::Error::other("disk on fire"))
        })
        .unwrap_err();
        assert_eq!(e.stage, "write");
        let msg = e.to_string();
        assert!(
            msg.contains("a.txt") && msg.contains("disk on fire"),
            "{msg}"
        );
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(&d), ["a.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_panicking_writer_leaves_no_temporary() {
        let d = scratch("panic");
        let p = d.join("a.txt");
        let r = std::panic::catch_unwind(|| {
            let _ = atomic_write(&p, |w| {
                w.write_all(b"x")?;
                panic!("writer panics");
            });
        });
        assert!(r.is_err());
        assert!(entries(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn temporaries_of_dead_processes_are_found_and_no_others() {
        let d = scratch("stale");
        let me = std::process::id();
        // Past any pid_max (2^22 on Linux): no such process.
        let dead = 9_999_999u32;
        for name in [
            format!(".sph-tmp.particles_0003.ply.{dead}-7"),
            format!(".sph-tmp.mesh_0001.obj.{dead}-12"),
            format!(".sph-tmp.particles_0004.ply.{me}-0"),
            ".sph-tmp.summary.json.1-3".to_owned(),
            format!(".sph-tmp.{dead}-7"),
            format!(".sph-tmp.notes.{dead}"),
            // A user's files of the shape temporaries had before the prefix: never ours.
            format!(".particles_0003.ply.{dead}-7.tmp"),
            format!(".notes.{dead}-1.tmp"),
            format!("sph-tmp.particles_0003.ply.{dead}-7"),
            "particles_0003.ply".to_owned(),
        ] {
            fs::write(d.join(name), b"x").unwrap();
        }
        let found = stale_temporaries(&d);
        if Path::new("/proc/self").exists() {
            assert_eq!(
                found,
                [
                    d.join(format!(".sph-tmp.mesh_0001.obj.{dead}-12")),
                    d.join(format!(".sph-tmp.particles_0003.ply.{dead}-7")),
                ]
            );
        } else {
            assert!(found.is_empty());
        }
        assert!(stale_temporaries(&d.join("missing")).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_the_file() {
        let d = scratch("missing");
        let p = d.join("no/such/folder/a.txt");
        let e = atomic_write(&p, |w| w.write_all(b"x")).unwrap_err();
        assert_eq!(e.stage, "create temporary file");
        assert!(e.to_string().contains("no/such/folder/a.txt"), "{e}");
        fs::remove_dir_all(&d).unwrap();
    }
}
