//! On the adapter there is (lavapipe on a machine without a GPU): the renderer's pictures mean
//! something, the binary's headless screenshot is a PNG of the requested size, `o`'s export
//! writes numbered closed meshes, and the failures without adapter or display say what to do.

use glam::{Mat4, Vec3, Vec4Swizzles};
use sph_viewer::camera::OrbitCamera;
use sph_viewer::export::export_surface;
use sph_viewer::offscreen::{render_image, FORMAT};
use sph_viewer::{Image, Renderer, Style, ViewUniforms};
use sph_wgpu::sph_core::scene::Scene;
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{context, GpuContext, GpuParticle, Pipelines, Simulation};
use std::path::PathBuf;
use std::process::Command;
use wgpu::util::DeviceExt;

fn gpu() -> GpuContext {
    let _ = env_logger::builder().is_test(true).try_init();
    let ctx = context::create_headless()
        .unwrap_or_else(|e| panic!("the render tests need an adapter: {e}"));
    context::panic_on_uncaptured_errors(&ctx.device);
    ctx
}

/// Still water of about `particles` particles, stepped `submits` times `steps` steps (one
/// submission each, so that none takes long on a software adapter).
fn still_water(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    particles: usize,
    steps: u32,
    submits: u32,
) -> Simulation {
    let scene = Scene::builtin("still_water")
        .unwrap()
        .with_particles(particles);
    let mut sim = Simulation::new(&ctx.device, pipelines, &scene).unwrap();
    for _ in 0..submits {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        sim.step(&mut enc, steps);
        ctx.queue.submit([enc.finish()]);
    }
    sim
}

/// The GPU mesher on `ctx`'s device.
fn gpu_mesher(ctx: &GpuContext, pipelines: &Pipelines) -> GpuSurface {
    GpuSurface::new(
        &ctx.device,
        &SurfacePipelines::new(&ctx.device, pipelines).unwrap(),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-viewer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn decode_png(path: &std::path::Path) -> Image {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    Image {
        width: info.width,
        height: info.height,
        rgba: buf,
    }
}

/// Water at rest is drawn blue (the slow end of the speed ramp): blue well above red.
fn is_fluid(p: [u8; 4]) -> bool {
    p[2] as i32 - p[0] as i32 > 25
}

/// Fractions of background and of fluid pixels in rows y0..y1, columns x0..x1 (fractions of
/// the image's size).
fn fractions(img: &Image, bg: [u8; 4], rows: (f32, f32), cols: (f32, f32)) -> (f64, f64) {
    let (mut n, mut nbg, mut nfluid) = (0, 0, 0);
    let ys = (rows.0 * img.height as f32) as u32..(rows.1 * img.height as f32) as u32;
    for y in ys {
        for x in (cols.0 * img.width as f32) as u32..(cols.1 * img.width as f32) as u32 {
            let p = img.pixel(x, y);
            n += 1;
            nbg += (p == bg) as u32;
            nfluid += is_fluid(p) as u32;
        }
    }
    (nbg as f64 / n as f64, nfluid as f64 / n as f64)
}

/// `sph-viewer --screenshot path` of still water (1500 particles) after `steps` steps, at
/// `size`, with `extra` flags; its standard output, after checking it succeeded.
fn screenshot_still_water(
    path: &std::path::Path,
    steps: &str,
    size: &str,
    extra: &[&str],
) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sph-viewer"))
        .args([
            "--scene",
            "still_water",
            "--particles",
            "1500",
            "--steps",
            steps,
        ])
        .args(["--size", size])
        .args(extra)
        .arg("--screenshot")
        .arg(path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn screenshot_of_settled_still_water_shows_a_shaded_pool_below_empty_space() {
    let dir = temp_dir("screenshot");
    let path = dir.join("still_water.png");
    let stdout = screenshot_still_water(&path, "400", "320x200", &[]);
    assert!(stdout.contains("400 steps"), "{stdout}");
    // Written by rename: no temporary file is left beside it.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["still_water.png"]);

    let img = decode_png(&path);
    assert_eq!((img.width, img.height), (320, 200));
    let bg = img.pixel(0, 0);
    assert!(bg[..3].iter().all(|&c| c < 40), "background {bg:?}");
    assert_eq!(img.pixel(img.width - 1, img.height - 1), bg);

    // The box is twice as tall as the pool: the top fifth of the picture is empty space (a
    // few pixels of the box's edges), and none of it water.
    let (bg_top, fluid_top) = fractions(&img, bg, (0.0, 0.2), (0.0, 1.0));
    assert!(bg_top > 0.95, "top: {bg_top:.3} background");
    assert_eq!(fluid_top, 0.0, "top: {fluid_top:.4} fluid");
    // The middle of the lower part is water.
    let (bg_low, fluid_low) = fractions(&img, bg, (0.6, 0.85), (0.4, 0.6));
    assert!(
        fluid_low > 0.9,
        "lower part: {fluid_low:.3} fluid, {bg_low:.3} background"
    );

    // Shaded spheres, not flat discs: many distinct colours among the water's pixels.
    let mut colours: Vec<[u8; 4]> = img
        .rgba
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .filter(|&p| is_fluid(p))
        .collect();
    let fluid_pixels = colours.len();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 500,
        "{} distinct colours in {fluid_pixels} fluid pixels",
        colours.len()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The eye ray through pixel (x, y): origin and direction in world space.
fn pixel_ray(inv: Mat4, w: u32, h: u32, x: u32, y: u32) -> (Vec3, Vec3) {
    let ndc_x = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f32 + 0.5) / h as f32 * 2.0;
    let near = inv * glam::Vec4::new(ndc_x, ndc_y, 0.0, 1.0);
    let far = inv * glam::Vec4::new(ndc_x, ndc_y, 1.0, 1.0);
    let (a, b) = (near.xyz() / near.w, far.xyz() / far.w);
    (a, (b - a).normalize())
}

fn hit(origin: Vec3, dir: Vec3, center: Vec3, r: f32) -> Option<f32> {
    let oc = center - origin;
    let b = dir.dot(oc);
    let disc = b * b - (oc.length_squared() - r * r);
    (disc >= 0.0).then(|| b - disc.sqrt())
}

#[test]
fn the_early_depth_test_draws_the_same_picture_as_the_late_one() {
    // Piled spheres, most hidden behind nearer ones: the early test may skip their shading
    // only because the depth each writes lies behind its quad; were that not so, a hidden
    // sphere's pixels would show through or a visible one's be lost.
    let ctx = gpu();
    assert!(
        ctx.device
            .features()
            .contains(wgpu::Features::SHADER_EARLY_DEPTH_TEST),
        "the headless device asks for early depth tests where the adapter has them (Vulkan does)"
    );
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let sim = still_water(&ctx, &pipelines, 3000, 40, 2);
    let (w, h) = (320, 200);
    let early = Renderer::new(&ctx.device, FORMAT);
    assert!(early.early_depth());
    let late = Renderer::with_early_depth(&ctx.device, FORMAT, false);
    assert!(!late.early_depth());
    let style = Style::for_simulation(&sim);
    let p = sim.params();
    let mut camera = OrbitCamera::framing(p.box_min, p.box_max, w as f32 / h as f32);
    let mut fluid = 0;
    for (yaw, zoom) in [(0.0, 1.0), (0.9, 0.6), (2.4, 0.35)] {
        camera.yaw = yaw;
        camera.distance *= zoom;
        let uniforms = ViewUniforms::for_simulation(&camera, w as f32 / h as f32, &sim, &style);
        let draw = |r: &Renderer| {
            let b = r.bind_simulation(&ctx.device, &sim).unwrap();
            render_image(&ctx.device, &ctx.queue, r, &b, &uniforms, w, h).unwrap()
        };
        let (a, b) = (draw(&early), draw(&late));
        let differ = a
            .rgba
            .chunks(4)
            .zip(b.rgba.chunks(4))
            .filter(|(x, y)| x != y)
            .count();
        assert_eq!(differ, 0, "yaw {yaw}: {differ} pixels differ");
        fluid += a
            .rgba
            .chunks(4)
            .filter(|p| is_fluid([p[0], p[1], p[2], p[3]]))
            .count();
    }
    assert!(fluid > 20_000, "{fluid} fluid pixels over the three views");
}

#[test]
fn overlapping_spheres_cut_each_other_where_their_surfaces_meet() {
    // A still (blue) sphere and a fast (red) one a little behind it and to the right. A flat
    // sprite depth would put the blue one in front wherever the two overlap; the true sphere
    // depth shows the red one beyond the curve where its surface comes nearer.
    let ctx = gpu();
    let r = 0.1;
    let blue = Vec3::new(0.0, 0.0, 0.0);
    let red = Vec3::new(0.8 * r, 0.0, -0.3 * r);
    let particles = [
        GpuParticle::new(blue, Vec3::ZERO, 0),
        GpuParticle::new(red, Vec3::new(10.0, 0.0, 0.0), 1),
    ];
    let buffer = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test.particles"),
            contents: bytemuck::cast_slice(&particles),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let renderer = Renderer::new(&ctx.device, FORMAT);
    let binding = renderer.bind(&ctx.device, &buffer, 2).unwrap();
    let (w, h) = (200, 200);
    let camera = OrbitCamera {
        target: Vec3::new(0.4 * r, 0.0, 0.0),
        distance: 1.0,
        yaw: 0.0,
        pitch: 0.0,
        fov_y: 0.3,
    };
    let style = Style {
        color_mode: sph_viewer::ColorMode::Speed,
        speed_max: 10.0,
        density_range: 1.0,
        radius: r,
        rest_density: 1000.0,
    };
    let box_far = Vec3::splat(-5.0);
    let uniforms = ViewUniforms::new(&camera, 1.0, box_far, box_far, &style);
    let img = render_image(
        &ctx.device,
        &ctx.queue,
        &renderer,
        &binding,
        &uniforms,
        w,
        h,
    )
    .unwrap();
    let inv = (camera.proj(1.0) * camera.view()).inverse();
    let (mut both, mut agree, mut red_in_front, mut blue_in_front) = (0, 0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = pixel_ray(inv, w, h, x, y);
            let (Some(tb), Some(tr)) = (hit(o, d, blue, r), hit(o, d, red, r)) else {
                continue;
            };
            // Pixels near the cut or near an outline may go either way.
            if (tb - tr).abs() < 0.05 * r {
                continue;
            }
            let p = img.pixel(x, y);
            let seen_red = p[0] > p[2];
            both += 1;
            let expect_red = tr < tb;
            agree += (seen_red == expect_red) as u32;
            red_in_front += expect_red as u32;
            blue_in_front += !expect_red as u32;
        }
    }
    assert!(
        red_in_front > 100 && blue_in_front > 100,
        "{red_in_front} {blue_in_front}"
    );
    assert!(
        agree as f64 > 0.98 * both as f64,
        "{agree} of {both} overlap pixels show the nearer surface"
    );
}

#[test]
fn exports_count_up_and_are_closed_meshes_of_the_pool() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let sim = still_water(&ctx, &pipelines, 1000, 10, 1);
    let dir = temp_dir("export");
    let mut lines = Vec::new();
    let mut mesher = gpu_mesher(&ctx, &pipelines);
    let first = export_surface(&ctx.device, &ctx.queue, &sim, &mut mesher, &dir, |l| {
        lines.push(l.to_owned())
    })
    .unwrap();
    let second = export_surface(&ctx.device, &ctx.queue, &sim, &mut mesher, &dir, |_| {}).unwrap();
    assert_eq!(first.path, dir.join("000.obj"));
    assert_eq!(second.path, dir.join("001.obj"));
    assert_eq!(first.particles, sim.len());
    assert_eq!(lines.len(), 3, "{lines:?}");
    assert!(lines[2].contains("000.obj"));
    let mesh = sph_wgpu::sph_core::io::read_obj_file(&first.path).unwrap();
    assert_eq!(mesh.positions.len(), first.vertices);
    assert!(mesh.is_closed_manifold());
    // The pool, 0.2 m × 0.1 m × 0.1 m: its free surface at 0.1 m, and its volume less what
    // the metaballs round off its edges and corners (a fifth for a block only 8 spacings
    // deep at 1000 particles).
    let top = mesh.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    assert!((0.09..0.115).contains(&top), "surface at {top} m");
    let v = mesh.volume();
    assert!((0.7..1.05).contains(&(v / 0.002)), "volume {v} m³");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `command`, checks that it failed, and gives its standard error.
fn failure(command: &mut Command) -> String {
    let out = command.output().unwrap();
    assert!(!out.status.success());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn without_an_adapter_the_screenshot_fails_and_says_what_to_install() {
    // No DX12 backend exists on this platform, so wgpu finds no adapter.
    if cfg!(windows) {
        return;
    }
    let stderr = failure(
        Command::new(env!("CARGO_BIN_EXE_sph-viewer"))
            .env("WGPU_BACKEND", "dx12")
            .args(["--screenshot", "unused.png", "--steps", "1"]),
    );
    assert!(stderr.contains("no GPU adapter"), "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert!(stderr.contains("--backend cpu"), "{stderr}");
    assert!(!std::path::Path::new("unused.png").exists());
}

#[test]
fn without_a_display_the_window_fails_and_names_the_headless_screenshot() {
    let stderr = failure(
        Command::new(env!("CARGO_BIN_EXE_sph-viewer"))
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .args(["--scene", "still_water", "--particles", "500"]),
    );
    assert!(stderr.contains("no display"), "{stderr}");
    assert!(stderr.contains("--screenshot"), "{stderr}");
}

#[test]
fn frames_from_cpu_particles_match_frames_from_the_gpu_buffer() {
    // The same particles drawn twice: straight from the simulation's state buffer, and read
    // back, then uploaded as a CPU solver's snapshot would be. Only velocities differ (v^n
    // read back against v^{n-1/2} in the buffer), so colours agree up to a shade.
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let sim = still_water(&ctx, &pipelines, 1500, 50, 1);
    let mut frames = sph_viewer::FrameWriter::new(&ctx.device, sim.params(), 240, 160);
    let direct = frames
        .render_simulation(&ctx.device, &ctx.queue, &sim)
        .unwrap();
    let snap = sim.read_particles(&ctx.device, &ctx.queue).unwrap();
    let uploaded = frames
        .render_snapshot(&ctx.device, &ctx.queue, &snap)
        .unwrap();
    assert_eq!((uploaded.width, uploaded.height), (240, 160));
    let close = direct
        .rgba
        .chunks_exact(4)
        .zip(uploaded.rgba.chunks_exact(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| x.abs_diff(*y) <= 6))
        .count();
    let total = (240 * 160) as f64;
    assert!(
        close as f64 > 0.99 * total,
        "{close} of {total} pixels agree"
    );
    let fluid = direct
        .rgba
        .chunks_exact(4)
        .filter(|c| is_fluid([c[0], c[1], c[2], c[3]]))
        .count();
    assert!(fluid as f64 > 0.1 * total, "{fluid} fluid pixels");
    // A smaller frame after a larger one reuses the upload buffer.
    let few = sph_wgpu::sph_core::reference::ParticleSnapshot {
        pos: snap.pos[..10].to_vec(),
        vel: snap.vel[..10].to_vec(),
        density: snap.density[..10].to_vec(),
        pressure: snap.pressure[..10].to_vec(),
        neighbours: snap.neighbours[..10].to_vec(),
    };
    let sparse = frames
        .render_snapshot(&ctx.device, &ctx.queue, &few)
        .unwrap();
    let sparse_fluid = sparse
        .rgba
        .chunks_exact(4)
        .filter(|c| is_fluid([c[0], c[1], c[2], c[3]]))
        .count();
    assert!(
        sparse_fluid > 0 && sparse_fluid < fluid / 20,
        "{sparse_fluid}"
    );
}

/// Mean colour difference of horizontally adjacent pixels in a region (fractions of the size).
fn roughness(img: &Image, rows: (f32, f32), cols: (f32, f32)) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for y in (rows.0 * img.height as f32) as u32..(rows.1 * img.height as f32) as u32 {
        for x in (cols.0 * img.width as f32) as u32..(cols.1 * img.width as f32) as u32 - 1 {
            let (a, b) = (img.pixel(x, y), img.pixel(x + 1, y));
            sum += (0..3)
                .map(|c| (a[c] as f64 - b[c] as f64).abs())
                .sum::<f64>();
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn the_surface_view_draws_the_gpu_mesh_where_the_particles_are_smooth_and_closed() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let sim = still_water(&ctx, &pipelines, 1500, 100, 4);
    let (w, h) = (320, 200);
    let particles = sph_viewer::snapshot(&ctx.device, &ctx.queue, &sim, w, h, None, None).unwrap();
    let mut mesher = gpu_mesher(&ctx, &pipelines);
    let params = sph_wgpu::sph_core::surface::SurfaceParams::default();
    let surface = sph_viewer::snapshot_surface(
        &ctx.device,
        &ctx.queue,
        &sim,
        &mut mesher,
        &params,
        w,
        h,
        None,
    )
    .unwrap();
    let stats = mesher.last_stats().unwrap();
    assert!(stats.triangles > 1000, "{stats:?}");
    // The mesh drawn is the surface of these particles: the same mesh read back is closed.
    let mesh = mesher
        .reconstruct_simulation(&ctx.device, &ctx.queue, &sim, &params)
        .unwrap();
    assert_eq!(mesh.triangle_count() as u32, stats.triangles);
    assert!(mesh.is_closed_manifold());

    let bg = surface.pixel(0, 0);
    assert_eq!(bg, particles.pixel(0, 0), "one background");
    // Where the particles' picture has water, so has the surface's; above it neither has.
    let (bg_top, fluid_top) = fractions(&surface, bg, (0.0, 0.2), (0.0, 1.0));
    assert!(
        bg_top > 0.95 && fluid_top == 0.0,
        "top: {bg_top} {fluid_top}"
    );
    let low = ((0.6, 0.85), (0.4, 0.6));
    let (_, fluid_low) = fractions(&surface, bg, low.0, low.1);
    assert!(fluid_low > 0.9, "lower part: {fluid_low:.3} fluid");
    let area = |img: &Image| {
        img.rgba
            .chunks_exact(4)
            .filter(|p| is_fluid([p[0], p[1], p[2], p[3]]))
            .count() as f64
    };
    let ratio = area(&surface) / area(&particles);
    assert!(
        (0.8..1.25).contains(&ratio),
        "water area, surface / particles: {ratio:.3}"
    );
    // A smooth surface, not a heap of spheres: neighbouring pixels differ far less.
    let (rs, rp) = (
        roughness(&surface, low.0, low.1),
        roughness(&particles, low.0, low.1),
    );
    assert!(
        rs < 0.5 * rp,
        "roughness: surface {rs:.2}, particles {rp:.2}"
    );
}

#[test]
fn screenshot_with_surface_renders_the_mesh() {
    let dir = temp_dir("screenshot-surface");
    let path = dir.join("surface.png");
    let stdout = screenshot_still_water(&path, "20", "160x100", &["--surface"]);
    let triangles: u32 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("sph-viewer: surface of "))
        .and_then(|l| l.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(triangles > 1000, "{stdout}");
    let img = decode_png(&path);
    assert_eq!((img.width, img.height), (160, 100));
    let (_, fluid_low) = fractions(&img, img.pixel(0, 0), (0.6, 0.85), (0.4, 0.6));
    assert!(fluid_low > 0.9, "{fluid_low}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_surface_past_the_binding_limit_is_refused_before_binding() {
    let ctx = gpu();
    let renderer = Renderer::new(&ctx.device, FORMAT);
    let buffer = |label| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: 64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let (p, n, i) = (buffer("p"), buffer("n"), buffer("i"));
    let limit = ctx.device.limits().max_storage_buffer_binding_size;
    let too_many = u32::try_from(limit / 12 + 1).unwrap_or(u32::MAX);
    let mesh = sph_wgpu::GpuMesh {
        positions: &p,
        normals: &n,
        indices: &i,
        vertices: 4,
        triangles: too_many,
    };
    let e = renderer.bind_surface(&ctx.device, &mesh).unwrap_err();
    assert!(
        matches!(e, sph_viewer::RenderError::SurfaceTooLarge { triangles, .. } if triangles == too_many),
        "{e}"
    );
    assert!(
        e.to_string().contains("max_storage_buffer_binding_size"),
        "{e}"
    );
    // What fits is bound.
    let small = sph_wgpu::GpuMesh {
        triangles: 1,
        ..mesh
    };
    assert_eq!(
        renderer
            .bind_surface(&ctx.device, &small)
            .unwrap()
            .triangles(),
        1
    );
}

#[test]
fn the_headless_frame_loop_steps_and_draws_every_frame() {
    use sph_viewer::frame_bench::{frame_loop, FrameView};
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut mesher = gpu_mesher(&ctx, &pipelines);
    for view in [FrameView::Particles, FrameView::Surface] {
        let mut sim = still_water(&ctx, &pipelines, 1500, 1, 1);
        let (t0, dt) = (sim.time(), sim.derived().dt as f64);
        let (frames, warmup, substeps) = (4, 1, 3);
        let m = (view == FrameView::Surface).then_some(&mut mesher);
        let t = frame_loop(
            &ctx.device,
            &ctx.queue,
            &mut sim,
            m,
            view,
            frames,
            warmup,
            substeps,
            (160, 90),
        )
        .unwrap();
        // The live loop and the steps-alone loop step; the paused one does not.
        let steps = 2 * (frames + warmup) * substeps as u64;
        assert!(
            (sim.time() - t0 - steps as f64 * dt).abs() < 1e-3 * dt * steps as f64,
            "{view:?}: {} s simulated, {steps} steps of {dt} s expected",
            sim.time() - t0
        );
        for l in [t.live, t.draw, t.step] {
            assert_eq!(l.frames, frames);
            assert!(l.seconds > 0.0 && l.fps().is_finite() && l.fps() > 0.0);
        }
        assert_eq!(t.substeps, substeps);
        assert!(t.early_depth);
        match view {
            FrameView::Particles => assert_eq!(t.triangles, 0),
            FrameView::Surface => assert!(t.triangles > 500, "{} triangles", t.triangles),
        }
    }
}

/// Pixels of `a` and `b` that differ, as (x, y).
fn differing(a: &Image, b: &Image) -> Vec<(u32, u32)> {
    (0..a.height)
        .flat_map(|y| (0..a.width).map(move |x| (x, y)))
        .filter(|&(x, y)| a.pixel(x, y) != b.pixel(x, y))
        .collect()
}

/// Where `p` lands in a `w` × `h` picture through `view_proj`.
fn project(view_proj: Mat4, w: u32, h: u32, p: Vec3) -> (f32, f32) {
    let c = view_proj * p.extend(1.0);
    let ndc = c.xy() / c.w;
    (
        (ndc.x + 1.0) * 0.5 * w as f32,
        (1.0 - ndc.y) * 0.5 * h as f32,
    )
}

#[test]
fn obstacles_are_drawn_where_they_stand_and_follow_their_motion() {
    use sph_viewer::obstacles::{Body, ObstacleMeshes, Opacity};
    use sph_wgpu::sph_core::geometry::{Motion, TriMesh};
    use sph_wgpu::sph_core::scene::FluidSide;
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let sim = still_water(&ctx, &pipelines, 1500, 1, 1);
    let snap = sim.read_particles(&ctx.device, &ctx.queue).unwrap();
    let p = *sim.params();
    let (w, h) = (320, 200);
    let mut frames = sph_viewer::FrameWriter::new(&ctx.device, &p, w, h);
    let bare = frames
        .render_snapshot(&ctx.device, &ctx.queue, &snap)
        .unwrap();
    // A block standing in the upper half of the box (above the pool, so nothing hides it),
    // sliding along +x at 0.2 box lengths a second.
    let size = p.box_max - p.box_min;
    let lo = p.box_min + size * Vec3::new(0.15, 0.62, 0.3);
    let hi = p.box_min + size * Vec3::new(0.35, 0.85, 0.6);
    let block = TriMesh::cuboid(lo, hi);
    let motion = Motion::Velocity {
        velocity: Vec3::new(0.2 * size.x, 0.0, 0.0),
    };
    let body = Body {
        mesh: &block,
        motion: Some(motion),
        side: FluidSide::Outside,
    };
    let meshes = ObstacleMeshes::new(&ctx.device, &[body], Opacity::Auto).unwrap();
    assert_eq!((meshes.len(), meshes.triangles()), (1, 12));
    assert_eq!(meshes.color(0).w, 1.0, "an obstacle is opaque");
    frames.set_obstacles(&ctx.device, Some(meshes));
    let camera = OrbitCamera::framing(p.box_min, p.box_max, w as f32 / h as f32);
    let vp = camera.proj(w as f32 / h as f32) * camera.view();
    let mut centres = vec![];
    for t in [0.0, 2.0] {
        frames.set_time(&ctx.queue, t);
        let img = frames
            .render_snapshot(&ctx.device, &ctx.queue, &snap)
            .unwrap();
        let changed = differing(&bare, &img);
        // The block's corners at t, projected: every changed pixel lies inside their box.
        let shift = Vec3::new(0.2 * size.x * t as f32, 0.0, 0.0);
        let corners: Vec<(f32, f32)> = (0..8)
            .map(|k| {
                let c = Vec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                );
                project(vp, w, h, c + shift)
            })
            .collect();
        let (x0, x1) = corners
            .iter()
            .fold((f32::MAX, f32::MIN), |a, c| (a.0.min(c.0), a.1.max(c.0)));
        let (y0, y1) = corners
            .iter()
            .fold((f32::MAX, f32::MIN), |a, c| (a.0.min(c.1), a.1.max(c.1)));
        let outside = changed
            .iter()
            .filter(|&&(x, y)| {
                let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
                x < x0 - 1.5 || x > x1 + 1.5 || y < y0 - 1.5 || y > y1 + 1.5
            })
            .count();
        let area = (x1 - x0) * (y1 - y0);
        assert_eq!(
            outside, 0,
            "t = {t}: {outside} changed pixels outside the block's place"
        );
        assert!(
            changed.len() as f32 > 0.4 * area,
            "t = {t}: {} pixels changed for a block covering up to {area}",
            changed.len()
        );
        // Shaded, in the body's warm grey: red above blue, unlike the water and background.
        let warm = changed.iter().filter(|&&(x, y)| {
            let q = img.pixel(x, y);
            q[0] > q[2] && q[0] > 40
        });
        assert!(warm.count() as f32 > 0.9 * changed.len() as f32);
        let n = changed.len() as f32;
        let cx = changed.iter().map(|c| c.0 as f32).sum::<f32>() / n;
        centres.push(cx);
    }
    let expect = project(
        vp,
        w,
        h,
        Vec3::new(0.5 * (lo.x + hi.x) + 0.4 * size.x, lo.y, lo.z),
    )
    .0 - project(vp, w, h, Vec3::new(0.5 * (lo.x + hi.x), lo.y, lo.z)).0;
    let moved = centres[1] - centres[0];
    assert!(
        expect > 20.0 && (moved / expect - 1.0).abs() < 0.25,
        "the block moved {moved} px on the picture, its path {expect} px"
    );
}
