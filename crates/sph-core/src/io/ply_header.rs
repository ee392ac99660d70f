//! The header of a PLY file: its format, its elements with their properties and types, and
//! its comments, read line by line with errors that name the line.

use super::ply::PlyError;
use std::collections::HashSet;
use std::io::{BufRead, Read};

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scalar {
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

    pub(super) fn size(self) -> usize {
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
    pub(super) fn decode(self, b: &[u8]) -> f64 {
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
    pub(super) fn parse_token(self, t: &str) -> Result<f64, String> {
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
pub(super) enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
pub(super) struct Property {
    pub(super) name: String,
    pub(super) kind: PropKind,
}

#[derive(Clone, Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) props: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    Ascii,
    BinaryLe,
}

pub(super) struct Header {
    pub(super) format: Format,
    pub(super) elements: Vec<Element>,
    pub(super) comments: Vec<String>,
}

/// Header lines are cut at this length: a longer one means binary data, not a header.
const LINE_MAX: u64 = 4096;

/// The header's lines, counted from 1.
struct HeaderLines<'r, R> {
    r: &'r mut R,
    line: usize,
}

impl<R: BufRead> HeaderLines<'_, R> {
    /// The next line without its line break; `None` at the end of the file.
    fn next(&mut self) -> Result<Option<String>, PlyError> {
        let mut buf = Vec::new();
        if (&mut *self.r).take(LINE_MAX).read_until(b'\n', &mut buf)? == 0 {
            return Ok(None);
        }
        self.line += 1;
        if buf.last() != Some(&b'\n') && buf.len() as u64 >= LINE_MAX {
            return Err(self.bad("line longer than 4096 bytes".into()));
        }
        let s = String::from_utf8(buf).map_err(|_| self.bad("not UTF-8 text".into()))?;
        Ok(Some(s.trim_end_matches(['\n', '\r']).to_owned()))
    }

    fn bad(&self, message: String) -> PlyError {
        PlyError::Header {
            line: self.line,
            message,
        }
    }

    /// Reads the first line, which must be `ply`.
    fn magic(&mut self) -> Result<(), PlyError> {
        let first = self.next().map_err(|e| match e {
            PlyError::Header { .. } => PlyError::NotPly {
                found: "(binary data)".into(),
            },
            e => e,
        })?;
        match first.as_deref() {
            Some(l) if l.trim() == "ply" => Ok(()),
            other => Err(PlyError::NotPly {
                found: other.unwrap_or("").chars().take(40).collect(),
            }),
        }
    }
}

/// A header as far as it is read. The names seen are kept in sets, so that a header of many
/// elements or properties is read in time proportional to its length.
#[derive(Default)]
struct Partial {
    format: Option<Format>,
    elements: Vec<Element>,
    comments: Vec<String>,
    element_names: HashSet<String>,
    /// The property names of the last element.
    property_names: HashSet<String>,
}

impl Partial {
    /// Takes header line number `line`; true at `end_header`.
    fn take(&mut self, text: &str, line: usize) -> Result<bool, PlyError> {
        let bad = |message: String| PlyError::Header { line, message };
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            [] | ["obj_info", ..] => {}
            ["comment", ..] => self
                .comments
                .push(text.trim_start()["comment".len()..].trim().to_owned()),
            ["format", f, version] => self.format(f, version, line)?,
            ["format", ..] => {
                return Err(bad(format!(
                    "expected `format <ascii|binary_little_endian> 1.0`, found `{text}`"
                )))
            }
            ["element", name, count] => self.element(name, count, line)?,
            ["element", ..] => {
                return Err(bad(format!(
                    "expected `element <name> <count>`, found `{text}`"
                )))
            }
            ["property", rest @ ..] => self.property(rest, text, line)?,
            ["end_header"] => return Ok(true),
            _ => return Err(bad(format!("unexpected header line `{text}`"))),
        }
        Ok(false)
    }

    fn format(&mut self, f: &str, version: &str, line: usize) -> Result<(), PlyError> {
        let bad = |message: String| PlyError::Header { line, message };
        if self.format.is_some() {
            return Err(bad("a second `format` line".into()));
        }
        if version != "1.0" {
            return Err(bad(format!("PLY version `{version}` (expected 1.0)")));
        }
        self.format = Some(match f {
            "ascii" => Format::Ascii,
            "binary_little_endian" => Format::BinaryLe,
            other => return Err(PlyError::UnsupportedFormat(other.into())),
        });
        Ok(())
    }

    fn element(&mut self, name: &str, count: &str, line: usize) -> Result<(), PlyError> {
        let bad = |message: String| PlyError::Header { line, message };
        let count: u64 = count.parse().map_err(|_| {
            bad(format!(
                "element `{name}`: count `{count}` is not a non-negative integer"
            ))
        })?;
        if !self.element_names.insert(name.into()) {
            return Err(bad(format!("a second element named `{name}`")));
        }
        self.property_names.clear();
        self.elements.push(Element {
            name: name.into(),
            count,
            props: Vec::new(),
        });
        Ok(())
    }

    /// A `property` line, `rest` its words after `property`.
    fn property(&mut self, rest: &[&str], text: &str, line: usize) -> Result<(), PlyError> {
        let bad = |message: String| PlyError::Header { line, message };
        let Some(el) = self.elements.last_mut() else {
            return Err(bad("a property before any `element` line".into()));
        };
        let property = parse_property(rest, text, line)?;
        if !self.property_names.insert(property.name.clone()) {
            return Err(bad(format!(
                "element `{}` has a second property `{}`",
                el.name, property.name
            )));
        }
        el.props.push(property);
        Ok(())
    }
}

/// `<type> <name>` or `list <count type> <item type> <name>`.
fn parse_property(rest: &[&str], text: &str, line: usize) -> Result<Property, PlyError> {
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
                return Err(PlyError::Header {
                    line,
                    message: format!("list `{name}`: the count type must be an integer type"),
                });
            }
            let item = ty(item)?;
            (PropKind::List { count, item }, *name)
        }
        [t, name] if *t != "list" => (PropKind::Scalar(ty(t)?), *name),
        _ => {
            return Err(PlyError::Header {
                line,
                message: format!(
                    "expected `property <type> <name>` or `property list <count type> <item type> <name>`, found `{text}`"
                ),
            })
        }
    };
    Ok(Property {
        name: name.into(),
        kind,
    })
}

/// Reads the header, up to and with `end_header`.
pub(super) fn read_header<R: BufRead>(r: &mut R) -> Result<Header, PlyError> {
    let mut lines = HeaderLines { r, line: 0 };
    lines.magic()?;
    let mut header = Partial::default();
    loop {
        let Some(text) = lines.next()? else {
            return Err(PlyError::Header {
                line: lines.line + 1,
                message: "the file ends before `end_header`".into(),
            });
        };
        if header.take(&text, lines.line)? {
            break;
        }
    }
    let format = header.format.ok_or(PlyError::Header {
        line: lines.line,
        message: "no `format` line before `end_header`".into(),
    })?;
    Ok(Header {
        format,
        elements: header.elements,
        comments: header.comments,
    })
}
