//! Marching cubes over a [`ScalarField`] with the full 256-case table, welded vertices and
//! gradient normals.
//!
//! Two passes, each parallel over z-planes and concatenated in plane order (so the mesh is
//! the same for any number of threads):
//!
//! 1. **Vertices.** Every grid edge whose two points lie on different sides of the iso value
//!    gets one vertex, linearly interpolated along it; its key is `3 · point index + axis`, the
//!    edge's lower point and direction. Keys come out sorted, since points are visited in
//!    index order. The normal is −∇f (outward: the field grows inwards), from central
//!    differences at both points, interpolated like the position.
//! 2. **Triangles.** Each cell looks its case up in [`TRIANGLES`] and finds each triangle
//!    corner's vertex by its edge key (a binary search in that plane's keys), so cells that
//!    share an edge share its vertex and the mesh is welded without a merge by position.

use super::field::ScalarField;
use super::mesh::Mesh;
use super::tables::{CORNERS, EDGE_KEYS, TRIANGLES};
use glam::Vec3;
use rayon::prelude::*;

/// Vertices of one z-plane of grid points, keys ascending.
struct PlaneVertices {
    keys: Vec<u64>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

/// The iso-surface {f = iso} of `field` as a closed mesh where the surface does not reach the
/// grid's outer faces. Points with f ≥ iso are inside; triangles are wound counter-clockwise
/// seen from outside.
pub fn marching_cubes(field: &ScalarField, iso: f32) -> Mesh {
    let g = field.grid;
    let d = g.dims;
    if d.x < 2 || d.y < 2 || d.z < 2 {
        return Mesh::default();
    }
    let inside = |x: u32, y: u32, z: u32| field.at(x, y, z) >= iso;
    // Rows of points (fixed y, z) with a point inside: a row of cells or edges between rows
    // with none has nothing to emit and is skipped, so the work follows the fluid.
    let row_len = d.x as usize;
    let occupied: Vec<bool> = field
        .values
        .par_chunks(row_len)
        .map(|row| row.iter().any(|&v| v >= iso))
        .collect();
    let occ = |y: u32, z: u32| y < d.y && z < d.z && occupied[(y + d.y * z) as usize];

    // Pass 1: one vertex per crossed grid edge.
    let planes: Vec<PlaneVertices> = (0..d.z)
        .into_par_iter()
        .map(|z| {
            let mut pv = PlaneVertices {
                keys: Vec::new(),
                positions: Vec::new(),
                normals: Vec::new(),
            };
            for y in 0..d.y {
                if !(occ(y, z) || occ(y + 1, z) || occ(y, z + 1)) {
                    continue;
                }
                for x in 0..d.x {
                    let here = inside(x, y, z);
                    let base = g.index(x, y, z) as u64 * 3;
                    for axis in 0..3 {
                        let mut q = [x, y, z];
                        q[axis] += 1;
                        if q[axis] >= d[axis] || inside(q[0], q[1], q[2]) == here {
                            continue;
                        }
                        let f0 = field.at(x, y, z);
                        let f1 = field.at(q[0], q[1], q[2]);
                        let t = ((iso - f0) / (f1 - f0)).clamp(0.0, 1.0);
                        let mut p = g.point(x, y, z);
                        p[axis] += t * g.cell;
                        let grad = field
                            .gradient(x, y, z)
                            .lerp(field.gradient(q[0], q[1], q[2]), t);
                        let n = (-grad).try_normalize().unwrap_or_else(|| {
                            // No gradient to go by: point from the inside end to the outside end.
                            let mut e = Vec3::ZERO;
                            e[axis] = if here { 1.0 } else { -1.0 };
                            e
                        });
                        pv.keys.push(base + axis as u64);
                        pv.positions.push(p);
                        pv.normals.push(n);
                    }
                }
            }
            pv
        })
        .collect();
    let mut offsets = Vec::with_capacity(planes.len() + 1);
    offsets.push(0u32);
    for p in &planes {
        offsets.push(offsets.last().unwrap() + p.keys.len() as u32);
    }

    // Pass 2: triangles per plane of cells.
    let lookup = |x: u32, y: u32, z: u32, axis: usize| -> u32 {
        let key = g.index(x, y, z) as u64 * 3 + axis as u64;
        let plane = &planes[z as usize];
        let i = plane
            .keys
            .binary_search(&key)
            .expect("every crossed edge of a cell has a vertex");
        offsets[z as usize] + i as u32
    };
    let triangles: Vec<Vec<[u32; 3]>> = (0..d.z - 1)
        .into_par_iter()
        .map(|z| {
            let mut tris = Vec::new();
            for y in 0..d.y - 1 {
                if !(occ(y, z) || occ(y + 1, z) || occ(y, z + 1) || occ(y + 1, z + 1)) {
                    continue;
                }
                for x in 0..d.x - 1 {
                    let mut case = 0usize;
                    for (i, c) in CORNERS.iter().enumerate() {
                        if !inside(x + c[0], y + c[1], z + c[2]) {
                            case |= 1 << i;
                        }
                    }
                    if case == 0 || case == 255 {
                        continue;
                    }
                    let vertex = |edge: i8| {
                        let (o, axis) = EDGE_KEYS[edge as usize];
                        lookup(x + o[0], y + o[1], z + o[2], axis)
                    };
                    for tri in TRIANGLES[case].chunks_exact(3) {
                        if tri[0] < 0 {
                            break;
                        }
                        // With this corner order and "bit set = outside", the table's
                        // triangles run counter-clockwise seen from outside.
                        tris.push([vertex(tri[0]), vertex(tri[1]), vertex(tri[2])]);
                    }
                }
            }
            tris
        })
        .collect();

    let nv = *offsets.last().unwrap() as usize;
    let mut mesh = Mesh {
        positions: Vec::with_capacity(nv),
        normals: Vec::with_capacity(nv),
        indices: Vec::with_capacity(triangles.iter().map(Vec::len).sum()),
    };
    for p in planes {
        mesh.positions.extend(p.positions);
        mesh.normals.extend(p.normals);
    }
    for t in triangles {
        mesh.indices.extend(t);
    }
    mesh
}
