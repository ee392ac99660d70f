//! The spacing estimate on a splashing frame (issue 16): frame 30 (t = 0.5 s) of the default
//! dam break, its 4800 particles thrown against the far wall and back, where the median
//! nearest-neighbour distance reads 4.19 mm for the true 5 mm.
//!
//! `data/dam_break_frame_0030.xyz` holds that frame's positions as `sph run --frames 30
//! --format xyz --backend cpu` writes them (spacing 5 mm, h 10 mm, consistent formulation);
//! regenerate it with that command and copy `output/dam_break/particles_0030.xyz`.

use sph_core::io::read_xyz_file;
use sph_core::io::spacing::{estimate, DENSITY_METHOD};
use sph_core::measures::estimate_spacing;
use std::path::Path;

const SPACING: f32 = 0.005;

#[test]
fn the_spacing_of_a_splashing_frame_is_estimated_within_2_percent() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/dam_break_frame_0030.xyz");
    let pos = read_xyz_file(&path).unwrap();
    assert_eq!(pos.len(), 4800);
    // The frame splashes: the nearest distances are far from the lattice's.
    let nearest = estimate_spacing(&pos).unwrap();
    assert!(
        nearest < 0.88 * SPACING,
        "median nearest distance {nearest}"
    );
    let e = estimate(&pos).unwrap();
    assert_eq!(e.method, DENSITY_METHOD);
    assert!(
        (e.spacing / SPACING - 1.0).abs() < 0.02,
        "estimated {} m for {SPACING} m",
        e.spacing
    );
}
