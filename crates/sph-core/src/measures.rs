//! The fluid's shape in a few numbers: how far the surge front has run, how high the fluid
//! stands. `sph run` logs them per frame (`front_x`, `height` in summary.json), and the
//! dam-break tests compare them with the experiments of `../shared/VALIDATION.md`; both
//! call these functions, so a frame log and a test measure alike.
//!
//! Each measure counts only the fluid body: particles with at least [`BODY_NEIGHBOURS`]
//! neighbours. A drop of spray ahead of the front, or thrown above the pool, has fewer and
//! would otherwise set the front or the height on its own.

use glam::Vec3;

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
        assert_eq!(column_height(&pos[1000..], &nb[1000..], 0.0, 0.0, 10.0), 0.0);
    }
}
