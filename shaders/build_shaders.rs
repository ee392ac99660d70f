// Shared by the build scripts of sph-wgpu and sph-viewer (`include!`d, so it is one copy):
// takes the WGSL files of `shaders/` that a crate asks for (by a test on the file name, so a new
// stage's shader needs no list), resolves their `#import NAME` lines (NAME is a file of
// `shaders/shared/`, pasted in once per shader) and validates every result with naga, so that a
// bad shader fails `cargo build` on a machine without a GPU. The resolved sources go to
// `$OUT_DIR/shaders/`, and `$OUT_DIR/shaders.rs` holds the table of them that each crate's
// `src/shaders.rs` includes.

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

/// The names (file stems) of the `*.wgsl` files directly in `dir` that `take` accepts, sorted.
fn shader_names(dir: &std::path::Path, take: &dyn Fn(&str) -> bool) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .filter_map(|p| Some(p.file_stem()?.to_str()?.to_owned()))
        .filter(|n| take(n))
        .collect();
    names.sort();
    names
}

/// The resolved text of `dir/NAME.wgsl`, or every resolve and naga failure as one message.
fn resolve_and_validate(dir: &std::path::Path, name: &str) -> Result<String, String> {
    let path = dir.join(format!("{name}.wgsl"));
    let src = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut text = String::new();
    resolve_imports(&dir.join("shared"), &src, &mut Default::default(), &mut text)
        .map_err(|e| format!("{name}.wgsl: {e}"))?;
    let shown = path.display().to_string();
    let module = naga::front::wgsl::parse_str(&text)
        .map_err(|e| e.emit_to_string_with_path(&text, &shown))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string_with_path(&text, &shown))?;
    Ok(text)
}

/// Resolves and validates every `shaders/NAME.wgsl` whose NAME `take` accepts, writes each to
/// `$OUT_DIR/shaders/NAME.wgsl` and the table `$OUT_DIR/shaders.rs`: `ALL`, every (name,
/// source) in name order, and for each (CONST, prefix) of `groups` a `CONST` of the names that
/// start with the prefix (an empty prefix takes the names no other group takes), and
/// `source(name)`. Panics with every failure at once.
fn build_shaders(take: &dyn Fn(&str) -> bool, groups: &[(&str, &str)]) {
    use std::fmt::Write as _;
    use std::path::PathBuf;
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dir = manifest.join("../../shaders");
    let shared = dir.join("shared");
    let out_root = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let out_dir = out_root.join("shaders");
    std::fs::create_dir_all(&out_dir).unwrap();
    // The folders too, so that a shader added or removed reruns the script.
    for watched in [dir.join("build_shaders.rs"), dir.clone(), shared.clone()] {
        println!("cargo:rerun-if-changed={}", watched.display());
    }
    for entry in std::fs::read_dir(&shared).unwrap() {
        println!("cargo:rerun-if-changed={}", entry.unwrap().path().display());
    }
    let names = shader_names(&dir, take);
    let mut failures = Vec::new();
    for name in &names {
        println!("cargo:rerun-if-changed={}", dir.join(format!("{name}.wgsl")).display());
        match resolve_and_validate(&dir, name) {
            Ok(text) => std::fs::write(out_dir.join(format!("{name}.wgsl")), text).unwrap(),
            Err(e) => failures.push(e),
        }
    }
    if !failures.is_empty() {
        panic!("invalid WGSL:\n{}", failures.join("\n"));
    }
    let entry = |n: &str| format!("    ({n:?}, include_str!(concat!(env!(\"OUT_DIR\"), \"/shaders/{n}.wgsl\"))),\n");
    let mut table = String::from("/// (name, resolved source) of every shader, in name order.\n");
    table.push_str("pub const ALL: &[(&str, &str)] = &[\n");
    names.iter().for_each(|n| table.push_str(&entry(n)));
    table.push_str("];\n");
    for (konst, prefix) in groups {
        let in_group = |n: &&String| {
            if prefix.is_empty() {
                !groups.iter().any(|(_, p)| !p.is_empty() && n.starts_with(p))
            } else {
                n.starts_with(prefix)
            }
        };
        let doc = if prefix.is_empty() {
            "no other group takes".to_owned()
        } else {
            format!("whose names start with `{prefix}`")
        };
        writeln!(table, "/// The shaders {doc}, in name order.").unwrap();
        writeln!(table, "pub const {konst}: &[(&str, &str)] = &[").unwrap();
        names.iter().filter(in_group).for_each(|n| table.push_str(&entry(n)));
        table.push_str("];\n");
    }
    table.push_str(
        "/// The resolved source of a shader, by its file name without `.wgsl`.\n\
         pub fn source(name: &str) -> &'static str {\n\
         \x20   ALL.iter()\n\
         \x20       .find(|(n, _)| *n == name)\n\
         \x20       .map(|(_, s)| *s)\n\
         \x20       .unwrap_or_else(|| panic!(\"no shader named {name}\"))\n\
         }\n",
    );
    std::fs::write(out_root.join("shaders.rs"), table).unwrap();
}
