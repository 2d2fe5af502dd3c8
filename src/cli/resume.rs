//! `heterosph resume DIR [--retry-failed] [--threads N]`: runs the jobs of a recorded plan that have no
//! committed result. Refuses when the campaign file changed since the plan was written.

use super::Outcome;
use super::submit::Run;
use crate::campaign::spec::Output;
use crate::campaign::store::Store;
use crate::campaign::{Campaign, plan};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory.
    dir: PathBuf,
    /// Run the failed jobs again too (same seeds).
    #[arg(long)]
    retry_failed: bool,
    #[arg(long)]
    threads: Option<usize>,
    /// Wall-clock limit per job (s).
    #[arg(long)]
    job_deadline_s: Option<f64>,
}

pub fn run(args: Args) -> Result<Outcome> {
    let store = Store::open(&args.dir, None)?;
    let plan = crate::campaign::store::read_plan(&args.dir)?;
    // The campaign file the plan came from: if it is still there and now expands differently, refuse.
    let source = recorded_campaign_path(&args.dir);
    let campaign_path = source.clone().unwrap_or_else(|| args.dir.join("campaign.toml"));
    // The output settings may change between runs (they are not part of the job key): those of the
    // campaign file if it is still there, else those of the copy.
    let mut output = None;
    if let Some(path) = source.filter(|p| p.exists()) {
        let campaign = Campaign::load(&path)?;
        let now = plan::expand(&campaign).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if now.hash != plan.hash {
            bail!(
                "{}: {} changed since the plan was written (plan: {}; now: {}); submit it to a new directory, or restore it",
                args.dir.display(),
                path.display(),
                plan.description,
                now.description
            );
        }
        output = Some(campaign.output);
    }
    let output = match output {
        Some(o) => o,
        None => {
            let copy = args.dir.join("campaign.toml");
            let text = std::fs::read_to_string(&copy).with_context(|| format!("cannot read {}", copy.display()))?;
            Output::of_campaign_text(&text, &copy)?
        }
    };
    output.check(&plan).map_err(|e| anyhow::anyhow!("{}: {e}", campaign_path.display()))?;
    let run = Run { campaign_path: &campaign_path, threads: args.threads, deadline_s: args.job_deadline_s };
    super::submit::run_pending(&store, &plan, &run, &output, args.retry_failed)
}

/// The campaign file named by the directory's manifest.json, or by a shard's manifest when only shards
/// ran there (all shards name the same file: they share the plan).
fn recorded_campaign_path(dir: &Path) -> Option<PathBuf> {
    let mut manifests = vec![dir.join("manifest.json")];
    let mut shards: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("manifest-shard-")))
        .collect();
    shards.sort();
    manifests.extend(shards);
    manifests.iter().find_map(|path| {
        let text = std::fs::read_to_string(path).ok()?;
        let manifest: serde_json::Value = serde_json::from_str(&text).ok()?;
        manifest["campaign_path"].as_str().map(PathBuf::from)
    })
}
