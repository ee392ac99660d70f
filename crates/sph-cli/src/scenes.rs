//! `sph scenes`: the built-in scenes, one line each, or one scene's TOML file to copy.

use anyhow::{Context, Result};
use clap::Args;
use sph_core::scene::{Scene, BUILTIN_NAMES};

#[derive(Args, Debug)]
pub struct ScenesArgs {
    /// Print this built-in scene's TOML file instead, ready to copy, edit and run
    /// (`sph scenes --show drop > my_drop.toml; sph run my_drop.toml`).
    #[arg(long, value_name = "NAME")]
    pub show: Option<String>,
}

pub fn scenes(args: ScenesArgs) -> Result<()> {
    match args.show {
        Some(name) => {
            let text = Scene::builtin_toml(&name).context("sph scenes --show")?;
            crate::say::text(format_args!("{text}"));
        }
        None => {
            let width = BUILTIN_NAMES.iter().map(|n| n.len()).max().unwrap_or(0);
            for name in BUILTIN_NAMES {
                let scene = Scene::builtin(name)?;
                crate::say!("{name:width$}  {}", scene.description);
            }
        }
    }
    Ok(())
}
