//! Shared test scaffolding: scenes from text, seeded random weights.

use heterosph::scene::Scene;
use heterosph::solver::Setup;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

pub fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

pub fn scene(text: &str) -> Scene {
    Scene::parse(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's concrete (Hušek et al. 2018, Tab. 1).
pub const PAPER_CONCRETE: &str = "
[material]
density_kg_m3 = 2207.0
bulk_modulus_pa = 14.15e9
shear_modulus_pa = 12.92e9
";

/// Gives every particle a random mass factor in [1 - a, 1 + a] at constant density (V = m / rho).
pub fn randomise_weights(setup: &mut Setup, amplitude: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let density = setup.material.elastic().density;
    for (m, v) in setup.body.mass.iter_mut().zip(setup.body.volume.iter_mut()) {
        *m *= 1.0 + amplitude * (2.0 * rng.random::<f64>() - 1.0);
        *v = *m / density;
    }
}

pub fn random_velocities(setup: &mut Setup, scale: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for v in setup.body.velocity.iter_mut() {
        *v = [0, 1, 2].map(|_| scale * (2.0 * rng.random::<f64>() - 1.0));
    }
}
