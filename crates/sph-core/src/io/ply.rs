//! PLY particle files.
//!
//! Written as `binary_little_endian 1.0` with a `vertex` element whose properties are
//! `x y z vx vy vz density pressure` (float, SI units: m, m/s, kg/m³, Pa) and `id` (uint, the
//! particle's index in its scene), then, where the spacing is given, a one-row element
//! `sph` with `float spacing` (the lattice spacing Δx \[m\]; see [`RUN_ELEMENT`]). ParaView,
//! Blender, plyfile and splashsurf read these files as they are (they take `vertex`, the
//! first element, and pass over the rest).
//!
//! The reader takes `ascii` and `binary_little_endian` files with any elements; it reads the
//! `vertex` element, needs `x y z`, and takes `vx vy vz`, `density`, `pressure` and `id` where
//! present, and the spacing from an `sph` element after it (or, in files of earlier versions,
//! from a comment, see [`super::spacing`]). Property types: `char uchar short ushort int uint
//! float double` and their aliases `int8 uint8 int16 uint16 int32 uint32 float32 float64`;
//! list properties are read past.
//!
//! The header's counts are not trusted: the arrays grow with what the body holds (the count
//! reserves 256 particles at most), elements are read past in time proportional to their
//! bytes (those of no size at once), every element is read to its end, and bytes after the
//! last one ([`PlyError::TrailingData`]) or a body that ends early ([`PlyError::Truncated`])
//! are refused.

use super::atomic::{atomic_write, WriteError};
use super::ply_body::BodyReader;
use super::ply_header::{read_header, Element, PropKind};
use super::spacing;
use crate::reference::ParticleSnapshot;
use glam::Vec3;
use std::io::{self, BufRead, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A PLY file that cannot be read or particles that cannot be written.
#[derive(Debug, Error)]
pub enum PlyError {
    /// An error in a named file.
    #[error("{path}: {error}", path = path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        error: Box<PlyError>,
    },
    /// Reading failed.
    #[error("read error: {0}")]
    Io(io::Error),
    /// The first line is not `ply`.
    #[error("not a PLY file: the first line is {found:?}, expected \"ply\"")]
    NotPly {
        /// The first line (cut at 40 characters).
        found: String,
    },
    /// A malformed header line.
    #[error("header line {line}: {message}")]
    Header {
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A property type that PLY does not define.
    #[error("header line {line}: unknown property type `{name}` (known: char uchar short ushort int uint float double, int8 uint8 int16 uint16 int32 uint32 float32 float64)")]
    UnknownType {
        /// Line number, from 1.
        line: usize,
        /// The type as written.
        name: String,
    },
    /// A format other than ascii and binary_little_endian.
    #[error("PLY format `{0}` is not supported (only ascii and binary_little_endian)")]
    UnsupportedFormat(String),
    /// The header declares no `vertex` element.
    #[error("the header declares no `vertex` element")]
    NoVertexElement,
    /// A required vertex property is missing (or a vector is incomplete).
    #[error("the vertex element has no `{0}` property")]
    MissingProperty(&'static str),
    /// The file ends before every declared element is read.
    #[error("the file ends in {element} {index} of {count} (truncated?)")]
    Truncated {
        /// Element name.
        element: String,
        /// Index of the instance being read, from 0.
        index: u64,
        /// Instances declared in the header.
        count: u64,
    },
    /// Bytes after the last element the header declares: its count (or an earlier one) is
    /// smaller than the body, or data was appended.
    #[error("{bytes} bytes follow the end of the last element, {element} (the header declares {count}): a count smaller than the body, or trailing data")]
    TrailingData {
        /// The last element's name.
        element: String,
        /// Its instances, as the header declares.
        count: u64,
        /// Bytes after it.
        bytes: u64,
    },
    /// An ascii body line that is not text (binary data in an ascii file).
    #[error("{element} {index}: the line is not UTF-8 text (binary data in an ascii file?)")]
    NotText {
        /// Element name.
        element: String,
        /// Index of the instance, from 0.
        index: u64,
    },
    /// A value that cannot be parsed or does not fit its type.
    #[error("{element} {index}, property `{property}`: {message}")]
    BadValue {
        /// Element name.
        element: String,
        /// Index of the instance, from 0.
        index: u64,
        /// Property name.
        property: String,
        /// What is wrong.
        message: String,
    },
    /// An ascii line with too many values.
    #[error("{element} {index}: {found} values on the line, the header declares {expected}")]
    WrongValueCount {
        /// Element name.
        element: String,
        /// Index of the instance, from 0.
        index: u64,
        /// Values the header declares (lists counted as their items plus one).
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// Particle arrays of different lengths given to the writer.
    #[error("particle arrays differ in length: `{what}` has {len}, `pos` has {expected}")]
    LengthMismatch {
        /// The array that differs.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length of `pos`.
        expected: usize,
    },
}

impl From<io::Error> for PlyError {
    fn from(e: io::Error) -> Self {
        PlyError::Io(e)
    }
}

/// Borrowed particle arrays of equal length, ready to write.
#[derive(Clone, Copy, Debug)]
pub struct ParticleFields<'a> {
    pub(crate) pos: &'a [Vec3],
    pub(crate) vel: &'a [Vec3],
    pub(crate) density: &'a [f32],
    pub(crate) pressure: &'a [f32],
    pub(crate) id: Option<&'a [u32]>,
    pub(crate) spacing: Option<f32>,
}

impl<'a> ParticleFields<'a> {
    /// Positions \[m\], velocities \[m/s\], densities \[kg/m³\] and pressures \[Pa\] of the same
    /// particles; `id` gives each particle's id, or `None` for its index.
    pub fn new(
        pos: &'a [Vec3],
        vel: &'a [Vec3],
        density: &'a [f32],
        pressure: &'a [f32],
        id: Option<&'a [u32]>,
    ) -> Result<Self, PlyError> {
        let n = pos.len();
        for (what, len) in [
            ("vel", vel.len()),
            ("density", density.len()),
            ("pressure", pressure.len()),
            ("id", id.map_or(n, <[u32]>::len)),
        ] {
            if len != n {
                return Err(PlyError::LengthMismatch {
                    what,
                    len,
                    expected: n,
                });
            }
        }
        Ok(Self {
            pos,
            vel,
            density,
            pressure,
            id,
            spacing: None,
        })
    }

    /// The same particles with their lattice spacing Δx \[m\], written into the file as data
    /// (PLY: the `sph` element; VTK: the field `spacing`), where [`PlyParticles::spacing`]
    /// reads it back.
    pub fn with_spacing(self, spacing: f32) -> Self {
        Self {
            spacing: Some(spacing),
            ..self
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there is no particle.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

impl<'a> From<&'a ParticleSnapshot> for ParticleFields<'a> {
    fn from(s: &'a ParticleSnapshot) -> Self {
        Self::new(&s.pos, &s.vel, &s.density, &s.pressure, None)
            .expect("a snapshot's arrays have one length")
    }
}

/// Bytes per particle in the binary file: 8 floats and one uint.
const RECORD: usize = 9 * 4;

/// The one-row element after `vertex` that holds what belongs to the whole file rather than
/// to a particle: `float spacing`, the particles' lattice spacing Δx \[m\] (the unit of
/// `sph mesh`'s settings).
pub const RUN_ELEMENT: &str = "sph";

/// The first lines of a binary little-endian PLY header: the format, a comment saying what
/// the file holds, and `comments`, one `comment` line each (line breaks in one become spaces).
pub(super) fn binary_preamble(what: &str, comments: &[&str]) -> String {
    let mut header = format!("ply\nformat binary_little_endian 1.0\ncomment {what}\n");
    for c in comments {
        header.push_str("comment ");
        header.push_str(&c.replace(['\r', '\n'], " "));
        header.push('\n');
    }
    header
}

/// Writes particles as binary little-endian PLY. Each of `comments` becomes one `comment`
/// header line (line breaks in it are replaced by spaces).
pub fn write_particles<W: Write>(
    w: &mut W,
    p: &ParticleFields,
    comments: &[&str],
) -> io::Result<()> {
    let mut header = binary_preamble(
        "sph particles: x y z [m], vx vy vz [m/s], density [kg/m^3], pressure [Pa], id",
        comments,
    );
    header.push_str(&format!("element vertex {}\n", p.len()));
    for name in ["x", "y", "z", "vx", "vy", "vz", "density", "pressure"] {
        header.push_str(&format!("property float {name}\n"));
    }
    header.push_str("property uint id\n");
    if p.spacing.is_some() {
        header.push_str(&format!(
            "element {RUN_ELEMENT} 1\nproperty float spacing\n"
        ));
    }
    header.push_str("end_header\n");
    w.write_all(header.as_bytes())?;
    write_records(w, p)?;
    match p.spacing {
        Some(s) => w.write_all(&s.to_le_bytes()),
        None => Ok(()),
    }
}

/// The vertex element's body: one [`RECORD`] per particle.
fn write_records<W: Write>(w: &mut W, p: &ParticleFields) -> io::Result<()> {
    let mut buf = Vec::with_capacity(RECORD * p.len().min(1 << 16));
    for i in 0..p.len() {
        let id = p.id.map_or(i as u32, |ids| ids[i]);
        for v in p.pos[i]
            .to_array()
            .into_iter()
            .chain(p.vel[i].to_array())
            .chain([p.density[i], p.pressure[i]])
        {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        buf.extend_from_slice(&id.to_le_bytes());
        if buf.len() >= RECORD << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// Writes a particle file atomically (see [`atomic_write`]).
pub fn write_particles_file(
    path: &Path,
    p: &ParticleFields,
    comments: &[&str],
) -> Result<(), WriteError> {
    atomic_write(path, |w| write_particles(w, p, comments))
}

/// Particles read from a PLY file; the optional arrays are there when the file has them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlyParticles {
    /// Positions (`x y z`).
    pub pos: Vec<Vec3>,
    /// Velocities (`vx vy vz`).
    pub vel: Option<Vec<Vec3>>,
    /// Densities (`density`).
    pub density: Option<Vec<f32>>,
    /// Pressures (`pressure`).
    pub pressure: Option<Vec<f32>>,
    /// Ids (`id`).
    pub id: Option<Vec<u32>>,
    /// The particles' lattice spacing Δx \[m\] where the file holds it (PLY: the
    /// [`RUN_ELEMENT`] element; VTK: the field `spacing`; files of earlier versions: the
    /// comment `spacing … m`, see [`super::spacing`]).
    pub spacing: Option<f32>,
    /// The header's comment lines, without the word `comment`.
    pub comments: Vec<String>,
}

impl PlyParticles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there is no particle.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

/// Where a vertex property's value goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    Pos(usize),
    Vel(usize),
    Density,
    Pressure,
    Id,
}

const SLOTS: [(&str, Slot); 9] = [
    ("x", Slot::Pos(0)),
    ("y", Slot::Pos(1)),
    ("z", Slot::Pos(2)),
    ("vx", Slot::Vel(0)),
    ("vy", Slot::Vel(1)),
    ("vz", Slot::Vel(2)),
    ("density", Slot::Density),
    ("pressure", Slot::Pressure),
    ("id", Slot::Id),
];

/// Which of the vertex element's properties go where.
struct VertexLayout {
    /// Per property, in the element's order: its slot, or `None` to pass it over.
    slots: Vec<Option<Slot>>,
    /// Per entry of [`SLOTS`]: whether the element has it.
    seen: [bool; SLOTS.len()],
}

impl VertexLayout {
    /// Maps the properties; refuses a vertex element without `x y z`, with part of
    /// `vx vy vz`, or with a list where a known property should be.
    fn of(vertex: &Element) -> Result<Self, PlyError> {
        let mut slots = Vec::with_capacity(vertex.props.len());
        let mut seen = [false; SLOTS.len()];
        for p in &vertex.props {
            let slot = SLOTS.iter().position(|(n, _)| *n == p.name);
            if let (Some(_), PropKind::List { .. }) = (slot, &p.kind) {
                return Err(PlyError::BadValue {
                    element: "vertex".into(),
                    index: 0,
                    property: p.name.clone(),
                    message: "declared as a list; a scalar is expected".into(),
                });
            }
            if let Some(s) = slot {
                seen[s] = true;
            }
            slots.push(slot.map(|s| SLOTS[s].1));
        }
        for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
            if !seen[k] {
                return Err(PlyError::MissingProperty(name));
            }
        }
        if seen[3] || seen[4] || seen[5] {
            if let Some(k) = (3..6).find(|&k| !seen[k]) {
                return Err(PlyError::MissingProperty(SLOTS[k].0));
            }
        }
        Ok(Self { slots, seen })
    }

    /// Empty arrays for `n` particles: those of the properties the element has. The header's
    /// count reserves a little only: the arrays grow with what the body really holds.
    fn arrays(&self, n: u64, comments: Vec<String>) -> PlyParticles {
        let cap = n.min(256) as usize;
        PlyParticles {
            pos: Vec::with_capacity(cap),
            vel: self.seen[3].then(|| Vec::with_capacity(cap)),
            density: self.seen[6].then(|| Vec::with_capacity(cap)),
            pressure: self.seen[7].then(|| Vec::with_capacity(cap)),
            id: self.seen[8].then(|| Vec::with_capacity(cap)),
            spacing: None,
            comments,
        }
    }
}

/// A vertex's values, gathered property by property.
#[derive(Default)]
struct Vertex {
    pos: [f32; 3],
    vel: [f32; 3],
    density: f32,
    pressure: f32,
    id: u32,
}

impl Vertex {
    fn set(&mut self, slot: Slot, v: f64, index: u64) -> Result<(), PlyError> {
        match slot {
            Slot::Pos(a) => self.pos[a] = v as f32,
            Slot::Vel(a) => self.vel[a] = v as f32,
            Slot::Density => self.density = v as f32,
            Slot::Pressure => self.pressure = v as f32,
            Slot::Id => {
                if !(v >= 0.0 && v <= u32::MAX as f64 && v.fract() == 0.0) {
                    return Err(PlyError::BadValue {
                        element: "vertex".into(),
                        index,
                        property: "id".into(),
                        message: format!("{v} is not an integer in 0..=4294967295"),
                    });
                }
                self.id = v as u32;
            }
        }
        Ok(())
    }

    fn push_to(&self, out: &mut PlyParticles) {
        out.pos.push(Vec3::from_array(self.pos));
        if let Some(v) = out.vel.as_mut() {
            v.push(Vec3::from_array(self.vel));
        }
        if let Some(v) = out.density.as_mut() {
            v.push(self.density);
        }
        if let Some(v) = out.pressure.as_mut() {
            v.push(self.pressure);
        }
        if let Some(v) = out.id.as_mut() {
            v.push(self.id);
        }
    }
}

/// Reads the vertex element's instances into `out`.
fn read_vertices<R: BufRead>(
    body: &mut BodyReader<R>,
    vertex: &Element,
    layout: &VertexLayout,
    out: &mut PlyParticles,
) -> Result<(), PlyError> {
    for index in 0..vertex.count {
        let mut v = Vertex::default();
        body.instance(vertex, index, |k, value| match layout.slots[k] {
            Some(slot) => v.set(slot, value, index),
            None => Ok(()),
        })?;
        v.push_to(out);
    }
    Ok(())
}

/// The spacing in `run` (the [`RUN_ELEMENT`] element), its other instances read past;
/// `None` where it has no `spacing` or no positive, finite value.
fn read_run_spacing<R: BufRead>(
    body: &mut BodyReader<R>,
    run: &Element,
) -> Result<Option<f32>, PlyError> {
    let k = run.props.iter().position(|p| p.name == "spacing");
    let mut value = None;
    if run.count > 0 {
        body.instance(run, 0, |j, v| {
            if Some(j) == k {
                value = Some(v as f32);
            }
            Ok(())
        })?;
    }
    let rest = Element {
        count: run.count.saturating_sub(1),
        ..run.clone()
    };
    body.skip(&rest)?;
    Ok(value.filter(|s| spacing::plausible(*s)))
}

/// Reads particles from a PLY stream (see the module documentation for what is accepted).
/// Every element is read to its end and nothing may follow the last one.
pub fn read_particles<R: BufRead>(mut r: R) -> Result<PlyParticles, PlyError> {
    let header = read_header(&mut r)?;
    let vi = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or(PlyError::NoVertexElement)?;
    let vertex = &header.elements[vi];
    let layout = VertexLayout::of(vertex)?;
    let mut out = layout.arrays(vertex.count, header.comments);
    let mut body = BodyReader::new(r, header.format);
    let mut run_spacing = None;
    for (i, el) in header.elements.iter().enumerate() {
        if i == vi {
            read_vertices(&mut body, vertex, &layout, &mut out)?;
        } else if i > vi && el.name == RUN_ELEMENT {
            run_spacing = read_run_spacing(&mut body, el)?;
        } else {
            body.skip(el)?;
        }
    }
    body.finish(header.elements.last().expect("the vertex element at least"))?;
    out.spacing = run_spacing.or_else(|| spacing::from_comments(&out.comments));
    Ok(out)
}

/// Reads a particle file; errors name the file.
pub fn read_particles_file(path: &Path) -> Result<PlyParticles, PlyError> {
    super::read_named(path, read_particles, |error| PlyError::InFile {
        path: path.to_owned(),
        error: Box::new(error),
    })
}

#[cfg(test)]
mod tests {
    use super::super::ply_header::Scalar;
    use super::super::test_fixtures::{sample, scratch};
    use super::*;

    fn written(n: usize, ids: Option<&[u32]>) -> Vec<u8> {
        let (pos, vel, density, pressure, _) = sample(n);
        let f = ParticleFields::new(&pos, &vel, &density, &pressure, ids).unwrap();
        let mut bytes = Vec::new();
        write_particles(&mut bytes, &f, &["scene test", "two\nlines"]).unwrap();
        bytes
    }

    fn read(bytes: &[u8]) -> Result<PlyParticles, PlyError> {
        read_particles(bytes)
    }

    #[test]
    fn binary_round_trip_is_exact() {
        let n = 70_000; // more than one write chunk
        let bytes = written(n, None);
        let header_len = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        assert_eq!(bytes.len() - header_len, n * RECORD);
        let back = read(&bytes).unwrap();
        let (pos, vel, density, pressure, _) = sample(n);
        assert_eq!(back.pos, pos);
        assert_eq!(back.vel.unwrap(), vel);
        assert_eq!(back.density.unwrap(), density);
        assert_eq!(back.pressure.unwrap(), pressure);
        assert_eq!(back.id.unwrap(), (0..n as u32).collect::<Vec<_>>());
        assert_eq!(back.comments[1..], ["scene test", "two lines"]);
    }

    #[test]
    fn given_ids_are_written() {
        let ids = [7u32, 3, u32::MAX];
        let back = read(&written(3, Some(&ids))).unwrap();
        assert_eq!(back.id.unwrap(), ids);
    }

    #[test]
    fn an_empty_set_round_trips() {
        let back = read(&written(0, None)).unwrap();
        assert!(back.is_empty() && back.vel.unwrap().is_empty());
    }

    #[test]
    fn the_header_is_what_other_tools_expect() {
        let bytes = written(2, None);
        let text = String::from_utf8_lossy(&bytes);
        let header: Vec<&str> = text.split("end_header\n").next().unwrap().lines().collect();
        assert_eq!(header[0..2], ["ply", "format binary_little_endian 1.0"]);
        let props: Vec<&str> = header
            .iter()
            .copied()
            .skip_while(|l| !l.starts_with("element"))
            .collect();
        assert_eq!(
            props,
            [
                "element vertex 2",
                "property float x",
                "property float y",
                "property float z",
                "property float vx",
                "property float vy",
                "property float vz",
                "property float density",
                "property float pressure",
                "property uint id",
            ]
        );
    }

    #[test]
    fn the_spacing_is_data_in_an_element_after_the_vertices() {
        let (pos, vel, density, pressure, _) = sample(3);
        let f = ParticleFields::new(&pos, &vel, &density, &pressure, None).unwrap();
        let with_spacing = |comments: &[&str]| {
            let mut bytes = Vec::new();
            write_particles(&mut bytes, &f.with_spacing(0.0125), comments).unwrap();
            bytes
        };
        let bytes = with_spacing(&[]);
        let text = String::from_utf8_lossy(&bytes);
        let header = text.split("end_header\n").next().unwrap();
        assert!(
            header.ends_with("property uint id\nelement sph 1\nproperty float spacing\n"),
            "{header}"
        );
        assert_eq!(bytes[bytes.len() - 4..], 0.0125f32.to_le_bytes());
        let back = read(&bytes).unwrap();
        assert_eq!(back.spacing, Some(0.0125));
        assert_eq!(back.pos, pos);
        assert_eq!(back.id.unwrap(), [0, 1, 2]);
        // No spacing given, none read; the data wins over an earlier version's comment.
        assert_eq!(read(&written(3, None)).unwrap().spacing, None);
        let both = with_spacing(&["spacing 0.02 m"]);
        assert_eq!(read(&both).unwrap().spacing, Some(0.0125));
        // Found past other elements; a cut-off value is a truncated file.
        let ascii = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
            property float y\nproperty float z\nelement face 1\n\
            property list uchar int vertex_indices\nelement sph 1\nproperty float spacing\n\
            end_header\n1 2 3\n3 0 0 0\n";
        assert_eq!(
            read(format!("{ascii}0.5\n").as_bytes()).unwrap().spacing,
            Some(0.5)
        );
        assert_eq!(
            err(ascii.as_bytes()),
            "the file ends in sph 0 of 1 (truncated?)"
        );
        assert_eq!(
            err(&bytes[..bytes.len() - 2]),
            "the file ends in sph 0 of 1 (truncated?)"
        );
    }

    /// Earlier versions of `sph run` noted the spacing in a comment only: their frames still
    /// give it.
    #[test]
    fn files_of_earlier_versions_give_the_spacing_of_their_comment() {
        let (pos, vel, density, pressure, _) = sample(2);
        let f = ParticleFields::new(&pos, &vel, &density, &pressure, None).unwrap();
        let mut old = Vec::new();
        write_particles(&mut old, &f, &["scene dam_break", "spacing 0.005 m"]).unwrap();
        assert!(!String::from_utf8_lossy(&old).contains("element sph"));
        assert_eq!(read(&old).unwrap().spacing, Some(0.005));
    }

    #[test]
    fn mismatched_lengths_are_refused() {
        let (pos, vel, density, pressure, _) = sample(3);
        let e = ParticleFields::new(&pos, &vel[..2], &density, &pressure, None).unwrap_err();
        assert!(matches!(
            e,
            PlyError::LengthMismatch {
                what: "vel",
                len: 2,
                expected: 3
            }
        ));
        let e = ParticleFields::new(&pos, &vel, &density, &pressure, Some(&[1])).unwrap_err();
        assert!(matches!(e, PlyError::LengthMismatch { what: "id", .. }));
    }

    #[test]
    fn ascii_with_other_types_aliases_elements_and_lists() {
        let text = "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n\
            element camera 1\r\nproperty list uchar int32 stuff\r\nproperty short s\r\n\
            element vertex 3\r\nproperty double x\r\nproperty float32 y\r\nproperty int z\r\n\
            property uchar red\r\nproperty list uint8 float idx\r\nproperty uint16 id\r\n\
            element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n\
            2 -5 6 -7\r\n\
            0.5 1e-3 -2 255 0 0\r\n\
            \r\n\
            1 2 3 0 2 1.5 2.5 65535\r\n\
            -1.25 0 7 9 1 0 4\r\n\
            3 0 1 2\r\n";
        let p = read(text.as_bytes()).unwrap();
        assert_eq!(
            p.pos,
            [
                Vec3::new(0.5, 1e-3, -2.0),
                Vec3::new(1.0, 2.0, 3.0),
                Vec3::new(-1.25, 0.0, 7.0)
            ]
        );
        assert_eq!(p.id.unwrap(), [0, 65535, 4]);
        assert!(p.vel.is_none() && p.density.is_none() && p.pressure.is_none());
        assert_eq!(p.comments, ["made by hand"]);
    }

    /// Binary writer of arbitrary headers for the reader tests.
    fn binary(header: &str, body: &[u8]) -> Vec<u8> {
        let mut v =
            format!("ply\nformat binary_little_endian 1.0\n{header}end_header\n").into_bytes();
        v.extend_from_slice(body);
        v
    }

    #[test]
    fn binary_with_every_type_and_a_leading_element() {
        let mut body = Vec::new();
        // element extra 2: list uchar ushort l, char c
        body.extend_from_slice(&[2, 1, 0, 2, 0, 0xff]);
        body.extend_from_slice(&[0, 0x80]);
        // vertex 1: char a, uchar b, short c, ushort d, int e, uint f, float x, double y, float64 z, uint8 id
        body.push(0xfe);
        body.push(200);
        body.extend_from_slice(&(-300i16).to_le_bytes());
        body.extend_from_slice(&60000u16.to_le_bytes());
        body.extend_from_slice(&(-70000i32).to_le_bytes());
        body.extend_from_slice(&4_000_000_000u32.to_le_bytes());
        body.extend_from_slice(&1.5f32.to_le_bytes());
        body.extend_from_slice(&(-2.25f64).to_le_bytes());
        body.extend_from_slice(&1e-3f64.to_le_bytes());
        body.push(42);
        let header = "element extra 2\nproperty list uchar ushort l\nproperty char c\n\
            element vertex 1\nproperty char a\nproperty uchar b\nproperty short c\n\
            property ushort d\nproperty int e\nproperty uint f\nproperty float x\n\
            property double y\nproperty float64 z\nproperty uint8 id\n";
        let p = read(&binary(header, &body)).unwrap();
        assert_eq!(p.pos, [Vec3::new(1.5, -2.25, 1e-3)]);
        assert_eq!(p.id.unwrap(), [42]);
        assert_eq!(Scalar::I8.decode(&[0xfe]), -2.0);
        assert_eq!(Scalar::I32.decode(&(-70000i32).to_le_bytes()), -70000.0);
        assert_eq!(Scalar::U32.decode(&4_000_000_000u32.to_le_bytes()), 4e9);
    }

    fn err(bytes: &[u8]) -> String {
        read(bytes).unwrap_err().to_string()
    }

    #[test]
    fn malformed_files_give_errors_that_say_what_is_wrong() {
        assert!(err(b"").contains("not a PLY file"));
        assert!(err(b"\x89PNG\r\n\x1a\n").contains("not a PLY file"));
        assert!(err(b"ply\nformat binary_big_endian 1.0\nend_header\n")
            .contains("`binary_big_endian` is not supported"));
        assert!(err(b"ply\nformat ascii 2.0\nend_header\n").contains("header line 2: PLY version"));
        assert!(
            err(b"ply\nelement vertex 0\nproperty float x\nend_header\n")
                .contains("no `format` line")
        );
        assert!(
            err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
                .contains("ends before `end_header`")
        );
        let e = err(&binary("element vertex 1\nproperty quad x\n", &[]));
        assert!(
            e.starts_with("header line 4: unknown property type `quad`"),
            "{e}"
        );
        let e = err(&binary("element vertex many\n", &[]));
        assert!(e.contains("header line 3") && e.contains("`many`"), "{e}");
        let e = err(&binary("property float x\n", &[]));
        assert!(e.contains("before any `element`"), "{e}");
        let e = err(&binary(
            "element vertex 1\nproperty float x\nproperty float x\n",
            &[],
        ));
        assert!(e.contains("second property `x`"), "{e}");
        let e = err(&binary("element face 1\nproperty list float int v\n", &[]));
        assert!(e.contains("count type must be an integer"), "{e}");
        let e = err(&binary("element vertex 1\nbogus line\n", &[]));
        assert!(e.contains("unexpected header line `bogus line`"), "{e}");
        assert_eq!(
            err(&binary("element face 0\n", &[])),
            "the header declares no `vertex` element"
        );
        let e = err(&binary(
            "element vertex 0\nproperty float x\nproperty float y\n",
            &[],
        ));
        assert_eq!(e, "the vertex element has no `z` property");
        let xyz = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
        let e = err(&binary(
            &format!("{xyz}property float vx\nproperty float vy\n"),
            &[],
        ));
        assert_eq!(e, "the vertex element has no `vz` property");
        let e = err(&binary(
            &format!("{xyz}property list uchar float id\n"),
            &[],
        ));
        assert!(e.contains("`id`") && e.contains("list"), "{e}");
    }

    #[test]
    fn truncated_and_bad_bodies_are_refused() {
        let bytes = written(10, None);
        let e = err(&bytes[..bytes.len() - 3]);
        assert_eq!(e, "the file ends in vertex 9 of 10 (truncated?)");
        let head = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty uchar id\nend_header\n";
        assert_eq!(
            err(format!("{head}1 2 3 4\n").as_bytes()),
            "the file ends in vertex 1 of 2 (truncated?)"
        );
        let e = err(format!("{head}1 2 3 4\n1 2 zz 4\n").as_bytes());
        assert_eq!(e, "vertex 1, property `z`: `zz` is not a number");
        let e = err(format!("{head}1 2 3 4\n1 2 3 256\n").as_bytes());
        assert!(
            e.starts_with("vertex 1, property `id`: 256 is outside"),
            "{e}"
        );
        let e = err(format!("{head}1 2 3 4 5\n1 2 3 4\n").as_bytes());
        assert_eq!(e, "vertex 0: 5 values on the line, the header declares 4");
        let e = err(format!("{head}1 2 3\n1 2 3 4\n").as_bytes());
        assert_eq!(e, "vertex 0: 3 values on the line, the header declares 4");
        let float_id = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float id\n";
        let mut body = Vec::new();
        for v in [0f32, 0.0, 0.0, 1.5] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        let e = err(&binary(float_id, &body));
        assert!(e.contains("property `id`: 1.5 is not an integer"), "{e}");
    }

    #[test]
    fn file_errors_name_the_file() {
        let dir = scratch("ply");
        let path = dir.join("bad.ply");
        std::fs::write(&path, b"ply\nformat ascii 1.0\n").unwrap();
        let e = read_particles_file(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: header line 3", path.display())),
            "{e}"
        );
        let e = read_particles_file(&dir.join("none.ply"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.ply: read error"), "{e}");
        let (pos, vel, density, pressure, _) = sample(5);
        let f = ParticleFields::new(&pos, &vel, &density, &pressure, None).unwrap();
        let good = dir.join("good.ply");
        write_particles_file(&good, &f, &[]).unwrap();
        assert_eq!(read_particles_file(&good).unwrap().pos, pos);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
