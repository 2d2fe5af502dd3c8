//! Ensemble statistics against hand-computed values.

use heterosph::stats::{Outcome, aggregate, ks_two_sample_p, quantile};
use std::collections::BTreeMap;

fn outcome(field: &str, v: f64) -> Outcome {
    // Each its own simulation.
    let run = format!("{field}-{v}");
    Outcome {
        field: field.into(),
        point: String::new(),
        ok: true,
        run,
        metrics: BTreeMap::from([("x".to_string(), v)]),
    }
}

#[test]
fn moments_interval_and_quantiles_match_hand_values() {
    let outcomes: Vec<Outcome> = (1..=10).map(|k| outcome("homogeneous", k as f64)).collect();
    let s = &aggregate(&outcomes)[0];
    assert_eq!((s.n, s.mean), (10, 5.5));
    // std of 1..10 is sqrt(55/6); t(0.975, 9) = 2.262157 (tables).
    assert!((s.std - (55.0f64 / 6.0).sqrt()).abs() < 1e-12);
    let half = 2.262157 * s.std / 10f64.sqrt();
    // 1e-6: the tabulated t quantile's 7 digits.
    assert!((s.ci95_lo - (5.5 - half)).abs() < 1e-5 && (s.ci95_hi - (5.5 + half)).abs() < 1e-5, "{s:?}");
    // Type-7 quantiles of 1..10: 1.45, 5.5, 9.55.
    assert!((s.p05 - 1.45).abs() < 1e-12 && (s.p50 - 5.5).abs() < 1e-12 && (s.p95 - 9.55).abs() < 1e-12);
    assert_eq!(quantile(&[2.0], 0.3), 2.0);
    assert_eq!((s.mann_whitney_p, s.ks_p), (None, None), "the baseline is not compared with itself");
}

#[test]
fn field_types_are_compared_with_the_homogeneous_baseline() {
    let mut outcomes: Vec<Outcome> = (0..5).map(|k| outcome("homogeneous", k as f64)).collect();
    outcomes.extend((10..15).map(|k| outcome("random", k as f64)));
    outcomes.extend((0..5).map(|k| outcome("depth_projection", k as f64)));
    let stats = aggregate(&outcomes);
    let get = |f: &str| stats.iter().find(|s| s.field == f).unwrap();
    // Two fully separated groups of 5: U = 25, mean 12.5, sd sqrt(25 * 11 / 12); with the continuity
    // correction z = 12 / 4.7871 = 2.5067 and the two-sided p = 0.012186 (normal tables).
    let random = get("random");
    assert!((random.mann_whitney_p.unwrap() - 0.012186).abs() < 1e-5, "{random:?}");
    assert!(random.ks_p.unwrap() < 0.05);
    // Identical samples: nothing to tell them apart.
    let depth = get("depth_projection");
    assert_eq!(depth.ks_p, Some(1.0));
    assert!(depth.mann_whitney_p.unwrap() > 0.9);
    assert_eq!(ks_two_sample_p(&[1.0, 1.0], &[1.0, 1.0]), 1.0);
}

#[test]
fn copies_of_one_simulation_are_one_sample() {
    // Five homogeneous replicates that share one run (`result_of`), beside five distinct random runs.
    let mut outcomes: Vec<Outcome> =
        (0..5).map(|_| Outcome { run: "homogeneous-run".into(), ..outcome("homogeneous", 3.0) }).collect();
    outcomes.extend((10..15).map(|k| outcome("random", k as f64)));
    let stats = aggregate(&outcomes);
    let get = |f: &str| stats.iter().find(|s| s.field == f).unwrap();
    let homogeneous = get("homogeneous");
    // One sample: its value, no spread and no interval (not n = 5 with std 0).
    assert_eq!((homogeneous.n, homogeneous.mean), (1, 3.0));
    assert!(homogeneous.std.is_nan() && homogeneous.ci95_lo.is_nan(), "{homogeneous:?}");
    // Against one sample no test can tell a difference: no p-values.
    let random = get("random");
    assert_eq!(random.n, 5);
    assert_eq!((random.mann_whitney_p, random.ks_p), (None, None), "{random:?}");
}
