//! Resolves the `#import NAME` lines of the render shaders (NAME a file of `shaders/shared/`,
//! pasted in once per shader, the convention of sph-wgpu's build script) and validates each
//! result with naga, so that a bad shader fails `cargo build` without a GPU. The resolved
//! sources go to `$OUT_DIR/shaders/`, where `src/shaders.rs` includes them from.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// The render shaders, as `src/shaders.rs` lists them.
const SHADERS: [&str; 2] = ["render_particles", "render_box"];

fn resolve(
    shared: &Path,
    src: &str,
    seen: &mut HashSet<String>,
    out: &mut String,
) -> Result<(), String> {
    for line in src.lines() {
        if let Some(name) = line.trim().strip_prefix("#import ") {
            let name = name.trim();
            if !seen.insert(name.to_owned()) {
                continue;
            }
            let path = shared.join(format!("{name}.wgsl"));
            let text = fs::read_to_string(&path)
                .map_err(|e| format!("#import {name}: cannot read {}: {e}", path.display()))?;
            writeln!(out, "// ---- begin {name}.wgsl").unwrap();
            resolve(shared, &text, seen, out)?;
            writeln!(out, "// ---- end {name}.wgsl").unwrap();
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    Ok(())
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dir = manifest.join("../../shaders");
    let shared = dir.join("shared");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("shaders");
    fs::create_dir_all(&out_dir).unwrap();
    println!("cargo:rerun-if-changed={}", shared.display());
    for entry in fs::read_dir(&shared).unwrap() {
        println!("cargo:rerun-if-changed={}", entry.unwrap().path().display());
    }
    let mut failures = Vec::new();
    for name in SHADERS {
        let path = dir.join(format!("{name}.wgsl"));
        println!("cargo:rerun-if-changed={}", path.display());
        let src = fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut text = String::new();
        if let Err(e) = resolve(&shared, &src, &mut HashSet::new(), &mut text) {
            failures.push(format!("{name}.wgsl: {e}"));
            continue;
        }
        match naga::front::wgsl::parse_str(&text) {
            Err(e) => failures.push(e.emit_to_string_with_path(&text, &path.display().to_string())),
            Ok(module) => {
                let mut v = naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    naga::valid::Capabilities::default(),
                );
                if let Err(e) = v.validate(&module) {
                    failures.push(e.emit_to_string_with_path(&text, &path.display().to_string()));
                }
            }
        }
        fs::write(out_dir.join(format!("{name}.wgsl")), text).unwrap();
    }
    if !failures.is_empty() {
        panic!("invalid WGSL:\n{}", failures.join("\n"));
    }
}
