//! `sph mesh`: the surface mesh of an existing particle file (a frame of `sph run`, or another
//! tool's PLY with `x y z`), on the CPU reference or the GPU.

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
    /// (little-endian f32 triplets), by extension.
    pub particles: PathBuf,
    /// Mesh to write: `.obj` (v, vn, f a//a) or `.ply` (binary); written atomically.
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
    let t = Instant::now();
    let (pos, comments) = read_positions(&args.particles)
        .with_context(|| format!("cannot read particles from {}", args.particles.display()))?;
    let read_s = t.elapsed().as_secs_f64();
    let (spacing, how) = match (args.spacing, spacing_comment(&comments)) {
        (Some(s), _) => (s, "given"),
        (None, Some(s)) => (s, "from the file"),
        (None, None) => (
            estimate_spacing(&pos).with_context(|| {
                format!(
                    "{} holds {} particles: too few to estimate their spacing; pass --spacing",
                    args.particles.display(),
                    pos.len()
                )
            })?,
            "estimated: median nearest-neighbour distance",
        ),
    };
    let grid = surface_grid(&pos, spacing, &params)
        .with_context(|| format!("cannot mesh {}", args.particles.display()))?;
    println!(
        "sph mesh: {} particles from {} (read in {read_s:.2} s), spacing {spacing} m ({how})",
        pos.len(),
        args.particles.display()
    );
    if let Some(g) = grid {
        println!(
            "  radius {} Δx, cell {} Δx, iso {}: grid {}×{}×{} points",
            params.radius, params.cell, params.iso, g.dims.x, g.dims.y, g.dims.z
        );
    }
    let cpu = || -> Result<(Mesh, String, f64)> {
        let t = Instant::now();
        let m = reconstruct(&pos, spacing, &params)?;
        Ok((m, crate::backend::cpu_adapter(), t.elapsed().as_secs_f64()))
    };
    let gpu = |ctx| -> Result<(Mesh, String, f64)> {
        let mut g = GpuMesher::new(ctx);
        let t = Instant::now();
        let m = g.mesh(&pos, spacing, &params)?;
        Ok((m, g.adapter(), t.elapsed().as_secs_f64()))
    };
    let (m, adapter, mesh_s) = match args.backend {
        BackendKind::Cpu => cpu()?,
        BackendKind::Gpu => gpu(sph_wgpu::create_headless()?)?,
        BackendKind::Auto => match crate::backend::auto_context("meshing") {
            Some(ctx) => gpu(ctx)?,
            None => cpu()?,
        },
    };
    let c = [
        format!("surface of {}", args.particles.display()),
        format!("spacing {spacing} m"),
        format!(
            "radius {} cell {} iso {} (spacings)",
            params.radius, params.cell, params.iso
        ),
        format!("adapter {adapter}"),
    ];
    let c: Vec<&str> = c.iter().map(String::as_str).collect();
    write_mesh(&args.output, &m, &c)?;
    println!(
        "  {} vertices, {} triangles, volume {:.6e} m³, {} ({mesh_s:.3} s on {adapter})",
        m.positions.len(),
        m.triangle_count(),
        m.volume(),
        match m.check_closed_manifold() {
            Ok(()) => "closed manifold".to_owned(),
            Err(e) => format!("NOT closed: {e}"),
        }
    );
    println!("  wrote {}", args.output.display());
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
