//! The report's statistics (report.md): the claims and their verdicts, then per metric every field
//! type beside the null group (the packing's noise) with the paired comparison, the family's adjusted
//! p-values, the equivalence test and the verdict. Where a number could be read as the field's effect
//! but is the discretisation's, the text says so.

use crate::stats::compare::{Comparison, Design};
use crate::stats::{HOMOGENEOUS, NULL_FIELD, Statistics};
use std::fmt::Write;

/// A number as the report's tables show it; none (NaN) is an empty cell.
fn number(v: f64) -> String {
    if v.is_nan() { String::new() } else { super::report::number(v) }
}

fn p(v: Option<f64>) -> String {
    match v {
        None => String::new(),
        Some(v) if v < 1e-4 => format!("{v:.1e}"),
        Some(v) => format!("{v:.4}"),
    }
}

fn interval(c: &Comparison) -> String {
    if c.ci_lo.is_finite() {
        format!("{} [{}, {}]", number(c.difference), number(c.ci_lo), number(c.ci_hi))
    } else {
        number(c.difference)
    }
}

fn tost(c: &Comparison) -> String {
    match (c.tost_p, c.margin) {
        (Some(t), Some(m)) => format!("{} (±{})", p(Some(t)), number(m)),
        _ => String::new(),
    }
}

fn verdict(c: &Comparison) -> String {
    let mut v = c.verdict.name().to_string();
    if c.verdict == crate::stats::compare::Verdict::Undecided
        && let Some(n) = c.n_for_margin
    {
        let _ = write!(v, ": {n} for 80 % power at the margin");
    }
    v
}

pub fn markdown(stats: &Statistics) -> String {
    let mut md = String::new();
    let level = stats.level;
    let adjust = match stats.adjust {
        crate::stats::analysis::Adjustment::Holm => "Holm's adjusted p",
        crate::stats::analysis::Adjustment::Bh => "the Benjamini-Hochberg q",
    };
    let has_null = stats.rows.iter().any(|r| r.field == NULL_FIELD);
    if !stats.claims.is_empty() {
        md += "## Claims\n\nEach claim as the campaign file declares it, with its margin (the smallest difference that \
               matters). *Holds* needs what the claim asks: equivalence within the margin (TOST) for \"equivalent\", a \
               difference beyond the noise and beyond the margin in its direction otherwise; a claim over several \
               field types must hold for each. Where neither it nor its contrary is shown, it is undecided at this n.\n\n";
        md += "| claim | point | field | against | design | n | difference [CI] | p | adjusted p | TOST p (margin) | field's verdict | claim's verdict |\n";
        md += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for c in &stats.claims {
            for (field, cmp) in &c.fields {
                let cells = match cmp {
                    Some(x) => format!(
                        "{} | {} | {} | {} | {} | {} | {} |",
                        x.design.name(),
                        x.n,
                        interval(x),
                        p(x.p),
                        p(x.adjusted(stats.adjust)),
                        tost(x),
                        verdict(x)
                    ),
                    None => "| | no runs | | | | |".into(),
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {field} | {} | {cells} {} |",
                    c.claim.name,
                    c.point,
                    c.claim.against.name(),
                    c.verdict.name()
                );
            }
        }
        md += "\n";
    }
    md += "## Statistics\n\n";
    if has_null {
        let _ = writeln!(
            md,
            "Each field type against the null group of its point (the homogeneous material on jittered packings: \
             the discretisation's own noise). Where a field's run r sits on the null's packing r the comparison is \
             paired: the paired mean difference with its t interval (paired t), the Wilcoxon signed-rank p (exact at \
             small n) and r, the correlation of the pairs. The family is every field type x metric against the null \
             ({} comparisons{}); *beyond the noise* is {adjust} below {level}. TOST tests equivalence within the \
             metric's declared margin; without a margin, or for a single run, no equivalence can be shown. The n \
             for 80 % power at the margin is at the level over the family's size. Intervals are at {:.0} %.\n",
            stats.family_size,
            if stats.left_out.is_empty() {
                String::new()
            } else {
                format!("; left out for want of variation: {}", stats.left_out.join(", "))
            },
            100.0 * (1.0 - level)
        );
        if stats.rows.iter().any(|r| r.field == HOMOGENEOUS && r.n == 1) {
            md += "The homogeneous field is one run on the regular lattice: it is judged as one more draw from the null \
                   (its prediction interval), and **a difference between it and the null is the regular lattice's, not \
                   the material's**. The field types run on the null's packings, so their difference from the \
                   homogeneous run (last column) is the field's and the lattice's together.\n\n";
        }
    } else {
        md += "**No null group** (`[null]`): the packing's noise is not measured, so no difference below can be told from \
               the discretisation's. On the regular lattice any field breaks the lattice's exact symmetry, and that \
               alone moves the symmetry measures and V_r (docs/RESULTS.md). Each field type is compared with the \
               homogeneous run only.\n\n";
    }
    let mut metrics: Vec<&str> = stats.rows.iter().map(|r| r.metric.as_str()).collect();
    metrics.sort();
    metrics.dedup();
    for metric in metrics {
        let _ = writeln!(md, "### {metric}\n");
        md += "| field | point | n | mean ± std | CI of the mean | prediction interval | vs null: design | difference [CI] | r | p | Holm p | BH q | Wilcoxon p | TOST p (margin) | verdict | vs homogeneous: difference | p |\n";
        md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        let mut rows: Vec<_> = stats.rows.iter().filter(|r| r.metric == metric).collect();
        // The null first, then the homogeneous run, then the fields.
        rows.sort_by_key(|r| (r.point.clone(), r.field != NULL_FIELD, r.field != HOMOGENEOUS));
        for r in rows {
            let spread = if r.no_variation {
                format!("{} (no variation)", number(r.mean))
            } else if r.std.is_finite() {
                format!("{} ± {}", number(r.mean), number(r.std))
            } else {
                number(r.mean)
            };
            let range = |lo: f64, hi: f64| {
                if lo.is_finite() { format!("{} to {}", number(lo), number(hi)) } else { String::new() }
            };
            // Nine cells against the null and two against the homogeneous run, each closed by its pipe.
            let null = r.vs_null.as_ref().map_or(" |".repeat(9), |c| {
                format!(
                    "{} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    if c.design == Design::Paired { format!("paired ({})", c.n) } else { c.design.name().into() },
                    interval(c),
                    c.correlation.map_or(String::new(), |r| format!("{r:.2}")),
                    p(c.p),
                    p(c.p_holm),
                    p(c.q_bh),
                    p(c.wilcoxon_p),
                    tost(c),
                    verdict(c)
                )
            });
            let homogeneous = r
                .vs_homogeneous
                .as_ref()
                .map_or(" |".repeat(2), |c| format!(" {} | {} |", number(c.difference), p(c.p)));
            let _ = writeln!(
                md,
                "| {} | {} | {} | {spread} | {} | {} | {null}{homogeneous}",
                r.field,
                r.point,
                r.n,
                range(r.ci_lo, r.ci_hi),
                range(r.pi_lo, r.pi_hi),
            );
        }
        md += "\n";
    }
    md
}
