//! Raw XYZ particle files: the positions only, as little-endian f32 triplets `x y z` \[m\]
//! with no header, 12 bytes per particle. splashsurf reads these as they are (a sequence as
//! `frame_{}.xyz`).

use super::atomic::{atomic_write, WriteError};
use glam::Vec3;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// An XYZ file that cannot be read.
#[derive(Debug, Error)]
pub enum XyzError {
    /// Reading failed.
    #[error("{path}: read error: {error}", path = path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        error: io::Error,
    },
    /// The length is not a whole number of particles.
    #[error("{path}: {len} bytes is not a whole number of 12-byte particles (x y z as f32); truncated, or not a raw XYZ file?", path = path.display())]
    Length {
        /// The file.
        path: PathBuf,
        /// Its length in bytes.
        len: u64,
    },
}

/// Writes positions as little-endian f32 triplets.
pub fn write_xyz<W: Write>(w: &mut W, pos: &[Vec3]) -> io::Result<()> {
    let mut buf = Vec::with_capacity(12 * pos.len().min(1 << 16));
    for p in pos {
        for v in p.to_array() {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        if buf.len() >= 12 << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// Writes an XYZ file atomically (see [`atomic_write`]).
pub fn write_xyz_file(path: &Path, pos: &[Vec3]) -> Result<(), WriteError> {
    atomic_write(path, |w| write_xyz(w, pos))
}

/// Reads positions from raw XYZ bytes; `None` when the length is not a multiple of 12.
pub fn parse_xyz(bytes: &[u8]) -> Option<Vec<Vec3>> {
    if !bytes.len().is_multiple_of(12) {
        return None;
    }
    Some(
        bytes
            .chunks_exact(12)
            .map(|c| {
                let f = |k: usize| f32::from_le_bytes(c[k..k + 4].try_into().unwrap());
                Vec3::new(f(0), f(4), f(8))
            })
            .collect(),
    )
}

/// Reads an XYZ file. A regular file's length is checked before any byte is read, and no
/// more is read than that length (so that a file growing meanwhile is not followed); other
/// files (pipes) are read to their end.
pub fn read_xyz_file(path: &Path) -> Result<Vec<Vec3>, XyzError> {
    let io = |error| XyzError::Io {
        path: path.to_owned(),
        error,
    };
    let bad_length = |len| XyzError::Length {
        path: path.to_owned(),
        len,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    let limit = if meta.is_file() {
        if !meta.len().is_multiple_of(12) {
            return Err(bad_length(meta.len()));
        }
        meta.len()
    } else {
        u64::MAX
    };
    let mut bytes = Vec::new();
    file.take(limit).read_to_end(&mut bytes).map_err(io)?;
    parse_xyz(&bytes).ok_or_else(|| bad_length(bytes.len() as u64))
}

#[cfg(test)]
mod tests {
    use super::super::test_fixtures::scratch;
    use super::*;

    #[test]
    fn writes_little_endian_triplets_and_reads_them_back() {
        let pos: Vec<Vec3> = (0..70_000)
            .map(|i| Vec3::new(i as f32 * 0.25, -1e-7 * i as f32, f32::MAX / (i + 1) as f32))
            .collect();
        let mut buf = Vec::new();
        write_xyz(&mut buf, &pos).unwrap();
        assert_eq!(buf.len(), 12 * pos.len());
        assert_eq!(&buf[12..16], &0.25f32.to_le_bytes());
        assert_eq!(parse_xyz(&buf).unwrap(), pos);
        assert_eq!(parse_xyz(&buf[..13]), None);
        assert_eq!(parse_xyz(&[]).unwrap(), []);
    }

    #[test]
    fn the_file_writer_is_atomic_and_a_bad_length_is_named() {
        let dir = scratch("xyz");
        let path = dir.join("frame_0.xyz");
        let pos = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-4.0, 5.5, 0.0)];
        write_xyz_file(&path, &pos).unwrap();
        assert_eq!(read_xyz_file(&path).unwrap(), pos);
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no temporary left"
        );
        std::fs::write(dir.join("bad.xyz"), [0u8; 25]).unwrap();
        let e = read_xyz_file(&dir.join("bad.xyz")).unwrap_err();
        assert!(
            e.to_string().contains("bad.xyz") && e.to_string().contains("25 bytes"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
