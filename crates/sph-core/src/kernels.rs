//! Smoothing kernels in f32, all with compact support radius `h`: the only CPU kernel code.
//! The solver evaluates them through [`Kernels`] (coefficients computed once per run); the GPU's
//! twin is `shaders/shared/kernels.wgsl`, written in the same order so both round alike (a GPU
//! test evaluates both at many distances).
//!
//! * [`poly6`], [`spiky_gradient`] and [`viscosity_laplacian`] are Müller et al. (2003), the
//!   original program's mix ("classic" formulation).
//! * [`wendland`] and [`wendland_gradient`] are Wendland C2, the default ("consistent")
//!   formulation, which uses one kernel for density and pressure gradient.
//!
//! Gradients are written `coef(|r|) * r`, so `∇W(−r) = −∇W(r)` holds bitwise, which makes the
//! pair forces exactly antisymmetric.

use crate::params::Formulation;
use glam::Vec3A;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Which smoothing kernel a quantity is computed with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Müller's poly6, 315/(64 π h⁹)(h² − r²)³.
    Poly6,
    /// Müller's spiky, 15/(π h⁶)(h − r)³ (its gradient drives the classic pressure force).
    Spiky,
    /// Wendland C2, 21/(2π h³)(1 − q)⁴(1 + 4q), q = r/h.
    Wendland,
}

/// The kernels of one formulation at one h, with their coefficients computed once: the density
/// kernel, the pressure gradient and the viscosity term of a pair, as the solver sums them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernels {
    /// Which kernel family (the original's poly6/spiky/viscosity, or Wendland C2).
    pub formulation: Formulation,
    /// Support radius h \[m\].
    pub h: f32,
    /// h².
    pub h2: f32,
    /// poly6: 315/(64 π h⁹); Wendland: 21/(2π h³).
    pub density_coef: f32,
    /// spiky: 45/(π h⁶); Wendland: 210/(π h⁵)/κ (κ the gradient correction).
    pub gradient_coef: f32,
}

impl Kernels {
    /// The kernels of `formulation` at support `h`; the pressure gradient of the consistent
    /// formulation is divided by `gradient_correction` (κ, see
    /// [`crate::SimParams::gradient_correction`]).
    pub fn new(formulation: Formulation, h: f32, gradient_correction: f32) -> Self {
        let (density_coef, gradient_coef) = match formulation {
            Formulation::Classic => (315.0 / (64.0 * PI * h.powi(9)), 45.0 / (PI * h.powi(6))),
            Formulation::Consistent => (
                21.0 / (2.0 * PI * h * h * h),
                210.0 / (PI * h.powi(5)) / gradient_correction,
            ),
        };
        Self {
            formulation,
            h,
            h2: h * h,
            density_coef,
            gradient_coef,
        }
    }

    /// The density kernel W(r), from r² (the caller has checked r² < h²).
    #[inline]
    pub fn density(&self, r2: f32) -> f32 {
        match self.formulation {
            Formulation::Classic => {
                let d = self.h2 - r2;
                self.density_coef * d * d * d
            }
            Formulation::Consistent => {
                let q = r2.sqrt() / self.h;
                let a = 1.0 - q;
                let a2 = a * a;
                self.density_coef * a2 * a2 * (1.0 + 4.0 * q)
            }
        }
    }

    /// g with −∇W(r) = g r, from |r| = `len` in (0, h): the pressure gradient's kernel
    /// (spiky for classic, Wendland C2 for consistent).
    #[inline]
    pub fn gradient_factor(&self, len: f32) -> f32 {
        match self.formulation {
            Formulation::Classic => {
                let d = self.h - len;
                self.gradient_coef * d * d / len
            }
            Formulation::Consistent => {
                let q = len / self.h;
                let w = 1.0 - q;
                self.gradient_coef * w * w * w
            }
        }
    }

    /// The pair's pressure weight: (p_i + p_j)/(2 ρ_i ρ_j) for classic, p_i/ρ_i² + p_j/ρ_j²
    /// for consistent (the gradient of an energy).
    #[inline]
    pub fn pressure_factor(&self, pi: f32, rhoi: f32, pj: f32, rhoj: f32) -> f32 {
        match self.formulation {
            Formulation::Classic => (pi + pj) / (2.0 * rhoi * rhoj),
            Formulation::Consistent => pi / (rhoi * rhoi) + pj / (rhoj * rhoj),
        }
    }

    /// The pair's viscosity weight (h − |r|)/(ρ_i ρ_j): Müller's ∇²W_visc without its
    /// coefficient [`viscosity_coef`], which the solver folds into m μ.
    #[inline]
    pub fn viscosity_factor(&self, len: f32, rhoi: f32, rhoj: f32) -> f32 {
        (self.h - len) / (rhoi * rhoj)
    }
}

/// `scale` · 45/(π h⁶), the coefficient of Müller's viscosity Laplacian (the solver's scale is
/// m μ).
#[inline]
pub fn viscosity_coef(scale: f32, h: f32) -> f32 {
    scale * 45.0 / (PI * h.powi(6))
}

/// Poly6 kernel value at squared distance `r2`.
#[inline]
pub fn poly6(r2: f32, h: f32) -> f32 {
    let k = Kernels::new(Formulation::Classic, h, 1.0);
    if r2 >= k.h2 {
        return 0.0;
    }
    k.density(r2)
}

/// Spiky kernel value at distance `r` (its gradient drives the classic pressure force).
#[inline]
pub fn spiky(r: f32, h: f32) -> f32 {
    if r >= h {
        return 0.0;
    }
    let d = h - r;
    15.0 / (PI * h.powi(6)) * d * d * d
}

/// ∇W_spiky(r) = −45/(π h⁶)(h − r)² r̂. Zero at r = 0 (the direction is undefined there).
#[inline]
pub fn spiky_gradient(r: Vec3A, h: f32) -> Vec3A {
    let len = r.length();
    if len >= h || len <= 0.0 {
        return Vec3A::ZERO;
    }
    r * -Kernels::new(Formulation::Classic, h, 1.0).gradient_factor(len)
}

/// ∇²W_visc(r) = 45/(π h⁶)(h − r).
#[inline]
pub fn viscosity_laplacian(r: f32, h: f32) -> f32 {
    if r >= h {
        return 0.0;
    }
    viscosity_coef(1.0, h) * (h - r)
}

/// Wendland C2 kernel value at distance `r`.
#[inline]
pub fn wendland(r: f32, h: f32) -> f32 {
    if r / h >= 1.0 {
        return 0.0;
    }
    Kernels::new(Formulation::Consistent, h, 1.0).density(r * r)
}

/// ∇W_wendland(r) = −210/(π h⁵)(1 − q)³ r.
#[inline]
pub fn wendland_gradient(r: Vec3A, h: f32) -> Vec3A {
    let len = r.length();
    if len / h >= 1.0 {
        return Vec3A::ZERO;
    }
    r * -Kernels::new(Formulation::Consistent, h, 1.0).gradient_factor(len)
}

/// Value of a kernel at distance `r`.
pub fn kernel(kind: KernelKind, r: f32, h: f32) -> f32 {
    match kind {
        KernelKind::Poly6 => poly6(r * r, h),
        KernelKind::Spiky => spiky(r, h),
        KernelKind::Wendland => wendland(r, h),
    }
}

/// Largest h/Δx the lattice sums take: they visit (2⌈ratio⌉ + 1)³ sites, 35 937 here, so a
/// huge ratio cannot turn them into a hang. [`crate::SimParams`] refuses ratios well below it.
pub const MAX_LATTICE_RATIO: f64 = 16.0;

/// ⌈ratio⌉, the lattice's reach, where `ratio` is within (0, [`MAX_LATTICE_RATIO`]].
fn lattice_reach(ratio: f64) -> Option<i64> {
    (ratio > 0.0 && ratio <= MAX_LATTICE_RATIO).then(|| ratio.ceil() as i64)
}

/// Σ_j W(r_j) Δx³ over a cubic lattice of spacing Δx, self included, with h = ratio·Δx.
/// The particle mass m = ρ0 Δx³ / S makes the interior density of the initial lattice ρ0.
/// NaN for a ratio outside (0, [`MAX_LATTICE_RATIO`]] (NaN included), never a long loop.
pub fn lattice_sum(kind: KernelKind, ratio: f64) -> f64 {
    let Some(n) = lattice_reach(ratio) else {
        return f64::NAN;
    };
    let mut sum = 0.0f64;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = ((i * i + j * j + k * k) as f64).sqrt() / ratio; // r/h
                if r >= 1.0 {
                    continue;
                }
                // Evaluate in f64 with h = 1 for an accurate normalisation constant.
                let w = match kind {
                    KernelKind::Poly6 => {
                        315.0 / (64.0 * std::f64::consts::PI) * (1.0 - r * r).powi(3)
                    }
                    KernelKind::Spiky => 15.0 / std::f64::consts::PI * (1.0 - r).powi(3),
                    KernelKind::Wendland => {
                        21.0 / (2.0 * std::f64::consts::PI) * (1.0 - r).powi(4) * (1.0 + 4.0 * r)
                    }
                };
                sum += w;
            }
        }
    }
    sum / ratio.powi(3)
}

/// Gradient moment κ = −(1/S) Σ_j Δx³ z_j ∂W/∂z(x_j) of a kernel on the cubic lattice with
/// h = ratio·Δx (S its lattice sum, as the mass normalisation uses): the factor by which the
/// discrete gradient Σ_j (m/ρ) (f_j − f_i) ∇W_ij of a linear field f falls short of the exact
/// one. 0.950 for Wendland C2 at h = 2Δx, → 1 as h/Δx grows. NaN outside the ratios that
/// [`lattice_sum`] takes.
pub fn lattice_gradient_moment(kind: KernelKind, ratio: f64) -> f64 {
    let Some(n) = lattice_reach(ratio) else {
        return f64::NAN;
    };
    let pi = std::f64::consts::PI;
    let mut sum = 0.0f64;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = ((i * i + j * j + k * k) as f64).sqrt() / ratio; // r/h
                if r >= 1.0 || r == 0.0 {
                    continue;
                }
                let z = k as f64 / ratio;
                // −W'(r)/r with h = 1.
                let slope = match kind {
                    KernelKind::Poly6 => 6.0 * 315.0 / (64.0 * pi) * (1.0 - r * r).powi(2),
                    KernelKind::Spiky => 45.0 / pi * (1.0 - r).powi(2) / r,
                    KernelKind::Wendland => 210.0 / pi * (1.0 - r).powi(3),
                };
                sum += z * z * slope;
            }
        }
    }
    sum / ratio.powi(3) / lattice_sum(kind, ratio)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W 4π r² dr by Simpson's rule.
    fn radial_integral(f: impl Fn(f32) -> f32, h: f32) -> f64 {
        let n = 2000;
        let dr = h as f64 / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let r = i as f64 * dr;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            s += w * f(r as f32) as f64 * 4.0 * std::f64::consts::PI * r * r;
        }
        s * dr / 3.0
    }

    #[test]
    fn kernels_integrate_to_one() {
        for h in [0.01f32, 0.37, 2.0] {
            for (name, i) in [
                ("poly6", radial_integral(|r| poly6(r * r, h), h)),
                ("spiky", radial_integral(|r| spiky(r, h), h)),
                ("wendland", radial_integral(|r| wendland(r, h), h)),
            ] {
                assert!((i - 1.0).abs() < 1e-4, "{name} at h={h}: {i}");
            }
        }
    }

    #[test]
    fn lattice_sums_match_validation_table() {
        for (ratio, expect, tol) in [
            (1.0, 1.567, 2e-3),
            (1.357, 0.986, 2e-3),
            (2.0, 1.010, 1e-3),
            (3.0, 1.002, 1e-3),
            (4.0, 1.000, 1e-3),
        ] {
            let s = lattice_sum(KernelKind::Poly6, ratio);
            assert!(
                (s - expect).abs() < tol,
                "poly6 S({ratio}) = {s}, expected {expect}"
            );
        }
        let s = lattice_sum(KernelKind::Wendland, 2.0);
        assert!((s - 1.03384).abs() < 1e-4, "wendland S(2) = {s}");
        let k = lattice_gradient_moment(KernelKind::Wendland, 2.0);
        assert!((k - 0.9501).abs() < 1e-3, "wendland κ(2) = {k}");
        assert!((lattice_gradient_moment(KernelKind::Wendland, 5.0) - 1.0).abs() < 0.01);
    }

    #[test]
    fn lattice_sums_refuse_huge_ratios_at_once() {
        let t = std::time::Instant::now();
        for ratio in [
            1e30,
            f64::INFINITY,
            f64::NAN,
            -1.0,
            0.0,
            MAX_LATTICE_RATIO * 1.01,
        ] {
            assert!(lattice_sum(KernelKind::Wendland, ratio).is_nan(), "{ratio}");
            assert!(lattice_gradient_moment(KernelKind::Spiky, ratio).is_nan());
        }
        assert!(t.elapsed() < std::time::Duration::from_secs(1));
        assert!(lattice_sum(KernelKind::Poly6, MAX_LATTICE_RATIO).is_finite());
    }

    #[test]
    fn gradients_are_bitwise_antisymmetric() {
        let h = 0.0123;
        let mut seed = 7u64;
        for _ in 0..1000 {
            let mut c = || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((seed >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 1.2 * h
            };
            let r = Vec3A::new(c(), c(), c());
            assert_eq!(spiky_gradient(-r, h), -spiky_gradient(r, h));
            assert_eq!(wendland_gradient(-r, h), -wendland_gradient(r, h));
        }
    }

    #[test]
    fn gradient_sum_vanishes_at_interior_lattice_point() {
        let dx = 0.01f32;
        for ratio in [2.0f32, 2.5, 3.0] {
            let h = ratio * dx;
            let n = ratio.ceil() as i32;
            let (mut gs, mut gw) = (Vec3A::ZERO, Vec3A::ZERO);
            let mut scale = 0.0f32;
            for i in -n..=n {
                for j in -n..=n {
                    for k in -n..=n {
                        let r = Vec3A::new(i as f32, j as f32, k as f32) * dx;
                        gs += spiky_gradient(r, h);
                        gw += wendland_gradient(r, h);
                        scale += wendland_gradient(r, h).length();
                    }
                }
            }
            assert!(gs.length() < 1e-5 * scale, "spiky Σ∇W = {gs}");
            assert!(gw.length() < 1e-5 * scale, "wendland Σ∇W = {gw}");
        }
    }

    #[test]
    fn gradients_point_inward_and_match_finite_differences() {
        let h = 0.02f32;
        for r in [0.003f32, 0.009, 0.015, 0.019] {
            let e = 1e-5f32;
            let fd_w = (wendland(r + e, h) - wendland(r - e, h)) / (2.0 * e);
            let g = wendland_gradient(Vec3A::new(r, 0.0, 0.0), h).x;
            assert!(g < 0.0);
            assert!(
                (g - fd_w).abs() < 2e-3 * fd_w.abs().max(1.0),
                "r={r}: {g} vs {fd_w}"
            );
            let fd_s = (spiky(r + e, h) - spiky(r - e, h)) / (2.0 * e);
            let g = spiky_gradient(Vec3A::new(0.0, r, 0.0), h).y;
            assert!(
                (g - fd_s).abs() < 2e-3 * fd_s.abs().max(1.0),
                "r={r}: {g} vs {fd_s}"
            );
        }
    }

    #[test]
    fn viscosity_laplacian_is_nonnegative_and_zero_at_h() {
        let h = 0.05;
        for i in 0..=100 {
            let r = h * i as f32 / 100.0;
            assert!(viscosity_laplacian(r, h) >= 0.0);
        }
        assert_eq!(viscosity_laplacian(h, h), 0.0);
        assert!(viscosity_laplacian(0.0, h) > 0.0);
    }
}
