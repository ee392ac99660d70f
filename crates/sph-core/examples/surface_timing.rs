//! CPU surface reconstruction: time per stage for a block of 64 000 particles at two grid
//! resolutions, and the block's mesh volume against N·m/ρ0 for a few settings.
//!
//! `cargo run --release -p sph-core --example surface_timing [particles per side]`

use glam::Vec3;
use sph_core::scene::{Block, Scene};
use sph_core::surface::{marching_cubes, metaball_field, surface_grid, SurfaceParams};
use sph_core::SimParams;
use std::time::Instant;

fn block(n: u32) -> (Vec<Vec3>, SimParams) {
    let dx = 0.005;
    let side = n as f32 * dx;
    let params = SimParams {
        spacing: dx,
        h: 2.0 * dx,
        box_max: Vec3::splat(2.0 * side),
        max_particles: u32::MAX,
        ..SimParams::default()
    };
    let scene = Scene {
        name: "block".into(),
        description: String::new(),
        params,
        blocks: vec![Block {
            min: Vec3::ZERO,
            max: Vec3::splat(side),
            velocity: Vec3::ZERO,
        }],
        spheres: vec![],
        jitter: 0.1,
        seed: 3,
    };
    let pos = scene.particles().unwrap().iter().map(|p| p.pos).collect();
    (pos, params)
}

fn main() {
    let n: u32 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("particles per side"))
        .unwrap_or(40);
    println!("threads: {}", rayon::current_num_threads());
    let (pos, sim) = block(n);
    let fluid = pos.len() as f64 * sim.mass() as f64 / sim.rest_density as f64;
    for cell in [0.5, 0.25] {
        let params = SurfaceParams {
            cell,
            ..SurfaceParams::default()
        };
        let t0 = Instant::now();
        let grid = surface_grid(&pos, sim.spacing, &params).unwrap().unwrap();
        let field = metaball_field(&pos, &grid, params.radius * sim.spacing);
        let t1 = Instant::now();
        let mesh = marching_cubes(&field, params.raw_iso());
        let t2 = Instant::now();
        println!(
            "{} particles, cell {cell} Δx, grid {} ({:.1} M points): field {:.1} ms, marching cubes {:.1} ms, total {:.1} ms; {} vertices, {} triangles, volume error {:+.2}%",
            pos.len(),
            grid.dims,
            grid.len() as f64 / 1e6,
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3,
            (t2 - t0).as_secs_f64() * 1e3,
            mesh.positions.len(),
            mesh.triangle_count(),
            100.0 * (mesh.volume() / fluid - 1.0)
        );
    }
    let (pos, sim) = block(24);
    let fluid = pos.len() as f64 * sim.mass() as f64 / sim.rest_density as f64;
    println!("block of 24³ particles, volume error against N·m/ρ0:");
    for radius in [2.0f32, 2.5, 3.0] {
        for cell in [0.5f32, 0.25] {
            for iso in [0.5f32, 0.55] {
                let params = SurfaceParams { radius, cell, iso };
                let m = sph_core::surface::reconstruct(&pos, sim.spacing, &params).unwrap();
                println!(
                    "  radius {radius} cell {cell} iso {iso}: {:+.2}%",
                    100.0 * (m.volume() / fluid - 1.0)
                );
            }
        }
    }
}
