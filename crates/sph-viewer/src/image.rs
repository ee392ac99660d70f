//! An RGBA8 picture as the offscreen renderer reads it back, its PNG encoding, and the `WxH`
//! picture sizes the command lines take.

use sph_core::io::{atomic_write, WriteError};
use std::path::Path;

/// An RGBA8 picture, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height * 4` bytes, sRGB, alpha 255.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The pixel at column `x`, row `y` (0 at the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Encodes the image as PNG into `w`.
    pub fn write_png<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&self.rgba)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }

    /// Writes the image as a PNG file atomically (a temporary file renamed onto `path`), so
    /// an interrupted run never leaves half a picture.
    pub fn save_png(&self, path: &Path) -> Result<(), WriteError> {
        atomic_write(path, |w| self.write_png(w))
    }
}

/// Parses a picture size `WxH` (as `--size` and `--png-size` take it), 1 to 16384 pixels a side.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WxH (e.g. 1280x720)"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=16384).contains(&n))
            .ok_or_else(|| format!("{v:?} is not a size of 1 to 16384 pixels"))
    };
    Ok((parse(w)?, parse(h)?))
}
