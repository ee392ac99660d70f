//! A scene's triangle meshes: `[[obstacle]]` (a body the fluid stays out of, or with
//! `fluid = "inside"` a container it stays in) and `[[fluid_mesh]]` (a closed shape filled
//! with the lattice). Each names a mesh file (OBJ, STL, PLY), relative to the scene file (a
//! built-in scene's meshes are embedded beside it), or is given from code as a
//! [`TriMesh`]; each is placed by [`Transform`] (scale, then rotations about x, y and z in
//! that order, then translation) and checked ([`crate::geometry::check`]); a refused mesh is
//! reported with the scene file and the line of its table.
//!
//! ```toml
//! [[obstacle]]
//! mesh = "box.obj"            # relative to this file
//! scale = [1.0, 1.0, 1.0]     # per axis, first
//! rotate = [0.0, 0.0, 0.0]    # degrees about x, then y, then z
//! translate = [0.5, 0.0, 0.1] # [m], last
//! fluid = "outside"           # or "inside": a container
//! [obstacle.motion]           # optional: the obstacle moves (see crate::geometry::motion)
//! kind = "sine"               # or "velocity", "rotation"
//! axis = [1.0, 0.0, 0.0]
//! amplitude = 0.04            # [m]
//! period = 1.0                # [s]
//! [[fluid_mesh]]
//! mesh = "blob.stl"
//! velocity = [0.0, -1.0, 0.0]
//! ```

use super::{Scene, SceneError};
use crate::geometry::{
    check, load_mesh_bytes, load_mesh_file, MeshError, MeshFormat, MeshQuery, Motion, Transform,
    TriMesh,
};
use crate::params::strict_vec3;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which side of an obstacle's surface the fluid is on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FluidSide {
    /// A body in the fluid: the fluid stays outside (the default).
    #[default]
    Outside,
    /// A container: the fluid stays inside.
    Inside,
}

fn one() -> Vec3 {
    Vec3::ONE
}

/// Where a mesh table came from: the scene file, the line of its `[[…]]` header, and whether
/// the scene is a built-in (its meshes are embedded).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Origin {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub builtin: bool,
}

/// A boundary from a triangle mesh. Two are equal when they say the same (where their table
/// was read from does not count).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// The mesh file (`.obj`, `.stl`, `.ply`), relative to the scene file; when
    /// [`Obstacle::geometry`] is given, only its name in messages.
    pub mesh: String,
    /// Scale per axis, applied first. Default 1.
    #[serde(default = "one", with = "strict_vec3")]
    pub scale: Vec3,
    /// Rotation \[degrees\] about x, then y, then z, after the scale. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub rotate: Vec3,
    /// Translation \[m\], last. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub translate: Vec3,
    /// The fluid's side: outside (an obstacle, the default) or inside (a container).
    #[serde(default)]
    pub fluid: FluidSide,
    /// How the obstacle moves, from where the transform puts it at t = 0 (`[obstacle.motion]`,
    /// see [`Motion`]); `None`, the default: it stands still.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
    /// The mesh itself, given from code (in the mesh's own coordinates, before the transform);
    /// `None` reads [`Obstacle::mesh`].
    #[serde(skip)]
    pub geometry: Option<TriMesh>,
    #[serde(skip)]
    pub(crate) origin: Option<Origin>,
}

impl PartialEq for Obstacle {
    fn eq(&self, o: &Self) -> bool {
        (
            &self.mesh,
            self.transform(),
            self.fluid,
            self.motion,
            &self.geometry,
        ) == (&o.mesh, o.transform(), o.fluid, o.motion, &o.geometry)
    }
}

impl PartialEq for FluidMesh {
    fn eq(&self, o: &Self) -> bool {
        (&self.mesh, self.transform(), self.velocity, &self.geometry)
            == (&o.mesh, o.transform(), o.velocity, &o.geometry)
    }
}

impl Obstacle {
    /// An obstacle from a mesh built in code, not moved; `name` appears in messages.
    pub fn from_mesh(name: &str, mesh: TriMesh, fluid: FluidSide) -> Self {
        Self {
            mesh: name.into(),
            scale: Vec3::ONE,
            rotate: Vec3::ZERO,
            translate: Vec3::ZERO,
            fluid,
            motion: None,
            geometry: Some(mesh),
            origin: None,
        }
    }

    /// This obstacle placed by `transform` (scale, rotate, translate) at t = 0.
    pub fn placed(mut self, transform: Transform) -> Self {
        self.scale = transform.scale;
        self.rotate = transform.rotate;
        self.translate = transform.translate;
        self
    }

    /// This obstacle moving by `motion` from its placement at t = 0. From code:
    ///
    /// ```
    /// use sph_core::geometry::{Motion, Transform, TriMesh};
    /// use sph_core::glam::Vec3;
    /// use sph_core::reference::CpuSolver;
    /// use sph_core::scene::{FluidSide, Obstacle, Scene};
    ///
    /// let mut scene = Scene::builtin("still_water").unwrap().with_particles(2000);
    /// // A paddle 4 cm thick standing in the pool, pushed to and fro along x.
    /// let paddle = TriMesh::cuboid(Vec3::ZERO, Vec3::new(0.04, 0.15, 0.1));
    /// let placed = Transform { translate: Vec3::new(0.03, 0.0, 0.0), ..Transform::default() };
    /// let sine = Motion::Sine { axis: Vec3::X, amplitude: 0.01, period: 0.5 };
    /// scene.obstacles.push(
    ///     Obstacle::from_mesh("paddle", paddle, FluidSide::Outside)
    ///         .placed(placed)
    ///         .with_motion(sine),
    /// );
    /// let mut solver = CpuSolver::new(&scene).unwrap();
    /// solver.run(50);
    /// let b = solver.boundary().unwrap();
    /// assert!(b.is_moving() && b.time == solver.time());
    /// ```
    pub fn with_motion(mut self, motion: Motion) -> Self {
        self.motion = Some(motion);
        self
    }

    /// The placement.
    pub fn transform(&self) -> Transform {
        Transform {
            scale: self.scale,
            rotate: self.rotate,
            translate: self.translate,
        }
    }
}

/// A fluid shape from a closed triangle mesh, filled with the lattice (equality as for
/// [`Obstacle`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidMesh {
    /// The mesh file, relative to the scene file (see [`Obstacle::mesh`]).
    pub mesh: String,
    /// Scale per axis, applied first. Default 1.
    #[serde(default = "one", with = "strict_vec3")]
    pub scale: Vec3,
    /// Rotation \[degrees\] about x, then y, then z. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub rotate: Vec3,
    /// Translation \[m\]. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub translate: Vec3,
    /// Initial velocity \[m/s\]. Default 0.
    #[serde(default, with = "strict_vec3")]
    pub velocity: Vec3,
    /// The mesh itself, given from code; `None` reads [`FluidMesh::mesh`].
    #[serde(skip)]
    pub geometry: Option<TriMesh>,
    #[serde(skip)]
    pub(crate) origin: Option<Origin>,
}

impl FluidMesh {
    /// A fluid shape from a mesh built in code, not moved, at rest.
    pub fn from_mesh(name: &str, mesh: TriMesh) -> Self {
        Self {
            mesh: name.into(),
            scale: Vec3::ONE,
            rotate: Vec3::ZERO,
            translate: Vec3::ZERO,
            velocity: Vec3::ZERO,
            geometry: Some(mesh),
            origin: None,
        }
    }

    /// The placement.
    pub fn transform(&self) -> Transform {
        Transform {
            scale: self.scale,
            rotate: self.rotate,
            translate: self.translate,
        }
    }
}

/// A placed, checked mesh with its queries.
#[derive(Clone, Debug)]
pub struct PlacedMesh {
    /// "obstacle 0 (`box.obj`)", for messages.
    pub label: String,
    /// The mesh in scene coordinates.
    pub mesh: TriMesh,
    /// Its inside test and closest points (at t = 0 for a moving obstacle: query a point
    /// moved back by [`crate::geometry::Pose::invert`]).
    pub query: MeshQuery,
    /// How it moves (always `None` for a fluid shape).
    pub motion: Option<Motion>,
}

/// A scene's meshes, loaded, placed and checked: what the lattice and the solvers use.
#[derive(Clone, Debug, Default)]
pub struct SceneGeometry {
    /// The obstacles and containers, with the fluid's side of each.
    pub obstacles: Vec<(PlacedMesh, FluidSide)>,
    /// The fluid shapes, with their initial velocities.
    pub fluid_meshes: Vec<(PlacedMesh, Vec3)>,
}

/// How close a lattice site may come to a boundary surface, in spacings. The lattice's first
/// sites sit half a spacing from a box wall; a site nearer a boundary's particles than that
/// starts with a density well above ρ0 (the boundary's share at distance 0 is a full
/// neighbour's). A little under ½, so a face on a lattice plane keeps its first layer.
pub const CLEARANCE_SPACINGS: f32 = 0.45;

impl SceneGeometry {
    /// Whether a site is in the fluid's part of space: outside every obstacle, inside every
    /// container, and at least `clearance` from each of their surfaces.
    pub fn allows(&self, site: Vec3, clearance: f32) -> bool {
        self.obstacles.iter().all(|(m, side)| {
            // Nearer the surface than the clearance: refused on either side.
            if m.query.closest_within(site, clearance).is_some() {
                return false;
            }
            let inside = m.query.contains(site);
            match side {
                FluidSide::Outside => !inside,
                FluidSide::Inside => inside,
            }
        })
    }

    /// Whether the scene has no obstacle (the solvers then run exactly as without meshes).
    pub fn no_obstacles(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// Whether an obstacle moves.
    pub fn any_moving(&self) -> bool {
        self.obstacles.iter().any(|(m, _)| m.motion.is_some())
    }

    /// Refuses a motion that carries an obstacle out of the box `[lo, hi]` (grown by `slack`)
    /// between t = 0 and `end` \[s\]: every vertex is checked at the path's extremes (a
    /// translation, a sine) or at every degree (a rotation). The neighbour grid covers the
    /// box; a body outside it would crowd its border cells, and no fluid is there to push.
    pub fn check_motions(&self, lo: Vec3, hi: Vec3, slack: f32, end: f64) -> Result<(), String> {
        let (glo, ghi) = (lo - slack, hi + slack);
        for (m, _) in &self.obstacles {
            let Some(motion) = m.motion else { continue };
            for pose in motion.sample_poses(end) {
                let out = m
                    .mesh
                    .vertices
                    .iter()
                    .map(|&v| pose.apply(v))
                    .find(|p| p.cmplt(glo).any() || p.cmpgt(ghi).any());
                if let Some(p) = out {
                    return Err(format!(
                        "{}: its motion ({}) carries it out of the box {lo:?}..{hi:?} (by more than {slack} m) within t = {end} s (a vertex reaches {p:?}); shorten the run, or change the motion or the box",
                        m.label,
                        motion.kind()
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The built-in scenes' meshes (`scenes/meshes/`), embedded as the scenes are.
const BUILTIN_MESHES: [(&str, &[u8]); 4] = [
    (
        "meshes/spheric_box.obj",
        include_bytes!("../../../../scenes/meshes/spheric_box.obj"),
    ),
    (
        "meshes/unit_cube.obj",
        include_bytes!("../../../../scenes/meshes/unit_cube.obj"),
    ),
    (
        "meshes/cylinder.obj",
        include_bytes!("../../../../scenes/meshes/cylinder.obj"),
    ),
    (
        "meshes/torus.obj",
        include_bytes!("../../../../scenes/meshes/torus.obj"),
    ),
];

/// What a mesh table says, for [`place`].
struct MeshSpec<'a> {
    kind: &'static str,
    index: usize,
    file: &'a str,
    transform: Transform,
    geometry: Option<&'a TriMesh>,
    origin: Option<&'a Origin>,
}

impl Scene {
    /// Refuses a motion that carries an obstacle of `geometry` (this scene's) out of the box
    /// by more than a spacing within a run of `end` seconds
    /// ([`SceneGeometry::check_motions`]).
    pub fn check_motions(&self, geometry: &SceneGeometry, end: f64) -> Result<(), SceneError> {
        let p = &self.params;
        geometry
            .check_motions(p.box_min, p.box_max, p.spacing, end)
            .map_err(|what| SceneError::Shape {
                scene: self.short_name(),
                what,
            })
    }

    /// Loads, places and checks the scene's meshes (none: an empty geometry, no file read).
    pub fn geometry(&self) -> Result<SceneGeometry, SceneError> {
        let mut out = SceneGeometry::default();
        for (index, o) in self.obstacles.iter().enumerate() {
            let spec = MeshSpec {
                kind: "obstacle",
                index,
                file: &o.mesh,
                transform: o.transform(),
                geometry: o.geometry.as_ref(),
                origin: o.origin.as_ref(),
            };
            let mut placed = self.place(&spec)?;
            if let Some(m) = o.motion {
                if let Some(problem) = m.problem() {
                    return Err(SceneError::Shape {
                        scene: self.short_name(),
                        what: format!("{}: motion ({}): {problem}", placed.label, m.kind()),
                    });
                }
                placed.motion = Some(m);
            }
            out.obstacles.push((placed, o.fluid));
        }
        for (index, f) in self.fluid_meshes.iter().enumerate() {
            let spec = MeshSpec {
                kind: "fluid_mesh",
                index,
                file: &f.mesh,
                transform: f.transform(),
                geometry: f.geometry.as_ref(),
                origin: f.origin.as_ref(),
            };
            out.fluid_meshes.push((self.place(&spec)?, f.velocity));
        }
        Ok(out)
    }

    fn place(&self, spec: &MeshSpec) -> Result<PlacedMesh, SceneError> {
        let label = format!("{} {} (`{}`)", spec.kind, spec.index, spec.file);
        let err = |source: MeshError| SceneError::Mesh {
            at: match spec.origin {
                Some(Origin {
                    file,
                    line: Some(line),
                    ..
                }) => format!("{}:{line}", file.display()),
                Some(Origin { file, .. }) => file.display().to_string(),
                None => format!("scene '{}'", self.short_name()),
            },
            what: label.clone(),
            source,
        };
        if !spec.transform.is_valid() {
            return Err(SceneError::Shape {
                scene: self.short_name(),
                what: format!(
                    "{label}: scale, rotate and translate must be finite, with no zero scale factor"
                ),
            });
        }
        let raw = match spec.geometry {
            Some(m) => m.clone(),
            None => load(spec.file, spec.origin).map_err(err)?,
        };
        let mesh = raw.transformed(&spec.transform);
        check::check_mesh(&mesh).map_err(err)?;
        let query = MeshQuery::new(&mesh).map_err(err)?;
        check::check_thickness(&mesh, &query, self.params.spacing).map_err(err)?;
        Ok(PlacedMesh {
            label,
            mesh,
            query,
            motion: None,
        })
    }
}

/// The embedded bytes of a built-in scene's mesh, for the tests.
#[cfg(test)]
pub(super) fn builtin_mesh_bytes(file: &str) -> Option<&'static [u8]> {
    builtin_mesh(file)
}

/// The embedded mesh of the built-in scenes named `file`, if there is one.
fn builtin_mesh(file: &str) -> Option<&'static [u8]> {
    BUILTIN_MESHES
        .iter()
        .find(|(n, _)| *n == file)
        .map(|(_, b)| *b)
}

/// Reads a mesh named in a scene: embedded for a built-in scene; else relative to the scene
/// file's folder (or as given, for a scene from code), and where no such file exists but the
/// name is a built-in scene's mesh, that mesh (so that a copy of a built-in scene, `sph scenes
/// --show NAME > my.toml`, runs anywhere).
fn load(file: &str, origin: Option<&Origin>) -> Result<TriMesh, MeshError> {
    let embedded = |bytes| load_mesh_bytes(MeshFormat::from_name(file)?, bytes);
    if origin.is_some_and(|o| o.builtin) {
        let bytes = builtin_mesh(file).ok_or_else(|| {
            MeshError::Io(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("no mesh `{file}` is embedded with the built-in scenes"),
            ))
        })?;
        return embedded(bytes);
    }
    let path = Path::new(file);
    let path = match origin.and_then(|o| o.file.parent()) {
        Some(dir) if path.is_relative() => dir.join(path),
        _ => path.to_owned(),
    };
    if let (false, Some(bytes)) = (path.exists(), builtin_mesh(file)) {
        return embedded(bytes);
    }
    load_mesh_file(&path).map_err(|e| match e {
        MeshError::Io(io) => MeshError::Io(std::io::Error::new(
            io.kind(),
            format!("{}: {io}", path.display()),
        )),
        e => e,
    })
}

/// Gives each `[[obstacle]]` and `[[fluid_mesh]]` its origin: the scene file and the line of
/// its table header (none for inline tables).
pub(super) fn mark_origins(scene: &mut Scene, text: &str, path: &Path, builtin: bool) {
    let lines = |header: &str| -> Vec<usize> {
        text.lines()
            .enumerate()
            .filter(|(_, l)| {
                let l = l.trim_start();
                l.strip_prefix("[[")
                    .and_then(|r| r.split_once("]]"))
                    .is_some_and(|(name, _)| name.trim() == header)
            })
            .map(|(k, _)| k + 1)
            .collect()
    };
    let origin = |line: Option<usize>| Origin {
        file: path.to_owned(),
        line,
        builtin,
    };
    let at = lines("obstacle");
    for (k, o) in scene.obstacles.iter_mut().enumerate() {
        o.origin = Some(origin(at.get(k).copied()));
    }
    let at = lines("fluid_mesh");
    for (k, f) in scene.fluid_meshes.iter_mut().enumerate() {
        f.origin = Some(origin(at.get(k).copied()));
    }
}
