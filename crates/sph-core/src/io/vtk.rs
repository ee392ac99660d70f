//! Legacy VTK particle files, for ParaView (and VisIt, splashsurf's VTK reader, …).
//!
//! Written as `# vtk DataFile Version 3.0`, `BINARY` (big-endian, as the legacy format
//! requires), `DATASET POLYDATA`: `POINTS n float`, one `VERTICES` cell per particle (so
//! ParaView draws the points without a filter), then `POINT_DATA n` with `VECTORS velocity
//! float` \[m/s\], `SCALARS density float` \[kg/m³\], `SCALARS pressure float` \[Pa\] and
//! `SCALARS id unsigned_int`. The title line holds the comments, joined by `; `.
//!
//! [`read_vtk_particles`] reads such files back: binary POLYDATA or UNSTRUCTURED_GRID with
//! `POINTS` as float or double, the point data above where present, other sections skipped.

use super::atomic::{atomic_write, WriteError};
use super::ply::{ParticleFields, PlyParticles};
use glam::Vec3;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A VTK file that cannot be read.
#[derive(Debug, Error)]
pub enum VtkError {
    /// An error in a named file.
    #[error("{path}: {error}", path = path.display())]
    InFile { path: PathBuf, error: Box<VtkError> },
    /// Reading failed.
    #[error("read error: {0}")]
    Io(#[from] io::Error),
    /// The header or a section line is not what the legacy format says.
    #[error("line {line}: {message}")]
    Format { line: usize, message: String },
    /// The file ends inside a section.
    #[error("the file ends inside the {0} data (truncated?)")]
    Truncated(String),
}

/// The legacy format's title line holds at most 256 characters.
const TITLE_MAX: usize = 255;

fn be_u32s<W: Write>(w: &mut W, values: impl Iterator<Item = u32>) -> io::Result<()> {
    let mut buf = Vec::with_capacity(1 << 16);
    for v in values {
        buf.extend_from_slice(&v.to_be_bytes());
        if buf.len() >= 1 << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

fn be_floats<W: Write>(w: &mut W, values: impl Iterator<Item = f32>) -> io::Result<()> {
    be_u32s(w, values.map(f32::to_bits))
}

/// Writes particles as binary legacy VTK (see the module documentation).
pub fn write_vtk_particles<W: Write>(
    w: &mut W,
    p: &ParticleFields,
    comments: &[&str],
) -> io::Result<()> {
    let n = p.len();
    let mut title = String::from("sph particles");
    for c in comments {
        title.push_str("; ");
        title.push_str(&c.replace(['\r', '\n'], " "));
    }
    if title.len() > TITLE_MAX {
        let mut cut = TITLE_MAX;
        while !title.is_char_boundary(cut) {
            cut -= 1;
        }
        title.truncate(cut);
    }
    write!(
        w,
        "# vtk DataFile Version 3.0\n{title}\nBINARY\nDATASET POLYDATA\nPOINTS {n} float\n"
    )?;
    be_floats(w, p.pos.iter().flat_map(|v| v.to_array()))?;
    if n > 0 {
        write!(w, "\nVERTICES {n} {}\n", 2 * n)?;
        be_u32s(w, (0..n as u32).flat_map(|i| [1, i]))?;
    }
    write!(w, "\nPOINT_DATA {n}\nVECTORS velocity float\n")?;
    be_floats(w, p.vel.iter().flat_map(|v| v.to_array()))?;
    write!(w, "\nSCALARS density float 1\nLOOKUP_TABLE default\n")?;
    be_floats(w, p.density.iter().copied())?;
    write!(w, "\nSCALARS pressure float 1\nLOOKUP_TABLE default\n")?;
    be_floats(w, p.pressure.iter().copied())?;
    write!(w, "\nSCALARS id unsigned_int 1\nLOOKUP_TABLE default\n")?;
    be_u32s(w, (0..n).map(|i| p.id.map_or(i as u32, |ids| ids[i])))?;
    w.write_all(b"\n")
}

/// Writes a VTK particle file atomically (see [`atomic_write`]).
pub fn write_vtk_particles_file(
    path: &Path,
    p: &ParticleFields,
    comments: &[&str],
) -> Result<(), WriteError> {
    atomic_write(path, |w| write_vtk_particles(w, p, comments))
}

struct Lines<R> {
    r: R,
    line: usize,
}

impl<R: BufRead> Lines<R> {
    /// The next non-empty line, trimmed; `None` at the end of the file.
    fn next(&mut self) -> Result<Option<String>, VtkError> {
        loop {
            let mut s = String::new();
            if self.r.read_line(&mut s)? == 0 {
                return Ok(None);
            }
            self.line += 1;
            let t = s.trim();
            if !t.is_empty() {
                return Ok(Some(t.to_owned()));
            }
        }
    }

    fn err(&self, message: impl Into<String>) -> VtkError {
        VtkError::Format {
            line: self.line,
            message: message.into(),
        }
    }

    fn bytes(&mut self, len: usize, what: &str) -> Result<Vec<u8>, VtkError> {
        let mut buf = vec![0u8; len];
        self.r.read_exact(&mut buf).map_err(|e| match e.kind() {
            io::ErrorKind::UnexpectedEof => VtkError::Truncated(what.to_owned()),
            _ => VtkError::Io(e),
        })?;
        Ok(buf)
    }

    /// `count` big-endian values of the VTK type `ty`, as f64.
    fn values(&mut self, ty: &str, count: usize, what: &str) -> Result<Vec<f64>, VtkError> {
        let size = match ty {
            "float" | "int" | "unsigned_int" => 4,
            "double" | "long" | "unsigned_long" | "vtktypeint64" => 8,
            "short" | "unsigned_short" => 2,
            "char" | "unsigned_char" | "bit" => 1,
            _ => return Err(self.err(format!("unknown data type `{ty}`"))),
        };
        let b = self.bytes(count * size, what)?;
        Ok(b.chunks_exact(size)
            .map(|c| match (ty, size) {
                ("float", _) => f32::from_be_bytes(c.try_into().unwrap()) as f64,
                ("double", _) => f64::from_be_bytes(c.try_into().unwrap()),
                ("int", _) => i32::from_be_bytes(c.try_into().unwrap()) as f64,
                (_, 4) => u32::from_be_bytes(c.try_into().unwrap()) as f64,
                ("long" | "vtktypeint64", _) => i64::from_be_bytes(c.try_into().unwrap()) as f64,
                (_, 8) => u64::from_be_bytes(c.try_into().unwrap()) as f64,
                ("short", _) => i16::from_be_bytes(c.try_into().unwrap()) as f64,
                (_, 2) => u16::from_be_bytes(c.try_into().unwrap()) as f64,
                ("char", _) => c[0] as i8 as f64,
                _ => c[0] as f64,
            })
            .collect())
    }
}

fn number(l: &Lines<impl BufRead>, s: Option<&str>, what: &str) -> Result<usize, VtkError> {
    s.and_then(|s| s.parse().ok())
        .ok_or_else(|| l.err(format!("expected {what}")))
}

/// Reads particles from a binary legacy VTK stream (see the module documentation).
pub fn read_vtk_particles<R: BufRead>(r: R) -> Result<PlyParticles, VtkError> {
    let mut l = Lines { r, line: 0 };
    let magic = l.next()?.unwrap_or_default();
    if !magic.starts_with("# vtk DataFile") {
        return Err(l.err(format!(
            "not a legacy VTK file: the first line is {:?}",
            magic.chars().take(40).collect::<String>()
        )));
    }
    let title = l.next()?.unwrap_or_default();
    match l.next()?.as_deref() {
        Some("BINARY") => {}
        Some("ASCII") => return Err(l.err("ASCII VTK files are not read; only BINARY")),
        other => return Err(l.err(format!("expected BINARY, found {other:?}"))),
    }
    let mut out = PlyParticles {
        comments: vec![title],
        ..PlyParticles::default()
    };
    let mut points: Option<usize> = None;
    while let Some(line) = l.next()? {
        let mut it = line.split_whitespace();
        let key = it.next().unwrap_or_default().to_ascii_uppercase();
        match key.as_str() {
            "DATASET" => match it.next() {
                Some("POLYDATA" | "UNSTRUCTURED_GRID") => {}
                other => return Err(l.err(format!("dataset {other:?} holds no particles"))),
            },
            "POINTS" => {
                let n = number(&l, it.next(), "the point count")?;
                let ty = it.next().unwrap_or("float").to_owned();
                let v = l.values(&ty, 3 * n, "POINTS")?;
                out.pos = v
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
                    .collect();
                points = Some(n);
            }
            "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" | "CELLS" => {
                let _cells = number(&l, it.next(), "the cell count")?;
                let size = number(&l, it.next(), "the cell list size")?;
                l.bytes(4 * size, &key)?;
            }
            "CELL_TYPES" => {
                let n = number(&l, it.next(), "the cell count")?;
                l.bytes(4 * n, &key)?;
            }
            "POINT_DATA" | "CELL_DATA" => {
                number(&l, it.next(), "the count")?;
                if key == "CELL_DATA" {
                    // Per-cell arrays are not per-particle: read past the rest of the file.
                    break;
                }
            }
            "VECTORS" | "NORMALS" | "SCALARS" => {
                let name = it.next().unwrap_or_default().to_owned();
                let ty = it.next().unwrap_or("float").to_owned();
                let n = points.ok_or_else(|| l.err("point data before POINTS"))?;
                let comps = if key == "SCALARS" {
                    let c = it
                        .next()
                        .map_or(Ok(1), |s| number(&l, Some(s), "a count"))?;
                    match l.next()? {
                        Some(t) if t.starts_with("LOOKUP_TABLE") => {}
                        other => {
                            return Err(l.err(format!("expected LOOKUP_TABLE, found {other:?}")))
                        }
                    }
                    c
                } else {
                    3
                };
                let v = l.values(&ty, comps * n, &name)?;
                match (name.as_str(), comps) {
                    ("velocity", 3) => {
                        out.vel = Some(
                            v.chunks_exact(3)
                                .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
                                .collect(),
                        )
                    }
                    ("density", 1) => out.density = Some(v.iter().map(|&x| x as f32).collect()),
                    ("pressure", 1) => out.pressure = Some(v.iter().map(|&x| x as f32).collect()),
                    ("id", 1) => out.id = Some(v.iter().map(|&x| x as u32).collect()),
                    _ => {}
                }
            }
            "FIELD" => return Err(l.err("FIELD data is not read")),
            _ => return Err(l.err(format!("unknown section `{key}`"))),
        }
    }
    if points.is_none() {
        return Err(l.err("the file has no POINTS section"));
    }
    Ok(out)
}

/// Reads a VTK particle file; errors name the file.
pub fn read_vtk_particles_file(path: &Path) -> Result<PlyParticles, VtkError> {
    let in_file = |error: VtkError| VtkError::InFile {
        path: path.to_owned(),
        error: Box::new(error),
    };
    let f = File::open(path).map_err(|e| in_file(VtkError::Io(e)))?;
    read_vtk_particles(BufReader::with_capacity(1 << 20, f)).map_err(in_file)
}

#[cfg(test)]
mod tests {
    use super::*;

    type Sample = (Vec<Vec3>, Vec<Vec3>, Vec<f32>, Vec<f32>, Vec<u32>);

    fn sample(n: usize) -> Sample {
        (
            (0..n)
                .map(|i| Vec3::new(i as f32 * 0.5, -(i as f32), 1e-7 * i as f32))
                .collect(),
            (0..n).map(|i| Vec3::new(1.0, 2.0, -(i as f32))).collect(),
            (0..n).map(|i| 1000.0 + i as f32).collect(),
            (0..n).map(|i| -3.5 * i as f32).collect(),
            (0..n as u32).map(|i| 7 * i + 3).collect(),
        )
    }

    #[test]
    fn writes_and_reads_back_every_field() {
        for n in [0, 1, 5, 20_000] {
            let (pos, vel, rho, p, id) = sample(n);
            let f = ParticleFields::new(&pos, &vel, &rho, &p, Some(&id)).unwrap();
            let mut buf = Vec::new();
            write_vtk_particles(&mut buf, &f, &["scene x", "frame\n3"]).unwrap();
            let text = String::from_utf8_lossy(&buf[..120]);
            assert!(text.starts_with("# vtk DataFile Version 3.0\nsph particles; scene x; frame 3\nBINARY\nDATASET POLYDATA\n"), "{text}");
            let back = read_vtk_particles(&buf[..]).unwrap();
            assert_eq!(back.pos, pos, "n = {n}");
            assert_eq!(back.vel.unwrap(), vel);
            assert_eq!(back.density.unwrap(), rho);
            assert_eq!(back.pressure.unwrap(), p);
            assert_eq!(back.id.unwrap(), id);
            assert_eq!(back.comments, ["sph particles; scene x; frame 3"]);
        }
    }

    #[test]
    fn values_are_big_endian_and_the_title_is_cut() {
        let (pos, vel, rho, p, _) = sample(2);
        let f = ParticleFields::new(&pos, &vel, &rho, &p, None).unwrap();
        let long = "c".repeat(1000);
        let mut buf = Vec::new();
        write_vtk_particles(&mut buf, &f, &[&long]).unwrap();
        let title = buf.split(|&b| b == b'\n').nth(1).unwrap();
        assert_eq!(title.len(), TITLE_MAX);
        let at = buf
            .windows(15)
            .position(|w| w == b"POINTS 2 float\n")
            .unwrap()
            + 15;
        // Particle 1's x = 0.5 as a big-endian float.
        assert_eq!(&buf[at + 12..at + 16], &0.5f32.to_be_bytes());
        let back = read_vtk_particles(&buf[..]).unwrap();
        assert_eq!(back.id.unwrap(), [0, 1]);
    }

    #[test]
    fn damaged_files_give_errors_naming_what_is_wrong() {
        let (pos, vel, rho, p, _) = sample(50);
        let f = ParticleFields::new(&pos, &vel, &rho, &p, None).unwrap();
        let mut buf = Vec::new();
        write_vtk_particles(&mut buf, &f, &[]).unwrap();
        let e = read_vtk_particles(&buf[..buf.len() / 2]).unwrap_err();
        assert!(matches!(e, VtkError::Truncated(_)), "{e}");
        let e = read_vtk_particles(&b"ply\nformat ascii 1.0\n"[..]).unwrap_err();
        assert!(e.to_string().contains("not a legacy VTK file"), "{e}");
        let ascii = b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n";
        let e = read_vtk_particles(&ascii[..]).unwrap_err();
        assert!(e.to_string().contains("only BINARY"), "{e}");
    }

    #[test]
    fn the_file_writer_is_atomic_and_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("sph-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("frame.vtk");
        let (pos, vel, rho, p, _) = sample(10);
        let f = ParticleFields::new(&pos, &vel, &rho, &p, None).unwrap();
        write_vtk_particles_file(&path, &f, &[]).unwrap();
        assert_eq!(read_vtk_particles_file(&path).unwrap().pos, pos);
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no temporary left"
        );
        let e = read_vtk_particles_file(&dir.join("none.vtk")).unwrap_err();
        assert!(e.to_string().contains("none.vtk"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
