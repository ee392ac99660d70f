//! `sph` with the GPU backend (lavapipe where there is no GPU): `sph adapters`, and
//! `sph run`/`sph bench --backend gpu|auto` against the CPU backend.

use serde_json::Value;
use sph_core::io::read_particles_file;
use std::fs;
use std::path::Path;

mod common;
use common::{ok, sph};

#[test]
fn adapters_lists_what_wgpu_sees() {
    let out = ok(&sph(&["adapters"]));
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines.len() >= 2, "{out}");
    assert!(lines.iter().any(|l| l.contains("driver")), "{out}");
    assert!(
        lines.last().unwrap().starts_with("--backend gpu uses: "),
        "{out}"
    );
}

/// Whether wgpu sees a hardware adapter (not a software one such as lavapipe).
fn hardware_adapter() -> bool {
    ok(&sph(&["adapters"]))
        .lines()
        .any(|l| l.contains("driver") && !l.contains(", Cpu, "))
}

#[test]
fn auto_takes_a_hardware_gpu_and_otherwise_the_cpu() {
    let o = sph(&[
        "bench",
        "dam_break",
        "--backend",
        "auto",
        "--particles",
        "2000",
        "--steps",
        "2",
        "--json",
    ]);
    let out = ok(&o);
    let j: Value = serde_json::from_str(out.trim()).unwrap();
    if hardware_adapter() {
        assert_eq!(j["backend"], "gpu", "{j}");
    } else {
        assert_eq!(j["backend"], "cpu", "{j}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains("software adapter") && e.contains("--backend gpu"),
            "{e}"
        );
    }
}

#[test]
fn bench_json_reports_the_adapter_and_gpu_pass_times() {
    {
        let backend = "gpu";
        let out = ok(&sph(&[
            "bench",
            "dam_break",
            "--backend",
            backend,
            "--particles",
            "2000",
            "--steps",
            "10",
            "--warmup",
            "2",
            "--json",
        ]));
        let j: Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(j["backend"], "gpu", "{j}");
        assert!(j["adapter"].as_str().unwrap().contains('('), "{j}");
        let passes = j["passes"].as_object().unwrap();
        // serde_json's map is sorted by key.
        let names: Vec<&str> = passes.keys().map(|k| k.as_str()).collect();
        assert_eq!(
            names,
            [
                "density",
                "forces",
                "hash",
                "integrate",
                "ranges",
                "reorder",
                "scan",
                "scatter"
            ]
        );
        assert!(passes["density"].as_f64().unwrap() > 0.0, "{j}");
        assert!(j["mean_neighbours"].as_f64().unwrap() > 10.0, "{j}");
        // The same steps again untimed (one compute pass per chunk), with their own rate.
        let untimed = j["ms_per_step_untimed"].as_f64().unwrap();
        let psps = j["psps_untimed"].as_f64().unwrap();
        assert!(untimed > 0.0, "{j}");
        let n = j["particles"].as_f64().unwrap();
        assert!((psps * untimed * 1e-3 / n - 1.0).abs() < 1e-9, "{j}");
        // The scene's GPU buffers: at least the 48-byte state and the 32-byte sorted copy
        // (`sorted_pos`, `sorted_vel`), and per particle what the total says.
        let bytes = j["gpu_bytes"].as_f64().unwrap();
        let per = j["bytes_per_particle"].as_f64().unwrap();
        assert!(per > 80.0 && per < 400.0, "{j}");
        assert!((bytes / n - per).abs() < 1e-9, "{j}");
    }
}

#[test]
fn gpu_and_cpu_runs_write_the_same_frames() {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gpu-cli-run");
    let _ = fs::remove_dir_all(&base);
    let mut frames = Vec::new();
    for backend in ["cpu", "gpu"] {
        let dir = base.join(backend);
        ok(&sph(&[
            "run",
            "dam_break",
            "--backend",
            backend,
            "--particles",
            "1500",
            "--frames",
            "2",
            "--fps",
            "200",
            "--out",
            dir.to_str().unwrap(),
        ]));
        let mut files: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "ply"))
            .collect();
        files.sort();
        assert_eq!(files.len(), 3, "{backend}: {files:?}");
        frames.push(read_particles_file(files.last().unwrap()).unwrap());
        let s: Value =
            serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["backend"], backend);
        // Pass times: every step on the CPU, the first frame's on the GPU (later frames run
        // untimed, in one compute pass per chunk of steps).
        let per_frame = s["steps_per_frame"].as_u64().unwrap();
        let steps = s["steps"].as_u64().unwrap();
        assert_eq!(steps, 2 * per_frame);
        let timed = if backend == "gpu" { per_frame } else { steps };
        assert_eq!(s["passes_steps"], timed, "{backend}");
        assert!(
            s["passes_ms_per_step"]["forces"].as_f64().unwrap() > 0.0,
            "{backend}"
        );
    }
    // The passes agree with their CPU twins to rounding, so the frames agree closely.
    let (c, g) = (&frames[0], &frames[1]);
    assert_eq!(c.pos.len(), g.pos.len());
    let dx = c
        .pos
        .iter()
        .zip(&g.pos)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f32::max);
    assert!(dx < 1e-5, "frames differ by {dx} m");
}
