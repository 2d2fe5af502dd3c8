//! Scene files: every shipped scene validates, and every bad fixture fails with the message it
//! carries in its first line (`# expect: ...`), naming the file and the key.

use crate::support::repo_path;
use heterosph::scene::Scene;

#[test]
fn shipped_scenes_validate() {
    let dir = repo_path("campaigns/scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            count += 1;
        }
    }
    assert!(count > 0, "no scenes in {}", dir.display());
}

#[test]
fn bad_scene_files_give_their_expected_message() {
    let dir = repo_path("tests/fixtures/bad");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{}: first line must be '# expect: <message>'", path.display()));
        let message = match Scene::load(&path) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(message.contains(expected), "{}:\n  got:      {message}\n  expected: {expected}", path.display());
        assert!(message.starts_with(&path.display().to_string()), "the message must name the file: {message}");
        checked += 1;
    }
    assert!(checked >= 8, "only {checked} fixtures");
}

#[test]
fn a_jittered_packing_moves_each_particle_within_its_reach_and_is_the_seeds_alone() {
    let scene = |block_keys: &str| {
        let text = format!(
            "[block]\nsize_m = [0.1, 0.05, 0.05]\nspacing_m = 0.005\n{block_keys}\n\
             [material]\ndensity_kg_m3 = 2400.0\nbulk_modulus_pa = 14e9\nshear_modulus_pa = 12e9\n\
             [numerics]\nend_time_s = 1e-5\n"
        );
        Scene::parse(&text, std::path::Path::new("jitter.toml")).unwrap_or_else(|e| panic!("{e}")).setup().body
    };
    let sites = scene("");
    let jittered = scene("jitter_spacings = 0.2\njitter_seed = 11");
    assert_eq!(jittered.position, scene("jitter_spacings = 0.2\njitter_seed = 11").position, "same seed, same packing");
    assert_ne!(jittered.position, scene("jitter_spacings = 0.2\njitter_seed = 12").position);
    let reach = 0.2 * 0.005;
    let moves: Vec<f64> =
        jittered.position.iter().zip(&sites.position).flat_map(|(x, s)| (0..3).map(move |a| x[a] - s[a])).collect();
    assert!(moves.iter().all(|d| d.abs() <= reach), "a particle moved beyond its reach");
    // 6,000 uniform draws on [-reach, reach] (2,000 particles): the largest lies within 1 % of the
    // reach (it would miss with probability 0.99^6000 ~ e^-60), and the mean's standard deviation is
    // reach / sqrt(3 * 6000) = reach / 134, so five of them is 0.037 reach.
    let largest = moves.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    assert!(largest > 0.99 * reach, "largest move {largest:e} of {reach:e}");
    let mean = moves.iter().sum::<f64>() / moves.len() as f64;
    assert!(mean.abs() < 0.037 * reach, "mean move {mean:e}");
    // The cells stay the lattice's: the same volumes and masses.
    assert_eq!((jittered.volume, jittered.mass), (sites.volume, sites.mass));
}
