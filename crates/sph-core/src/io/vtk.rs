//! Legacy VTK particle files, for ParaView (and VisIt, splashsurf's VTK reader, …).
//!
//! Written as `# vtk DataFile Version 3.0`, `BINARY` (big-endian, as the legacy format
//! requires), `DATASET POLYDATA`: `POINTS n float`, one `VERTICES` cell per particle (so
//! ParaView draws the points without a filter), then `POINT_DATA n` with `VECTORS velocity
//! float` \[m/s\], `SCALARS density float` \[kg/m³\], `SCALARS pressure float` \[Pa\] and
//! `SCALARS id unsigned_int`. The title line holds the comments, joined by `; `. Where the
//! spacing is given, the dataset's field data holds it before the points: `FIELD FieldData 1`,
//! `spacing 1 1 float` (ParaView shows it under Field Data).
//!
//! [`read_vtk_particles`] reads such files back: binary POLYDATA or UNSTRUCTURED_GRID with
//! `POINTS` as float or double, the point data above and the field `spacing` where present,
//! other sections and fields skipped.
//!
//! The counts of a file are not trusted: a section's data is read in growing chunks, so what
//! the reader holds is what the file holds, whatever the count says (a count whose bytes
//! overflow is refused before any read); `POINT_DATA` must give the `POINTS` count; and a line
//! where a section keyword should stand that is binary or overlong (data past its count) is
//! refused with the line's number.

use super::atomic::{atomic_write, WriteError};
use super::ply::{ParticleFields, PlyParticles};
use glam::Vec3;
use std::io::{self, BufRead, Read, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A VTK file that cannot be read.
#[derive(Debug, Error)]
pub enum VtkError {
    /// An error in a named file.
    #[error("{path}: {error}", path = path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        error: Box<VtkError>,
    },
    /// Reading failed.
    #[error("read error: {0}")]
    Io(#[from] io::Error),
    /// The header or a section line is not what the legacy format says.
    #[error("line {line}: {message}")]
    Format {
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file ends inside a section.
    #[error("the file ends inside the {section} data: {expected} bytes expected, {found} there (truncated, or a count larger than the data?)")]
    Truncated {
        /// The section or array.
        section: String,
        /// Bytes its counts give.
        expected: u64,
        /// Bytes the file still held.
        found: u64,
    },
}

/// Section lines are cut at this length: a longer one is data, not a section line.
const LINE_MAX: u64 = 4096;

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
        "# vtk DataFile Version 3.0\n{title}\nBINARY\nDATASET POLYDATA\n"
    )?;
    if let Some(spacing) = p.spacing {
        w.write_all(b"FIELD FieldData 1\nspacing 1 1 float\n")?;
        be_floats(w, std::iter::once(spacing))?;
        w.write_all(b"\n")?;
    }
    writeln!(w, "POINTS {n} float")?;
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
    /// The next non-empty line, trimmed; `None` at the end of the file. A line of more than
    /// [`LINE_MAX`] bytes or not UTF-8 is refused: it is data where a keyword should be.
    fn next(&mut self) -> Result<Option<String>, VtkError> {
        loop {
            let mut b = Vec::new();
            if self.r.by_ref().take(LINE_MAX).read_until(b'\n', &mut b)? == 0 {
                return Ok(None);
            }
            self.line += 1;
            let long = b.last() != Some(&b'\n') && b.len() as u64 >= LINE_MAX;
            let Some(s) = String::from_utf8(b).ok().filter(|_| !long) else {
                return Err(self.err(
                    "binary data where a section line should be (a count smaller than its data, or data appended?)",
                ));
            };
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

    /// `count` items of `size` bytes, read in growing chunks: the buffer holds what the file
    /// holds, never what a count claims beyond it.
    fn bytes(&mut self, count: u64, size: u64, what: &str) -> Result<Vec<u8>, VtkError> {
        let len = count.checked_mul(size).ok_or_else(|| {
            self.err(format!(
                "{what}: {count} values of {size} bytes are more than any file holds"
            ))
        })?;
        let mut buf = Vec::new();
        self.r.by_ref().take(len).read_to_end(&mut buf)?;
        if (buf.len() as u64) < len {
            return Err(VtkError::Truncated {
                section: what.to_owned(),
                expected: len,
                found: buf.len() as u64,
            });
        }
        Ok(buf)
    }

    /// `count` big-endian values of the VTK type `ty`, as f64.
    fn values(&mut self, ty: &str, count: u64, what: &str) -> Result<Vec<f64>, VtkError> {
        let size = match ty {
            "float" | "int" | "unsigned_int" => 4,
            "double" | "long" | "unsigned_long" | "vtktypeint64" => 8,
            "short" | "unsigned_short" => 2,
            "char" | "unsigned_char" | "bit" => 1,
            _ => return Err(self.err(format!("unknown data type `{ty}`"))),
        };
        let b = self.bytes(count, size as u64, what)?;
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

fn number(l: &Lines<impl BufRead>, s: Option<&str>, what: &str) -> Result<u64, VtkError> {
    s.and_then(|s| s.parse().ok())
        .ok_or_else(|| l.err(format!("expected {what}")))
}

/// The product of `factors`, refused where it overflows (no file holds that many values).
fn product(l: &Lines<impl BufRead>, factors: &[u64], what: &str) -> Result<u64, VtkError> {
    factors
        .iter()
        .try_fold(1u64, |p, &f| p.checked_mul(f))
        .ok_or_else(|| {
            l.err(format!(
                "{what}: {factors:?} values are more than any file holds"
            ))
        })
}

/// Reads the `arrays` arrays of a `FIELD` section (each `name components tuples type`, then
/// its values); returns the value of a one-value array `spacing`, the others read past.
fn read_field(l: &mut Lines<impl BufRead>, arrays: u64) -> Result<Option<f32>, VtkError> {
    let mut spacing = None;
    for _ in 0..arrays {
        // Each array takes a line at least: this loop ends with the file.
        let line = l
            .next()?
            .ok_or_else(|| l.err("the file ends inside a FIELD section"))?;
        let mut it = line.split_whitespace();
        let name = it.next().unwrap_or_default().to_owned();
        let comps = number(l, it.next(), "the field array's component count")?;
        let tuples = number(l, it.next(), "the field array's tuple count")?;
        let ty = it.next().unwrap_or("float").to_owned();
        let v = l.values(&ty, product(l, &[comps, tuples], &name)?, &name)?;
        if name == "spacing" && v.len() == 1 {
            spacing = Some(v[0] as f32).filter(|s| super::spacing::plausible(*s));
        }
    }
    Ok(spacing)
}

/// The first three lines: the magic, the title (returned), `BINARY`.
fn read_preamble(l: &mut Lines<impl BufRead>) -> Result<String, VtkError> {
    let magic = l.next()?.unwrap_or_default();
    if !magic.starts_with("# vtk DataFile") {
        return Err(l.err(format!(
            "not a legacy VTK file: the first line is {:?}",
            magic.chars().take(40).collect::<String>()
        )));
    }
    let title = l.next()?.unwrap_or_default();
    match l.next()?.as_deref() {
        Some("BINARY") => Ok(title),
        Some("ASCII") => Err(l.err("ASCII VTK files are not read; only BINARY")),
        other => Err(l.err(format!("expected BINARY, found {other:?}"))),
    }
}

fn vectors(v: &[f64]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
        .collect()
}

/// The particles as far as the sections read so far give them.
struct Sections {
    out: PlyParticles,
    /// The point count, once `POINTS` is read.
    points: Option<u64>,
}

impl Sections {
    /// Reads the section that starts with `line`; false at `CELL_DATA`, past which nothing is
    /// per particle.
    fn read(&mut self, l: &mut Lines<impl BufRead>, line: &str) -> Result<bool, VtkError> {
        let mut it = line.split_whitespace();
        let key = it.next().unwrap_or_default().to_ascii_uppercase();
        match key.as_str() {
            "DATASET" => match it.next() {
                Some("POLYDATA" | "UNSTRUCTURED_GRID") => {}
                other => return Err(l.err(format!("dataset {other:?} holds no particles"))),
            },
            "POINTS" => {
                let n = number(l, it.next(), "the point count")?;
                let ty = it.next().unwrap_or("float").to_owned();
                self.out.pos = vectors(&l.values(&ty, product(l, &[3, n], "POINTS")?, "POINTS")?);
                self.points = Some(n);
            }
            "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" | "CELLS" => {
                let _cells = number(l, it.next(), "the cell count")?;
                let size = number(l, it.next(), "the cell list size")?;
                l.bytes(size, 4, &key)?;
            }
            "CELL_TYPES" => {
                let n = number(l, it.next(), "the cell count")?;
                l.bytes(n, 4, &key)?;
            }
            "POINT_DATA" => {
                let n = number(l, it.next(), "the count")?;
                if self.points.is_some_and(|p| p != n) {
                    return Err(l.err(format!(
                        "POINT_DATA {n} disagrees with POINTS {}",
                        self.points.unwrap_or_default()
                    )));
                }
            }
            "CELL_DATA" => {
                number(l, it.next(), "the count")?;
                return Ok(false);
            }
            "VECTORS" | "NORMALS" | "SCALARS" => self.attribute(l, &key, it)?,
            "FIELD" => {
                let _name = it.next();
                let arrays = number(l, it.next(), "the field's array count")?;
                let spacing = read_field(l, arrays)?;
                // Only the dataset's own field data, before the points, speaks for the file.
                if self.points.is_none() {
                    self.out.spacing = self.out.spacing.or(spacing);
                }
            }
            _ => {
                let key: String = key.chars().take(40).collect();
                return Err(l.err(format!("unknown section `{key}`")));
            }
        }
        Ok(true)
    }

    /// A point data array (`VECTORS`, `NORMALS` or `SCALARS`, `words` the rest of its line):
    /// velocity, density, pressure and id are kept, others read past.
    fn attribute<'w>(
        &mut self,
        l: &mut Lines<impl BufRead>,
        key: &str,
        mut words: impl Iterator<Item = &'w str>,
    ) -> Result<(), VtkError> {
        let name = words.next().unwrap_or_default().to_owned();
        let ty = words.next().unwrap_or("float").to_owned();
        let n = self
            .points
            .ok_or_else(|| l.err("point data before POINTS"))?;
        let comps = if key == "SCALARS" {
            let c = words
                .next()
                .map_or(Ok(1), |s| number(l, Some(s), "a count"))?;
            match l.next()? {
                Some(t) if t.starts_with("LOOKUP_TABLE") => {}
                other => return Err(l.err(format!("expected LOOKUP_TABLE, found {other:?}"))),
            }
            c
        } else {
            3
        };
        let v = l.values(&ty, product(l, &[comps, n], &name)?, &name)?;
        let out = &mut self.out;
        match (name.as_str(), comps) {
            ("velocity", 3) => out.vel = Some(vectors(&v)),
            ("density", 1) => out.density = Some(v.iter().map(|&x| x as f32).collect()),
            ("pressure", 1) => out.pressure = Some(v.iter().map(|&x| x as f32).collect()),
            ("id", 1) => out.id = Some(v.iter().map(|&x| x as u32).collect()),
            _ => {}
        }
        Ok(())
    }
}

/// Reads particles from a binary legacy VTK stream (see the module documentation).
pub fn read_vtk_particles<R: BufRead>(r: R) -> Result<PlyParticles, VtkError> {
    let mut l = Lines { r, line: 0 };
    let title = read_preamble(&mut l)?;
    let mut sections = Sections {
        out: PlyParticles {
            comments: vec![title],
            ..PlyParticles::default()
        },
        points: None,
    };
    while let Some(line) = l.next()? {
        if !sections.read(&mut l, &line)? {
            break;
        }
    }
    if sections.points.is_none() {
        return Err(l.err("the file has no POINTS section"));
    }
    let mut out = sections.out;
    if out.spacing.is_none() {
        out.spacing = super::spacing::from_comments(&out.comments);
    }
    Ok(out)
}

/// Reads a VTK particle file; errors name the file.
pub fn read_vtk_particles_file(path: &Path) -> Result<PlyParticles, VtkError> {
    super::read_named(path, read_vtk_particles, |error| VtkError::InFile {
        path: path.to_owned(),
        error: Box::new(error),
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_fixtures::{sample, scratch};
    use super::*;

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
    fn the_spacing_is_the_datasets_field_data() {
        let (pos, vel, rho, p, _) = sample(4);
        let f = ParticleFields::new(&pos, &vel, &rho, &p, None).unwrap();
        let mut buf = Vec::new();
        write_vtk_particles(&mut buf, &f.with_spacing(0.0125), &["frame 1"]).unwrap();
        let field = b"DATASET POLYDATA\nFIELD FieldData 1\nspacing 1 1 float\n";
        let at = buf.windows(field.len()).position(|w| w == field).unwrap() + field.len();
        assert_eq!(buf[at..at + 4], 0.0125f32.to_be_bytes());
        let back = read_vtk_particles(&buf[..]).unwrap();
        assert_eq!(back.spacing, Some(0.0125));
        assert_eq!(back.pos, pos);
        assert_eq!(back.density.unwrap(), rho);
        // None given, none read; a file of an earlier version gives its title's note.
        buf.clear();
        write_vtk_particles(&mut buf, &f, &["frame 1"]).unwrap();
        assert_eq!(read_vtk_particles(&buf[..]).unwrap().spacing, None);
        buf.clear();
        write_vtk_particles(&mut buf, &f, &["frame 1", "spacing 0.02 m"]).unwrap();
        assert_eq!(read_vtk_particles(&buf[..]).unwrap().spacing, Some(0.02));
        // Other field arrays are read past.
        let mut other = b"# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\n\
            FIELD FieldData 2\ntime 1 1 double\n"
            .to_vec();
        other.extend_from_slice(&2.5f64.to_be_bytes());
        other.extend_from_slice(b"\nspacing 1 1 float\n");
        other.extend_from_slice(&0.5f32.to_be_bytes());
        other.extend_from_slice(b"\nPOINTS 1 float\n");
        for v in [1f32, 2.0, 3.0] {
            other.extend_from_slice(&v.to_be_bytes());
        }
        let back = read_vtk_particles(&other[..]).unwrap();
        assert_eq!(
            (back.pos[0], back.spacing),
            (Vec3::new(1.0, 2.0, 3.0), Some(0.5))
        );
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
        assert!(matches!(e, VtkError::Truncated { .. }), "{e}");
        let e = read_vtk_particles(&b"ply\nformat ascii 1.0\n"[..]).unwrap_err();
        assert!(e.to_string().contains("not a legacy VTK file"), "{e}");
        let ascii = b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n";
        let e = read_vtk_particles(&ascii[..]).unwrap_err();
        assert!(e.to_string().contains("only BINARY"), "{e}");
    }

    #[test]
    fn the_file_writer_is_atomic_and_errors_name_the_file() {
        let dir = scratch("vtk");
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
