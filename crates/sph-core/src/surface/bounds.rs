//! The particles' bounding box as the GPU mesher reduces it: the CPU twin of its bounds stage
//! (sph-wgpu `surface::bounds`, `shaders/surface_bounds.wgsl`).
//!
//! The box is kept as order-preserving u32 keys ([`order_key`]), so an atomic min/max over
//! integers gives the exact float box, whatever order the particles arrive in; the grid made
//! from it is then the one [`super::surface_grid`] makes from all the positions. The eight
//! words are the GPU's buffer: the keys of the lower and the upper corner, how many positions
//! are not finite, and the index of the first such.

use glam::Vec3;

/// Words of the bounds buffer: lower corner's keys (3), upper corner's keys (3), the count of
/// non-finite positions, the first non-finite position's index.
pub type BoundsWords = [u32; 8];

/// The bounds buffer before any particle: every key at its identity for min and for max.
pub const EMPTY_BOUNDS: BoundsWords = [u32::MAX, u32::MAX, u32::MAX, 0, 0, 0, 0, u32::MAX];

/// A key that orders like the float: negative values flipped entirely, non-negative ones
/// with the sign bit set.
pub fn order_key(x: f32) -> u32 {
    let b = x.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// The float whose [`order_key`] is `k`.
pub fn from_order_key(k: u32) -> f32 {
    f32::from_bits(if k & 0x8000_0000 != 0 {
        k & 0x7fff_ffff
    } else {
        !k
    })
}

/// True when a coordinate is NaN or infinite, by its exponent bits (as the shader tests it).
fn non_finite(p: Vec3) -> bool {
    p.to_array()
        .iter()
        .any(|x| x.to_bits() & 0x7f80_0000 == 0x7f80_0000)
}

/// The bounds buffer the GPU stage writes for these positions.
pub fn bounds_words(positions: &[Vec3]) -> BoundsWords {
    let mut w = EMPTY_BOUNDS;
    for (i, &p) in positions.iter().enumerate() {
        if non_finite(p) {
            w[6] += 1;
            w[7] = w[7].min(i as u32);
            continue;
        }
        for a in 0..3 {
            w[a] = w[a].min(order_key(p[a]));
            w[3 + a] = w[3 + a].max(order_key(p[a]));
        }
    }
    w
}

/// Positions that are NaN or infinite: how many, and the index of the first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NonFinite {
    /// How many positions are not finite.
    pub count: u32,
    /// The index of the first of them.
    pub first: u32,
}

/// The box (lower, upper corner) held in a bounds buffer, or the non-finite positions.
pub fn decode_bounds(w: &BoundsWords) -> Result<(Vec3, Vec3), NonFinite> {
    if w[6] > 0 {
        return Err(NonFinite {
            count: w[6],
            first: w[7],
        });
    }
    let corner = |k: &[u32]| {
        Vec3::new(
            from_order_key(k[0]),
            from_order_key(k[1]),
            from_order_key(k[2]),
        )
    };
    Ok((corner(&w[0..3]), corner(&w[3..6])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_order_like_the_floats_and_decode_back() {
        let xs = [
            -f32::MAX,
            -3.5,
            -1e-30,
            -0.0,
            0.0,
            1e-30,
            0.25,
            7.0,
            f32::MAX,
        ];
        for pair in xs.windows(2) {
            assert!(order_key(pair[0]) <= order_key(pair[1]), "{pair:?}");
        }
        for x in xs {
            assert_eq!(from_order_key(order_key(x)).to_bits(), x.to_bits());
        }
    }

    #[test]
    fn the_box_is_exact_and_non_finite_positions_are_counted() {
        let pos = [
            Vec3::new(0.3, -2.0, 5.5),
            Vec3::new(-0.7, 1.25, 5.0),
            Vec3::new(0.1, 0.0, f32::NAN),
            Vec3::new(0.2, 9.0, 6.0),
            Vec3::new(f32::INFINITY, 0.0, 0.0),
        ];
        let w = bounds_words(&pos);
        assert_eq!(decode_bounds(&w), Err(NonFinite { count: 2, first: 2 }));
        let finite = [pos[0], pos[1], pos[3]];
        let (lo, hi) = decode_bounds(&bounds_words(&finite)).unwrap();
        assert_eq!(
            (lo, hi),
            (Vec3::new(-0.7, -2.0, 5.0), Vec3::new(0.3, 9.0, 6.0))
        );
    }
}
