//! A column of water at rest (VALIDATION.md "Rest / hydrostatic column", issue 6): the default
//! consistent formulation settles and holds hydrostatic pressure (the classic one's heating is
//! pinned in `conservation_cpu.rs`).

use sph_core::{reference::CpuSolver, Formulation};
use sph_suite::validation::column::{self, Hydrostatics, HEIGHT};

#[test]
fn resting_column_holds_hydrostatic_pressure() {
    let scene = column::scene(Formulation::Consistent);
    let mut s = CpuSolver::new(&scene).unwrap();
    let g = 9.81f32;
    let settle = column::settle_time();
    let mut ke_peak = 0.0f64;
    while s.time() < settle {
        s.run(50);
        let d = s.diagnostics();
        d.check_guards(&scene.params, HEIGHT).unwrap();
        ke_peak = ke_peak.max(d.kinetic_energy);
    }
    let d = s.diagnostics();
    let m = Hydrostatics::measure(&s.snapshot(), &scene.params);
    println!(
        "after {:.2} s: KE {:.3e} (peak {:.3e}), v_max {:.4}, on wall {}; {m:?}",
        s.time(),
        d.kinetic_energy,
        ke_peak,
        d.v_max,
        d.on_wall
    );
    assert_eq!(d.outside_box, 0);
    assert!(
        d.kinetic_energy <= 0.01 * ke_peak,
        "KE {} > 1% of its peak {ke_peak}",
        d.kinetic_energy
    );
    let v_lim = 0.05 * (g * HEIGHT).sqrt();
    assert!(d.v_max <= v_lim, "v_max {} > {v_lim}", d.v_max);
    assert!(
        (m.surface / HEIGHT - 1.0).abs() <= 0.05,
        "surface at {}, started at {HEIGHT}",
        m.surface
    );
    assert!(
        (d.on_wall as f64) < 0.05 * s.len() as f64,
        "{} of {} particles sit on a wall",
        d.on_wall,
        s.len()
    );
    assert!(
        m.slope_error().abs() <= 0.05,
        "pressure slope {} vs ρ̄g {}",
        m.pressure_slope,
        m.rho_g
    );
    // Interior density within 1% of ρ0 (issue 6; VALIDATION.md allows g H / c² + 1%).
    assert!(
        m.interior_density_error <= 0.01,
        "interior density off by {}",
        m.interior_density_error
    );
}
