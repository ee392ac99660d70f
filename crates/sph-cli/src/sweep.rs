//! Removing the temporaries a killed `sph` left: only names `sph_core::io::atomic_write`
//! makes (`.sph-tmp.NAME.PID-N`) of a process that is gone, so nothing of the user's is touched.

use anyhow::{Context, Result};
use std::path::Path;

/// Removes the stale temporaries in `dir` and says so on stdout; returns how many went.
pub fn stale_temporaries(dir: &Path) -> Result<usize> {
    let stale = sph_core::io::stale_temporaries(dir);
    for path in &stale {
        std::fs::remove_file(path)
            .with_context(|| format!("cannot remove the stale temporary {}", path.display()))?;
    }
    if !stale.is_empty() {
        crate::say!(
            "  removed {} temporary files left in {} by an sph that was killed mid-write",
            stale.len(),
            dir.display()
        );
    }
    Ok(stale.len())
}
