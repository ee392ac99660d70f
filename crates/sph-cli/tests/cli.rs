//! The `sph` binary end to end: listing scenes, a short run and what it writes, bad input,
//! unwritable and half-failing output, the benchmark's JSON.

use serde_json::Value;
use sph_core::io::read_particles_file;
use sph_core::scene::{Scene, BUILTIN_NAMES};
use std::fs;
use std::path::{Path, PathBuf};

mod common;
use common::{names, sph, summary, text, SHORT};

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

#[test]
fn scenes_lists_every_builtin_with_its_description() {
    let o = sph(&["scenes"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), BUILTIN_NAMES.len(), "{out}");
    for (line, name) in lines.iter().zip(BUILTIN_NAMES) {
        let description = Scene::builtin(name).unwrap().description;
        assert!(line.starts_with(name), "{line}");
        assert!(line.ends_with(&description), "{line}");
    }
}

#[test]
fn scenes_show_prints_a_scene_file_that_runs_as_the_builtin() {
    let dir = scratch("show");
    for name in BUILTIN_NAMES {
        let o = sph(&["scenes", "--show", name]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let file = dir.join(format!("my_{name}.toml"));
        fs::write(&file, &o.stdout).unwrap();
        let shown = Scene::from_file(&file).unwrap();
        assert_eq!(shown, Scene::builtin(name).unwrap(), "{name}");
    }
    // The file runs the same scene as the name: the same particles, frame for frame.
    let file = dir.join("my_still_water.toml");
    let (by_name, by_file) = (dir.join("by_name"), dir.join("by_file"));
    for (scene, out) in [
        ("still_water", &by_name),
        (file.to_str().unwrap(), &by_file),
    ] {
        let o = sph(&[&["run", scene, "--out", out.to_str().unwrap()], &SHORT[..]].concat());
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    for k in 0..=3 {
        let frame = format!("particles_{k:04}.ply");
        assert_eq!(
            fs::read(by_file.join(&frame)).unwrap(),
            fs::read(by_name.join(&frame)).unwrap(),
            "{frame}"
        );
    }
    assert_eq!(summary(&by_file)["scene"], "still_water");
    let o = sph(&["scenes", "--show", "no_such_scene"]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("dam_break"), "{}", text(&o.stderr));
}

#[test]
fn a_short_run_writes_every_frame_and_a_summary() {
    let dir = scratch("short-run");
    let out = dir.join("out");
    let o = sph(&[&["run", "--out", out.to_str().unwrap()], &SHORT[..]].concat());
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("1512 particles"),
        "{}",
        text(&o.stdout)
    );
    let mut expected: Vec<String> = (0..=3).map(|k| format!("particles_{k:04}.ply")).collect();
    expected.push("summary.json".into());
    assert_eq!(names(&out), expected, "no temporary or probe file is left");

    let s = summary(&out);
    for key in [
        "scene",
        "backend",
        "adapter",
        "particles",
        "h",
        "spacing",
        "mass",
        "rest_density",
        "dt",
        "steps",
        "frames",
        "wall_s",
        "psps",
        "formulation",
        "diagnostics",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks `{key}`: {s}");
    }
    assert_eq!(s["scene"], "dam_break");
    assert_eq!(s["backend"], "cpu");
    assert_eq!(s["formulation"], "consistent");
    assert!(s["adapter"].as_str().unwrap().contains("thread"));
    assert_eq!(s["frames"], 3);
    let n = s["particles"].as_u64().unwrap() as usize;
    let dt = s["dt"].as_f64().unwrap();
    let per_frame = s["steps_per_frame"].as_u64().unwrap();
    assert_eq!(s["steps"].as_u64().unwrap(), 3 * per_frame);
    assert!(
        (per_frame as f64 * dt - 1.0 / 200.0).abs() <= 0.5 * dt,
        "{s}"
    );
    assert!(s["wall_s"].as_f64().unwrap() > 0.0 && s["psps"].as_f64().unwrap() > 0.0);
    assert_eq!(s["diagnostics"]["particles"].as_u64().unwrap() as usize, n);
    assert_eq!(s["diagnostics"]["outside_box"], 0);
    assert_eq!(s["diagnostics"]["non_finite"], 0);
    let log = s["frame_log"].as_array().unwrap();
    assert_eq!(log.len(), 4, "one record per particle file");
    for (k, r) in log.iter().enumerate() {
        assert_eq!(r["frame"].as_u64().unwrap() as usize, k);
        let t = r["time_s"].as_f64().unwrap();
        assert!((t - k as f64 * per_frame as f64 * dt).abs() < 1e-9, "{r}");
        // The column is 0.1 m wide and 0.2 m high.
        let (x, y) = (
            r["front_x"].as_f64().unwrap(),
            r["height"].as_f64().unwrap(),
        );
        assert!(x > 0.09 && x < 0.12 && y > 0.18 && y < 0.21, "{r}");
    }

    // Frame 0 is the scene's initial state; every frame holds every particle once.
    let scene = Scene::builtin("dam_break").unwrap().with_particles(1500);
    let initial = scene.particles().unwrap();
    assert_eq!(initial.len(), n);
    let (lo, hi) = (scene.params.box_min, scene.params.box_max);
    let mut previous = Vec::new();
    for k in 0..=3 {
        let p = read_particles_file(&out.join(format!("particles_{k:04}.ply"))).unwrap();
        assert_eq!(p.len(), n, "frame {k}");
        let (vel, density, pressure, id) = (
            p.vel.unwrap(),
            p.density.unwrap(),
            p.pressure.unwrap(),
            p.id.unwrap(),
        );
        assert_eq!(id, (0..n as u32).collect::<Vec<_>>(), "frame {k}: ids");
        for i in 0..n {
            assert!(
                p.pos[i].is_finite() && vel[i].is_finite(),
                "frame {k} particle {i}"
            );
            assert!(p.pos[i].cmpge(lo).all() && p.pos[i].cmple(hi).all());
            assert!(density[i].is_finite() && density[i] > 0.0);
            assert!(pressure[i].is_finite() && pressure[i] >= 0.0);
        }
        if k == 0 {
            for (q, x) in initial.iter().zip(&p.pos) {
                assert_eq!(q.pos, *x);
            }
        } else {
            assert_ne!(
                p.pos,
                previous,
                "frame {k} is a later state than frame {}",
                k - 1
            );
        }
        previous = p.pos;
    }
}

#[test]
fn formulation_is_applied_and_recorded() {
    let dir = scratch("formulation");
    let o = sph(&[
        "run",
        "still_water",
        "--particles",
        "1000",
        "--frames",
        "1",
        "--fps",
        "500",
        "--formulation",
        "classic",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = summary(&dir);
    assert_eq!(s["formulation"], "classic");
    let mut scene = Scene::builtin("still_water").unwrap().with_particles(1000);
    scene.params.formulation = sph_core::Formulation::Classic;
    let mass = scene.params.mass() as f64;
    assert!(
        (s["mass"].as_f64().unwrap() - mass).abs() <= 1e-6 * mass,
        "{s}"
    );
    let o = sph(&["run", "--formulation", "fancy"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("consistent"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn a_malformed_scene_file_names_file_line_and_column() {
    let dir = scratch("bad-toml");
    let file = dir.join("bad.toml");
    fs::write(
        &file,
        "name = \"bad\"\n[params]\nspacing = 0.01\nsmoothing = 2\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = sph(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains(&format!("{}:4:1:", file.display())), "{e}");
    assert!(e.contains("smoothing"), "{e}");
    assert!(!out.exists(), "nothing is created for a bad scene");
    let o = sph(&["run", "no_such_scene"]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("dam_break"), "{}", text(&o.stderr));
}

#[test]
fn a_dt_past_the_stability_limit_is_refused_and_earlier_output_stays() {
    let dir = scratch("dt");
    let d = dir.to_str().unwrap();
    let o = sph(&["run", "--particles", "1500", "--frames", "0", "--out", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let frame0 = fs::read(dir.join("particles_0000.ply")).unwrap();
    let summary0 = fs::read(dir.join("summary.json")).unwrap();

    let o = sph(&[&["run", "--dt", "1", "--out", d], &SHORT[..]].concat());
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("--dt 1") && e.contains("dt = 1e0 s"), "{e}");
    assert!(e.contains("stability limit"), "{e}");
    let o = sph(&[&["run", "--fps", "0", "--out", d], &SHORT[..4]].concat());
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("--fps"), "{}", text(&o.stderr));

    assert_eq!(fs::read(dir.join("particles_0000.ply")).unwrap(), frame0);
    assert_eq!(fs::read(dir.join("summary.json")).unwrap(), summary0);
    assert_eq!(names(&dir), ["particles_0000.ply", "summary.json"]);
}

#[test]
fn an_unwritable_output_folder_is_refused_before_simulating() {
    let dir = scratch("unwritable");
    let blocker = dir.join("a_file");
    fs::write(&blocker, b"not a folder").unwrap();
    let out = blocker.join("out");
    // A million frames would take hours: the refusal must come first.
    let o = sph(&["run", "--frames", "1000000", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("cannot create output folder") && e.contains(&*out.to_string_lossy()),
        "{e}"
    );
    assert!(
        !text(&o.stdout).contains("steps per frame"),
        "{}",
        text(&o.stdout)
    );
    assert_eq!(fs::read(&blocker).unwrap(), b"not a folder");
}

#[test]
fn a_run_failing_midway_leaves_its_own_frames_and_no_temporary() {
    let dir = scratch("midway");
    let d = dir.to_str().unwrap();
    let o = sph(&[
        &["run", "--out", d],
        &SHORT[..4],
        &["--frames", "5", "--fps", "200"],
    ]
    .concat());
    assert!(o.status.success(), "{}", text(&o.stderr));
    fs::remove_file(dir.join("particles_0002.ply")).unwrap();
    // A folder where frame 2 goes: renaming the finished file onto it fails.
    fs::create_dir(dir.join("particles_0002.ply")).unwrap();
    fs::write(dir.join("particles_0002.ply").join("keep"), b"x").unwrap();
    let o = sph(&[&["run", "--out", d], &SHORT[..]].concat());
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("particles_0002.ply"), "{e}");
    // The earlier run's files went when this run started (its frames 3 to 5, and its
    // summary, which would stand beside this run's frames); the folder in the way is no file
    // of a run and stays.
    assert_eq!(
        names(&dir),
        [
            "particles_0000.ply",
            "particles_0001.ply",
            "particles_0002.ply",
        ]
    );
    assert!(dir.join("particles_0002.ply").join("keep").exists());
}

#[test]
fn bench_json_is_one_parseable_line_with_the_fields() {
    let o = sph(&[
        "bench",
        "--backend",
        "cpu",
        "--particles",
        "2000",
        "--steps",
        "5",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert_eq!(out.lines().count(), 1, "{out}");
    let j: Value = serde_json::from_str(&out).unwrap();
    for key in [
        "backend",
        "adapter",
        "particles",
        "steps",
        "ms_per_step",
        "psps",
        "mean_neighbours",
        "passes",
    ] {
        assert!(j.get(key).is_some(), "bench JSON lacks `{key}`: {j}");
    }
    assert_eq!(j["backend"], "cpu");
    assert_eq!(j["steps"], 5);
    let n = j["particles"].as_f64().unwrap();
    assert!((n / 2000.0 - 1.0).abs() < 0.2, "{j}");
    let ms = j["ms_per_step"].as_f64().unwrap();
    assert!(ms > 0.0);
    let psps = j["psps"].as_f64().unwrap();
    assert!((psps - n * 1e3 / ms).abs() < 1e-6 * psps, "{j}");
    assert!(j["mean_neighbours"].as_f64().unwrap() > 5.0);
    let passes = j["passes"].as_object().unwrap();
    let keys: Vec<&str> = passes.keys().map(String::as_str).collect();
    for pass in ["integrate", "hash", "sort", "reorder", "density", "forces"] {
        assert!(keys.contains(&pass), "{j}");
    }
    let sum: f64 = passes.values().map(|v| v.as_f64().unwrap()).sum();
    assert!(
        sum > 0.0 && sum <= ms * 1.01,
        "passes {sum} ms vs {ms} ms per step"
    );

    let o = sph(&["bench", "--particles", "2000", "--steps", "2"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    for word in ["ms/step", "forces", "particle·steps/s", "mean neighbours"] {
        assert!(table.contains(word), "{table}");
    }
}

#[test]
fn ctrl_c_stops_at_a_frame_boundary_with_a_summary_and_no_temporary() {
    let dir = scratch("interrupt");
    let d = dir.to_str().unwrap();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sph"))
        .args([
            "run",
            "--backend",
            "cpu",
            "--particles",
            "1500",
            "--frames",
            "100000",
            "--fps",
            "200",
            "--out",
            d,
        ])
        .env("NODEVICE_SELECT", "1")
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for a few frames, so that the interrupt lands mid-run.
    let start = std::time::Instant::now();
    while !dir.join("particles_0003.ply").exists() {
        assert!(
            start.elapsed().as_secs() < 120,
            "no frame 3 after 120 s: {:?}",
            names(&dir)
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(
        e.contains("interrupted:") && e.contains("summary.json"),
        "{e}"
    );
    let s = summary(&dir);
    assert_eq!(s["interrupted"], true);
    assert_eq!(s["frames_planned"], 100000);
    let files = names(&dir);
    let frames: Vec<&String> = files
        .iter()
        .filter(|n| n.starts_with("particles_"))
        .collect();
    // Every file is a finished frame or the summary: no temporary, no partial frame.
    assert_eq!(frames.len() + 1, files.len(), "{files:?}");
    assert!(frames.len() >= 4, "{files:?}");
    assert_eq!(s["particle_files"], frames.len() as u64);
    assert_eq!(s["frames"], frames.len() as u64 - 1);
    assert_eq!(s["frame_log"].as_array().unwrap().len(), frames.len());
    let last = read_particles_file(&dir.join(frames.last().unwrap())).unwrap();
    assert_eq!(last.len(), s["particles"].as_u64().unwrap() as usize);
    assert!(text(&o.stdout).contains("interrupted:"));
}

#[test]
fn a_run_removes_the_temporaries_a_killed_run_left_and_nothing_else() {
    let dir = scratch("stale-temporaries");
    // As atomic_write names them, of a process that is gone (past any pid_max), beside a
    // hidden file of someone else's.
    let stale = dir.join(".sph-tmp.particles_0002.ply.9999999-4");
    fs::write(&stale, b"half a frame").unwrap();
    fs::write(dir.join(".notes"), b"mine").unwrap();
    // The shape temporaries had before they got their prefix: a user's file, not ours.
    fs::write(dir.join(".particles_0002.ply.9999999-4.tmp"), b"mine too").unwrap();
    let o = sph(&[&["run", "--out", dir.to_str().unwrap()], &SHORT[..]].concat());
    assert!(o.status.success(), "{}", text(&o.stderr));
    if Path::new("/proc/self").exists() {
        assert!(!stale.exists());
        assert!(
            text(&o.stdout).contains("removed 1 temporary files"),
            "{}",
            text(&o.stdout)
        );
    }
    assert_eq!(fs::read(dir.join(".notes")).unwrap(), b"mine");
    assert_eq!(
        fs::read(dir.join(".particles_0002.ply.9999999-4.tmp")).unwrap(),
        b"mine too"
    );
    assert!(dir.join("particles_0003.ply").exists());
}
