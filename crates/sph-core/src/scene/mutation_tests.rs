//! The built-in scenes' TOML, mutated (bit flips, truncations, number edits, huge values,
//! lines dropped or doubled): reading and building every mutant gives an error or a valid
//! scene, never a panic, and never a long build (counts are estimated and refused first).
//! Seeded and bounded in time; `SPH_SCENE_MUTANTS=N` runs N mutants per scene instead.

use super::*;
use std::time::{Duration, Instant};

/// SplitMix64: a seeded stream, so that a failing mutant is found again.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const NUMBERS: [&str; 12] = [
    "0",
    "-1",
    "1e-38",
    "3.4e38",
    "1e300",
    "-0.0",
    "nan",
    "inf",
    "4294967295",
    "18446744073709551615",
    "1e-7",
    "[1, 2, 3, 4]",
];

/// One mutation of `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut bytes = text.as_bytes().to_vec();
    if bytes.is_empty() {
        return String::new();
    }
    match rng.below(5) {
        0 => {
            let i = rng.below(bytes.len());
            bytes[i] ^= 1 << rng.below(8);
        }
        1 => bytes.truncate(rng.below(bytes.len())),
        2 | 3 => {
            // Replace one number with an extreme one.
            let starts: Vec<usize> = (1..bytes.len())
                .filter(|&i| {
                    bytes[i].is_ascii_digit()
                        && !bytes[i - 1].is_ascii_alphanumeric()
                        && bytes[i - 1] != b'.'
                })
                .collect();
            if let Some(&i) = starts.get(rng.below(starts.len())) {
                let end = (i..bytes.len())
                    .find(|&j| !(bytes[j].is_ascii_digit() || b".eE-".contains(&bytes[j])))
                    .unwrap_or(bytes.len());
                let n = NUMBERS[rng.below(NUMBERS.len())];
                bytes.splice(i..end, n.bytes());
            }
        }
        _ => {
            let lines: Vec<&str> = text.lines().collect();
            let k = rng.below(lines.len());
            let mut out: Vec<&str> = lines.clone();
            if rng.below(2) == 0 {
                out.remove(k);
            } else {
                out.insert(k, lines[k]);
            }
            return out.join("\n");
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Reads and builds one mutant; a valid one is checked as the solvers check it.
fn try_mutant(text: &str) {
    let Ok(mut scene) = Scene::from_toml(text, Path::new("mutant.toml")) else {
        return;
    };
    // A limit this test can build within its time; the refusal is what is tested.
    scene.params.max_particles = scene.params.max_particles.min(200_000);
    let _ = scene.warnings();
    if let Ok(particles) = scene.particles() {
        // The particles' own speeds may still make dt too small: an error, as a solver gives.
        if let Ok(derived) = scene.params.derive_for(&particles) {
            assert!(derived.dt >= crate::params::MIN_DT && derived.mass.is_finite());
        }
        let _ = scene.to_toml();
    }
}

#[test]
fn mutated_builtin_scenes_give_an_error_or_a_valid_scene() {
    let per_scene: usize = std::env::var("SPH_SCENE_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let budget = Duration::from_secs(if per_scene > 1000 { u64::MAX / 4 } else { 20 });
    let start = Instant::now();
    let mut rng = Rng(12);
    let mut tried = 0;
    'scenes: for name in BUILTIN_NAMES {
        let base = Scene::builtin_toml(name).unwrap();
        for _ in 0..per_scene {
            let mut text = mutate(base, &mut rng);
            if rng.below(3) == 0 {
                text = mutate(&text, &mut rng);
            }
            let t = Instant::now();
            let ok = std::panic::catch_unwind(|| try_mutant(&text));
            assert!(ok.is_ok(), "mutant of {name} panicked:\n{text}");
            assert!(
                t.elapsed() < Duration::from_secs(3),
                "mutant of {name} took {:?}:\n{text}",
                t.elapsed()
            );
            tried += 1;
            if start.elapsed() > budget {
                break 'scenes;
            }
        }
    }
    assert!(tried >= 400, "only {tried} mutants in the time");
}
