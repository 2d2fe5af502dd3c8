//! The statistics functions (paired and Welch t, Wilcoxon signed-rank, Mann-Whitney U, two-sample KS, Holm and
//! Benjamini-Hochberg, TOST, noncentral-t power, prediction intervals) against scipy 1.17.1. Each
//! reference number is pasted from the Python call in the comment beside it; the vectors are like an
//! ensemble's (residual velocities near 483.8 m/s with spreads of ~0.2, asymmetry indices near 0.06)
//! or small integers.
//!
//! Tolerances: closed forms (t statistics, interval bounds, adjusted p-values) differ from scipy only
//! by f64 round-off and the t distribution's implementation (statrs' incomplete beta against scipy's
//! Boost), both near 1e-14 relative, so 1e-10 is asserted. Exact discrete p-values (Wilcoxon) are
//! dyadic rationals and must be equal. Where a quadrature is the cause (noncentral t), 1e-9
//! absolute, the accuracy the function documents.

use heterosph::stats::equivalence::{tost_one_sample, tost_welch};
use heterosph::stats::ks::ks_two_sample;
use heterosph::stats::mann_whitney::mann_whitney;
use heterosph::stats::multiplicity::{benjamini_hochberg, holm};
use heterosph::stats::paired::{one_sample_t, welch_t, wilcoxon_signed_rank};
use heterosph::stats::power::{noncentral_t_cdf, paired_t_power, paired_t_sample_size};
use heterosph::stats::prediction::{prediction_interval, prediction_p};

/// |got - want| <= tol max(|want|, 1e-300): a relative tolerance that a p-value of 1e-8 keeps.
#[track_caller]
fn rel(got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol * want.abs().max(1e-300), "got {got:e}, want {want:e} (rel. tol {tol:e})");
}

/// |got - want| <= tol.
#[track_caller]
fn abs(got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "got {got:e}, want {want:e} (abs. tol {tol:e})");
}

// Residual velocities (m/s) of ten seeds under two settings: paired by seed.
const V_A: [f64; 10] = [483.62, 483.95, 483.71, 484.02, 483.88, 483.55, 483.79, 484.10, 483.67, 483.91];
const V_B: [f64; 10] = [483.50, 483.81, 483.66, 483.85, 483.80, 483.49, 483.60, 483.97, 483.62, 483.77];
// Asymmetry indices of two unpaired groups.
const ASYM_A: [f64; 7] = [0.061, 0.058, 0.066, 0.059, 0.063, 0.057, 0.064];
const ASYM_B: [f64; 9] = [0.055, 0.060, 0.052, 0.058, 0.054, 0.057, 0.051, 0.056, 0.053];
const SMALL: [f64; 8] = [3.0, -1.0, 4.0, 1.0, 5.0, 9.0, -2.0, 6.0];

fn differences() -> Vec<f64> {
    V_A.iter().zip(&V_B).map(|(a, b)| a - b).collect()
}

#[test]
fn paired_t_matches_scipy_ttest_rel() {
    let t = one_sample_t(&differences(), 0.95).unwrap();
    // scipy 1.17.1: r = scipy.stats.ttest_rel(V_A, V_B); r.pvalue = 5.6792012223291255e-05, r.df = 9.0,
    // r.confidence_interval(0.95) = (0.07698659690613904, 0.14901340309384867);
    // numpy.mean(numpy.subtract(V_A, V_B)) = 0.11299999999999386
    rel(t.p, 5.6792012223291255e-05, 1e-10);
    assert_eq!(t.df, 9.0);
    abs(t.estimate, 0.11299999999999386, 1e-14);
    abs(t.lo, 0.07698659690613904, 1e-10);
    abs(t.hi, 0.14901340309384867, 1e-10);
    // r.statistic = 7.098017333435557
    rel(t.estimate / t.se, 7.098017333435557, 1e-10);

    let t = one_sample_t(&SMALL, 0.9).unwrap();
    // scipy 1.17.1: r = scipy.stats.ttest_1samp([3, -1, 4, 1, 5, 9, -2, 6], 0); r.pvalue = 0.04740571472839606,
    // r.confidence_interval(0.9) = (0.6589918385866809, 5.591008161413319);
    // numpy.std(x, ddof=1) / numpy.sqrt(8) = 1.3016130102958514
    rel(t.p, 0.04740571472839606, 1e-10);
    abs(t.lo, 0.6589918385866809, 1e-10);
    abs(t.hi, 5.591008161413319, 1e-10);
    rel(t.se, 1.3016130102958514, 1e-12);
    assert_eq!((t.df, t.estimate), (7.0, 3.125));
}

#[test]
fn welch_t_matches_scipy_ttest_ind_unequal_var() {
    let t = welch_t(&ASYM_A, &ASYM_B, 0.95).unwrap();
    // scipy 1.17.1: r = scipy.stats.ttest_ind(ASYM_A, ASYM_B, equal_var=False); r.pvalue = 0.0025946395171283195,
    // r.df = 12.101423325131908, r.confidence_interval(0.95) = (0.0025566283801725757, 0.009506863683319506)
    rel(t.p, 0.0025946395171283195, 1e-10);
    rel(t.df, 12.101423325131908, 1e-12);
    abs(t.lo, 0.0025566283801725757, 1e-12);
    abs(t.hi, 0.009506863683319506, 1e-12);

    let t = welch_t(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 4.0, 6.0, 8.0, 10.0, 12.0], 0.99).unwrap();
    // scipy 1.17.1: r = scipy.stats.ttest_ind([1, 2, 3, 4, 5], [2, 4, 6, 8, 10, 12], equal_var=False);
    // r.pvalue = 0.04928433820673053, r.df = 6.972255729794934,
    // r.confidence_interval(0.99) = (-9.898501792524655, 1.8985017925246543)
    rel(t.p, 0.04928433820673053, 1e-10);
    rel(t.df, 6.972255729794934, 1e-12);
    abs(t.lo, -9.898501792524655, 1e-10);
    abs(t.hi, 1.8985017925246543, 1e-10);
    assert_eq!(t.estimate, -4.0);
}

#[test]
fn wilcoxon_exact_matches_scipy_without_ties() {
    // Exact p-values are k / 2^n: they must be equal, not close.
    let d10 = [0.12, -0.05, 0.31, 0.08, -0.17, 0.22, 0.27, -0.02, 0.15, 0.36];
    let w = wilcoxon_signed_rank(&d10).unwrap();
    // scipy 1.17.1: scipy.stats.wilcoxon(d10, method="exact") = (statistic=9.0, pvalue=0.064453125)
    assert_eq!((w.statistic, w.p, w.exact), (9.0, 0.064453125, true));

    let w = wilcoxon_signed_rank(&[3.0, -1.0, 4.0, 7.0, 6.0, -2.0, 5.0]).unwrap();
    // scipy 1.17.1: scipy.stats.wilcoxon([3, -1, 4, 7, 6, -2, 5], method="exact") = (statistic=3.0, pvalue=0.078125)
    assert_eq!((w.statistic, w.p, w.exact), (3.0, 0.078125, true));

    // A zero difference is dropped (zero_method="wilcox"): the same n = 7 test.
    let w = wilcoxon_signed_rank(&[3.0, -1.0, 0.0, 4.0, 7.0, 6.0, -2.0, 5.0]).unwrap();
    // scipy 1.17.1: scipy.stats.wilcoxon([3, -1, 0, 4, 7, 6, -2, 5], method="exact") = (statistic=3.0, pvalue=0.078125)
    assert_eq!((w.statistic, w.p), (3.0, 0.078125));
}

#[test]
fn wilcoxon_with_ties_is_the_exact_permutation_distribution() {
    // The signed-rank statistic for scipy.stats.permutation_test: W+ over average ranks of |d|.
    // def wplus(d): d = numpy.asarray(d); return numpy.sum(scipy.stats.rankdata(numpy.abs(d)) * (d > 0))
    let d = [1.0, -2.0, 2.0, 3.0, -3.0, 3.0, 4.0, 5.0, -1.0, 6.0];
    let w = wilcoxon_signed_rank(&d).unwrap();
    // scipy 1.17.1: scipy.stats.permutation_test((d,), wplus, permutation_type="samples", n_resamples=numpy.inf,
    // alternative="two-sided") = (statistic=44.0, pvalue=0.10546875); min(W+, W-) = min(44, 55 - 44) = 11.0
    assert_eq!((w.statistic, w.p, w.exact), (11.0, 0.10546875, true));

    // Velocity differences (m/s) rounded to the output's 0.01: ties in |d|.
    let d = [0.02, -0.01, 0.03, 0.02, -0.02, 0.05, 0.01, 0.03, -0.03, 0.04, 0.02, 0.06];
    let w = wilcoxon_signed_rank(&d).unwrap();
    // scipy 1.17.1: scipy.stats.permutation_test((d,), wplus, permutation_type="samples", n_resamples=numpy.inf,
    // alternative="two-sided") = (statistic=64.0, pvalue=0.05224609375); min(64, 78 - 64) = 14.0
    assert_eq!((w.statistic, w.p, w.exact), (14.0, 0.05224609375, true));
}

#[test]
fn wilcoxon_above_fifty_is_scipy_asymptotic_with_tie_correction() {
    // d60 = [float((k * 37) % 61 - 26) for k in range(1, 61)]: one zero (dropped, n = 59), many ties.
    let d: Vec<f64> = (1..=60).map(|k| ((k * 37) % 61 - 26) as f64).collect();
    let w = wilcoxon_signed_rank(&d).unwrap();
    // scipy 1.17.1: scipy.stats.wilcoxon(d60, method="asymptotic") = (statistic=637.5, pvalue=0.06172160764910019)
    // 1e-12: the normal survival function (erfc) in both, on the same z.
    assert!(!w.exact);
    assert_eq!(w.statistic, 637.5);
    rel(w.p, 0.06172160764910019, 1e-12);
}

#[test]
fn ks_exact_matches_scipy_ks_2samp() {
    let a: Vec<f64> = (1..=10).map(f64::from).collect();
    let shifted = |s: f64| a.iter().map(|v| v + s).collect::<Vec<f64>>();
    // 1e-12: a lattice-path sum of ~100 products, against scipy's closed binomial form for n = m.
    let k = ks_two_sample(&a, &shifted(6.0)).unwrap();
    // scipy 1.17.1: scipy.stats.ks_2samp(a, a + 6, method="exact") = (statistic=0.6, pvalue=0.05244755244755244)
    assert_eq!((k.statistic, k.exact), (0.6, true));
    rel(k.p, 0.05244755244755244, 1e-12);
    let k = ks_two_sample(&a, &shifted(7.0)).unwrap();
    // scipy 1.17.1: scipy.stats.ks_2samp(a, a + 7, method="exact") = (statistic=0.7, pvalue=0.012340600575894691)
    assert_eq!(k.statistic, 0.7);
    rel(k.p, 0.012340600575894691, 1e-12);

    let va = [483.62, 483.95, 483.71, 484.02, 483.88, 483.55, 483.79];
    let vb = [483.50, 483.81, 483.66, 483.85, 483.80, 483.49, 483.60, 483.97, 483.62, 483.77, 483.58, 483.70];
    let k = ks_two_sample(&va, &vb).unwrap();
    // scipy 1.17.1: scipy.stats.ks_2samp(va, vb) (auto: exact) = (statistic=0.34523809523809523, pvalue=0.5459831705961737)
    assert!(k.exact);
    assert_eq!(k.statistic, 0.34523809523809523);
    rel(k.p, 0.5459831705961737, 1e-12);

    // Identical samples (replicates): D = 0, p = 1.
    let k = ks_two_sample(&[1.0, 2.0, 2.0, 3.0], &[1.0, 2.0, 2.0, 3.0]).unwrap();
    // scipy 1.17.1: scipy.stats.ks_2samp([1, 2, 2, 3], [1, 2, 2, 3]) = (statistic=0.0, pvalue=1.0)
    assert_eq!((k.statistic, k.p), (0.0, 1.0));
}

#[test]
fn ks_exact_at_thousands_matches_scipy() {
    // A = (numpy.arange(2000) + 0.5) / 2000; B = (numpy.arange(3000) + 0.5) / 3000 * 1.05
    let a: Vec<f64> = (0..2000).map(|i| (i as f64 + 0.5) / 2000.0).collect();
    let b: Vec<f64> = (0..3000).map(|j| (j as f64 + 0.5) / 3000.0 * 1.05).collect();
    let k = ks_two_sample(&a, &b).unwrap();
    // scipy 1.17.1: scipy.stats.ks_2samp(A, B, method="exact") = (statistic=0.048, pvalue=0.007750556450735979)
    // 1e-9: 6e6 steps of the path DP each round, and scipy's 1 - P(inside) loses ~1e-14 / 0.0078 relative.
    assert!(k.exact);
    rel(k.statistic, 0.048, 1e-14);
    rel(k.p, 0.007750556450735979, 1e-9);
}

#[test]
fn ks_asymptotic_is_the_kolmogorov_distribution() {
    // A = (numpy.arange(12000) + 0.5) / 12000; B = (numpy.arange(15000) + 0.5) / 15000 * 1.02
    let a: Vec<f64> = (0..12000).map(|i| (i as f64 + 0.5) / 12000.0).collect();
    let b: Vec<f64> = (0..15000).map(|j| (j as f64 + 0.5) / 15000.0 * 1.02).collect();
    let k = ks_two_sample(&a, &b).unwrap();
    // D = round(ks_2samp(A, B).statistic * 12000 * 15000) / (12000 * 15000) = 0.019666666666666666 (scipy's
    // float ECDF difference reads 0.01966666666666672);
    // scipy 1.17.1: scipy.stats.kstwobign.sf(numpy.sqrt(12000 * 15000 / 27000) * D) = 0.011517472515819797.
    // (scipy.stats.ks_2samp(A, B).pvalue = 0.011361422753709376: scipy takes the one-sample kstwo at
    // n = round(nm / (n + m)) = 6667, not the limit; the two differ by O(1/sqrt(6667)).)
    // 1e-12: the series, converged to 1e-16, against scipy's Kolmogorov function.
    assert!(!k.exact);
    rel(k.statistic, 0.019666666666666666, 1e-15);
    rel(k.p, 0.011517472515819797, 1e-12);
}

#[test]
fn holm_and_benjamini_hochberg_match_scipy_and_numpy() {
    // Holm in numpy (statsmodels is not installed): def holm(p): p = numpy.asarray(p);
    // o = numpy.argsort(p, kind="stable"); m = len(p);
    // adj = numpy.minimum(1, numpy.maximum.accumulate((m - numpy.arange(m)) * p[o])); out = numpy.empty(m); out[o] = adj
    // 1e-14: one product (and for BH one division) of two floats each.
    let p = [0.01, 0.04, 0.03, 0.005, 0.20, 0.045, f64::NAN, 0.8];
    // The NaN is not part of the family (m = 7) and stays NaN; the rest as for p without it:
    // p1 = [0.01, 0.04, 0.03, 0.005, 0.20, 0.045, 0.8]
    // holm(p1) = [0.06, 0.16, 0.15, 0.035, 0.4, 0.16, 0.8]
    // scipy 1.17.1: scipy.stats.false_discovery_control(p1, method="bh") =
    // [0.035, 0.063, 0.063, 0.035, 0.23333333333333336, 0.063, 0.8]
    let want_holm = [0.06, 0.16, 0.15, 0.035, 0.4, 0.16, f64::NAN, 0.8];
    let want_bh = [0.035, 0.063, 0.063, 0.035, 0.23333333333333336, 0.063, f64::NAN, 0.8];
    for (got, want) in [(holm(&p), want_holm), (benjamini_hochberg(&p), want_bh)] {
        for (g, w) in got.iter().zip(&want) {
            if w.is_nan() { assert!(g.is_nan()) } else { rel(*g, *w, 1e-14) }
        }
    }

    // Tied p-values share their adjustment.
    let p2 = [0.0123, 0.0456, 0.0123, 0.3, 0.9, 0.049];
    // holm(p2) = [0.0738, 0.1824, 0.0738, 0.6, 0.9, 0.1824]
    // scipy 1.17.1: scipy.stats.false_discovery_control(p2, method="bh") =
    // [0.0369, 0.07350000000000001, 0.0369, 0.36, 0.9, 0.07350000000000001]
    for (g, w) in holm(&p2).iter().zip([0.0738, 0.1824, 0.0738, 0.6, 0.9, 0.1824]) {
        rel(*g, w, 1e-14);
    }
    for (g, w) in
        benjamini_hochberg(&p2).iter().zip([0.0369, 0.07350000000000001, 0.0369, 0.36, 0.9, 0.07350000000000001])
    {
        rel(*g, w, 1e-14);
    }
    assert!(holm(&[]).is_empty() && benjamini_hochberg(&[]).is_empty());
}

#[test]
fn tost_matches_two_one_sided_scipy_t_tests() {
    // 1e-10: t survival functions, as for the t tests.
    let d = differences();
    // scipy 1.17.1: max(scipy.stats.ttest_1samp(d, -0.2, alternative="greater").pvalue = 5.278568513195288e-09,
    // scipy.stats.ttest_1samp(d, 0.2, alternative="less").pvalue = 0.0001989568572910933) = 0.0001989568572910933
    rel(tost_one_sample(&d, 0.2).unwrap(), 0.0001989568572910933, 1e-10);
    // the same at margin 0.15: max(2.432509456180749e-08, 0.022589659177014176)
    rel(tost_one_sample(&d, 0.15).unwrap(), 0.022589659177014176, 1e-10);
    // scipy 1.17.1: max(scipy.stats.ttest_1samp(SMALL, -8, alternative="greater").pvalue = 2.9803568723643702e-05,
    // scipy.stats.ttest_1samp(SMALL, 8, alternative="less").pvalue = 0.003605976609919709)
    rel(tost_one_sample(&SMALL, 8.0).unwrap(), 0.003605976609919709, 1e-10);

    // Welch: the margin shifts one group. 1e-9: a + margin rounds each value (~1e-17 of a 0.003 spread).
    // scipy 1.17.1: A, B = numpy.array(ASYM_A), numpy.array(ASYM_B);
    // max(scipy.stats.ttest_ind(A + 0.01, B, equal_var=False, alternative="greater").pvalue = 1.5925543910673484e-07,
    // scipy.stats.ttest_ind(A - 0.01, B, equal_var=False, alternative="less").pvalue = 0.014255381325766913)
    rel(tost_welch(&ASYM_A, &ASYM_B, 0.01).unwrap(), 0.014255381325766913, 1e-9);
    // the same at margin 0.005: max(7.787133021773157e-06, 0.7349175058370306)
    rel(tost_welch(&ASYM_A, &ASYM_B, 0.005).unwrap(), 0.7349175058370306, 1e-9);
}

#[test]
fn noncentral_t_cdf_matches_scipy_nct() {
    // 1e-9 absolute: the Gauss-Legendre quadrature over the chi density (the documented accuracy; on a
    // grid of 1369 points, df 1 to 1000, |nc| <= 40, it was within 7e-15 of scipy).
    let cases = [
        // (t, df, nc, scipy 1.17.1: scipy.stats.nct.cdf(t, df, nc))
        (2.0, 5.0, 1.5, 0.6314492472556718),
        (45.0, 1000.0, 40.0, 0.9997939572821265),
        (41.0, 1000.0, 40.0, 0.7670156997894253),
        (-1.0, 1.0, -3.0, 0.9663923617491758),
        (3.0, 1.0, 0.5, 0.8231218864004439),
        (1.8, 30.0, 2.0, 0.41697327031061726),
        (0.5, 1000.0, -40.0, 1.0),
        (38.0, 3.0, 40.0, 0.344681118830291),
        (-2.5, 12.0, -1.0, 0.09759925676054937),
        // A fractional df: the chi density goes as s^0.5 at 0, where uniform panels lose 1e-7.
        (-1.0, 1.5, -1.0, 0.5565403529850301),
        (3.0, 1.5, 3.0, 0.37748434364721795),
    ];
    for (t, df, nc, want) in cases {
        let got = noncentral_t_cdf(t, df, nc);
        assert!((got - want).abs() <= 1e-9, "nct.cdf({t}, {df}, {nc}): got {got}, want {want}");
    }
}

#[test]
fn paired_t_power_and_sample_size_match_scipy_nct() {
    // power(n, e, a): df = n - 1; c = scipy.stats.t.ppf(1 - a / 2, df); nc = e * numpy.sqrt(n);
    // scipy.stats.nct.sf(c, df, nc) + scipy.stats.nct.cdf(-c, df, nc)   (scipy 1.17.1)
    // 1e-9 absolute: the quadrature, as for the cdf.
    let cases = [
        (10, 0.8, 0.05, 0.6162327634744058),
        (25, 0.5, 0.05, 0.6697077041795119),
        (2, 1.0, 0.05, 0.09280915505633605),
        (40, -0.3, 0.01, 0.22410963012450044),
        (200, 0.1, 0.05, 0.2906576176614805),
    ];
    for (n, e, a, want) in cases {
        abs(paired_t_power(n, e, a).unwrap(), want, 1e-9);
    }
    // The smallest n with power(n, e, a) >= target, by a linear scan of the power above:
    // (0.5, 0.05, 0.8): 34 (power(33) = 0.7953658414875041, power(34) = 0.8077775012792738)
    // (0.2, 0.05, 0.9): 265 (power(264) = 0.8993334799549073, power(265) = 0.9004175207747879)
    // (1.0, 0.01, 0.95): 22 (power(21) = 0.946874800793017, power(22) = 0.9584173260962994)
    assert_eq!(paired_t_sample_size(0.5, 0.05, 0.8), Some(34));
    assert_eq!(paired_t_sample_size(0.2, 0.05, 0.9), Some(265));
    assert_eq!(paired_t_sample_size(1.0, 0.01, 0.95), Some(22));
}

#[test]
fn prediction_interval_and_p_match_scipy_t() {
    let g = [483.62, 483.95, 483.71, 484.02, 483.88, 483.55, 483.79, 484.10];
    // m, s, n = numpy.mean(g), numpy.std(g, ddof=1), 8; q = scipy.stats.t.ppf((1 + level) / 2, n - 1);
    // (m - q * s * numpy.sqrt(1 + 1 / n), m + q * s * numpy.sqrt(1 + 1 / n))   (scipy 1.17.1)
    // 1e-10 absolute on 484: round-off of the mean (~1e-13) and of the quantile (~1e-15 relative).
    let (lo, hi) = prediction_interval(&g, 0.95).unwrap();
    abs(lo, 483.3401072800233, 1e-10);
    abs(hi, 484.3148927199767, 1e-10);
    let (lo, hi) = prediction_interval(&g, 0.9).unwrap();
    abs(lo, 483.43699236694897, 1e-10);
    abs(hi, 484.218007633051, 1e-10);
    // t = (x - m) / (s * numpy.sqrt(1 + 1 / n)); 2 * scipy.stats.t.sf(abs(t), n - 1)   (scipy 1.17.1)
    rel(prediction_p(&g, 484.3).unwrap(), 0.05561284109506369, 1e-10);
    rel(prediction_p(&g, 483.8).unwrap(), 0.8976170861524742, 1e-10);

    let h = [1.0, 2.0, 3.0, 4.0, 5.0];
    // the same for [1, 2, 3, 4, 5], level 0.95: (-1.8089439866284946, 7.808943986628495); x = 12: 0.0065333763389151455
    let (lo, hi) = prediction_interval(&h, 0.95).unwrap();
    abs(lo, -1.8089439866284946, 1e-10);
    abs(hi, 7.808943986628495, 1e-10);
    rel(prediction_p(&h, 12.0).unwrap(), 0.0065333763389151455, 1e-10);
}

#[test]
fn degenerate_inputs_give_none_not_a_panic() {
    let same = [483.8; 5];
    assert_eq!(one_sample_t(&[], 0.95), None);
    assert_eq!(one_sample_t(&[1.0], 0.95), None);
    assert_eq!(one_sample_t(&same, 0.95), None, "zero spread");
    assert_eq!(one_sample_t(&SMALL, 1.5), None, "level outside (0, 1)");
    assert_eq!(welch_t(&same, &same, 0.95), None);
    assert_eq!(welch_t(&[1.0], &SMALL, 0.95), None);
    // One group of zero spread: the other's s²/n and df.
    let t = welch_t(&SMALL, &[0.0, 0.0, 0.0], 0.95).unwrap();
    assert_eq!((t.df, t.estimate), (7.0, 3.125));
    assert_eq!(wilcoxon_signed_rank(&[]), None);
    assert_eq!(wilcoxon_signed_rank(&[0.0, 0.0]), None);
    // One nonzero difference: W+ in {0, 1}, p = 1.
    assert_eq!(wilcoxon_signed_rank(&[0.3]).map(|w| w.p), Some(1.0));
    assert_eq!(ks_two_sample(&[], &[1.0]), None);
    assert_eq!(ks_two_sample(&[1.0], &[1.0]).map(|k| k.p), Some(1.0));
    assert_eq!(tost_one_sample(&SMALL, 0.0), None);
    assert_eq!(tost_one_sample(&same, 1.0), None);
    assert_eq!(tost_welch(&same, &same, 1.0), None);
    assert_eq!(paired_t_power(1, 0.5, 0.05), None);
    assert_eq!(paired_t_sample_size(0.0, 0.05, 0.8), None);
    assert_eq!(paired_t_sample_size(f64::NAN, 0.05, 0.8), None);
    // A tiny effect is not reached by 100000 pairs.
    assert_eq!(paired_t_sample_size(1e-4, 0.05, 0.8), None);
    assert_eq!(prediction_interval(&[1.0], 0.95), None);
    assert_eq!(prediction_interval(&same, 0.95), Some((483.8, 483.8)));
    assert_eq!(prediction_p(&same, 483.9), None);
    assert!(noncentral_t_cdf(f64::NAN, 5.0, 1.0).is_nan() && noncentral_t_cdf(1.0, 0.0, 1.0).is_nan());
}

#[test]
fn mann_whitney_is_exact_at_ensemble_sizes_and_scipy_asymptotic_beyond() {
    // scipy: st.mannwhitneyu([10, 11, 12], [0, 1, 2], method="exact") = (statistic 9.0, pvalue 0.1).
    let u = mann_whitney(&[10.0, 11.0, 12.0], &[0.0, 1.0, 2.0]).unwrap();
    assert!(u.exact && u.statistic == 9.0);
    rel(u.p, 0.1, 1e-12);
    // Asymmetry indices, 8 against 7, no ties: st.mannwhitneyu(c, d, method="exact") =
    // (43.0, 0.09386169386169387). The exact p is a ratio of counts, so only the division rounds.
    let c = [0.0612, 0.0588, 0.0701, 0.0655, 0.0549, 0.0633, 0.0690, 0.0571];
    let d = [0.0530, 0.0604, 0.0577, 0.0512, 0.0598, 0.0566, 0.0621];
    let u = mann_whitney(&c, &d).unwrap();
    assert!(u.exact && u.statistic == 43.0);
    rel(u.p, 0.09386169386169387, 1e-12);
    // With ties the exact conditional distribution: U = st.mannwhitneyu(x, y, axis=axis,
    // method="asymptotic").statistic; st.permutation_test((e, f), U, permutation_type="independent",
    // n_resamples=np.inf) = (statistic 12.5, pvalue 0.2529137529137529).
    let u = mann_whitney(&[1.0, 2.0, 2.0, 3.0, 4.0, 4.0, 5.0], &[2.0, 3.0, 3.0, 5.0, 6.0, 6.0]).unwrap();
    assert!(u.exact && u.statistic == 12.5);
    rel(u.p, 0.2529137529137529, 1e-12);
    // 35 against 36 with ties (71 runs, above the exact range): st.mannwhitneyu(g, h,
    // method="asymptotic") = (511.5, 0.17433158046094477), g and h from
    // np.round(np.random.default_rng(3).normal(0, 1, 35), 1) and the next 36 draws of normal(0.5, 1).
    let g = [
        2.0, -2.6, 0.4, -0.6, -0.5, -0.2, -2.0, -0.2, -0.9, 3.3, 0.2, -0.4, -0.3, -0.7, -1.1, -0.4, 0.5, -0.2, 1.0,
        -0.2, 0.0, 1.5, 0.5, -0.5, -0.2, 0.5, 1.9, -0.3, -0.2, 1.0, -0.9, -0.3, 0.9, 0.6, 0.1,
    ];
    let h = [
        1.2, -2.3, 1.5, -0.5, -1.2, 0.8, 1.2, 0.1, -0.6, 0.5, 0.4, 1.9, 1.2, 0.7, 1.6, 0.3, -0.4, 1.1, 1.1, 0.3, -0.3,
        0.7, -2.0, 1.2, 1.0, -1.1, 0.6, -0.5, 1.3, -1.5, -0.4, 1.2, 1.7, -1.7, 0.0, 0.8,
    ];
    let u = mann_whitney(&g, &h).unwrap();
    assert!(!u.exact && u.statistic == 511.5);
    // 1e-10: the normal tail's accuracy (paired.rs), against scipy's.
    rel(u.p, 0.17433158046094477, 1e-10);
    assert!(mann_whitney(&[], &[1.0]).is_none() && mann_whitney(&[f64::NAN], &[1.0]).is_none());
}
