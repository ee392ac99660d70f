//! Scenes: a box, fluid blocks and spheres filled with a jittered lattice, and the parameters.
//!
//! A scene is read from TOML (unknown keys are refused; errors name file, line and column) or
//! taken from the built-ins, the TOML files of `scenes/` embedded here: `dam_break` (Martin &
//! Moyce's column, n² = 2), `still_water` (a resting pool), `drop` (a ball into a pool),
//! `original` (the original program's slab and two balls, with correct physics),
//! `dam_break_obstacle` (SPHERIC benchmark 2: a column collapsing onto a box obstacle, a
//! mesh), `wave_tank` (a piston paddle moving with a sine makes waves along a long tank),
//! `stirrer` (a turning paddle in a square tank) and `torus_drop` (a ring of water, a mesh,
//! falls into a cylindrical mesh tank); the scenes with meshes run on the CPU so far. Obstacles, containers and fluid shapes from triangle meshes are
//! `[[obstacle]]` and `[[fluid_mesh]]` tables (see [`Obstacle`], [`FluidMesh`]).
//! `sph scenes --show NAME` prints one, to copy and edit.
//!
//! A file holds at most [`MAX_SCENE_BYTES`], a name at most [`MAX_NAME_BYTES`]; a vector is
//! exactly three numbers. A block must lie inside the box (it is refused otherwise); a sphere
//! may reach past it and is cut, with a warning ([`Scene::warnings`]), as are shapes that
//! overlap (their common part is filled once, with the first one's velocity). The particle
//! count is estimated from the shapes and checked against `max_particles` before any particle
//! is built.
//!
//! ```toml
//! name = "my_tank"
//! jitter = 0.02         # ± fraction of the spacing, seeded (0 gives a perfect lattice)
//! seed = 1
//! \[params\]              # any field of SimParams; missing ones keep their defaults
//! spacing = 0.005
//! h = 0.01
//! box_max = [0.4, 0.3, 0.2]
//! [\[block\]]
//! min = [0.0, 0.0, 0.0]
//! max = [0.1, 0.2, 0.2]
//! [\[sphere\]]
//! center = [0.3, 0.2, 0.1]
//! radius = 0.04
//! velocity = [0.0, -1.0, 0.0]
//! ```

use crate::params::{strict_vec3, Derived, ParamError, SimParams};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::path::{Path, PathBuf};
use thiserror::Error;

mod checks;
mod lattice;
mod meshes;

pub use meshes::{FluidMesh, FluidSide, Obstacle, PlacedMesh, SceneGeometry, CLEARANCE_SPACINGS};

/// An axis-aligned block of fluid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Lower corner \[m\], inside the box.
    #[serde(with = "strict_vec3")]
    pub min: Vec3,
    /// Upper corner \[m\], inside the box.
    #[serde(with = "strict_vec3")]
    pub max: Vec3,
    /// Initial velocity \[m/s\]. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub velocity: Vec3,
}

/// A ball of fluid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Centre \[m\].
    #[serde(with = "strict_vec3")]
    pub center: Vec3,
    /// Radius \[m\]. A ball reaching past the box is cut by it (with a warning).
    pub radius: f32,
    /// Initial velocity \[m/s\]. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub velocity: Vec3,
}

/// One particle's initial state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialParticle {
    /// Position \[m\].
    pub pos: Vec3,
    /// Velocity \[m/s\].
    pub vel: Vec3,
}

/// Default jitter, as a fraction of the spacing. Small on purpose: ±0.1 Δx (a common choice)
/// gives a ±3% density noise at h = 2Δx, and at a water-like sound speed that noise releases,
/// within 20 ms, acoustic energy comparable to the potential energy a dam break frees, which
/// throws the free surface up and sends the dam-break front 16–35% ahead of the experiment.
/// ±0.02 Δx breaks the lattice's symmetry without that.
pub const DEFAULT_JITTER: f32 = 0.02;

fn default_jitter() -> f32 {
    DEFAULT_JITTER
}
fn default_seed() -> u64 {
    1
}

/// A complete scene: parameters (box included) and the fluid's initial shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name (file stem for files), at most [`MAX_NAME_BYTES`] bytes.
    pub name: String,
    /// One line saying what the scene shows.
    #[serde(default)]
    pub description: String,
    /// Parameters, the box included.
    #[serde(default)]
    pub params: SimParams,
    /// Fluid blocks.
    #[serde(default, rename = "block")]
    pub blocks: Vec<Block>,
    /// Fluid balls.
    #[serde(default, rename = "sphere")]
    pub spheres: Vec<Sphere>,
    /// Initial positions are moved by up to ± jitter·spacing per axis (seeded), so that a
    /// lattice does not hold together like a solid at release. Default [`DEFAULT_JITTER`].
    #[serde(default = "default_jitter")]
    pub jitter: f32,
    /// Seed of the jitter. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Obstacles and containers from triangle meshes (`[[obstacle]]`, see [`Obstacle`]).
    #[serde(default, rename = "obstacle", skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
    /// Fluid shapes from closed triangle meshes (`[[fluid_mesh]]`, see [`FluidMesh`]).
    #[serde(default, rename = "fluid_mesh", skip_serializing_if = "Vec::is_empty")]
    pub fluid_meshes: Vec<FluidMesh>,
}

/// A scene that cannot be read or built.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The scene file cannot be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The scene file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The scene file is not valid TOML or not a valid scene.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The scene file.
        path: PathBuf,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What the parser says.
        message: String,
    },
    /// The scene file is larger than [`MAX_SCENE_BYTES`].
    #[error("scene file {path} is {size} bytes, more than the limit of {limit} bytes for a scene")]
    TooLarge {
        /// The scene file.
        path: PathBuf,
        /// Its size in bytes.
        size: u64,
        /// The limit, [`MAX_SCENE_BYTES`].
        limit: u64,
    },
    /// No built-in scene of that name.
    #[error("no built-in scene named '{0}' (known: {known})", known = BUILTIN_NAMES.join(", "))]
    UnknownBuiltin(String),
    /// A shape of the scene is malformed.
    #[error("scene '{scene}': {what}")]
    Shape {
        /// The scene's name.
        scene: String,
        /// What is wrong.
        what: String,
    },
    /// A mesh of the scene cannot be read or is unfit (open, inverted, too thin, …).
    #[error("{at}: {what}: {source}")]
    Mesh {
        /// The scene file and the line of the mesh's table (or the scene's name).
        at: String,
        /// Which table: "obstacle 0 (`box.obj`)".
        what: String,
        /// What is wrong with the mesh.
        source: crate::geometry::MeshError,
    },
    /// The parameters are unsound.
    #[error("scene '{scene}': {source}")]
    Params {
        /// The scene's name.
        scene: String,
        /// The parameter error.
        source: ParamError,
    },
}

/// Largest scene file read \[bytes\]: a scene is a few dozen lines; a larger file is not one.
pub const MAX_SCENE_BYTES: u64 = 1 << 20;

/// Longest scene name \[bytes\]: the name goes into every file's header, and the readers of
/// those files bound their header lines.
pub const MAX_NAME_BYTES: usize = 200;

/// The built-in scenes' TOML files (`scenes/` at the top of the repository), the default
/// first; embedded, so that a binary needs no file beside it. A scene added here is known to
/// `sph scenes`, `sph run NAME` and the viewer's number keys.
const BUILTIN_FILES: [(&str, &str); 8] = [
    ("dam_break", include_str!("../../../scenes/dam_break.toml")),
    (
        "still_water",
        include_str!("../../../scenes/still_water.toml"),
    ),
    ("drop", include_str!("../../../scenes/drop.toml")),
    ("original", include_str!("../../../scenes/original.toml")),
    (
        "dam_break_obstacle",
        include_str!("../../../scenes/dam_break_obstacle.toml"),
    ),
    ("wave_tank", include_str!("../../../scenes/wave_tank.toml")),
    ("stirrer", include_str!("../../../scenes/stirrer.toml")),
    (
        "torus_drop",
        include_str!("../../../scenes/torus_drop.toml"),
    ),
];

/// Names of the built-in scenes, the default first.
pub const BUILTIN_NAMES: [&str; BUILTIN_FILES.len()] = {
    let mut names = [""; BUILTIN_FILES.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = BUILTIN_FILES[i].0;
        i += 1;
    }
    names
};

/// The key a TOML line sets (`key = …`), if it is one.
fn key_of_line(line: &str) -> Option<&str> {
    let line = line.lines().next()?;
    let key = line.split_once('=')?.0.trim();
    let plain = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    (!key.is_empty() && key.chars().all(plain)).then_some(key)
}

/// Deterministic per-lattice-site noise in [−1, 1) (SplitMix64 of seed and site).
fn site_noise(seed: u64, site: u64, axis: u64) -> f32 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(site.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(axis.wrapping_mul(0x94D0_49BB_1331_11EB));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

impl Scene {
    /// A built-in scene by name (see [`BUILTIN_NAMES`]).
    pub fn builtin(name: &str) -> Result<Scene, SceneError> {
        let text = Scene::builtin_toml(name)?;
        let path = Path::new("scenes").join(format!("{name}.toml"));
        let mut scene = Scene::parse_toml(text, &path)?;
        meshes::mark_origins(&mut scene, text, &path, true);
        Ok(scene)
    }

    /// The TOML file of a built-in scene, comments and all: a start for a scene of one's own.
    pub fn builtin_toml(name: &str) -> Result<&'static str, SceneError> {
        BUILTIN_FILES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| *text)
            .ok_or_else(|| SceneError::UnknownBuiltin(name.into()))
    }

    /// Parses a scene from TOML text; `path` names the source in errors, and the key of the
    /// line the error is on where the message does not name it. Mesh files are read relative
    /// to `path`'s folder.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let mut scene = Scene::parse_toml(text, path)?;
        meshes::mark_origins(&mut scene, text, path, false);
        Ok(scene)
    }

    fn parse_toml(text: &str, path: &Path) -> Result<Scene, SceneError> {
        toml::from_str::<Scene>(text).map_err(|e| {
            let start = e.span().map_or(0, |s| s.start.min(text.len()));
            let before = &text[..start];
            let line = before.matches('\n').count() + 1;
            let line_start = before.rfind('\n').map_or(0, |i| i + 1);
            let column = before.len() - line_start + 1;
            let mut message = e.message().to_owned();
            if let Some(key) = key_of_line(&text[line_start..]) {
                if !message.contains(&format!("`{key}`")) {
                    message = format!("`{key}`: {message}");
                }
            }
            SceneError::Parse {
                path: path.to_owned(),
                line,
                column,
                message,
            }
        })
    }

    /// Reads a scene file of at most [`MAX_SCENE_BYTES`].
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let io = |source| SceneError::Io {
            path: path.to_owned(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut bytes = Vec::new();
        // Read one byte past the limit, so that a file growing meanwhile is caught too.
        file.take(MAX_SCENE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > MAX_SCENE_BYTES {
            let size = std::fs::metadata(path).map_or(bytes.len() as u64, |m| m.len());
            return Err(SceneError::TooLarge {
                path: path.to_owned(),
                size,
                limit: MAX_SCENE_BYTES,
            });
        }
        let text = String::from_utf8(bytes)
            .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        Scene::from_toml(&text, path)
    }

    /// A built-in name, or else a path to a TOML file. A name with a path separator or a dot
    /// is taken as a path (built-in names have neither), so that a mistyped path is reported
    /// as a missing file.
    pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
        if BUILTIN_NAMES.contains(&name_or_path) {
            return Scene::builtin(name_or_path);
        }
        let path = Path::new(name_or_path);
        let path_like = name_or_path.contains(['/', '\\', '.']);
        if path_like || path.exists() {
            Scene::from_file(path)
        } else {
            Err(SceneError::UnknownBuiltin(name_or_path.into()))
        }
    }

    /// This scene as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scene always serialises")
    }

    /// The initial particles: box lattice sites (spacing Δx, half a spacing from the walls) that
    /// lie in a block or sphere, jittered but kept at least Δx/2 from the walls. The order is
    /// the lattice order, x slowest. Their count is estimated from the shapes and checked
    /// against `max_particles` before any is built.
    pub fn particles(&self) -> Result<Vec<InitialParticle>, SceneError> {
        self.check_shapes()?;
        let geometry = self.geometry()?;
        self.particles_in(&geometry)
    }

    /// [`Scene::particles`] with the scene's meshes already loaded ([`Scene::geometry`]):
    /// lattice sites in a fluid shape, outside every obstacle, inside every container and at
    /// least [`CLEARANCE_SPACINGS`] spacings from their surfaces.
    pub fn particles_in(
        &self,
        geometry: &SceneGeometry,
    ) -> Result<Vec<InitialParticle>, SceneError> {
        self.check_shapes()?;
        let p = &self.params;
        let params = |source| SceneError::Params {
            scene: self.short_name(),
            source,
        };
        // Refuse unsound parameters (h ≤ 0, NaN, …) before they shape the lattice; the time
        // step is checked again for the particles' own speeds in `derive`.
        p.derive(0.0).map_err(params)?;
        let max = p.max_particles as u64;
        let too_many = |count: u64| {
            params(ParamError::TooManyParticlesEstimated {
                count,
                max,
                spacing: p.spacing,
            })
        };
        let estimate = self.estimate_with(geometry);
        if estimate > max {
            return Err(too_many(estimate));
        }
        let (out, claimed) = self
            .fill(max, geometry)
            .map_err(|found| too_many(estimate.max(found as u64)))?;
        self.check_fluid_meshes_filled(geometry, &claimed)?;
        p.check_count(out.len()).map_err(params)?;
        Ok(out)
    }

    /// Checks the parameters for these particles and returns the derived values.
    pub fn derive(&self, particles: &[InitialParticle]) -> Result<Derived, SceneError> {
        let v0 = particles.iter().map(|q| q.vel.length()).fold(0.0, f32::max);
        self.params.derive(v0).map_err(|source| SceneError::Params {
            scene: self.short_name(),
            source,
        })
    }

    /// The same scene with the spacing (and h, and a given dt, in proportion) rescaled so that
    /// it holds about `n` particles.
    pub fn with_particles(mut self, n: usize) -> Scene {
        let now = self.particles().map(|v| v.len()).unwrap_or(0);
        if now == 0 || n == 0 {
            return self;
        }
        let s = (now as f64 / n as f64).cbrt() as f32;
        self.params.spacing *= s;
        self.params.h *= s;
        if let Some(dt) = self.params.dt.as_mut() {
            *dt *= s;
        }
        self
    }

    /// Height of the highest fluid point above the box floor (along gravity) \[m\].
    pub fn fluid_height(&self) -> f32 {
        let g = self.params.gravity.normalize_or(Vec3::NEG_Y);
        let floor = if g.y <= 0.0 {
            self.params.box_min
        } else {
            self.params.box_max
        };
        let up = -g;
        let tops = self
            .blocks
            .iter()
            .map(|b| (b.max - floor).dot(up).max((b.min - floor).dot(up)))
            .chain(
                self.spheres
                    .iter()
                    .map(|s| (s.center - floor).dot(up) + s.radius),
            )
            .chain(self.fluid_mesh_tops(floor, up));
        tops.fold(0.0, f32::max)
    }

    /// The highest vertex of each placed fluid mesh above `floor` along `up` (none when the
    /// meshes cannot be read: building the particles reports that).
    fn fluid_mesh_tops(&self, floor: Vec3, up: Vec3) -> Vec<f32> {
        if self.fluid_meshes.is_empty() {
            return Vec::new();
        }
        let Ok(g) = self.geometry() else {
            return Vec::new();
        };
        g.fluid_meshes
            .iter()
            .filter_map(|(m, _)| {
                m.mesh
                    .vertices
                    .iter()
                    .map(|v| (*v - floor).dot(up))
                    .reduce(f32::max)
            })
            .collect()
    }
}

#[cfg(test)]
mod input_tests;
#[cfg(test)]
mod mesh_tests;
#[cfg(test)]
mod mutation_tests;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_build_and_validate() {
        for name in BUILTIN_NAMES {
            let s = Scene::builtin(name).unwrap();
            let p = s.particles().unwrap();
            assert!(p.len() > 1000, "{name}: {} particles", p.len());
            s.derive(&p).unwrap();
            for q in &p {
                assert!(q.pos.cmpge(s.params.box_min).all() && q.pos.cmple(s.params.box_max).all());
            }
        }
        assert_eq!(
            Scene::builtin("dam_break")
                .unwrap()
                .particles()
                .unwrap()
                .len(),
            20 * 40 * 6
        );
    }

    /// FNV-1a over the scene as Debug prints it (floats in their shortest exact form) and
    /// its particles' bits: equal fingerprints mean the same scene, bit for bit.
    fn fingerprint(s: &Scene) -> u64 {
        // The solver settings came after the pin (issue 14): a built-in keeps their defaults
        // (checked below), and they are left out of the text hashed here.
        let text = format!("{s:?}");
        let cut = text.find(", solver: ").expect("SimParams has a solver");
        let end = cut + text[cut..].find('}').expect("DfsphParams closes") + 1;
        // The meshes came after it too (issue 13): a scene without them prints them empty.
        let rest = text[end..]
            .strip_suffix(", obstacles: [], fluid_meshes: [] }")
            .map(|r| format!("{r} }}"))
            .expect("a pinned scene has no meshes");
        let mut bytes = [&text[..cut], &rest].concat().into_bytes();
        for q in s.particles().unwrap() {
            for v in q.pos.to_array().into_iter().chain(q.vel.to_array()) {
                bytes.extend_from_slice(&v.to_bits().to_le_bytes());
            }
        }
        bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
            (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
        })
    }

    /// The fingerprints of the scenes as Rust code built them, before they became the files
    /// of `scenes/` (commit 33491d9 checked the files against that code): a built-in scene
    /// keeps its particles, bit for bit, and its parameters.
    #[test]
    fn the_builtins_are_the_scenes_they_were() {
        let pinned = [
            ("dam_break", 0x1eaa_3999_8571_dbce),
            ("still_water", 0xcd3c_0506_6dbf_99e1),
            ("drop", 0x2179_a6a0_eb64_e207),
            ("original", 0x9401_538b_7aef_0e7f),
        ];
        // Scenes added since (with meshes: dam_break_obstacle) are checked by their own tests.
        assert_eq!(pinned.map(|(n, _)| n), BUILTIN_NAMES[..4]);
        for (name, fingerprint_then) in pinned {
            let s = Scene::builtin(name).unwrap();
            assert_eq!(s.name, name);
            assert_eq!(s.params.solver, crate::Solver::Wcsph, "{name}");
            assert_eq!(s.params.dfsph, crate::DfsphParams::default(), "{name}");
            assert_eq!(fingerprint(&s), fingerprint_then, "{name}");
        }
        assert!(matches!(
            Scene::builtin_toml("nope"),
            Err(SceneError::UnknownBuiltin(_))
        ));
    }

    #[test]
    fn toml_round_trips_and_errors_point_at_the_line() {
        let s = Scene::builtin("drop").unwrap();
        let back = Scene::from_toml(&s.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!(back, s);
        let bad = "name = \"t\"\n[params]\nspacing = 0.01\nsmoothing = 2\n";
        let e = Scene::from_toml(bad, Path::new("bad.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.toml:4:1:"), "{e}");
        assert!(e.contains("smoothing"), "{e}");
        let e = Scene::from_toml("name = 3\n", Path::new("n.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("n.toml:1:8:"), "{e}");
    }

    #[test]
    fn jitter_is_seeded_and_bounded() {
        let s = Scene::builtin("dam_break").unwrap();
        let a = s.particles().unwrap();
        assert_eq!(a, s.particles().unwrap());
        let mut t = s.clone();
        t.seed = 2;
        assert_ne!(a, t.particles().unwrap());
        t.jitter = 0.0;
        let lattice = t.particles().unwrap();
        let dx = s.params.spacing;
        let mut max = 0.0f32;
        for (j, l) in a.iter().zip(&lattice) {
            max = max.max((j.pos - l.pos).abs().max_element());
        }
        assert!(
            max <= DEFAULT_JITTER * dx * 1.0001 && max > 0.8 * DEFAULT_JITTER * dx,
            "max jitter {max}"
        );
        let (lo, hi) = (s.params.box_min + 0.5 * dx, s.params.box_max - 0.5 * dx);
        assert!(a
            .iter()
            .all(|q| q.pos.cmpge(lo).all() && q.pos.cmple(hi).all()));
    }

    #[test]
    fn rescaling_reaches_about_n() {
        for n in [3000, 20_000] {
            let s = Scene::builtin("still_water").unwrap().with_particles(n);
            let got = s.particles().unwrap().len() as f64;
            assert!((got / n as f64 - 1.0).abs() < 0.2, "asked {n}, got {got}");
        }
    }

    #[test]
    fn malformed_shapes_are_refused() {
        let mut s = Scene::builtin("drop").unwrap();
        s.spheres[0].radius = -1.0;
        assert!(s.particles().unwrap_err().to_string().contains("sphere 0"));
        let mut s = Scene::builtin("drop").unwrap();
        s.blocks[0].max.x = -1.0;
        assert!(s.particles().unwrap_err().to_string().contains("block 0"));
        let mut s = Scene::builtin("drop").unwrap();
        s.blocks.clear();
        s.spheres.clear();
        assert!(s
            .particles()
            .unwrap_err()
            .to_string()
            .contains("no particle"));
    }
}
