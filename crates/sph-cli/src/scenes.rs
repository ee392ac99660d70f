//! `sph scenes`: the built-in scenes, one line each (name, particles, box, description), or
//! one scene's TOML file to copy.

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
                let count = scene
                    .particles()
                    .with_context(|| format!("built-in scene {name}"))?
                    .len();
                let p = &scene.params;
                let (lo, hi) = (p.box_min, p.box_max);
                crate::say!(
                    "{name:width$}  {count:>6} particles  box ({}, {}, {}) – ({}, {}, {}) m  {}",
                    lo.x,
                    lo.y,
                    lo.z,
                    hi.x,
                    hi.y,
                    hi.z,
                    scene.description
                );
            }
        }
    }
    Ok(())
}
