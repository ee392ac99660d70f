//! What the file format tests share: particle arrays that exercise the encodings, small
//! closed meshes, and a scratch folder per test.

use crate::surface::{reconstruct, Mesh, SurfaceParams};
use glam::Vec3;
use std::path::PathBuf;

/// Positions, velocities, densities, pressures and ids.
pub type Sample = (Vec<Vec3>, Vec<Vec3>, Vec<f32>, Vec<f32>, Vec<u32>);

/// `n` particles whose values need every bit of a float to round-trip (thirds, tiny
/// positions, the smallest normal float) and ids that are not the particles' indices.
pub fn sample(n: usize) -> Sample {
    (
        (0..n)
            .map(|i| Vec3::new(i as f32 * 0.5, -(i as f32), 1e-7 * i as f32))
            .collect(),
        (0..n)
            .map(|i| Vec3::new(1.0 / (i as f32 + 1.0), 3.0, f32::MIN_POSITIVE))
            .collect(),
        (0..n).map(|i| 1000.0 + i as f32 * 0.25).collect(),
        (0..n).map(|i| i as f32 * 1e5).collect(),
        (0..n as u32).map(|i| 7 * i + 3).collect(),
    )
}

/// The surface of the sites of a `side`³ lattice (spacing 1 cm) that `keep` keeps.
pub fn lattice_mesh(side: u32, keep: impl Fn(Vec3) -> bool) -> Mesh {
    let dx = 0.01;
    let pos: Vec<Vec3> = (0..side.pow(3))
        .map(|i| {
            Vec3::new(
                (i % side) as f32,
                (i / side % side) as f32,
                (i / side.pow(2)) as f32,
            ) * dx
        })
        .filter(|p| keep(*p))
        .collect();
    reconstruct(&pos, dx, &SurfaceParams::default()).unwrap()
}

/// A fresh folder for one test, `name` naming it, in the system's temporary folder.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
