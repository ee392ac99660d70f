//! PLY surface meshes.
//!
//! Written as `binary_little_endian 1.0`: an element `vertex` with `float x y z nx ny nz`
//! (position \[m\] and outward unit normal) and an element `face` with
//! `list uchar uint vertex_indices` (three per face, 0-based, counter-clockwise seen from
//! outside). Blender, ParaView and MeshLab read these files as they are.

use super::atomic::{atomic_write, WriteError};
use super::ply::binary_preamble;
use crate::surface::Mesh;
use std::io::{self, Write};
use std::path::Path;

/// Bytes per face: the count (uchar) and three uint indices.
const FACE: usize = 1 + 3 * 4;

/// Writes `mesh` as binary little-endian PLY. Each of `comments` becomes one `comment` header
/// line (line breaks in it are replaced by spaces).
pub fn write_mesh_ply<W: Write>(w: &mut W, mesh: &Mesh, comments: &[&str]) -> io::Result<()> {
    let mut header = binary_preamble(
        "sph surface mesh: x y z [m], nx ny nz outward unit normal",
        comments,
    );
    header.push_str(&format!("element vertex {}\n", mesh.positions.len()));
    for name in ["x", "y", "z", "nx", "ny", "nz"] {
        header.push_str(&format!("property float {name}\n"));
    }
    header.push_str(&format!("element face {}\n", mesh.indices.len()));
    header.push_str("property list uchar uint vertex_indices\nend_header\n");
    w.write_all(header.as_bytes())?;

    const CHUNK: usize = 1 << 16;
    let mut buf = Vec::with_capacity(24 * CHUNK);
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        for v in p.to_array().into_iter().chain(n.to_array()) {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        if buf.len() >= 24 * CHUNK {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    for t in &mesh.indices {
        buf.push(3);
        for i in t {
            buf.extend_from_slice(&i.to_le_bytes());
        }
        if buf.len() >= FACE * CHUNK {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// Writes a PLY mesh file atomically (see [`atomic_write`]).
pub fn write_mesh_ply_file(path: &Path, mesh: &Mesh, comments: &[&str]) -> Result<(), WriteError> {
    if mesh.normals.len() != mesh.positions.len() {
        return Err(WriteError {
            path: path.to_owned(),
            stage: "check mesh",
            error: io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{} positions but {} normals",
                    mesh.positions.len(),
                    mesh.normals.len()
                ),
            ),
        });
    }
    atomic_write(path, |w| write_mesh_ply(w, mesh, comments))
}

#[cfg(test)]
mod tests {
    use super::super::test_fixtures::{lattice_mesh, scratch};
    use super::*;
    use glam::Vec3;

    /// An independent reader for exactly the layout written above: checks the header line by
    /// line, then decodes the binary body.
    fn parse(bytes: &[u8]) -> (Vec<String>, Mesh) {
        let end = b"end_header\n";
        let at = bytes
            .windows(end.len())
            .position(|w| w == end)
            .expect("end_header")
            + end.len();
        let header = std::str::from_utf8(&bytes[..at]).unwrap();
        let lines: Vec<&str> = header.lines().collect();
        assert_eq!(lines[..2], ["ply", "format binary_little_endian 1.0"]);
        let comments: Vec<String> = lines
            .iter()
            .filter_map(|l| l.strip_prefix("comment "))
            .map(str::to_owned)
            .collect();
        let rest: Vec<&str> = lines[2..]
            .iter()
            .copied()
            .filter(|l| !l.starts_with("comment "))
            .collect();
        let nv: usize = rest[0]
            .strip_prefix("element vertex ")
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            rest[1..7],
            ["x", "y", "z", "nx", "ny", "nz"].map(|n| format!("property float {n}"))
        );
        let nf: usize = rest[7]
            .strip_prefix("element face ")
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            rest[8..],
            ["property list uchar uint vertex_indices", "end_header"]
        );
        let body = &bytes[at..];
        assert_eq!(body.len(), nv * 24 + nf * FACE, "body length");
        let f = |o: usize| f32::from_le_bytes(body[o..o + 4].try_into().unwrap());
        let u = |o: usize| u32::from_le_bytes(body[o..o + 4].try_into().unwrap());
        let mut m = Mesh::default();
        for i in 0..nv {
            let o = 24 * i;
            m.positions.push(Vec3::new(f(o), f(o + 4), f(o + 8)));
            m.normals.push(Vec3::new(f(o + 12), f(o + 16), f(o + 20)));
        }
        for i in 0..nf {
            let o = nv * 24 + FACE * i;
            assert_eq!(body[o], 3);
            m.indices.push([u(o + 1), u(o + 5), u(o + 9)]);
        }
        (comments, m)
    }

    fn mesh() -> Mesh {
        lattice_mesh(8, |p| p.y < 0.03 || p.x < 0.04)
    }

    #[test]
    fn ply_mesh_reads_back_to_the_same_mesh() {
        let m = mesh();
        assert!(m.triangle_count() > 100 && m.is_closed_manifold());
        let mut buf = Vec::new();
        write_mesh_ply(&mut buf, &m, &["frame 7\r\nscene drop"]).unwrap();
        let (comments, back) = parse(&buf);
        assert_eq!(back, m);
        // The general PLY reader (which reads past the face lists) sees the same vertices.
        let other = crate::io::read_particles(buf.as_slice()).unwrap();
        assert_eq!(other.pos, m.positions);
        assert_eq!(comments.last().unwrap(), "frame 7  scene drop");
        let mut empty = Vec::new();
        write_mesh_ply(&mut empty, &Mesh::default(), &[]).unwrap();
        assert_eq!(parse(&empty).1, Mesh::default());
    }

    #[test]
    fn ply_mesh_file_is_written_atomically() {
        let m = mesh();
        let dir = scratch("plymesh");
        let path = dir.join("mesh_0000.ply");
        write_mesh_ply_file(&path, &m, &[]).unwrap();
        assert_eq!(parse(&std::fs::read(&path).unwrap()).1, m);
        let mut broken = m.clone();
        broken.normals.pop();
        let e = write_mesh_ply_file(&path, &broken, &[]).unwrap_err();
        assert!(e.to_string().contains("normals"), "{e}");
        assert_eq!(
            parse(&std::fs::read(&path).unwrap()).1,
            m,
            "old file intact"
        );
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
