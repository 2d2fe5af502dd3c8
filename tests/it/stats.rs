//! Ensemble statistics: groups, the paired comparison with the null, the family's adjustment, the
//! verdicts and the claims, against scipy's numbers (scipy 1.17.1; the call beside each value). The
//! functions themselves are checked against scipy in `stats_reference`.

use heterosph::stats::analysis::{Against, Analysis, Claim, Expect};
use heterosph::stats::claims::ClaimVerdict;
use heterosph::stats::compare::{Design, Verdict};
use heterosph::stats::{MetricStats, Outcome, Statistics, aggregate, quantile};
use std::collections::BTreeMap;

/// A run of `field` on packing `packing` (none: the regular lattice), its own simulation.
fn run(field: &str, packing: Option<i64>, metrics: &[(&str, f64)]) -> Outcome {
    Outcome {
        field: field.into(),
        point: String::new(),
        ok: true,
        run: format!("{field}-{packing:?}-{metrics:?}"),
        packing,
        metrics: metrics.iter().map(|(k, v)| (k.to_string(), *v)).collect::<BTreeMap<_, _>>(),
    }
}

fn outcome(field: &str, v: f64) -> Outcome {
    run(field, None, &[("x", v)])
}

fn analysis(metrics: &[&str], margins: &[(&str, f64)], claims: Vec<Claim>) -> Analysis {
    Analysis {
        metrics: metrics.iter().map(|m| m.to_string()).collect(),
        margins: margins.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        claims,
        ..Analysis::default()
    }
}

fn get<'a>(s: &'a Statistics, field: &str, metric: &str) -> &'a MetricStats {
    s.rows.iter().find(|r| r.field == field && r.metric == metric).unwrap()
}

#[test]
fn moments_intervals_and_quantiles_match_scipy() {
    let outcomes: Vec<Outcome> = (1..=10).map(|k| outcome("homogeneous", k as f64)).collect();
    let s = aggregate(&outcomes, &Analysis::default());
    let r = &s.rows[0];
    assert_eq!((r.n, r.mean), (10, 5.5));
    assert!((r.std - (55.0f64 / 6.0).sqrt()).abs() < 1e-12);
    // scipy: x = np.arange(1, 11); st.t.interval(0.95, 9, x.mean(), st.sem(x)) = (3.3341494, 7.6658506);
    // the prediction interval x.mean() -/+ st.t.ppf(0.975, 9) * x.std(ddof=1) * sqrt(1 + 1/10)
    // = (-1.6833137579, 12.6833137579). 1e-6: the digits pasted.
    assert!((r.ci_lo - 3.3341494).abs() < 1e-6 && (r.ci_hi - 7.6658506).abs() < 1e-6, "{r:?}");
    assert!((r.pi_lo + 1.6833137579).abs() < 1e-6 && (r.pi_hi - 12.6833137579).abs() < 1e-6, "{r:?}");
    // Type-7 quantiles of 1..10 (np.quantile): 1.45, 5.5, 9.55.
    assert!((r.p05 - 1.45).abs() < 1e-12 && (r.p50 - 5.5).abs() < 1e-12 && (r.p95 - 9.55).abs() < 1e-12);
    assert_eq!(quantile(&[2.0], 0.3), 2.0);
    assert!(r.vs_null.is_none() && r.vs_homogeneous.is_none(), "the baseline is not compared with itself");
}

/// The null group on packings 0..10, and the fields on the same packings: V_r-like values with the
/// packing's noise (0.17 m/s) common to a field and the null run on its packing.
const NULL: [f64; 10] = [483.62, 483.95, 483.71, 484.02, 483.55, 483.88, 483.79, 484.10, 483.66, 483.84];
const RANDOM: [f64; 10] = [483.82, 483.98, 483.95, 484.19, 483.63, 484.14, 483.91, 484.31, 483.71, 484.03];
const DEPTH: [f64; 10] = [483.54, 483.98, 483.83, 483.97, 483.62, 483.77, 483.81, 484.19, 483.62, 483.78];
const LAMINAR: [f64; 10] = [483.77, 483.98, 483.67, 484.13, 483.61, 483.86, 483.96, 484.1, 483.74, 483.81];

fn paired_campaign(constant: bool) -> Vec<Outcome> {
    let mut out = Vec::new();
    for (field, values) in
        [("null", NULL), ("random", RANDOM), ("depth_projection", DEPTH), ("laminar_projection", LAMINAR)]
    {
        for (k, v) in values.iter().enumerate() {
            let mut metrics = vec![("x", *v)];
            if constant {
                metrics.push(("count", 1.0));
            }
            out.push(run(field, Some(k as i64), &metrics));
        }
    }
    out
}

#[test]
fn a_field_on_the_nulls_packings_is_compared_pair_by_pair() {
    let s = aggregate(&paired_campaign(false), &analysis(&["x"], &[("x", 0.3)], Vec::new()));
    let random = get(&s, "random", "x").vs_null.as_ref().unwrap();
    assert_eq!((random.design, random.n, random.method), (Design::Paired, 10, "paired t"));
    // scipy: r = st.ttest_rel(RANDOM, NULL): r.pvalue = 1.808546634842e-4,
    // r.confidence_interval(0.95) = (0.0974494492, 0.2125505508), mean difference 0.155.
    // 1e-9: the closed form's round-off on values of 484 (the differences lose 3 digits).
    assert!((random.p.unwrap() - 1.808546634842e-4).abs() < 1e-9, "{random:?}");
    assert!((random.difference - 0.155).abs() < 1e-9 && (random.ci_lo - 0.0974494492).abs() < 1e-8);
    assert!((random.ci_hi - 0.2125505508).abs() < 1e-8, "{random:?}");
    // The pairs share the packing's noise: st.pearsonr(RANDOM, NULL).statistic = 0.92934782, so the
    // paired test sees what Welch's cannot: st.ttest_ind(RANDOM, NULL, equal_var=False).pvalue = 0.0955.
    assert!((random.correlation.unwrap() - 0.92934782).abs() < 1e-7, "{random:?}");
    // st.wilcoxon(RANDOM - NULL, method="exact").pvalue = 0.001953125 (all ten differences positive).
    assert!((random.wilcoxon_p.unwrap() - 0.001953125).abs() < 1e-12 && random.wilcoxon_exact == Some(true));
    // Unpaired tests are for unpaired designs.
    assert!(random.mann_whitney_p.is_none() && random.ks_p.is_none());
}

#[test]
fn the_family_is_adjusted_and_each_comparison_judged_under_its_margin() {
    let s = aggregate(&paired_campaign(true), &analysis(&["x", "count"], &[("x", 0.3)], Vec::new()));
    // The constant metric has no variation: left out of the family, and said so.
    assert_eq!(s.family_size, 3, "{:?}", s.left_out);
    assert_eq!(s.left_out.len(), 3, "{:?}", s.left_out);
    let count = get(&s, "random", "count");
    assert!(count.no_variation && count.ci_lo.is_nan() && count.pi_lo.is_nan(), "{count:?}");
    let c = count.vs_null.as_ref().unwrap();
    assert_eq!((c.verdict, c.in_family, c.difference), (Verdict::NoVariation, false, 0.0), "{c:?}");
    // Raw paired p: ttest_rel gives 1.808546634842e-4 (random), 0.9685845280842 (depth),
    // 0.06138319556043 (laminar). Holm, as statsmodels' multipletests(p, method="holm") (numpy:
    // o = argsort(p); maximum.accumulate((3 - arange(3)) * p[o])): 5.425639904526e-4, 0.9685845280842,
    // 0.1227663911209. BH: st.false_discovery_control(p, method="bh") = 5.425639904526e-4,
    // 0.9685845280842, 0.09207479334064.
    let expected = [
        ("random", 5.425639904526e-4, 5.425639904526e-4),
        ("depth_projection", 0.9685845280842, 0.9685845280842),
        ("laminar_projection", 0.1227663911209, 0.09207479334064),
    ];
    for (field, holm, bh) in expected {
        let c = get(&s, field, "x").vs_null.as_ref().unwrap();
        // 1e-9: the raw p's round-off, carried through at most three multiplications.
        assert!((c.p_holm.unwrap() - holm).abs() < 1e-9 && (c.q_bh.unwrap() - bh).abs() < 1e-9, "{field}: {c:?}");
    }
    // TOST within ±0.3 (two st.ttest_1samp(d, ∓0.3, alternative="greater"/"less") calls, the larger p):
    // random 1.4723632368e-4: beyond the noise and within the margin; depth 3.5687745159e-7:
    // equivalent; laminar 1.2583848521e-6, Holm 0.12: equivalent.
    let verdict = |f: &str| get(&s, f, "x").vs_null.as_ref().unwrap().verdict;
    assert_eq!(verdict("random"), Verdict::DiffersWithinMargin);
    assert_eq!(verdict("depth_projection"), Verdict::Equivalent);
    assert_eq!(verdict("laminar_projection"), Verdict::Equivalent);
    let random = get(&s, "random", "x").vs_null.as_ref().unwrap();
    assert!((random.tost_p.unwrap() - 1.4723632368e-4).abs() < 1e-9, "{random:?}");
    // Without a margin nothing can be shown equivalent: not beyond the noise is all that is said.
    let s = aggregate(&paired_campaign(false), &analysis(&["x"], &[], Vec::new()));
    assert_eq!(get(&s, "depth_projection", "x").vs_null.as_ref().unwrap().verdict, Verdict::NotBeyondNoise);
    // With a margin of 0.05 the laminar field is neither: undecided at this n, with the n that would
    // tell (80 % power at the margin with the observed spread of the differences).
    let s = aggregate(&paired_campaign(false), &analysis(&["x"], &[("x", 0.05)], Vec::new()));
    let laminar = get(&s, "laminar_projection", "x").vs_null.as_ref().unwrap();
    assert_eq!(laminar.verdict, Verdict::Undecided, "{laminar:?}");
    assert!(laminar.n_for_margin.unwrap() > 10 && laminar.power_at_margin.unwrap() < 0.8, "{laminar:?}");
}

#[test]
fn one_run_is_judged_by_the_groups_prediction_interval() {
    let mut outcomes: Vec<Outcome> =
        NULL.iter().enumerate().map(|(k, &v)| run("null", Some(k as i64), &[("x", v)])).collect();
    outcomes.push(outcome("homogeneous", 483.44));
    let s = aggregate(&outcomes, &analysis(&["x"], &[], Vec::new()));
    let c = get(&s, "homogeneous", "x").vs_null.as_ref().unwrap();
    assert_eq!((c.design, c.method), (Design::OneRun, "prediction interval"));
    // scipy: t = (483.44 - NULL.mean()) / (NULL.std(ddof=1) sqrt(1 + 1/10)); 2 st.t.sf(|t|, 9) =
    // 0.07965060481. The mean's interval would call it far outside (the old defect); one more null
    // packing falls this far out one time in thirteen.
    assert!((c.p.unwrap() - 0.07965060481).abs() < 1e-9, "{c:?}");
    let null = get(&s, "null", "x");
    // NULL.mean() -/+ st.t.ppf(0.975, 9) NULL.std(ddof=1) sqrt(1.1) = (483.3859931, 484.2380069).
    assert!((null.pi_lo - 483.3859931).abs() < 1e-6 && (null.pi_hi - 484.2380069).abs() < 1e-6, "{null:?}");
    assert!(c.in_family && c.p_holm == c.p, "a family of one: {c:?}");
}

#[test]
fn copies_of_one_simulation_are_one_sample_and_unpaired_groups_get_welch() {
    // Five homogeneous replicates that share one run (`result_of`), beside five distinct random runs
    // and a null on packings the fields do not share.
    let mut outcomes: Vec<Outcome> =
        (0..5).map(|_| Outcome { run: "homogeneous-run".into(), ..outcome("homogeneous", 3.0) }).collect();
    outcomes.extend([10.0, 11.0, 12.0].map(|v| outcome("random", v)));
    outcomes.extend([0.0, 1.0, 2.0].iter().enumerate().map(|(k, &v)| run("null", Some(k as i64), &[("x", v)])));
    let s = aggregate(&outcomes, &Analysis::default());
    let homogeneous = get(&s, "homogeneous", "x");
    assert_eq!((homogeneous.n, homogeneous.mean), (1, 3.0));
    assert!(homogeneous.std.is_nan() && homogeneous.ci_lo.is_nan(), "{homogeneous:?}");
    let c = get(&s, "random", "x").vs_null.as_ref().unwrap();
    // scipy: st.ttest_ind([10, 11, 12], [0, 1, 2], equal_var=False): pvalue 2.552167494419e-4,
    // confidence_interval(0.95) = (7.733042064472, 12.266957935528); st.ks_2samp(...).pvalue = 0.1
    // (exact), st.mannwhitneyu(..., method="exact").pvalue = 0.1 (2 of the 20 splits as extreme).
    assert_eq!((c.design, c.method), (Design::Unpaired, "Welch t"));
    // 1e-10: closed forms in f64 on small integers.
    assert!((c.p.unwrap() - 2.552167494419e-4).abs() < 1e-10 && (c.ci_lo - 7.733042064472).abs() < 1e-10, "{c:?}");
    assert!((c.ks_p.unwrap() - 0.1).abs() < 1e-12 && c.ks_exact == Some(true), "{c:?}");
    assert!((c.mann_whitney_p.unwrap() - 0.1).abs() < 1e-12 && c.mann_whitney_exact == Some(true), "{c:?}");
}

fn claim(name: &str, fields: &[&str], against: Against, expect: Expect, margin: f64) -> Claim {
    Claim {
        name: name.into(),
        metric: "x".into(),
        fields: fields.iter().map(|f| f.to_string()).collect(),
        against,
        expect,
        margin,
    }
}

#[test]
fn a_claim_holds_only_on_the_evidence_it_asks_for() {
    let claims = vec![
        // Within ±0.3 for every field? random differs, but within the margin: all three within.
        claim(
            "all equivalent",
            &["random", "depth_projection", "laminar_projection"],
            Against::Null,
            Expect::Equivalent,
            0.3,
        ),
        // Above the null by more than 0.1: random's interval [0.097, 0.213] is beyond the noise and
        // TOST at ±0.1 fails (0.9706): it differs, upward.
        claim("random above", &["random"], Against::Null, Expect::Greater, 0.1),
        // Above by more than 0.3: within that margin, so the claim's contrary is shown.
        claim("random far above", &["random"], Against::Null, Expect::Greater, 0.3),
        // Laminar at ±0.05: neither beyond the noise (Holm 0.12) nor within (TOST 0.516).
        claim("laminar equivalent", &["laminar_projection"], Against::Null, Expect::Equivalent, 0.05),
        // Random against depth, paired on the packings.
        claim("random above depth", &["random"], Against::Field("depth_projection".into()), Expect::Greater, 0.1),
    ];
    let s = aggregate(&paired_campaign(false), &analysis(&["x"], &[("x", 0.3)], claims));
    let verdict = |name: &str| s.claims.iter().find(|c| c.claim.name == name).unwrap().verdict;
    assert_eq!(verdict("all equivalent"), ClaimVerdict::Holds);
    assert_eq!(verdict("random above"), ClaimVerdict::Holds);
    assert_eq!(verdict("random far above"), ClaimVerdict::DoesNotHold);
    assert_eq!(verdict("laminar equivalent"), ClaimVerdict::Undecided);
    assert_eq!(verdict("random above depth"), ClaimVerdict::Holds);
    // The field-against-field comparison joined the family: 3 against the null and 1 more.
    assert_eq!(s.family_size, 4);
    let vs_depth = s.claims.iter().find(|c| c.claim.name == "random above depth").unwrap().fields[0].1.clone().unwrap();
    // scipy: st.ttest_rel(RANDOM, DEPTH).pvalue = 0.002648221703883, mean difference 0.156.
    assert_eq!(vs_depth.design, Design::Paired);
    assert!((vs_depth.difference - 0.156).abs() < 1e-9 && (vs_depth.p.unwrap() - 0.002648221703883).abs() < 1e-9);
}
