//! `sph scenes`.

use anyhow::Result;
use sph_core::scene::{Scene, BUILTIN_NAMES};

/// Prints each built-in scene: name and description.
pub fn scenes() -> Result<()> {
    let width = BUILTIN_NAMES.iter().map(|n| n.len()).max().unwrap_or(0);
    for name in BUILTIN_NAMES {
        let scene = Scene::builtin(name)?;
        println!("{name:width$}  {}", scene.description);
    }
    Ok(())
}
