//! An indexed triangle mesh and its checks.

use glam::{DVec3, Vec3};
use thiserror::Error;

/// An indexed triangle mesh: one position and one unit normal per vertex, three vertex indices
/// per triangle, counter-clockwise seen from outside (so the signed volume of a closed mesh is
/// positive). `bytemuck::cast_slice(&mesh.indices)` gives the flat `u32` index buffer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions \[m\].
    pub positions: Vec<Vec3>,
    /// Outward unit normals, one per vertex.
    pub normals: Vec<Vec3>,
    /// Triangles as vertex indices.
    pub indices: Vec<[u32; 3]>,
}

/// Why a mesh is not a closed, consistently oriented 2-manifold.
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
pub enum MeshDefect {
    /// The position and normal arrays differ in length.
    #[error("{positions} positions but {normals} normals")]
    NormalCount {
        /// Positions.
        positions: usize,
        /// Normals.
        normals: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} names vertex {index} of {vertices}")]
    IndexOutOfRange {
        /// The triangle's index.
        triangle: usize,
        /// The vertex index it names.
        index: u32,
        /// Vertices the mesh has.
        vertices: usize,
    },
    /// A triangle names one vertex twice.
    #[error("triangle {triangle} names a vertex twice")]
    Degenerate {
        /// The triangle's index.
        triangle: usize,
    },
    /// An edge with a single triangle: the mesh has a hole.
    #[error("edge {a}-{b} is used by one triangle only (the mesh is open)")]
    Boundary {
        /// One end of the edge.
        a: u32,
        /// The other end.
        b: u32,
    },
    /// An edge with more than two triangles.
    #[error("edge {a}-{b} is used by {count} triangles (not a manifold)")]
    NonManifold {
        /// One end of the edge.
        a: u32,
        /// The other end.
        b: u32,
        /// Triangles on the edge.
        count: usize,
    },
    /// Two triangles run along their shared edge the same way: one of them is flipped.
    #[error("edge {a}-{b} is run the same way by both its triangles (inconsistent orientation)")]
    Orientation {
        /// One end of the edge.
        a: u32,
        /// The other end.
        b: u32,
    },
    /// The triangles around a vertex form more than one fan: surfaces touch at a point.
    #[error("vertex {vertex} joins {fans} separate fans of triangles (surfaces touch there)")]
    PinchedVertex {
        /// The vertex.
        vertex: u32,
        /// Separate fans around it.
        fans: usize,
    },
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// True when the mesh has no triangle.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Signed enclosed volume Σ a·(b × c)/6 \[m³\], accumulated in f64: positive for a closed
    /// mesh wound counter-clockwise seen from outside.
    pub fn volume(&self) -> f64 {
        self.indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Surface area \[m²\].
    pub fn area(&self) -> f64 {
        self.indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Undirected edges, each once, as (smaller index, larger index), sorted.
    fn undirected_edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self
            .indices
            .iter()
            .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// Euler characteristic V − E + F, V counting the vertices that triangles use: 2 for a
    /// closed surface of genus 0, 2·(components − handles) in general.
    pub fn euler_characteristic(&self) -> i64 {
        let mut used: Vec<u32> = self.indices.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        used.len() as i64 - self.undirected_edges().len() as i64 + self.indices.len() as i64
    }

    /// The first reason the mesh is not closed, manifold and consistently oriented: every edge
    /// must be used by exactly two triangles that run along it in opposite directions, and
    /// the triangles around every vertex must form a single fan.
    pub fn check_closed_manifold(&self) -> Result<(), MeshDefect> {
        let n = self.positions.len();
        if self.normals.len() != n {
            return Err(MeshDefect::NormalCount {
                positions: n,
                normals: self.normals.len(),
            });
        }
        // (undirected key, forward?) per directed edge.
        let mut edges = Vec::with_capacity(3 * self.indices.len());
        for (t, &[a, b, c]) in self.indices.iter().enumerate() {
            for index in [a, b, c] {
                if index as usize >= n {
                    return Err(MeshDefect::IndexOutOfRange {
                        triangle: t,
                        index,
                        vertices: n,
                    });
                }
            }
            if a == b || b == c || a == c {
                return Err(MeshDefect::Degenerate { triangle: t });
            }
            for (p, q) in [(a, b), (b, c), (c, a)] {
                edges.push(((p.min(q), p.max(q)), p < q));
            }
        }
        edges.sort_unstable();
        for group in edges.chunk_by(|x, y| x.0 == y.0) {
            let (a, b) = group[0].0;
            match group {
                [_] => return Err(MeshDefect::Boundary { a, b }),
                [x, y] if x.1 == y.1 => return Err(MeshDefect::Orientation { a, b }),
                [_, _] => {}
                _ => {
                    return Err(MeshDefect::NonManifold {
                        a,
                        b,
                        count: group.len(),
                    })
                }
            }
        }
        self.check_vertex_fans()
    }

    /// With every edge shared by two opposite triangles: the triangles around each vertex
    /// must form one fan, i.e. the links (b → c for triangle (v, b, c)) one cycle.
    fn check_vertex_fans(&self) -> Result<(), MeshDefect> {
        let n = self.positions.len();
        let mut start = vec![0u32; n + 1];
        for t in &self.indices {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut links = vec![(0u32, 0u32); 3 * self.indices.len()];
        for &[a, b, c] in &self.indices {
            for (v, from, to) in [(a, b, c), (b, c, a), (c, a, b)] {
                links[fill[v as usize] as usize] = (from, to);
                fill[v as usize] += 1;
            }
        }
        for v in 0..n {
            let fan = &mut links[start[v] as usize..start[v + 1] as usize];
            if fan.is_empty() {
                continue;
            }
            fan.sort_unstable();
            // Walk the cycle from the first link; each link is visited at most once, since a
            // closed, oriented edge-manifold makes `from → to` a permutation.
            let (first, mut at) = fan[0];
            let mut steps = 1;
            while at != first {
                match fan.binary_search_by_key(&at, |l| l.0) {
                    Ok(i) => at = fan[i].1,
                    Err(_) => break,
                }
                steps += 1;
                if steps > fan.len() {
                    break;
                }
            }
            if steps != fan.len() {
                let mut seen = vec![false; fan.len()];
                let mut fans = 0;
                for s0 in 0..fan.len() {
                    if seen[s0] {
                        continue;
                    }
                    fans += 1;
                    let mut i = s0;
                    while !seen[i] {
                        seen[i] = true;
                        match fan.binary_search_by_key(&fan[i].1, |l| l.0) {
                            Ok(j) => i = j,
                            Err(_) => break,
                        }
                    }
                }
                return Err(MeshDefect::PinchedVertex {
                    vertex: v as u32,
                    fans,
                });
            }
        }
        Ok(())
    }

    /// True when every edge is used by exactly two triangles with opposite orientation and
    /// the triangles around every vertex form one fan (see [`Mesh::check_closed_manifold`]
    /// for the reason when not).
    pub fn is_closed_manifold(&self) -> bool {
        self.check_closed_manifold().is_ok()
    }

    /// Centroid of the vertices \[m\] (zero for an empty mesh).
    pub fn vertex_centroid(&self) -> Vec3 {
        if self.positions.is_empty() {
            return Vec3::ZERO;
        }
        let s: DVec3 = self.positions.iter().map(|p| p.as_dvec3()).sum();
        (s / self.positions.len() as f64).as_vec3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube [0,1]³ as 8 vertices and 12 outward triangles.
    pub(crate) fn cube() -> Mesh {
        let positions: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, (i >> 2) as f32))
            .collect();
        let normals = positions.iter().map(|p| (*p - 0.5).normalize()).collect();
        let quads = [
            [0, 2, 3, 1], // z = 0, normal −z
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let indices = quads
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
            .collect();
        Mesh {
            positions,
            normals,
            indices,
        }
    }

    #[test]
    fn cube_checks() {
        let m = cube();
        assert_eq!(m.check_closed_manifold(), Ok(()));
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert_eq!(m.euler_characteristic(), 2);
        assert_eq!(m.vertex_centroid(), Vec3::splat(0.5));
    }

    #[test]
    fn defects_are_found() {
        let mut open = cube();
        open.indices.pop();
        assert!(matches!(
            open.check_closed_manifold(),
            Err(MeshDefect::Boundary { .. })
        ));
        assert_eq!(open.euler_characteristic(), 1);

        let mut flipped = cube();
        flipped.indices[3].swap(1, 2);
        assert!(matches!(
            flipped.check_closed_manifold(),
            Err(MeshDefect::Orientation { .. })
        ));

        let mut inside_out = cube();
        for t in &mut inside_out.indices {
            t.swap(1, 2);
        }
        assert!(inside_out.is_closed_manifold());
        assert!((inside_out.volume() + 1.0).abs() < 1e-12);

        let mut fin = cube();
        fin.positions.push(Vec3::new(2.0, 0.0, 0.0));
        fin.normals.push(Vec3::X);
        fin.indices.push([0, 1, 8]);
        fin.indices.push([1, 0, 8]);
        assert!(matches!(
            fin.check_closed_manifold(),
            Err(MeshDefect::NonManifold { count: 4, .. })
        ));

        // Two cubes that touch at one corner: every edge is fine, the corner is pinched.
        let mut pinched = cube();
        let b = cube();
        let map = |i: u32| if i == 0 { 7 } else { i + 7 };
        pinched
            .positions
            .extend(b.positions[1..].iter().map(|p| *p + 1.0));
        pinched.normals.extend(&b.normals[1..]);
        pinched.indices.extend(b.indices.iter().map(|t| t.map(map)));
        assert_eq!(
            pinched.check_closed_manifold(),
            Err(MeshDefect::PinchedVertex { vertex: 7, fans: 2 })
        );
        assert_eq!(pinched.euler_characteristic(), 3);

        let mut bad = cube();
        bad.indices[0] = [0, 0, 1];
        assert_eq!(
            bad.check_closed_manifold(),
            Err(MeshDefect::Degenerate { triangle: 0 })
        );
        bad.indices[0] = [0, 1, 9];
        assert!(matches!(
            bad.check_closed_manifold(),
            Err(MeshDefect::IndexOutOfRange { index: 9, .. })
        ));
        bad.normals.pop();
        assert!(matches!(
            bad.check_closed_manifold(),
            Err(MeshDefect::NormalCount { .. })
        ));
    }
}
