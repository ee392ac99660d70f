//! Triangle meshes as boundaries and fluid shapes: [`TriMesh`] (vertices and triangles, usable
//! from code), its loaders ([`load`]: OBJ, STL binary and ASCII, PLY), its placement
//! ([`Transform`]: scale, then rotations about x, y and z in that order, then translation), its
//! checks ([`check`]: closed, consistently oriented, not inverted, no degenerate triangle, not
//! too thin for the spacing), the inside test and closest point ([`query::MeshQuery`], parry3d's
//! BVH), the sampling of its surface into boundary particles ([`sample`]) and the kinematic
//! motion of a moving obstacle ([`motion`]).

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

pub mod check;
pub mod load;
pub mod motion;
pub mod query;
pub mod sample;

pub use check::{check_mesh, MeshError, THIN_SPACINGS};
pub use load::{load_mesh_bytes, load_mesh_file, MeshFormat, MAX_MESH_BYTES, MAX_MESH_TRIANGLES};
pub use motion::{Motion, Pose};
pub use query::MeshQuery;
pub use sample::{sample_surface, sample_surface_inset};

/// A triangle mesh: positions \[m\] and triangles of three vertex indices, counter-clockwise
/// seen from outside (the normal `(b − a) × (c − a)` points out of the enclosed volume).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions \[m\].
    pub vertices: Vec<Vec3>,
    /// Triangles, as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A mesh from its parts (not checked; see [`check_mesh`]).
    pub fn new(vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Self {
        Self {
            vertices,
            triangles,
        }
    }

    /// The axis-aligned box `[min, max]` from `min` to `max`, 12 triangles, outward.
    pub fn cuboid(min: Vec3, max: Vec3) -> Self {
        let v = (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 == 0 { min.x } else { max.x },
                    if k & 2 == 0 { min.y } else { max.y },
                    if k & 4 == 0 { min.z } else { max.z },
                )
            })
            .collect();
        // Corner k has x from bit 0, y from bit 1, z from bit 2.
        let t = vec![
            [0, 2, 1],
            [1, 2, 3], // z = min
            [4, 5, 6],
            [5, 7, 6], // z = max
            [0, 1, 4],
            [1, 5, 4], // y = min
            [2, 6, 3],
            [3, 6, 7], // y = max
            [0, 4, 2],
            [2, 4, 6], // x = min
            [1, 3, 5],
            [3, 7, 5], // x = max
        ];
        Self::new(v, t)
    }

    /// A closed cylinder about the y axis: base centre `base`, radius, height, `segments`
    /// sides (at least 3), outward.
    pub fn cylinder(base: Vec3, radius: f32, height: f32, segments: u32) -> Self {
        let n = segments.max(3);
        let mut v = Vec::with_capacity(2 * n as usize + 2);
        for k in 0..n {
            let a = std::f32::consts::TAU * k as f32 / n as f32;
            let (s, c) = a.sin_cos();
            v.push(base + Vec3::new(radius * c, 0.0, radius * s));
            v.push(base + Vec3::new(radius * c, height, radius * s));
        }
        let (bottom, top) = (2 * n, 2 * n + 1);
        v.push(base);
        v.push(base + Vec3::new(0.0, height, 0.0));
        let mut t = Vec::with_capacity(4 * n as usize);
        for k in 0..n {
            let (b0, t0) = (2 * k, 2 * k + 1);
            let (b1, t1) = (2 * ((k + 1) % n), 2 * ((k + 1) % n) + 1);
            // Side: going round with angle (x → z), the outward normal is radial.
            t.push([b0, t0, b1]);
            t.push([b1, t0, t1]);
            t.push([bottom, b0, b1]);
            t.push([top, t1, t0]);
        }
        Self::new(v, t)
    }

    /// A torus about the y axis through `center`: `major` the radius of its centre circle,
    /// `minor` that of its tube, `around` segments along the circle and `tube` around the tube
    /// (each at least 3), outward.
    pub fn torus(center: Vec3, major: f32, minor: f32, around: u32, tube: u32) -> Self {
        let (n, m) = (around.max(3), tube.max(3));
        let mut v = Vec::with_capacity((n * m) as usize);
        for i in 0..n {
            let (su, cu) = (std::f32::consts::TAU * i as f32 / n as f32).sin_cos();
            for j in 0..m {
                let (sv, cv) = (std::f32::consts::TAU * j as f32 / m as f32).sin_cos();
                let ring = major + minor * cv;
                v.push(center + Vec3::new(ring * cu, minor * sv, ring * su));
            }
        }
        let at = |i: u32, j: u32| (i % n) * m + (j % m);
        let mut t = Vec::with_capacity(2 * (n * m) as usize);
        for i in 0..n {
            for j in 0..m {
                // ∂p/∂v × ∂p/∂u points out of the tube: tube direction first.
                t.push([at(i, j), at(i, j + 1), at(i + 1, j)]);
                t.push([at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)]);
            }
        }
        Self::new(v, t)
    }

    /// Corners of the bounding box; `None` without vertices.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.vertices.first()?;
        Some(
            self.vertices
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }

    /// The three corners of triangle `t`.
    pub fn corners(&self, t: [u32; 3]) -> [Vec3; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    /// The winding number of the mesh about `p`: Σ Ω / 4π over the triangles' signed solid
    /// angles (Van Oosterom & Strackee 1983), in f64. 1 inside a closed outward mesh, 0
    /// outside, ½ on its surface. It shares nothing with [`MeshQuery`]'s BVH and
    /// pseudo-normals, so tests use it to judge the solvers' inside tests independently; it
    /// costs a pass over every triangle per point.
    pub fn winding_number(&self, p: Vec3) -> f64 {
        let p = p.as_dvec3();
        let mut sum = 0.0;
        for &t in &self.triangles {
            let [a, b, c] = self.corners(t).map(|v| v.as_dvec3() - p);
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let num = a.dot(b.cross(c));
            let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
            sum += 2.0 * num.atan2(den);
        }
        sum / (4.0 * std::f64::consts::PI)
    }

    /// Enclosed volume \[m³\] by the divergence theorem, in f64: positive when the triangles
    /// face outward, negative when inverted. Meaningful for a closed mesh.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|&t| {
                let [a, b, c] = self.corners(t).map(|p| p.as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Surface area \[m²\].
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|&t| {
                let [a, b, c] = self.corners(t).map(|p| p.as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// As a [`crate::surface::Mesh`] with area-weighted vertex normals, for the mesh writers
    /// ([`crate::io::write_obj_file`], [`crate::io::write_mesh_ply_file`]): how a run writes
    /// its obstacles beside its frames.
    pub fn to_mesh(&self) -> crate::surface::Mesh {
        let mut normals = vec![Vec3::ZERO; self.vertices.len()];
        for &t in &self.triangles {
            let [a, b, c] = self.corners(t);
            let n = (b - a).cross(c - a);
            for i in t {
                normals[i as usize] += n;
            }
        }
        crate::surface::Mesh {
            positions: self.vertices.clone(),
            normals: normals.into_iter().map(Vec3::normalize_or_zero).collect(),
            indices: self.triangles.clone(),
        }
    }

    /// This mesh with `transform` applied to every vertex (a mirroring scale, one with an odd
    /// number of negative factors, also reverses each triangle so that it still faces out).
    pub fn transformed(&self, transform: &Transform) -> TriMesh {
        let m = transform.matrix();
        let mirror = transform.scale.x * transform.scale.y * transform.scale.z < 0.0;
        TriMesh {
            vertices: self
                .vertices
                .iter()
                .map(|&p| m * p + transform.translate)
                .collect(),
            triangles: self
                .triangles
                .iter()
                .map(|&[a, b, c]| if mirror { [a, c, b] } else { [a, b, c] })
                .collect(),
        }
    }
}

/// Where a mesh goes in the scene: x ↦ R_z R_y R_x (scale ⊙ x) + translate. The order is
/// fixed: scale first, then the rotation about x, then about y, then about z (each by the
/// right-hand rule, in degrees, about the scene's axes through the origin), then the
/// translation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    /// Scale per axis. Default 1.
    pub scale: Vec3,
    /// Rotation \[degrees\] about x, then y, then z. Default 0.
    pub rotate: Vec3,
    /// Translation \[m\]. Default 0.
    pub translate: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            scale: Vec3::ONE,
            rotate: Vec3::ZERO,
            translate: Vec3::ZERO,
        }
    }
}

impl Transform {
    /// The linear part, R_z R_y R_x diag(scale).
    pub fn matrix(&self) -> Mat3 {
        let r = self.rotate * (std::f32::consts::PI / 180.0);
        Mat3::from_rotation_z(r.z)
            * Mat3::from_rotation_y(r.y)
            * Mat3::from_rotation_x(r.x)
            * Mat3::from_diagonal(self.scale)
    }

    /// Whether every value is finite and no scale factor is zero.
    pub fn is_valid(&self) -> bool {
        self.scale.is_finite()
            && self.rotate.is_finite()
            && self.translate.is_finite()
            && self.scale.abs().min_element() > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volumes_and_areas_of_the_generated_shapes() {
        let b = TriMesh::cuboid(Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.5, 0.45, 0.4));
        assert!((b.signed_volume() - 0.4 * 0.25 * 0.1).abs() < 1e-8);
        assert!((b.area() - 2.0 * (0.4 * 0.25 + 0.4 * 0.1 + 0.25 * 0.1)).abs() < 1e-7);
        let c = TriMesh::cylinder(Vec3::new(0.2, 0.0, 0.3), 0.1, 0.25, 64);
        // A 64-gon's area is (64/2π) sin(2π/64) of the circle's.
        let polygon = 32.0 * (std::f64::consts::TAU / 64.0).sin() * 0.01;
        assert!((c.signed_volume() - polygon * 0.25).abs() < 1e-6 * polygon);
        // A torus of polygons: 2π² R r² times both polygons' area ratios, nearly.
        let t = TriMesh::torus(Vec3::new(0.3, 0.2, 0.1), 0.2, 0.05, 96, 48);
        check_mesh(&t).unwrap();
        let exact = 2.0 * std::f64::consts::PI.powi(2) * 0.2 * 0.05f64.powi(2);
        assert!(
            (t.signed_volume() / exact - 1.0).abs() < 0.005,
            "{}",
            t.signed_volume()
        );
    }

    #[test]
    fn a_mesh_written_as_obj_reads_back() {
        let c = TriMesh::cylinder(Vec3::new(0.2, 0.1, 0.3), 0.1, 0.25, 24);
        let m = c.to_mesh();
        assert!(m.is_closed_manifold());
        // Normals point away from the axis on the side, along ±y on the caps' centres.
        assert!(m.normals[0].dot(Vec3::X) > 0.5);
        assert!((m.normals[2 * 24 + 1] - Vec3::Y).length() < 1e-6);
        let mut text = Vec::new();
        crate::io::write_obj(&mut text, &m, &["obstacle 0"]).unwrap();
        // The reader welds, numbering vertices in the order the triangles first use them.
        let back = load_mesh_bytes(MeshFormat::Obj, &text).unwrap();
        assert_eq!(back, load::weld(&c));
        assert!((back.signed_volume() - c.signed_volume()).abs() < 1e-9);
    }

    #[test]
    fn transforms_scale_then_rotate_x_y_z_then_translate() {
        let t = Transform {
            scale: Vec3::new(2.0, 1.0, 1.0),
            rotate: Vec3::new(0.0, 0.0, 90.0),
            translate: Vec3::new(0.0, 0.0, 5.0),
        };
        let m = TriMesh::new(vec![Vec3::X], vec![]).transformed(&t);
        // (1,0,0) → scaled (2,0,0) → 90° about z: (0,2,0) → translated (0,2,5).
        assert!((m.vertices[0] - Vec3::new(0.0, 2.0, 5.0)).length() < 1e-6);
        // x then y: (0,1,0) → 90° about x → (0,0,1) → 90° about y → (1,0,0).
        let t = Transform {
            rotate: Vec3::new(90.0, 90.0, 0.0),
            ..Transform::default()
        };
        assert!((t.matrix() * Vec3::Y - Vec3::X).length() < 1e-6);
        // A mirror keeps the volume positive.
        let b = TriMesh::cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0));
        let flip = Transform {
            scale: Vec3::new(-1.0, 1.0, 1.0),
            ..Transform::default()
        };
        assert!((b.transformed(&flip).signed_volume() - 6.0).abs() < 1e-9);
    }
}
