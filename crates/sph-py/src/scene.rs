//! `sph.Scene`: a built-in scene, a TOML scene file or text, with the particle count and any
//! parameter changed from Python. Every scene is checked when it is made (shapes, parameters,
//! the derived time step), so a bad one raises `ValueError` at once, with the message the
//! `sph` command prints for it.

use crate::errors::value_error;
use crate::toml_py::{to_python, to_toml};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sph_core::scene::{Scene, BUILTIN_NAMES};
use sph_core::{Derived, SimParams};
use std::path::{Path, PathBuf};

/// A scene: the box, the parameters and the fluid's initial shapes.
#[pyclass(module = "sph", name = "Scene", frozen)]
pub struct PyScene {
    pub scene: Scene,
    count: usize,
    derived: Derived,
}

impl PyScene {
    /// `scene` rescaled to about `particles` particles, checked.
    pub fn checked(scene: Scene, particles: Option<usize>) -> PyResult<Self> {
        let scene = match particles {
            Some(0) => return Err(value_error("particles must be at least 1, got 0")),
            Some(n) => scene.with_particles(n),
            None => scene,
        };
        let initial = scene.particles().map_err(value_error)?;
        let derived = scene.derive(&initial).map_err(value_error)?;
        Ok(Self {
            count: initial.len(),
            scene,
            derived,
        })
    }
}

/// 3 floats as a tuple.
fn tuple3(v: glam::Vec3) -> (f32, f32, f32) {
    (v.x, v.y, v.z)
}

#[pymethods]
impl PyScene {
    /// A built-in scene by name (`sph.builtin_scenes()` lists them), rescaled to about
    /// `particles` particles when given.
    #[staticmethod]
    #[pyo3(signature = (name, particles = None))]
    fn builtin(name: &str, particles: Option<usize>) -> PyResult<Self> {
        Self::checked(Scene::builtin(name).map_err(value_error)?, particles)
    }

    /// A built-in name, or else the path of a TOML scene file (at most 1 MiB), rescaled to
    /// about `particles` particles when given.
    #[staticmethod]
    #[pyo3(signature = (name_or_path, particles = None))]
    fn load(name_or_path: PathBuf, particles: Option<usize>) -> PyResult<Self> {
        let scene = match name_or_path.to_str() {
            Some(s) => Scene::load(s),
            None => Scene::from_file(&name_or_path),
        };
        Self::checked(scene.map_err(value_error)?, particles)
    }

    /// A scene from TOML text (the format of `sph scenes --show NAME`); `path` names the
    /// text in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, path = "<string>", particles = None))]
    fn from_toml(text: &str, path: &str, particles: Option<usize>) -> PyResult<Self> {
        let scene = Scene::from_toml(text, Path::new(path)).map_err(value_error)?;
        Self::checked(scene, particles)
    }

    /// The same scene rescaled (spacing, h and a given dt in proportion) to about `n`
    /// particles.
    fn with_particles(&self, n: usize) -> PyResult<Self> {
        Self::checked(self.scene.clone(), Some(n))
    }

    /// The same scene with parameters changed, by the names of a scene file's `[params]`
    /// (`viscosity=0.1`, `formulation="classic"`, `gravity=[0, -9.81, 0]`, `dt=None` to have
    /// the time step chosen, ...). Unknown names and bad values raise `ValueError`.
    #[pyo3(signature = (**params))]
    fn with_params(&self, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut value = toml::Value::try_from(self.scene.params).map_err(value_error)?;
        let Some(table) = value.as_table_mut() else {
            unreachable!("parameters serialise as a table")
        };
        for (key, v) in params.into_iter().flatten() {
            let key: String = key.extract()?;
            if v.is_none() {
                table.remove(&key);
            } else {
                let v = to_toml(&key, &v)?;
                table.insert(key, v);
            }
        }
        let params: SimParams = value.try_into().map_err(|e: toml::de::Error| {
            value_error(format!(
                "scene '{}': [params]: {}",
                self.scene.name,
                e.message()
            ))
        })?;
        let mut scene = self.scene.clone();
        scene.params = params;
        Self::checked(scene, None)
    }

    /// The scene as TOML text.
    fn to_toml(&self) -> String {
        self.scene.to_toml()
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scene.name
    }

    /// One line saying what the scene shows.
    #[getter]
    fn description(&self) -> &str {
        &self.scene.description
    }

    /// Number of particles the scene starts with.
    #[getter]
    fn particle_count(&self) -> usize {
        self.count
    }

    /// Every parameter by its scene-file name (`dt` only when the scene gives one).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = toml::Value::try_from(self.scene.params).map_err(value_error)?;
        to_python(py, &value)
    }

    /// Lattice spacing Δx \[m\].
    #[getter]
    fn spacing(&self) -> f32 {
        self.scene.params.spacing
    }

    /// Smoothing length (kernel support) h \[m\].
    #[getter]
    fn h(&self) -> f32 {
        self.scene.params.h
    }

    /// The time step \[s\]: the scene's own, or the one chosen from the stability limits.
    #[getter]
    fn dt(&self) -> f32 {
        self.derived.dt
    }

    /// Particle mass \[kg\].
    #[getter]
    fn mass(&self) -> f32 {
        self.derived.mass
    }

    /// The box's lower corner \[m\].
    #[getter]
    fn box_min(&self) -> (f32, f32, f32) {
        tuple3(self.scene.params.box_min)
    }

    /// The box's upper corner \[m\].
    #[getter]
    fn box_max(&self) -> (f32, f32, f32) {
        tuple3(self.scene.params.box_max)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, particles={}, spacing={} m, dt={:e} s)",
            self.scene.name, self.count, self.scene.params.spacing, self.derived.dt
        )
    }
}

/// Names of the built-in scenes, the default first.
#[pyfunction]
pub fn builtin_scenes() -> Vec<&'static str> {
    BUILTIN_NAMES.to_vec()
}

/// The TOML text of a built-in scene, comments included: a start for a scene of one's own.
#[pyfunction]
pub fn builtin_scene_toml(name: &str) -> PyResult<&'static str> {
    Scene::builtin_toml(name).map_err(value_error)
}
