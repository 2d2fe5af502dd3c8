//! `heterosph fields SCENE.toml [--field TYPE] [--seed S] [--out DIR]`: the heterogeneity field of a
//! scene as pictures and numbers, to look at before simulating.

use super::Outcome;
use crate::heterogeneity::FieldType;
use crate::scene::Scene;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The scene file (TOML) with a [heterogeneity] section.
    scene: PathBuf,
    /// Field type, overriding the scene's (homogeneous, random, depth_projection, laminar_projection,
    /// transition_layer).
    #[arg(long, value_parser = parse_field)]
    field: Option<FieldType>,
    /// Seed, overriding the scene's.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory (default results/<scene name>/fields/).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn parse_field(text: &str) -> Result<FieldType, String> {
    serde_json::from_value(serde_json::Value::String(text.into())).map_err(|_| {
        format!("'{text}': expected homogeneous, random, depth_projection, laminar_projection or transition_layer")
    })
}

#[derive(Serialize)]
struct FieldReport<'a> {
    scene: &'a str,
    spec: &'a crate::heterogeneity::FieldSpec,
    #[serde(flatten)]
    field: &'a crate::heterogeneity::Field,
    /// The colour range of mass_factor.png (low, high).
    picture_range: (f64, f64),
}

pub fn run(args: Args) -> Result<Outcome> {
    let scene = Scene::load(&args.scene)?;
    let Some(mut spec) = scene.heterogeneity else {
        bail!(
            "{}: the scene has no [heterogeneity] section; add one (field, distribution, amplitude, ...)",
            args.scene.display()
        );
    };
    spec.field = args.field.unwrap_or(spec.field);
    spec.seed = args.seed.unwrap_or(spec.seed);
    let field = crate::heterogeneity::sample(&spec, &scene.lattice);
    let out = args.out.unwrap_or_else(|| Path::new("results").join(&scene.name).join("fields"));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let stem = format!("{}-{}-seed{}", scene.name, crate::scene::file_name(&spec.field), spec.seed);
    let range =
        (field.selected_moments.min.min(field.renormalisation), field.selected_moments.max.max(field.renormalisation));
    let picture = out.join(format!("{stem}-mass-factor.png"));
    let name = crate::scene::file_name(&spec.field);
    let title = format!("Mass factor, {} field {name}, seed {}", scene.name, spec.seed);
    crate::export::field_map::write_field_maps(
        &picture,
        &scene.lattice,
        &field.factor,
        range,
        &title,
        "mass factor m / (rho dx^3) (1)",
    )
    .with_context(|| format!("cannot write {}", picture.display()))?;
    if field.grains.is_some() {
        let phases: Vec<f64> = field.phase.iter().map(|&p| p as f64 / 2.0).collect();
        let picture = out.join(format!("{stem}-phases.png"));
        let title =
            format!("Phases, {} field {name}, seed {}: paste 0, transition layer 0.5, grain 1", scene.name, spec.seed);
        crate::export::field_map::write_field_maps(&picture, &scene.lattice, &phases, (0.0, 1.0), &title, "phase (1)")
            .with_context(|| format!("cannot write {}", picture.display()))?;
    }
    let report = FieldReport { scene: &scene.name, spec: &spec, field: &field, picture_range: range };
    let json = out.join(format!("{stem}.json"));
    crate::store::atomic::write_atomically(&json, serde_json::to_string_pretty(&report)?.as_bytes())
        .with_context(|| format!("cannot write {}", json.display()))?;
    eprintln!(
        "{}: {} seed {}: {:.1} % of the particles selected, factors {:.4}..{:.4} (mean {:.4}); wrote {} and {}",
        scene.name,
        crate::scene::file_name(&spec.field),
        spec.seed,
        100.0 * field.selected_particle_fraction,
        range.0,
        range.1,
        field.selected_moments.mean,
        picture.display(),
        json.display()
    );
    Ok(Outcome::Ok)
}
