//! GPU-free shader checks shared by the tests of sph-wgpu and sph-viewer (each includes this
//! file with `#[path]`, so it exists once): naga validation, and a Rust struct shared with WGSL
//! held to the shader's size and member offsets as naga lays them out; a Rust constant shared
//! with WGSL held to the value of the shader's `const`; a value encoded for WGSL (by encase)
//! held to the shader's member offsets.
#![allow(dead_code, unused_macros)]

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

/// The element type and stride of the runtime-sized array a global `name` of `module` is, or
/// `None` when the module declares no such global (an entry point's globals are only those it
/// declares; a shader that does not bind the array is not checked).
pub fn global_array(module: &naga::Module, name: &str) -> Option<(naga::TypeInner, u32)> {
    let (_, global) = module
        .global_variables
        .iter()
        .find(|(_, g)| g.name.as_deref() == Some(name))?;
    match &module.types[global.ty].inner {
        naga::TypeInner::Array { base, stride, .. } => {
            Some((module.types[*base].inner.clone(), *stride))
        }
        other => panic!("global {name} is not an array: {other:?}"),
    }
}

/// Checks that the global `name` of shader `shader`, where it declares one, is an array of
/// `vec4<f32>` whose stride is `bytes`, the Rust size of one element; returns whether the
/// shader declares it.
pub fn check_vec4_array(shader: &str, module: &naga::Module, name: &str, bytes: u64) -> bool {
    let Some((inner, stride)) = global_array(module, name) else {
        return false;
    };
    let vec4 = naga::TypeInner::Vector {
        size: naga::VectorSize::Quad,
        scalar: naga::Scalar::F32,
    };
    assert_eq!(inner, vec4, "{shader}.wgsl: element of {name}");
    assert_eq!(stride as u64, bytes, "{shader}.wgsl: stride of {name}");
    true
}

/// The literal a WGSL `const NAME` evaluates to; panics naming the shader when there is no
/// such constant or its initializer is not a literal (naga folds `256u`, `0x100u` and constant
/// expressions such as `2u * 128u` into one).
pub fn constant_literal(shader: &str, module: &naga::Module, name: &str) -> naga::Literal {
    let (_, constant) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("{shader}.wgsl: no const {name}"));
    match module.global_expressions[constant.init] {
        naga::Expression::Literal(literal) => literal,
        ref other => panic!("{shader}.wgsl: const {name} is not a literal: {other:?}"),
    }
}

/// Checks that the WGSL `const NAME: u32` of `module` (from shader `shader`) equals `value`, the
/// Rust constant it is the twin of.
pub fn check_u32_constant(shader: &str, module: &naga::Module, name: &str, value: u32) {
    match constant_literal(shader, module, name) {
        naga::Literal::U32(wgsl) => assert_eq!(
            wgsl, value,
            "{shader}.wgsl: const {name} is {wgsl}, its Rust twin is {value}"
        ),
        other => panic!("{shader}.wgsl: const {name} is not a u32: {other:?}"),
    }
}

/// Checks that the WGSL `const NAME: f32` of `module` (from shader `shader`) has the bits of
/// `value`, the Rust constant it is the twin of.
pub fn check_f32_constant(shader: &str, module: &naga::Module, name: &str, value: f32) {
    match constant_literal(shader, module, name) {
        naga::Literal::F32(wgsl) => assert_eq!(
            wgsl.to_bits(),
            value.to_bits(),
            "{shader}.wgsl: const {name} is {wgsl:e}, its Rust twin is {value:e}"
        ),
        other => panic!("{shader}.wgsl: const {name} is not an f32: {other:?}"),
    }
}

/// Checks the bytes a Rust value encodes to (e.g. by encase) against the WGSL struct `wgsl` of
/// `module`: as many bytes as the struct's size, and at each WGSL member's offset the bytes of
/// the Rust field of the same name (`fields`, from [`encoded!`]); every member but padding
/// named. Build the value with [`distinct!`], so that no two fields hold the same bytes.
pub fn check_encoded(
    shader: &str,
    module: &naga::Module,
    wgsl: &str,
    bytes: &[u8],
    fields: &[(&str, Vec<u8>)],
) {
    let (size, members) = wgsl_layout(module, wgsl);
    assert_eq!(bytes.len(), size as usize, "{shader}: size of {wgsl}");
    for (name, off) in &members {
        if name.starts_with("_pad") {
            continue;
        }
        let (_, field) = fields
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{wgsl}.{name} has no Rust twin"));
        let at = &bytes[*off as usize..*off as usize + field.len()];
        assert_eq!(at, &field[..], "{shader}: {wgsl}.{name} at offset {off}");
    }
    for (name, _) in fields {
        assert!(
            members.iter().any(|(m, _)| m == name),
            "Rust field {name} is not in {wgsl}"
        );
    }
}

/// A value no other field of a [`distinct!`] struct holds (a counter's next values).
pub trait Distinct {
    fn distinct(counter: &mut u32) -> Self;
}

impl Distinct for u32 {
    fn distinct(counter: &mut u32) -> Self {
        *counter += 1;
        *counter
    }
}

impl Distinct for f32 {
    fn distinct(counter: &mut u32) -> Self {
        u32::distinct(counter) as f32
    }
}

impl Distinct for glam::Vec3 {
    fn distinct(counter: &mut u32) -> Self {
        glam::Vec3::new(
            f32::distinct(counter),
            f32::distinct(counter),
            f32::distinct(counter),
        )
    }
}

impl Distinct for glam::UVec3 {
    fn distinct(counter: &mut u32) -> Self {
        glam::UVec3::new(
            u32::distinct(counter),
            u32::distinct(counter),
            u32::distinct(counter),
        )
    }
}

/// `distinct!(Type { a, b, c })`: a `Type` whose fields all hold different values (every field
/// must be listed, so a field added on the Rust side fails to compile the test).
macro_rules! distinct {
    ($t:ident { $($f:ident),* $(,)? }) => {{
        let mut counter = 0u32;
        $t { $($f: layout_check::Distinct::distinct(&mut counter)),* }
    }};
}

/// `encoded!(value: a, b, c)`: the (name, bytes) of fields of a value, for [`check_encoded`].
macro_rules! encoded {
    ($v:expr => $($f:ident),* $(,)?) => {
        &[$((stringify!($f), bytemuck::bytes_of(&$v.$f).to_vec())),*]
    };
}

/// `fields!(Type: a, b, c)`: the (name, offset) list of a Rust struct's fields.
macro_rules! fields {
    ($t:ty: $($f:ident),*) => { &[$((stringify!($f), std::mem::offset_of!($t, $f))),*] };
}
