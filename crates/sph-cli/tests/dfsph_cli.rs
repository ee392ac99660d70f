//! `sph run --solver dfsph` through the binary: frames at their exact times, the solve
//! records of summary.json, the flags checked with their ranges, the backend choice, the
//! stall warning and the two divergence guards.

mod common;

use common::{ok, scratch, sph, summary, text};
use serde_json::Value;
use std::fs;
use std::path::Path;

fn dir(name: &str) -> std::path::PathBuf {
    scratch("dfsph", name)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A scene file in `dir`.
fn scene(dir: &Path, name: &str, toml: &str) -> String {
    let path = dir.join(format!("{name}.toml"));
    fs::write(&path, toml).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn a_dfsph_run_ends_each_frame_on_its_time_and_records_what_its_solves_did() {
    let d = dir("run");
    let out = d.join("out");
    // 30 fps: a frame (1/30 s) is no whole number of any step the run takes; 0.3 s brings
    // the front to about 2 m/s, where the CFL step falls below dt_max.
    let o = sph(&[
        "run",
        "--solver",
        "dfsph",
        "--backend",
        "cpu",
        "--particles",
        "1500",
        "--frames",
        "9",
        "--fps",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = ok(&o);
    assert!(stdout.contains("solver dfsph"), "{stdout}");
    let s = summary(&out);
    assert_eq!(s["solver"], "dfsph");
    assert_eq!(s["steps_per_frame"], Value::Null);
    assert!((f(&s["frame_interval_s"]) - 1.0 / 30.0).abs() < 1e-15);
    assert!(
        (f(&s["simulated_time_s"]) - 0.3).abs() < 1e-12,
        "{}",
        s["simulated_time_s"]
    );

    let settings = &s["dfsph"]["settings"];
    let tolerance = f(&settings["density_tolerance"]);
    let min_iterations = f(&settings["min_iterations"]);
    let cap = f(&s["dfsph"]["dt_cap"]);
    let log = s["frame_log"].as_array().unwrap();
    assert_eq!(log.len(), 10);
    assert!(log[0].get("dfsph").is_none() && log[0]["steps"] == 0);
    let mut steps = 0;
    for (k, r) in log.iter().enumerate().skip(1) {
        // The solver's clock ends on the frame's time, not a step after it.
        assert!(
            (f(&r["time_s"]) - k as f64 / 30.0).abs() < 1e-12,
            "frame {k} at {}",
            r["time_s"]
        );
        let sv = &r["dfsph"];
        assert_eq!(sv["steps"], r["steps"], "frame {k}");
        steps += r["steps"].as_u64().unwrap();
        let (lo, mean, hi) = (f(&sv["dt_min"]), f(&sv["dt_mean"]), f(&sv["dt_max"]));
        assert!(
            lo <= mean && mean <= hi && hi <= cap * (1.0 + 1e-6),
            "frame {k}: {sv}"
        );
        // Whole steps and one shortened to end on the frame cover its interval exactly.
        let covered = mean * f(&sv["steps"]);
        assert!((covered - 1.0 / 30.0).abs() < 1e-6, "frame {k}: {covered}");
        assert!(
            f(&sv["density_iterations_mean"]) >= min_iterations,
            "frame {k}: {sv}"
        );
        assert!(
            f(&sv["divergence_iterations_max"]) >= 1.0,
            "frame {k}: {sv}"
        );
        assert_eq!(sv["density_unconverged_steps"], 0, "frame {k}");
        assert!(f(&sv["density_error_max"]) <= tolerance, "frame {k}: {sv}");
        assert!(f(&sv["density_error_mean"]) > 0.0, "frame {k}: {sv}");
    }
    assert_eq!(s["steps"].as_u64().unwrap(), steps);

    let t = &s["dfsph"]["totals"];
    assert_eq!(t["steps"].as_u64().unwrap(), steps);
    // The step adapts: the fast front at the end takes steps well below the cap.
    assert!(f(&t["dt_min"]) < 0.9 * cap, "{t}");
    assert!((f(&s["dt"]) - f(&t["dt_mean"])).abs() < 1e-9);
    assert!(f(&t["density_error_mean"]) <= tolerance, "{t}");
    assert!(f(&t["density_iterations_mean"]) >= min_iterations, "{t}");
    assert_eq!(
        fs::read_dir(&out).unwrap().count(),
        11,
        "10 frames and summary.json"
    );

    // The weakly compressible solver on the same particles steps far shorter.
    let w = d.join("wcsph");
    let o = sph(&[
        "run",
        "--backend",
        "cpu",
        "--particles",
        "1500",
        "--frames",
        "1",
        "--fps",
        "200",
        "--out",
        w.to_str().unwrap(),
    ]);
    ok(&o);
    let ws = summary(&w);
    assert_eq!(ws["solver"], "wcsph");
    assert!(ws.get("dfsph").is_none());
    let wcsph_dt = f(&ws["dt"]);
    assert!(
        f(&s["dt"]) > 3.0 * wcsph_dt,
        "DFSPH mean dt {} against WCSPH's {wcsph_dt}",
        s["dt"]
    );
}

#[test]
fn dfsph_settings_out_of_range_are_refused_with_their_range_before_any_file() {
    let d = dir("ranges");
    let out = d.join("out");
    let o_flag = ["--out", out.to_str().unwrap()];
    for (flags, field, range) in [
        (
            &["--tolerance", "0.2"][..],
            "dfsph.density_tolerance",
            "(0, 0.1)",
        ),
        (
            &["--tolerance", "0"][..],
            "dfsph.density_tolerance",
            "(0, 0.1)",
        ),
        (
            &["--divergence-tolerance", "-0.001"][..],
            "dfsph.divergence_tolerance",
            "(0, 0.1)",
        ),
        (&["--dfsph-cfl", "1.5"][..], "dfsph.cfl", "(0, 1]"),
        (
            &["--min-iterations", "0"][..],
            "dfsph.min_iterations",
            "[1, 10000]",
        ),
        (
            &["--min-iterations", "5", "--max-iterations", "3"][..],
            "dfsph.max_iterations",
            "[min_iterations, 10000]",
        ),
        (&["--dt-max", "1e-7"][..], "dfsph.dt_max", "[dt_min, ∞) s"),
    ] {
        let args = [
            &["run", "--solver", "dfsph", "--backend", "cpu"][..],
            flags,
            &o_flag,
        ]
        .concat();
        let o = sph(&args);
        let e = text(&o.stderr);
        assert!(!o.status.success(), "{flags:?} ran");
        assert!(
            e.contains(field) && e.contains(range) && e.contains(flags[flags.len() - 1]),
            "{flags:?}: {e}"
        );
        assert!(!out.exists(), "{flags:?} made the output folder");
    }

    // A scene file's value goes through the same check.
    let file = scene(
        &d,
        "bad",
        "name = \"bad\"\n[params]\nsolver = \"dfsph\"\n[params.dfsph]\ncfl = 0.0\n[[block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.03]\n",
    );
    let o = sph(&[&["run", file.as_str(), "--backend", "cpu"][..], &o_flag].concat());
    let e = text(&o.stderr);
    assert!(!o.status.success());
    assert!(e.contains("dfsph.cfl") && e.contains("(0, 1]"), "{e}");

    // DFSPH flags on a WCSPH run, and --dt on a DFSPH one, would do nothing: refused.
    let o = sph(&[
        &["run", "--backend", "cpu", "--tolerance", "1e-3"][..],
        &o_flag,
    ]
    .concat());
    let e = text(&o.stderr);
    assert!(!o.status.success() && e.contains("--solver dfsph"), "{e}");
    let o = sph(&[
        &[
            "run",
            "--backend",
            "cpu",
            "--solver",
            "dfsph",
            "--dt",
            "1e-4",
        ][..],
        &o_flag,
    ]
    .concat());
    let e = text(&o.stderr);
    assert!(!o.status.success() && e.contains("--dt"), "{e}");
    assert!(!out.exists());
}

#[test]
fn the_gpu_backend_runs_dfsph_and_writes_the_cpu_backends_frames_bit_for_bit() {
    let d = dir("backends");
    let run = |backend: &str| {
        let out = d.join(backend);
        let o = sph(&[
            "run",
            "--solver",
            "dfsph",
            "--backend",
            backend,
            "--particles",
            "800",
            "--frames",
            "3",
            "--fps",
            "100",
            "--mesh",
            "--out",
            out.to_str().unwrap(),
        ]);
        ok(&o);
        out
    };
    let (cpu, gpu) = (run("cpu"), run("gpu"));
    let (sc, sg) = (summary(&cpu), summary(&gpu));
    assert_eq!(sg["backend"], "gpu");
    assert_eq!(sg["solver"], "dfsph");
    // lavapipe: the GPU passes round as their CPU twins, so the steps, their Δt and the
    // particles written are the same.
    assert_eq!(
        sc["dfsph"]["totals"], sg["dfsph"]["totals"],
        "{sc:#}\n{sg:#}"
    );
    for k in 0..=3 {
        let name = format!("particles_{k:04}.ply");
        let read = |d: &Path| sph_core::io::read_particles_file(&d.join(&name)).unwrap();
        let (a, b) = (read(&cpu), read(&gpu));
        assert!(a.pos == b.pos, "{name}: positions differ");
        assert!(a.vel == b.vel, "{name}: velocities differ");
        assert!(a.density == b.density, "{name}: densities differ");
        assert!(a.pressure == b.pressure, "{name}: pressures differ");
        assert!(a.id == b.id && a.pos.len() > 500, "{name}: ids differ");
        // The default (anisotropic) kernel meshes the same particles alike on both (the GPU
        // mesher's field is fixed point and its vertices in brick order: within 0.5%).
        let mesh = format!("mesh_{k:04}.obj");
        let read = |d: &Path| sph_core::io::read_obj_file(&d.join(&mesh)).unwrap();
        let (ma, mb) = (read(&cpu), read(&gpu));
        let (ta, tb) = (ma.triangle_count() as f64, mb.triangle_count() as f64);
        assert!(
            ta > 0.0 && (tb / ta - 1.0).abs() < 0.005,
            "{mesh}: {ta} vs {tb}"
        );
        assert!(mb.is_closed_manifold(), "{mesh}");
        assert!((mb.volume() / ma.volume() - 1.0).abs() < 0.005, "{mesh}");
    }
}

#[test]
fn a_solve_stuck_at_max_iterations_is_reported_once_per_streak() {
    let d = dir("stall");
    let out = d.join("out");
    // One iteration a step cannot reach 0.001% compression once the column moves: most
    // steps stop unconverged, in streaks.
    let o = sph(&[
        "run",
        "--solver",
        "dfsph",
        "--backend",
        "cpu",
        "--particles",
        "800",
        "--frames",
        "2",
        "--fps",
        "20",
        "--min-iterations",
        "1",
        "--max-iterations",
        "1",
        "--tolerance",
        "1e-5",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o);
    let e = text(&o.stderr);
    let s = summary(&out);
    let t = &s["dfsph"]["totals"];
    let steps = t["steps"].as_u64().unwrap();
    let unconverged = t["density_unconverged_steps"].as_u64().unwrap();
    assert!(unconverged >= 40, "{t}");
    let warnings: Vec<&str> = e
        .lines()
        .filter(|l| l.contains("the density solve reached"))
        .collect();
    assert!(!warnings.is_empty(), "{e}");
    // Each warning stands for a streak of at least 20 unconverged steps of its own.
    assert!(warnings.len() as u64 * 20 <= unconverged, "{e}");
    for w in &warnings {
        let step: u64 = w
            .split("up to step ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{w}"));
        assert!((20..=steps).contains(&step), "{w}");
        assert!(
            w.contains("max_iterations = 1")
                && w.contains("20 steps in a row")
                && w.contains("tolerance 1e-5"),
            "{w}"
        );
    }
    let per_frame: u64 = s["frame_log"].as_array().unwrap()[1..]
        .iter()
        .map(|r| r["dfsph"]["density_unconverged_steps"].as_u64().unwrap())
        .sum();
    assert_eq!(per_frame, unconverged);
}

#[test]
fn a_diverging_solve_stops_the_run_with_its_frames_kept() {
    let d = dir("diverge");
    // Two slabs thrown at each other at 8 m/s relative, one iteration a step at the largest
    // CFL factor: the density error passes 10% within a few steps.
    let crash = scene(
        &d,
        "crash",
        "name = \"crash\"\n[params]\nsolver = \"dfsph\"\nspacing = 0.01\nh = 0.02\nbox_max = [0.4, 0.2, 0.06]\n\
         [params.dfsph]\ncfl = 1.0\nmax_iterations = 1\nmin_iterations = 1\ndt_max = 0.01\n\
         [[block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.15, 0.1, 0.06]\nvelocity = [4.0, 0.0, 0.0]\n\
         [[block]]\nmin = [0.25, 0.0, 0.0]\nmax = [0.4, 0.1, 0.06]\nvelocity = [-4.0, 0.0, 0.0]\n",
    );
    let out = d.join("crash_out");
    let o = sph(&[
        "run",
        crash.as_str(),
        "--backend",
        "cpu",
        "--frames",
        "10",
        "--fps",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(
        e.contains("the DFSPH density solve diverged at step") && e.contains("past the 10%"),
        "{e}"
    );
    assert!(out.join("particles_0001.ply").exists(), "frame 1 kept");
    assert!(!out.join("particles_0010.ply").exists());

    // A CFL step below dt_min (the settling column passes 0.4 m/s at about 0.12 s): the
    // solver's own guard, the same outcome.
    let floor = scene(
        &d,
        "floor",
        "name = \"floor\"\n[params]\nsolver = \"dfsph\"\nspacing = 0.01\nh = 0.02\nbox_max = [0.2, 0.4, 0.06]\n\
         [params.dfsph]\ndt_min = 5e-3\ndt_max = 0.01\n\
         [[block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.2, 0.2, 0.06]\n",
    );
    let out = d.join("floor_out");
    let o = sph(&[
        "run",
        floor.as_str(),
        "--backend",
        "cpu",
        "--frames",
        "20",
        "--fps",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(e.contains("below dfsph.dt_min"), "{e}");
    assert!(out.join("particles_0010.ply").exists(), "frame 10 kept");
    assert!(!out.join("particles_0020.ply").exists());
}

#[test]
fn bench_json_records_the_solver_and_what_the_timed_steps_did() {
    let o = sph(&[
        "bench",
        "--solver",
        "dfsph",
        "--backend",
        "cpu",
        "--particles",
        "800",
        "--steps",
        "12",
        "--warmup",
        "2",
        "--json",
    ]);
    let line = ok(&o);
    let r: Value = serde_json::from_str(line.trim()).unwrap();
    assert_eq!(r["solver"], "dfsph");
    let sv = &r["dfsph"];
    assert_eq!(sv["steps"], 12);
    assert!((f(&r["dt"]) - f(&sv["dt_mean"])).abs() < 1e-9);
    assert!(f(&sv["density_iterations_mean"]) >= 2.0, "{sv}");
    // Wall per simulated second is the timed steps' wall over the time they covered.
    let wall = f(&r["ms_per_step"]) * 1e-3 * 12.0;
    let simulated = f(&sv["dt_mean"]) * 12.0;
    assert!(
        (f(&r["wall_s_per_simulated_s"]) / (wall / simulated) - 1.0).abs() < 1e-6,
        "{r}"
    );
    assert!(r["passes"]["density_solve"].as_f64().unwrap() > 0.0, "{r}");

    let o = sph(&[
        "bench",
        "--backend",
        "cpu",
        "--particles",
        "800",
        "--steps",
        "3",
        "--json",
    ]);
    let r: Value = serde_json::from_str(ok(&o).trim()).unwrap();
    assert_eq!(r["solver"], "wcsph");
    assert!(r.get("dfsph").is_none());
}
