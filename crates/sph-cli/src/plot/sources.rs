//! What `sph plot` draws from: a run's summary.json (the frame log, the parameters, the box)
//! and its last particle frame, turned into the series of each chart.

use anyhow::{bail, Context, Result};
use serde_json::Value;
use sph_core::io::{read_particles_file, read_vtk_particles_file, read_vtu_particles_file};
use std::path::{Path, PathBuf};

/// One record of the frame log.
pub struct FrameLog {
    /// \[s\]
    pub time: f64,
    /// \[J\]
    pub kinetic: f64,
    /// Kinetic + potential + internal \[J\].
    pub total: f64,
    /// `front_x` \[m\].
    pub front: f64,
    /// `height` \[m\].
    pub height: f64,
    /// The `total_n` of each obstacle's `obstacle_forces`, x y z \[N\] (empty without).
    pub forces: Vec<[f64; 3]>,
}

/// One frame's pressures against depth.
pub struct Profile {
    /// The frame's number.
    pub frame: usize,
    /// (depth below the surface \[m\], pressure \[Pa\]) of each particle; the surface is
    /// half a spacing above the frame's `height`.
    pub points: Vec<(f64, f64)>,
}

/// The parts of a summary.json the plots use.
pub struct RunSummary {
    pub dir: PathBuf,
    pub scene: String,
    /// \[m\]
    pub spacing: f64,
    /// \[kg/m³\]
    pub rest_density: f64,
    /// |g| \[m/s²\]
    pub gravity: f64,
    /// The floor, box.min.y \[m\].
    pub floor: f64,
    pub particle_format: String,
    pub frames: Vec<FrameLog>,
}

/// `v[key]` as a number, or an error naming the key and the file.
fn num(v: &Value, key: &str, path: &Path) -> Result<f64> {
    v[key].as_f64().with_context(|| {
        format!(
            "{}: no number `{key}` (a summary.json of an earlier sph run? run it again)",
            path.display()
        )
    })
}

/// The `total_n` of each entry of a frame record's `obstacle_forces` (none: empty).
fn forces(r: &Value, path: &Path) -> Result<Vec<[f64; 3]>> {
    let Some(list) = r.get("obstacle_forces").and_then(Value::as_array) else {
        return Ok(Vec::new());
    };
    list.iter()
        .map(|f| {
            let v = &f["total_n"];
            let c = |k: usize| v[k].as_f64();
            match (c(0), c(1), c(2)) {
                (Some(x), Some(y), Some(z)) => Ok([x, y, z]),
                _ => bail!(
                    "{}: an `obstacle_forces` entry without `total_n` [x, y, z]",
                    path.display()
                ),
            }
        })
        .collect()
}

impl RunSummary {
    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "cannot read {} (is {} a run folder of sph run?)",
                path.display(),
                dir.display()
            )
        })?;
        let v: Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not JSON", path.display()))?;
        let g = &v["gravity"];
        let gravity = (0..3)
            .map(|k| g[k].as_f64())
            .collect::<Option<Vec<f64>>>()
            .with_context(|| format!("{}: no `gravity` [x, y, z] (a summary.json of an earlier sph run? run it again)", path.display()))?;
        let floor = v["box"]["min"][1].as_f64().with_context(|| {
            format!(
                "{}: no `box` (a summary.json of an earlier sph run? run it again)",
                path.display()
            )
        })?;
        let log = v["frame_log"]
            .as_array()
            .with_context(|| format!("{}: no `frame_log`", path.display()))?;
        let frames = log
            .iter()
            .map(|r| {
                Ok(FrameLog {
                    time: num(r, "time_s", &path)?,
                    kinetic: num(r, "kinetic_energy", &path)?,
                    total: num(r, "total_energy", &path)?,
                    front: num(r, "front_x", &path)?,
                    height: num(r, "height", &path)?,
                    forces: forces(r, &path)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        if frames.is_empty() {
            bail!("{}: the frame log is empty", path.display());
        }
        Ok(Self {
            dir: dir.to_owned(),
            scene: v["scene"].as_str().unwrap_or("?").to_owned(),
            spacing: num(&v, "spacing", &path)?,
            rest_density: num(&v, "rest_density", &path)?,
            gravity: gravity.iter().map(|c| c * c).sum::<f64>().sqrt(),
            floor,
            particle_format: v["particle_format"].as_str().unwrap_or("").to_owned(),
            frames,
        })
    }

    /// The column width a of a dam break: the fluid's initial reach from the wall, frame 0's
    /// front (the outermost lattice sites, half a spacing inside the column) plus Δx/2 \[m\].
    pub fn column_width(&self) -> f64 {
        self.frames[0].front + 0.5 * self.spacing
    }

    /// The surge front as Martin & Moyce give it: (T = t √(2g/a), Z = front_x / a).
    pub fn front(&self) -> Vec<(f64, f64)> {
        let a = self.column_width();
        let scale = (2.0 * self.gravity / a).sqrt();
        self.frames
            .iter()
            .map(|f| (f.time * scale, f.front / a))
            .collect()
    }

    /// Per obstacle, per axis: (t, the fluid's force on it) \[s, N\]; empty without
    /// obstacles.
    pub fn forces(&self) -> Vec<[Vec<(f64, f64)>; 3]> {
        let bodies = self
            .frames
            .iter()
            .map(|f| f.forces.len())
            .max()
            .unwrap_or(0);
        (0..bodies)
            .map(|k| {
                [0, 1, 2].map(|axis| {
                    self.frames
                        .iter()
                        .filter_map(|f| f.forces.get(k).map(|v| (f.time, v[axis])))
                        .collect()
                })
            })
            .collect()
    }

    /// (t, kinetic), (t, potential + internal), (t, total) \[s, J\].
    pub fn energies(&self) -> [Vec<(f64, f64)>; 3] {
        let f = &self.frames;
        [
            f.iter().map(|r| (r.time, r.kinetic)).collect(),
            f.iter().map(|r| (r.time, r.total - r.kinetic)).collect(),
            f.iter().map(|r| (r.time, r.total)).collect(),
        ]
    }

    /// The pressures of the last particle file against depth (see [`Profile`]); `None` where
    /// the frames hold no pressure (XYZ).
    pub fn pressure_profile(&self) -> Result<Option<Profile>> {
        let k = self.frames.len() - 1;
        let path = self
            .dir
            .join(format!("particles_{k:04}.{}", self.particle_format));
        let particles = match self.particle_format.as_str() {
            "ply" => read_particles_file(&path)?,
            "vtk" => read_vtk_particles_file(&path)?,
            "vtu" => read_vtu_particles_file(&path)?,
            _ => return Ok(None),
        };
        let Some(pressure) = particles.pressure else {
            return Ok(None);
        };
        let surface = self.floor + self.frames[k].height + 0.5 * self.spacing;
        let points = particles
            .pos
            .iter()
            .zip(&pressure)
            .map(|(x, &p)| (surface - x.y as f64, p as f64))
            .collect();
        Ok(Some(Profile { frame: k, points }))
    }
}
