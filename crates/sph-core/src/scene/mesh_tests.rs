//! Scenes with meshes: files relative to the scene, errors with the file and line, the
//! lattice kept out of obstacles and inside containers, fluid meshes filled.

use super::meshes::builtin_mesh_bytes;
use super::*;
use crate::geometry::{MeshQuery, Motion, TriMesh};
use glam::Vec3;

fn obj_text(m: &TriMesh) -> String {
    let mut s = String::new();
    for v in &m.vertices {
        s += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for t in &m.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-scene-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    dir
}

const POOL: &str = "name = \"pool\"\njitter = 0.0\n[params]\nspacing = 0.01\nh = 0.02\nbox_max = [0.3, 0.2, 0.25]\n[[block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.3, 0.15, 0.25]\n";

#[test]
fn an_obstacle_file_relative_to_the_scene_empties_its_inside() {
    let dir = scratch("obstacle");
    // A unit cube, scaled to 0.08 × 0.06 × 0.1, turned 30° about y, moved into the pool.
    let unit = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    std::fs::write(dir.join("meshes/cube.obj"), obj_text(&unit)).unwrap();
    let text = format!(
        "{POOL}\n[[obstacle]]\nmesh = \"meshes/cube.obj\"\nscale = [0.08, 0.06, 0.1]\nrotate = [0, 30, 0]\ntranslate = [0.1, 0.03, 0.08]\n"
    );
    let path = dir.join("pool.toml");
    std::fs::write(&path, &text).unwrap();
    let s = Scene::from_file(&path).unwrap();
    let g = s.geometry().unwrap();
    let (placed, side) = &g.obstacles[0];
    assert_eq!(*side, FluidSide::Outside);
    assert!((placed.mesh.signed_volume() - 0.08 * 0.06 * 0.1).abs() < 1e-8);
    let p = s.particles().unwrap();
    let q = MeshQuery::new(&placed.mesh).unwrap();
    let clearance = CLEARANCE_SPACINGS * s.params.spacing;
    assert!(p.iter().all(|x| !q.contains(x.pos)), "a particle inside");
    assert!(p.iter().all(|x| q.closest(x.pos).distance >= clearance));
    // The block's sites less those within the obstacle and its clearance: about V/Δx³ fewer.
    let mut plain = s.clone();
    plain.obstacles.clear();
    let removed = plain.particles().unwrap().len() - p.len();
    let expected = 0.08 * 0.06 * 0.1 / 1e-6;
    assert!(
        removed as f64 > expected && (removed as f64) < 1.8 * expected,
        "{removed} removed, the box holds {expected}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_container_keeps_the_fluid_inside() {
    let cyl = TriMesh::cylinder(Vec3::new(0.15, 0.0, 0.125), 0.1, 0.19, 48);
    let mut s = Scene::from_toml(POOL, Path::new("pool.toml")).unwrap();
    s.obstacles.push(Obstacle::from_mesh(
        "cylinder",
        cyl.clone(),
        FluidSide::Inside,
    ));
    let p = s.particles().unwrap();
    let q = MeshQuery::new(&cyl).unwrap();
    assert!(p.iter().all(|x| q.contains(x.pos)));
    // π r² × 0.15 m of water, less the clearance ring and floor gap.
    let full = std::f64::consts::PI * 0.01 * 0.15 / 1e-6;
    let n = p.len() as f64;
    assert!(n < full && n > 0.8 * full, "{n} of {full}");
}

#[test]
fn a_fluid_mesh_is_filled_and_one_too_small_is_refused() {
    let mut s = Scene::from_toml(POOL, Path::new("pool.toml")).unwrap();
    s.blocks.clear();
    let ball_like = TriMesh::cylinder(Vec3::new(0.12, 0.02, 0.1), 0.05, 0.1, 40);
    let mut f = FluidMesh::from_mesh("drum", ball_like.clone());
    f.velocity = Vec3::new(0.0, -0.5, 0.0);
    s.fluid_meshes.push(f);
    let p = s.particles().unwrap();
    let expected = ball_like.signed_volume() / 1e-6;
    assert!(
        (p.len() as f64 / expected - 1.0).abs() < 0.08,
        "{} for {expected}",
        p.len()
    );
    assert!(p.iter().all(|x| x.vel == Vec3::new(0.0, -0.5, 0.0)));
    assert!((s.estimate_particles() as f64 / p.len() as f64 - 1.0).abs() < 0.1);
    assert!((s.fluid_height() - 0.12).abs() < 1e-6);
    // Thinner than 2 spacings: refused by the checks.
    let speck = TriMesh::cuboid(Vec3::splat(0.101), Vec3::splat(0.1195));
    s.fluid_meshes = vec![FluidMesh::from_mesh("speck", speck)];
    let e = s.particles().unwrap_err().to_string();
    assert!(e.contains("fluid_mesh 0 (`speck`): too thin"), "{e}");
    // Thick enough (a cube of 2 spacings always holds a site), but outside the box.
    let away = TriMesh::cuboid(Vec3::splat(0.5), Vec3::splat(0.6));
    s.fluid_meshes = vec![FluidMesh::from_mesh("away", away)];
    let e = s.particles().unwrap_err().to_string();
    assert!(e.contains("holds no lattice site"), "{e}");
}

#[test]
fn mesh_errors_name_the_scene_file_and_line() {
    let dir = scratch("errors");
    let mut open = TriMesh::cuboid(Vec3::splat(0.05), Vec3::splat(0.12));
    open.triangles.remove(4);
    std::fs::write(dir.join("open.obj"), obj_text(&open)).unwrap();
    let text = format!("{POOL}\n[[obstacle]]\nmesh = \"open.obj\"\n");
    let line = text.lines().position(|l| l == "[[obstacle]]").unwrap() + 1;
    let path = dir.join("s.toml");
    std::fs::write(&path, &text).unwrap();
    let e = Scene::from_file(&path).unwrap().particles().unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!(
            "{}:{line}: obstacle 0 (`open.obj`): not closed",
            path.display()
        )),
        "{msg}"
    );
    let text = format!("{POOL}\n[[obstacle]]\nmesh = \"missing.stl\"\n");
    std::fs::write(&path, &text).unwrap();
    let msg = Scene::from_file(&path)
        .unwrap()
        .particles()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("missing.stl") && msg.contains(&format!(":{line}:")),
        "{msg}"
    );
    let text = format!("{POOL}\n[[obstacle]]\nmesh = \"cube.fbx\"\n");
    std::fs::write(&path, &text).unwrap();
    let msg = Scene::from_file(&path)
        .unwrap()
        .particles()
        .unwrap_err()
        .to_string();
    assert!(msg.contains("unknown mesh format `fbx`"), "{msg}");
    let text = format!("{POOL}\n[[obstacle]]\nmesh = \"open.obj\"\nfluid = \"sideways\"\n");
    let e = Scene::from_toml(&text, &path).unwrap_err().to_string();
    assert!(e.contains("sideways"), "{e}");
    // An obstacle over all the fluid leaves no particle.
    let mut s = Scene::from_toml(POOL, &path).unwrap();
    s.obstacles.push(Obstacle::from_mesh(
        "lid",
        TriMesh::cuboid(Vec3::splat(-0.1), Vec3::splat(0.5)),
        FluidSide::Outside,
    ));
    let e = s.particles().unwrap_err().to_string();
    assert!(e.contains("no particle"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_copy_of_a_builtin_scene_finds_its_embedded_mesh() {
    let dir = scratch("copy");
    let path = dir.join("my_obstacle.toml");
    std::fs::write(&path, Scene::builtin_toml("dam_break_obstacle").unwrap()).unwrap();
    let copy = Scene::from_file(&path).unwrap();
    assert_eq!(copy, Scene::builtin("dam_break_obstacle").unwrap());
    let g = copy.geometry().unwrap();
    // The SPHERIC box, 0.161 × 0.161 × 0.403 m, placed at x = 0.6635 m.
    let (lo, hi) = g.obstacles[0].0.query.bounds();
    assert!((lo - Vec3::new(0.6635, 0.0, 0.2985)).length() < 1e-6);
    assert!((hi - lo - Vec3::new(0.161, 0.161, 0.403)).length() < 1e-6);
    // A file of that name beside the scene takes precedence.
    let other = TriMesh::cuboid(Vec3::ZERO, Vec3::new(0.2, 0.1, 0.3));
    std::fs::write(dir.join("meshes/spheric_box.obj"), obj_text(&other)).unwrap();
    let g = Scene::from_file(&path).unwrap().geometry().unwrap();
    let (lo, hi) = g.obstacles[0].0.query.bounds();
    assert!((hi - lo - Vec3::new(0.2, 0.1, 0.3)).length() < 1e-6);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_motion_table_is_read_checked_and_written_back() {
    let dir = scratch("motion");
    let plate = TriMesh::cuboid(Vec3::ZERO, Vec3::new(0.03, 0.18, 0.25));
    std::fs::write(dir.join("meshes/plate.obj"), obj_text(&plate)).unwrap();
    let with = |motion: &str| {
        format!(
            "{POOL}\n[[obstacle]]\nmesh = \"meshes/plate.obj\"\ntranslate = [0.05, 0.0, 0.0]\n[obstacle.motion]\n{motion}"
        )
    };
    let path = dir.join("paddle.toml");
    let text = with("kind = \"sine\"\naxis = [2.0, 0.0, 0.0]\namplitude = 0.03\nperiod = 0.8\n");
    std::fs::write(&path, &text).unwrap();
    let s = Scene::from_file(&path).unwrap();
    let sine = Motion::Sine {
        axis: Vec3::new(2.0, 0.0, 0.0),
        amplitude: 0.03,
        period: 0.8,
    };
    assert_eq!(s.obstacles[0].motion, Some(sine));
    let g = s.geometry().unwrap();
    assert_eq!(g.obstacles[0].0.motion, Some(sine));
    assert!(g.any_moving());
    // Written back, read again: the same scene (motion included).
    let back = Scene::from_toml(&s.to_toml(), &path).unwrap();
    assert_eq!(back, s);
    assert!(s.to_toml().contains("kind = \"sine\""), "{}", s.to_toml());
    // Inside the box for a long run: the plate swings over x = 0.02 .. 0.11 of 0.3.
    s.check_motions(&g, 100.0).unwrap();
    // Bad values: named with the table's file, line and what is wrong.
    for (motion, word) in [
        (
            "kind = \"sine\"\naxis = [1.0, 0.0, 0.0]\namplitude = 0.03\nperiod = -1.0\n",
            "period = -1 s",
        ),
        (
            "kind = \"sine\"\naxis = [0.0, 0.0, 0.0]\namplitude = 0.03\nperiod = 1.0\n",
            "must not be zero",
        ),
        (
            "kind = \"rotation\"\naxis = [0.0, 1.0, 0.0]\ncenter = [0.1, 0.0, 0.1]\nrate = nan\n",
            "rate = NaN",
        ),
    ] {
        let s = Scene::from_toml(&with(motion), &path).unwrap();
        let e = s.particles().unwrap_err().to_string();
        assert!(
            e.contains("obstacle 0 (`meshes/plate.obj`): motion") && e.contains(word),
            "{e}"
        );
    }
    // Parse errors: an unknown kind, a stray key, a missing one.
    for (motion, word) in [
        ("kind = \"wobble\"\n", "wobble"),
        (
            "kind = \"velocity\"\nvelocity = [0.1, 0.0, 0.0]\nperiod = 1.0\n",
            "period",
        ),
        (
            "kind = \"rotation\"\naxis = [0.0, 1.0, 0.0]\nrate = 10.0\n",
            "center",
        ),
    ] {
        let e = Scene::from_toml(&with(motion), &path)
            .unwrap_err()
            .to_string();
        assert!(e.contains(word), "{e}");
    }
    // A constant velocity carries the plate through the far wall within 10 s, not 1 s.
    let s = Scene::from_toml(
        &with("kind = \"velocity\"\nvelocity = [0.1, 0.0, 0.0]\n"),
        &path,
    )
    .unwrap();
    let g = s.geometry().unwrap();
    s.check_motions(&g, 1.0).unwrap();
    let e = s.check_motions(&g, 10.0).unwrap_err().to_string();
    assert!(
        e.contains(
            "obstacle 0 (`meshes/plate.obj`): its motion (velocity) carries it out of the box"
        ),
        "{e}"
    );
    // A turn about a vertical axis through the plate's far edge sweeps it past x = 0 within
    // half a turn, not within a tenth of one.
    let s = Scene::from_toml(
        &with(
            "kind = \"rotation\"\naxis = [0.0, 1.0, 0.0]\ncenter = [0.08, 0.0, 0.0]\nrate = 90.0\n",
        ),
        &path,
    )
    .unwrap();
    let g = s.geometry().unwrap();
    s.check_motions(&g, 0.1).unwrap();
    assert!(s.check_motions(&g, 2.0).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The meshes of the built-in scenes that code makes (`scenes/meshes/`), and how: a file is
/// checked against its maker here, and `SPH_WRITE_SCENE_MESHES=1 cargo test -p sph-core
/// shipped_meshes` writes them again.
fn generated_meshes() -> [(&'static str, &'static str, TriMesh); 3] {
    [
        (
            "unit_cube.obj",
            "a unit cube, lower corner at the origin (TriMesh::cuboid); scenes scale it into paddles",
            TriMesh::cuboid(Vec3::ZERO, Vec3::ONE),
        ),
        (
            "cylinder.obj",
            "a closed cylinder about the y axis, radius 1, height 1, base centre at the origin, 64 sides (TriMesh::cylinder)",
            TriMesh::cylinder(Vec3::ZERO, 1.0, 1.0, 64),
        ),
        (
            "torus.obj",
            "a torus about the y axis through the origin, radii 1 and 0.375, 64 × 24 segments (TriMesh::torus)",
            TriMesh::torus(Vec3::ZERO, 1.0, 0.375, 64, 24),
        ),
    ]
}

#[test]
fn shipped_meshes_are_the_ones_the_code_makes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/meshes");
    if std::env::var_os("SPH_WRITE_SCENE_MESHES").is_some() {
        for (name, what, mesh) in generated_meshes() {
            let comment = format!(
                "{what}; made by sph-core's test shipped_meshes_are_the_ones_the_code_makes, free to use"
            );
            crate::io::write_obj_file(&dir.join(name), &mesh.to_mesh(), &[&comment]).unwrap();
        }
    }
    for (name, _, mesh) in generated_meshes() {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert!(
            builtin_mesh_bytes(&format!("meshes/{name}")) == Some(&bytes[..]),
            "{name}: the embedded copy differs from the file (rebuild)"
        );
        let read =
            crate::geometry::load_mesh_bytes(crate::geometry::MeshFormat::Obj, &bytes).unwrap();
        assert_eq!(read, crate::geometry::load::weld(&mesh), "{name}");
        crate::geometry::check_mesh(&read).unwrap();
    }
}
