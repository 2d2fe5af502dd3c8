//! Speed against error: the runs of a campaign that varies the particle spacing, the time-step factor
//! and the kernel of one scene, each with its cost and its error against the finest run; the
//! Richardson estimate from the three finest spacings; the cheapest run whose residual velocity is
//! within 2 % of the converged value; and the picture of wall time against error. Written into a
//! Markdown file between two markers, as `validation` is.

use super::plot::{self, LabelledSeries};
use crate::campaign::results::read_plan;
use crate::scene::Scene;
use crate::solver::kernel::KernelKind;
use crate::stats::richardson::{self, Richardson};
use crate::store::record::JobStatus;
use crate::store::records::{Record, record};
use anyhow::{Context, Result, bail};
use std::fmt::Write;
use std::path::Path;

pub const BEGIN: &str = "<!-- convergence:begin (written by `heterosph convergence`; edits here are overwritten) -->";
pub const END: &str = "<!-- convergence:end -->";
pub const PLOT_SIZE: (u32, u32) = (1100, 760);

/// The residual velocity a cheaper run must reach, relative to the converged value.
pub const TARGET_ERROR: f64 = 0.02;

/// One run: what it varied, what it cost and what it gave.
#[derive(Clone, Debug)]
struct Run {
    spacing_m: f64,
    dt_safety: f64,
    kernel: KernelKind,
    particles: u64,
    steps: u64,
    threads: u64,
    wall_s: f64,
    stop: String,
    residual_m_s: f64,
    damaged_fraction: f64,
    /// The damaged volume per spacing, N dx^3 D_frac / dx (m^2): a crack band is one spacing wide, so
    /// the damaged fraction falls with the spacing by construction, and this, the crack area it
    /// stands for, is what can converge.
    band_area_m2: f64,
    /// The crack-symmetry index smoothed over the projectile's radius: the particle-level index
    /// counts particles, so it changes with the spacing by construction.
    asymmetry: f64,
    energy_error: f64,
}

impl Run {
    fn label(&self) -> String {
        format!("{:.3} mm, {}, C {}", 1e3 * self.spacing_m, kernel_name(self.kernel), self.dt_safety)
    }
}

/// A number a run gave.
type Quantity = fn(&Run) -> f64;

fn kernel_name(kernel: KernelKind) -> &'static str {
    match kernel {
        KernelKind::CubicSpline => "cubic spline",
        KernelKind::WendlandC2 => "Wendland C2",
    }
}

/// The ok runs of a results directory, and the ids of jobs committed as failed.
fn load(dir: &Path) -> Result<(String, usize, Vec<Run>, Vec<String>)> {
    let plan = read_plan(dir)?;
    let (mut runs, mut failed) = (Vec::new(), Vec::new());
    for job in &plan.jobs {
        let r = match record(dir, &job.id, &plan.hash) {
            Record::Committed(r) => r,
            Record::Missing => continue,
            Record::Corrupt(path, why) => anyhow::bail!("{}: {why}", path.display()),
        };
        let (Some(summary), Some(metrics), JobStatus::Ok) = (&r.summary, &r.metrics, r.status) else {
            failed.push(format!("{} ({})", job.id, r.reason()));
            continue;
        };
        let scene_text = toml::to_string(&job.scene).context("the plan's scene does not serialise")?;
        let scene = Scene::parse(&scene_text, &dir.join("plan.json"))
            .with_context(|| format!("job {}: its scene in the plan does not validate", job.id))?;
        let (particles, damaged_fraction) =
            (summary.discretisation.particles as f64, metrics.damage.damaged_fraction_1);
        let spacing_m = scene.lattice.spacing;
        runs.push(Run {
            spacing_m,
            dt_safety: scene.numerics.dt_safety,
            kernel: scene.numerics.kernel,
            particles: particles as u64,
            steps: summary.steps,
            threads: summary.threads as u64,
            wall_s: summary.wall_time_s,
            stop: summary.stop_reason.kind().to_string(),
            // NaN: not known (the rod was still inside at the end time).
            residual_m_s: metrics.projectile.map_or(f64::NAN, |p| p.residual_velocity_m_s),
            damaged_fraction,
            band_area_m2: damaged_fraction * particles * spacing_m * spacing_m,
            asymmetry: metrics.coarse_asymmetry_index,
            energy_error: summary.max_relative_energy_error,
        });
    }
    Ok((plan.campaign, plan.jobs.len(), runs, failed))
}

/// The reference: the finest spacing, then the smallest time-step factor, then the cubic spline.
fn reference(runs: &[Run]) -> Option<&Run> {
    runs.iter().min_by(|a, b| {
        a.spacing_m
            .total_cmp(&b.spacing_m)
            .then(a.dt_safety.total_cmp(&b.dt_safety))
            .then((a.kernel != KernelKind::CubicSpline).cmp(&(b.kernel != KernelKind::CubicSpline)))
    })
}

/// The three finest spacings run with the reference's kernel and time-step factor, finest first.
fn spacing_series<'a>(runs: &'a [Run], reference: &Run) -> Vec<&'a Run> {
    let mut series: Vec<&Run> =
        runs.iter().filter(|r| r.kernel == reference.kernel && r.dt_safety == reference.dt_safety).collect();
    series.sort_by(|a, b| a.spacing_m.total_cmp(&b.spacing_m));
    series.dedup_by(|a, b| a.spacing_m == b.spacing_m);
    series.truncate(3);
    series
}

fn relative(value: f64, reference: f64) -> f64 {
    (value - reference) / reference
}

fn percent(x: f64) -> String {
    if x.is_finite() { format!("{:+.2} %", 100.0 * x) } else { "–".into() }
}

/// Writes the speed/accuracy section of `markdown` and its picture from the results in `dir`.
pub fn write_convergence(dir: &Path, markdown: &Path, picture: &Path, picture_link: &str) -> Result<()> {
    let (campaign, planned, mut runs, failed) = load(dir)?;
    let Some(reference) = reference(&runs).cloned() else {
        bail!("{}: no job has an ok result yet", dir.display());
    };
    runs.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
    let error = |r: &Run| relative(r.residual_m_s, reference.residual_m_s).abs();
    // The speed/accuracy front: no other run is both cheaper and closer to the reference.
    let on_front = |r: &Run| !runs.iter().any(|o| o.wall_s < r.wall_s && error(o) <= error(r));

    let mut md = format!("{BEGIN}\n\n");
    let _ = writeln!(
        md,
        "Campaign `{campaign}`: {} of {planned} jobs ok, {} failed, {} pending. Errors are against the reference, \
         the finest run ({}); wall time is the solver's, on the threads shown.\n",
        runs.len(),
        failed.len(),
        planned - runs.len() - failed.len(),
        reference.label()
    );
    md += "| spacing (mm) | kernel | dt factor C | particles | steps | threads | wall (s) | particle-steps/s | \
           V_r (m/s) | V_r error | damaged fraction | its error | damaged volume / spacing (m^2) | its error | asymmetry (smoothed) | its difference | \
           max energy error / E0 | stop | on the front |\n";
    md += &"|---".repeat(19);
    md += "|\n";
    for r in &runs {
        let _ = writeln!(
            md,
            "| {:.3} | {} | {} | {} | {} | {} | {:.1} | {:.3e} | {:.2} | {} | {:.4} | {} | {:.4} | {} | {:.4} | {:+.4} | {:.1e} | {} | {} |",
            1e3 * r.spacing_m,
            kernel_name(r.kernel),
            r.dt_safety,
            r.particles,
            r.steps,
            r.threads,
            r.wall_s,
            (r.particles * r.steps) as f64 / r.wall_s,
            r.residual_m_s,
            percent(relative(r.residual_m_s, reference.residual_m_s)),
            r.damaged_fraction,
            percent(relative(r.damaged_fraction, reference.damaged_fraction)),
            r.band_area_m2,
            percent(relative(r.band_area_m2, reference.band_area_m2)),
            r.asymmetry,
            r.asymmetry - reference.asymmetry,
            r.energy_error,
            r.stop,
            if on_front(r) { "yes" } else { "" }
        );
    }

    // Richardson: the three finest spacings of the reference's kernel and time-step factor.
    let series = spacing_series(&runs, &reference);
    let mut converged_residual = (reference.residual_m_s, "the finest run (no Richardson estimate)".to_string());
    md += "\nRichardson extrapolation to zero spacing from the three finest spacings with the reference's \
           kernel and time-step factor (the observed order p of Celik et al. 2008; only where the three converge monotonically):\n\n";
    if series.len() < 3 {
        let _ = writeln!(md, "- not possible: {} spacing(s) with those settings have results", series.len());
    } else {
        md += "| quantity | values, finest first | order p | value at zero spacing | finest run's error |\n";
        md += "|---|---|---|---|---|\n";
        let quantities: [(&str, Quantity); 4] = [
            ("V_r (m/s)", |r| r.residual_m_s),
            ("damaged fraction", |r| r.damaged_fraction),
            ("damaged volume / spacing (m^2)", |r| r.band_area_m2),
            ("asymmetry (smoothed)", |r| r.asymmetry),
        ];
        for (k, (name, get)) in quantities.iter().enumerate() {
            let points = [0, 1, 2].map(|i| (series[i].spacing_m, get(series[i])));
            let values = points.iter().map(|p| format!("{:.4}", p.1)).collect::<Vec<_>>().join(", ");
            match richardson::extrapolate(points) {
                Ok(Richardson { order, extrapolated, .. }) => {
                    let _ = writeln!(
                        md,
                        "| {name} | {values} | {order:.2} | {extrapolated:.4} | {} |",
                        percent(relative(points[0].1, extrapolated))
                    );
                    if k == 0 {
                        converged_residual = (extrapolated, "the Richardson estimate".to_string());
                    }
                }
                Err(why) => {
                    let _ = writeln!(md, "| {name} | {values} | – | no estimate: {why} | – |");
                }
            }
        }
    }

    let (converged, source) = &converged_residual;
    let within: Vec<&Run> =
        runs.iter().filter(|r| relative(r.residual_m_s, *converged).abs() <= TARGET_ERROR).collect();
    let _ = write!(md, "\nConverged residual velocity: {converged:.2} m/s ({source}). ");
    match within.first() {
        Some(best) => {
            let _ = writeln!(
                md,
                "**The cheapest run within {:.0} % of it: {}**, {:.1} s on {} thread(s), V_r {:.2} m/s ({}); runs within it: {} of {}.",
                100.0 * TARGET_ERROR,
                best.label(),
                best.wall_s,
                best.threads,
                best.residual_m_s,
                percent(relative(best.residual_m_s, *converged)),
                within.len(),
                runs.len()
            );
        }
        None => {
            let _ = writeln!(md, "**No run is within {:.0} % of it.**", 100.0 * TARGET_ERROR);
        }
    }
    if !failed.is_empty() {
        md += "\nFailed jobs:\n\n";
        for f in &failed {
            let _ = writeln!(md, "- {f}");
        }
    }

    // The picture: wall time against the V_r error, log-log, one series per kernel; the reference
    // (error 0) has no place on a log axis and is named in the caption instead.
    let kernels = [KernelKind::CubicSpline, KernelKind::WendlandC2];
    let drawn: Vec<LabelledSeries> = kernels
        .iter()
        .enumerate()
        .map(|(k, &kernel)| LabelledSeries {
            label: kernel_name(kernel).to_string(),
            colour: plot::series_colour(k),
            points: runs
                .iter()
                .filter(|r| r.kernel == kernel && error(r) > 0.0)
                .map(|r| (r.wall_s, 100.0 * error(r), format!("{:.2} mm, C {}", 1e3 * r.spacing_m, r.dt_safety)))
                .collect(),
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    if !drawn.is_empty() {
        plot::write_picture(picture, |tmp| {
            plot::log_log_chart(
                tmp,
                PLOT_SIZE,
                "Speed against error: residual velocity",
                ("wall time (s)", "|V_r - V_r of the finest run| (%)"),
                &drawn,
                (100.0 * TARGET_ERROR, "2 %"),
            )
        })?;
        let _ = write!(
            md,
            "\n![Wall time against the residual velocity's error]({picture_link})\n\n(Log-log; the reference, \
             {}, is the zero of the error and is not drawn.)\n",
            reference.label()
        );
    }
    let _ = write!(md, "\n{END}");
    super::markdown::write_section(markdown, BEGIN, END, &md)
}
