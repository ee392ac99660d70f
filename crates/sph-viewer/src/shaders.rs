//! The WGSL sources of the renderer, with their `#import`s resolved and validated by naga in
//! `build.rs`.

macro_rules! shader {
    ($name:literal) => {
        (
            $name,
            include_str!(concat!(env!("OUT_DIR"), "/shaders/", $name, ".wgsl")),
        )
    };
}

/// (name, resolved source) of every render shader.
pub const ALL: [(&str, &str); 3] = [
    shader!("render_particles"),
    shader!("render_box"),
    shader!("render_surface"),
];

/// The resolved source of a render shader.
pub fn source(name: &str) -> &'static str {
    ALL.iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .unwrap_or_else(|| panic!("no shader named {name}"))
}
