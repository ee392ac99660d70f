//! The 27-cell grid search finds exactly the brute-force neighbours (VALIDATION.md, issue 2),
//! on random clouds and on pairs placed at 0.9999 h, h and 1.0001 h across cell boundaries.

use glam::{Vec3, Vec3A};
use sph_core::grid::{brute_force_neighbours, for_each_candidate, CellIndex, Grid};
use sph_core::reference;

/// A small seeded generator (PCG step), so the clouds are reproducible and not symmetric.
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3A {
        Vec3A::new(
            lo.x + self.f() * (hi.x - lo.x),
            lo.y + self.f() * (hi.y - lo.y),
            lo.z + self.f() * (hi.z - lo.z),
        )
    }
}

/// Neighbours of every particle through the grid (sorted order mapped back to input indices).
fn grid_neighbours(pos: &[Vec3A], lo: Vec3, hi: Vec3, h: f32) -> Vec<Vec<u32>> {
    let grid = Grid::new(lo, hi, h);
    let hashes: Vec<u32> = pos.iter().map(|p| grid.hash_of((*p).into())).collect();
    let mut index = CellIndex::default();
    reference::sort(&hashes, grid.num_cells(), &mut index, &mut Vec::new());
    let sorted: Vec<Vec3A> = index.order.iter().map(|&i| pos[i as usize]).collect();
    // Ranges and order agree with the hashes.
    for (k, &i) in index.order.iter().enumerate() {
        let c = hashes[i as usize] as usize;
        assert!(index.cell_start[c] as usize <= k && k < index.cell_end[c] as usize);
    }
    let mut out = vec![vec![]; pos.len()];
    for (k, &i) in index.order.iter().enumerate() {
        let mut found = vec![];
        for_each_candidate(&grid, &index, grid.cell_of(sorted[k].into()), |j| {
            if j != k && (sorted[k] - sorted[j]).length_squared() < h * h {
                found.push(index.order[j]);
            }
        });
        found.sort();
        out[i as usize] = found;
    }
    out
}

#[test]
fn grid_search_matches_brute_force_on_random_clouds() {
    let mut rng = Rng(42);
    for (n, lo, hi, h) in [
        (3000, Vec3::ZERO, Vec3::new(0.3, 0.17, 0.11), 0.013f32),
        (
            1500,
            Vec3::new(-1.0, 2.0, 0.5),
            Vec3::new(-0.2, 2.3, 0.6),
            0.041,
        ),
        (800, Vec3::ZERO, Vec3::new(0.05, 0.05, 0.05), 0.1), // box smaller than one cell
    ] {
        let pos: Vec<Vec3A> = (0..n).map(|_| rng.in_box(lo, hi)).collect();
        let by_grid = grid_neighbours(&pos, lo, hi, h);
        let mut total = 0;
        for (i, found) in by_grid.iter().enumerate() {
            let brute = brute_force_neighbours(&pos, i, h);
            assert_eq!(*found, brute, "particle {i} of {n}");
            total += brute.len();
        }
        assert!(total > n, "the clouds must have neighbours ({total})");
    }
}

#[test]
fn grid_search_is_exact_at_the_support_radius() {
    let (lo, hi, h) = (Vec3::ZERO, Vec3::new(0.2, 0.2, 0.2), 0.02f32);
    let mut rng = Rng(7);
    let mut pos = vec![];
    for k in 0..600 {
        // A point near a cell boundary and a partner at 0.9999 h, h or 1.0001 h from it.
        let cell = (rng.f() * 8.0).floor() + 1.0;
        let mut a = rng.in_box(lo + 0.03, hi - 0.03);
        a.x = cell * h + (rng.f() - 0.5) * 1e-3;
        let dir = Vec3A::new(rng.f() - 0.5, rng.f() - 0.5, rng.f() - 0.5).normalize();
        let d = [0.9999f32, 1.0, 1.0001][k % 3] * h;
        pos.push(a);
        pos.push(a + dir * d);
    }
    let by_grid = grid_neighbours(&pos, lo, hi, h);
    let mut near = 0;
    for (i, found) in by_grid.iter().enumerate() {
        let brute = brute_force_neighbours(&pos, i, h);
        assert_eq!(*found, brute, "particle {i}");
        if i % 2 == 0 && (i / 2) % 3 == 0 {
            // 0.9999 h: the partner is a neighbour.
            assert!(
                brute.contains(&(i as u32 + 1)),
                "pair {i} at 0.9999 h missed"
            );
            near += 1;
        }
        if i % 2 == 0 && (i / 2) % 3 == 2 {
            assert!(
                !brute.contains(&(i as u32 + 1)),
                "pair {i} at 1.0001 h counted"
            );
        }
    }
    assert_eq!(near, 200);
}
