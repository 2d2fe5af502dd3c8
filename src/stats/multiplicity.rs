//! Multiplicity adjustments for a campaign's many comparisons (field types x parameter points x
//! metrics): with tens of p-values, some fall below 0.05 by chance alone. Holm controls the
//! family-wise error rate; Benjamini-Hochberg the false discovery rate, the milder and usually more
//! useful one when screening which field types change which metrics. Pure functions; no I/O.

/// Indices of the non-NaN p-values, sorted by p ascending (ties in input order).
fn family(p: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    order
}

/// Holm's step-down adjusted p-values, in input order (as R's p.adjust(p, "holm")). NaN entries are not part of the family and stay NaN.
/// The k-th smallest of m p-values (k from 0) becomes max over j <= k of min(1, (m - j) p_(j)).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let order = family(p);
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0f64;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// Benjamini-Hochberg q-values, in input order (as R's p.adjust(p, "BH") / scipy.stats.false_discovery_control(p, method="bh")). NaN as above.
/// The k-th smallest of m p-values (k from 1) becomes min over j >= k of min(1, m p_(j) / j).
pub fn benjamini_hochberg(p: &[f64]) -> Vec<f64> {
    let order = family(p);
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 1.0f64;
    for (k, &i) in order.iter().enumerate().rev() {
        running = running.min(m as f64 * p[i] / (k + 1) as f64);
        out[i] = running;
    }
    out
}
