//! The WGSL sources of the passes, with their `#import`s resolved and validated by naga in
//! `build.rs`.

macro_rules! shader {
    ($name:literal) => {
        (
            $name,
            include_str!(concat!(env!("OUT_DIR"), "/shaders/", $name, ".wgsl")),
        )
    };
}

/// (name, resolved source) of every pass.
pub const ALL: [(&str, &str); 9] = [
    shader!("hash"),
    shader!("scan"),
    shader!("scatter"),
    shader!("reorder"),
    shader!("ranges"),
    shader!("density"),
    shader!("forces"),
    shader!("integrate"),
    shader!("diagnostics"),
];

/// (name, resolved source) of the surface reconstruction's passes (`crate::surface`).
pub const SURFACE: [(&str, &str); 5] = [
    shader!("surface_bounds"),
    shader!("surface_bricks"),
    shader!("surface_field"),
    shader!("surface_cells"),
    shader!("surface_emit"),
];

/// The resolved source of a pass.
pub fn source(name: &str) -> &'static str {
    ALL.iter()
        .chain(&SURFACE)
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .unwrap_or_else(|| panic!("no shader named {name}"))
}
