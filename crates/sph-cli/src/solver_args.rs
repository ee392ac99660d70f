//! The flags that pick the pressure solver and set DFSPH's settings, shared by `sph run` and
//! `sph bench`. They overwrite the scene's `[params]` (`solver`, `[params.dfsph]`); the values
//! are checked where a scene file's are (`DfsphParams::check`), so a flag out of range is
//! refused with the field's allowed range.

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use sph_core::{SimParams, Solver};

/// `--solver` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Weakly compressible SPH: explicit pressure from the equation of state, a fixed Δt
    /// under the acoustic limit.
    Wcsph,
    /// Divergence-free SPH: pressure solved each step to hold the density at ρ0, a
    /// CFL-adaptive Δt, on the CPU reference and the GPU (scenes with mesh obstacles: not yet).
    Dfsph,
}

impl From<SolverArg> for Solver {
    fn from(s: SolverArg) -> Self {
        match s {
            SolverArg::Wcsph => Solver::Wcsph,
            SolverArg::Dfsph => Solver::Dfsph,
        }
    }
}

#[derive(Args, Debug, Clone, Default)]
pub struct SolverArgs {
    /// Pressure solver, instead of the scene's `solver` (the built-in scenes: wcsph).
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// DFSPH: tolerance of the constant-density solve, the mean compression over ρ0
    /// (dfsph.density_tolerance; default 5e-4, allowed (0, 0.1)).
    #[arg(long, value_name = "FRACTION", allow_negative_numbers = true)]
    pub tolerance: Option<f32>,
    /// DFSPH: tolerance of the divergence solve (dfsph.divergence_tolerance; default 1e-3,
    /// allowed (0, 0.1)).
    #[arg(long, value_name = "FRACTION", allow_negative_numbers = true)]
    pub divergence_tolerance: Option<f32>,
    /// DFSPH: CFL factor λ of Δt = λ h / v_max (dfsph.cfl; default 0.1, allowed (0, 1]).
    #[arg(long, value_name = "LAMBDA", allow_negative_numbers = true)]
    pub dfsph_cfl: Option<f32>,
    /// DFSPH: fewest constant-density iterations per step (dfsph.min_iterations; default 2,
    /// allowed [1, 10000]).
    #[arg(long, value_name = "N")]
    pub min_iterations: Option<u32>,
    /// DFSPH: most iterations of either solve per step (dfsph.max_iterations; default 100,
    /// allowed [min_iterations, 10000]).
    #[arg(long, value_name = "N")]
    pub max_iterations: Option<u32>,
    /// DFSPH: largest Δt in seconds (dfsph.dt_max; default 1e-3, allowed [dt_min, ∞)).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub dt_max: Option<f32>,
    /// DFSPH: constant-density iterations a step aims at; Δt shrinks after steps that need
    /// more (dfsph.target_iterations; default 30, 0 turns it off; past max_iterations it
    /// acts as max_iterations).
    #[arg(long, value_name = "N")]
    pub target_iterations: Option<u32>,
}

impl SolverArgs {
    /// The DFSPH flags given, as written on the command line with their values.
    pub fn dfsph_flags(&self) -> Vec<String> {
        let mut v = Vec::new();
        let mut f = |name: &str, value: Option<String>| {
            if let Some(value) = value {
                v.push(format!("--{name} {value}"));
            }
        };
        f("tolerance", self.tolerance.map(|x| format!("{x:?}")));
        f(
            "divergence-tolerance",
            self.divergence_tolerance.map(|x| format!("{x:?}")),
        );
        f("dfsph-cfl", self.dfsph_cfl.map(|x| format!("{x:?}")));
        f("min-iterations", self.min_iterations.map(|x| x.to_string()));
        f("max-iterations", self.max_iterations.map(|x| x.to_string()));
        f("dt-max", self.dt_max.map(|x| format!("{x:?}")));
        f(
            "target-iterations",
            self.target_iterations.map(|x| x.to_string()),
        );
        v
    }

    /// Writes the flags given into `params`. DFSPH flags for a WCSPH run are refused (they
    /// would do nothing); their ranges are checked later, with the rest of the parameters.
    pub fn apply(&self, params: &mut SimParams) -> Result<()> {
        if let Some(s) = self.solver {
            params.solver = s.into();
        }
        let flags = self.dfsph_flags();
        if params.solver != Solver::Dfsph && !flags.is_empty() {
            bail!(
                "{} set{} DFSPH, but the run's solver is {} (add --solver dfsph)",
                flags.join(", "),
                if flags.len() == 1 { "s" } else { "" },
                params.solver.name()
            );
        }
        let d = &mut params.dfsph;
        if let Some(x) = self.tolerance {
            d.density_tolerance = x;
        }
        if let Some(x) = self.divergence_tolerance {
            d.divergence_tolerance = x;
        }
        if let Some(x) = self.dfsph_cfl {
            d.cfl = x;
        }
        if let Some(x) = self.min_iterations {
            d.min_iterations = x;
        }
        if let Some(x) = self.max_iterations {
            d.max_iterations = x;
        }
        if let Some(x) = self.dt_max {
            d.dt_max = x;
        }
        if let Some(x) = self.target_iterations {
            d.target_iterations = x;
        }
        Ok(())
    }
}
