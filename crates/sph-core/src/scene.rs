//! Scenes: a box, fluid blocks and spheres filled with a jittered lattice, and the parameters.
//!
//! A scene is read from TOML (unknown keys are refused; errors name file, line and column) or
//! taken from the built-ins, the TOML files of `scenes/` embedded here: `dam_break` (Martin &
//! Moyce's column, n² = 2), `still_water` (a resting pool), `drop` (a ball into a pool) and
//! `original` (the original program's slab and two balls, with correct physics).
//! `sph scenes --show NAME` prints one, to copy and edit.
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

use crate::params::{Derived, ParamError, SimParams};
use glam::{UVec3, Vec3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// An axis-aligned block of fluid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Lower corner \[m\].
    pub min: Vec3,
    /// Upper corner \[m\].
    pub max: Vec3,
    /// Initial velocity \[m/s\]. Default 0.
    #[serde(default)]
    pub velocity: Vec3,
}

/// A ball of fluid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Centre \[m\].
    pub center: Vec3,
    /// Radius \[m\].
    pub radius: f32,
    /// Initial velocity \[m/s\]. Default 0.
    #[serde(default)]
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
    /// Scene name (file stem for files).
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
}

/// A scene that cannot be read or built.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The scene file cannot be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The scene file is not valid TOML or not a valid scene.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// No built-in scene of that name.
    #[error("no built-in scene named '{0}' (known: {known})", known = BUILTIN_NAMES.join(", "))]
    UnknownBuiltin(String),
    /// A shape of the scene is malformed.
    #[error("scene '{scene}': {what}")]
    Shape { scene: String, what: String },
    /// The parameters are unsound.
    #[error("scene '{scene}': {source}")]
    Params { scene: String, source: ParamError },
}

/// The built-in scenes' TOML files (`scenes/` at the top of the repository), the default
/// first; embedded, so that a binary needs no file beside it. A scene added here is known to
/// `sph scenes`, `sph run NAME` and the viewer's number keys.
const BUILTIN_FILES: [(&str, &str); 4] = [
    ("dam_break", include_str!("../../../scenes/dam_break.toml")),
    (
        "still_water",
        include_str!("../../../scenes/still_water.toml"),
    ),
    ("drop", include_str!("../../../scenes/drop.toml")),
    ("original", include_str!("../../../scenes/original.toml")),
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
        Scene::from_toml(text, &Path::new("scenes").join(format!("{name}.toml")))
    }

    /// The TOML file of a built-in scene, comments and all: a start for a scene of one's own.
    pub fn builtin_toml(name: &str) -> Result<&'static str, SceneError> {
        BUILTIN_FILES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| *text)
            .ok_or_else(|| SceneError::UnknownBuiltin(name.into()))
    }

    /// Parses a scene from TOML text; `path` names the source in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scene, SceneError> {
        toml::from_str::<Scene>(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|s| {
                    let before = &text[..s.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                    (line, column)
                })
                .unwrap_or((1, 1));
            SceneError::Parse {
                path: path.to_owned(),
                line,
                column,
                message: e.message().to_owned(),
            }
        })
    }

    /// Reads a scene file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_owned(),
            source,
        })?;
        Scene::from_toml(&text, path)
    }

    /// A built-in name, or else a path to a TOML file.
    pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
        if BUILTIN_NAMES.contains(&name_or_path) {
            return Scene::builtin(name_or_path);
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            Scene::from_file(path)
        } else {
            Err(SceneError::UnknownBuiltin(name_or_path.into()))
        }
    }

    /// This scene as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scene always serialises")
    }

    fn check_shapes(&self) -> Result<(), SceneError> {
        let err = |what: String| SceneError::Shape {
            scene: self.name.clone(),
            what,
        };
        for (i, b) in self.blocks.iter().enumerate() {
            if !(b.min.is_finite() && b.max.is_finite() && b.velocity.is_finite()) {
                return Err(err(format!("block {i} has a non-finite value")));
            }
            if !b.min.cmplt(b.max).all() {
                return Err(err(format!(
                    "block {i}: min {:?} must be below max {:?} on every axis",
                    b.min, b.max
                )));
            }
        }
        for (i, s) in self.spheres.iter().enumerate() {
            if !(s.center.is_finite() && s.radius.is_finite() && s.velocity.is_finite())
                || s.radius <= 0.0
            {
                return Err(err(format!(
                    "sphere {i} needs a finite centre and velocity and a radius > 0"
                )));
            }
        }
        if !(0.0..=0.45).contains(&self.jitter) {
            return Err(err(format!(
                "jitter = {} must be within [0, 0.45] (a fraction of the spacing)",
                self.jitter
            )));
        }
        Ok(())
    }

    /// Lattice sites of the box: count per axis.
    fn lattice_dims(&self) -> UVec3 {
        let p = &self.params;
        ((p.box_max - p.box_min) / p.spacing)
            .floor()
            .max(Vec3::ZERO)
            .as_uvec3()
    }

    /// The initial particles: box lattice sites (spacing Δx, half a spacing from the walls) that
    /// lie in a block or sphere, jittered but kept at least Δx/2 from the walls. The order is
    /// the lattice order, x slowest.
    pub fn particles(&self) -> Result<Vec<InitialParticle>, SceneError> {
        self.check_shapes()?;
        let p = &self.params;
        // Refuse unsound parameters (h ≤ 0, NaN, …) before they shape the lattice; the time
        // step is checked again for the particles' own speeds in `derive`.
        p.derive(0.0).map_err(|source| SceneError::Params {
            scene: self.name.clone(),
            source,
        })?;
        let dims = self.lattice_dims();
        let sites = dims.x as u64 * dims.y as u64 * dims.z as u64;
        if sites > 4 * p.max_particles as u64 + 1_000_000 {
            return Err(SceneError::Params {
                scene: self.name.clone(),
                source: ParamError::TooManyParticles {
                    count: sites,
                    max: p.max_particles as u64,
                },
            });
        }
        let mut out = Vec::new();
        // Jitter never brings a particle nearer a wall than the lattice's half spacing: its
        // mirror image (see `reference::walls`) would sit closer than a neighbour does and
        // raise its density by several percent per wall.
        let margin = 0.5 * p.spacing;
        for x in 0..dims.x {
            for y in 0..dims.y {
                for z in 0..dims.z {
                    let site = p.box_min + (UVec3::new(x, y, z).as_vec3() + 0.5) * p.spacing;
                    let vel = self
                        .blocks
                        .iter()
                        .find(|b| site.cmpge(b.min).all() && site.cmplt(b.max).all())
                        .map(|b| b.velocity)
                        .or_else(|| {
                            self.spheres
                                .iter()
                                .find(|s| site.distance_squared(s.center) < s.radius * s.radius)
                                .map(|s| s.velocity)
                        });
                    let Some(vel) = vel else { continue };
                    let id = (x as u64 * dims.y as u64 + y as u64) * dims.z as u64 + z as u64;
                    let j = Vec3::new(
                        site_noise(self.seed, id, 0),
                        site_noise(self.seed, id, 1),
                        site_noise(self.seed, id, 2),
                    );
                    let pos = (site + j * self.jitter * p.spacing)
                        .clamp(p.box_min + margin, p.box_max - margin);
                    out.push(InitialParticle { pos, vel });
                }
            }
        }
        p.check_count(out.len())
            .map_err(|source| SceneError::Params {
                scene: self.name.clone(),
                source,
            })?;
        Ok(out)
    }

    /// Checks the parameters for these particles and returns the derived values.
    pub fn derive(&self, particles: &[InitialParticle]) -> Result<Derived, SceneError> {
        let v0 = particles.iter().map(|q| q.vel.length()).fold(0.0, f32::max);
        self.params.derive(v0).map_err(|source| SceneError::Params {
            scene: self.name.clone(),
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
            );
        tops.fold(0.0, f32::max)
    }
}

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
        let mut bytes = format!("{s:?}").into_bytes();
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
        assert_eq!(pinned.map(|(n, _)| n), BUILTIN_NAMES);
        for (name, fingerprint_then) in pinned {
            let s = Scene::builtin(name).unwrap();
            assert_eq!(s.name, name);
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
