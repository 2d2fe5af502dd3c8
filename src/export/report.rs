//! The campaign report: `report/` in a results directory, with PNG pictures of the ensemble and a
//! `report.md` that shows them beside the statistics table. Read from the committed result files
//! alone (as `export`): the projectile velocity of every job with the mean and 5-95 % band per field
//! type (Hušek et al. 2018, Fig. 8), the residual-velocity distribution, box plots of the asymmetry
//! index and the damaged fraction, damage maps of the extreme and median jobs (Fig. 7) and mass-factor
//! maps (Fig. 6). Failed jobs are counted and listed but drawn nowhere.

use super::plot::{self, CurveGroup, MapPanel};
use super::summary::{self, Row};
use crate::campaign::results::read_plan;
use crate::scene::{Lattice, Scene};
use crate::store::atomic::write_atomically;
use anyhow::{Context, Result, bail};
use std::fmt::Write;
use std::path::Path;

/// Picture sizes (pixels).
pub const VELOCITY_SIZE: (u32, u32) = (1500, 520);
pub const RESIDUAL_SIZE: (u32, u32) = (1500, 460);
pub const BOX_SIZE: (u32, u32) = (1500, 1140);
pub const DAMAGE_SIZE: (u32, u32) = (1500, 1300);
pub const MASS_FACTOR_SIZE: (u32, u32) = (1500, 480);

/// A picture of the report: its file name in `report/`, size and caption.
#[derive(Clone, Debug)]
pub struct Picture {
    pub file: String,
    pub size: (u32, u32),
    pub title: String,
    pub caption: String,
}

/// The groups the statistics make, field type x grid or zip point, in plan order, each with its ok
/// rows: "random" alone, or "random, projectile.speed_m_s=434.0" where the grid has more keys.
fn by_group(rows: &[Row]) -> Vec<(String, Vec<&Row>)> {
    let mut out: Vec<(String, Vec<&Row>)> = Vec::new();
    for r in rows {
        let point = crate::campaign::plan::point_label(&r.cell);
        let name = if point.is_empty() { r.field.clone() } else { format!("{}, {point}", r.field) };
        let k = match out.iter().position(|(g, _)| *g == name) {
            Some(k) => k,
            None => {
                out.push((name, Vec::new()));
                out.len() - 1
            }
        };
        if r.status == "ok" {
            out[k].1.push(r);
        }
    }
    out.retain(|(_, ok)| !ok.is_empty());
    out
}

/// Linear interpolation of a curve at x, holding its last value past its end (a job that stopped
/// early stopped because the projectile had left: it flies on at that speed).
fn value_at(curve: &[(f64, f64)], x: f64) -> f64 {
    match curve.iter().position(|p| p.0 >= x) {
        None => curve.last().map_or(f64::NAN, |p| p.1),
        Some(0) => curve[0].1,
        Some(k) => {
            let (a, b) = (curve[k - 1], curve[k]);
            a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
        }
    }
}

/// Mean and 5/95 % quantiles of the curves at the sample times of the longest one.
fn band(curves: &[Vec<(f64, f64)>]) -> Vec<(f64, f64, f64, f64)> {
    let end = |c: &Vec<(f64, f64)>| c.last().map_or(f64::NEG_INFINITY, |p| p.0);
    let Some(longest) = curves.iter().max_by(|a, b| end(a).total_cmp(&end(b))) else {
        return Vec::new();
    };
    longest
        .iter()
        .map(|&(x, _)| {
            let mut values: Vec<f64> = curves.iter().map(|c| value_at(c, x)).collect();
            values.sort_by(f64::total_cmp);
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            (x, mean, crate::stats::quantile(&values, 0.05), crate::stats::quantile(&values, 0.95))
        })
        .collect()
}

/// What the report needs of one job beyond its summary row: its lattice, damage and mass factors.
struct JobFields {
    lattice: Lattice,
    damage: Vec<f64>,
    mass_factor: Vec<f64>,
}

fn job_fields(dir: &Path, row: &Row) -> Result<JobFields> {
    let path = dir.join("jobs").join(&row.id).join("result.json");
    let record = crate::store::record::read(&path)?;
    let file = toml::Value::Table(record.scene)
        .try_into()
        .with_context(|| format!("{}: the job's scene does not parse", path.display()))?;
    let scene = Scene::validate(file, &row.id).with_context(|| format!("{}: the job's scene", path.display()))?;
    let Some(metrics) = record.metrics else {
        bail!("{}: the job has no metrics (status {})", path.display(), row.status)
    };
    let damage = metrics.damage_field;
    if damage.len() != scene.lattice.len() {
        bail!(
            "{}: metrics.damage_field has {} values, the scene's lattice {} particles",
            path.display(),
            damage.len(),
            scene.lattice.len()
        );
    }
    // The mass factors are not stored; the field is a pure function of the scene and its seed.
    let weights = scene.heterogeneity.is_some_and(|h| h.channel != crate::heterogeneity::Channel::Strength);
    let mass_factor = match scene.field() {
        Some(field) if weights => field.factor,
        _ => vec![1.0; scene.lattice.len()],
    };
    Ok(JobFields { lattice: scene.lattice, damage, mass_factor })
}

/// Front face (z max, struck), mid-depth section and rear face (z min) of a field, as map panels in
/// mm, x right and y up as seen from the front.
fn face_panels<'a>(fields: &'a JobFields, values: &'a [f64], range: (f64, f64)) -> Vec<MapPanel<'a>> {
    let l = &fields.lattice;
    let [nx, ny, nz] = l.counts;
    let span = if range.1 > range.0 { range.1 - range.0 } else { 1.0 };
    [("front face", nz - 1), ("mid-depth section", nz / 2), ("rear face", 0)]
        .into_iter()
        .map(|(name, iz)| MapPanel {
            caption: format!("{name} (layer {} of {nz} from the front)", nz - iz),
            axes: ("x (mm)", "y (mm)"),
            origin: (1e3 * l.origin[0], 1e3 * l.origin[1]),
            cell: 1e3 * l.spacing,
            counts: (nx, ny),
            value: Box::new(move |ix, iy| (values[l.index([ix, iy, iz])] - range.0) / span),
        })
        .collect()
}

/// Writes `path` through a temporary PNG beside it, so that a reader never sees a partial picture
/// and a failed one leaves nothing.
fn atomic_png(path: &Path, draw: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    crate::store::atomic::write_atomically_with(path, |tmp| {
        draw(tmp).with_context(|| format!("cannot draw {}", path.display()))
    })
}

fn file_stem(field: &str) -> String {
    field.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect()
}

/// Writes `dir/report/`: every picture and report.md. Returns the pictures.
pub fn write_report(dir: &Path) -> Result<Vec<Picture>> {
    let plan = read_plan(dir)?;
    let rows = summary::rows(dir, &plan)?;
    let groups = by_group(&rows);
    if groups.is_empty() {
        bail!(
            "{}: no job has a committed ok result yet ({} of {} committed)",
            dir.display(),
            rows.len(),
            plan.jobs.len()
        );
    }
    let out = dir.join("report");
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut pictures = Vec::new();

    let velocity = Picture {
        file: "velocity.png".into(),
        size: VELOCITY_SIZE,
        title: "Projectile velocity against time".into(),
        caption: "Projectile speed along its axis (m/s) against time (µs), one panel per field type and grid point: every job as a \
                  thin grey line, the ensemble mean bold and the 5-95 % band shaded (quantiles over the jobs at \
                  each sample time; a job that stopped early, once the projectile had left, holds its last speed)."
            .into(),
    };
    let curves: Vec<CurveGroup> = groups
        .iter()
        .map(|(field, ok)| {
            let curves: Vec<Vec<(f64, f64)>> = ok
                .iter()
                .map(|r| r.history.iter().filter(|h| h[1].is_finite()).map(|h| (1e6 * h[0], h[1])).collect())
                .collect();
            CurveGroup { name: field.clone(), band: band(&curves), curves }
        })
        .collect();
    atomic_png(&out.join(&velocity.file), |p| {
        plot::curve_panels(p, velocity.size, &velocity.title, ("time t (µs)", "projectile velocity V (m/s)"), &curves)
    })?;
    pictures.push(velocity);

    let metric = |ok: &[&Row], name: &str| -> Vec<f64> { ok.iter().map(|r| r.metrics[name]).collect() };
    let residual = Picture {
        file: "residual_velocity.png".into(),
        size: RESIDUAL_SIZE,
        title: "Residual velocity per field type and grid point".into(),
        caption: "Distribution of the residual velocity V_r (m/s; 0 when the projectile did not perforate): \
                  histogram over ten equal bins shared by the panels, each job marked below the axis."
            .into(),
    };
    let values: Vec<(String, Vec<f64>)> =
        groups.iter().map(|(f, ok)| (f.clone(), metric(ok, "residual_velocity_m_s"))).collect();
    atomic_png(&out.join(&residual.file), |p| {
        plot::histogram_panels(p, residual.size, &residual.title, "residual velocity V_r (m/s)", &values, 10)
    })?;
    pictures.push(residual);

    let boxes = Picture {
        file: "symmetry_damage_boxplots.png".into(),
        size: BOX_SIZE,
        title: "Crack asymmetry and damaged fraction per field type and grid point".into(),
        caption: "Box plots per field type and grid point: the D4 asymmetry index A of the damage field (dimensionless, 0 for a \
                  perfectly symmetric pattern) at the particle level and smoothed over the projectile's radius, \
                  and the damaged volume fraction (D >= 0.9 or deleted). Box: quartiles; bar: median; whiskers: \
                  smallest and largest job; dots: the jobs."
            .into(),
    };
    let panel = |name: &str| groups.iter().map(|(f, ok)| (f.clone(), metric(ok, name))).collect::<Vec<_>>();
    let panels = [
        ("asymmetry index A (1)", panel("asymmetry_index_1")),
        ("smoothed asymmetry index (1)", panel("coarse_asymmetry_index_1")),
        ("damaged fraction (1)", panel("damaged_fraction_1")),
    ];
    atomic_png(&out.join(&boxes.file), |p| plot::box_panels(p, boxes.size, &boxes.title, &panels))?;
    pictures.push(boxes);

    for (group, ok) in &groups {
        // Least damaged, median and most damaged job by damaged fraction (ties by plan order).
        let mut ranked = ok.clone();
        ranked.sort_by(|a, b| {
            a.metrics["damaged_fraction_1"].total_cmp(&b.metrics["damaged_fraction_1"]).then(a.index.cmp(&b.index))
        });
        let chosen = [
            ("least damaged", ranked[0]),
            ("median", ranked[(ranked.len() - 1) / 2]),
            ("most damaged", ranked[ranked.len() - 1]),
        ];
        let fields: Vec<JobFields> = chosen.iter().map(|(_, r)| job_fields(dir, r)).collect::<Result<_>>()?;
        let labels: Vec<String> = chosen
            .iter()
            .map(|(role, r)| {
                format!(
                    "{role}: job #{} {} ({:.2} % damaged, V_r {:.1} m/s)",
                    r.index,
                    r.id,
                    100.0 * r.metrics["damaged_fraction_1"],
                    r.metrics["residual_velocity_m_s"]
                )
            })
            .collect();
        let damage = Picture {
            file: format!("damage_{}.png", file_stem(group)),
            size: DAMAGE_SIZE,
            title: format!("Damage D, {group}: least damaged, median and most damaged job"),
            caption: format!(
                "Damage D (0 intact, 1 cracked) of the {group} jobs with the smallest, median and largest damaged \
                 fraction (of {} ok jobs; with fewer than three, rows repeat): the front (struck) face, the \
                 mid-depth section and the rear face, x and y in mm as seen from the front.",
                ok.len()
            ),
        };
        let map_rows: Vec<(String, Vec<MapPanel>)> =
            fields.iter().zip(labels).map(|(f, label)| (label, face_panels(f, &f.damage, (0.0, 1.0)))).collect();
        atomic_png(&out.join(&damage.file), |p| {
            plot::map_rows(p, damage.size, &damage.title, &map_rows, (0.0, 1.0), "damage D (1)")
        })?;
        pictures.push(damage);

        let median = &fields[1];
        let range = plot::range(median.mass_factor.iter().copied(), 0.05);
        let mass = Picture {
            file: format!("mass_factor_{}.png", file_stem(group)),
            size: MASS_FACTOR_SIZE,
            title: format!("Mass factor, {group} (median job #{})", chosen[1].1.index),
            caption: format!(
                "Mass factor m_i / (rho dx^3) of the median job #{} of {group} (seed {}), colour scale \
                 {:.3} to {:.3}: front face, mid-depth section and rear face, x and y in mm.",
                chosen[1].1.index, chosen[1].1.seed_hex, range.0, range.1
            ),
        };
        let map_rows = [(
            format!("median job #{} {} (seed {})", chosen[1].1.index, chosen[1].1.id, chosen[1].1.seed_hex),
            face_panels(median, &median.mass_factor, range),
        )];
        atomic_png(&out.join(&mass.file), |p| {
            plot::map_rows(p, mass.size, &mass.title, &map_rows, range, "mass factor (1)")
        })?;
        pictures.push(mass);
    }

    let analysis = crate::campaign::analysis::of_results(dir)?;
    let stats = summary::statistics(&rows, &analysis);
    let markdown = report_markdown(&plan.campaign, &plan.description, &rows, &stats, plan.jobs.len(), &pictures);
    write_atomically(&out.join("report.md"), markdown.as_bytes())?;
    Ok(pictures)
}

/// A number in a table: four significant digits, exponent form outside [1e-3, 1e5).
pub(super) fn number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) { format!("{:.4}", v) } else { format!("{v:.3e}") }
}

fn report_markdown(
    campaign: &str,
    description: &str,
    rows: &[Row],
    stats: &crate::stats::Statistics,
    planned: usize,
    pictures: &[Picture],
) -> String {
    let failed: Vec<&Row> = rows.iter().filter(|r| r.status != "ok").collect();
    let mut md = format!("# Campaign report: {campaign}\n\n");
    let _ = writeln!(
        md,
        "{description}: {} committed ({} ok, {} failed), {} pending. Written by `heterosph report` from the result \
         files; failed jobs are listed below and drawn nowhere.\n",
        rows.len(),
        rows.len() - failed.len(),
        failed.len(),
        planned - rows.len()
    );
    for p in pictures {
        let _ = writeln!(md, "## {}\n\n![{}]({})\n\n*{}*\n", p.title, p.title, p.file, p.caption);
    }
    md += &super::report_stats::markdown(stats);
    md += "## Jobs\n\n| # | job id | field | point | replicate | seed | status | outcome | V_r (m/s) | damaged fraction | asymmetry A | reason |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.index,
            r.id,
            r.field,
            crate::campaign::plan::point_label(&r.cell),
            r.replicate,
            r.seed_hex,
            r.status,
            r.outcome.replace('_', " "),
            // A failed job's numbers were not computed: the summary's NaN, shown as such.
            number(if r.status == "ok" { r.metrics["residual_velocity_m_s"] } else { f64::NAN }),
            number(if r.status == "ok" { r.metrics["damaged_fraction_1"] } else { f64::NAN }),
            number(if r.status == "ok" { r.metrics["asymmetry_index_1"] } else { f64::NAN }),
            r.reason.replace('|', "/")
        );
    }
    md
}
