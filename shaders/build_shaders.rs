// Shared by the build scripts of sph-wgpu and sph-viewer (`include!`d, so it is one copy):
// resolves the `#import NAME` lines of WGSL files in `shaders/` (NAME is a file of
// `shaders/shared/`, pasted in once per shader) and validates every result with naga, so
// that a bad shader fails `cargo build` on a machine without a GPU. The resolved sources go to
// `$OUT_DIR/shaders/`, where each crate's `src/shaders.rs` includes them from.

fn resolve_imports(
    shared: &std::path::Path,
    src: &str,
    seen: &mut std::collections::HashSet<String>,
    out: &mut String,
) -> Result<(), String> {
    use std::fmt::Write as _;
    for line in src.lines() {
        if let Some(name) = line.trim().strip_prefix("#import ") {
            let name = name.trim();
            if !seen.insert(name.to_owned()) {
                continue;
            }
            let path = shared.join(format!("{name}.wgsl"));
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("#import {name}: cannot read {}: {e}", path.display()))?;
            writeln!(out, "// ---- begin {name}.wgsl").unwrap();
            resolve_imports(shared, &text, seen, out)?;
            writeln!(out, "// ---- end {name}.wgsl").unwrap();
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    Ok(())
}

/// Resolves and validates `shaders/NAME.wgsl` for every name, writing `$OUT_DIR/shaders/NAME.wgsl`;
/// panics with every failure at once.
fn build_shaders(names: &[&str]) {
    use std::path::PathBuf;
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dir = manifest.join("../../shaders");
    let shared = dir.join("shared");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("shaders");
    std::fs::create_dir_all(&out_dir).unwrap();
    println!("cargo:rerun-if-changed={}", dir.join("build_shaders.rs").display());
    println!("cargo:rerun-if-changed={}", shared.display());
    for entry in std::fs::read_dir(&shared).unwrap() {
        println!("cargo:rerun-if-changed={}", entry.unwrap().path().display());
    }
    let mut failures = Vec::new();
    for name in names {
        let path = dir.join(format!("{name}.wgsl"));
        println!("cargo:rerun-if-changed={}", path.display());
        let src = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut text = String::new();
        if let Err(e) = resolve_imports(&shared, &src, &mut Default::default(), &mut text) {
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
        std::fs::write(out_dir.join(format!("{name}.wgsl")), text).unwrap();
    }
    if !failures.is_empty() {
        panic!("invalid WGSL:\n{}", failures.join("\n"));
    }
}
