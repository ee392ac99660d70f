//! Resolves the `#import NAME` lines of the WGSL passes in `shaders/` (NAME is a file of
//! `shaders/shared/`, pasted in once per shader) and validates every result with naga, so that a
//! bad shader fails `cargo build` on a machine without a GPU. The resolved sources go to
//! `$OUT_DIR/shaders/`, where `src/shaders.rs` includes them from.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// The passes, in the order `src/shaders.rs` lists them.
const PASSES: [&str; 9] = [
    "hash",
    "scan",
    "scatter",
    "reorder",
    "ranges",
    "density",
    "forces",
    "integrate",
    "diagnostics",
];

/// The surface reconstruction's passes (`src/surface.rs`), in the order of `shaders::SURFACE`.
const SURFACE_PASSES: [&str; 5] = [
    "surface_bounds",
    "surface_mark",
    "surface_splat",
    "surface_cells",
    "surface_emit",
];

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
    println!("cargo:rerun-if-changed={}", dir.display());
    println!("cargo:rerun-if-changed={}", shared.display());
    for entry in fs::read_dir(&shared).unwrap() {
        println!("cargo:rerun-if-changed={}", entry.unwrap().path().display());
    }
    let mut failures = Vec::new();
    for pass in PASSES.into_iter().chain(SURFACE_PASSES) {
        let path = dir.join(format!("{pass}.wgsl"));
        println!("cargo:rerun-if-changed={}", path.display());
        let src = fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut text = String::new();
        if let Err(e) = resolve(&shared, &src, &mut HashSet::new(), &mut text) {
            failures.push(format!("{pass}.wgsl: {e}"));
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
        fs::write(out_dir.join(format!("{pass}.wgsl")), text).unwrap();
    }
    if !failures.is_empty() {
        panic!("invalid WGSL:\n{}", failures.join("\n"));
    }
}
