//! PLY particle files.
//!
//! Written as `binary_little_endian 1.0` with one `vertex` element whose properties are
//! `x y z vx vy vz density pressure` (float, SI units: m, m/s, kg/m³, Pa) and `id` (uint, the
//! particle's index in its scene). ParaView, Blender and splashsurf read these files as they are.
//!
//! The reader takes `ascii` and `binary_little_endian` files with any elements; it reads the
//! `vertex` element, needs `x y z`, and takes `vx vy vz`, `density`, `pressure` and `id` where
//! present. Property types: `char uchar short ushort int uint float double` and their aliases
//! `int8 uint8 int16 uint16 int32 uint32 float32 float64`; list properties are read past.

use super::atomic::{atomic_write, WriteError};
use crate::reference::ParticleSnapshot;
use glam::Vec3;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Write};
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
        })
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

/// Writes particles as binary little-endian PLY. Each of `comments` becomes one `comment`
/// header line (line breaks in it are replaced by spaces).
pub fn write_particles<W: Write>(
    w: &mut W,
    p: &ParticleFields,
    comments: &[&str],
) -> io::Result<()> {
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    header.push_str(
        "comment sph particles: x y z [m], vx vy vz [m/s], density [kg/m^3], pressure [Pa], id\n",
    );
    for c in comments {
        header.push_str("comment ");
        header.push_str(&c.replace(['\r', '\n'], " "));
        header.push('\n');
    }
    header.push_str(&format!("element vertex {}\n", p.len()));
    for name in ["x", "y", "z", "vx", "vy", "vz", "density", "pressure"] {
        header.push_str(&format!("property float {name}\n"));
    }
    header.push_str("property uint id\nend_header\n");
    w.write_all(header.as_bytes())?;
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

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Decodes little-endian bytes (exactly `size()` of them).
    fn decode(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(b[..8].try_into().expect("8 bytes")),
        }
    }

    /// Parses an ascii token.
    fn parse_token(self, t: &str) -> Result<f64, String> {
        let range = |lo: i64, hi: i64| -> Result<f64, String> {
            let v: i64 = t.parse().map_err(|_| format!("`{t}` is not an integer"))?;
            if v < lo || v > hi {
                return Err(format!("{v} is outside the type's range {lo}..={hi}"));
            }
            Ok(v as f64)
        };
        match self {
            Scalar::I8 => range(i8::MIN as i64, i8::MAX as i64),
            Scalar::U8 => range(0, u8::MAX as i64),
            Scalar::I16 => range(i16::MIN as i64, i16::MAX as i64),
            Scalar::U16 => range(0, u16::MAX as i64),
            Scalar::I32 => range(i32::MIN as i64, i32::MAX as i64),
            Scalar::U32 => range(0, u32::MAX as i64),
            Scalar::F32 | Scalar::F64 => t.parse().map_err(|_| format!("`{t}` is not a number")),
        }
    }
}

#[derive(Clone, Debug)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLe,
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    comments: Vec<String>,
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

fn read_header<R: BufRead>(r: &mut R) -> Result<Header, PlyError> {
    let mut line_no = 0usize;
    let mut next_line = |r: &mut R| -> Result<Option<String>, PlyError> {
        let mut buf = Vec::new();
        if r.take(4096).read_until(b'\n', &mut buf)? == 0 {
            return Ok(None);
        }
        line_no += 1;
        if buf.last() != Some(&b'\n') && buf.len() >= 4096 {
            return Err(PlyError::Header {
                line: line_no,
                message: "line longer than 4096 bytes".into(),
            });
        }
        let s = String::from_utf8(buf).map_err(|_| PlyError::Header {
            line: line_no,
            message: "not UTF-8 text".into(),
        })?;
        Ok(Some(s.trim_end_matches(['\n', '\r']).to_owned()))
    };
    let first = next_line(r).map_err(|e| match e {
        PlyError::Header { .. } => PlyError::NotPly {
            found: "(binary data)".into(),
        },
        e => e,
    })?;
    match first.as_deref() {
        Some(l) if l.trim() == "ply" => {}
        other => {
            return Err(PlyError::NotPly {
                found: other.unwrap_or("").chars().take(40).collect(),
            })
        }
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut comments = Vec::new();
    let mut line = 1;
    loop {
        let Some(text) = next_line(r)? else {
            return Err(PlyError::Header {
                line: line + 1,
                message: "the file ends before `end_header`".into(),
            });
        };
        line += 1;
        let bad = |message: String| PlyError::Header { line, message };
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {
                if words[0] == "comment" {
                    comments.push(text.trim_start()["comment".len()..].trim().to_owned());
                }
            }
            ["format", f, version] => {
                if format.is_some() {
                    return Err(bad("a second `format` line".into()));
                }
                if *version != "1.0" {
                    return Err(bad(format!("PLY version `{version}` (expected 1.0)")));
                }
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::BinaryLe,
                    other => return Err(PlyError::UnsupportedFormat(other.into())),
                });
            }
            ["format", ..] => {
                return Err(bad(format!(
                    "expected `format <ascii|binary_little_endian> 1.0`, found `{text}`"
                )))
            }
            ["element", name, count] => {
                let count: u64 = count.parse().map_err(|_| {
                    bad(format!(
                        "element `{name}`: count `{count}` is not a non-negative integer"
                    ))
                })?;
                if elements.iter().any(|e| e.name == *name) {
                    return Err(bad(format!("a second element named `{name}`")));
                }
                elements.push(Element {
                    name: (*name).into(),
                    count,
                    props: Vec::new(),
                });
            }
            ["element", ..] => {
                return Err(bad(format!(
                    "expected `element <name> <count>`, found `{text}`"
                )))
            }
            ["property", rest @ ..] => {
                let Some(el) = elements.last_mut() else {
                    return Err(bad("a property before any `element` line".into()));
                };
                let ty = |name: &str| {
                    Scalar::parse(name).ok_or_else(|| PlyError::UnknownType {
                        line,
                        name: name.into(),
                    })
                };
                let (kind, name) = match rest {
                    ["list", count, item, name] => {
                        let count = ty(count)?;
                        if !count.is_integer() {
                            return Err(bad(format!(
                                "list `{name}`: the count type must be an integer type"
                            )));
                        }
                        (
                            PropKind::List {
                                count,
                                item: ty(item)?,
                            },
                            *name,
                        )
                    }
                    [t, name] if *t != "list" => (PropKind::Scalar(ty(t)?), *name),
                    _ => {
                        return Err(bad(format!(
                            "expected `property <type> <name>` or `property list <count type> <item type> <name>`, found `{text}`"
                        )))
                    }
                };
                if el.props.iter().any(|p| p.name == name) {
                    return Err(bad(format!(
                        "element `{}` has a second property `{name}`",
                        el.name
                    )));
                }
                el.props.push(Property {
                    name: name.into(),
                    kind,
                });
            }
            ["end_header"] => break,
            _ => return Err(bad(format!("unexpected header line `{text}`"))),
        }
    }
    let format = format.ok_or(PlyError::Header {
        line,
        message: "no `format` line before `end_header`".into(),
    })?;
    Ok(Header {
        format,
        elements,
        comments,
    })
}

/// Reads one instance of an element, giving each scalar property's value to `sink`
/// (list properties are read past). `tokens` holds the current ascii line.
struct BodyReader<R> {
    r: R,
    format: Format,
    line: String,
    bytes: [u8; 8],
}

impl<R: BufRead> BodyReader<R> {
    fn instance(
        &mut self,
        el: &Element,
        index: u64,
        mut sink: impl FnMut(usize, f64) -> Result<(), PlyError>,
    ) -> Result<(), PlyError> {
        let truncated = || PlyError::Truncated {
            element: el.name.clone(),
            index,
            count: el.count,
        };
        let bad = |p: &Property, message: String| PlyError::BadValue {
            element: el.name.clone(),
            index,
            property: p.name.clone(),
            message,
        };
        match self.format {
            Format::BinaryLe => {
                for (k, p) in el.props.iter().enumerate() {
                    match p.kind {
                        PropKind::Scalar(t) => {
                            let v = self.read_binary(t).map_err(|e| match e {
                                PlyError::Io(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
                                    truncated()
                                }
                                e => e,
                            })?;
                            sink(k, v)?;
                        }
                        PropKind::List { count, item } => {
                            let n = self.read_binary(count).map_err(|_| truncated())?;
                            if n < 0.0 {
                                return Err(bad(p, format!("negative list length {n}")));
                            }
                            let skip = n as u64 * item.size() as u64;
                            let got = io::copy(&mut (&mut self.r).take(skip), &mut io::sink())?;
                            if got < skip {
                                return Err(truncated());
                            }
                        }
                    }
                }
            }
            Format::Ascii => {
                let line = loop {
                    self.line.clear();
                    if self.r.read_line(&mut self.line)? == 0 {
                        return Err(truncated());
                    }
                    if !self.line.trim().is_empty() {
                        break std::mem::take(&mut self.line);
                    }
                };
                let mut tokens = line.split_whitespace();
                let mut used = 0usize;
                let mut expected = 0usize;
                let count_err = |expected: usize, found: usize| PlyError::WrongValueCount {
                    element: el.name.clone(),
                    index,
                    expected,
                    found,
                };
                for (k, p) in el.props.iter().enumerate() {
                    let (t, is_list_count) = match p.kind {
                        PropKind::Scalar(t) => (t, false),
                        PropKind::List { count, .. } => (count, true),
                    };
                    expected += 1;
                    let Some(tok) = tokens.next() else {
                        return Err(count_err(expected + el.props.len() - k - 1, used));
                    };
                    used += 1;
                    let v = t.parse_token(tok).map_err(|m| bad(p, m))?;
                    if is_list_count {
                        let PropKind::List { item, .. } = p.kind else {
                            unreachable!()
                        };
                        if v < 0.0 {
                            return Err(bad(p, format!("negative list length {v}")));
                        }
                        for _ in 0..v as u64 {
                            expected += 1;
                            let Some(tok) = tokens.next() else {
                                return Err(count_err(expected, used));
                            };
                            used += 1;
                            item.parse_token(tok).map_err(|m| bad(p, m))?;
                        }
                    } else {
                        sink(k, v)?;
                    }
                }
                let extra = tokens.count();
                if extra > 0 {
                    return Err(count_err(expected, used + extra));
                }
                self.line = line;
            }
        }
        Ok(())
    }

    fn read_binary(&mut self, t: Scalar) -> Result<f64, PlyError> {
        let b = &mut self.bytes[..t.size()];
        self.r.read_exact(b)?;
        Ok(t.decode(b))
    }
}

/// Reads particles from a PLY stream (see the module documentation for what is accepted).
pub fn read_particles<R: BufRead>(mut r: R) -> Result<PlyParticles, PlyError> {
    let header = read_header(&mut r)?;
    let vi = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or(PlyError::NoVertexElement)?;
    let vertex = &header.elements[vi];
    // Map each vertex property to where its value goes.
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
    let has_vel = seen[3] || seen[4] || seen[5];
    if has_vel {
        if let Some(k) = (3..6).find(|&k| !seen[k]) {
            return Err(PlyError::MissingProperty(SLOTS[k].0));
        }
    }
    let n = vertex.count;
    let cap = n.min(1 << 20) as usize;
    let mut out = PlyParticles {
        pos: Vec::with_capacity(cap),
        vel: has_vel.then(|| Vec::with_capacity(cap)),
        density: seen[6].then(|| Vec::with_capacity(cap)),
        pressure: seen[7].then(|| Vec::with_capacity(cap)),
        id: seen[8].then(|| Vec::with_capacity(cap)),
        comments: header.comments.clone(),
    };
    let mut body = BodyReader {
        r,
        format: header.format,
        line: String::new(),
        bytes: [0; 8],
    };
    for el in &header.elements[..vi] {
        for index in 0..el.count {
            body.instance(el, index, |_, _| Ok(()))?;
        }
    }
    for index in 0..n {
        let (mut pos, mut vel) = ([0f32; 3], [0f32; 3]);
        let (mut density, mut pressure, mut id) = (0f32, 0f32, 0u32);
        body.instance(vertex, index, |k, v| {
            match slots[k] {
                Some(Slot::Pos(a)) => pos[a] = v as f32,
                Some(Slot::Vel(a)) => vel[a] = v as f32,
                Some(Slot::Density) => density = v as f32,
                Some(Slot::Pressure) => pressure = v as f32,
                Some(Slot::Id) => {
                    if !(v >= 0.0 && v <= u32::MAX as f64 && v.fract() == 0.0) {
                        return Err(PlyError::BadValue {
                            element: "vertex".into(),
                            index,
                            property: "id".into(),
                            message: format!("{v} is not an integer in 0..=4294967295"),
                        });
                    }
                    id = v as u32;
                }
                None => {}
            }
            Ok(())
        })?;
        out.pos.push(Vec3::from_array(pos));
        if let Some(v) = out.vel.as_mut() {
            v.push(Vec3::from_array(vel));
        }
        if let Some(v) = out.density.as_mut() {
            v.push(density);
        }
        if let Some(v) = out.pressure.as_mut() {
            v.push(pressure);
        }
        if let Some(v) = out.id.as_mut() {
            v.push(id);
        }
    }
    Ok(out)
}

/// Reads a particle file; errors name the file.
pub fn read_particles_file(path: &Path) -> Result<PlyParticles, PlyError> {
    let in_file = |error: PlyError| PlyError::InFile {
        path: path.to_owned(),
        error: Box::new(error),
    };
    let f = File::open(path).map_err(|e| in_file(PlyError::Io(e)))?;
    read_particles(BufReader::with_capacity(1 << 20, f)).map_err(in_file)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<f32>, Vec<f32>) {
        let pos = (0..n)
            .map(|i| Vec3::new(i as f32 * 0.5, -(i as f32), 1e-7 * i as f32))
            .collect();
        let vel = (0..n)
            .map(|i| Vec3::new(1.0 / (i as f32 + 1.0), 3.0, f32::MIN_POSITIVE))
            .collect();
        let density = (0..n).map(|i| 1000.0 + i as f32 * 0.25).collect();
        let pressure = (0..n).map(|i| i as f32 * 1e5).collect();
        (pos, vel, density, pressure)
    }

    fn written(n: usize, ids: Option<&[u32]>) -> Vec<u8> {
        let (pos, vel, density, pressure) = sample(n);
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
        let (pos, vel, density, pressure) = sample(n);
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
    fn mismatched_lengths_are_refused() {
        let (pos, vel, density, pressure) = sample(3);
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
        let dir = std::env::temp_dir().join(format!("sph-ply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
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
        let (pos, vel, density, pressure) = sample(5);
        let f = ParticleFields::new(&pos, &vel, &density, &pressure, None).unwrap();
        let good = dir.join("good.ply");
        write_particles_file(&good, &f, &[]).unwrap();
        assert_eq!(read_particles_file(&good).unwrap().pos, pos);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
