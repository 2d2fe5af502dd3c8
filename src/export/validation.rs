//! Validation against a perforation experiment: the simulated residual velocities of a campaign that
//! varies `projectile.speed_m_s` beside the measured ones, the error at each striking velocity, the
//! Recht-Ipson ballistic limit of each series, the scatter of a heterogeneous field type, an optional
//! finer campaign for convergence, and a picture. Written into a Markdown file between two markers, so
//! that the discussion around the generated part survives a rerun.

use super::plot::{self, Mark, XySeries};
use super::summary::{self, Row};
use crate::campaign::results::read_plan;
use crate::stats::ballistic::{self, RechtIpson};
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// The campaign key that carries the striking velocity.
pub const SPEED_KEY: &str = "projectile.speed_m_s";
pub const BEGIN: &str = "<!-- validate:begin (written by `heterosph validate`; edits here are overwritten) -->";
pub const END: &str = "<!-- validate:end -->";
pub const PLOT_SIZE: (u32, u32) = (1100, 760);

/// Measured (striking, residual) velocities (m/s) from a CSV with the header
/// `striking_velocity_m_s,residual_velocity_m_s`; lines starting with '#' are comments.
pub fn read_experiment(path: &Path) -> Result<Vec<(f64, f64)>> {
    let file = std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .has_headers(false)
        .flexible(true)
        .from_reader(file);
    let mut records = reader.records();
    let line_of = |r: &csv::StringRecord| r.position().map_or(0, |p| p.line());
    let expected = ["striking_velocity_m_s", "residual_velocity_m_s"];
    match records.next().transpose().with_context(|| format!("{}: not CSV", path.display()))? {
        Some(header) if header.iter().eq(expected) => {}
        other => bail!(
            "{}: the header must be {:?}, found {:?}",
            path.display(),
            expected.join(","),
            other.map_or("nothing".to_string(), |r| r.iter().collect::<Vec<_>>().join(","))
        ),
    }
    let mut points = Vec::new();
    for record in records {
        let record = record.with_context(|| format!("{}: not CSV", path.display()))?;
        let parsed: Option<Vec<f64>> = record.iter().map(|v| v.parse::<f64>().ok()).collect();
        match parsed.as_deref() {
            Some(&[vs, vr]) if vs.is_finite() && vs > 0.0 && vr.is_finite() && vr >= 0.0 => points.push((vs, vr)),
            _ => bail!(
                "{}:{}: expected two numbers, a positive striking and a residual velocity >= 0 (m/s); found {:?}",
                path.display(),
                line_of(&record),
                record.iter().collect::<Vec<_>>().join(",")
            ),
        }
    }
    if points.is_empty() {
        bail!("{}: no data rows", path.display());
    }
    Ok(points)
}

/// The ok rows of a results directory by field type and striking velocity, with the count of rows that
/// are committed but failed.
struct Series {
    campaign: String,
    planned: usize,
    failed: Vec<String>,
    /// Ok jobs whose rod was still inside at the end time: V_r not known.
    undecided: Vec<String>,
    by_field: BTreeMap<String, BTreeMap<u64, Vec<Row>>>,
}

fn speed_of(row: &Row) -> Option<f64> {
    row.cell.iter().find(|(k, _)| k == SPEED_KEY).and_then(|(_, v)| v.as_float().or(v.as_integer().map(|i| i as f64)))
}

fn load(dir: &Path) -> Result<Series> {
    let plan = read_plan(dir)?;
    let rows = summary::rows(dir, &plan)?;
    let mut by_field: BTreeMap<String, BTreeMap<u64, Vec<Row>>> = BTreeMap::new();
    let (mut failed, mut undecided) = (Vec::new(), Vec::new());
    for row in rows {
        let Some(speed) = speed_of(&row) else {
            bail!("{}: job {} has no {SPEED_KEY} in its [grid] or [zip] cell", dir.display(), row.id);
        };
        if row.status != "ok" {
            failed.push(format!("{} ({} at {speed} m/s): {}", row.id, row.field, row.reason));
            continue;
        }
        if !residual(&row).is_finite() {
            undecided.push(format!("{} ({} at {speed} m/s)", row.id, row.field));
            continue;
        }
        by_field.entry(row.field.clone()).or_default().entry(speed.to_bits()).or_default().push(row);
    }
    Ok(Series { campaign: plan.campaign.clone(), planned: plan.jobs.len(), failed, undecided, by_field })
}

fn residual(row: &Row) -> f64 {
    row.metrics["residual_velocity_m_s"]
}

/// One simulated job as a point; the homogeneous jobs of one velocity are one run, so one point.
fn homogeneous_points(series: &Series) -> Vec<(f64, f64)> {
    series
        .by_field
        .get("homogeneous")
        .map(|m| m.iter().map(|(&bits, rows)| (f64::from_bits(bits), residual(&rows[0]))).collect())
        .unwrap_or_default()
}

/// Mean, sample standard deviation (NaN for one value), smallest and largest of non-empty `v`.
fn spread(v: &[f64]) -> (f64, f64, f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std =
        if v.len() > 1 { (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { f64::NAN };
    (mean, std, v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

/// A number with `digits` decimals, or "–" for NaN.
fn fixed(v: f64, digits: usize) -> String {
    if v.is_finite() { format!("{v:.digits$}") } else { "–".into() }
}

fn fit_line(name: &str, fit: &Result<RechtIpson, String>) -> String {
    match fit {
        Ok(f) => format!(
            "| {name} | {} | {} | {} | {} | {} – {} |\n",
            fixed(f.ballistic_limit_m_s, 1),
            fixed(f.a, 3),
            fixed(f.p, 2) + if f.p_at_bound { " (at its search bound: not pinned by the data)" } else { "" },
            fixed(f.rms_m_s, 1),
            fixed(f.highest_stop_m_s, 0),
            fixed(f.lowest_perforation_m_s, 0)
        ),
        Err(why) => format!("| {name} | no fit: {why} | | | | |\n"),
    }
}

/// The fitted curve sampled for the picture, from the limit to the largest striking velocity.
fn curve(fit: &RechtIpson, top: f64) -> Vec<(f64, f64)> {
    let lo = fit.ballistic_limit_m_s;
    (0..=200).map(|k| lo + (top - lo) * k as f64 / 200.0).map(|v| (v, fit.residual_velocity(v))).collect()
}

/// Compares `dir` (and the finer `convergence` campaign) with the experiment in `experiment_csv`,
/// draws `picture` and writes the generated section into `markdown` (created if missing; the text
/// outside the markers is kept). `picture_link` is how the Markdown file refers to the picture.
pub fn write_validation(
    dir: &Path,
    convergence: Option<&Path>,
    experiment_csv: &Path,
    markdown: &Path,
    picture: &Path,
    picture_link: &str,
) -> Result<()> {
    let experiment = read_experiment(experiment_csv)?;
    let series = load(dir)?;
    let homogeneous = homogeneous_points(&series);
    if homogeneous.is_empty() {
        bail!("{}: no homogeneous job has an ok result yet", dir.display());
    }
    let heterogeneous: Vec<(&String, &BTreeMap<u64, Vec<Row>>)> =
        series.by_field.iter().filter(|(f, _)| f.as_str() != "homogeneous").collect();
    let exp_at = |v: f64| experiment.iter().find(|p| (p.0 - v).abs() < 1e-9).map(|p| p.1);

    let mut md = format!("{BEGIN}\n\n");
    let committed: usize = series.by_field.values().flat_map(|m| m.values()).map(Vec::len).sum();
    let _ = writeln!(
        md,
        "Campaign `{}`: {committed} of {} jobs ok, {} with the rod still inside at the end time, {} failed, {} pending. Experiment: `{}`.\n",
        series.campaign,
        series.planned,
        series.undecided.len(),
        series.failed.len(),
        series.planned - committed - series.undecided.len() - series.failed.len(),
        experiment_csv.display()
    );
    md += "| V_s (m/s) | experiment V_r (m/s) | homogeneous V_r (m/s) | error | outcome (exp / sim) |";
    for (field, _) in &heterogeneous {
        let _ = write!(md, " {field}: n | mean ± std (m/s) | min – max (m/s) | perforated |");
    }
    md += "\n|---|---|---|---|---|";
    md += &"---|---|---|---|".repeat(heterogeneous.len());
    md += "\n";
    let outcome = |vr: f64| if vr > 0.0 { "perforates" } else { "stops" };
    let mut speeds: Vec<f64> = experiment.iter().map(|p| p.0).collect();
    speeds.extend(homogeneous.iter().map(|p| p.0).filter(|v| exp_at(*v).is_none()));
    speeds.sort_by(f64::total_cmp);
    for &vs in &speeds {
        let exp = exp_at(vs);
        let sim = homogeneous.iter().find(|p| p.0 == vs).map(|p| p.1);
        let error = match (exp, sim) {
            (Some(e), Some(s)) if e > 0.0 => format!("{:+.1} %", 100.0 * (s - e) / e),
            (Some(_), Some(s)) => format!("{s:+.1} m/s"),
            _ => "–".into(),
        };
        let outcomes = match (exp, sim) {
            (Some(e), Some(s)) => {
                format!("{} / {}{}", outcome(e), outcome(s), if outcome(e) == outcome(s) { "" } else { " **wrong**" })
            }
            _ => "–".into(),
        };
        let _ = write!(
            md,
            "| {vs:.0} | {} | {} | {error} | {outcomes} |",
            exp.map_or("–".into(), |v| fixed(v, 0)),
            sim.map_or("pending".into(), |v| fixed(v, 1))
        );
        for (_, by_speed) in &heterogeneous {
            match by_speed.get(&vs.to_bits()) {
                Some(rows) => {
                    let v: Vec<f64> = rows.iter().map(residual).collect();
                    let (mean, std, lo, hi) = spread(&v);
                    let _ = write!(
                        md,
                        " {} | {} ± {} | {} – {} | {} of {} |",
                        v.len(),
                        fixed(mean, 1),
                        fixed(std, 1),
                        fixed(lo, 1),
                        fixed(hi, 1),
                        v.iter().filter(|x| **x > 0.0).count(),
                        v.len()
                    );
                }
                None => md += " 0 | pending | | |",
            }
        }
        md += "\n";
    }

    // Recht-Ipson fits: the experiment, the homogeneous series, each heterogeneous field pooled and
    // per seed (the seeds' spread of the limit is the scatter heterogeneity gives it).
    md += "\nRecht-Ipson fits, V_r = a (V_s^p - V_bl^p)^(1/p), least squares over every point (stopped ones \
           as V_r = 0; p = 2 where fewer than three distinct striking velocities perforate; over the velocities committed so far):\n\n";
    md += "| series | V_bl (m/s) | a | p | rms (m/s) | bracket: highest stop – lowest perforation (m/s) |\n";
    md += "|---|---|---|---|---|---|\n";
    let exp_fit = ballistic::fit(&experiment);
    let hom_fit = ballistic::fit(&homogeneous);
    md += &fit_line("experiment", &exp_fit);
    md += &fit_line("homogeneous", &hom_fit);
    let mut pooled_fits = Vec::new();
    for (field, by_speed) in &heterogeneous {
        let pooled: Vec<(f64, f64)> = by_speed
            .iter()
            .flat_map(|(&bits, rows)| rows.iter().map(move |r| (f64::from_bits(bits), residual(r))))
            .collect();
        let fit = ballistic::fit(&pooled);
        md += &fit_line(&format!("{field}, all seeds pooled"), &fit);
        pooled_fits.push(fit);
        let mut per_seed: BTreeMap<usize, Vec<(f64, f64)>> = BTreeMap::new();
        for (&bits, rows) in by_speed.iter() {
            for r in rows {
                per_seed.entry(r.replicate).or_default().push((f64::from_bits(bits), residual(r)));
            }
        }
        // Only seeds run at every velocity of the field: a seed missing some would be fitted to others.
        let limits: Vec<f64> = per_seed
            .values()
            .filter(|p| p.len() == by_speed.len())
            .filter_map(|p| ballistic::fit(p).ok())
            .map(|f| f.ballistic_limit_m_s)
            .collect();
        if limits.len() > 1 {
            let (mean, std, lo, hi) = spread(&limits);
            let _ = writeln!(
                md,
                "| {field}, per seed ({} seeds run at every velocity) | {} ± {} (min {} – max {}) | | | | |",
                limits.len(),
                fixed(mean, 1),
                fixed(std, 1),
                fixed(lo, 1),
                fixed(hi, 1)
            );
        }
    }

    // Goals of the validation (issue 9): |error| <= 15 % where the rod perforates fast, and the
    // stop/perforate outcome right near the limit.
    md += "\nGoals: residual velocity within 15 % of the experiment at 434, 606, 749 and 1058 m/s; the outcome right \
           at 301 (stops) and 360 m/s (perforates).\n\n";
    for &(vs, e) in &experiment {
        let Some(s) = homogeneous.iter().find(|p| p.0 == vs).map(|p| p.1) else {
            continue;
        };
        let line = if [434.0, 606.0, 749.0, 1058.0].contains(&vs) {
            let err = (s - e) / e;
            format!("{vs:.0} m/s: {:+.1} % — {}", 100.0 * err, if err.abs() <= 0.15 { "met" } else { "**not met**" })
        } else if [301.0, 360.0].contains(&vs) {
            let right = (s > 0.0) == (e > 0.0);
            format!("{vs:.0} m/s: {} — {}", outcome(s), if right { "right" } else { "**wrong**" })
        } else {
            continue;
        };
        let _ = writeln!(md, "- {line}");
    }

    if let Some(fine_dir) = convergence {
        let fine = load(fine_dir)?;
        let fine_points = homogeneous_points(&fine);
        let _ = writeln!(
            md,
            "\nConvergence (`{}` against `{}`, homogeneous):\n\n| V_s (m/s) | V_r (m/s), this campaign | V_r (m/s), finer | difference |\n|---|---|---|---|",
            fine.campaign, series.campaign
        );
        for (vs, vf) in fine_points {
            let coarse = homogeneous.iter().find(|p| p.0 == vs).map(|p| p.1);
            let diff = coarse.map_or("–".into(), |c| {
                if vf > 0.0 { format!("{:+.1} %", 100.0 * (c - vf) / vf) } else { format!("{:+.1} m/s", c - vf) }
            });
            let _ = writeln!(
                md,
                "| {vs:.0} | {} | {} | {diff} |",
                coarse.map_or("pending".into(), |c| fixed(c, 1)),
                fixed(vf, 1)
            );
        }
    }
    if !series.failed.is_empty() {
        md += "\nFailed jobs:\n\n";
        for f in &series.failed {
            let _ = writeln!(md, "- {f}");
        }
    }
    if !series.undecided.is_empty() {
        md += "\nJobs whose rod was still inside at the end time (V_r not known; a longer end time decides them):\n\n";
        for f in &series.undecided {
            let _ = writeln!(md, "- {f}");
        }
    }

    // The picture: both series and their fits.
    let top = speeds.iter().copied().fold(0.0, f64::max);
    let mut drawn = vec![XySeries {
        label: "experiment (Hanchak et al. 1992)".into(),
        colour: plotters::style::RGBColor(0, 0, 0),
        mark: Mark::Squares(6),
        points: experiment.clone(),
    }];
    if let Ok(f) = &exp_fit {
        drawn.push(XySeries {
            label: format!("experiment, Recht-Ipson fit (V_bl {:.0} m/s)", f.ballistic_limit_m_s),
            colour: plotters::style::RGBColor(90, 90, 90),
            mark: Mark::Line(1),
            points: curve(f, top),
        });
    }
    drawn.push(XySeries {
        label: "simulation, homogeneous".into(),
        colour: plot::series_colour(0),
        mark: Mark::Dots(7),
        points: homogeneous.clone(),
    });
    if let Ok(f) = &hom_fit {
        drawn.push(XySeries {
            label: format!("homogeneous, Recht-Ipson fit (V_bl {:.0} m/s)", f.ballistic_limit_m_s),
            colour: plot::series_colour(0),
            mark: Mark::Line(2),
            points: curve(f, top),
        });
    }
    for (k, ((field, by_speed), fit)) in heterogeneous.iter().zip(&pooled_fits).enumerate() {
        let colour = plot::series_colour(k + 1);
        let points: Vec<(f64, f64)> = by_speed
            .iter()
            .flat_map(|(&bits, rows)| rows.iter().map(move |r| (f64::from_bits(bits), residual(r))))
            .collect();
        drawn.push(XySeries { label: format!("simulation, {field} (each seed)"), colour, mark: Mark::Dots(3), points });
        if let Ok(f) = fit {
            drawn.push(XySeries {
                label: format!("{field}, Recht-Ipson fit (V_bl {:.0} m/s)", f.ballistic_limit_m_s),
                colour,
                mark: Mark::Line(2),
                points: curve(f, top),
            });
        }
    }
    plot::write_picture(picture, |tmp| {
        plot::xy_chart(
            tmp,
            PLOT_SIZE,
            "Residual against striking velocity",
            ("striking velocity (m/s)", "residual velocity (m/s)"),
            &drawn,
        )
    })?;
    let _ = write!(md, "\n![Residual against striking velocity]({picture_link})\n\n{END}");

    super::markdown::write_section(markdown, BEGIN, END, &md)
}
