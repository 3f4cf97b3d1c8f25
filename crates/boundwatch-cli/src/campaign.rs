//! `boundwatch campaign`: random closed-loop runs across all cores (rayon) with a progress bar.
//! The runs and their accounting live in `boundwatch::scenario::campaign` (containment) and
//! `boundwatch_study::acc::campaign` (`--shield`, the ACC assurance campaign); this file
//! parses the arguments, shards the run indices and prints the summary.

use crate::{CliError, CliResult};
use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::scenario::campaign::{random_system, shard_runs, ContainmentRunner, ContainmentSummary};
use boundwatch_study::acc::{AccShieldRunner, Assurance, ShieldSummary};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The arguments of `boundwatch campaign`.
#[derive(clap::Args)]
pub struct CampaignArgs {
    /// System file (TOML); not needed with --random.
    file: Option<PathBuf>,
    /// Replace the file's network (e.g. another controller).
    #[arg(long)]
    network: Option<PathBuf>,
    /// ACC assurance campaign: randomised leads, with the file's [shield], the paper's rule
    /// and no assurance side by side.
    #[arg(long)]
    shield: bool,
    /// Number of runs.
    #[arg(long, default_value_t = 10_000)]
    runs: u64,
    /// Steps per run.
    #[arg(long, default_value_t = 1000)]
    steps: u64,
    /// Run only shard i of N (runs i, i + N, …): independent processes make a larger campaign.
    #[arg(long, value_name = "i/N")]
    shard: Option<String>,
    /// Seed of the campaign (run r uses a stream derived from (seed, r)).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A random system instead of a file: n states, p outputs.
    #[arg(long, value_name = "n,p")]
    random: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

fn parse_pair(text: &str, key: &str, sep: char) -> Result<(u64, u64), CliError> {
    let bad = || CliError::Msg(format!("{key}: expected two integers separated by '{sep}', got '{text}'"));
    let (a, b) = text.split_once(sep).ok_or_else(bad)?;
    Ok((a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?))
}

/// Runs `run` for every index across the cores (each thread with its own copy of `runner`),
/// with a progress bar unless `quiet`, and merges the summaries; returns them and the wall time.
fn run_parallel<R, S>(
    runner: &R,
    indices: &[u64],
    quiet: bool,
    merge: fn(S, &S) -> S,
    run: impl Fn(&mut R, u64) -> Result<S, boundwatch::Error> + Sync + Send,
) -> Result<(S, f64), CliError>
where
    R: Clone + Send + Sync,
    S: Default + Send,
{
    let progress = bar(indices.len() as u64, quiet);
    let start = Instant::now();
    let summary = indices
        .par_iter()
        .map_init(
            || runner.clone(),
            |runner, &index| {
                let out = run(runner, index);
                progress.inc(1);
                out
            },
        )
        .try_reduce(S::default, |a, b| Ok(merge(a, &b)))?;
    progress.finish_and_clear();
    Ok((summary, start.elapsed().as_secs_f64()))
}

fn bar(runs: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(runs);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} ({eta} left)") {
        bar.set_style(style);
    }
    bar
}

fn to_json<T: serde::Serialize>(value: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(value).map_err(|e| CliError::Msg(e.to_string()))
}

/// Runs the campaign.
pub fn run(args: &CampaignArgs) -> CliResult {
    let (shard, shards) = match &args.shard {
        Some(s) => parse_pair(s, "--shard", '/')?,
        None => (0, 1),
    };
    let indices: Vec<u64> = shard_runs(args.runs, shard, shards)?.collect();
    if args.shield {
        return run_shield(args, &indices);
    }
    let (model, gain, options, label) = match (&args.random, &args.file) {
        (Some(r), _) => {
            let (n, p) = parse_pair(r, "--random", ',')?;
            let (model, gain) = random_system(n as usize, p as usize, args.seed)?;
            (model, gain, Default::default(), format!("random system n = {n}, p = {p}"))
        }
        (None, Some(file)) => {
            let spec = SystemFile::load(file, args.network.as_deref())?;
            let gain = design(&spec.model, &spec.design)?;
            (spec.model, gain, spec.options, file.display().to_string())
        }
        (None, None) => return Err(CliError::Msg("give a system file or --random n,p".into())),
    };
    let runner = ContainmentRunner::new(&model, &gain, options)?;
    let (summary, seconds) = run_parallel(&runner, &indices, args.json, ContainmentSummary::merge, |r, index| {
        r.run(args.seed, index, args.steps)
    })?;
    let steps_per_second = summary.steps as f64 / seconds.max(1e-9);
    let ok = summary.violations == 0 && summary.false_alarms == 0;
    if args.json {
        let mut value = serde_json::to_value(&summary).map_err(|e| CliError::Msg(e.to_string()))?;
        value["steps_per_second"] = serde_json::json!(steps_per_second);
        value["seconds"] = serde_json::json!(seconds);
        println!("{}", to_json(&value)?);
    } else {
        println!("containment campaign: {label}, shard {shard}/{shards}");
        println!("{} runs, {} steps in {seconds:.1} s ({steps_per_second:.0} steps/s)", summary.runs, summary.steps);
        println!("violations: {}   false alarms: {}", summary.violations, summary.false_alarms);
        println!("worst margin of the truth inside its interval: {:.3e}", summary.worst_margin);
    }
    Ok(if ok { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn shield_campaign(
    file: &Path,
    args: &CampaignArgs,
    indices: &[u64],
    assurance: Assurance,
) -> Result<(ShieldSummary, f64), CliError> {
    let spec = SystemFile::load(file, args.network.as_deref())?;
    let shield = spec
        .shield
        .clone()
        .ok_or_else(|| CliError::Msg(format!("{}: --shield needs a [shield] section", file.display())))?;
    let gain = design(&spec.model, &spec.design)?;
    let runner = AccShieldRunner::new(&spec.model, &gain, spec.options, &spec.safety, &shield)?;
    run_parallel(&runner, indices, args.json, ShieldSummary::merge, |r, index| {
        r.run(args.seed, index, args.steps, assurance)
    })
}

fn run_shield(args: &CampaignArgs, indices: &[u64]) -> CliResult {
    let file = args.file.as_deref().ok_or_else(|| CliError::Msg("--shield needs a system file".into()))?;
    if args.random.is_some() {
        return Err(CliError::Msg("--shield runs the ACC study of a system file; drop --random".into()));
    }
    let mut rows = Vec::new();
    for (name, assurance) in
        [("shield", Assurance::Shield), ("paper_rule", Assurance::PaperRule), ("none", Assurance::None)]
    {
        let (summary, seconds) = shield_campaign(file, args, indices, assurance)?;
        rows.push((name, summary, seconds));
    }
    let ok = rows[0].1.kept_safe();
    if args.json {
        let mut value = serde_json::to_value(&rows[0].1).map_err(|e| CliError::Msg(e.to_string()))?;
        value["steps_per_second"] = serde_json::json!(rows[0].1.steps as f64 / rows[0].2.max(1e-9));
        for (name, summary, _) in &rows[1..] {
            value[*name] = serde_json::to_value(summary).map_err(|e| CliError::Msg(e.to_string()))?;
        }
        println!("{}", to_json(&value)?);
    } else {
        println!("ACC assurance campaign: {}, shard {:?}", file.display(), args.shard);
        println!(
            "{:<11} {:>7} {:>10} {:>10} {:>10} {:>13} {:>18} {:>10}",
            "assurance", "runs", "steps", "collisions", "unsafe", "interventions", "intervention steps", "min margin"
        );
        for (name, s, _) in &rows {
            println!(
                "{name:<11} {:>7} {:>10} {:>10} {:>10} {:>13} {:>18} {:>10.3}",
                s.runs, s.steps, s.collisions, s.safety_violations, s.interventions, s.intervention_steps, s.min_margin
            );
        }
        let s = &rows[0].1;
        println!(
            "shield: {} uncertified steps, {} invariant violations by the leads, {} containment violations, {:.0} steps/s",
            s.uncertified_steps,
            s.invariant_violations,
            s.containment_violations,
            s.steps as f64 / rows[0].2.max(1e-9)
        );
    }
    Ok(if ok { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
