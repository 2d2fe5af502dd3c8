//! `heterosph resume DIR [--retry-failed] [--threads N] [--job-deadline-s S] [--memory SIZE]`: runs the jobs of a recorded plan that have no
//! committed result. Refuses when the campaign file changed since the plan was written.

use super::Outcome;
use super::run_flags::RunFlags;
use super::submit::Run;
use crate::campaign::results::Store;
use crate::campaign::spec::Output;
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
    #[command(flatten)]
    flags: RunFlags,
}

pub fn run(args: Args) -> Result<Outcome> {
    // The plan first: a directory without one (a misspelled path) is refused before anything is
    // created in it.
    let plan = crate::campaign::results::read_plan(&args.dir)?;
    let store = Store::open(&args.dir, None)?;
    // The campaign file the plan came from: if it is still there and now expands differently,
    // refuse, naming the keys that changed since the directory's copy was made.
    let copy = args.dir.join("campaign.toml");
    let copy_text = std::fs::read_to_string(&copy).with_context(|| format!("cannot read {}", copy.display()))?;
    let source = recorded_campaign_path(&args.dir);
    let campaign_path = source.clone().unwrap_or_else(|| copy.clone());
    // The output settings may change between runs (they are not part of the job key): those of the
    // campaign file if it is still there, else those of the copy.
    let mut output = None;
    // Whether the campaign file, checked against the plan just below, is the copy's text.
    let mut same_text = false;
    if let Some(path) = source.filter(|p| p.exists()) {
        let campaign = Campaign::load(&path)?;
        let now = plan::expand(&campaign)?;
        if now.hash != plan.hash {
            let keys = changed_keys(&copy_text, &campaign.text);
            let changed = if keys.is_empty() {
                "no key differs from the copy in the directory".to_string()
            } else {
                format!("changed: {}", keys.join(", "))
            };
            bail!(
                "{}: {} changed since the plan was written ({changed}; plan: {}; now: {}); submit it to a new directory, or restore it",
                args.dir.display(),
                path.display(),
                plan.description,
                now.description
            );
        }
        output = Some(campaign.output);
        same_text = campaign.text == copy_text;
    }
    if !same_text {
        check_copy(&copy, &copy_text, &campaign_path, &plan)?;
    }
    let output = match output {
        Some(o) => o,
        None => Output::of_campaign_text(&copy_text, &copy)?,
    };
    output.check(&plan, &campaign_path)?;
    super::submit::run_pending(
        &store,
        &plan,
        &Run { campaign_path: &campaign_path, flags: args.flags },
        &output,
        args.retry_failed,
    )
}

/// The directory's campaign.toml is the record of its plan: an edit that changes what it expands to
/// is refused (it was ignored). Its relative scene paths are those of the campaign file it copies,
/// so it is expanded from there; where that cannot be done (the scenes moved), resume says so and
/// goes on from plan.json, which holds every job's resolved scene.
fn check_copy(copy: &Path, copy_text: &str, campaign_path: &Path, plan: &crate::campaign::Plan) -> Result<()> {
    let expanded = Campaign::parse(copy_text, campaign_path).and_then(|c| plan::expand(&c));
    match expanded {
        Ok(now) if now.hash != plan.hash => {
            let planned: std::collections::BTreeSet<&str> = plan.jobs.iter().map(|j| j.id.as_str()).collect();
            let differ = now.jobs.iter().filter(|j| !planned.contains(j.id.as_str())).count();
            bail!(
                "{}: edited since the plan was written: it now expands to {} ({differ} jobs not in the plan: {}). \
                 It is the record of this directory's plan: restore it, or submit the edited campaign to a new directory",
                copy.display(),
                now.description,
                plan.description
            )
        }
        Ok(_) => Ok(()),
        Err(why) => {
            crate::run::log::line(&format!(
                "{}: cannot be checked against the plan ({why}); the jobs come from plan.json",
                copy.display()
            ));
            Ok(())
        }
    }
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

/// The dotted keys whose values differ between two campaign texts (empty if either does not parse).
fn changed_keys(a: &str, b: &str) -> Vec<String> {
    fn walk(prefix: &str, a: Option<&toml::Value>, b: Option<&toml::Value>, out: &mut Vec<String>) {
        match (a, b) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
                for k in keys {
                    let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    walk(&path, x.get(k), y.get(k), out);
                }
            }
            (x, y) if x != y => out.push(prefix.to_string()),
            _ => {}
        }
    }
    let (Ok(a), Ok(b)) = (a.parse::<toml::Table>(), b.parse::<toml::Table>()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    walk("", Some(&toml::Value::Table(a)), Some(&toml::Value::Table(b)), &mut out);
    out
}
