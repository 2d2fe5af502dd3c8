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

/// The block of the turned-lattice tests: 100 x 100 x 20 mm at 5 mm, turned by `angle` degrees.
fn turned_block(angle: f64, extra: &str) -> Result<Scene, String> {
    let text = format!(
        "[block]\nsize_m = [0.1, 0.1, 0.02]\nspacing_m = 0.005\nlattice_angle_deg = {angle}\n\
         [material]\ndensity_kg_m3 = 2400.0\nbulk_modulus_pa = 14e9\nshear_modulus_pa = 12e9\n\
         [[boundary]]\nname = \"fixed x_min\"\nfaces = [\"x_min\"]\nlayers = 2\n\
         [numerics]\nend_time_s = 1e-5\n{extra}"
    );
    Scene::parse(&text, std::path::Path::new("turned.toml")).map_err(|e| format!("{e:#}"))
}

#[test]
fn a_turned_lattice_is_the_lattice_turned_and_cut_to_the_block() {
    let dx = 0.005;
    let scene = turned_block(30.0, "").unwrap_or_else(|e| panic!("{e}"));
    let body = scene.setup().body;
    let x = &body.position;
    let inside = |p: &[f64; 3]| (0..3).all(|a| p[a] >= 0.0 && p[a] < [0.1, 0.1, 0.02][a]);
    assert!(x.iter().all(inside), "a particle outside the block");
    // Every particle keeps the cell's volume and mass (V = m / rho, to its round-off): the density
    // under the nose is the material's.
    let cell = dx * dx * dx;
    assert!(body.mass.iter().all(|&m| m == 2400.0 * cell), "a mass differs from rho dx^3");
    assert!(body.volume.iter().all(|&v| (v - cell).abs() < 1e-15 * cell), "a volume differs from dx^3");
    // A lattice at the spacing, turned: no two particles nearer than dx (to round-off of the turn,
    // 1e-12 of dx), and an interior particle (two spacings off every lateral face) has its four
    // in-plane neighbours at dx along the turned axes, at 30 and 120 degrees (mod 180) from x.
    let interior = |p: &[f64; 3]| (0..2).all(|a| p[a] > 2.0 * dx && p[a] < 0.1 - 2.0 * dx);
    let mut checked = 0;
    for (i, p) in x.iter().enumerate() {
        let near: Vec<[f64; 3]> = x
            .iter()
            .enumerate()
            .filter(|&(j, q)| j != i && (q[2] - p[2]).abs() < 0.5 * dx)
            .map(|(_, q)| [q[0] - p[0], q[1] - p[1], (q[0] - p[0]).hypot(q[1] - p[1])])
            .filter(|d| d[2] < 1.2 * dx)
            .collect();
        assert!(near.iter().all(|d| d[2] > dx * (1.0 - 1e-12)), "particle {i}: a neighbour nearer than dx");
        if interior(p) {
            assert_eq!(near.len(), 4, "particle {i}: {near:?}");
            for d in &near {
                let angle = d[1].atan2(d[0]).to_degrees().rem_euclid(90.0);
                assert!((angle - 30.0).abs() < 1e-9 && (d[2] - dx).abs() < 1e-12 * dx, "{d:?}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} interior particles");
    // No holes: every cell's site has a particle within the turned lattice's covering radius, half
    // its diagonal.
    let l = &scene.lattice;
    for k in 0..l.len() {
        let site = l.position(l.cell(k));
        let nearest =
            x.iter().map(|q| (0..3).map(|a| (q[a] - site[a]).powi(2)).sum::<f64>().sqrt()).fold(f64::MAX, f64::min);
        assert!(nearest <= dx * (0.5f64.sqrt() + 1e-12), "a hole at {site:?}: nearest particle {nearest:e} m");
    }
    // The boundary sets are found by face: "layers = 2" fixes exactly the particles within two
    // spacings of x_min.
    let fixed: Vec<bool> = (0..x.len()).map(|i| body.constraints.iter().any(|c| c.particle as usize == i)).collect();
    for (p, f) in x.iter().zip(&fixed) {
        assert_eq!(*f, p[0] < 2.0 * dx, "{p:?}");
    }
}

#[test]
fn a_turned_lattice_refuses_a_field_drawn_on_the_cells_and_a_turn_past_a_right_angle() {
    let err = turned_block(120.0, "").expect_err("120 degrees accepted");
    assert!(err.contains("[block] lattice_angle_deg") && err.contains("[-90, 90]"), "{err}");
    let field = "[heterogeneity]\nfield = \"random\"\ndistribution = \"uniform\"\namplitude = 0.1\nseed = 1\n";
    let err = turned_block(45.0, field).expect_err("a random field on a turned lattice accepted");
    assert!(err.contains("[heterogeneity] field") && err.contains("homogeneous material only"), "{err}");
    let homogeneous = field.replace("\"random\"", "\"homogeneous\"");
    assert!(turned_block(45.0, &homogeneous).is_ok(), "{:?}", turned_block(45.0, &homogeneous).err());
}
