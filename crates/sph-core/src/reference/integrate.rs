//! Twin of the GPU `integrate` stage (`shaders/integrate.wgsl`): the leapfrog's kick and drift
//! with the walls.

use super::{Constants, MIN_CHUNK};
use glam::Vec3A;
use rayon::prelude::*;

/// Leapfrog kick and drift with the walls: v += a Δt, x += v Δt; a particle past a wall is
/// reflected back inside (its overshoot scaled by e) and its normal velocity reversed and
/// scaled by e. Positions always end inside the box.
pub fn integrate(c: &Constants, dt: f32, pos: &mut [Vec3A], vel: &mut [Vec3A], acc: &[Vec3A]) {
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(acc.par_iter())
        .with_min_len(MIN_CHUNK)
        .for_each(|((x, v), a)| {
            let (nx, nv) = integrate_one(c, dt, *x, *v, *a);
            *x = nx;
            *v = nv;
        });
}

/// [`integrate`] for one particle.
#[inline]
pub fn integrate_one(c: &Constants, dt: f32, x: Vec3A, v: Vec3A, a: Vec3A) -> (Vec3A, Vec3A) {
    let mut v = v + a * dt;
    let mut x = x + v * dt;
    let e = c.restitution;
    for axis in 0..3 {
        let (lo, hi) = (c.box_min[axis], c.box_max[axis]);
        if x[axis] < lo {
            x[axis] = lo + e * (lo - x[axis]);
            if v[axis] < 0.0 {
                v[axis] *= -e;
            }
        } else if x[axis] > hi {
            x[axis] = hi - e * (x[axis] - hi);
            if v[axis] > 0.0 {
                v[axis] *= -e;
            }
        }
        // A NaN stays NaN (the guards report it); anything else ends inside the box.
        x[axis] = x[axis].clamp(lo, hi);
    }
    (x, v)
}
