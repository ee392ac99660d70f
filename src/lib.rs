//! # sph-suite
//!
//! The cross-crate test suite (`tests/`) and benchmarks (`benches/`) of the workspace, and the
//! physics yardsticks they share: the experimental dam-break data of Martin & Moyce (1952) and
//! Koshizuka & Oka (1996), the acceptance criterion of the surge front (measured by
//! `sph_core::measures`, as `sph run` measures its frames), and the hydrostatic pressure fit.
//! They work on plain particle arrays, so the CPU reference and the GPU solver are judged by
//! the same code.

pub mod validation;
