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

#[test]
fn the_difference_of_means_has_welchs_interval() {
    use heterosph::stats::effect;
    // [10, 11, 12] against [0, 1, 2]: difference 10, s^2 / n = 1/3 each, df = (2/3)^2 / (2 (1/3)^2 / 2)
    // = 4, t(0.975, 4) = 2.776445 (tables), half-width 2.776445 sqrt(2/3) = 2.266958.
    let e = effect(&[10.0, 11.0, 12.0], &[0.0, 1.0, 2.0]).unwrap();
    // 1e-5: the tabulated t quantile's 7 digits.
    assert!((e.difference - 10.0).abs() < 1e-12 && (e.ci95_lo - 7.733042).abs() < 1e-5, "{e:?}");
    assert!((e.ci95_hi - 12.266958).abs() < 1e-5 && e.significant(), "{e:?}");
    // [2, 4] against [0, 2]: difference 2, s^2 / n = 1 each, df 2, t(0.975, 2) = 4.302653: the
    // interval 2 -/+ 6.084870 holds zero.
    let e = effect(&[2.0, 4.0], &[0.0, 2.0]).unwrap();
    assert!((e.ci95_lo + 4.084870).abs() < 1e-5 && (e.ci95_hi - 8.084870).abs() < 1e-5, "{e:?}");
    assert!(!e.significant());
    // A group of one (the regular lattice's run) is exact: the interval is the other mean's,
    // t(0.975, 2) sqrt(1 / 3) around 11 - 5 for [10, 11, 12].
    let e = effect(&[10.0, 11.0, 12.0], &[5.0]).unwrap();
    assert!((e.ci95_hi - e.difference - 4.302653 * (1.0f64 / 3.0).sqrt()).abs() < 1e-5, "{e:?}");
    assert_eq!(effect(&[1.0], &[2.0]), None, "two groups of one have no interval");
}

#[test]
fn every_field_is_compared_with_the_null_group_as_well() {
    // The null's spread: 0.9-1.1. A random field far outside it, a depth projection inside it, and
    // the regular lattice's one run.
    let mut outcomes: Vec<Outcome> = [0.9, 1.0, 1.1, 0.95, 1.05].iter().map(|&v| outcome("null", v)).collect();
    outcomes.extend([2.0, 2.1, 1.9, 2.05, 1.95].iter().map(|&v| outcome("random", v)));
    outcomes.extend([0.92, 1.02, 1.08, 0.97, 1.01].iter().map(|&v| outcome("depth_projection", v)));
    outcomes.push(outcome("homogeneous", 1.0));
    let stats = aggregate(&outcomes);
    let get = |f: &str| stats.iter().find(|s| s.field == f).unwrap();
    let random = get("random");
    // Two fully separated groups of 5, as against the homogeneous baseline above: p = 0.012186.
    assert!((random.null_mann_whitney_p.unwrap() - 0.012186).abs() < 1e-5, "{random:?}");
    let effect = random.effect_vs_null.unwrap();
    assert!((effect.difference - 1.0).abs() < 1e-12 && effect.significant(), "{random:?}");
    let depth = get("depth_projection");
    assert!(!depth.effect_vs_null.unwrap().significant(), "{depth:?}");
    assert!(depth.null_mann_whitney_p.unwrap() > 0.5, "{depth:?}");
    // Against the regular lattice's one run: an interval (it is exact), no p-values.
    assert!(random.effect_vs_homogeneous.is_some() && random.mann_whitney_p.is_none(), "{random:?}");
    // The regular lattice against the null: inside its noise; the null is compared with nothing.
    assert!(!get("homogeneous").effect_vs_null.unwrap().significant());
    let null = get("null");
    assert!(null.effect_vs_null.is_none() && null.effect_vs_homogeneous.is_none() && null.null_ks_p.is_none());
}
