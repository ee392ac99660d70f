//! GPU-free shader checks shared by the tests of sph-wgpu and sph-viewer (each includes this
//! file with `#[path]`, so it exists once): naga validation, and a Rust struct shared with WGSL
//! held to the shader's size and member offsets as naga lays them out.
#![allow(dead_code)]

/// Parses and validates a resolved WGSL source; panics with naga's report.
pub fn validated(name: &str, src: &str) -> naga::Module {
    let m = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}.wgsl: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&m)
    .unwrap_or_else(|e| panic!("{name}.wgsl: {}", e.emit_to_string(src)));
    m
}

/// (size, [(member, offset)]) of a WGSL struct.
pub fn wgsl_layout(m: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(m.to_ctx()).unwrap();
    let (handle, ty) = m
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct")
    };
    assert_eq!(layouter[handle].size, *span);
    (
        *span,
        members
            .iter()
            .map(|mb| (mb.name.clone().unwrap(), mb.offset))
            .collect(),
    )
}

/// Checks a Rust struct against the WGSL struct `wgsl` of `module` (from shader `shader`): same
/// size, each named Rust field at the offset of the WGSL member of the same name, and every
/// WGSL member but padding named.
pub fn check_layout(
    shader: &str,
    module: &naga::Module,
    wgsl: &str,
    rust_size: usize,
    rust: &[(&str, usize)],
) {
    let (size, members) = wgsl_layout(module, wgsl);
    assert_eq!(size as usize, rust_size, "{shader}: size of {wgsl}");
    for (name, off) in &members {
        if name.starts_with("_pad") {
            continue;
        }
        let r = rust
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{wgsl}.{name} has no Rust twin"));
        assert_eq!(r.1, *off as usize, "{shader}: offset of {wgsl}.{name}");
    }
    for (name, _) in rust {
        assert!(
            members.iter().any(|(m, _)| m == name),
            "Rust field {name} is not in {wgsl}"
        );
    }
}

/// `fields!(Type: a, b, c)`: the (name, offset) list of a Rust struct's fields.
macro_rules! fields {
    ($t:ty: $($f:ident),*) => { &[$((stringify!($f), std::mem::offset_of!($t, $f))),*] };
}
