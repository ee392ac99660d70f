//! `sph.Mesh` (a surface mesh as NumPy arrays), `sph.Mesher` (the GPU mesher
//! `sph_wgpu::GpuSurface` or the CPU reference `sph_core::surface::reconstruct` for positions
//! from Python) and `sph.reconstruct` (the CPU reference, no object to keep).

use crate::device::{self, BackendKind};
use crate::errors::{gpu_error, surface_error, value_error, write_error};
use glam::Vec3;
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray2, PyArrayLike2, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use sph_core::surface::{reconstruct as reconstruct_cpu, Mesh, SurfaceParams};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{GpuContext, Pipelines};
use std::path::PathBuf;

/// The surface settings, checked by the mesher (`ValueError` names the one out of range).
pub fn surface_params(radius: f32, cell: f32, iso: f32, kernel: &str) -> PyResult<SurfaceParams> {
    let kernel = match kernel {
        "isotropic" => sph_core::surface::SurfaceKernel::Isotropic,
        "anisotropic" => sph_core::surface::SurfaceKernel::Anisotropic,
        other => {
            return Err(value_error(format!(
                "kernel {other:?} is not one of 'isotropic', 'anisotropic'"
            )))
        }
    };
    Ok(SurfaceParams {
        radius,
        cell,
        iso,
        kernel,
        ..SurfaceParams::default()
    })
}

/// A surface mesh: vertices, outward unit normals and counter-clockwise triangles.
#[pyclass(module = "sph", name = "Mesh", frozen)]
pub struct PyMesh {
    /// Vertex positions \[m\], shape (V, 3), float32.
    #[pyo3(get)]
    vertices: Py<PyArray2<f32>>,
    /// Outward unit normals, one per vertex, shape (V, 3), float32.
    #[pyo3(get)]
    normals: Py<PyArray2<f32>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside, shape (T, 3), uint32.
    #[pyo3(get)]
    triangles: Py<PyArray2<u32>>,
    comments: Vec<String>,
}

impl PyMesh {
    /// Hands the mesh's arrays to NumPy (their memory moves, nothing is copied); `comments`
    /// go into the files it writes.
    pub fn new(py: Python<'_>, mesh: Mesh, comments: Vec<String>) -> PyResult<Self> {
        let (v, t) = (mesh.positions.len(), mesh.indices.len());
        let flat = |rows: Vec<Vec3>| -> PyResult<Py<PyArray2<f32>>> {
            let flat: Vec<f32> =
                bytemuck::allocation::try_cast_vec(rows).map_err(|(e, _)| value_error(e))?;
            let a = Array2::from_shape_vec((v, 3), flat).map_err(value_error)?;
            Ok(a.into_pyarray(py).unbind())
        };
        let indices: Vec<u32> =
            bytemuck::allocation::try_cast_vec(mesh.indices).map_err(|(e, _)| value_error(e))?;
        Ok(Self {
            vertices: flat(mesh.positions)?,
            normals: flat(mesh.normals)?,
            triangles: Array2::from_shape_vec((t, 3), indices)
                .map_err(value_error)?
                .into_pyarray(py)
                .unbind(),
            comments,
        })
    }

    /// The arrays, as they are now, copied into sph-core's `Mesh`.
    fn to_mesh(&self, py: Python<'_>) -> PyResult<Mesh> {
        let rows = |a: &Py<PyArray2<f32>>| -> PyResult<Vec<Vec3>> {
            let a = a.bind(py).readonly();
            let flat = a.as_slice().map_err(value_error)?;
            Ok(bytemuck::try_cast_slice(flat)
                .map_err(value_error)?
                .to_vec())
        };
        let t = self.triangles.bind(py).readonly();
        let flat = t.as_slice().map_err(value_error)?;
        Ok(Mesh {
            positions: rows(&self.vertices)?,
            normals: rows(&self.normals)?,
            indices: bytemuck::try_cast_slice(flat)
                .map_err(value_error)?
                .to_vec(),
        })
    }
}

#[pymethods]
impl PyMesh {
    /// Number of vertices.
    #[getter]
    fn vertex_count(&self, py: Python<'_>) -> usize {
        self.vertices.bind(py).shape()[0]
    }

    /// Number of triangles.
    #[getter]
    fn triangle_count(&self, py: Python<'_>) -> usize {
        self.triangles.bind(py).shape()[0]
    }

    /// Signed enclosed volume \[m³\] (positive for a closed mesh oriented outward).
    fn volume(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.to_mesh(py)?.volume())
    }

    /// Surface area \[m²\].
    fn area(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.to_mesh(py)?.area())
    }

    /// V − E + F (2 for each closed body without holes).
    fn euler_characteristic(&self, py: Python<'_>) -> PyResult<i64> {
        Ok(self.to_mesh(py)?.euler_characteristic())
    }

    /// Whether the mesh is a closed, consistently oriented 2-manifold (every edge shared by
    /// exactly two triangles that run it in opposite directions, no pinched vertex).
    fn is_closed(&self, py: Python<'_>) -> PyResult<bool> {
        Ok(self.to_mesh(py)?.is_closed_manifold())
    }

    /// As `is_closed`, but raises `ValueError` naming the first defect found.
    fn check(&self, py: Python<'_>) -> PyResult<()> {
        self.to_mesh(py)?
            .check_closed_manifold()
            .map_err(value_error)
    }

    /// Writes the mesh as Wavefront OBJ (`.obj`) or binary PLY with normals (`.ply`), by the
    /// extension of `path`, atomically.
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let mesh = self.to_mesh(py)?;
        let comments: Vec<&str> = self.comments.iter().map(String::as_str).collect();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("obj") => sph_core::io::write_obj_file(&path, &mesh, &comments),
            Some("ply") => sph_core::io::write_mesh_ply_file(&path, &mesh, &comments),
            _ => {
                return Err(value_error(format!(
                    "cannot tell the mesh format of {}: name it .obj or .ply",
                    path.display()
                )))
            }
        }
        .map_err(write_error)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Mesh(vertices={}, triangles={})",
            self.vertex_count(py),
            self.triangle_count(py)
        )
    }
}

/// Positions from Python as `Vec3`s: an (N, 3) array of anything convertible to float32.
/// Copied, so that no Python thread can change them while the mesher runs without the GIL.
fn positions_of(positions: &PyArrayLike2<'_, f32, AllowTypeChange>) -> PyResult<Vec<Vec3>> {
    let shape = positions.shape();
    if shape[1] != 3 {
        return Err(value_error(format!(
            "positions must have shape (N, 3), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    Ok(positions
        .as_array()
        .rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect())
}

/// The surface mesh of particles at `positions` (N, 3) \[m\] of lattice spacing `spacing`
/// \[m\] on the CPU (the reference mesher). `radius` (influence radius) and `cell` (grid cell)
/// are in spacings; `iso` is the level of the normalised field (½: the mesh encloses the
/// fluid's volume); `kernel` "isotropic" (one sphere per particle) or "anisotropic" (each
/// stretched along its neighbours, Yu & Turk 2013: keeps spray and thin sheets).
#[pyfunction]
#[pyo3(signature = (positions, spacing, radius = 2.5, cell = 0.5, iso = 0.5, kernel = "isotropic"))]
pub fn reconstruct(
    py: Python<'_>,
    positions: PyArrayLike2<'_, f32, AllowTypeChange>,
    spacing: f32,
    radius: f32,
    cell: f32,
    iso: f32,
    kernel: &str,
) -> PyResult<PyMesh> {
    let pos = positions_of(&positions)?;
    let params = surface_params(radius, cell, iso, kernel)?;
    let mesh = py
        .detach(|| reconstruct_cpu(&pos, spacing, &params))
        .map_err(value_error)?;
    PyMesh::new(py, mesh, vec![format!("spacing {spacing} m")])
}

/// The GPU mesher and its device.
struct GpuMesher {
    ctx: GpuContext,
    surface: GpuSurface,
}

/// A surface mesher that keeps its device and buffers between meshes. `backend`: "gpu"
/// (sph-wgpu's mesher, the adapter chosen as for a simulation), "cpu" (the reference) or
/// "auto" (a hardware GPU when there is one, else the CPU).
#[pyclass(module = "sph", name = "Mesher")]
pub struct PyMesher {
    gpu: Option<GpuMesher>,
    adapter: String,
}

#[pymethods]
impl PyMesher {
    /// A mesher on `backend` (see the class's documentation).
    #[new]
    #[pyo3(signature = (backend = "auto", adapter = None))]
    fn new(py: Python<'_>, backend: &str, adapter: Option<&str>) -> PyResult<Self> {
        let kind = BackendKind::parse(backend)?;
        py.detach(|| {
            let Some(ctx) = device::open(kind, adapter)? else {
                return Ok(Self {
                    gpu: None,
                    adapter: sph_core::reference::describe_cpu(),
                });
            };
            let pipelines = Pipelines::new(&ctx.device).map_err(gpu_error)?;
            let surface_pipelines =
                SurfacePipelines::new(&ctx.device, &pipelines).map_err(gpu_error)?;
            let surface = GpuSurface::new(&ctx.device, &surface_pipelines);
            Ok(Self {
                adapter: sph_wgpu::context::describe(&ctx.info),
                gpu: Some(GpuMesher { ctx, surface }),
            })
        })
    }

    /// "gpu" or "cpu".
    #[getter]
    fn backend(&self) -> &'static str {
        if self.gpu.is_some() {
            "gpu"
        } else {
            "cpu"
        }
    }

    /// What meshes: the GPU adapter, or the CPU and its thread count.
    #[getter]
    fn adapter(&self) -> &str {
        &self.adapter
    }

    /// The surface mesh of particles at `positions` (N, 3) \[m\] of lattice spacing `spacing`
    /// \[m\] (see `sph.reconstruct` for the settings; both kernels run on either backend).
    #[pyo3(signature = (positions, spacing, radius = 2.5, cell = 0.5, iso = 0.5, kernel = "isotropic"))]
    #[allow(clippy::too_many_arguments)]
    fn reconstruct(
        &mut self,
        py: Python<'_>,
        positions: PyArrayLike2<'_, f32, AllowTypeChange>,
        spacing: f32,
        radius: f32,
        cell: f32,
        iso: f32,
        kernel: &str,
    ) -> PyResult<PyMesh> {
        let pos = positions_of(&positions)?;
        let params = surface_params(radius, cell, iso, kernel)?;
        let mesh = py.detach(|| match &mut self.gpu {
            Some(g) => g
                .surface
                .reconstruct(&g.ctx.device, &g.ctx.queue, &pos, spacing, &params)
                .map_err(surface_error),
            None => reconstruct_cpu(&pos, spacing, &params).map_err(value_error),
        })?;
        PyMesh::new(py, mesh, vec![format!("spacing {spacing} m")])
    }

    fn __repr__(&self) -> String {
        format!(
            "Mesher(backend={:?}, adapter={:?})",
            self.backend(),
            self.adapter
        )
    }
}
