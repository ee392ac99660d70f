//! `sph mesh` and `sph run --mesh / --format` end to end: the files read back, CPU and GPU
//! (lavapipe where there is no GPU) agree, bad input fails clearly and leaves earlier files
//! as they were.

use serde_json::Value;
use sph_core::io::{read_obj_file, read_particles_file, read_vtk_particles_file, read_xyz_file};
use sph_core::surface::Mesh;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{names, ok, sph};

fn scratch(name: &str) -> PathBuf {
    common::scratch("mesh-cli", name)
}

/// The error line of a failed command (exit code 1, nothing on stdout after the error).
fn fails(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.starts_with("error: "), "{err}");
    err
}

fn run(dir: &Path, extra: &[&str]) -> Value {
    let base = [
        "run",
        "dam_break",
        "--particles",
        "2000",
        "--frames",
        "2",
        "--fps",
        "100",
        "--out",
        dir.to_str().unwrap(),
    ];
    ok(&sph(&[&base[..], extra].concat()));
    serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn closed(m: &Mesh, what: &str) {
    if let Err(e) = m.check_closed_manifold() {
        panic!("{what}: {e}");
    }
    assert!(m.volume() > 0.0 && m.triangle_count() > 1000, "{what}");
}

/// The header (first 600 bytes, as text) and the face count of a binary PLY mesh.
fn ply_header_and_faces(path: &Path) -> (String, usize) {
    let bytes = fs::read(path).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(600)]).into_owned();
    let faces = header
        .lines()
        .find_map(|l| l.strip_prefix("element face "))
        .unwrap()
        .parse()
        .unwrap();
    (header, faces)
}

#[test]
fn run_with_mesh_writes_a_closed_mesh_beside_every_vtk_frame() {
    let dir = scratch("run-vtk");
    let s = run(&dir, &["--mesh", "--format", "vtk"]);
    let mut expected = Vec::new();
    for k in 0..=2 {
        expected.push(format!("mesh_{k:04}.obj"));
    }
    for k in 0..=2 {
        expected.push(format!("particles_{k:04}.vtk"));
    }
    expected.push("summary.json".into());
    assert_eq!(names(&dir), expected);
    assert_eq!(s["particle_format"], "vtk");
    assert_eq!(s["mesh_files"], 3);
    assert!(s["mesh_s"].as_f64().unwrap() > 0.0);
    let n = s["particles"].as_u64().unwrap() as usize;
    let spacing = s["spacing"].as_f64().unwrap() as f32;
    for k in 0..=2 {
        let p = read_vtk_particles_file(&dir.join(format!("particles_{k:04}.vtk"))).unwrap();
        assert_eq!(p.pos.len(), n);
        assert_eq!(p.spacing, Some(spacing), "the spacing is data in the file");
        assert_eq!(p.density.unwrap().len(), n);
        assert!(
            p.comments[0].contains(&format!("frame {k}")),
            "{:?}",
            p.comments
        );
        let m = read_obj_file(&dir.join(format!("mesh_{k:04}.obj"))).unwrap();
        closed(&m, &format!("frame {k}"));
    }
}

#[test]
fn xyz_frames_hold_the_positions_of_the_ply_frames() {
    let (a, b) = (scratch("run-ply"), scratch("run-xyz"));
    run(&a, &[]);
    let s = run(&b, &["--format", "xyz"]);
    assert_eq!(s["mesh_files"], 0);
    for k in 0..=2 {
        let ply = read_particles_file(&a.join(format!("particles_{k:04}.ply"))).unwrap();
        let xyz = read_xyz_file(&b.join(format!("particles_{k:04}.xyz"))).unwrap();
        assert_eq!(ply.pos, xyz, "frame {k}");
    }
}

#[test]
fn gpu_run_meshes_on_the_gpu_like_the_cpu_run() {
    let (c, g) = (scratch("run-cpu-mesh"), scratch("run-gpu-mesh"));
    // The isotropic kernel (the default, anisotropic one: `mesh_subcommand_…` and
    // dfsph_cli's backends test).
    run(&c, &["--mesh", "--kernel", "isotropic"]);
    let s = run(&g, &["--mesh", "--backend", "gpu", "--kernel", "isotropic"]);
    assert_eq!(s["backend"], "gpu");
    for k in 0..=2 {
        let name = format!("mesh_{k:04}.obj");
        let (mc, mg) = (
            read_obj_file(&c.join(&name)).unwrap(),
            read_obj_file(&g.join(&name)).unwrap(),
        );
        closed(&mg, &format!("gpu frame {k}"));
        // The two solvers agree to rounding (1e-5 m), so the meshes agree closely; frame 0 is
        // the same particles on both.
        let dv = mg.volume() / mc.volume() - 1.0;
        assert!(dv.abs() < 0.005, "frame {k}: volume {dv:+e}");
        if k == 0 {
            assert_eq!(mg.positions.len(), mc.positions.len());
            assert_eq!(mg.triangle_count(), mc.triangle_count());
        }
    }
}

#[test]
fn mesh_subcommand_meshes_frames_and_foreign_files_on_both_backends() {
    let dir = scratch("mesh");
    run(&dir, &[]);
    let frame = dir.join("particles_0002.ply");
    let spacing = read_particles_file(&frame).unwrap().spacing.unwrap();
    let frame = frame.to_str().unwrap();
    let cpu_obj = dir.join("cpu.obj");
    let out = ok(&sph(&[
        "mesh",
        frame,
        cpu_obj.to_str().unwrap(),
        "--kernel",
        "isotropic",
    ]));
    assert!(
        out.contains("(from the file)") && out.contains("closed manifold"),
        "{out}"
    );
    assert!(out.contains(&format!("spacing {spacing} m")), "{out}");
    let cpu = read_obj_file(&cpu_obj).unwrap();
    closed(&cpu, "cpu");
    // The default kernel, anisotropic, keeps every particle of the frame; on the CPU.
    let aniso_obj = dir.join("aniso.obj");
    let out = ok(&sph(&["mesh", frame, aniso_obj.to_str().unwrap()]));
    assert!(out.contains("anisotropic kernel"), "{out}");
    assert!(
        out.contains("  0 of ")
            && out.contains(" particles outside the mesh (0.00%), 0 farther than Δx/2"),
        "{out}"
    );
    closed(&read_obj_file(&aniso_obj).unwrap(), "anisotropic");
    // The GPU mesher has the default kernel too: the same measures, no note, the CPU's mesh
    // within the fixed-point field's rounding.
    let gpu_aniso = dir.join("gpu_default.obj");
    let o = sph(&[
        "mesh",
        frame,
        gpu_aniso.to_str().unwrap(),
        "--backend",
        "gpu",
    ]);
    let out = ok(&o);
    assert!(
        out.contains("anisotropic kernel") && out.contains("llvmpipe"),
        "{out}"
    );
    assert!(
        out.contains(" particles outside the mesh (0.00%), 0 farther than Δx/2"),
        "{out}"
    );
    assert!(o.stderr.is_empty(), "{o:?}");
    let (ga, ca) = (
        read_obj_file(&gpu_aniso).unwrap(),
        read_obj_file(&aniso_obj).unwrap(),
    );
    closed(&ga, "anisotropic on the GPU");
    let (tg, tc) = (ga.triangle_count() as f64, ca.triangle_count() as f64);
    assert!((tg / tc - 1.0).abs() < 0.005, "{tg} vs {tc} triangles");
    assert!((ga.volume() / ca.volume() - 1.0).abs() < 0.005);
    for backend in ["gpu", "auto"] {
        let gpu_obj = dir.join(format!("{backend}.obj"));
        ok(&sph(&[
            "mesh",
            frame,
            gpu_obj.to_str().unwrap(),
            "--backend",
            backend,
            "--kernel",
            "isotropic",
        ]));
        let gpu = read_obj_file(&gpu_obj).unwrap();
        assert_eq!(gpu.positions.len(), cpu.positions.len(), "{backend}");
        assert_eq!(gpu.triangle_count(), cpu.triangle_count(), "{backend}");
        assert!(
            (gpu.volume() / cpu.volume() - 1.0).abs() < 1e-5,
            "{backend}"
        );
    }
    // PLY output, other settings: a finer grid has more triangles.
    let fine = dir.join("fine.ply");
    ok(&sph(&[
        "mesh",
        frame,
        fine.to_str().unwrap(),
        "--cell",
        "0.25",
        "--radius",
        "3",
        "--iso",
        "0.55",
    ]));
    let (header, faces) = ply_header_and_faces(&fine);
    assert!(faces > 2 * cpu.triangle_count(), "{faces}");
    assert!(header.contains("radius 3 cell 0.25 iso 0.55"), "{header}");

    // Another tool's ascii PLY with x y z only: the spacing comes from --spacing, or is
    // estimated from the particles.
    let foreign = dir.join("foreign.ply");
    let mut text = String::new();
    let n = 12 * 12 * 12;
    text.push_str(&format!(
        "ply\nformat ascii 1.0\nelement vertex {n}\nproperty double x\nproperty double y\nproperty double z\nend_header\n"
    ));
    for i in 0..n {
        let (x, y, z) = (i % 12, i / 12 % 12, i / 144);
        text.push_str(&format!(
            "{} {} {}\n",
            x as f64 * 0.02,
            y as f64 * 0.02,
            z as f64 * 0.02
        ));
    }
    fs::write(&foreign, text).unwrap();
    let a = dir.join("foreign_given.obj");
    let b = dir.join("foreign_estimated.obj");
    ok(&sph(&[
        "mesh",
        foreign.to_str().unwrap(),
        a.to_str().unwrap(),
        "--spacing",
        "0.02",
    ]));
    let out = ok(&sph(&[
        "mesh",
        foreign.to_str().unwrap(),
        b.to_str().unwrap(),
    ]));
    assert!(out.contains("(estimated"), "{out}");
    let (ma, mb) = (read_obj_file(&a).unwrap(), read_obj_file(&b).unwrap());
    closed(&ma, "foreign");
    closed(&mb, "foreign, spacing estimated");
    assert!((mb.volume() / ma.volume() - 1.0).abs() < 0.01);
    // A 12³ lattice block of spacing 0.02 m: about (12 · 0.02)³ less its rounded edges.
    let v = ma.volume() / (0.24f64).powi(3);
    assert!((0.85..1.0).contains(&v), "{v}");
}

#[test]
fn bad_input_fails_clearly_and_leaves_the_earlier_mesh() {
    let dir = scratch("mesh-bad");
    run(&dir, &[]);
    let frame = dir.join("particles_0001.ply");
    let out = dir.join("out.obj");
    ok(&sph(&[
        "mesh",
        frame.to_str().unwrap(),
        out.to_str().unwrap(),
    ]));
    let before = fs::read(&out).unwrap();

    // A truncated particle file.
    let bytes = fs::read(&frame).unwrap();
    let cut = dir.join("cut.ply");
    fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
    for backend in ["cpu", "gpu"] {
        let e = fails(&sph(&[
            "mesh",
            cut.to_str().unwrap(),
            out.to_str().unwrap(),
            "--backend",
            backend,
        ]));
        assert!(e.contains("cut.ply") && e.contains("truncated"), "{e}");
    }
    // Not a particle file, a missing one, a bad setting, an unknown output format, a mesh
    // over its own particles.
    let e = fails(&sph(&[
        "mesh",
        out.to_str().unwrap(),
        dir.join("other.obj").to_str().unwrap(),
    ]));
    assert!(e.contains("not a PLY file"), "{e}");
    let e = fails(&sph(&[
        "mesh",
        out.to_str().unwrap(),
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("overwrite its own particle file"), "{e}");
    let e = fails(&sph(&["mesh", "/no/such.ply", out.to_str().unwrap()]));
    assert!(e.contains("/no/such.ply"), "{e}");
    let f = frame.to_str().unwrap();
    let e = fails(&sph(&["mesh", f, out.to_str().unwrap(), "--iso", "1.5"]));
    assert!(e.contains("`iso` = 1.5"), "{e}");
    let e = fails(&sph(&["mesh", f, out.to_str().unwrap(), "--cell", "3"]));
    assert!(e.contains("radius/2"), "{e}");
    let e = fails(&sph(&["mesh", f, dir.join("out.stl").to_str().unwrap()]));
    assert!(e.contains("name it .obj or .ply"), "{e}");
    let e = fails(&sph(&[
        "mesh",
        f,
        out.to_str().unwrap(),
        "--spacing",
        "0.0000001",
    ]));
    assert!(e.contains("raise `cell`"), "{e}");
    assert_eq!(
        fs::read(&out).unwrap(),
        before,
        "the earlier mesh is intact"
    );
    assert!(!dir.join("out.stl").exists() && !dir.join("other.obj").exists());
    assert!(
        !names(&dir).iter().any(|n| n.starts_with(".sph-tmp.")),
        "{:?}",
        names(&dir)
    );

    // `sph run` refuses bad surface settings before it writes anything.
    let none = dir.join("never");
    let e = fails(&sph(&[
        "run",
        "--mesh",
        "--iso",
        "0",
        "--out",
        none.to_str().unwrap(),
    ]));
    assert!(e.contains("`iso` = 0"), "{e}");
    assert!(!none.exists());
}

#[test]
fn mesh_subcommand_meshes_a_whole_sequence_in_frame_order() {
    let dir = scratch("sequence");
    let frames = dir.join("frames");
    let summary = run(&frames, &["--format", "xyz"]);
    // Files the pattern must pass over: another extension, a name that is not a number.
    fs::write(frames.join("particles_0001.ply"), b"not this one").unwrap();
    fs::write(frames.join("particles_last.xyz"), b"nor this").unwrap();
    let meshes = dir.join("meshes");
    fs::create_dir_all(&meshes).unwrap();
    let pattern = frames.join("particles_{}.xyz");
    let pattern = pattern.to_str().unwrap();
    let out_pattern = meshes.join("surface_{}.ply");
    let out = ok(&sph(&[
        "mesh",
        pattern,
        out_pattern.to_str().unwrap(),
        "--backend",
        "gpu",
        "--kernel",
        "isotropic",
        "--spacing",
        "0.02",
    ]));
    assert!(out.contains("3 frames matching"), "{out}");
    assert_eq!(
        names(&meshes),
        ["surface_0000.ply", "surface_0001.ply", "surface_0002.ply"]
    );
    // In frame order, each as `sph mesh` makes it alone (on the CPU: same mesh counts).
    let order: Vec<usize> = (0..=2)
        .map(|k| out.find(&format!("particles_{k:04}.xyz ->")).unwrap())
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{out}");
    for k in 0..=2 {
        let one = dir.join(format!("one_{k}.ply"));
        let frame = frames.join(format!("particles_{k:04}.xyz"));
        ok(&sph(&[
            "mesh",
            frame.to_str().unwrap(),
            one.to_str().unwrap(),
            "--backend",
            "cpu",
            "--kernel",
            "isotropic",
            "--spacing",
            "0.02",
        ]));
        let faces = |p: &Path| ply_header_and_faces(p).1;
        let seq = meshes.join(format!("surface_{k:04}.ply"));
        assert_eq!(faces(&seq), faces(&one), "frame {k}");
        assert!(faces(&seq) > 1000);
    }

    // Without --spacing, an XYZ frame of `sph run` takes it from the summary.json beside it.
    let noted = ok(&sph(&[
        "mesh",
        frames.join("particles_0001.xyz").to_str().unwrap(),
        dir.join("noted.obj").to_str().unwrap(),
        "--backend",
        "cpu",
    ]));
    let spacing = summary["spacing"].as_f64().unwrap() as f32;
    assert!(
        noted.contains(&format!(
            "spacing {spacing} m (from the summary.json beside it)"
        )),
        "{noted}"
    );

    // Frame numbers sort by value: 9 before 10.
    let loose = dir.join("loose");
    fs::create_dir_all(&loose).unwrap();
    for k in [10, 9] {
        fs::copy(
            frames.join("particles_0001.xyz"),
            loose.join(format!("f{k}.xyz")),
        )
        .unwrap();
    }
    let out = ok(&sph(&[
        "mesh",
        loose.join("f{}.xyz").to_str().unwrap(),
        loose.join("m{}.obj").to_str().unwrap(),
        "--backend",
        "cpu",
        "--spacing",
        "0.02",
    ]));
    assert!(
        out.find("f9.xyz").unwrap() < out.find("f10.xyz").unwrap(),
        "{out}"
    );
    closed(&read_obj_file(&loose.join("m9.obj")).unwrap(), "m9");
    closed(&read_obj_file(&loose.join("m10.obj")).unwrap(), "m10");

    // Mismatched patterns, no match, a `{}` in a folder, a mesh over its own particles:
    // refused before any file is written.
    let before = names(&meshes);
    let one_out = meshes.join("single.obj");
    let e = fails(&sph(&["mesh", pattern, one_out.to_str().unwrap()]));
    assert!(e.contains("needs a `{}` too"), "{e}");
    let frame = frames.join("particles_0000.xyz");
    let e = fails(&sph(&[
        "mesh",
        frame.to_str().unwrap(),
        out_pattern.to_str().unwrap(),
    ]));
    assert!(e.contains("is one file"), "{e}");
    let e = fails(&sph(&[
        "mesh",
        frames.join("nothing_{}.xyz").to_str().unwrap(),
        out_pattern.to_str().unwrap(),
    ]));
    assert!(
        e.contains("no file in") && e.contains("nothing_{}.xyz"),
        "{e}"
    );
    let e = fails(&sph(&[
        "mesh",
        dir.join("{}").join("particles_{}.xyz").to_str().unwrap(),
        out_pattern.to_str().unwrap(),
    ]));
    assert!(e.contains("only in the file name"), "{e}");
    let e = fails(&sph(&[
        "mesh",
        pattern,
        dir.join("no_such_folder")
            .join("m_{}.obj")
            .to_str()
            .unwrap(),
    ]));
    assert!(
        e.contains("no_such_folder") && e.contains("does not exist"),
        "{e}"
    );
    let e = fails(&sph(&[
        "mesh",
        frame.to_str().unwrap(),
        dir.join("no_such_folder").join("one.obj").to_str().unwrap(),
    ]));
    assert!(e.contains("does not exist"), "{e}");
    let ply_frames = dir.join("ply");
    run(&ply_frames, &[]);
    let own = ply_frames.join("particles_{}.ply");
    let e = fails(&sph(&[
        "mesh",
        own.to_str().unwrap(),
        own.to_str().unwrap(),
        "--backend",
        "cpu",
    ]));
    assert!(e.contains("overwrite its own particle file"), "{e}");
    assert!(read_particles_file(&ply_frames.join("particles_0000.ply")).is_ok());
    assert_eq!(names(&meshes), before);
}

#[test]
fn run_writes_binary_ply_meshes_with_mesh_format_ply() {
    let (o, p) = (scratch("run-mesh-obj"), scratch("run-mesh-ply"));
    let so = run(&o, &["--mesh"]);
    let sp = run(&p, &["--mesh", "--mesh-format", "ply"]);
    assert_eq!(so["mesh_format"], "obj");
    assert_eq!(sp["mesh_format"], "ply");
    assert_eq!(sp["mesh_files"], 3);
    for k in 0..=2 {
        let obj = read_obj_file(&o.join(format!("mesh_{k:04}.obj"))).unwrap();
        let path = p.join(format!("mesh_{k:04}.ply"));
        assert!(!p.join(format!("mesh_{k:04}.obj")).exists());
        // Same run, same mesh: the PLY's vertices are the OBJ's, its face count the OBJ's.
        let ply = read_particles_file(&path).unwrap();
        assert_eq!(ply.pos, obj.positions, "frame {k}");
        let (_, faces) = ply_header_and_faces(&path);
        assert_eq!(faces, obj.triangle_count(), "frame {k}");
        let obj_bytes = fs::metadata(o.join(format!("mesh_{k:04}.obj")))
            .unwrap()
            .len();
        assert!(
            fs::metadata(&path).unwrap().len() < obj_bytes / 2,
            "frame {k}"
        );
    }
    // The format alone, without --mesh, is a mistake worth saying.
    let e = sph(&["run", "--mesh-format", "ply", "--frames", "1"]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("--mesh"));
}
