//! The settings of the divergence-free solver (DFSPH, Bender & Koschier 2015/2017) and the
//! choice of solver.

use super::ParamError;
use serde::{Deserialize, Serialize};

/// Which pressure solver a run uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// Weakly compressible SPH: pressure from the equation of state p = k (ρ − ρ0), explicit,
    /// with the acoustic time step limit. The default: DFSPH is 4–5× faster per simulated
    /// second on the dam break, but damps a frictionless standing wave (10% of its energy in
    /// 0.4 s) that this solver keeps to 0.3% (benches/README.md), so it does not yet pass
    /// every validation this one does.
    #[default]
    Wcsph,
    /// Divergence-free SPH: pressure solved implicitly each step so that the density stays
    /// at ρ0 (constant-density solver) and the velocity field is divergence-free (divergence
    /// solver), with a CFL-adaptive time step free of the sound speed.
    Dfsph,
}

impl Solver {
    /// Lower-case name, as in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Wcsph => "wcsph",
            Solver::Dfsph => "dfsph",
        }
    }
}

impl std::str::FromStr for Solver {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "wcsph" => Ok(Self::Wcsph),
            "dfsph" => Ok(Self::Dfsph),
            _ => Err(format!("unknown solver '{s}' (expected wcsph or dfsph)")),
        }
    }
}

/// The DFSPH solver's settings (`[params.dfsph]` in a scene file). Used when
/// [`super::SimParams::solver`] is [`Solver::Dfsph`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DfsphParams {
    /// Tolerance of the constant-density solver: it iterates until the mean density error
    /// (ρ* − ρ0)/ρ0 over the particles, compressions only, is at or below this. Default 5e-4
    /// (0.05%, SPlisHSPlasH's default); allowed (0, 0.1).
    pub density_tolerance: f32,
    /// Tolerance of the divergence solver: it iterates until the mean rate of compression
    /// times Δt, over ρ0, is at or below this. Default 1e-3 (0.1%); allowed (0, 0.1).
    pub divergence_tolerance: f32,
    /// Whether the divergence solver runs (it makes the velocity field divergence-free after
    /// each step, which keeps the density solver's work small and the fluid quiet). Default true.
    pub divergence: bool,
    /// Fraction of the last step's divergence pressure applied before the divergence solver
    /// iterates (warm start). Default 0.5 (SPlisHSPlasH's); allowed [0, 1].
    pub divergence_warm_start: f32,
    /// Fraction of the last step's density pressure applied before the constant-density solver
    /// iterates. Default 0: measured on a resting column (Δx = 5 mm, Δt = 1 ms), a warm start
    /// of 0.5 or 0.9 halves the iterations but makes the pressure swing by ±50% from step to
    /// step and the water move 4× faster, while 0 holds the hydrostatic slope within 5% every
    /// step at about 20 iterations. (SPlisHSPlasH's own density warm start never fires: it
    /// compares a density ratio with ρ0.) Allowed [0, 1].
    pub density_warm_start: f32,
    /// Fewest iterations of the constant-density solver per step. Default 2; at least 1.
    pub min_iterations: u32,
    /// Most iterations of either solver per step. Default 100; at least `min_iterations`,
    /// at most 10 000. A step that reaches it is counted and reported.
    pub max_iterations: u32,
    /// CFL factor λ of the time step Δt = λ h / v_max, v_max the fastest particle (with the
    /// velocity gravity adds over one step). Default 0.1 (SPlisHSPlasH's default CFL factor
    /// 0.5 times its 0.4 diameters, at h = 2 Δx); allowed (0, 1].
    pub cfl: f32,
    /// Smallest time step \[s\]: a step that the CFL condition would make shorter is refused
    /// as diverging. Default 1e-6; at least [`super::MIN_DT`].
    pub dt_min: f32,
    /// Largest time step \[s\]: still water steps at this. Default 1e-3 (measured: a resting
    /// column at Δx = 5 mm stays still at 1e-3 and crushes its floor layer at SPlisHSPlasH's
    /// 5e-3); the viscous and force limits of [`super::StabilityLimits`] cap it further.
    pub dt_max: f32,
    /// Constant-density iterations a step aims at: after a step that needed more, the next
    /// step's Δt limit shrinks (by √(target/iterations), at least to half), and after one
    /// that needed fewer than half of them it grows back by 10% a step toward `dt_max`
    /// ([`Self::next_dt_limit`]). The iterations a step needs grow faster than its Δt, so a
    /// fine resolution is cheaper per simulated second, and only stays stable, at the Δt
    /// where they stay moderate (measured at 1M particles of the dam break: Δt = 1 ms needs
    /// the 100 of `max_iterations` within 17 steps and diverges; 0.25 ms converges in 10 and
    /// costs less per simulated second than 0.5 ms with 34). Default 30: at 1M particles on
    /// the H100 (300 steps) 30 gave 51 s of wall per simulated second, 20 gave 56, and 50
    /// reacted too late (the early steps' unconverged solves left particles fast enough to
    /// force Δt down to 5 µs: 160 s); the dam break and resting column at the tests'
    /// resolutions need fewer than 30 and run as without it. 0 turns the control off (Δt
    /// limited by `dt_max` and the CFL condition alone); a target above `max_iterations`
    /// acts as `max_iterations`.
    pub target_iterations: u32,
}

impl Default for DfsphParams {
    fn default() -> Self {
        Self {
            density_tolerance: 5e-4,
            divergence_tolerance: 1e-3,
            divergence: true,
            divergence_warm_start: 0.5,
            density_warm_start: 0.0,
            min_iterations: 2,
            max_iterations: 100,
            cfl: 0.1,
            dt_min: 1e-6,
            dt_max: 1e-3,
            target_iterations: 30,
        }
    }
}

/// Most iterations a solve may be given.
pub const MAX_SOLVER_ITERATIONS: u32 = 10_000;

impl DfsphParams {
    /// Each field finite and in its range.
    pub fn check(&self) -> Result<(), ParamError> {
        let open = |field: &'static str, value: f32, lo: f32, hi: f32, range: &'static str| {
            if !value.is_finite() {
                Err(ParamError::NonFinite { field, value })
            } else if value <= lo || value >= hi {
                Err(ParamError::OutOfRange {
                    field,
                    value,
                    range,
                })
            } else {
                Ok(())
            }
        };
        open(
            "dfsph.density_tolerance",
            self.density_tolerance,
            0.0,
            0.1,
            "(0, 0.1)",
        )?;
        open(
            "dfsph.divergence_tolerance",
            self.divergence_tolerance,
            0.0,
            0.1,
            "(0, 0.1)",
        )?;
        open("dfsph.cfl", self.cfl, 0.0, 1.0 + f32::EPSILON, "(0, 1]")?;
        for (field, value) in [
            ("dfsph.divergence_warm_start", self.divergence_warm_start),
            ("dfsph.density_warm_start", self.density_warm_start),
        ] {
            open(field, value, -f32::EPSILON, 1.0 + f32::EPSILON, "[0, 1]")?;
        }
        open(
            "dfsph.dt_min",
            self.dt_min,
            super::MIN_DT * (1.0 - f32::EPSILON),
            f32::INFINITY,
            "[1e-9, ∞) s",
        )?;
        open(
            "dfsph.dt_max",
            self.dt_max,
            self.dt_min * (1.0 - f32::EPSILON),
            f32::INFINITY,
            "[dt_min, ∞) s",
        )?;
        let iterations = |field: &'static str, value: u32, lo: u32, range: &'static str| {
            if value < lo || value > MAX_SOLVER_ITERATIONS {
                Err(ParamError::OutOfRange {
                    field,
                    value: value as f32,
                    range,
                })
            } else {
                Ok(())
            }
        };
        iterations("dfsph.min_iterations", self.min_iterations, 1, "[1, 10000]")?;
        iterations(
            "dfsph.max_iterations",
            self.max_iterations,
            self.min_iterations,
            "[min_iterations, 10000]",
        )?;
        Ok(())
    }

    /// The Δt limit of the step after one that took `iterations` constant-density
    /// iterations under the limit `limit` \[s\] (see [`Self::target_iterations`]), within
    /// [`Self::dt_min`] and `cap` (`dt_max` and the stability limits). The same f32
    /// arithmetic on the CPU reference and the GPU's host, so both step alike.
    pub fn next_dt_limit(&self, limit: f32, iterations: u32, cap: f32) -> f32 {
        let target = self.target_iterations.min(self.max_iterations);
        if target == 0 {
            return cap;
        }
        let next = if iterations > target {
            limit * (target as f32 / iterations as f32).sqrt().max(0.5)
        } else if 2 * iterations < target {
            limit * 1.1
        } else {
            limit
        };
        next.clamp(self.dt_min, cap)
    }

    /// The CFL time step for the fastest speed `v_max` \[m/s\] at support radius `h`, within
    /// [`Self::dt_min`] (not clamped: the caller refuses a step below it) and `dt_max`.
    pub fn cfl_dt(&self, h: f32, v_max: f32, dt_max: f32) -> f32 {
        let dt = if v_max > 0.0 {
            self.cfl * h / v_max
        } else {
            f32::INFINITY
        };
        dt.min(dt_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bound_is_refused_with_its_range() {
        DfsphParams::default().check().unwrap();
        let d = DfsphParams::default();
        for (p, field, range) in [
            (
                DfsphParams {
                    density_tolerance: 0.0,
                    ..d
                },
                "dfsph.density_tolerance",
                "(0, 0.1)",
            ),
            (
                DfsphParams {
                    density_tolerance: 0.1,
                    ..d
                },
                "dfsph.density_tolerance",
                "(0, 0.1)",
            ),
            (
                DfsphParams {
                    divergence_tolerance: -1e-3,
                    ..d
                },
                "dfsph.divergence_tolerance",
                "(0, 0.1)",
            ),
            (DfsphParams { cfl: 1.5, ..d }, "dfsph.cfl", "(0, 1]"),
            (
                DfsphParams {
                    density_warm_start: 1.5,
                    ..d
                },
                "dfsph.density_warm_start",
                "[0, 1]",
            ),
            (DfsphParams { cfl: 0.0, ..d }, "dfsph.cfl", "(0, 1]"),
            (
                DfsphParams {
                    min_iterations: 0,
                    ..d
                },
                "dfsph.min_iterations",
                "[1, 10000]",
            ),
            (
                DfsphParams {
                    max_iterations: 1,
                    ..d
                },
                "dfsph.max_iterations",
                "[min_iterations, 10000]",
            ),
            (
                DfsphParams { dt_min: 1e-12, ..d },
                "dfsph.dt_min",
                "[1e-9, ∞) s",
            ),
            (
                DfsphParams { dt_max: 1e-7, ..d },
                "dfsph.dt_max",
                "[dt_min, ∞) s",
            ),
        ] {
            match p.check() {
                Err(ParamError::OutOfRange {
                    field: f, range: r, ..
                }) => assert_eq!((f, r), (field, range)),
                other => panic!("{field}: {other:?}"),
            }
        }
        assert!(matches!(
            DfsphParams { cfl: f32::NAN, ..d }.check(),
            Err(ParamError::NonFinite { field: "dfsph.cfl", value }) if value.is_nan()
        ));
        assert_eq!(DfsphParams { cfl: 1.0, ..d }.check(), Ok(()));
    }

    #[test]
    fn the_dt_limit_follows_the_density_iterations_within_its_bounds() {
        let d = DfsphParams::default();
        let cap = 1e-3;
        let d = DfsphParams {
            target_iterations: 20,
            ..d
        };
        // On target: unchanged; twice the target: by 1/√2; far past it: halved at most.
        assert_eq!(d.next_dt_limit(8e-4, 20, cap), 8e-4);
        assert!((d.next_dt_limit(8e-4, 40, cap) / (8e-4 / 2f32.sqrt()) - 1.0).abs() < 1e-6);
        assert_eq!(d.next_dt_limit(8e-4, 100, cap), 4e-4);
        // Few iterations: 10% a step, never past the cap; never below dt_min.
        assert!((d.next_dt_limit(5e-4, 9, cap) - 5.5e-4).abs() < 1e-9);
        assert_eq!(d.next_dt_limit(9.5e-4, 3, cap), cap);
        assert_eq!(d.next_dt_limit(1.5e-6, 100, cap), d.dt_min);
        // The default leaves a step that needs up to 30 iterations alone; a target past the
        // iteration budget acts as the budget.
        let default = DfsphParams::default();
        assert_eq!(default.next_dt_limit(cap, 30, cap), cap);
        let small = DfsphParams {
            max_iterations: 10,
            min_iterations: 1,
            ..default
        };
        assert_eq!(small.next_dt_limit(8e-4, 10, cap), 8e-4);
        assert_eq!(small.check(), Ok(()));
        // A run that needs 60 iterations at the cap settles where it needs about 20, if
        // iterations grow as Δt²: the controller's fixed point.
        let mut limit = cap;
        for _ in 0..40 {
            let needed = (60.0 * (limit / cap).powi(2)).round() as u32;
            limit = d.next_dt_limit(limit, needed, cap);
        }
        let settled = (60.0 * (limit / cap).powi(2)).round() as u32;
        assert!(
            (10..=20).contains(&settled),
            "{settled} iterations at {limit} s"
        );
        // Off: the cap alone.
        let off = DfsphParams {
            target_iterations: 0,
            ..d
        };
        assert_eq!(off.next_dt_limit(2e-4, 100, cap), cap);
        assert_eq!(off.check(), Ok(()));
    }

    #[test]
    fn the_cfl_step_shrinks_with_speed_and_is_capped() {
        let d = DfsphParams::default();
        assert_eq!(d.cfl_dt(0.01, 0.0, 1e-3), 1e-3);
        assert_eq!(d.cfl_dt(0.01, 2.0, 1e-3), 0.1 * 0.01 / 2.0);
        assert_eq!(d.cfl_dt(0.01, 1e-3, 2e-3), 2e-3);
        assert_eq!("dfsph".parse::<Solver>(), Ok(Solver::Dfsph));
        assert!("sph"
            .parse::<Solver>()
            .unwrap_err()
            .contains("wcsph or dfsph"));
    }
}
