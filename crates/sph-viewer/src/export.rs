//! The `o` key: the current frame's surface mesh as `output/000.obj`, `001.obj`, … (the
//! original program's numbering), never overwriting an earlier export.

use sph_core::surface::SurfaceParams;
use sph_wgpu::surface::GpuSurface;
use sph_wgpu::Simulation;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The first `dir/NNN.obj` (three digits, from 000) that does not exist yet.
pub fn next_free(dir: &Path) -> PathBuf {
    (0u32..)
        .map(|k| dir.join(format!("{k:03}.obj")))
        .find(|p| !p.exists())
        .expect("some number is free")
}

/// What an export wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Exported {
    pub path: PathBuf,
    pub particles: usize,
    pub vertices: usize,
    pub triangles: usize,
    /// Simulated time of the frame \[s\].
    pub time: f64,
}

/// Reconstructs the surface of the simulation's particles on the GPU, straight from its
/// particle buffer (`sph_wgpu::surface`, the default settings of `sph_core::surface`), and
/// writes it to the next free `dir/NNN.obj`. Each stage is reported through `log_line`, as
/// the original program did on its console.
pub fn export_surface(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sim: &Simulation,
    surface: &mut GpuSurface,
    dir: &Path,
    mut log_line: impl FnMut(&str),
) -> Result<Exported, Box<dyn std::error::Error + Send + Sync>> {
    log_line(&format!(
        "export: meshing {} particles at t = {:.4} s on the GPU",
        sim.len(),
        sim.time()
    ));
    let t1 = Instant::now();
    let params = SurfaceParams::default();
    let mesh = surface.reconstruct_simulation(device, queue, sim, &params)?;
    log_line(&format!(
        "export: surface of {} vertices, {} triangles (radius {} Δx, cell {} Δx, iso {}) in {:.0} ms",
        mesh.positions.len(),
        mesh.indices.len(),
        params.radius,
        params.cell,
        params.iso,
        t1.elapsed().as_secs_f64() * 1e3
    ));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = next_free(dir);
    let comment = format!(
        "sph-viewer export: {} particles, t = {} s",
        sim.len(),
        sim.time()
    );
    sph_core::io::write_obj_file(&path, &mesh, &[&comment])?;
    log_line(&format!("export: wrote {}", path.display()));
    Ok(Exported {
        path,
        particles: sim.len(),
        vertices: mesh.positions.len(),
        triangles: mesh.indices.len(),
        time: sim.time(),
    })
}

#[cfg(test)]
mod tests {
    use super::next_free;

    #[test]
    fn numbers_count_up_from_000_and_skip_existing_files() {
        let dir = std::env::temp_dir().join(format!("sph-viewer-next-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(next_free(&dir), dir.join("000.obj"));
        std::fs::write(dir.join("000.obj"), "x").unwrap();
        std::fs::write(dir.join("002.obj"), "x").unwrap();
        assert_eq!(next_free(&dir), dir.join("001.obj"));
        std::fs::write(dir.join("001.obj"), "x").unwrap();
        assert_eq!(next_free(&dir), dir.join("003.obj"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
