//! `sph run --png`: one picture per output frame, drawn by sph-viewer's renderer, at the size
//! asked for, with the pool in it, as particles or as the surface (needs an adapter; lavapipe
//! where there is no GPU).

use std::path::Path;

mod common;
use common::{ok, sph};

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// A water pixel: more blue than red by over 25 levels (water is drawn blue on a dark
/// background).
fn water(p: &[u8]) -> bool {
    p[2] as i32 - p[0] as i32 > 25
}

fn water_pixels(rgba: &[u8]) -> usize {
    rgba.chunks_exact(4).filter(|c| water(c)).count()
}

#[test]
fn run_png_writes_a_rendered_frame_per_output_frame() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-png");
    let _ = std::fs::remove_dir_all(&dir);
    let stdout = ok(&sph(&[
        "run",
        "still_water",
        "--particles",
        "600",
        "--frames",
        "2",
        "--fps",
        "200",
        "--png",
        "--png-size",
        "160x100",
        "--out",
        dir.to_str().unwrap(),
    ]));
    assert!(
        stdout.contains("frame_0000.png … frame_0002.png (160x100, particles)"),
        "{stdout}"
    );
    for k in 0..=2 {
        let (w, h, rgba) = decode(&dir.join(format!("frame_{k:04}.png")));
        assert_eq!((w, h), (160, 100));
        // Water drawn blue at rest on a dark background: a good part of the picture.
        let blue = water_pixels(&rgba);
        assert!(blue > 160 * 100 / 10, "frame {k}: {blue} water pixels");
    }
    assert!(!dir.join("frame_0003.png").exists());
}

/// Mean colour step between horizontally adjacent water pixels.
fn roughness(w: u32, rgba: &[u8]) -> f64 {
    let px = |i: usize| &rgba[4 * i..4 * i + 3];
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..rgba.len() / 4 - 1 {
        if (i + 1) % w as usize != 0 && water(px(i)) && water(px(i + 1)) {
            sum += (0..3)
                .map(|c| (px(i)[c] as f64 - px(i + 1)[c] as f64).abs())
                .sum::<f64>();
            n += 1;
        }
    }
    assert!(n > 500, "{n} water pixel pairs");
    sum / n as f64
}

#[test]
fn run_png_view_surface_draws_the_smooth_surface_of_the_same_pool() {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let run = |name: &str, view: &str| {
        let dir = base.join(name);
        let _ = std::fs::remove_dir_all(&dir);
        let stdout = ok(&sph(&[
            "run",
            "still_water",
            "--particles",
            "1500",
            "--frames",
            "1",
            "--fps",
            "100",
            "--backend",
            "cpu",
            "--png",
            "--png-size",
            "240x150",
            "--png-view",
            view,
            "--out",
            dir.to_str().unwrap(),
        ]));
        assert!(stdout.contains(&format!("(240x150, {view})")), "{stdout}");
        decode(&dir.join("frame_0001.png"))
    };
    let (w, _, particles) = run("cli-png-particles", "particles");
    let (_, _, surface) = run("cli-png-surface", "surface");
    let ratio = water_pixels(&surface) as f64 / water_pixels(&particles) as f64;
    assert!(
        (0.8..1.25).contains(&ratio),
        "water area, surface / particles: {ratio:.3}"
    );
    let (rs, rp) = (roughness(w, &surface), roughness(w, &particles));
    assert!(
        rs < 0.5 * rp,
        "roughness: surface {rs:.2}, particles {rp:.2}"
    );
    // The view needs pictures to show.
    let o = sph(&["run", "--png-view", "surface", "--frames", "1"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--png"));
}
