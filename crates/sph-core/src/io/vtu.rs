//! VTK XML particle files (`.vtu`) and their collection over time (`.pvd`), for ParaView,
//! pyvista and meshio, which read every field of them (ParaView's PLY reader keeps only the
//! positions; meshio reads no legacy POLYDATA).
//!
//! Written as `<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian"
//! header_type="UInt64">` with one `Piece` of n points and n `VTK_VERTEX` cells ([`VTK_VERTEX`],
//! one point each: `connectivity` i and `offsets` i + 1 as Int64, `types` as UInt8): the point
//! data `velocity` (Float32 × 3) \[m/s\], `density` \[kg/m³\] and `pressure` \[Pa\] (Float32)
//! and `id` (UInt32), the `Points` (Float32 × 3) \[m\], and, where the spacing is given, the
//! dataset's field data `spacing` (Float32, one tuple) \[m\]. Every array is
//! `format="appended"`: its bytes lie in `<AppendedData encoding="raw">` after the `_`, each
//! block a UInt64 byte count and then the little-endian values, at the `offset` its
//! `DataArray` gives (counted from the byte after the `_`). The comments (scene, frame, time,
//! …) stand as XML comments before the `VTKFile` element, one each.
//!
//! [`write_pvd`] writes a ParaView collection: one `DataSet` per frame with its `timestep`
//! \[s\] and `file`, which ParaView opens as one time series.
//!
//! [`read_vtu_particles`] reads such files back: raw appended data with UInt32 or UInt64
//! headers, little-endian, uncompressed, one piece; `Points` of any VTK numeric type, the point
//! data above where present, the field `spacing`; other arrays are read past. No count of the
//! file is trusted: its head (all before the appended data) is at most [`HEAD_MAX`] bytes,
//! each block must hold exactly the bytes its array's tuples give (NumberOfPoints for the
//! points and their data), blocks are read in growing chunks (what the reader holds is what
//! the file holds), arrays may not overlap, and the file must end with the closing tags right
//! after the last block.

use super::atomic::{atomic_write, WriteError};
use super::ply::{ParticleFields, PlyParticles};
use glam::Vec3;
use quick_xml::events::{BytesStart, Event};
use quick_xml::XmlVersion;
use std::io::{self, BufRead, Read, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The VTK cell type of a single point (`VTK_VERTEX`), the cell of each particle.
pub const VTK_VERTEX: u8 = 1;

/// The most bytes a file's head (its XML, up to the `_` that starts the appended data) may
/// hold: ours are under 2 KiB whatever the particle count.
pub const HEAD_MAX: u64 = 1 << 20;

/// A VTU file that cannot be read.
#[derive(Debug, Error)]
pub enum VtuError {
    /// An error in a named file.
    #[error("{path}: {error}", path = path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        error: Box<VtuError>,
    },
    /// Reading failed.
    #[error("read error: {0}")]
    Io(#[from] io::Error),
    /// The XML head is malformed, or says what this reader does not read.
    #[error("the XML head: {0}")]
    Head(String),
    /// An array's attributes or block disagree with the file.
    #[error("array `{array}`: {message}")]
    Array {
        /// The array's `Name`.
        array: String,
        /// What is wrong.
        message: String,
    },
    /// The file ends inside the appended data.
    #[error("the file ends inside the block of `{array}`: {expected} bytes expected, {found} there (truncated, or a count larger than the data?)")]
    Truncated {
        /// The array whose block is cut.
        array: String,
        /// Bytes its header (or the gap before it) gives.
        expected: u64,
        /// Bytes the file still held.
        found: u64,
    },
    /// Bytes other than the closing tags after the last block.
    #[error("after the last block: {0} (a block count smaller than its data, or data appended?)")]
    Trailing(String),
}

/// Where a `DataArray` stands in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    Field,
    Points,
    PointData,
    Cells,
    Other,
}

/// One array of the appended data as written: its place, name, VTK type, components, tuples.
struct Out {
    section: Section,
    name: &'static str,
    ty: &'static str,
    comps: u64,
    tuples: u64,
    size: u64,
}

impl Out {
    fn bytes(&self) -> u64 {
        self.comps * self.tuples * self.size
    }
}

/// The arrays of `n` particles, in the order of their blocks.
fn arrays_out(n: u64, spacing: bool) -> Vec<Out> {
    let a = |section, name, ty, comps, tuples, size| Out {
        section,
        name,
        ty,
        comps,
        tuples,
        size,
    };
    let mut v = vec![
        a(Section::Points, "Points", "Float32", 3, n, 4),
        a(Section::PointData, "velocity", "Float32", 3, n, 4),
        a(Section::PointData, "density", "Float32", 1, n, 4),
        a(Section::PointData, "pressure", "Float32", 1, n, 4),
        a(Section::PointData, "id", "UInt32", 1, n, 4),
        a(Section::Cells, "connectivity", "Int64", 1, n, 8),
        a(Section::Cells, "offsets", "Int64", 1, n, 8),
        a(Section::Cells, "types", "UInt8", 1, n, 1),
    ];
    if spacing {
        v.push(a(Section::Field, "spacing", "Float32", 1, 1, 4));
    }
    v
}

/// `text` as an XML comment's content: line breaks as spaces, no `--`.
fn comment_text(text: &str) -> String {
    let mut s = text.replace(['\r', '\n'], " ");
    while s.contains("--") {
        s = s.replace("--", "- -");
    }
    s
}

/// `text` escaped for an attribute value in double quotes.
fn attribute_text(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The XML of the file up to and including the `_` that starts the appended data.
fn head(n: u64, arrays: &[Out], comments: &[&str]) -> String {
    let mut offsets = Vec::with_capacity(arrays.len());
    let mut at = 0u64;
    for a in arrays {
        offsets.push(at);
        at += 8 + a.bytes();
    }
    let data_array = |section: Section, indent: &str| {
        let mut s = String::new();
        for (a, offset) in arrays.iter().zip(&offsets) {
            if a.section != section {
                continue;
            }
            let comps = if a.comps > 1 {
                format!(" NumberOfComponents=\"{}\"", a.comps)
            } else {
                String::new()
            };
            let tuples = if section == Section::Field {
                format!(" NumberOfTuples=\"{}\"", a.tuples)
            } else {
                String::new()
            };
            s.push_str(&format!(
                "{indent}<DataArray type=\"{}\" Name=\"{}\"{comps}{tuples} format=\"appended\" offset=\"{offset}\"/>\n",
                a.ty, a.name
            ));
        }
        s
    };
    let mut h = String::from("<?xml version=\"1.0\"?>\n");
    for c in comments {
        h.push_str(&format!("<!-- {} -->\n", comment_text(c)));
    }
    h.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n",
    );
    let field = data_array(Section::Field, "      ");
    if !field.is_empty() {
        h.push_str(&format!("    <FieldData>\n{field}    </FieldData>\n"));
    }
    h.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n      <PointData Scalars=\"density\" Vectors=\"velocity\">\n{}      </PointData>\n      <Points>\n{}      </Points>\n      <Cells>\n{}      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _",
        data_array(Section::PointData, "        "),
        data_array(Section::Points, "        "),
        data_array(Section::Cells, "        "),
    ));
    h
}

/// One block: its UInt64 byte count, then `values`' bytes.
fn block<W: Write, B: AsRef<[u8]>>(
    w: &mut W,
    bytes: u64,
    values: impl Iterator<Item = B>,
) -> io::Result<()> {
    w.write_all(&bytes.to_le_bytes())?;
    let mut buf = Vec::with_capacity(1 << 16);
    for v in values {
        buf.extend_from_slice(v.as_ref());
        if buf.len() >= 1 << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

fn vec3_bytes(v: &Vec3) -> [u8; 12] {
    let mut b = [0; 12];
    for (k, c) in v.to_array().iter().enumerate() {
        b[4 * k..4 * k + 4].copy_from_slice(&c.to_le_bytes());
    }
    b
}

/// Writes particles as a VTK XML unstructured grid (see the module documentation). Each of
/// `comments` becomes one XML comment (line breaks become spaces).
pub fn write_vtu_particles<W: Write>(
    w: &mut W,
    p: &ParticleFields,
    comments: &[&str],
) -> io::Result<()> {
    let n = p.len() as u64;
    let arrays = arrays_out(n, p.spacing.is_some());
    w.write_all(head(n, &arrays, comments).as_bytes())?;
    let bytes = |k: usize| arrays[k].bytes();
    block(w, bytes(0), p.pos.iter().map(vec3_bytes))?;
    block(w, bytes(1), p.vel.iter().map(vec3_bytes))?;
    block(w, bytes(2), p.density.iter().map(|v| v.to_le_bytes()))?;
    block(w, bytes(3), p.pressure.iter().map(|v| v.to_le_bytes()))?;
    let id = |i: usize| p.id.map_or(i as u32, |ids| ids[i]);
    block(w, bytes(4), (0..p.len()).map(|i| id(i).to_le_bytes()))?;
    block(w, bytes(5), (0..n as i64).map(i64::to_le_bytes))?;
    block(w, bytes(6), (1..=n as i64).map(i64::to_le_bytes))?;
    block(w, bytes(7), (0..n).map(|_| [VTK_VERTEX]))?;
    if let Some(s) = p.spacing {
        block(w, bytes(8), std::iter::once(s.to_le_bytes()))?;
    }
    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
}

/// Writes a VTU particle file atomically (see [`atomic_write`]).
pub fn write_vtu_particles_file(
    path: &Path,
    p: &ParticleFields,
    comments: &[&str],
) -> Result<(), WriteError> {
    atomic_write(path, |w| write_vtu_particles(w, p, comments))
}

/// Writes a ParaView collection: one `DataSet` per `(time [s], file name)` of `frames`, the
/// names relative to the collection's folder.
pub fn write_pvd<W: Write>(w: &mut W, frames: &[(f64, String)]) -> io::Result<()> {
    w.write_all(
        b"<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    )?;
    for (time, file) in frames {
        writeln!(
            w,
            "    <DataSet timestep=\"{time:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
            attribute_text(file)
        )?;
    }
    w.write_all(b"  </Collection>\n</VTKFile>\n")
}

/// Writes a ParaView collection file atomically (see [`write_pvd`], [`atomic_write`]).
pub fn write_pvd_file(path: &Path, frames: &[(f64, String)]) -> Result<(), WriteError> {
    atomic_write(path, |w| write_pvd(w, frames))
}

/// The start tag of the appended data, where the head ends.
const APPENDED: &[u8] = b"<AppendedData";

/// Reads the head: every byte up to the `_` after `<AppendedData …>` (the `_` consumed, not
/// returned), [`HEAD_MAX`] at most.
fn read_head(r: &mut impl BufRead) -> Result<Vec<u8>, VtuError> {
    // 0: looking for APPENDED (`matched` bytes of it seen); 1: inside its tag; 2: after it.
    let (mut state, mut matched) = (0u8, 0usize);
    let mut head = Vec::new();
    loop {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            return Err(VtuError::Head(
                "the file ends before `<AppendedData encoding=\"raw\">` and its `_`: only raw appended data is read (as `sph run --format vtu` writes)".into(),
            ));
        }
        let mut used = 0;
        let mut done = false;
        for &b in buf {
            used += 1;
            match state {
                0 => {
                    matched = if b == APPENDED[matched] {
                        matched + 1
                    } else {
                        usize::from(b == APPENDED[0])
                    };
                    if matched == APPENDED.len() {
                        state = 1;
                    }
                }
                1 if b == b'>' => state = 2,
                1 => {}
                _ if b == b'_' => {
                    done = true;
                    break;
                }
                _ if b.is_ascii_whitespace() => {}
                _ => {
                    return Err(VtuError::Head(format!(
                        "the appended data starts with byte {b:#04x}, not `_`"
                    )))
                }
            }
        }
        let take = if done { used - 1 } else { used };
        head.extend_from_slice(&buf[..take]);
        r.consume(used);
        if done {
            return Ok(head);
        }
        if head.len() as u64 > HEAD_MAX {
            return Err(VtuError::Head(format!(
                "no `<AppendedData encoding=\"raw\">` and `_` in the first {HEAD_MAX} bytes: only raw appended data is read (as `sph run --format vtu` writes)"
            )));
        }
    }
}

/// One `DataArray` of the head.
#[derive(Debug)]
struct ArrayRef {
    section: Section,
    name: String,
    ty: String,
    comps: u64,
    /// `NumberOfTuples`, where given.
    tuples: Option<u64>,
    offset: u64,
}

/// What the head says.
#[derive(Debug, Default)]
struct Layout {
    /// UInt64 block headers (else UInt32).
    wide: bool,
    points: Option<u64>,
    pieces: u32,
    arrays: Vec<ArrayRef>,
    comments: Vec<String>,
}

fn attr(e: &BytesStart, name: &str) -> Result<Option<String>, VtuError> {
    let bad = |what: String| VtuError::Head(format!("<{}>: {what}", tag(e)));
    match e.try_get_attribute(name) {
        Ok(Some(a)) => a
            .normalized_value(XmlVersion::Implicit1_0)
            .map(|v| Some(v.into_owned()))
            .map_err(|err| bad(format!("attribute {name}: {err}"))),
        Ok(None) => Ok(None),
        Err(err) => Err(bad(err.to_string())),
    }
}

fn tag(e: &BytesStart) -> String {
    String::from_utf8_lossy(e.name().as_ref())
        .chars()
        .take(40)
        .collect()
}

fn number(e: &BytesStart, name: &str) -> Result<Option<u64>, VtuError> {
    attr(e, name)?
        .map(|v| {
            v.trim().parse::<u64>().map_err(|_| {
                VtuError::Head(format!(
                    "<{}>: {name}=\"{}\" is not a count",
                    tag(e),
                    v.chars().take(40).collect::<String>()
                ))
            })
        })
        .transpose()
}

impl Layout {
    /// The `VTKFile` element: an uncompressed little-endian unstructured grid.
    fn file(&mut self, e: &BytesStart) -> Result<(), VtuError> {
        let ty = attr(e, "type")?.unwrap_or_default();
        if ty != "UnstructuredGrid" {
            return Err(VtuError::Head(format!(
                "type \"{}\": only UnstructuredGrid files are read",
                ty.chars().take(40).collect::<String>()
            )));
        }
        if attr(e, "byte_order")?.is_some_and(|b| b != "LittleEndian") {
            return Err(VtuError::Head(
                "byte_order is not LittleEndian: only little-endian files are read".into(),
            ));
        }
        if attr(e, "compressor")?.is_some_and(|c| !c.is_empty()) {
            return Err(VtuError::Head(
                "the data is compressed: only uncompressed files are read".into(),
            ));
        }
        self.wide = match attr(e, "header_type")?.as_deref() {
            None | Some("UInt32") => false,
            Some("UInt64") => true,
            Some(other) => {
                return Err(VtuError::Head(format!(
                    "header_type \"{}\": UInt32 or UInt64 expected",
                    other.chars().take(40).collect::<String>()
                )))
            }
        };
        Ok(())
    }

    fn data_array(&mut self, e: &BytesStart, parent: Option<&[u8]>) -> Result<(), VtuError> {
        let section = match parent {
            Some(b"FieldData") => Section::Field,
            Some(b"Points") => Section::Points,
            Some(b"PointData") => Section::PointData,
            Some(b"Cells") => Section::Cells,
            _ => Section::Other,
        };
        let name = attr(e, "Name")?.unwrap_or_default();
        let array = |message: String| VtuError::Array {
            array: name.chars().take(40).collect(),
            message,
        };
        if attr(e, "format")?.as_deref() != Some("appended") {
            return Err(array(
                "not format=\"appended\": only raw appended data is read".into(),
            ));
        }
        let offset = number(e, "offset")?.ok_or_else(|| array("no offset".into()))?;
        let a = ArrayRef {
            section,
            ty: attr(e, "type")?.unwrap_or_default(),
            comps: number(e, "NumberOfComponents")?.unwrap_or(1),
            tuples: number(e, "NumberOfTuples")?,
            offset,
            name,
        };
        self.arrays.push(a);
        Ok(())
    }
}

/// Parses the head (without its `_`).
fn parse_head(head: &[u8]) -> Result<Layout, VtuError> {
    let mut reader = quick_xml::Reader::from_reader(head);
    let mut layout = Layout::default();
    let mut stack: Vec<Vec<u8>> = Vec::new();
    let mut seen_file = false;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| VtuError::Head(format!("byte {}: {e}", reader.error_position())))?;
        let (e, opens) = match &event {
            Event::Start(e) => (e, true),
            Event::Empty(e) => (e, false),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            Event::Comment(c) => {
                let text = c.decode().map_err(|e| VtuError::Head(e.to_string()))?;
                layout.comments.push(text.trim().to_owned());
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        match e.name().as_ref() {
            b"VTKFile" => {
                layout.file(e)?;
                seen_file = true;
            }
            b"Piece" => {
                layout.pieces += 1;
                layout.points = number(e, "NumberOfPoints")?;
            }
            b"DataArray" => layout.data_array(e, stack.last().map(Vec::as_slice))?,
            b"AppendedData" => {
                if attr(e, "encoding")?.as_deref() != Some("raw") {
                    return Err(VtuError::Head(
                        "the appended data is not encoding=\"raw\": only raw data is read".into(),
                    ));
                }
                break;
            }
            _ => {}
        }
        if opens {
            stack.push(e.name().as_ref().to_vec());
        }
    }
    if !seen_file {
        return Err(VtuError::Head("no <VTKFile> element".into()));
    }
    if layout.pieces != 1 {
        return Err(VtuError::Head(format!(
            "{} pieces: one is read",
            layout.pieces
        )));
    }
    Ok(layout)
}

/// Bytes per value of a VTK numeric type.
fn type_size(ty: &str) -> Option<u64> {
    Some(match ty {
        "Int8" | "UInt8" => 1,
        "Int16" | "UInt16" => 2,
        "Int32" | "UInt32" | "Float32" => 4,
        "Int64" | "UInt64" | "Float64" => 8,
        _ => return None,
    })
}

/// One little-endian value of the VTK type `ty` (its size already checked).
fn value(ty: &str, c: &[u8]) -> f64 {
    let b = |n: usize| -> [u8; 8] {
        let mut a = [0; 8];
        a[..n].copy_from_slice(&c[..n]);
        a
    };
    match ty {
        "Int8" => c[0] as i8 as f64,
        "UInt8" => c[0] as f64,
        "Int16" => i16::from_le_bytes([c[0], c[1]]) as f64,
        "UInt16" => u16::from_le_bytes([c[0], c[1]]) as f64,
        "Int32" => i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64,
        "UInt32" => u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64,
        "Float32" => f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64,
        "Int64" => i64::from_le_bytes(b(8)) as f64,
        "UInt64" => u64::from_le_bytes(b(8)) as f64,
        _ => f64::from_le_bytes(b(8)),
    }
}

/// Where a kept array goes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kept {
    Pos,
    Vel,
    Density,
    Pressure,
    Id,
    Spacing,
}

impl ArrayRef {
    /// Where the array goes, and the components it must have; `None` to read it past.
    fn kept(&self) -> Option<(Kept, u64)> {
        Some(match (self.section, self.name.as_str()) {
            (Section::Points, _) => (Kept::Pos, 3),
            (Section::PointData, "velocity") => (Kept::Vel, 3),
            (Section::PointData, "density") => (Kept::Density, 1),
            (Section::PointData, "pressure") => (Kept::Pressure, 1),
            (Section::PointData, "id") => (Kept::Id, 1),
            (Section::Field, "spacing") => (Kept::Spacing, 1),
            _ => return None,
        })
    }

    fn err(&self, message: String) -> VtuError {
        VtuError::Array {
            array: self.name.chars().take(40).collect(),
            message,
        }
    }
}

/// Reads `len` bytes, in growing chunks; what the file lacks is named as `array`'s truncation.
fn read_exact_grown(r: &mut impl Read, len: u64, array: &str) -> Result<Vec<u8>, VtuError> {
    let mut buf = Vec::new();
    r.take(len).read_to_end(&mut buf)?;
    if (buf.len() as u64) < len {
        return Err(VtuError::Truncated {
            array: array.chars().take(40).collect(),
            expected: len,
            found: buf.len() as u64,
        });
    }
    Ok(buf)
}

/// Reads past `len` bytes without holding them.
fn skip(r: &mut impl Read, len: u64, array: &str) -> Result<(), VtuError> {
    let found = io::copy(&mut r.take(len), &mut io::sink())?;
    if found < len {
        return Err(VtuError::Truncated {
            array: array.chars().take(40).collect(),
            expected: len,
            found,
        });
    }
    Ok(())
}

/// Reads the appended blocks in the order of their offsets into `out`.
fn read_blocks(
    r: &mut impl BufRead,
    layout: &Layout,
    out: &mut PlyParticles,
) -> Result<(), VtuError> {
    let points = layout
        .points
        .ok_or_else(|| VtuError::Head("the Piece gives no NumberOfPoints".into()))?;
    let mut order: Vec<&ArrayRef> = layout.arrays.iter().collect();
    order.sort_by_key(|a| a.offset);
    let header = if layout.wide { 8 } else { 4 };
    let mut at = 0u64;
    for a in order {
        if a.offset < at {
            return Err(a.err(format!(
                "offset {} lies inside the block before it, which ends at {at}",
                a.offset
            )));
        }
        skip(r, a.offset - at, &a.name)?;
        let h = read_exact_grown(r, header, &a.name)?;
        let bytes = if layout.wide {
            u64::from_le_bytes(h[..8].try_into().expect("8 bytes"))
        } else {
            u32::from_le_bytes(h[..4].try_into().expect("4 bytes")) as u64
        };
        match a.kept() {
            Some((kept, comps)) => keep(r, a, kept, comps, bytes, points, out)?,
            None => skip(r, bytes, &a.name)?,
        }
        at = a.offset + header + bytes;
    }
    if out.pos.len() as u64 != points || !layout.arrays.iter().any(|a| a.section == Section::Points)
    {
        return Err(VtuError::Head("the Piece has no Points array".into()));
    }
    Ok(())
}

/// Reads a kept array's block of `bytes` bytes into its place in `out`.
fn keep(
    r: &mut impl BufRead,
    a: &ArrayRef,
    kept: Kept,
    comps: u64,
    bytes: u64,
    points: u64,
    out: &mut PlyParticles,
) -> Result<(), VtuError> {
    let size = type_size(&a.ty).ok_or_else(|| {
        a.err(format!(
            "type \"{}\" is not a VTK numeric type (Int8 … UInt64, Float32, Float64)",
            a.ty.chars().take(40).collect::<String>()
        ))
    })?;
    if a.comps != comps {
        return Err(a.err(format!("{} components, {comps} expected", a.comps)));
    }
    let tuples = if kept == Kept::Spacing {
        a.tuples.unwrap_or(1)
    } else {
        points
    };
    let expected = [tuples, comps, size]
        .iter()
        .try_fold(1u64, |p, &f| p.checked_mul(f))
        .ok_or_else(|| a.err(format!("{tuples} tuples are more than any file holds")))?;
    if bytes != expected {
        return Err(a.err(format!(
            "its block holds {bytes} bytes; {tuples} tuples of {comps} × {size} bytes are {expected}"
        )));
    }
    let raw = read_exact_grown(r, bytes, &a.name)?;
    let values = raw.chunks_exact(size as usize).map(|c| value(&a.ty, c));
    match kept {
        Kept::Pos => out.pos = vectors(values),
        Kept::Vel => out.vel = Some(vectors(values)),
        Kept::Density => out.density = Some(values.map(|x| x as f32).collect()),
        Kept::Pressure => out.pressure = Some(values.map(|x| x as f32).collect()),
        Kept::Id => out.id = Some(values.map(|x| x as u32).collect()),
        Kept::Spacing => {
            out.spacing = values
                .map(|x| x as f32)
                .next()
                .filter(|s| super::spacing::plausible(*s))
        }
    }
    Ok(())
}

/// Vectors from a stream of values, three a vector.
fn vectors(values: impl ExactSizeIterator<Item = f64>) -> Vec<Vec3> {
    // The values are there already: the size is the file's, not a count's.
    let mut out = Vec::with_capacity(values.len() / 3);
    let mut c = [0f32; 3];
    for (k, v) in values.enumerate() {
        c[k % 3] = v as f32;
        if k % 3 == 2 {
            out.push(Vec3::from_array(c));
        }
    }
    out
}

/// The end of the file after the last block: white space, `</AppendedData>`, `</VTKFile>`.
fn check_tail(r: &mut impl BufRead) -> Result<(), VtuError> {
    let mut tail = Vec::new();
    r.take(4096).read_to_end(&mut tail)?;
    let text = String::from_utf8_lossy(&tail);
    let words: String = text.split_whitespace().collect();
    if words != "</AppendedData></VTKFile>" || !r.fill_buf()?.is_empty() {
        let shown: String = text.trim().chars().take(40).collect();
        return Err(VtuError::Trailing(format!(
            "{shown:?} where `</AppendedData></VTKFile>` should close the file"
        )));
    }
    Ok(())
}

/// Reads particles from a VTU stream (see the module documentation).
pub fn read_vtu_particles<R: BufRead>(mut r: R) -> Result<PlyParticles, VtuError> {
    let head = read_head(&mut r)?;
    let layout = parse_head(&head)?;
    drop(head);
    let mut out = PlyParticles {
        comments: layout.comments.clone(),
        ..PlyParticles::default()
    };
    read_blocks(&mut r, &layout, &mut out)?;
    check_tail(&mut r)?;
    if out.spacing.is_none() {
        out.spacing = super::spacing::from_comments(&out.comments);
    }
    Ok(out)
}

/// Reads a VTU particle file; errors name the file.
pub fn read_vtu_particles_file(path: &Path) -> Result<PlyParticles, VtuError> {
    super::read_named(path, read_vtu_particles, |error| VtuError::InFile {
        path: path.to_owned(),
        error: Box::new(error),
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_fixtures::{sample, scratch};
    use super::*;

    fn find(buf: &[u8], what: &[u8]) -> usize {
        buf.windows(what.len()).position(|w| w == what).unwrap()
    }

    /// `buf` with the first `from` replaced by `to`.
    fn replaced(buf: &[u8], from: &str, to: &str) -> Vec<u8> {
        let at = find(buf, from.as_bytes());
        [&buf[..at], to.as_bytes(), &buf[at + from.len()..]].concat()
    }

    fn written(n: usize, spacing: Option<f32>, comments: &[&str]) -> Vec<u8> {
        let (pos, vel, rho, p, id) = sample(n);
        let f = ParticleFields::new(&pos, &vel, &rho, &p, Some(&id)).unwrap();
        let f = match spacing {
            Some(s) => f.with_spacing(s),
            None => f,
        };
        let mut buf = Vec::new();
        write_vtu_particles(&mut buf, &f, comments).unwrap();
        buf
    }

    #[test]
    fn writes_and_reads_back_every_field() {
        for n in [0, 1, 5, 20_000] {
            let (pos, vel, rho, p, id) = sample(n);
            let buf = written(n, Some(0.0125), &["scene x", "frame\n3", "a -- b"]);
            let back = read_vtu_particles(&buf[..]).unwrap();
            assert_eq!(back.pos, pos, "n = {n}");
            assert_eq!(back.vel.unwrap(), vel);
            assert_eq!(back.density.unwrap(), rho);
            assert_eq!(back.pressure.unwrap(), p);
            assert_eq!(back.id.unwrap(), id);
            assert_eq!(back.spacing, Some(0.0125));
            assert_eq!(back.comments, ["scene x", "frame 3", "a - - b"]);
        }
        // No spacing written, none read; the comment of earlier versions still gives one.
        assert_eq!(
            read_vtu_particles(&written(3, None, &[])[..])
                .unwrap()
                .spacing,
            None
        );
        let noted = written(3, None, &["spacing 0.02 m"]);
        assert_eq!(read_vtu_particles(&noted[..]).unwrap().spacing, Some(0.02));
    }

    #[test]
    fn the_head_is_small_and_the_blocks_follow_it() {
        let buf = written(1000, Some(0.01), &["frame 1"]);
        let marker = b"<AppendedData encoding=\"raw\">\n   _";
        let points = find(&buf, marker) + marker.len();
        assert!(points < 2048, "head of {points} bytes");
        // 8-byte header, then the first point's x = 0 and the second's x = 0.5.
        assert_eq!(buf[points..points + 8], (12_000u64).to_le_bytes());
        assert_eq!(buf[points + 8 + 12..points + 8 + 16], 0.5f32.to_le_bytes());
        let end = b"\n  </AppendedData>\n</VTKFile>\n";
        assert!(buf.ends_with(end));
        // Points, velocity, density, pressure, id, connectivity, offsets, types, spacing.
        let body = (12 + 12 + 4 + 4 + 4 + 8 + 8 + 1) * 1000 + 4 + 9 * 8;
        assert_eq!(buf.len(), points + body + end.len());
    }

    /// A file as another tool writes it: UInt32 headers, Float64 points, UInt8 density, an
    /// array of our own kept nowhere, the blocks in another order than the arrays.
    #[test]
    fn other_types_and_uint32_headers_are_read() {
        let mut data = Vec::new();
        let mut block = |bytes: Vec<u8>| {
            let offset = data.len();
            data.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
            data.extend_from_slice(&bytes);
            offset
        };
        let dens = block(vec![7, 250]);
        let other = block(vec![1, 2, 3, 4, 5]);
        let pts = block(
            [1.5f64, -2.0, 3.25, 4.0, 5.0, 6.0]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect(),
        );
        let head = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\
             <UnstructuredGrid><Piece NumberOfPoints=\"2\" NumberOfCells=\"0\"><PointData>\
             <DataArray type=\"UInt8\" Name=\"density\" format=\"appended\" offset=\"{dens}\"/>\
             <DataArray type=\"UInt8\" Name=\"extra\" format=\"appended\" offset=\"{other}\"></DataArray>\
             </PointData><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{pts}\"/>\
             </Points></Piece></UnstructuredGrid><AppendedData encoding=\"raw\">_"
        );
        let file = [head.as_bytes(), &data, b"</AppendedData></VTKFile>"].concat();
        let back = read_vtu_particles(&file[..]).unwrap();
        assert_eq!(
            back.pos,
            [Vec3::new(1.5, -2.0, 3.25), Vec3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(back.density.unwrap(), [7.0, 250.0]);
        assert_eq!((back.vel, back.pressure, back.id), (None, None, None));
    }

    #[test]
    fn damaged_files_give_errors_naming_what_is_wrong() {
        let buf = written(50, None, &[]);
        let e = read_vtu_particles(&buf[..buf.len() / 2]).unwrap_err();
        assert!(matches!(e, VtuError::Truncated { .. }), "{e}");
        // A byte more in the appended data than the blocks give.
        let at = buf.len() - b"\n  </AppendedData>\n</VTKFile>\n".len();
        let longer = [&buf[..at], b"x", &buf[at..]].concat();
        let e = read_vtu_particles(&longer[..]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("after the last block: \"x\\n  </AppendedData>"),
            "{e}"
        );
        // NumberOfPoints larger than the blocks.
        let more = replaced(&buf, "NumberOfPoints=\"50\"", "NumberOfPoints=\"51\"");
        let e = read_vtu_particles(&more[..]).unwrap_err();
        assert!(
            e.to_string().contains("tuples of 3 × 4 bytes are 612"),
            "{e}"
        );
        let e = read_vtu_particles(
            &b"<?xml version=\"1.0\"?><VTKFile type=\"PolyData\"><AppendedData encoding=\"raw\">_"
                [..],
        )
        .unwrap_err();
        assert!(e.to_string().contains("only UnstructuredGrid"), "{e}");
        let e = read_vtu_particles(&b"# vtk DataFile Version 3.0\n"[..]).unwrap_err();
        assert!(
            e.to_string().contains("only raw appended data is read"),
            "{e}"
        );
        let inline = replaced(&buf, "format=\"appended\"", "format=\"binary\"");
        let e = read_vtu_particles(&inline[..]).unwrap_err();
        assert!(
            e.to_string()
                .contains("array `velocity`: not format=\"appended\""),
            "{e}"
        );
    }

    #[test]
    fn the_collection_lists_every_frame_with_its_time() {
        let frames = vec![
            (0.0, "particles_0000.vtu".to_owned()),
            (1.0 / 60.0, "a&b.vtu".to_owned()),
        ];
        let mut buf = Vec::new();
        write_pvd(&mut buf, &frames).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(
            text.contains(
                "<DataSet timestep=\"0.0\" group=\"\" part=\"0\" file=\"particles_0000.vtu\"/>"
            ),
            "{text}"
        );
        assert!(
            text.contains(
                "timestep=\"0.016666666666666666\" group=\"\" part=\"0\" file=\"a&amp;b.vtu\""
            ),
            "{text}"
        );
        assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
    }

    #[test]
    fn the_file_writers_are_atomic_and_errors_name_the_file() {
        let dir = scratch("vtu");
        let path = dir.join("frame.vtu");
        let (pos, vel, rho, p, _) = sample(10);
        let f = ParticleFields::new(&pos, &vel, &rho, &p, None).unwrap();
        write_vtu_particles_file(&path, &f, &[]).unwrap();
        write_pvd_file(&dir.join("particles.pvd"), &[(0.5, "frame.vtu".into())]).unwrap();
        assert_eq!(read_vtu_particles_file(&path).unwrap().pos, pos);
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            2,
            "no temporary left"
        );
        let e = read_vtu_particles_file(&dir.join("none.vtu")).unwrap_err();
        assert!(e.to_string().contains("none.vtu"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
