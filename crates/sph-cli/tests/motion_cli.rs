//! Moving obstacles through `sph run`: one `boundary_NNNN.obj` per frame with the body where
//! its motion puts it at the frame's time, the motion in summary.json, the force history
//! drawn by `sph plot`, and a motion that leaves the box refused before the output folder is
//! touched.

use std::fs;

mod common;
use common::{ok, scratch, sph, summary, text};

#[test]
fn a_moving_paddle_is_written_per_frame_where_its_sine_puts_it() {
    let dir = scratch("motion", "paddle");
    let out = dir.join("out");
    ok(&sph(&[
        "run",
        "wave_tank",
        "--backend",
        "cpu",
        "--particles",
        "2500",
        "--frames",
        "3",
        "--fps",
        "8",
        "--out",
        out.to_str().unwrap(),
    ]));
    // The paddle moves: no boundary.obj, one boundary_NNNN.obj per frame.
    assert!(!out.join("boundary.obj").exists());
    let s = summary(&out);
    let o = &s["obstacles"][0];
    assert_eq!(o["motion"]["kind"], "sine", "{o}");
    assert_eq!(o["motion"]["amplitude"], 0.04, "{o}");
    assert_eq!(o["surface_file"], "boundary_NNNN.obj", "{o}");
    let log = s["frame_log"].as_array().unwrap();
    assert_eq!(log.len(), 4);
    let dt = s["dt"].as_f64().unwrap();
    for (k, frame) in log.iter().enumerate() {
        let path = out.join(format!("boundary_{k:04}.obj"));
        let m = sph_core::io::read_obj_file(&path).unwrap();
        assert_eq!((m.positions.len(), m.indices.len()), (8, 12));
        // The plate's face (its largest x) at x = 0.12 + A sin(2π t / T), t the solver's
        // time at the frame: the frame's time, or up to a step past it.
        let face = m.positions.iter().map(|p| p.x).fold(f32::MIN, f32::max) as f64;
        let t = frame["time_s"].as_f64().unwrap();
        let at = |t: f64| 0.12 + 0.04 * (std::f64::consts::TAU * t).sin();
        let (lo, hi) = (at(t).min(at(t + dt)), at(t).max(at(t + dt)));
        assert!(
            face >= lo - 1e-6 && face <= hi + 1e-6,
            "frame {k} at t = {t}: face at {face}, expected {lo} … {hi}"
        );
        let forces = &frame["obstacle_forces"][0]["total_n"];
        assert!(forces[0].as_f64().unwrap().is_finite(), "{frame}");
    }
    // By frame 1 (t = 0.125 s) the paddle has pushed into the water: the water pushes back.
    let fx = log[1]["obstacle_forces"][0]["total_n"][0].as_f64().unwrap();
    assert!(fx < 0.0, "{fx}");
    // sph plot draws the force history beside the other charts.
    ok(&sph(&["plot", out.to_str().unwrap()]));
    let png = fs::read(out.join("plot_force.png")).unwrap();
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 5000,
        "{}",
        png.len()
    );
    assert_ne!(png, fs::read(out.join("plot_energy.png")).unwrap());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_motion_out_of_the_box_is_refused_before_the_folder_is_made() {
    let dir = scratch("motion", "refused");
    let scene = dir.join("runaway.toml");
    let text_of = |velocity: &str| {
        format!(
            "name = \"runaway\"\n[params]\nspacing = 0.02\nh = 0.04\nbox_max = [1.0, 0.4, 0.2]\n\
             [[block]]\nmin = [0.3, 0.0, 0.0]\nmax = [1.0, 0.2, 0.2]\n\
             [[obstacle]]\nmesh = \"meshes/unit_cube.obj\"\nscale = [0.1, 0.3, 0.2]\ntranslate = [0.1, 0.0, 0.0]\n\
             [obstacle.motion]\nkind = \"velocity\"\nvelocity = [{velocity}, 0.0, 0.0]\n"
        )
    };
    // 60 frames at 60 fps: the block runs 1 s at −0.5 m/s, out through x = 0.
    fs::write(&scene, text_of("-0.5")).unwrap();
    let out = dir.join("out");
    let o = sph(&[
        "run",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains(
            "obstacle 0 (`meshes/unit_cube.obj`): its motion (velocity) carries it out of the box"
        ),
        "{e}"
    );
    assert!(!out.exists());
    // A zero axis or period is named with the table.
    fs::write(
        &scene,
        text_of("0.0").replace(
            "kind = \"velocity\"\nvelocity = [0.0, 0.0, 0.0]",
            "kind = \"sine\"\naxis = [1.0, 0.0, 0.0]\namplitude = 0.05\nperiod = 0.0",
        ),
    )
    .unwrap();
    let o = sph(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains("motion (sine): period = 0 s must be a finite number > 0"),
        "{e}"
    );
    fs::remove_dir_all(&dir).unwrap();
}
