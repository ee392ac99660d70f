//! Wavefront OBJ surface meshes.
//!
//! Written as `v x y z` lines, then `vn nx ny nz` lines (one normal per vertex, same order),
//! then `f a//a b//b c//c` lines (1-based, counter-clockwise seen from outside), with each
//! number printed in the shortest form that reads back to the same f32. Blender, ParaView and
//! MeshLab read these files as they are.
//!
//! [`read_obj`] reads such files back and also the common variants of other tools: `f a`,
//! `f a/t`, `f a/t/n`, negative (relative) indices, polygons (split into a fan), other lines
//! (`vt`, `o`, `g`, `s`, `usemtl`, …) ignored. Normals are taken per vertex, from the `vn` a
//! face names for it, else zero.

use super::atomic::{atomic_write, WriteError};
use crate::surface::Mesh;
use glam::Vec3;
use std::io::{self, BufRead, Read, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Writes `mesh` as OBJ text. Each of `comments` becomes one `#` line (line breaks in it are
/// replaced by spaces).
pub fn write_obj<W: Write>(w: &mut W, mesh: &Mesh, comments: &[&str]) -> io::Result<()> {
    writeln!(
        w,
        "# sph surface mesh: {} vertices, {} triangles, positions [m], outward normals",
        mesh.positions.len(),
        mesh.indices.len()
    )?;
    for c in comments {
        writeln!(w, "# {}", c.replace(['\r', '\n'], " "))?;
    }
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for n in &mesh.normals {
        writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| i as u64 + 1);
        writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
    }
    Ok(())
}

/// Writes an OBJ file atomically (see [`atomic_write`]).
pub fn write_obj_file(path: &Path, mesh: &Mesh, comments: &[&str]) -> Result<(), WriteError> {
    atomic_write(path, |w| write_obj(w, mesh, comments))
}

/// An OBJ file that cannot be read.
#[derive(Debug, Error)]
pub enum ObjError {
    /// An error in a named file.
    #[error("{path}: {error}", path = path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        error: Box<ObjError>,
    },
    /// Reading failed.
    #[error("read error: {0}")]
    Io(#[from] io::Error),
    /// A malformed line.
    #[error("line {line}: {message}")]
    Line {
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Resolves a 1-based (or negative, relative) OBJ index against `count` items.
fn resolve(token: &str, count: usize, line: usize, what: &str) -> Result<usize, ObjError> {
    let bad = |message: String| ObjError::Line { line, message };
    let i: i64 = token
        .parse()
        .map_err(|_| bad(format!("{what} index `{token}` is not an integer")))?;
    let r = match i {
        i if i > 0 => i - 1,
        i if i < 0 => count as i64 + i,
        _ => return Err(bad(format!("{what} index 0 (OBJ indices start at 1)"))),
    };
    if r < 0 || r as usize >= count {
        return Err(bad(format!(
            "{what} index {i} is outside the {count} defined so far"
        )));
    }
    Ok(r as usize)
}

/// The vertex indices of an `f` line's corners (`v`, `v/t`, `v//n` or `v/t/n`, 1-based or
/// negative), noting in `normal_of` each corner's normal; `normals` is the count of `vn`
/// lines so far, `normal_of` has one entry per `v` line so far.
fn face_corners<'w>(
    corners: impl Iterator<Item = &'w str>,
    line: usize,
    normals: usize,
    normal_of: &mut [Option<usize>],
) -> Result<Vec<u32>, ObjError> {
    let mut out = Vec::with_capacity(4);
    for w in corners {
        let mut parts = w.split('/');
        let v = resolve(parts.next().unwrap_or(""), normal_of.len(), line, "vertex")?;
        if let Some(n) = parts.nth(1).filter(|s| !s.is_empty()) {
            normal_of[v] = Some(resolve(n, normals, line, "normal")?);
        }
        out.push(v as u32);
    }
    Ok(out)
}

/// The longest line [`read_obj`] takes, in bytes. A face of this many bytes has thousands of
/// corners; a longer line is refused rather than read into memory whole, so that an endless
/// input without line breaks (a pipe, a device file) cannot grow memory without bound.
pub const MAX_OBJ_LINE: usize = 1 << 20;

/// Reads an OBJ mesh (see the module documentation for what is understood).
pub fn read_obj<R: BufRead>(mut r: R) -> Result<Mesh, ObjError> {
    let mut mesh = Mesh::default();
    let mut vn: Vec<Vec3> = Vec::new();
    let mut normal_of: Vec<Option<usize>> = Vec::new();
    let mut raw = Vec::new();
    for line in 1.. {
        let bad = |message: String| ObjError::Line { line, message };
        raw.clear();
        let read = r
            .by_ref()
            .take(MAX_OBJ_LINE as u64 + 1)
            .read_until(b'\n', &mut raw)?;
        if read == 0 {
            break;
        }
        if raw.len() > MAX_OBJ_LINE {
            return Err(bad(format!(
                "longer than {MAX_OBJ_LINE} bytes (is this an OBJ file?)"
            )));
        }
        let text = std::str::from_utf8(&raw).map_err(|_| bad("not UTF-8 text".into()))?;
        let mut words = text.split_whitespace();
        let Some(tag) = words.next() else { continue };
        let mut floats = |n: usize| -> Result<Vec3, ObjError> {
            let v: Vec<f32> = words
                .by_ref()
                .take(n)
                .map(|w| {
                    w.parse::<f32>()
                        .map_err(|_| bad(format!("`{w}` is not a number")))
                })
                .collect::<Result<_, _>>()?;
            if v.len() < n {
                return Err(bad(format!("`{tag}` needs {n} numbers")));
            }
            Ok(Vec3::from_slice(&v))
        };
        match tag {
            "v" => {
                mesh.positions.push(floats(3)?);
                normal_of.push(None);
            }
            "vn" => vn.push(floats(3)?),
            "f" => {
                let corners = face_corners(words, line, vn.len(), &mut normal_of)?;
                if corners.len() < 3 {
                    return Err(bad(format!(
                        "a face needs 3 vertices, got {}",
                        corners.len()
                    )));
                }
                for k in 1..corners.len() - 1 {
                    mesh.indices.push([corners[0], corners[k], corners[k + 1]]);
                }
            }
            _ => {}
        }
    }
    mesh.normals = normal_of
        .iter()
        .map(|n| n.map_or(Vec3::ZERO, |i| vn[i]))
        .collect();
    Ok(mesh)
}

/// Reads an OBJ file.
pub fn read_obj_file(path: &Path) -> Result<Mesh, ObjError> {
    super::read_named(path, read_obj, |error| ObjError::InFile {
        path: path.to_owned(),
        error: Box::new(error),
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_fixtures::{lattice_mesh, scratch};
    use super::*;

    fn droplet_mesh() -> Mesh {
        lattice_mesh(7, |p| p.distance(Vec3::splat(0.03)) < 0.032)
    }

    #[test]
    fn obj_reads_back_to_the_same_mesh() {
        let m = droplet_mesh();
        assert!(m.triangle_count() > 100 && m.is_closed_manifold());
        let mut buf = Vec::new();
        write_obj(&mut buf, &m, &["frame 3\nof 10"]).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(text.lines().any(|l| l == "# frame 3 of 10"));
        let first_face = text.lines().find(|l| l.starts_with("f ")).unwrap();
        let [a, b, c] = m.indices[0].map(|i| i + 1);
        assert_eq!(first_face, format!("f {a}//{a} {b}//{b} {c}//{c}"));
        let back = read_obj(buf.as_slice()).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn obj_file_is_written_atomically_and_read_back() {
        let m = droplet_mesh();
        let dir = scratch("obj");
        let path = dir.join("000.obj");
        write_obj_file(&path, &Mesh::default(), &[]).unwrap();
        write_obj_file(&path, &m, &[]).unwrap();
        assert_eq!(read_obj_file(&path).unwrap(), m);
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file is left");
        let e = read_obj_file(&dir.join("missing.obj")).unwrap_err();
        assert!(e.to_string().contains("missing.obj"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn other_tools_obj_variants_are_read() {
        let text = "o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
                    f 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -2 -1\n";
        let m = read_obj(text.as_bytes()).unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(m.normals, vec![Vec3::Z; 4]);
        for (bad, expect) in [
            ("v 0 0\n", "line 1: `v` needs 3 numbers"),
            ("v 0 0 x\n", "`x` is not a number"),
            (
                "v 0 0 0\nv 1 0 0\nf 1 2 3\n",
                "line 3: vertex index 3 is outside",
            ),
            ("v 0 0 0\nf 0 1 1\n", "index 0"),
            ("v 0 0 0\nv 1 0 0\nf 1 2\n", "a face needs 3 vertices"),
            ("v 0 0 0\nf 1//2 1 1\n", "normal index 2"),
        ] {
            let e = read_obj(bad.as_bytes()).unwrap_err().to_string();
            assert!(e.contains(expect), "{e:?} should contain {expect:?}");
        }
    }

    #[test]
    fn an_endless_line_is_refused_after_the_cap_not_read_whole() {
        // A reader that never ends and never breaks a line, like /dev/zero read as OBJ text.
        let endless = io::BufReader::new(io::repeat(b'7'));
        let e = read_obj(endless).unwrap_err().to_string();
        assert!(e.contains("line 1: longer than 1048576 bytes"), "{e}");
        // The line at the cap is still taken; the one past it, on line 3, is not.
        let mut ok = b"v 0 0 0\n# ".to_vec();
        ok.resize(8 + MAX_OBJ_LINE - 1, b'x');
        ok.push(b'\n');
        assert_eq!(read_obj(ok.as_slice()).unwrap().positions.len(), 1);
        let mut long = ok.clone();
        long.extend_from_slice(b"# ");
        long.resize(ok.len() + MAX_OBJ_LINE + 1, b'y');
        let e = read_obj(long.as_slice()).unwrap_err().to_string();
        assert!(e.contains("line 3: longer than"), "{e}");
    }
}
