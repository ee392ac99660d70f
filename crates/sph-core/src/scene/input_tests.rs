//! Scene input that used to be taken silently or reported misleadingly (issue 12, item 7),
//! and the bounds on what a scene makes the program do.

use super::*;
use std::time::{Duration, Instant};

fn parse(text: &str) -> Result<Scene, String> {
    Scene::from_toml(text, Path::new("t.toml")).map_err(|e| e.to_string())
}

const BOX: &str = "name = \"t\"\n[params]\nbox_max = [0.2, 0.2, 0.1]\n";

#[test]
fn vectors_of_other_than_three_numbers_are_refused_naming_the_key() {
    for (text, key, at) in [
        (
            "name = \"t\"\n[params]\ngravity = [0, -9.81, 0, 1]\n",
            "gravity",
            "t.toml:3:",
        ),
        (
            "name = \"t\"\n[params]\nbox_max = [1, 1]\n",
            "box_max",
            "t.toml:3:",
        ),
        (
            "name = \"t\"\n[[block]]\nmin = [0, 0, 0, 0]\nmax = [1, 1, 1]\n",
            "min",
            "t.toml:3:",
        ),
        (
            "name = \"t\"\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nvelocity = [1, 2, 3, 4]\n",
            "velocity",
            "t.toml:5:",
        ),
    ] {
        let e = parse(text).unwrap_err();
        assert!(e.starts_with(at), "{e}");
        assert!(e.contains(&format!("`{key}`")), "{e}");
        assert!(e.contains("expected 3 numbers"), "{e}");
    }
    let s = parse(&format!("{BOX}gravity = [0, -1, 0]\n")).unwrap();
    assert_eq!(s.params.gravity, Vec3::new(0.0, -1.0, 0.0));
}

#[test]
fn a_block_reaching_outside_the_box_is_refused_naming_it() {
    let text = format!(
        "{BOX}[[block]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\n[[block]]\nmin = [0.1, 0, 0]\nmax = [0.3, 0.1, 0.1]\n"
    );
    let e = parse(&text).unwrap().particles().unwrap_err().to_string();
    assert!(
        e.contains("block 1") && e.contains("outside the box"),
        "{e}"
    );
    // On the wall is inside.
    let text = format!("{BOX}[[block]]\nmin = [0, 0, 0]\nmax = [0.2, 0.1, 0.1]\n");
    assert_eq!(
        parse(&text).unwrap().particles().unwrap().len(),
        40 * 20 * 20
    );
}

#[test]
fn overlapping_shapes_and_cut_balls_are_warned_naming_them() {
    for name in BUILTIN_NAMES {
        assert_eq!(
            Scene::builtin(name).unwrap().warnings(),
            Vec::<String>::new()
        );
    }
    let text = format!(
        "{BOX}[[block]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\n[[block]]\nmin = [0.1, 0, 0]\nmax = [0.2, 0.1, 0.1]\n\
         [[block]]\nmin = [0.05, 0, 0]\nmax = [0.15, 0.05, 0.1]\n[[sphere]]\ncenter = [0.1, 0.18, 0.05]\nradius = 0.05\n"
    );
    let w = parse(&text).unwrap().warnings();
    assert_eq!(w.len(), 3, "{w:?}");
    assert!(w[0].starts_with("block 0 and block 2 overlap"), "{w:?}");
    assert!(w[1].starts_with("block 1 and block 2 overlap"), "{w:?}");
    assert!(
        w[2].starts_with("sphere 0") && w[2].contains("outside the box"),
        "{w:?}"
    );
}

#[test]
fn a_path_that_does_not_exist_is_a_missing_file_not_an_unknown_builtin() {
    for arg in ["./x.tml", "x.tml", "no/such/scene", "scene.toml"] {
        let e = Scene::load(arg).unwrap_err();
        assert!(matches!(e, SceneError::Io { .. }), "{arg}: {e}");
        assert!(
            e.to_string()
                .starts_with(&format!("cannot read scene file {arg}:")),
            "{e}"
        );
    }
    let e = Scene::load("dam_brake").unwrap_err().to_string();
    assert!(e.contains("no built-in scene named 'dam_brake'"), "{e}");
}

#[test]
fn a_scene_file_past_the_size_limit_is_refused() {
    let path = std::env::temp_dir().join(format!("sph-big-scene-{}.toml", std::process::id()));
    let mut text = String::from("name = \"big\"\n");
    while text.len() as u64 <= MAX_SCENE_BYTES {
        text.push_str("# padding padding padding padding padding padding padding\n");
    }
    std::fs::write(&path, &text).unwrap();
    let e = Scene::from_file(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(
        e.contains(&format!("limit of {MAX_SCENE_BYTES} bytes")),
        "{e}"
    );
    assert!(e.contains(&format!("is {} bytes", text.len())), "{e}");
}

#[test]
fn a_name_too_long_for_the_headers_is_refused() {
    let mut s = Scene::builtin("dam_break").unwrap();
    s.name = "n".repeat(MAX_NAME_BYTES);
    s.particles().unwrap();
    s.name = "é".repeat(2500);
    let e = s.particles().unwrap_err().to_string();
    assert!(
        e.contains("5000 bytes long") && e.contains("limit of 200"),
        "{e}"
    );
    assert!(e.len() < 500, "the message quotes a cut name: {e}");
}

/// 124 million particles (499³: the box's f32 lattice) are refused from the estimate, at once, and the message counts
/// particles.
#[test]
fn too_many_particles_are_refused_before_building_counting_particles() {
    let text = "name = \"t\"\n[params]\nspacing = 0.002\nh = 0.004\nbox_max = [1, 1, 1]\n\
                [[block]]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n";
    let t = Instant::now();
    let e = parse(text).unwrap().particles().unwrap_err().to_string();
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    assert!(e.contains("about 124251499 particles"), "{e}");
    assert!(e.contains("maximum of 67108864"), "{e}");
}

/// A small block in a box of a billion lattice sites is built from its own sites; refused
/// with a low limit, the count is the block's particles, not the box's sites.
#[test]
fn a_small_block_in_a_huge_box_is_built_from_its_own_sites() {
    let text = "name = \"t\"\n[params]\nspacing = 0.01\nh = 0.02\nbox_max = [10, 10, 10]\n\
                [[block]]\nmin = [5, 5, 5]\nmax = [5.1, 5.1, 5.1]\n";
    let mut s = parse(text).unwrap();
    let t = Instant::now();
    assert_eq!(s.particles().unwrap().len(), 1000);
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    s.params.max_particles = 500;
    let e = s.particles().unwrap_err().to_string();
    assert!(e.contains("about 1000 particles"), "{e}");
}

#[test]
fn the_estimate_is_near_the_count() {
    for name in BUILTIN_NAMES {
        let s = Scene::builtin(name).unwrap();
        let (est, n) = (
            s.estimate_particles() as f64,
            s.particles().unwrap().len() as f64,
        );
        if s.obstacles.is_empty() {
            assert!(
                (est / n - 1.0).abs() < 0.02,
                "{name}: estimate {est}, count {n}"
            );
        } else {
            // Obstacles and containers are not subtracted: the estimate bounds the count
            // (a stirrer's blade takes 6%, a tank's walls cut its block to 60%).
            assert!(
                est >= 0.98 * n && est < 2.0 * n,
                "{name}: estimate {est}, count {n}"
            );
        }
    }
}

#[test]
fn no_particle_names_the_spacing() {
    let mut s = Scene::builtin("drop").unwrap();
    s.blocks.clear();
    s.spheres[0].radius = 1e-4;
    let e = s.particles().unwrap_err().to_string();
    assert!(
        e.contains("no particle") && e.contains("spacing 0.006 m"),
        "{e}"
    );
}
