//! A resolution study of a rod's perforation (`heterosph resolution`): the runs of a campaign that
//! varies the particle spacing at one or more striking velocities, each with its residual velocity,
//! its mean tunnelling force against cavity-expansion theory, its energy partition and its cost; per
//! velocity the observed order of convergence and the Richardson estimate of V_r at zero spacing
//! from the three finest spacings, with Celik et al.'s (2008) grid convergence index as its
//! uncertainty; and the picture of V_r against the spacing. Written into a Markdown file between two
//! markers, as `convergence` is.

use super::plot::{self, Mark, XySeries};
use crate::campaign::results::read_plan;
use crate::scene::Scene;
use crate::solver::summary::HistorySample;
use crate::solver::{Material, Nose, RunSummary};
use crate::stats::richardson;
use crate::store::record::JobStatus;
use crate::store::records::{Record, record};
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

pub const BEGIN: &str = "<!-- resolution:begin (written by `heterosph resolution`; edits here are overwritten) -->";
pub const END: &str = "<!-- resolution:end -->";
const PLOT_SIZE: (u32, u32) = (1100, 700);

/// The file in a results directory with each job's peak resident memory, one "INDEX KIB" a line
/// (`/usr/bin/time -f '%M'`, as scripts/reproduce/hanchak-resolution.sh writes it).
pub const PEAK_MEMORY_FILE: &str = "peak-rss-kib.txt";

/// One run.
#[derive(Clone, Debug)]
struct Run {
    speed_m_s: f64,
    spacing_m: f64,
    /// Spacings across the rod's diameter.
    across: f64,
    modelled: usize,
    whole: usize,
    ghosts: usize,
    steps: u64,
    wall_s: f64,
    peak_mib: Option<f64>,
    residual_m_s: f64,
    /// The mean tunnelling force over cavity expansion's (`tunnelling`).
    force_ratio: Option<f64>,
    /// The energy partition's terms, as shares of the rod's loss of kinetic energy.
    shares: [f64; 7],
    balance: f64,
}

const SHARES: [&str; 7] = ["plastic", "compaction", "fracture", "kinetic", "viscous", "hourglass", "contact"];

/// The rod's mean force while its tip is between two calibres into the slab and two calibres short
/// of the rear face (after the crater forms, before the rear scabs), over the tunnelling force of
/// Forrestal et al. (1994) with Frew et al.'s (1998) strength coefficient at the window's mean
/// speed: F = (pi d^2 / 4) (S f_c + N* rho V^2), S = 82.6 (f_c / 1 MPa)^-0.544, N* = (8 psi - 1) /
/// (24 psi^2) for an ogive of psi calibres (scripts/reproduce/tunnel-force.py, the same window).
fn tunnelling(scene: &Scene, history: &[HistorySample]) -> Option<f64> {
    let p = scene.projectile?;
    let (Nose::Ogive { crh }, Material::Concrete(c)) = (p.shape.nose, scene.material) else { return None };
    let d = 2.0 * p.shape.radius;
    let thickness = scene.lattice.counts[2] as f64 * scene.lattice.spacing;
    let front = history.first()?.projectile?.tip_m[2];
    let window: Vec<(f64, f64)> = history
        .iter()
        .filter_map(|h| h.projectile.map(|q| (h.time_s, q)))
        .filter(|(_, q)| (2.0 * d..=thickness - 2.0 * d).contains(&(front - q.tip_m[2])))
        .map(|(t, q)| (t, q.velocity_m_s[2]))
        .collect();
    let (&(t0, v0), &(t1, v1)) = (window.first()?, window.last()?);
    if t1 <= t0 {
        return None;
    }
    // The rod flies in -z: its speed falls as v_z rises towards 0.
    let force = p.mass * (v1 - v0) / (t1 - t0);
    let speed = 0.5 * (v0.abs() + v1.abs());
    let fc = c.compressive_strength;
    let s = 82.6 * (fc / 1e6).powf(-0.544);
    let n = (8.0 * crh - 1.0) / (24.0 * crh * crh);
    let theory = std::f64::consts::PI * d * d / 4.0 * (s * fc + n * scene.material.elastic().density * speed * speed);
    Some(force / theory)
}

fn shares(summary: &RunSummary) -> ([f64; 7], f64) {
    let (first, last) = (&summary.history[0].energy, &summary.energy);
    let loss = first.projectile_kinetic_j - last.projectile_kinetic_j;
    let p = &last.partition;
    let terms =
        [p.plastic_j, p.compaction_j, p.fracture_j, last.kinetic_j, last.viscous_j, last.hourglass_j, last.contact_j];
    (terms.map(|t| t / loss), last.relative_error())
}

/// Each job's peak memory (MiB) by plan index, where the file is there.
fn peak_memory(dir: &Path) -> Result<BTreeMap<usize, f64>> {
    let path = dir.join(PEAK_MEMORY_FILE);
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(BTreeMap::new()) };
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut words = l.split_whitespace();
            let parsed = (words.next().map(str::parse::<usize>), words.next().map(str::parse::<f64>));
            match parsed {
                (Some(Ok(index)), Some(Ok(kib))) => Ok((index, kib / 1024.0)),
                _ => bail!("{}: line {l:?}: expected a plan index and a peak in KiB", path.display()),
            }
        })
        .collect()
}

fn load(dir: &Path) -> Result<(String, usize, Vec<Run>, Vec<String>)> {
    let plan = read_plan(dir)?;
    let memory = peak_memory(dir)?;
    let (mut runs, mut failed) = (Vec::new(), Vec::new());
    for job in &plan.jobs {
        let r = match record(dir, &job.id, &plan.hash) {
            Record::Committed(r) => r,
            Record::Missing => continue,
            Record::Corrupt(path, why) => bail!("{}: {why}", path.display()),
        };
        let (Some(summary), Some(metrics), JobStatus::Ok) = (&r.summary, &r.metrics, r.status) else {
            failed.push(format!("{} ({})", job.id, r.reason()));
            continue;
        };
        let text = toml::to_string(&job.scene).context("the plan's scene does not serialise")?;
        let scene = Scene::parse(&text, &dir.join("plan.json"))
            .with_context(|| format!("job {}: its scene in the plan does not validate", job.id))?;
        let Some(spec) = scene.projectile else { bail!("job {}: the scene has no projectile", job.id) };
        let modelled = summary.discretisation.particles;
        let (whole, ghosts) = summary
            .symmetry
            .as_ref()
            .map_or((modelled, 0), |s| (s.multiplicity * s.modelled_particles, s.ghost_particles));
        let (shares, balance) = shares(summary);
        runs.push(Run {
            speed_m_s: spec.speed,
            spacing_m: scene.lattice.spacing,
            across: 2.0 * spec.shape.radius / scene.lattice.spacing,
            modelled,
            whole,
            ghosts,
            steps: summary.steps,
            wall_s: summary.wall_time_s,
            peak_mib: memory.get(&job.index).copied(),
            residual_m_s: metrics.projectile.map_or(f64::NAN, |p| p.residual_velocity_m_s),
            force_ratio: tunnelling(&scene, &summary.history),
            shares,
            balance,
        });
    }
    Ok((plan.campaign, plan.jobs.len(), runs, failed))
}

/// Writes the study's section of `markdown` and its picture from the results in `dir`.
pub fn write_resolution(dir: &Path, markdown: &Path, picture: &Path, picture_link: &str) -> Result<()> {
    let (campaign, planned, runs, failed) = load(dir)?;
    if runs.is_empty() {
        bail!("{}: no job has an ok result yet", dir.display());
    }
    let mut speeds: Vec<f64> = runs.iter().map(|r| r.speed_m_s).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let mut md = format!("{BEGIN}\n\n");
    let _ = writeln!(
        md,
        "Campaign `{campaign}`: {} of {planned} jobs ok, {} failed, {} pending. Particles: modelled / whole body \
         (a quarter model's whole body is four times its part); wall time on one thread; the energy terms are \
         shares of the rod's loss of kinetic energy.\n",
        runs.len(),
        failed.len(),
        planned - runs.len() - failed.len(),
    );
    let mut series = Vec::new();
    for (k, &speed) in speeds.iter().enumerate() {
        let mut group: Vec<&Run> = runs.iter().filter(|r| r.speed_m_s == speed).collect();
        group.sort_by(|a, b| b.spacing_m.total_cmp(&a.spacing_m));
        let _ = writeln!(md, "**{speed:.0} m/s**\n");
        md += "| spacing (mm) | across the rod | particles | ghosts | steps | wall (s) | peak memory (MiB) | V_r (m/s) | \
               tunnelling force / cavity expansion |";
        for name in SHARES {
            let _ = write!(md, " {name} |");
        }
        md += " balance error / E0 |\n";
        md += &"|---".repeat(10 + SHARES.len());
        md += "|\n";
        for r in &group {
            let _ = write!(
                md,
                "| {:.2} | {:.1} | {} / {} | {} | {} | {:.0} | {} | {:.1} | {} |",
                1e3 * r.spacing_m,
                r.across,
                r.modelled,
                r.whole,
                r.ghosts,
                r.steps,
                r.wall_s,
                r.peak_mib.map_or("–".into(), |m| format!("{m:.0}")),
                r.residual_m_s,
                r.force_ratio.map_or("–".into(), |f| format!("{f:.2}")),
            );
            for s in r.shares {
                let _ = write!(md, " {:.1} % |", 100.0 * s);
            }
            let _ = writeln!(md, " {:.1e} |", r.balance);
        }
        // Richardson from the three finest spacings.
        let finest: Vec<&&Run> = group.iter().rev().take(3).collect();
        let mut limit = None;
        if finest.len() == 3 {
            let points = [0, 1, 2].map(|i| (finest[i].spacing_m, finest[i].residual_m_s));
            let _ = write!(
                md,
                "\nV_r changes by {:+.1} and {:+.1} m/s from {:.2} to {:.2} to {:.2} mm. ",
                points[1].1 - points[2].1,
                points[0].1 - points[1].1,
                1e3 * points[2].0,
                1e3 * points[1].0,
                1e3 * points[0].0
            );
            match richardson::extrapolate(points) {
                Ok(r) => {
                    let u = richardson::uncertainty(&r, points[0].1, points[1].1);
                    // A residual velocity lies between 0 (the rod stops) and the striking velocity.
                    let admissible = (0.0..=speed).contains(&r.extrapolated);
                    let _ = writeln!(
                        md,
                        "Richardson: observed order p = {:.2}, V_r at zero spacing **{:.1} ± {:.1} m/s** (grid convergence \
                         index); the finest run is {:+.1} m/s from it.{}\n",
                        r.order,
                        r.extrapolated,
                        u,
                        points[0].1 - r.extrapolated,
                        if admissible {
                            ""
                        } else {
                            " Not a residual velocity (outside 0 to the striking velocity): the three spacings are not in \
                             the asymptotic range, and the estimate is not drawn."
                        }
                    );
                    if admissible {
                        limit = Some((r.extrapolated, u));
                    }
                }
                Err(why) => {
                    let _ = writeln!(md, "No Richardson estimate from the three finest spacings: {why}.\n");
                }
            }
        } else {
            let _ = writeln!(md, "\nNo Richardson estimate: {} spacing(s) have results.\n", group.len());
        }
        series.push(XySeries {
            label: format!("{speed:.0} m/s"),
            colour: plot::series_colour(k),
            mark: Mark::Line(2),
            points: group.iter().map(|r| (1e3 * r.spacing_m, r.residual_m_s)).collect(),
        });
        if let Some((value, u)) = limit {
            series.push(XySeries {
                label: format!("{speed:.0} m/s at zero spacing (± {u:.1})"),
                colour: plot::series_colour(k),
                mark: Mark::Squares(6),
                points: vec![(0.0, value)],
            });
        }
    }
    if !failed.is_empty() {
        md += "Failed jobs:\n\n";
        for f in &failed {
            let _ = writeln!(md, "- {f}");
        }
        md += "\n";
    }
    plot::write_picture(picture, |tmp| {
        plot::xy_chart(
            tmp,
            PLOT_SIZE,
            "Residual velocity against the particle spacing",
            ("spacing (mm)", "V_r (m/s)"),
            &series,
        )
    })?;
    let _ = write!(md, "![V_r against the particle spacing]({picture_link})\n\n{END}");
    super::markdown::write_section(markdown, BEGIN, END, &md)
}
