//! What issue 16 asked of the outputs, end to end: VTU frames and their `.pvd` collection
//! (equal to the PLY frames, meshed back by `sph mesh`), the box, gravity and momentum in
//! summary.json, `sph scenes` with boxes and counts, the spacing `sph mesh` takes for XYZ
//! frames (and says it guessed), and the PNG charts of `sph plot`.

use sph_core::io::{read_particles_file, read_vtu_particles_file};
use sph_core::scene::{Scene, BUILTIN_NAMES};
use std::fs;
use std::path::{Path, PathBuf};

mod common;
use common::{names, ok, sph, summary, text, SHORT};

fn scratch(name: &str) -> PathBuf {
    common::scratch("outputs", name)
}

/// `sph run` with the short CPU setting into `dir`, plus `extra` flags.
fn run(dir: &Path, extra: &[&str]) {
    ok(&sph(&[
        &["run", "--out", dir.to_str().unwrap()],
        &SHORT[..],
        extra,
    ]
    .concat()));
}

#[test]
fn vtu_frames_hold_what_ply_frames_hold_and_a_collection_lists_them() {
    let dir = scratch("vtu");
    let (vtu, ply) = (dir.join("vtu"), dir.join("ply"));
    run(&vtu, &["--format", "vtu"]);
    run(&ply, &[]);
    let mut expected: Vec<String> = (0..=3).map(|k| format!("particles_{k:04}.vtu")).collect();
    expected.insert(0, "particles.pvd".into());
    expected.push("summary.json".into());
    assert_eq!(names(&vtu), expected);
    // The CPU reference is deterministic: the same run, every field equal.
    for k in 0..=3 {
        let a = read_vtu_particles_file(&vtu.join(format!("particles_{k:04}.vtu"))).unwrap();
        let b = read_particles_file(&ply.join(format!("particles_{k:04}.ply"))).unwrap();
        assert_eq!(a.pos, b.pos, "frame {k}");
        assert_eq!(a.vel, b.vel);
        assert_eq!(a.density, b.density);
        assert_eq!(a.pressure, b.pressure);
        assert_eq!(a.id, b.id);
        assert_eq!(a.spacing, b.spacing);
        assert!(
            a.comments.contains(&format!("frame {k}")),
            "{:?}",
            a.comments
        );
    }
    // The collection: each frame with its time, as the frame log has it.
    let s = summary(&vtu);
    let pvd = fs::read_to_string(vtu.join("particles.pvd")).unwrap();
    let sets: Vec<&str> = pvd.lines().filter(|l| l.contains("<DataSet")).collect();
    assert_eq!(sets.len(), 4, "{pvd}");
    for (k, line) in sets.iter().enumerate() {
        let t = s["frame_log"][k]["time_s"].as_f64().unwrap();
        assert!(
            line.contains(&format!("timestep=\"{t:?}\""))
                && line.contains(&format!("file=\"particles_{k:04}.vtu\"")),
            "{line}"
        );
    }
    // `sph mesh` reads them back, with the spacing they carry.
    let out = ok(&sph(&[
        "mesh",
        vtu.join("particles_{}.vtu").to_str().unwrap(),
        vtu.join("mesh_{}.obj").to_str().unwrap(),
    ]));
    assert!(out.contains("4 meshes"), "{out}");
    let one = ok(&sph(&[
        "mesh",
        vtu.join("particles_0003.vtu").to_str().unwrap(),
        dir.join("one.obj").to_str().unwrap(),
    ]));
    assert!(one.contains("(from the file)"), "{one}");
    // A run of another format removes the VTU frames and the collection.
    run(&vtu, &["--format", "xyz"]);
    assert!(!vtu.join("particles.pvd").exists() && !vtu.join("particles_0000.vtu").exists());
}

#[test]
fn the_summary_gives_the_box_gravity_and_each_frames_momentum() {
    let dir = scratch("summary");
    run(&dir, &[]);
    let s = summary(&dir);
    let scene = Scene::builtin("dam_break").unwrap();
    let (lo, hi) = (scene.params.box_min, scene.params.box_max);
    for (key, v) in [("min", lo), ("max", hi)] {
        // serde_json writes an f32 as its shortest decimal: read it back as f32.
        let got: Vec<f32> = (0..3)
            .map(|k| s["box"][key][k].as_f64().unwrap() as f32)
            .collect();
        assert_eq!(got, v.to_array(), "box.{key}");
    }
    assert_eq!(
        s["gravity"][1].as_f64().unwrap() as f32,
        scene.params.gravity.y
    );
    assert_eq!(s["particles"], 1512);
    // Momentum Σ m v of the frame as its file holds it (v^n, f32), in f64.
    let mass = s["mass"].as_f64().unwrap();
    for k in 0..=3 {
        let p = read_particles_file(&dir.join(format!("particles_{k:04}.ply"))).unwrap();
        let vel = p.vel.unwrap();
        let log = &s["frame_log"][k]["momentum"];
        for c in 0..3 {
            let sum: f64 = vel.iter().map(|v| v[c] as f64).sum::<f64>() * mass;
            let got = log[c].as_f64().unwrap();
            assert!(
                (got - sum).abs() <= 1e-6 * (1.0 + sum.abs()),
                "frame {k}[{c}]: {got} vs {sum}"
            );
        }
        if k > 0 {
            // The column falls and runs along x: momentum down and forward.
            assert!(
                log[1].as_f64().unwrap() < 0.0 && log[0].as_f64().unwrap() > 0.0,
                "{log}"
            );
        }
    }
}

#[test]
fn scenes_list_their_particle_counts_and_boxes() {
    let out = ok(&sph(&["scenes"]));
    for (line, name) in out.lines().zip(BUILTIN_NAMES) {
        let scene = Scene::builtin(name).unwrap();
        let n = scene.particles().unwrap().len();
        let hi = scene.params.box_max;
        assert!(line.contains(&format!(" {n} particles")), "{line}");
        assert!(
            line.contains(&format!("– ({}, {}, {}) m", hi.x, hi.y, hi.z)),
            "{line}"
        );
    }
}

#[test]
fn mesh_of_xyz_takes_the_runs_spacing_and_says_when_it_guessed() {
    let dir = scratch("xyz");
    let run_dir = dir.join("run");
    run(&run_dir, &["--format", "xyz"]);
    let frame = run_dir.join("particles_0003.xyz");
    let o = sph(&[
        "mesh",
        frame.to_str().unwrap(),
        dir.join("a.obj").to_str().unwrap(),
    ]);
    let out = ok(&o);
    let spacing = summary(&run_dir)["spacing"].as_f64().unwrap() as f32;
    assert!(
        out.contains(&format!(
            "spacing {spacing} m (from the summary.json beside it)"
        )),
        "{out}"
    );
    assert!(
        !text(&o.stderr).contains("estimated"),
        "{}",
        text(&o.stderr)
    );
    // Away from its summary: a guess, said on stderr with its value, close to the truth.
    let alone = dir.join("alone.xyz");
    fs::copy(&frame, &alone).unwrap();
    let o = sph(&[
        "mesh",
        alone.to_str().unwrap(),
        dir.join("b.obj").to_str().unwrap(),
    ]);
    ok(&o);
    let err = text(&o.stderr);
    let note = err
        .lines()
        .find(|l| l.starts_with("note:") && l.contains("alone.xyz"))
        .unwrap_or_else(|| panic!("no note on stderr: {err}"));
    let guessed: f32 = note
        .split("estimated ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no value in {note}"));
    assert!(
        (guessed / spacing - 1.0).abs() < 0.02,
        "{note} (true spacing {spacing})"
    );
    assert!(note.contains("pass --spacing"), "{note}");
}

/// Width, height and the variance of the luminance of a PNG's pixels.
fn png_stats(path: &Path) -> (u32, u32, f64) {
    let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = &buf[..info.buffer_size()];
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let lum: Vec<f64> = px
        .chunks_exact(3)
        .map(|c| (c[0] as f64 + c[1] as f64 + c[2] as f64) / 3.0)
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    (info.width, info.height, var)
}

#[test]
fn plot_draws_the_front_the_pressure_and_the_energy() {
    let dir = scratch("plot");
    let run_dir = dir.join("run");
    run(&run_dir, &[]);
    let out = ok(&sph(&[
        "plot",
        run_dir.to_str().unwrap(),
        "--size",
        "640x400",
    ]));
    for name in ["plot_front.png", "plot_pressure.png", "plot_energy.png"] {
        assert!(out.contains(name), "{out}");
        let (w, h, var) = png_stats(&run_dir.join(name));
        assert_eq!((w, h), (640, 400), "{name}");
        // A white page with axes, text and lines: well above a blank's 0.
        assert!(var > 200.0, "{name}: luminance variance {var}");
    }
    // The charts differ: each draws its own data.
    let front = fs::read(run_dir.join("plot_front.png")).unwrap();
    assert_ne!(front, fs::read(run_dir.join("plot_energy.png")).unwrap());
    // XYZ frames hold no pressure: the two others, and a note; a folder without a run fails.
    let xyz = dir.join("xyz");
    run(&xyz, &["--format", "xyz"]);
    let plots = dir.join("plots");
    fs::create_dir_all(&plots).unwrap();
    let o = sph(&[
        "plot",
        xyz.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    ok(&o);
    assert_eq!(names(&plots), ["plot_energy.png", "plot_front.png"]);
    assert!(
        text(&o.stderr).contains("no pressure plot"),
        "{}",
        text(&o.stderr)
    );
    let o = sph(&["plot", plots.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("summary.json"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn a_run_with_mesh_obstacles_writes_them_and_the_force_on_each_per_frame() {
    let dir = scratch("obstacle");
    let out = dir.join("out");
    ok(&sph(&[
        "run",
        "dam_break_obstacle",
        "--backend",
        "cpu",
        "--particles",
        "3000",
        "--frames",
        "5",
        "--fps",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]));
    // The box of SPHERIC benchmark 2, once, in scene coordinates.
    let boundary = sph_core::io::read_obj_file(&out.join("boundary.obj")).unwrap();
    assert_eq!((boundary.positions.len(), boundary.indices.len()), (8, 12));
    let volume = boundary.volume();
    assert!(
        (volume / (0.161 * 0.403 * 0.161) - 1.0).abs() < 0.01,
        "{volume}"
    );
    let s = summary(&out);
    let o = &s["obstacles"][0];
    assert_eq!(o["fluid"], "outside", "{s:#}");
    assert!(o["mesh"].as_str().unwrap().ends_with(".obj"), "{o}");
    assert!(o["boundary_particles"].as_u64().unwrap() > 50, "{o}");
    assert!(s["obstacle_guard_corrections"].is_u64(), "{s:#}");
    // The column stands at the far end and runs toward the box (−x): nothing touches it at
    // first, then the surge pushes it along −x, hundreds of newtons at this resolution.
    let log = s["frame_log"].as_array().unwrap();
    let fx = |k: usize| log[k]["obstacle_forces"][0]["total_n"][0].as_f64().unwrap();
    assert_eq!(fx(0), 0.0);
    assert!(fx(2).abs() < 1.0, "{}", fx(2));
    assert!(fx(5) < -50.0, "{}", fx(5));
    let p = &log[5]["obstacle_forces"][0];
    let sum = p["pressure_n"][0].as_f64().unwrap() + p["friction_n"][0].as_f64().unwrap();
    assert!((sum - fx(5)).abs() < 1e-9 * fx(5).abs(), "{p}");
    // The GPU's boundary stages (lavapipe here) give the CPU's run: the same boundary
    // particles, the same forces bit for bit until the keep-out guard first corrects a
    // particle (its closest-point search differs from parry3d's in the last bits), within
    // rounding after.
    let gpu_out = dir.join("gpu");
    ok(&sph(&[
        "run",
        "dam_break_obstacle",
        "--backend",
        "gpu",
        "--particles",
        "3000",
        "--frames",
        "5",
        "--fps",
        "10",
        "--out",
        gpu_out.to_str().unwrap(),
    ]));
    let g = summary(&gpu_out);
    assert_eq!(g["backend"], "gpu", "{g:#}");
    assert_eq!(
        g["obstacles"][0]["boundary_particles"], o["boundary_particles"],
        "{g:#}"
    );
    let glog = g["frame_log"].as_array().unwrap();
    for k in 0..=5 {
        let (c, gf) = (
            &log[k]["obstacle_forces"][0],
            &glog[k]["obstacle_forces"][0],
        );
        for part in ["pressure_n", "friction_n"] {
            for axis in 0..3 {
                let (a, b) = (
                    c[part][axis].as_f64().unwrap(),
                    gf[part][axis].as_f64().unwrap(),
                );
                assert!(
                    (a - b).abs() <= 1e-5 * fx(5).abs(),
                    "frame {k} {part}[{axis}]: cpu {a}, gpu {b}"
                );
            }
        }
    }
    assert_eq!(glog[2]["obstacle_forces"], log[2]["obstacle_forces"]);
    // A later run in the folder without obstacles leaves no boundary.obj of the earlier one.
    ok(&sph(&[
        "run",
        "dam_break",
        "--backend",
        "cpu",
        "--particles",
        "500",
        "--frames",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(!out.join("boundary.obj").exists());
    assert!(summary(&out).get("obstacles").is_none());
}

#[test]
fn a_dfsph_run_with_mesh_obstacles_reports_their_forces_and_the_gpu_says_it_cannot_yet() {
    let dir = scratch("obstacle_dfsph");
    let out = dir.join("out");
    let args = |backend: &'static str, out: &Path| -> Vec<String> {
        [
            "run",
            "dam_break_obstacle",
            "--solver",
            "dfsph",
            "--backend",
            backend,
            "--particles",
            "3000",
            "--frames",
            "5",
            "--fps",
            "10",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_str().unwrap().to_string()])
        .collect()
    };
    let cpu: Vec<String> = args("cpu", &out);
    ok(&sph(&cpu.iter().map(String::as_str).collect::<Vec<_>>()));
    assert!(out.join("boundary.obj").exists());
    let s = summary(&out);
    assert_eq!(s["solver"], "dfsph", "{s:#}");
    let o = &s["obstacles"][0];
    assert!(o["boundary_particles"].as_u64().unwrap() > 50, "{o}");
    assert!(s["obstacle_guard_corrections"].is_u64(), "{s:#}");
    // The surge reaches the box between 0.4 and 0.5 s under DFSPH too, pushing it along −x.
    let log = s["frame_log"].as_array().unwrap();
    let fx = |k: usize| log[k]["obstacle_forces"][0]["total_n"][0].as_f64().unwrap();
    assert_eq!(fx(0), 0.0);
    assert!(fx(2).abs() < 1.0, "{}", fx(2));
    assert!(fx(5) < -20.0, "{}", fx(5));
    // The GPU DFSPH has no boundary stages yet: asked for by name it refuses, naming why,
    // and writes nothing.
    let gpu_out = dir.join("gpu");
    let gpu: Vec<String> = args("gpu", &gpu_out);
    let o = sph(&gpu.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains("obstacle"), "{err}");
    assert!(!gpu_out.join("summary.json").exists());
}
