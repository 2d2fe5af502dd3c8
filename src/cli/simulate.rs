//! `heterosph simulate SCENE.toml [--out DIR] [--threads N] [--job-deadline-s S] [--memory SIZE]
//! [--vtk-every N [--vtk-whole-body]]`: one run of one scene, a campaign of one job (`run::job`): its record is a job's.

use super::Outcome;
use super::run_flags::{RunFlags, at_least_one};
use crate::run::job;
use crate::run::progress::RunProgress;
use crate::scene::Scene;
use crate::solver::{RunSummary, StopReason};
use crate::store::atomic::write_atomically;
use crate::store::record::RunRecord;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output directory (default results/<scene name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    flags: RunFlags,
    /// Write ParaView frames every N steps (and the first and last) to DIR/vtk/: particles.pvd and
    /// projectile.pvd, written while the run goes.
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    vtk_every: Option<usize>,
    /// Frames of a model cut at mirror planes show the whole body, unfolded (default: the part
    /// modelled).
    #[arg(long, requires = "vtk_every")]
    vtk_whole_body: bool,
}

pub fn run(args: Args) -> Result<Outcome> {
    // Validated here, with the file's own lines in any error; the run reads the same table again.
    let scene = Scene::load(&args.scene)?;
    let text = std::fs::read_to_string(&args.scene).with_context(|| format!("cannot read {}", args.scene.display()))?;
    let table: toml::Table =
        toml::from_str(&text).with_context(|| format!("{} does not parse", args.scene.display()))?;
    // A campaign of one job: the run, its record and its files are a campaign job's.
    let plan = crate::campaign::plan::of_scene(&scene.name, table, &args.scene)?;
    let job = &plan.jobs[0];
    let budget = crate::run::memory::budget(args.flags.memory);
    crate::run::memory::check(
        &args.scene.display().to_string(),
        &crate::run::memory::estimate(&scene),
        budget.as_ref(),
    )?;
    crate::run::interrupt::install().context("cannot install the signal handlers")?;
    let out = args.out.unwrap_or_else(|| Path::new("results").join(&scene.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output directory {}", out.display()))?;
    let mirrored = match scene.symmetry.multiplicity() {
        1 => String::new(),
        m => format!(
            " modelled (symmetry planes {}; the whole body has {})",
            scene.symmetry.names().join(", "),
            m * scene.lattice.len()
        ),
    };
    eprintln!(
        "{}: {} particles{mirrored}, end time {:e} s; job {}",
        scene.name,
        scene.lattice.len(),
        scene.numerics.end_time,
        job.id
    );
    let frame_dir = out.join("vtk");
    let progress = RunProgress::standalone(scene.name.clone());
    let options = job::Options {
        deadline_s: args.flags.job_deadline_s,
        frames: args.vtk_every.map(|every| (every as u64, frame_dir.as_path(), args.vtk_whole_body)),
        progress: Some(&progress),
    };
    let started = std::time::Instant::now();
    let ran = crate::run::with_threads(args.flags.threads, || job::run(job, &args.scene, options))?;
    let wall_time_s = started.elapsed().as_secs_f64();
    drop(progress);
    if job::interrupted(&ran) {
        eprintln!("{}: interrupted; nothing written", scene.name);
        return Ok(Outcome::Incomplete);
    }
    let run = match &ran {
        Ok(run) => run,
        Err(failure) => anyhow::bail!("{}: cannot set up the run: {}", args.scene.display(), failure.describe()),
    };
    let record = RunRecord::new(job, &plan.hash, job::outcome(&ran, args.flags.job_deadline_s, wall_time_s), None);
    let (summary, metrics) = (&run.summary, &run.metrics);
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
    write_atomically(&out.join("history.csv"), crate::export::history::history_csv(summary).as_bytes())?;
    let json = serde_json::to_string_pretty(&record).context("cannot encode result.json")?;
    write_atomically(&out.join("result.json"), json.as_bytes())?;
    eprintln!(
        "{}: setup {:.2} s; {} steps to t = {:.3e} s in {:.2} s ({:.1} ms/step, {:.3e} particle-steps/s on {} threads); max energy error {:.3} %; stop: {}",
        scene.name,
        run.setup_wall_time_s,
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
    eprintln!("{}", energy_partition_line(&scene.name, summary));
    eprintln!("wrote {}", out.display());
    if let Some(why) = &run.frame_error {
        anyhow::bail!(
            "--vtk-every {}: cannot write the frames in {}: {why}",
            args.vtk_every.unwrap_or(0),
            frame_dir.display()
        );
    }
    if args.vtk_every.is_some() {
        eprintln!("{}: frames in {}", scene.name, frame_dir.join("particles.pvd").display());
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
