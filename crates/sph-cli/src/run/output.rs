//! The output folder of `sph run`: its default name, the checks before any step, and the
//! note on frames an earlier, longer run left there.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// `output/SCENE`, the scene's name made a folder name: anything but letters, digits, `-`
/// and `_` becomes `_`.
pub fn default_folder(scene_name: &str) -> PathBuf {
    let s: String = scene_name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    Path::new("output").join(if s.is_empty() { "scene".into() } else { s })
}

/// Creates the output folder, checks a file can be written and removed in it, and removes
/// the temporaries a killed run left.
pub fn prepare(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let probe = dir.join(format!(".sph-write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"probe")
        .with_context(|| format!("output folder {} is not writable", dir.display()))?;
    std::fs::remove_file(&probe).with_context(|| {
        format!(
            "cannot remove the probe file {} in the output folder",
            probe.display()
        )
    })?;
    // Half-written files of a run that was killed (or stopped by a second Ctrl-C) in this
    // folder: nobody can finish them, so they go.
    crate::sweep::stale_temporaries(dir)?;
    Ok(())
}

/// Particle files numbered past `last` (left by an earlier, longer run).
pub fn stale_frames(dir: &Path, last: u32) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name();
            let name = name.to_string_lossy();
            name.strip_prefix("particles_")
                .and_then(|s| s.strip_suffix(".ply"))
                .and_then(|s| s.parse::<u32>().ok())
                .is_some_and(|k| k > last)
        })
        .count()
}
