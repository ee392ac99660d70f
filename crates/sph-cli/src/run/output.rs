//! The output folder of `sph run`: its default name, the checks and the lock before any step
//! ([`prepare`]), and the removal of an earlier run's files once the run starts
//! ([`remove_earlier`]), so that the folder holds the files of one run only.

use crate::folder_lock::FolderLock;
use anyhow::{Context, Result};
use sph_core::geometry::{Motion, TriMesh};
use sph_core::scene::{Scene, SceneGeometry};
use sph_core::surface::Mesh;
use std::path::{Path, PathBuf};

/// `output/SCENE`, the scene's name made a folder name: anything but letters, digits, `-`
/// and `_` becomes `_`.
pub fn default_folder(scene_name: &str) -> PathBuf {
    let s: String = scene_name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    Path::new("output").join(if s.is_empty() { "scene".into() } else { s })
}

/// Creates the output folder, checks a file can be written and removed in it, locks it
/// against other runs, and removes the temporaries a killed run left.
pub fn prepare(dir: &Path) -> Result<FolderLock> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let probe = dir.join(format!(".sph-write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"probe")
        .with_context(|| format!("output folder {} is not writable", dir.display()))?;
    std::fs::remove_file(&probe).with_context(|| {
        format!(
            "cannot remove the probe file {} in the output folder",
            probe.display()
        )
    })?;
    let (lock, gone) = crate::folder_lock::lock(dir)?;
    if let Some(pid) = gone {
        crate::say!(
            "  took over the lock of an earlier run (pid {pid}) that ended without releasing it"
        );
    }
    // Half-written files of a run that was killed (or stopped by a second Ctrl-C) in this
    // folder: nobody can finish them, so they go.
    crate::sweep::stale_temporaries(dir)?;
    Ok(lock)
}

/// True for the names `sph run` gives its files: `particles_NNNN.{ply,vtk,vtu,xyz}`,
/// `mesh_NNNN.{obj,ply}`, `frame_NNNN.png` (four digits or more), `particles.pvd`,
/// `boundary.obj` (the scene's static mesh obstacles), `boundary_NNNN.obj` (its moving ones,
/// per frame) and `summary.json`, and the plots `sph plot` makes of them
/// ([`crate::plot::PLOT_NAMES`]).
pub fn is_run_output(name: &str) -> bool {
    let numbered = |prefix: &str, exts: &[&str]| {
        let Some(rest) = name.strip_prefix(prefix) else {
            return false;
        };
        let Some((digits, ext)) = rest.split_once('.') else {
            return false;
        };
        digits.len() >= 4 && digits.bytes().all(|b| b.is_ascii_digit()) && exts.contains(&ext)
    };
    name == "summary.json"
        || name == BOUNDARY_NAME
        || name == crate::frames::PVD_NAME
        || crate::plot::PLOT_NAMES.contains(&name)
        || numbered("particles_", &["ply", "vtk", "vtu", "xyz"])
        || numbered("mesh_", &["obj", "ply"])
        || numbered("frame_", &["png"])
        || numbered("boundary_", &["obj"])
}

/// The surfaces of a scene's static mesh obstacles, written once beside the frames.
pub const BOUNDARY_NAME: &str = "boundary.obj";

/// The surfaces of the moving obstacles at frame `k`: `boundary_NNNN.obj`.
pub fn boundary_frame_name(k: u32) -> String {
    format!("boundary_{k:04}.obj")
}

/// Meshes merged into one, numbering each one's vertices after the ones before.
fn merged<'a>(meshes: impl Iterator<Item = &'a TriMesh>) -> Mesh {
    let mut all = Mesh::default();
    for t in meshes {
        let m = t.to_mesh();
        let base = all.positions.len() as u32;
        all.positions.extend(&m.positions);
        all.normals.extend(&m.normals);
        all.indices
            .extend(m.indices.iter().map(|t| t.map(|i| i + base)));
    }
    all
}

/// Writes the scene's static mesh obstacles (in scene coordinates) as one OBJ,
/// `dir/boundary.obj`, atomically; nothing without static obstacles (moving ones are
/// [`MovingBoundary`]'s, per frame). Returns whether it wrote.
pub fn write_boundary(dir: &Path, scene: &Scene, geometry: &SceneGeometry) -> Result<bool> {
    let fixed: Vec<&TriMesh> = geometry
        .obstacles
        .iter()
        .filter(|(p, _)| p.motion.is_none())
        .map(|(p, _)| &p.mesh)
        .collect();
    if fixed.is_empty() {
        return Ok(false);
    }
    let path = dir.join(BOUNDARY_NAME);
    let comment = format!(
        "sph boundary: the {} static mesh obstacle(s) of scene {}, in scene coordinates [m]",
        fixed.len(),
        scene.name
    );
    sph_core::io::write_obj_file(&path, &merged(fixed.into_iter()), &[&comment])
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(true)
}

/// A scene's moving obstacles, placed at a frame's time for its `boundary_NNNN.obj`.
pub struct MovingBoundary {
    scene: String,
    /// Each moving obstacle's mesh at t = 0 and its motion.
    bodies: Vec<(TriMesh, Motion)>,
}

impl MovingBoundary {
    /// The moving obstacles of `geometry` (`None` where none moves).
    pub fn of(scene: &Scene, geometry: &SceneGeometry) -> Option<Self> {
        let bodies: Vec<(TriMesh, Motion)> = geometry
            .obstacles
            .iter()
            .filter_map(|(p, _)| p.motion.map(|m| (p.mesh.clone(), m)))
            .collect();
        (!bodies.is_empty()).then(|| Self {
            scene: scene.name.clone(),
            bodies,
        })
    }

    /// The moving obstacles' surfaces at time `t` \[s\], merged, and the file's comment.
    pub fn at(&self, t: f64) -> (Mesh, String) {
        let placed: Vec<TriMesh> = self
            .bodies
            .iter()
            .map(|(mesh, motion)| {
                let pose = motion.pose(t);
                TriMesh::new(
                    mesh.vertices.iter().map(|&v| pose.apply(v)).collect(),
                    mesh.triangles.clone(),
                )
            })
            .collect();
        let comment = format!(
            "sph boundary: the {} moving mesh obstacle(s) of scene {} at t = {t} s, in scene coordinates [m]",
            self.bodies.len(),
            self.scene
        );
        (merged(placed.iter()), comment)
    }
}

/// Removes the files of an earlier run in `dir`: plain files named as [`is_run_output`] says
/// (frames past this run's count, meshes, pictures, files of another --format, the summary);
/// nothing else. Called once the run has started, so a refused run loses nothing.
pub fn remove_earlier(dir: &Path) -> Result<usize> {
    let list = || format!("cannot list the output folder {}", dir.display());
    let mut removed = 0;
    for entry in std::fs::read_dir(dir).with_context(list)? {
        let entry = entry.with_context(list)?;
        let name = entry.file_name();
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && name.to_str().is_some_and(is_run_output) {
            let path = entry.path();
            std::fs::remove_file(&path).with_context(|| {
                format!("cannot remove {}, a file of an earlier run", path.display())
            })?;
            removed += 1;
        }
    }
    if removed > 0 {
        crate::say!(
            "  removed {removed} files of an earlier run from {}",
            dir.display()
        );
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::is_run_output;

    #[test]
    fn run_outputs_are_told_from_other_files() {
        for name in [
            "particles_0000.ply",
            "particles_12345.vtk",
            "particles_0003.xyz",
            "particles_0042.vtu",
            "particles.pvd",
            "plot_front.png",
            "mesh_0001.obj",
            "mesh_0001.ply",
            "frame_0002.png",
            "summary.json",
            "boundary.obj",
            "boundary_0007.obj",
        ] {
            assert!(is_run_output(name), "{name}");
        }
        for name in [
            "particles_final.ply",
            "particles_001.ply",
            "particles_001.vtu",
            "particles.pvd.bak",
            "plot_mine.png",
            "particles_0001.ply.bak",
            "particles_0001.obj",
            "mesh_0001.vtk",
            "frame_0001.jpg",
            "notes.txt",
            ".sph-run.lock",
            "summary.json.old",
            "my_particles_0001.ply",
            "boundary_0007.ply",
            "boundary_07.obj",
        ] {
            assert!(!is_run_output(name), "{name}");
        }
    }
}
