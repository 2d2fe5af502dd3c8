//! `heterosph simulate SCENE.toml [--out DIR] [--threads N] [--vtk-every N]`: one run of one scene.

use super::Outcome;
use crate::campaign::store::write_atomically;
use crate::metrics::{self, Metrics};
use crate::run::frames::{FrameWriter, Frames};
use crate::scene::Scene;
use crate::solver::{RunSummary, Simulation, StopReason};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output directory (default results/<scene name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads for the loops inside the run (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Write ParaView frames every N steps (and the first and last) to DIR/vtk/: particles.pvd and
    /// projectile.pvd, written while the run goes.
    #[arg(long, value_name = "N")]
    vtk_every: Option<u64>,
    /// The memory the run may use (16G, 512M, bytes; default the machine's): a scene estimated above
    /// it is refused before the setup.
    #[arg(long, value_name = "SIZE", value_parser = crate::run::memory::parse_size)]
    memory: Option<u64>,
}

/// The record of one run: what was run, with what, and how it ended.
#[derive(Serialize)]
struct ResultFile<'a> {
    tool: &'static str,
    version: &'static str,
    scene_name: &'a str,
    scene_path: String,
    scene: &'a crate::scene::file::SceneFile,
    /// Neighbour search, reference pair data and shape matrices (s).
    setup_wall_time_s: f64,
    #[serde(flatten)]
    summary: &'a RunSummary,
    metrics: &'a Metrics,
}

pub fn run(args: Args) -> Result<Outcome> {
    if args.threads == Some(0) {
        anyhow::bail!("--threads 0: must be at least 1");
    }
    if args.vtk_every == Some(0) {
        anyhow::bail!("--vtk-every 0: must be at least 1 (steps between frames)");
    }
    let scene = Scene::load(&args.scene)?;
    let budget = crate::run::memory::budget(args.memory);
    crate::run::memory::check(
        &args.scene.display().to_string(),
        &crate::run::memory::estimate(&scene),
        budget.as_ref(),
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    let out = args.out.unwrap_or_else(|| Path::new("results").join(&scene.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output directory {}", out.display()))?;
    let setup = scene.setup();
    let particles = setup.body.position.len();
    eprintln!("{}: {particles} particles, end time {:e} s", scene.name, scene.numerics.end_time);
    let frame_dir = out.join("vtk");
    let (setup_wall_time_s, summary, metrics, frames) =
        crate::run::with_threads(args.threads, || -> Result<(f64, RunSummary, Metrics, Option<Result<Frames>>)> {
            let started = std::time::Instant::now();
            let mut sim =
                Simulation::new(setup).with_context(|| format!("{}: cannot set up the run", args.scene.display()))?;
            let setup_time = started.elapsed().as_secs_f64();
            let mut writer = args.vtk_every.map(|every| FrameWriter::new(&scene, every, &frame_dir));
            let summary = match &mut writer {
                Some(Ok(w)) => sim.run_observed(None, None, &mut |s| w.observe(s)),
                _ => sim.run(),
            };
            let metrics = metrics::evaluate(&scene, &sim, &summary);
            // Reported after the result files are written: a frame that cannot be written loses no result.
            let frames = writer.map(|w| w.and_then(|w| w.finish(&sim)));
            Ok((setup_time, summary, metrics, frames))
        })??;
    let result = ResultFile {
        tool: "heterosph",
        version: env!("CARGO_PKG_VERSION"),
        scene_name: &scene.name,
        scene_path: args.scene.display().to_string(),
        scene: &scene.file,
        setup_wall_time_s,
        summary: &summary,
        metrics: &metrics,
    };
    let picture = out.join("damage.png");
    let title = format!("Damage D of {} at t = {:.0} us", scene.name, 1e6 * summary.simulated_time_s);
    crate::export::field_map::write_field_maps(
        &picture,
        &scene.lattice,
        &metrics.damage_field,
        (0.0, 1.0),
        &title,
        "damage D (1)",
    )
    .with_context(|| format!("cannot write {}", picture.display()))?;
    write_atomically(&out.join("history.csv"), crate::export::history::history_csv(&summary).as_bytes())?;
    let json = serde_json::to_string_pretty(&result).context("cannot encode result.json")?;
    write_atomically(&out.join("result.json"), json.as_bytes())?;
    eprintln!(
        "{}: setup {:.2} s; {} steps to t = {:.3e} s in {:.2} s ({:.1} ms/step, {:.3e} particle-steps/s on {} threads); max energy error {:.3} %; stop: {}",
        scene.name,
        setup_wall_time_s,
        summary.steps,
        summary.simulated_time_s,
        summary.wall_time_s,
        1e3 * summary.wall_time_s / summary.steps.max(1) as f64,
        summary.particle_steps_per_s,
        summary.threads,
        100.0 * summary.max_relative_energy_error,
        summary.stop_reason.describe()
    );
    let (t, per_step) = (&summary.phase_times, 1e3 / summary.steps.max(1) as f64);
    eprintln!(
        "{}: ms/step in bonds {:.2}, pass 1 (stress) {:.2}, pass 2 (pair forces) {:.2}, contact {:.2}, rest of the step {:.2}",
        scene.name,
        t.bonds_s * per_step,
        t.stress_s * per_step,
        t.pair_forces_s * per_step,
        t.contact_s * per_step,
        (t.step_s - t.bonds_s - t.stress_s - t.pair_forces_s - t.contact_s) * per_step,
    );
    eprintln!("{}", energy_partition_line(&scene.name, &summary));
    eprintln!("wrote {}", out.display());
    if let Some(frames) = frames {
        let frames = frames.with_context(|| {
            format!("--vtk-every {}: cannot write the frames in {}", args.vtk_every.unwrap_or(0), frame_dir.display())
        })?;
        eprintln!("{}: {} frames in {}", scene.name, frames.steps.len(), frame_dir.join("particles.pvd").display());
    }
    if let Some(p) = &metrics.projectile {
        let d = &metrics.damage;
        let fate = match p.outcome {
            crate::metrics::Fate::InsideAtEndTime => {
                format!(
                    "{} (moving at {:.1} m/s), residual velocity not known",
                    p.outcome.describe(),
                    p.final_axial_velocity_m_s
                )
            }
            _ => format!("{}, residual velocity {:.1} m/s", p.outcome.describe(), p.residual_velocity_m_s),
        };
        eprintln!(
            "{}: {fate}; damaged fraction {:.4}; cracks {}; asymmetry index {:.4}",
            scene.name, d.damaged_fraction_1, d.crack_count, metrics.symmetry.asymmetry_index
        );
    }
    Ok(match summary.stop_reason {
        StopReason::EndTime | StopReason::ProjectileExited | StopReason::ProjectileStopped => Outcome::Ok,
        StopReason::Diverged(_) | StopReason::Deadline => Outcome::Failed,
        StopReason::Interrupted => Outcome::Incomplete,
    })
}

/// Where the energy went, as shares of what the projectile lost (or of the initial energy without a
/// projectile): the partition of the ledger at the end of the run.
fn energy_partition_line(name: &str, summary: &RunSummary) -> String {
    let (first, e) = (summary.history.first().map(|s| s.energy), &summary.energy);
    let lost = first.map_or(0.0, |f| f.projectile_kinetic_j - e.projectile_kinetic_j);
    let (base, what) = if lost > 0.0 { (lost, "of the projectile's loss") } else { (e.initial_j, "of E0") };
    let p = &e.partition;
    let share = |x: f64| 100.0 * x / base;
    format!(
        "{name}: energy {base:.4e} J {what}: strain {:.1} %, plastic {:.1} %, compaction {:.1} %, fracture {:.1} %, \
         material residual {:.2} %; kinetic {:.1} % (fragments {:.1} %); hourglass {:.2} %, viscous {:.2} %; \
         rod spring {:.2} %, rod friction {:.2} %; particle spring {:.2} %, damping {:.2} %, friction {:.2} %; \
         balance error {:.3} %",
        share(p.strain_j),
        share(p.plastic_j),
        share(p.compaction_j),
        share(p.fracture_j),
        share(p.material_residual_j(e.internal_j)),
        share(e.kinetic_j),
        share(p.fragment_kinetic_j),
        share(e.hourglass_j),
        share(e.viscous_j),
        share(p.rod_spring_j),
        share(p.rod_friction_j),
        share(p.particle_spring_j),
        share(p.particle_damping_j),
        share(p.particle_friction_j),
        share(e.balance_error_j()),
    )
}
