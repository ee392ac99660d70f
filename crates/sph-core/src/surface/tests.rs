//! The checks of the surface reference: closed, manifold, consistently oriented meshes whose
//! volume matches the fluid's.

use super::samples::{ambiguous_xy_faces, block};
use super::*;
use crate::params::SimParams;
use crate::scene::{Block, Scene};
use glam::Vec3;

/// A small seeded generator (PCG-style LCG), uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
}

/// One metaball of radius `r` at `center`, contoured at ½ on a grid of cell `c`.
fn one_ball(center: Vec3, r: f32, c: f32) -> Mesh {
    let grid = SampleGrid::around(&[center], r, c).unwrap();
    marching_cubes(&metaball_field(&[center], &grid, r), 0.5)
}

fn assert_closed_sphere_like(m: &Mesh, what: &str) {
    if let Err(e) = m.check_closed_manifold() {
        panic!("{what}: {e}");
    }
    assert_eq!(m.euler_characteristic(), 2, "{what}");
    assert!(m.volume() > 0.0, "{what}: signed volume {}", m.volume());
    assert_eq!(normals_against_winding(m), 0, "{what}");
}

/// Triangles whose winding normal points against the mean of their vertex normals.
fn normals_against_winding(m: &Mesh) -> usize {
    m.indices
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
            (b - a).cross(c - a).dot(n) <= 0.0
        })
        .count()
}

/// Lattice sites of spacing `dx` for which `inside` holds, within ±`extent`.
fn lattice(dx: f32, extent: f32, inside: impl Fn(Vec3) -> bool) -> Vec<Vec3> {
    let n = (extent / dx).ceil() as i32;
    let mut v = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f32, j as f32, k as f32) * dx;
                if inside(p) {
                    v.push(p);
                }
            }
        }
    }
    v
}

#[test]
fn topology_follows_the_fluid() {
    let dx = 0.01;
    let params = SurfaceParams::default();
    // Two drops apart: two spheres, χ = 4.
    let drops = lattice(dx, 0.15, |p| {
        p.distance(Vec3::new(-0.07, 0.0, 0.0)) < 0.045
            || p.distance(Vec3::new(0.08, 0.01, 0.0)) < 0.04
    });
    let m = reconstruct(&drops, dx, &params).unwrap();
    assert!(m.is_closed_manifold());
    assert_eq!(m.euler_characteristic(), 4);
    // A ring: a torus, χ = 0.
    let ring = lattice(dx, 0.15, |p| {
        let q = Vec3::new(p.x.hypot(p.z) - 0.09, p.y, 0.0);
        q.length() < 0.035
    });
    let m = reconstruct(&ring, dx, &params).unwrap();
    assert!(m.is_closed_manifold());
    assert_eq!(m.euler_characteristic(), 0);
    assert_eq!(normals_against_winding(&m), 0);
    // About the torus's volume 2π²·R·r² (lattice sites within r fill about that much).
    let exact = 2.0 * std::f64::consts::PI.powi(2) * 0.09 * 0.035f64.powi(2);
    let ratio = m.volume() / exact;
    println!("torus volume / 2π²Rr² = {ratio:.4}");
    assert!((0.85..1.15).contains(&ratio), "torus volume ratio {ratio}");
}

#[test]
fn one_metaball_is_a_sphere_of_half_its_radius() {
    let c = 0.01f32;
    // Off the grid's symmetry so that every case of the table around a sphere occurs.
    let center = Vec3::new(0.3137, -0.2718, 0.1414);
    let mut table = Vec::new();
    for cells_per_radius in [2u32, 4, 8, 16] {
        let r = 2.0 * cells_per_radius as f32 * c;
        let m = one_ball(center, r, c);
        let what = format!("{cells_per_radius} cells per radius");
        assert_closed_sphere_like(&m, &what);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * (0.5 * r as f64).powi(3);
        let err = m.volume() / exact - 1.0;
        let mut worst = 1.0f32;
        for (p, n) in m.positions.iter().zip(&m.normals) {
            worst = worst.min(n.dot((*p - center).normalize()));
            assert!((n.length() - 1.0).abs() < 1e-5);
        }
        println!(
            "{cells_per_radius:>2} cells per radius: {} triangles, volume error {:+.2}%, worst n·r̂ {worst:.5}",
            m.triangle_count(),
            100.0 * err
        );
        table.push((cells_per_radius, err, worst));
    }
    // VALIDATION.md: −15.3% at 2, −3.7% at 4, −0.9% at 8, −0.2% at 16 cells per radius.
    let expect = [
        (-0.20, -0.10),
        (-0.050, -0.025),
        (-0.012, -0.006),
        (-0.004, -0.001),
    ];
    for ((k, err, worst), (lo, hi)) in table.iter().zip(expect) {
        assert!(
            (lo..hi).contains(err),
            "{k} cells per radius: volume error {err:+.4} outside [{lo}, {hi})"
        );
        if *k >= 4 {
            assert!(*worst > 0.99, "{k} cells per radius: n·r̂ = {worst}");
        }
    }
    assert!(table[2].1.abs() < 0.01 && table[3].1.abs() < 0.01);
}

#[test]
fn spheres_anywhere_on_the_grid_are_closed_and_outward() {
    let mut rng = Rng(5);
    for i in 0..20 {
        let center = rng.vec3() - 0.5;
        let r = 0.02 + 0.06 * rng.next();
        let m = one_ball(center, r, 0.01);
        assert_closed_sphere_like(&m, &format!("ball {i} at {center} radius {r}"));
    }
}

#[test]
fn random_noise_fields_stay_closed_and_manifold() {
    // White noise in [0, 1) at iso ½ gives a saddle on about one face in eight: every case
    // of the table, ambiguous ones included, many times. Zero on the grid's faces closes it.
    for seed in 1..=4u64 {
        let mut rng = Rng(seed);
        let grid = SampleGrid {
            origin: Vec3::new(-0.1, 0.2, 0.05),
            cell: 0.01,
            dims: glam::UVec3::new(24, 19, 21),
        };
        let d = grid.dims;
        let mut values = vec![0.0; grid.len()];
        for z in 1..d.z - 1 {
            for y in 1..d.y - 1 {
                for x in 1..d.x - 1 {
                    values[grid.index(x, y, z)] = rng.next();
                }
            }
        }
        let f = ScalarField { grid, values };
        let saddles = ambiguous_xy_faces(&f, 0.5);
        assert!(saddles > 500, "seed {seed}: only {saddles} ambiguous faces");
        let m = marching_cubes(&f, 0.5);
        if let Err(e) = m.check_closed_manifold() {
            panic!("seed {seed}: {e}");
        }
        assert!(m.volume() > 0.0, "seed {seed}");
        assert!(m.triangle_count() > 5000);
    }
}

#[test]
fn random_particle_clouds_stay_closed_and_manifold() {
    // Sparse, irregular clouds: many thin necks and saddles of the metaball field itself.
    for seed in 1..=3u64 {
        let mut rng = Rng(100 + seed);
        let dx = 0.01;
        let pos: Vec<Vec3> = (0..2500)
            .map(|_| rng.vec3() * Vec3::new(0.25, 0.18, 0.2))
            .collect();
        // Mean normalised field ≈ 0.3; coarse cells put many necks inside single cells.
        for iso in [0.15, 0.25, 0.35] {
            let params = SurfaceParams {
                radius: 2.0,
                cell: 1.0,
                iso,
                kernel: SurfaceKernel::Isotropic,
                ..SurfaceParams::default()
            };
            let grid = surface_grid(&pos, dx, &params).unwrap().unwrap();
            let field = metaball_field(&pos, &grid, params.radius * dx);
            let saddles = ambiguous_xy_faces(&field, params.raw_iso());
            let m = reconstruct(&pos, dx, &params).unwrap();
            if let Err(e) = m.check_closed_manifold() {
                panic!("seed {seed} iso {iso}: {e}");
            }
            assert!(m.volume() > 0.0);
            assert!(
                saddles > 30,
                "seed {seed} iso {iso}: {saddles} ambiguous faces"
            );
            println!(
                "seed {seed} iso {iso}: {} triangles, {saddles} ambiguous faces, χ = {}",
                m.triangle_count(),
                m.euler_characteristic()
            );
        }
    }
}

#[test]
fn block_volume_matches_the_fluid() {
    let (pos, sim) = block(24, 2.0);
    let fluid = pos.len() as f64 * sim.mass() as f64 / sim.rest_density as f64;
    for params in [SurfaceParams::default(), anisotropic()] {
        let m = reconstruct(&pos, sim.spacing, &params).unwrap();
        assert_closed_sphere_like(&m, "block");
        let err = m.volume() / fluid - 1.0;
        println!(
            "block of {} particles, {:?}: mesh {:.4e} m³, N·m/ρ0 {fluid:.4e} m³, error {:+.2}%",
            pos.len(),
            params.kernel,
            m.volume(),
            100.0 * err
        );
        assert!(
            err.abs() <= 0.05,
            "{:?}: block volume error {err:+.4}",
            params.kernel
        );
    }
}

#[test]
fn block_against_the_walls_is_closed() {
    // The box is exactly the block: the fluid touches all six walls.
    let (pos, sim) = block(20, 1.0);
    let m = reconstruct(&pos, sim.spacing, &SurfaceParams::default()).unwrap();
    assert_closed_sphere_like(&m, "block filling its box");
    // The surface lies about half a spacing beyond the outermost particles, past the walls.
    let lo = m.positions.iter().fold(Vec3::MAX, |a, p| a.min(*p));
    let hi = m.positions.iter().fold(Vec3::MIN, |a, p| a.max(*p));
    assert!(lo.max_element() < sim.box_min.min_element(), "{lo}");
    assert!(hi.min_element() > sim.box_max.max_element(), "{hi}");
}

#[test]
fn reconstruction_is_deterministic_and_validated() {
    let (pos, sim) = block(10, 3.0);
    let params = SurfaceParams::default();
    let m = reconstruct(&pos, sim.spacing, &params).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let serial = pool.install(|| reconstruct(&pos, sim.spacing, &params).unwrap());
    assert_eq!(m, serial);

    assert_eq!(reconstruct(&[], 0.01, &params), Ok(Mesh::default()));
    assert_eq!(
        reconstruct(&pos, 0.0, &params),
        Err(SurfaceError::Spacing(0.0))
    );
    let mut bad = pos.clone();
    bad[7].y = f32::NAN;
    assert!(matches!(
        reconstruct(&bad, sim.spacing, &params),
        Err(SurfaceError::NonFiniteParticle { index: 7, .. })
    ));
    for far in [1000.0, 1e30] {
        let far = [Vec3::ZERO, Vec3::splat(far)];
        assert!(matches!(
            reconstruct(&far, 0.005, &params),
            Err(SurfaceError::GridTooLarge { .. })
        ));
    }
}

#[test]
fn parameters_are_checked_and_serialised() {
    let base = SurfaceParams::default();
    assert_eq!(base.validate(), Ok(()));
    let cases = [
        (
            SurfaceParams {
                radius: f32::NAN,
                ..base
            },
            "`radius` is not finite",
        ),
        (
            SurfaceParams {
                radius: 0.02,
                ..base
            },
            "`radius` = 0.02",
        ),
        (
            SurfaceParams {
                radius: 20.0,
                ..base
            },
            "`radius` = 20",
        ),
        (SurfaceParams { cell: 0.0, ..base }, "cell = 0"),
        (SurfaceParams { cell: 2.0, ..base }, "cell = 2"),
        (SurfaceParams { iso: 1.0, ..base }, "`iso` = 1"),
        (SurfaceParams { iso: -0.1, ..base }, "`iso` = -0.1"),
        (
            SurfaceParams {
                iso: f32::INFINITY,
                ..base
            },
            "`iso` is not finite",
        ),
        (
            SurfaceParams {
                anisotropy: AnisotropyParams {
                    isolated: 0.0,
                    ..base.anisotropy
                },
                ..base
            },
            "`anisotropy.isolated` = 0",
        ),
        (
            SurfaceParams {
                anisotropy: AnisotropyParams {
                    min_neighbours: 0,
                    ..base.anisotropy
                },
                ..base
            },
            "`anisotropy.min_neighbours` = 0",
        ),
        (
            SurfaceParams {
                anisotropy: AnisotropyParams {
                    smoothing: f32::NAN,
                    ..base.anisotropy
                },
                ..base
            },
            "`anisotropy.smoothing` is not finite",
        ),
    ];
    for (p, expect) in cases {
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(expect), "{e:?} should mention {expect:?}");
        assert!(reconstruct(&[Vec3::ZERO], 0.01, &p).is_err());
    }
    let text = toml::to_string(&base).unwrap();
    assert_eq!(toml::from_str::<SurfaceParams>(&text).unwrap(), base);
    let partial: SurfaceParams = toml::from_str("iso = 0.6").unwrap();
    assert_eq!(partial, SurfaceParams { iso: 0.6, ..base });
    assert!(toml::from_str::<SurfaceParams>("radus = 3.0").is_err());
    let iso: SurfaceParams = toml::from_str("kernel = \"isotropic\"").unwrap();
    assert_eq!(iso.kernel, SurfaceKernel::Isotropic);
    assert!(toml::from_str::<SurfaceParams>("kernel = \"round\"").is_err());
    // The plateau makes the raw iso value scale with R³.
    assert!((base.plateau() - lattice_plateau(2.5) as f32).abs() < 1e-6);
    assert!(base.raw_iso() > 5.0);
}

/// The block after settling under gravity in a box as wide as it is (its density now varies
/// with depth and its particles have left the lattice). Slow in a debug build:
/// `cargo test --release -p sph-core settled -- --ignored`.
#[test]
#[ignore = "slow: runs the CPU solver for 0.3 s of simulated time"]
fn settled_block_volume_matches_the_fluid() {
    use crate::reference::CpuSolver;
    let dx = 0.005;
    let n = 20.0;
    let g = Vec3::new(0.0, -9.81, 0.0);
    let side = n * dx;
    let scene = Scene {
        name: "settle".into(),
        description: String::new(),
        params: SimParams {
            spacing: dx,
            h: 2.0 * dx,
            stiffness: SimParams::stiffness_for_height(g, side),
            gravity: g,
            box_max: Vec3::new(side, 2.0 * side, side),
            ..SimParams::default()
        },
        blocks: vec![Block {
            min: Vec3::ZERO,
            max: Vec3::splat(side),
            velocity: Vec3::ZERO,
        }],
        spheres: vec![],
        jitter: crate::scene::DEFAULT_JITTER,
        seed: 9,
        obstacles: vec![],
        fluid_meshes: vec![],
    };
    let mut s = CpuSolver::new(&scene).unwrap();
    while s.time() < 0.3 {
        s.run(100);
        s.diagnostics().check_guards(&scene.params, side).unwrap();
    }
    let snap = s.snapshot();
    let sim = scene.params;
    let fluid = snap.pos.len() as f64 * sim.mass() as f64 / sim.rest_density as f64;
    let m = reconstruct(&snap.pos, dx, &SurfaceParams::default()).unwrap();
    assert_closed_sphere_like(&m, "settled block");
    let rho = snap.density.iter().map(|&r| r as f64).sum::<f64>() / snap.density.len() as f64;
    let err = m.volume() / fluid - 1.0;
    println!(
        "settled block of {} particles after {:.3} s ({} steps): mean density {rho:.1}, mesh volume error {:+.2}%",
        snap.pos.len(),
        s.time(),
        s.steps(),
        100.0 * err
    );
    assert!(err.abs() <= 0.05, "settled block volume error {err:+.4}");
}

#[test]
fn built_in_scenes_mesh_closed_at_their_volume() {
    // Quasi-2D (six layers between two walls) and 3-D scenes as they start: one column; a
    // ball above a pool (two surfaces, χ = 4).
    for (name, chi) in [("dam_break", 2), ("drop", 4)] {
        let scene = Scene::builtin(name).unwrap();
        let pos: Vec<Vec3> = scene.particles().unwrap().iter().map(|p| p.pos).collect();
        let sim = scene.params;
        for params in [SurfaceParams::default(), anisotropic()] {
            let kernel = params.kernel;
            let m = reconstruct(&pos, sim.spacing, &params).unwrap();
            if let Err(e) = m.check_closed_manifold() {
                panic!("{name} {kernel:?}: {e}");
            }
            assert!(m.volume() > 0.0);
            let fluid = pos.len() as f64 * sim.mass() as f64 / sim.rest_density as f64;
            let err = m.volume() / fluid - 1.0;
            println!(
                "{name} {kernel:?}: {} particles, {} triangles, χ = {}, volume error {:+.2}%",
                pos.len(),
                m.triangle_count(),
                m.euler_characteristic(),
                100.0 * err
            );
            assert!(
                err.abs() <= 0.05,
                "{name} {kernel:?}: volume error {err:+.4}"
            );
            assert_eq!(m.euler_characteristic(), chi, "{name} {kernel:?}");
            // The isotropic kernel leaves a few corner particles out (8 of the dam break's).
            if kernel == SurfaceKernel::Anisotropic {
                assert_eq!(enclosure(&m, &pos, 0.5 * sim.spacing).outside, 0, "{name}");
            }
        }
    }
}

fn anisotropic() -> SurfaceParams {
    SurfaceParams {
        kernel: SurfaceKernel::Anisotropic,
        ..SurfaceParams::default()
    }
}

/// A tilted sheet one particle thick (jittered) and a lone droplet beside it.
fn sheet_and_droplet(dx: f32) -> Vec<Vec3> {
    let mut rng = Rng(77);
    let (u, v) = (
        Vec3::new(1.0, 0.1, 0.3).normalize(),
        Vec3::new(-0.2, 1.0, 0.15).normalize(),
    );
    let mut pos = Vec::new();
    for i in 0..14 {
        for j in 0..11 {
            let jitter = (rng.vec3() - 0.5) * 0.1 * dx;
            pos.push(Vec3::new(0.02, -0.01, 0.03) + (u * i as f32 + v * j as f32) * dx + jitter);
        }
    }
    pos.push(Vec3::new(0.031, 0.087, 0.052));
    pos
}

#[test]
fn a_sheet_one_particle_thick_and_a_lone_droplet_are_enclosed() {
    let dx = 0.005;
    let pos = sheet_and_droplet(dx);
    let aniso = anisotropic();
    let m = reconstruct(&pos, dx, &aniso).unwrap();
    if let Err(e) = m.check_closed_manifold() {
        panic!("anisotropic: {e}");
    }
    let e = enclosure(&m, &pos, 0.5 * dx);
    assert_eq!(e.outside, 0, "anisotropic: {e:?}");
    // Two bodies: the sheet and the droplet (χ = 2 each).
    assert_eq!(m.euler_characteristic(), 4);
    // The droplet encloses about its own volume; the sheet about its particles'.
    let fluid = pos.len() as f64 * (dx as f64).powi(3);
    let ratio = m.volume() / fluid;
    println!("sheet and droplet: volume {ratio:.3} of N·Δx³");
    assert!((0.7..1.5).contains(&ratio), "volume {ratio:.3} of N·Δx³");
    // The isotropic kernel loses both: this is what the anisotropic one is for.
    let iso = SurfaceParams {
        kernel: SurfaceKernel::Isotropic,
        ..aniso
    };
    let lost = enclosure(&reconstruct(&pos, dx, &iso).unwrap(), &pos, 0.5 * dx);
    assert!(lost.outside > pos.len() / 2, "isotropic: {lost:?}");
}

#[test]
fn a_flat_slab_keeps_flat_faces() {
    // 24 × 20 particles wide, 8 deep; the top face's vertices far from the edges.
    let dx = 0.005;
    let mut rng = Rng(5);
    let mut pos = Vec::new();
    for k in 0..8 {
        for j in 0..20 {
            for i in 0..24 {
                let jitter = (rng.vec3() - 0.5) * 0.2 * dx;
                pos.push(Vec3::new(i as f32, j as f32, k as f32) * dx + jitter);
            }
        }
    }
    let top = pos.iter().map(|p| p.z).fold(f32::MIN, f32::max);
    let mean_top_layer = pos
        .iter()
        .filter(|p| p.z > 6.5 * dx)
        .map(|p| p.z)
        .sum::<f32>()
        / 480.0;
    for kernel in [SurfaceKernel::Isotropic, SurfaceKernel::Anisotropic] {
        let params = SurfaceParams {
            kernel,
            ..SurfaceParams::default()
        };
        let m = reconstruct(&pos, dx, &params).unwrap();
        assert!(m.is_closed_manifold(), "{kernel:?}");
        let margin = 3.0 * params.radius * dx;
        let face: Vec<f32> = m
            .positions
            .iter()
            .zip(&m.normals)
            .filter(|(p, n)| {
                n.z > 0.5
                    && p.x > margin
                    && p.x < 23.0 * dx - margin
                    && p.y > margin
                    && p.y < 19.0 * dx - margin
            })
            .map(|(p, _)| p.z)
            .collect();
        assert!(face.len() > 100, "{kernel:?}: {} face vertices", face.len());
        let mean = face.iter().sum::<f32>() / face.len() as f32;
        let spread = face.iter().map(|z| (z - mean).abs()).fold(0.0f32, f32::max);
        let height = (mean - mean_top_layer) / dx;
        println!(
            "{kernel:?}: top face {height:+.3} Δx above the top layer, flat within ±{:.3} Δx (top particle {:+.3} Δx)",
            spread / dx,
            (top - mean_top_layer) / dx
        );
        // Flat within a fifth of a spacing, about half a spacing above the top layer.
        assert!(
            spread <= 0.2 * dx,
            "{kernel:?}: face spread {:.3} Δx",
            spread / dx
        );
        assert!(
            (0.25..0.75).contains(&height),
            "{kernel:?}: face {height:.3} Δx up"
        );
    }
}

#[test]
fn anisotropic_clouds_stay_closed_and_deterministic() {
    for seed in 1..=3u64 {
        let mut rng = Rng(300 + seed);
        let dx = 0.01;
        // Denser in one corner, spray-like elsewhere.
        let pos: Vec<Vec3> = (0..1500)
            .map(|_| {
                let p = rng.vec3();
                p * p * Vec3::new(0.25, 0.18, 0.2)
            })
            .collect();
        let params = anisotropic();
        let m = reconstruct(&pos, dx, &params).unwrap();
        if let Err(e) = m.check_closed_manifold() {
            panic!("seed {seed}: {e}");
        }
        let e = enclosure(&m, &pos, 0.5 * dx);
        assert_eq!(e.outside, 0, "seed {seed}: {e:?}");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let serial = pool.install(|| reconstruct(&pos, dx, &params).unwrap());
        assert!(serial == m, "seed {seed}: one thread gives another mesh");
    }
}

/// The GPU's fixed-point twins of the anisotropic field (`brick_ellipsoid_field`,
/// `brick_keep`, `add_brick_ellipsoids`) against the f32 reference of `reconstruct`: every
/// point within the rounding of its contributions, the same particles kept (but for points
/// within that rounding of the floor), the balls' amplitudes as close.
#[test]
fn fixed_point_twins_of_the_anisotropic_field_match_the_f32_field() {
    let dx = 0.01;
    let pos = sheet_and_droplet(dx);
    let p = anisotropic();
    let a = &p.anisotropy;
    let radius = p.radius * dx;
    let grid = surface_grid(&pos, dx, &p).unwrap().unwrap();
    let e = ellipsoids(&pos, dx, radius, a);
    let bricks = ActiveBricks::of(&pos, &grid, p.reach() * dx);
    let (to_fixed, floor) = (p.to_fixed(), a.keep * p.raw_iso());
    let from_fixed = 1.0 / to_fixed;
    let mut fixed = brick_ellipsoid_field(&e, &grid, &bricks, to_fixed);
    let mut f32_field = ellipsoid_field(&e, &grid);
    // Each contribution rounds by at most half a unit of the fixed point.
    let most = e.len() as f32 * 0.5 * from_fixed;
    let worst = |fixed: &BrickField, f: &ScalarField| {
        let mut worst = 0.0f32;
        for (i, &v) in fixed.values.iter().enumerate() {
            if let Some(g) = bricks.point(i, &grid) {
                worst = worst.max((v as f32 * from_fixed - f.at(g.x, g.y, g.z)).abs());
            }
        }
        worst
    };
    let w = worst(&fixed, &f32_field);
    assert!(w > 0.0 && w <= most, "worst {w} vs {most}");
    // Every non-zero point lies in an active brick: the bricks' reach covers the ellipsoids.
    let covered: f32 = fixed.values.iter().map(|&v| v as f32 * from_fixed).sum();
    let total: f32 = f32_field.values.iter().sum();
    assert!((covered / total - 1.0).abs() < 1e-4, "{covered} vs {total}");

    let keep = brick_keep(
        &fixed,
        &grid,
        &bricks,
        from_fixed,
        &e,
        floor,
        a.isolated * radius,
    );
    assert_eq!(keep.len(), pos.len());
    let reference = keep_particles(&f32_field, &pos, radius, floor, a);
    let kept: Vec<&Ellipsoid> = keep.iter().filter(|k| k.amplitude > 0.0).collect();
    assert!(!kept.is_empty(), "the sheet and the droplet need balls");
    assert_eq!(kept.len(), reference.len());
    for (k, r) in kept.iter().zip(&reference) {
        assert_eq!(k.centre, r.centre);
        assert_eq!((k.matrix, k.reach), (r.matrix, r.reach));
        assert!((k.amplitude - r.amplitude).abs() <= most, "{k:?} vs {r:?}");
    }
    add_brick_ellipsoids(&mut fixed, &keep, &grid, &bricks, to_fixed);
    add_ellipsoids(&mut f32_field, &reference);
    let w = worst(&fixed, &f32_field);
    assert!(w <= 3.0 * most, "after the keep balls: worst {w} vs {most}");
    assert!(!fixed.overflow);
}
