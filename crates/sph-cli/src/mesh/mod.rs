//! `sph mesh`: the surface mesh of an existing particle file (a frame of `sph run`, or another
//! tool's PLY with `x y z`), or of a whole sequence of them (`particles_{}.ply`), on the CPU
//! reference or the GPU (set up once for a sequence, its buffers reused frame to frame).
//!
//! [`mesh`] checks every name first, then meshes one file or each of a sequence
//! ([`sequence`]) with one [`mesher::Mesher`]; [`files`] reads and writes by extension.

mod files;
mod mesher;
mod sequence;

use crate::backend::BackendKind;
use crate::interrupt::{self, Interrupted};
use anyhow::{bail, Context, Result};
use clap::Args;
pub use files::write_mesh;
use files::{check_folder, read_positions, same_file, Noted};
use glam::Vec3;
use mesher::Mesher;
use sequence::{frame_output, frames_matching, FRAME};
use sph_core::io::spacing;
use sph_core::surface::{enclosure, surface_grid, Mesh, SurfaceKernel, SurfaceParams};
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
    /// Surface: each particle's metaball. `anisotropic` (the default) stretches it along the
    /// particle's neighbours (Yu & Turk 2013) and keeps spray and sheets one particle thick
    /// as small closed bodies: none of the dam break's particles lies outside its mesh at
    /// frames 0–30, against 9.9% at frame 30 with `isotropic`, the original's one sphere per
    /// particle, which is faster. Both run on the CPU and the GPU (`--backend`).
    #[arg(long, value_enum)]
    pub kernel: Option<KernelArg>,
}

/// `--kernel`: sph-core's [`SurfaceKernel`].
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelArg {
    /// Stretched along each particle's neighbours; keeps spray and sheets.
    Anisotropic,
    /// One sphere of radius R per particle.
    Isotropic,
}

impl From<KernelArg> for SurfaceKernel {
    fn from(k: KernelArg) -> Self {
        match k {
            KernelArg::Anisotropic => SurfaceKernel::Anisotropic,
            KernelArg::Isotropic => SurfaceKernel::Isotropic,
        }
    }
}

impl SurfaceArgs {
    /// The parameters, checked.
    pub fn params(&self) -> Result<SurfaceParams> {
        let d = SurfaceParams::default();
        let p = SurfaceParams {
            cell: self.cell.unwrap_or(d.cell),
            radius: self.radius.unwrap_or(d.radius),
            iso: self.iso.unwrap_or(d.iso),
            kernel: self.kernel.unwrap_or(KernelArg::Anisotropic).into(),
            ..d
        };
        p.validate()?;
        Ok(p)
    }
}

#[derive(Args, Debug)]
pub struct MeshArgs {
    /// Particle file: PLY (a vertex element with x y z), binary legacy VTK, VTK XML (.vtu,
    /// raw appended data), or raw XYZ (little-endian f32 triplets), by extension. A `{}` in the file name (as in
    /// `particles_{}.ply` or splashsurf's `frame_{}.xyz`) meshes every file it matches, a
    /// number standing for the `{}`, in frame order.
    pub particles: PathBuf,
    /// Mesh to write: `.obj` (v, vn, f a//a) or `.ply` (binary); written atomically. For a
    /// sequence it holds a `{}` too (`mesh_{}.obj`), which gets each frame's number as written.
    /// Its folder is locked while meshing, as `sph run` locks its own: a folder that a run or
    /// another `sph mesh` is writing into is refused, naming that process's pid.
    pub output: PathBuf,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// The particles' lattice spacing Δx in metres, the unit of --cell and --radius. Default: the
    /// spacing `sph run` writes into its PLY, VTK and VTU frames, else the one in the
    /// summary.json of the run beside the file (XYZ frames hold positions only), else an
    /// estimate from the particles (the interior's number density), said on stderr.
    #[arg(long)]
    pub spacing: Option<f32>,
    /// Where to compute the mesh.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendKind,
}

/// What one mesh took, for the sequence's totals.
#[derive(Default)]
struct Spent {
    read_s: f64,
    mesh_s: f64,
    write_s: f64,
}

/// The spacing to mesh with, and where it came from: `--spacing`, else what the file (or the
/// summary.json beside it) notes, else estimated from the particles, which is said on stderr
/// with the value.
fn choose_spacing(
    given: Option<f32>,
    noted: Option<Noted>,
    pos: &[Vec3],
    particles: &Path,
) -> Result<(f32, &'static str)> {
    Ok(match (given, noted) {
        (Some(s), _) => (s, "given"),
        (None, Some(noted)) => noted,
        (None, None) => {
            let e = spacing::estimate(pos).with_context(|| {
                format!(
                    "{} holds {} particles: too few (or non-finite) to estimate their spacing; pass --spacing",
                    particles.display(),
                    pos.len()
                )
            })?;
            crate::warn!(
                "note: {} holds no spacing, nor does a summary.json beside it: estimated {} m from the particles ({}); pass --spacing to set it",
                particles.display(),
                e.spacing,
                e.method
            );
            (e.spacing, "estimated")
        }
    })
}

/// The mesh file's comments: what it is the surface of, and how it was made.
fn mesh_comments(
    particles: &Path,
    spacing: f32,
    params: &SurfaceParams,
    adapter: &str,
) -> [String; 4] {
    [
        format!("surface of {}", particles.display()),
        format!("spacing {spacing} m"),
        format!(
            "radius {} cell {} iso {} (spacings), {} kernel",
            params.radius,
            params.cell,
            params.iso,
            params.kernel.name()
        ),
        format!("adapter {adapter}"),
    ]
}

/// One file's result: its own lines when `verbose`, else one line of the sequence.
fn report(
    particles: &Path,
    output: &Path,
    particle_count: usize,
    m: &Mesh,
    spent: &Spent,
    adapter: &str,
    verbose: bool,
) {
    let closed = match m.check_closed_manifold() {
        Ok(()) => "closed manifold".to_owned(),
        Err(e) => format!("NOT closed: {e}"),
    };
    let mesh_s = spent.mesh_s;
    if verbose {
        crate::say!(
            "  {} vertices, {} triangles, volume {:.6e} m³, {closed} ({mesh_s:.3} s on {adapter})",
            m.positions.len(),
            m.triangle_count(),
            m.volume(),
        );
        crate::say!("  wrote {}", output.display());
    } else {
        crate::say!(
            "  {} -> {}: {particle_count} particles, {} vertices, {} triangles, volume {:.6e} m³, {closed} ({mesh_s:.3} s)",
            particles.display(),
            output.display(),
            m.positions.len(),
            m.triangle_count(),
            m.volume(),
        );
    }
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
    let mut spent = Spent {
        read_s: t.elapsed().as_secs_f64(),
        ..Spent::default()
    };
    let (spacing, how) = choose_spacing(args.spacing, noted, &pos, particles)?;
    let grid = surface_grid(&pos, spacing, params)
        .with_context(|| format!("cannot mesh {}", particles.display()))?;
    if verbose {
        crate::say!(
            "sph mesh: {} particles from {} (read in {:.2} s), spacing {spacing} m ({how})",
            pos.len(),
            particles.display(),
            spent.read_s
        );
        if let Some(g) = grid {
            crate::say!(
                "  {} kernel, radius {} Δx, cell {} Δx, iso {}: grid {}×{}×{} points",
                params.kernel.name(),
                params.radius,
                params.cell,
                params.iso,
                g.dims.x,
                g.dims.y,
                g.dims.z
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
    spent.mesh_s = t.elapsed().as_secs_f64();
    let adapter = mesher.adapter();
    let c = mesh_comments(particles, spacing, params, &adapter);
    let c: Vec<&str> = c.iter().map(String::as_str).collect();
    let t = Instant::now();
    write_mesh(output, &m, &c)?;
    spent.write_s = t.elapsed().as_secs_f64();
    report(particles, output, pos.len(), &m, &spent, &adapter, verbose);
    if verbose {
        // What the kernel keeps: particles outside the mesh, and its volume against the
        // particles' N·Δx³.
        let e = enclosure(&m, &pos, 0.5 * spacing);
        let fluid = pos.len() as f64 * (spacing as f64).powi(3);
        crate::say!(
            "  {} of {} particles outside the mesh ({:.2}%), {} farther than Δx/2; volume {:.3} × N·Δx³",
            e.outside,
            e.points,
            100.0 * e.outside_fraction(),
            e.far_outside,
            m.volume() / fluid
        );
    }
    Ok(spent)
}

/// Refuses a mesh that would overwrite the particle file it is made from.
fn check_not_own(particles: &Path, output: &Path) -> Result<()> {
    if same_file(particles, output) {
        bail!(
            "{}: the mesh would overwrite its own particle file",
            output.display()
        );
    }
    Ok(())
}

/// `sph mesh FILE OUT`: one particle file.
fn mesh_one(args: &MeshArgs, params: &SurfaceParams) -> Result<()> {
    if args.output.to_string_lossy().contains(FRAME) {
        bail!(
            "{} numbers its frames with `{FRAME}` but {} is one file: give the particles as a sequence too (particles_{FRAME}.ply)",
            args.output.display(),
            args.particles.display()
        );
    }
    check_not_own(&args.particles, &args.output)?;
    check_folder(&args.output)?;
    // Held until the mesh is written (its Drop removes the lock file).
    let _lock = crate::folder_lock::lock(files::folder_of(&args.output))?.0;
    crate::sweep::stale_temporaries(files::folder_of(&args.output))?;
    mesh_file(&args.particles, &args.output, args, params, &mut None, true)?;
    Ok(())
}

/// One frame of a sequence: its particle file and its mesh file.
type Job = (PathBuf, PathBuf);

/// The (particle file, mesh file) pairs of a sequence, every name checked before the first
/// mesh, so that a clash costs no work and no file, and the locks on their folders (one
/// `sph run` or `sph mesh` writes into a folder at a time).
fn sequence_jobs(args: &MeshArgs) -> Result<(Vec<Job>, Vec<crate::folder_lock::FolderLock>)> {
    if !args.output.to_string_lossy().contains(FRAME) {
        bail!(
            "{} is a sequence: the output needs a `{FRAME}` too, for each frame's number (mesh_{FRAME}.obj)",
            args.particles.display()
        );
    }
    let jobs: Vec<(PathBuf, PathBuf)> = frames_matching(&args.particles)?
        .iter()
        .map(|(number, input)| (input.clone(), frame_output(&args.output, number)))
        .collect();
    for (input, output) in &jobs {
        check_not_own(input, output)?;
        check_folder(output)?;
    }
    // The temporaries an earlier, killed `sph mesh` left beside its meshes (each folder once).
    let mut folders: Vec<&Path> = jobs.iter().map(|(_, o)| files::folder_of(o)).collect();
    folders.sort();
    folders.dedup();
    let mut locks = Vec::with_capacity(folders.len());
    for dir in folders {
        locks.push(crate::folder_lock::lock(dir)?.0);
        crate::sweep::stale_temporaries(dir)?;
    }
    Ok((jobs, locks))
}

/// `sph mesh 'particles_{}.ply' 'mesh_{}.obj'`: each file of a sequence, one mesher for all.
fn mesh_sequence(args: &MeshArgs, params: &SurfaceParams) -> Result<()> {
    let (jobs, _locks) = sequence_jobs(args)?;
    crate::say!(
        "sph mesh: {} frames matching {}, {} kernel, radius {} Δx, cell {} Δx, iso {}",
        jobs.len(),
        args.particles.display(),
        params.kernel.name(),
        params.radius,
        params.cell,
        params.iso
    );
    let t = Instant::now();
    let mut mesher = None;
    let mut total = Spent::default();
    interrupt::catch_interrupts("sph mesh", "stopping after the mesh in flight");
    for (done, (input, output)) in jobs.iter().enumerate() {
        if interrupt::interrupted() {
            let last = match done.checked_sub(1) {
                Some(i) => format!("; the last is {}", jobs[i].1.display()),
                None => String::new(),
            };
            let n = jobs.len();
            return Err(
                Interrupted(format!("{done} of {n} meshes written, each complete{last}")).into(),
            );
        }
        let s = mesh_file(input, output, args, params, &mut mesher, false)?;
        total.read_s += s.read_s;
        total.mesh_s += s.mesh_s;
        total.write_s += s.write_s;
    }
    crate::say!(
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
    if args.particles.to_string_lossy().contains(FRAME) {
        mesh_sequence(&args, &params)
    } else {
        mesh_one(&args, &params)
    }
}
