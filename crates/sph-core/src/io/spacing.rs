//! How a particle file carries the particles' lattice spacing Δx, the unit of the surface
//! settings (`sph mesh --cell/--radius`).
//!
//! Written as data: in PLY the one-row element `sph` with `float spacing` after `vertex`, in
//! legacy VTK the dataset field `spacing`; raw XYZ holds positions only (`sph run` writes the
//! spacing into the summary.json beside its frames). The readers return it as
//! [`PlyParticles::spacing`](super::PlyParticles::spacing).
//!
//! Particles that come without it (another tool's file, raw XYZ away from its run's
//! summary.json) get an estimate, [`estimate`]: the spacing whose lattice has the number
//! density of the fluid's interior.
//!
//! Files of earlier versions of `sph run` carry it only as a comment, `spacing 0.005 m` (a
//! PLY comment line, or a part of the VTK title, whose parts are joined by `; `). The readers
//! still take it from there when the file holds no data for it: those runs' frames can be
//! meshed as before, without --spacing.

use crate::kernels::{lattice_sum, wendland, KernelKind};
use glam::{IVec3, Vec3};
use std::collections::HashMap;

/// A spacing estimated from positions alone, and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The estimated lattice spacing Δx \[m\].
    pub spacing: f32,
    /// How it was found: [`DENSITY_METHOD`], or [`NEAREST_METHOD`] where that did not settle.
    pub method: &'static str,
}

/// [`Estimate::method`] of the interior number density: Δx = (S / n)^(1/3), n the
/// [`INTERIOR_QUANTILE`] of the particles' kernel sums Σ_j W(r_ij, 2Δx) (self included,
/// Wendland C2) and S the kernel's lattice sum at h = 2Δx, iterated from the median
/// nearest-neighbour distance until Δx settles.
pub const DENSITY_METHOD: &str =
    "interior number density (90th percentile of the kernel sums at h = 2 spacings)";

/// [`Estimate::method`] where the density iteration does not settle (isolated particles, a
/// line of them): the median distance to the nearest neighbour, which reads a disordered
/// fluid's spacing 10–20% short.
pub const NEAREST_METHOD: &str = "median nearest-neighbour distance";

/// The quantile of the kernel sums taken as the interior's: the surface and the particles
/// by the walls (no mirror images here) have fewer neighbours and lie below it, and a
/// compressed few above. On the dam break's splashing frames it reads Δx within 0.5%.
pub const INTERIOR_QUANTILE: f64 = 0.9;

/// Particles whose kernel sums are taken (evenly spread over the file's order), so that a
/// million-particle file is estimated in a fraction of a second.
const SAMPLES: usize = 20_000;

/// Iterations of the fixed point; it settles within 0.1% in 4–6 on fluid frames.
const ITERATIONS: usize = 12;

/// Particle indices by cell of a uniform grid of cell size `size`.
struct Cells {
    size: f32,
    members: HashMap<IVec3, Vec<u32>>,
}

impl Cells {
    fn new(pos: &[Vec3], size: f32) -> Self {
        let mut members: HashMap<IVec3, Vec<u32>> = HashMap::new();
        for (i, p) in pos.iter().enumerate() {
            members
                .entry((*p / size).floor().as_ivec3())
                .or_default()
                .push(i as u32);
        }
        Self { size, members }
    }

    /// Σ_j W(|x − x_j|, h) over every particle j (x's own included), h ≤ the cell size.
    fn kernel_sum(&self, pos: &[Vec3], x: Vec3, h: f32) -> f64 {
        let k = (x / self.size).floor().as_ivec3();
        let mut sum = 0.0f64;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let near = self.members.get(&(k + IVec3::new(dx, dy, dz)));
                    for &j in near.into_iter().flatten() {
                        sum += wendland(pos[j as usize].distance(x), h) as f64;
                    }
                }
            }
        }
        sum
    }
}

/// The spacing Δx whose cubic lattice has the number density of the particles' interior (see
/// [`DENSITY_METHOD`]): Δx itself for a lattice, and for an SPH fluid at rest density
/// (whose density sums the mass normalisation sets to those of its initial lattice) its
/// lattice spacing, whatever the splashing. `None` for fewer than two distinct positions or
/// non-finite ones.
pub fn estimate(pos: &[Vec3]) -> Option<Estimate> {
    if pos.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let start = crate::measures::estimate_spacing(pos)?;
    let nearest = Estimate {
        spacing: start,
        method: NEAREST_METHOD,
    };
    let s = lattice_sum(KernelKind::Wendland, 2.0);
    let step = (pos.len() / SAMPLES).max(1);
    let mut dx = start;
    for _ in 0..ITERATIONS {
        let h = 2.0 * dx;
        let cells = Cells::new(pos, h);
        let mut sums: Vec<f64> = (0..pos.len())
            .step_by(step)
            .map(|i| cells.kernel_sum(pos, pos[i], h))
            .collect();
        sums.sort_by(f64::total_cmp);
        let k = ((sums.len() as f64 * INTERIOR_QUANTILE) as usize).min(sums.len() - 1);
        let next = (s / sums[k]).cbrt() as f32;
        // A spacing past 100 times the nearest distance is no lattice of these particles.
        if !plausible(next) || next > 100.0 * start {
            return Some(nearest);
        }
        let settled = (next / dx - 1.0).abs() < 1e-4;
        dx = next;
        if settled {
            return Some(Estimate {
                spacing: dx,
                method: DENSITY_METHOD,
            });
        }
    }
    Some(nearest)
}

/// Whether `s` can be a spacing: finite and positive.
pub fn plausible(s: f32) -> bool {
    s.is_finite() && s > 0.0
}

/// The spacing noted in comments as earlier versions wrote it: `spacing 0.01 m`.
pub fn from_comments(comments: &[String]) -> Option<f32> {
    comments.iter().flat_map(|c| c.split("; ")).find_map(|c| {
        c.strip_prefix("spacing ")
            .and_then(|s| s.trim_end_matches(" m").trim().parse::<f32>().ok())
            .filter(|s| plausible(*s))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded, jittered cubic lattice of `side`³ sites, spacing `dx`, `jitter` spacings.
    fn lattice(side: u32, dx: f32, jitter: f32) -> Vec<Vec3> {
        let mut s = 11u64;
        let mut r = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
        };
        (0..side.pow(3))
            .map(|i| {
                let c = Vec3::new(
                    (i % side) as f32,
                    (i / side % side) as f32,
                    (i / side / side) as f32,
                );
                (c + jitter * Vec3::new(r(), r(), r())) * dx + Vec3::new(0.3, -1.0, 2.0)
            })
            .collect()
    }

    #[test]
    fn a_lattice_gives_its_spacing_by_the_interior_density() {
        for (dx, jitter) in [(0.005, 0.0), (0.013, 0.04), (0.7, 0.1)] {
            let e = estimate(&lattice(16, dx, jitter)).unwrap();
            assert_eq!(e.method, DENSITY_METHOD, "{dx}");
            assert!((e.spacing / dx - 1.0).abs() < 0.01, "{dx}: {e:?}");
        }
    }

    #[test]
    fn isolated_particles_fall_back_to_the_nearest_distance() {
        // Two pairs 1 mm apart, 1 m from each other: no density to speak of at any h until
        // the pairs meet, so the fixed point runs away and the pairs' distance is the guess.
        let pairs = [
            Vec3::ZERO,
            Vec3::X * 1e-3,
            Vec3::ONE,
            Vec3::ONE + Vec3::X * 1e-3,
        ];
        let e = estimate(&pairs).unwrap();
        assert_eq!(e.method, NEAREST_METHOD);
        assert!((e.spacing - 1e-3).abs() < 1e-7, "{e:?}");
        assert_eq!(estimate(&[Vec3::ONE]), None);
        assert_eq!(estimate(&[Vec3::ONE, Vec3::NAN]), None);
    }

    #[test]
    fn the_comment_of_earlier_versions_is_read() {
        assert_eq!(
            from_comments(&["frame 3".into(), "spacing 0.0125 m".into()]),
            Some(0.0125)
        );
        assert_eq!(
            from_comments(&["sph particles; frame 3; spacing 0.02 m; backend gpu".into()]),
            Some(0.02)
        );
        assert_eq!(from_comments(&["spacing fine".into()]), None);
        assert_eq!(from_comments(&["spacing -1 m".into()]), None);
    }
}
