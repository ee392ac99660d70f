//! `sph mesh`: the surface mesh of an existing particle file (a frame of `sph run`, or another
//! tool's PLY with `x y z`), or of a whole sequence of them (`particles_{}.ply`), on the CPU
//! reference or the GPU (set up once for a sequence, its buffers reused frame to frame).

use crate::backend::BackendKind;
use anyhow::{bail, Context, Result};
use clap::Args;
use glam::{IVec3, Vec3};
use sph_core::io::{read_particles_file, read_vtk_particles_file, read_xyz_file};
use sph_core::surface::{reconstruct, surface_grid, Mesh, SurfaceParams};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{GpuContext, Pipelines};
use std::collections::HashMap;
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
    /// `spacing` comment `sph run` writes, else the median distance to the nearest neighbour.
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

/// Positions and header comments of a particle file, by its extension.
fn read_positions(path: &Path) -> Result<(Vec<Vec3>, Vec<String>)> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    Ok(match ext.as_str() {
        "vtk" => {
            let p = read_vtk_particles_file(path)?;
            (p.pos, p.comments)
        }
        "xyz" => (read_xyz_file(path)?, Vec::new()),
        _ => {
            let p = read_particles_file(path)?;
            (p.pos, p.comments)
        }
    })
}

/// The spacing `sph run` notes in its particle files ("spacing 0.01 m": a PLY comment, or a
/// part of the VTK title, whose parts are joined by "; ").
fn spacing_comment(comments: &[String]) -> Option<f32> {
    comments.iter().flat_map(|c| c.split("; ")).find_map(|c| {
        c.strip_prefix("spacing ")
            .and_then(|s| s.trim_end_matches(" m").trim().parse::<f32>().ok())
            .filter(|s| s.is_finite() && *s > 0.0)
    })
}

/// Median distance to the nearest neighbour over (up to) 20 000 particles: Δx for a
/// lattice-like fluid, a few percent less once jittered or compressed.
pub fn estimate_spacing(pos: &[Vec3]) -> Option<f32> {
    if pos.len() < 2 {
        return None;
    }
    let (lo, hi) = pos
        .iter()
        .fold((pos[0], pos[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let ext = (hi - lo).max(Vec3::splat(1e-12));
    // Buckets of about two particles: a neighbour within one bucket is found in the 27 around.
    let bucket = (ext.x * ext.y * ext.z * 2.0 / pos.len() as f32)
        .cbrt()
        .max(ext.max_element() / 1024.0);
    let key = |p: Vec3| ((p - lo) / bucket).floor().as_ivec3();
    let mut grid: HashMap<IVec3, Vec<u32>> = HashMap::new();
    for (i, p) in pos.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i as u32);
    }
    let step = (pos.len() / 20_000).max(1);
    let mut d: Vec<f32> = (0..pos.len())
        .step_by(step)
        .filter_map(|i| {
            let k = key(pos[i]);
            let mut best = f32::INFINITY;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        for &j in grid
                            .get(&(k + IVec3::new(dx, dy, dz)))
                            .into_iter()
                            .flatten()
                        {
                            let dist = pos[j as usize].distance(pos[i]);
                            if j as usize != i && dist > 0.0 {
                                best = best.min(dist);
                            }
                        }
                    }
                }
            }
            best.is_finite().then_some(best)
        })
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f32::total_cmp);
    Some(d[d.len() / 2])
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
    let (pos, comments) = read_positions(particles)
        .with_context(|| format!("cannot read particles from {}", particles.display()))?;
    let read_s = t.elapsed().as_secs_f64();
    let (spacing, how) = match (args.spacing, spacing_comment(&comments)) {
        (Some(s), _) => (s, "given"),
        (None, Some(s)) => (s, "from the file"),
        (None, None) => (
            estimate_spacing(&pos).with_context(|| {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_is_found_from_a_jittered_lattice() {
        let mut s = 5u64;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
        };
        let dx = 0.013;
        let pos: Vec<Vec3> = (0..8000)
            .map(|i| {
                let c = Vec3::new((i % 20) as f32, (i / 20 % 20) as f32, (i / 400) as f32);
                (c + 0.04 * Vec3::new(r(), r(), r())) * dx
            })
            .collect();
        let est = estimate_spacing(&pos).unwrap();
        assert!((est / dx - 1.0).abs() < 0.05, "{est}");
        assert_eq!(estimate_spacing(&pos[..1]), None);
        assert_eq!(
            spacing_comment(&["frame 3".into(), "spacing 0.0125 m".into()]),
            Some(0.0125)
        );
        assert_eq!(
            spacing_comment(&["sph particles; frame 3; spacing 0.02 m; backend gpu".into()]),
            Some(0.02)
        );
        assert_eq!(spacing_comment(&["spacing fine".into()]), None);
    }
}
