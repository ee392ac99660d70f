//! Kinematic motion of a rigid obstacle: a constant velocity, a constant rotation rate about
//! an axis through a point, or a sine along an axis. The pose at time t is evaluated from t
//! itself (in f64), never accumulated step by step, so that a long run does not drift off
//! the analytic path.
//!
//! The pose maps a point of the obstacle as placed at t = 0 (scene coordinates) to where it
//! is at time t: x(t) = R(t) x₀ + T(t). Every motion starts at the identity: the obstacle at
//! t = 0 is where its `translate`/`rotate`/`scale` put it.
//!
//! ```toml
//! [obstacle.motion]          # one of:
//! kind = "velocity"          # x(t) = x₀ + v t
//! velocity = [0.1, 0.0, 0.0] # [m/s]
//! # kind = "rotation"        # about `axis` through `center`, right-hand rule
//! # axis = [0.0, 1.0, 0.0]
//! # center = [0.2, 0.0, 0.2] # [m]
//! # rate = 90.0              # [degrees/s]
//! # kind = "sine"            # x(t) = x₀ + A sin(2π t / T) â
//! # axis = [1.0, 0.0, 0.0]
//! # amplitude = 0.04         # A [m]
//! # period = 1.0             # T [s]
//! ```

use crate::params::strict_vec3;
use glam::{DMat3, DQuat, DVec3, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// How an obstacle moves (kinematically: the fluid's force does not change it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// A constant velocity.
    Velocity {
        /// \[m/s\]
        #[serde(with = "strict_vec3")]
        velocity: Vec3,
    },
    /// A constant rotation rate about an axis through a point (right-hand rule).
    Rotation {
        /// Direction of the axis (any length but zero).
        #[serde(with = "strict_vec3")]
        axis: Vec3,
        /// A point on the axis \[m\].
        #[serde(with = "strict_vec3")]
        center: Vec3,
        /// Rotation rate \[degrees/s\].
        rate: f32,
    },
    /// A sine along an axis: displacement A sin(2π t / T) along the unit axis.
    Sine {
        /// Direction of the motion (any length but zero).
        #[serde(with = "strict_vec3")]
        axis: Vec3,
        /// A \[m\].
        amplitude: f32,
        /// T \[s\], > 0.
        period: f32,
    },
}

/// A rigid placement x ↦ R x + T.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The rotation R.
    pub rotation: DMat3,
    /// The translation T \[m\].
    pub translation: DVec3,
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose {
        rotation: DMat3::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// R x + T.
    pub fn apply(&self, x: Vec3) -> Vec3 {
        (self.rotation * x.as_dvec3() + self.translation).as_vec3()
    }

    /// R⁻¹ (x − T): where a point of space now was on the obstacle at t = 0.
    pub fn invert(&self, x: Vec3) -> Vec3 {
        (self.rotation.transpose() * (x.as_dvec3() - self.translation)).as_vec3()
    }

    /// R v, for directions.
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        (self.rotation * v.as_dvec3()).as_vec3()
    }

    /// R⁻¹ v, for directions.
    pub fn unrotate(&self, v: Vec3) -> Vec3 {
        (self.rotation.transpose() * v.as_dvec3()).as_vec3()
    }
}

/// Shortest axis accepted \[m or 1\]: below it the direction is noise.
const MIN_AXIS: f32 = 1e-6;

impl Motion {
    /// What is wrong with the motion's values, if anything: non-finite numbers, a zero axis,
    /// a period ≤ 0.
    pub fn problem(&self) -> Option<String> {
        let axis_problem = |axis: Vec3| {
            if !axis.is_finite() {
                Some(format!("axis {axis:?} must be finite"))
            } else if axis.length() < MIN_AXIS {
                Some(format!("axis {axis:?} must not be zero"))
            } else {
                None
            }
        };
        match *self {
            Motion::Velocity { velocity } => {
                (!velocity.is_finite()).then(|| format!("velocity {velocity:?} must be finite"))
            }
            Motion::Rotation { axis, center, rate } => axis_problem(axis)
                .or_else(|| {
                    (!center.is_finite()).then(|| format!("center {center:?} must be finite"))
                })
                .or_else(|| {
                    (!rate.is_finite()).then(|| format!("rate = {rate} degrees/s must be finite"))
                }),
            Motion::Sine {
                axis,
                amplitude,
                period,
            } => axis_problem(axis)
                .or_else(|| {
                    (!amplitude.is_finite())
                        .then(|| format!("amplitude = {amplitude} m must be finite"))
                })
                .or_else(|| {
                    (!(period.is_finite() && period > 0.0))
                        .then(|| format!("period = {period} s must be a finite number > 0"))
                }),
        }
    }

    /// The name of the kind, as the scene files write it.
    pub fn kind(&self) -> &'static str {
        match self {
            Motion::Velocity { .. } => "velocity",
            Motion::Rotation { .. } => "rotation",
            Motion::Sine { .. } => "sine",
        }
    }

    /// The pose at time `t` \[s\] (the identity at t = 0).
    pub fn pose(&self, t: f64) -> Pose {
        match *self {
            Motion::Velocity { velocity } => Pose {
                rotation: DMat3::IDENTITY,
                translation: velocity.as_dvec3() * t,
            },
            Motion::Rotation { axis, center, rate } => {
                let angle = (rate as f64).to_radians() * t;
                let r =
                    DMat3::from_quat(DQuat::from_axis_angle(axis.as_dvec3().normalize(), angle));
                let c = center.as_dvec3();
                // x(t) = c + R (x₀ − c).
                Pose {
                    rotation: r,
                    translation: c - r * c,
                }
            }
            Motion::Sine {
                axis,
                amplitude,
                period,
            } => Pose {
                rotation: DMat3::IDENTITY,
                translation: axis.as_dvec3().normalize()
                    * (amplitude as f64 * (TAU * t / period as f64).sin()),
            },
        }
    }

    /// The velocity \[m/s\] at time `t` of the obstacle's point that is at `x` then.
    pub fn velocity(&self, x: Vec3, t: f64) -> Vec3 {
        match *self {
            Motion::Velocity { velocity } => velocity,
            Motion::Rotation { axis, center, rate } => {
                let omega = axis.as_dvec3().normalize() * (rate as f64).to_radians();
                omega.cross(x.as_dvec3() - center.as_dvec3()).as_vec3()
            }
            Motion::Sine {
                axis,
                amplitude,
                period,
            } => {
                let w = TAU / period as f64;
                (axis.as_dvec3().normalize() * (amplitude as f64 * w * (w * t).cos())).as_vec3()
            }
        }
    }

    /// The poses a check of the path over [0, `end`] visits: every pose the obstacle's
    /// vertices take is within the convex hull of these for a translation (the extremes of
    /// the path), and within 1° of one of them for a rotation.
    pub fn sample_poses(&self, end: f64) -> Vec<Pose> {
        let end = end.max(0.0);
        match *self {
            Motion::Velocity { .. } => vec![self.pose(0.0), self.pose(end)],
            Motion::Sine { period, .. } => {
                // The extremes of A sin: at the ends and at the quarter periods inside.
                let quarter = period as f64 / 4.0;
                let mut times = vec![0.0, end];
                let mut k = 1.0;
                while k * quarter < end && times.len() < 6 {
                    times.push(k * quarter);
                    k += 2.0;
                }
                times.into_iter().map(|t| self.pose(t)).collect()
            }
            Motion::Rotation { rate, .. } => {
                let degrees = (rate as f64 * end).abs().min(360.0);
                let n = degrees.ceil().max(1.0) as usize;
                let step = if rate == 0.0 {
                    0.0
                } else {
                    end.min(360.0 / (rate as f64).abs()) / n as f64
                };
                (0..=n).map(|k| self.pose(k as f64 * step)).collect()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() <= tol
    }

    #[test]
    fn poses_follow_the_analytic_paths() {
        let p = Vec3::new(0.3, -0.2, 0.7);
        let m = Motion::Velocity {
            velocity: Vec3::new(0.5, -0.25, 0.125),
        };
        assert!(close(
            m.pose(2.0).apply(p),
            p + Vec3::new(1.0, -0.5, 0.25),
            1e-6
        ));
        // A quarter turn about +y through (1, 0, 1): x → −z about that point.
        let m = Motion::Rotation {
            axis: Vec3::new(0.0, 2.0, 0.0),
            center: Vec3::new(1.0, 0.0, 1.0),
            rate: 45.0,
        };
        let q = m.pose(2.0).apply(Vec3::new(2.0, 0.5, 1.0));
        assert!(close(q, Vec3::new(1.0, 0.5, 0.0), 1e-6), "{q:?}");
        // ω × r at that point: ω = π/4 ŷ, r = (0, 0.5, −1): (−π/4, 0, 0).
        let v = m.velocity(q, 2.0);
        assert!(
            close(v, Vec3::new(-std::f32::consts::FRAC_PI_4, 0.0, 0.0), 1e-6),
            "{v:?}"
        );
        assert!(close(m.pose(2.0).invert(q), Vec3::new(2.0, 0.5, 1.0), 1e-6));
        let m = Motion::Sine {
            axis: Vec3::new(3.0, 0.0, 4.0),
            amplitude: 0.1,
            period: 0.8,
        };
        // At t = T/4: +A along (0.6, 0, 0.8), at rest; at t = T/2: back, at −A 2π/T.
        assert!(close(
            m.pose(0.2).apply(p),
            p + Vec3::new(0.06, 0.0, 0.08),
            1e-6
        ));
        assert!(m.velocity(p, 0.2).length() < 1e-6);
        let w = std::f32::consts::TAU / 0.8;
        assert!(close(
            m.velocity(p, 0.4),
            Vec3::new(-0.06, 0.0, -0.08) * w,
            1e-5
        ));
        for m in [
            Motion::Velocity {
                velocity: Vec3::new(1.0, 2.0, 3.0),
            },
            Motion::Rotation {
                axis: Vec3::X,
                center: Vec3::ONE,
                rate: 30.0,
            },
            Motion::Sine {
                axis: Vec3::Z,
                amplitude: 1.0,
                period: 1.0,
            },
        ] {
            assert_eq!(m.pose(0.0).apply(p), p, "{m:?}");
        }
    }

    #[test]
    fn velocities_are_the_derivatives_of_the_poses() {
        let p = Vec3::new(0.3, -0.2, 0.7);
        let motions = [
            Motion::Rotation {
                axis: Vec3::new(1.0, 1.0, 0.5),
                center: Vec3::new(0.1, 0.2, 0.3),
                rate: -70.0,
            },
            Motion::Sine {
                axis: Vec3::new(0.0, 1.0, 1.0),
                amplitude: 0.05,
                period: 1.3,
            },
        ];
        for m in motions {
            for t in [0.0, 0.37, 1.9] {
                let e = 1e-4;
                let fd = (m.pose(t + e).apply(p) - m.pose(t - e).apply(p)) / (2.0 * e as f32);
                let v = m.velocity(m.pose(t).apply(p), t);
                assert!(close(fd, v, 2e-3 * v.length().max(0.01)), "{m:?} {t}");
            }
        }
    }

    #[test]
    fn bad_motions_are_named() {
        let bad = [
            (
                Motion::Sine {
                    axis: Vec3::X,
                    amplitude: 0.1,
                    period: 0.0,
                },
                "period",
            ),
            (
                Motion::Sine {
                    axis: Vec3::ZERO,
                    amplitude: 0.1,
                    period: 1.0,
                },
                "axis",
            ),
            (
                Motion::Rotation {
                    axis: Vec3::Y,
                    center: Vec3::ZERO,
                    rate: f32::NAN,
                },
                "rate",
            ),
            (
                Motion::Velocity {
                    velocity: Vec3::new(0.0, f32::INFINITY, 0.0),
                },
                "velocity",
            ),
        ];
        for (m, word) in bad {
            let p = m.problem().expect("refused");
            assert!(p.contains(word), "{p}");
        }
        assert_eq!(
            Motion::Rotation {
                axis: Vec3::Y,
                center: Vec3::ZERO,
                rate: 10.0
            }
            .problem(),
            None
        );
    }
}
