//! `sph run --png`: one picture per output frame, drawn by sph-viewer's renderer, at the size
//! asked for, with the pool in it (needs an adapter; lavapipe where there is no GPU).

use std::path::Path;
use std::process::{Command, Stdio};

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn run_png_writes_a_rendered_frame_per_output_frame() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-png");
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args([
            "run",
            "still_water",
            "--particles",
            "600",
            "--frames",
            "2",
            "--fps",
            "200",
        ])
        .args(["--png", "--png-size", "160x100", "--out"])
        .arg(&dir)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("frame_0000.png … frame_0002.png"),
        "{stdout}"
    );
    for k in 0..=2 {
        let (w, h, rgba) = decode(&dir.join(format!("frame_{k:04}.png")));
        assert_eq!((w, h), (160, 100));
        // Water drawn blue at rest on a dark background: a good part of the picture.
        let blue = rgba
            .chunks_exact(4)
            .filter(|c| c[2] as i32 - c[0] as i32 > 25)
            .count();
        assert!(blue > 160 * 100 / 10, "frame {k}: {blue} water pixels");
    }
    assert!(!dir.join("frame_0003.png").exists());
}
