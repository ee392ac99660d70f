//! Under Xvfb (Debian's `xvfb`, installed by `.ci/run`): the window opens on a real X display,
//! gets a wgpu surface and presents frames while the simulation steps, drawing the particles
//! or (`--surface`) the surface mesh made on the GPU every frame.

use std::process::Command;

#[test]
fn the_window_opens_and_presents_frames_under_xvfb() {
    let found = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found,
        "this test runs the window under Xvfb: apt-get install -y xvfb xauth (.ci/run does)"
    );
    for surface in [false, true] {
        presents_frames(surface);
    }
}

fn presents_frames(surface: bool) {
    let frames = 12;
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 640x480x24"])
        .arg(env!("CARGO_BIN_EXE_sph-viewer"))
        .args([
            "--scene",
            "still_water",
            "--particles",
            "1000",
            "--substeps",
            "5",
        ])
        .args(["--size", "320x240", "--frames", &frames.to_string()])
        .args(surface.then_some("--surface"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("present mode Fifo"), "{stdout}");
    assert!(stdout.contains("window 320x240"), "{stdout}");
    assert!(
        stdout.contains(&format!("presented {frames} frames")),
        "{stdout}\n{stderr}"
    );
    // Each frame stepped the simulation: 12 frames of 5 steps.
    let t: f64 = stdout
        .split("t = ")
        .last()
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no simulated time in {stdout}"));
    assert!(t > 0.0, "{stdout}");
    assert!(!stderr.contains("surface failed"), "{stderr}");
    // Every frame stepped, so every frame meshed its surface anew.
    assert_eq!(
        stdout.contains(&format!("{frames} surfaces meshed on the GPU")),
        surface,
        "{stdout}"
    );
}
