//! Sequences of frames for `sph mesh`: a `{}` in a file name stands for a frame number, as in
//! `particles_{}.ply` or splashsurf's `frame_{}.xyz`.

use super::files::folder_of;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// The `{}` that names a sequence of frames, as in splashsurf's `frame_{}.xyz`.
pub const FRAME: &str = "{}";

/// The files a pattern with one `{}` in its file name matches, the `{}` standing for a
/// number: (the number as written, the file), in frame order.
pub fn frames_matching(pattern: &Path) -> Result<Vec<(String, PathBuf)>> {
    let name = pattern
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| n.matches(FRAME).count() == 1)
        .with_context(|| {
            format!(
                "{}: a sequence needs one `{FRAME}` in the file name (as in particles_{FRAME}.ply)",
                pattern.display()
            )
        })?;
    let (prefix, suffix) = name.split_once(FRAME).expect("one `{}`");
    let dir = folder_of(pattern);
    if dir.to_string_lossy().contains(FRAME) {
        bail!(
            "{}: `{FRAME}` may stand only in the file name, not in a folder",
            pattern.display()
        );
    }
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    let mut frames = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let file = entry.file_name();
        let Some(file) = file.to_str() else { continue };
        let number = file
            .strip_prefix(prefix)
            .and_then(|rest| rest.strip_suffix(suffix))
            .filter(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if let Some(number) = number {
            frames.push((number.to_owned(), dir.join(file)));
        }
    }
    if frames.is_empty() {
        bail!(
            "no file in {} matches {name} (`{FRAME}` standing for a frame number)",
            dir.display()
        );
    }
    // By value, then as written: 9 before 10, and 007 beside 7 in a fixed order.
    frames.sort_by(|a, b| {
        let value = |n: &str| n.trim_start_matches('0').len();
        (value(&a.0), a.0.trim_start_matches('0'), &a.0).cmp(&(
            value(&b.0),
            b.0.trim_start_matches('0'),
            &b.0,
        ))
    });
    Ok(frames)
}

/// The output name of one frame: every `{}` of the pattern replaced by its number.
pub fn frame_output(pattern: &Path, number: &str) -> PathBuf {
    PathBuf::from(pattern.to_string_lossy().replace(FRAME, number))
}
