//! `sph mesh`: the surface mesh of an existing particle file (a frame of `sph run`, or another
//! tool's PLY with `x y z`), or of a whole sequence of them (`particles_{}.ply`), on the CPU
//! reference or the GPU (set up once for a sequence, its buffers reused frame to frame).

use crate::backend::BackendKind;
use anyhow::{bail, Context, Result};
use clap::Args;
use glam::Vec3;
use sph_core::io::{read_particles_file, read_vtk_particles_file, read_xyz_file};
use sph_core::measures;
use sph_core::surface::{reconstruct, surface_grid, Mesh, SurfaceParams};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{GpuContext, Pipelines};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The surface settings, in particle spacings (`sph mesh`, and `sph run --mesh`).
#[derive(Args, Clone, Copy, Debug)]
pub struct SurfaceArgs {
    /// Surface: edge of the sampling grid's cells [particle spacings; default 0.5].
    #[arg(long)]
    pub cell: Option<f32>,
    /// Surface: each particle's influence radius R [particle spacings; default 2.5].
    #[arg(long)]
    pub radius: Option<f32>,
    /// Surface: iso value of the field normalised to 1 inside the fluid [default 0.5, which
    /// encloses the fluid's volume].
    #[arg(long)]
    pub iso: Option<f32>,
}

impl SurfaceArgs {
    /// The parameters, checked.
    pub fn params(&self) -> Result<SurfaceParams> {
        let d = SurfaceParams::default();
        let p = SurfaceParams {
            cell: self.cell.unwrap_or(d.cell),
            radius: self.radius.unwrap_or(d.radius),
            iso: self.iso.unwrap_or(d.iso),
        };
        p.validate()?;
        Ok(p)
    }
}

#[derive(Args, Debug)]
pub struct MeshArgs {
    /// Particle file: PLY (a vertex element with x y z), binary legacy VTK, or raw XYZ
    /// (little-endian f32 triplets), by extension. A `{}` in the file name (as in
    /// `particles_{}.ply` or splashsurf's `frame_{}.xyz`) meshes every file it matches, a
    /// number standing for the `{}`, in frame order.
    pub particles: PathBuf,
    /// Mesh to write: `.obj` (v, vn, f a//a) or `.ply` (binary); written atomically. For a
    /// sequence it holds a `{}` too (`mesh_{}.obj`), which gets each frame's number as written.
    pub output: PathBuf,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// The particles' lattice spacing Δx [m]; the unit of --cell and --radius. Default: the
    /// spacing `sph run` writes into its PLY and VTK frames (for XYZ frames, into the
    /// summary.json beside them), else the median distance to the nearest neighbour.
    #[arg(long)]
    pub spacing: Option<f32>,
    /// Where to compute the mesh.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendKind,
}

/// Meshes on the GPU, pipelines compiled once.
pub struct GpuMesher {
    ctx: GpuContext,
    surface: GpuSurface,
}

impl GpuMesher {
    pub fn new(ctx: GpuContext) -> Self {
        let pipelines = Pipelines::new(&ctx.device);
        let surface = GpuSurface::new(&ctx.device, &SurfacePipelines::new(&ctx.device, &pipelines));
        Self { ctx, surface }
    }

    pub fn adapter(&self) -> String {
        sph_wgpu::context::describe(&self.ctx.info)
    }

    pub fn mesh(&mut self, pos: &[Vec3], spacing: f32, params: &SurfaceParams) -> Result<Mesh> {
        Ok(self
            .surface
            .reconstruct(&self.ctx.device, &self.ctx.queue, pos, spacing, params)?)
    }
}

/// Positions of a particle file, by its extension, and the spacing it gives, with where that
/// came from.
fn read_positions(path: &Path) -> Result<(Vec<Vec3>, Option<(f32, &'static str)>)> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let from_file = |s: Option<f32>| s.map(|s| (s, "from the file"));
    Ok(match ext.as_str() {
        "vtk" => {
            let p = read_vtk_particles_file(path)?;
            (p.pos, from_file(p.spacing))
        }
        "xyz" => (
            read_xyz_file(path)?,
            spacing_beside(path).map(|s| (s, "from the summary.json beside it")),
        ),
        _ => {
            let p = read_particles_file(path)?;
            (p.pos, from_file(p.spacing))
        }
    })
}

/// The spacing in the summary.json of the `sph run` that wrote the XYZ frames in the folder
/// of `xyz` (raw positions carry nothing else).
fn spacing_beside(xyz: &Path) -> Option<f32> {
    let text = std::fs::read_to_string(folder_of(xyz).join("summary.json")).ok()?;
    let summary: serde_json::Value = serde_json::from_str(&text).ok()?;
    if summary["particle_format"] != "xyz" {
        return None;
    }
    let s = summary["spacing"].as_f64()? as f32;
    sph_core::io::spacing::plausible(s).then_some(s)
}

/// Writes `mesh` as OBJ or binary PLY, by the extension of `path`.
pub fn write_mesh(path: &Path, mesh: &Mesh, comments: &[&str]) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "obj" => sph_core::io::write_obj_file(path, mesh, comments)?,
        "ply" => sph_core::io::write_mesh_ply_file(path, mesh, comments)?,
        _ => bail!(
            "cannot tell the mesh format of {}: name it .obj or .ply",
            path.display()
        ),
    }
    Ok(())
}

/// Where meshes are made: chosen once, the GPU's pipelines and buffers kept across frames.
enum Mesher {
    Cpu,
    Gpu(Box<GpuMesher>),
}

impl Mesher {
    fn new(backend: BackendKind) -> Result<Self> {
        Ok(match backend {
            BackendKind::Cpu => Self::Cpu,
            BackendKind::Gpu => Self::Gpu(Box::new(GpuMesher::new(sph_wgpu::create_headless()?))),
            BackendKind::Auto => match crate::backend::auto_context("meshing") {
                Some(ctx) => Self::Gpu(Box::new(GpuMesher::new(ctx))),
                None => Self::Cpu,
            },
        })
    }

    fn adapter(&self) -> String {
        match self {
            Self::Cpu => crate::backend::cpu_adapter(),
            Self::Gpu(g) => g.adapter(),
        }
    }

    fn mesh(&mut self, pos: &[Vec3], spacing: f32, params: &SurfaceParams) -> Result<Mesh> {
        match self {
            Self::Cpu => Ok(reconstruct(pos, spacing, params)?),
            Self::Gpu(g) => g.mesh(pos, spacing, params),
        }
    }
}

/// The `{}` that names a sequence of frames, as in splashsurf's `frame_{}.xyz`.
const FRAME: &str = "{}";

/// The files a pattern with one `{}` in its file name matches, the `{}` standing for a
/// number: (the number as written, the file), in frame order.
fn frames_matching(pattern: &Path) -> Result<Vec<(String, PathBuf)>> {
    let name = pattern
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| n.matches(FRAME).count() == 1)
        .with_context(|| {
            format!(
                "{}: a sequence needs one `{FRAME}` in the file name (as in particles_{FRAME}.ply)",
                pattern.display()
            )
        })?;
    let (prefix, suffix) = name.split_once(FRAME).expect("one `{}`");
    let dir = folder_of(pattern);
    if dir.to_string_lossy().contains(FRAME) {
        bail!(
            "{}: `{FRAME}` may stand only in the file name, not in a folder",
            pattern.display()
        );
    }
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    let mut frames = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let file = entry.file_name();
        let Some(file) = file.to_str() else { continue };
        let number = file
            .strip_prefix(prefix)
            .and_then(|rest| rest.strip_suffix(suffix))
            .filter(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if let Some(number) = number {
            frames.push((number.to_owned(), dir.join(file)));
        }
    }
    if frames.is_empty() {
        bail!(
            "no file in {} matches {name} (`{FRAME}` standing for a frame number)",
            dir.display()
        );
    }
    // By value, then as written: 9 before 10, and 007 beside 7 in a fixed order.
    frames.sort_by(|a, b| {
        let value = |n: &str| n.trim_start_matches('0').len();
        (value(&a.0), a.0.trim_start_matches('0'), &a.0).cmp(&(
            value(&b.0),
            b.0.trim_start_matches('0'),
            &b.0,
        ))
    });
    Ok(frames)
}

/// The output name of one frame: every `{}` of the pattern replaced by its number.
fn frame_output(pattern: &Path, number: &str) -> PathBuf {
    PathBuf::from(pattern.to_string_lossy().replace(FRAME, number))
}

/// True when `a` and `b` are one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The folder a file name lies in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Refuses an output whose folder does not exist, before any particle is read.
fn check_folder(output: &Path) -> Result<()> {
    let dir = folder_of(output);
    if !dir.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist",
            output.display(),
            dir.display()
        );
    }
    Ok(())
}

/// What one mesh took, for the sequence's totals.
#[derive(Default)]
struct Spent {
    read_s: f64,
    mesh_s: f64,
    write_s: f64,
}

/// Meshes one particle file into `output`; `verbose` prints the grid and settings first.
fn mesh_file(
    particles: &Path,
    output: &Path,
    args: &MeshArgs,
    params: &SurfaceParams,
    mesher: &mut Option<Mesher>,
    verbose: bool,
) -> Result<Spent> {
    let t = Instant::now();
    let (pos, noted) = read_positions(particles)
        .with_context(|| format!("cannot read particles from {}", particles.display()))?;
    let read_s = t.elapsed().as_secs_f64();
    let (spacing, how) = match (args.spacing, noted) {
        (Some(s), _) => (s, "given"),
        (None, Some(noted)) => noted,
        (None, None) => (
            measures::estimate_spacing(&pos).with_context(|| {
                format!(
                    "{} holds {} particles: too few to estimate their spacing; pass --spacing",
                    particles.display(),
                    pos.len()
                )
            })?,
            "estimated: median nearest-neighbour distance",
        ),
    };
    let grid = surface_grid(&pos, spacing, params)
        .with_context(|| format!("cannot mesh {}", particles.display()))?;
    if verbose {
        println!(
            "sph mesh: {} particles from {} (read in {read_s:.2} s), spacing {spacing} m ({how})",
            pos.len(),
            particles.display()
        );
        if let Some(g) = grid {
            println!(
                "  radius {} Δx, cell {} Δx, iso {}: grid {}×{}×{} points",
                params.radius, params.cell, params.iso, g.dims.x, g.dims.y, g.dims.z
            );
        }
    }
    // The backend is set up after the first file reads, so a bad file fails before any GPU.
    let mesher = match mesher {
        Some(m) => m,
        None => mesher.insert(Mesher::new(args.backend)?),
    };
    let t = Instant::now();
    let m = mesher
        .mesh(&pos, spacing, params)
        .with_context(|| format!("cannot mesh {}", particles.display()))?;
    let mesh_s = t.elapsed().as_secs_f64();
    let adapter = mesher.adapter();
    let c = [
        format!("surface of {}", particles.display()),
        format!("spacing {spacing} m"),
        format!(
            "radius {} cell {} iso {} (spacings)",
            params.radius, params.cell, params.iso
        ),
        format!("adapter {adapter}"),
    ];
    let c: Vec<&str> = c.iter().map(String::as_str).collect();
    let t = Instant::now();
    write_mesh(output, &m, &c)?;
    let write_s = t.elapsed().as_secs_f64();
    let closed = match m.check_closed_manifold() {
        Ok(()) => "closed manifold".to_owned(),
        Err(e) => format!("NOT closed: {e}"),
    };
    if verbose {
        println!(
            "  {} vertices, {} triangles, volume {:.6e} m³, {closed} ({mesh_s:.3} s on {adapter})",
            m.positions.len(),
            m.triangle_count(),
            m.volume(),
        );
        println!("  wrote {}", output.display());
    } else {
        println!(
            "  {} -> {}: {} particles, {} vertices, {} triangles, volume {:.6e} m³, {closed} ({mesh_s:.3} s)",
            particles.display(),
            output.display(),
            pos.len(),
            m.positions.len(),
            m.triangle_count(),
            m.volume(),
        );
    }
    Ok(Spent {
        read_s,
        mesh_s,
        write_s,
    })
}

pub fn mesh(args: MeshArgs) -> Result<()> {
    let params = args.surface.params()?;
    // Refuse a bad output name before any work.
    let ext = args
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("obj" | "ply")) {
        bail!(
            "cannot tell the mesh format of {}: name it .obj or .ply",
            args.output.display()
        );
    }
    let sequence = args.particles.to_string_lossy().contains(FRAME);
    let numbered = args.output.to_string_lossy().contains(FRAME);
    let mut mesher = None;
    if !sequence {
        if numbered {
            bail!(
                "{} numbers its frames with `{FRAME}` but {} is one file: give the particles as a sequence too (particles_{FRAME}.ply)",
                args.output.display(),
                args.particles.display()
            );
        }
        if same_file(&args.particles, &args.output) {
            bail!(
                "{}: the mesh would overwrite its own particle file",
                args.output.display()
            );
        }
        check_folder(&args.output)?;
        mesh_file(
            &args.particles,
            &args.output,
            &args,
            &params,
            &mut mesher,
            true,
        )?;
        return Ok(());
    }
    if !numbered {
        bail!(
            "{} is a sequence: the output needs a `{FRAME}` too, for each frame's number (mesh_{FRAME}.obj)",
            args.particles.display()
        );
    }
    let frames = frames_matching(&args.particles)?;
    let jobs: Vec<(PathBuf, PathBuf)> = frames
        .iter()
        .map(|(number, input)| (input.clone(), frame_output(&args.output, number)))
        .collect();
    // Every name checked before the first mesh, so a clash costs no work and no file.
    for (input, output) in &jobs {
        if same_file(input, output) {
            bail!(
                "{}: the mesh would overwrite its own particle file",
                output.display()
            );
        }
        check_folder(output)?;
    }
    println!(
        "sph mesh: {} frames matching {}, radius {} Δx, cell {} Δx, iso {}",
        jobs.len(),
        args.particles.display(),
        params.radius,
        params.cell,
        params.iso
    );
    let t = Instant::now();
    let mut total = Spent::default();
    for (input, output) in &jobs {
        let s = mesh_file(input, output, &args, &params, &mut mesher, false)?;
        total.read_s += s.read_s;
        total.mesh_s += s.mesh_s;
        total.write_s += s.write_s;
    }
    println!(
        "  {} meshes in {:.2} s on {}: read {:.2} s, mesh {:.2} s, write {:.2} s",
        jobs.len(),
        t.elapsed().as_secs_f64(),
        mesher.as_ref().map_or_else(String::new, Mesher::adapter),
        total.read_s,
        total.mesh_s,
        total.write_s
    );
    Ok(())
}
