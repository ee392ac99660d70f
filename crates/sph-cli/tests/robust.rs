//! The `sph` binary against a hostile environment: a closed stdout, a display-less machine,
//! two runs into one folder, leftovers of earlier runs, signals.

use serde_json::Value;
use std::fs;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

mod common;
use common::{names, sph};

fn scratch(name: &str) -> PathBuf {
    common::scratch("robust", name)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

const SHORT: [&str; 8] = [
    "--backend",
    "cpu",
    "--particles",
    "1500",
    "--frames",
    "3",
    "--fps",
    "200",
];

/// `sph ARGS` started with stdout and stderr piped.
fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(args)
        .env("NODEVICE_SELECT", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the sph binary runs")
}

/// Runs `sph ARGS` with its stdout closed before it prints (as `| true` does), or after
/// its first line (as `| head -1` does); returns (exit code, stderr).
fn with_closed_stdout(args: &[&str], after_first_line: bool) -> (Option<i32>, String) {
    let mut child = spawn(args);
    let stdout = child.stdout.take().unwrap();
    if after_first_line {
        let mut line = String::new();
        BufReader::new(stdout).read_line(&mut line).unwrap();
    } else {
        drop(stdout);
    }
    let o = child.wait_with_output().unwrap();
    (o.status.code(), text(&o.stderr))
}

#[test]
fn a_closed_stdout_neither_panics_nor_stops_a_run() {
    for (name, after_first_line) in [("true", false), ("head", true)] {
        let dir = scratch(&format!("closed-stdout-{name}"));
        let args = [&["run", "--out", dir.to_str().unwrap()], &SHORT[..]].concat();
        let (code, e) = with_closed_stdout(&args, after_first_line);
        assert_eq!(code, Some(0), "| {name}: {e}");
        assert!(!e.contains("panicked") && !e.contains("Broken pipe"), "{e}");
        let s = summary(&dir);
        assert_eq!(s["interrupted"], false);
        assert_eq!(s["particle_files"], 4);
        assert_eq!(
            names(&dir),
            [
                "particles_0000.ply",
                "particles_0001.ply",
                "particles_0002.ply",
                "particles_0003.ply",
                "summary.json"
            ]
        );
    }
}

#[test]
fn a_closed_stdout_breaks_no_other_command() {
    let dir = scratch("closed-stdout-others");
    let o = sph(&[&["run", "--out", dir.to_str().unwrap()], &SHORT[..]].concat());
    assert!(o.status.success(), "{}", text(&o.stderr));
    let frame = dir.join("particles_0003.ply");
    let mesh = dir.join("surface.obj");
    let commands: [Vec<&str>; 5] = [
        vec!["scenes"],
        vec!["scenes", "--show", "dam_break"],
        vec!["adapters"],
        vec![
            "bench",
            "--backend",
            "cpu",
            "--particles",
            "1500",
            "--steps",
            "2",
        ],
        vec!["mesh", frame.to_str().unwrap(), mesh.to_str().unwrap()],
    ];
    for args in &commands {
        for after_first_line in [false, true] {
            let _ = fs::remove_file(&mesh);
            let (code, e) = with_closed_stdout(args, after_first_line);
            assert_eq!(code, Some(0), "{args:?}: {e}");
            assert!(!e.contains("panicked"), "{args:?}: {e}");
        }
    }
    // The mesh was written although nobody read what sph mesh printed.
    assert!(fs::metadata(&mesh).unwrap().len() > 0);
}

#[test]
fn adapters_says_nothing_about_xdg_runtime_dir_on_a_headless_machine() {
    let o = Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg("adapters")
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("NODEVICE_SELECT")
        .env_remove("MESA_VK_DEVICE_SELECT")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let e = text(&o.stderr);
    assert!(!e.contains("XDG_RUNTIME_DIR"), "{e}");
    if o.status.success() {
        assert!(text(&o.stdout).contains("--backend gpu uses:"));
    }
}
