//! The fluid's shape in a few numbers: how far the surge front has run, how high the fluid
//! stands. `sph run` logs them per frame (`front_x`, `height` in summary.json), and the
//! dam-break tests compare them with Martin & Moyce's (1952) experiment; both
//! call these functions, so a frame log and a test measure alike.
//!
//! Each of these counts only the fluid body: particles with at least [`BODY_NEIGHBOURS`]
//! neighbours. A drop of spray ahead of the front, or thrown above the pool, has fewer and
//! would otherwise set the front or the height on its own.
//!
//! [`estimate_spacing`] gives the median nearest-neighbour distance of particles that come
//! without their spacing, where [`crate::io::spacing::estimate`] starts.

use glam::{IVec3, Vec3};
use std::collections::HashMap;

/// Neighbours a particle needs to count as part of the fluid body rather than spray.
pub const BODY_NEIGHBOURS: u32 = 5;

/// The particles of the fluid body: positions whose neighbour count is at least
/// [`BODY_NEIGHBOURS`].
fn body<'a>(pos: &'a [Vec3], neighbours: &'a [u32]) -> impl Iterator<Item = Vec3> + 'a {
    pos.iter()
        .zip(neighbours)
        .filter(|(_, &n)| n >= BODY_NEIGHBOURS)
        .map(|(p, _)| *p)
}

/// The surge front `front_x`: how far the fluid body reaches from the wall at `x_wall`
/// along x \[m\], as the 99.5th percentile of x − x_wall over the body (the farthest 0.5% are
/// the front's ragged edge, not its position). 0 when no particle belongs to the body.
pub fn surge_front(pos: &[Vec3], neighbours: &[u32], x_wall: f32) -> f32 {
    let mut xs: Vec<f32> = body(pos, neighbours).map(|p| p.x - x_wall).collect();
    if xs.is_empty() {
        return 0.0;
    }
    xs.sort_by(f32::total_cmp);
    let k = ((xs.len() as f64 * 0.995).ceil() as usize).clamp(1, xs.len()) - 1;
    xs[k]
}

/// The fluid's `height`: the highest y − y_floor over the fluid body \[m\] (0 when none).
pub fn fluid_height(pos: &[Vec3], neighbours: &[u32], y_floor: f32) -> f32 {
    body(pos, neighbours)
        .map(|p| p.y - y_floor)
        .fold(0.0, f32::max)
}

/// The residual column at a wall: the highest y − y_floor over the fluid body within
/// `width` of the wall at `x_wall` (x − x_wall < width) \[m\] (0 when none).
pub fn column_height(
    pos: &[Vec3],
    neighbours: &[u32],
    x_wall: f32,
    y_floor: f32,
    width: f32,
) -> f32 {
    body(pos, neighbours)
        .filter(|p| p.x - x_wall < width)
        .map(|p| p.y - y_floor)
        .fold(0.0, f32::max)
}

/// Particle indices by bucket of a uniform grid, for nearest-neighbour searches.
struct Buckets {
    lo: Vec3,
    size: f32,
    members: HashMap<IVec3, Vec<u32>>,
}

impl Buckets {
    /// Buckets of about two particles each: a particle's nearest neighbour then lies in the
    /// 27 buckets around its own.
    fn new(pos: &[Vec3]) -> Self {
        let (lo, hi) = pos
            .iter()
            .fold((pos[0], pos[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let ext = (hi - lo).max(Vec3::splat(1e-12));
        let size = (ext.x * ext.y * ext.z * 2.0 / pos.len() as f32)
            .cbrt()
            .max(ext.max_element() / 1024.0);
        let mut b = Buckets {
            lo,
            size,
            members: HashMap::new(),
        };
        for (i, p) in pos.iter().enumerate() {
            b.members.entry(b.key(*p)).or_default().push(i as u32);
        }
        b
    }

    fn key(&self, p: Vec3) -> IVec3 {
        ((p - self.lo) / self.size).floor().as_ivec3()
    }

    /// Distance from particle `i` to its nearest other particle at a distance above 0
    /// (infinite when the 27 buckets around it hold none).
    fn nearest(&self, pos: &[Vec3], i: usize) -> f32 {
        let k = self.key(pos[i]);
        let mut best = f32::INFINITY;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let around = self.members.get(&(k + IVec3::new(dx, dy, dz)));
                    for &j in around.into_iter().flatten() {
                        let dist = pos[j as usize].distance(pos[i]);
                        if j as usize != i && dist > 0.0 {
                            best = best.min(dist);
                        }
                    }
                }
            }
        }
        best
    }
}

/// The median distance to the nearest neighbour over (up to) 20 000 of the particles: Δx for
/// a lattice-like fluid, a few percent less once jittered, 10–20% less once it splashes (4.19
/// mm for 5 mm at frame 30 of the dam break); `None` for fewer than two particles. The start
/// of [`crate::io::spacing::estimate`], which reads a splashing fluid's spacing within 1%.
pub fn estimate_spacing(pos: &[Vec3]) -> Option<f32> {
    if pos.len() < 2 {
        return None;
    }
    let buckets = Buckets::new(pos);
    let step = (pos.len() / 20_000).max(1);
    let mut d: Vec<f32> = (0..pos.len())
        .step_by(step)
        .map(|i| buckets.nearest(pos, i))
        .filter(|d| d.is_finite())
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f32::total_cmp);
    Some(d[d.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1000 body particles 1 mm apart along x, 0 to 2 m high, and one lone particle far
    /// ahead and above.
    fn line_and_spray() -> (Vec<Vec3>, Vec<u32>) {
        let mut pos: Vec<Vec3> = (0..1000)
            .map(|i| Vec3::new(i as f32 * 1e-3, i as f32 * 2e-3, 0.0))
            .collect();
        let mut nb = vec![10u32; 1000];
        pos.push(Vec3::new(5.0, 9.0, 0.0));
        nb.push(BODY_NEIGHBOURS - 1);
        (pos, nb)
    }

    #[test]
    fn the_front_is_the_bodys_995th_percentile() {
        let (pos, nb) = line_and_spray();
        let f = surge_front(&pos, &nb, 0.0);
        assert!((f - 0.995).abs() < 2e-3, "{f}");
        assert_eq!(surge_front(&pos, &nb, 0.5), f - 0.5);
        assert_eq!(surge_front(&pos[1000..], &nb[1000..], 0.0), 0.0);
        // A particle just at the threshold belongs to the body.
        assert_eq!(surge_front(&pos[1000..], &[BODY_NEIGHBOURS], 0.0), 5.0);
    }

    #[test]
    fn heights_leave_the_spray_out() {
        let (pos, nb) = line_and_spray();
        assert_eq!(fluid_height(&pos, &nb, 0.0), pos[999].y);
        assert_eq!(fluid_height(&pos, &nb, 1.0), pos[999].y - 1.0);
        assert_eq!(column_height(&pos, &nb, 0.0, 0.0, 0.0105), pos[10].y);
        assert_eq!(fluid_height(&[], &[], 0.0), 0.0);
        assert_eq!(
            column_height(&pos[1000..], &nb[1000..], 0.0, 0.0, 10.0),
            0.0
        );
    }

    #[test]
    fn spacing_is_found_from_a_jittered_lattice() {
        let mut s = 5u64;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
        };
        let dx = 0.013;
        let pos: Vec<Vec3> = (0..8000)
            .map(|i| {
                let c = Vec3::new((i % 20) as f32, (i / 20 % 20) as f32, (i / 400) as f32);
                (c + 0.04 * Vec3::new(r(), r(), r())) * dx
            })
            .collect();
        let est = estimate_spacing(&pos).unwrap();
        assert!((est / dx - 1.0).abs() < 0.05, "{est}");
        assert_eq!(estimate_spacing(&pos[..1]), None);
    }
}
