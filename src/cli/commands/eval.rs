//! `gaitcap eval`: scores captures against ground truth.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::analysis::eval::{evaluate_with, table, Evaluation, LegLabels};
use crate::analysis::eval_set::{self, Source};
use crate::capture::Capture;
use crate::cli::exit::Lib;

/// Arguments of `gaitcap eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// `CAPTURE.json TRUTH.json`, or folders: each folder (or each of its subfolders) holding a
    /// `capture.json` is scored against the `truth.json` beside it or in the capture's input folder
    #[arg(required_unless_present = "set", num_args = 1..)]
    pub paths: Vec<PathBuf>,
    /// A set of rendered sequences (`tests/data/realistic`): capture every sequence (at the frame rate of its
    /// `meta.json`, with the walker's height from its truth) and score it with the leg labels as captured
    #[arg(long, value_name = "DIR", conflicts_with = "paths")]
    pub set: Option<PathBuf>,
    /// With `--set`: score this capture-format file of each sequence (e.g. `mediapipe.json`) instead of
    /// capturing
    #[arg(long, value_name = "FILE", requires = "set")]
    pub peer: Option<String>,
    /// Score captures as labelled: a left/right swap counts as an error (always so with `--set`)
    #[arg(long)]
    pub labels_count: bool,
    /// Print JSON instead of tables
    #[arg(long)]
    pub json: bool,
}

/// Finds (capture, truth) pairs in the arguments.
fn pairs(paths: &[PathBuf]) -> Result<Vec<(PathBuf, PathBuf)>> {
    if paths.len() == 2 && paths.iter().all(|p| p.is_file()) {
        return Ok(vec![(paths[0].clone(), paths[1].clone())]);
    }
    let mut out = Vec::new();
    for p in paths {
        if p.is_file() {
            bail!(
                "{}: give two files (CAPTURE.json TRUTH.json) or folders of captures",
                p.display()
            );
        }
        if !p.is_dir() {
            bail!("{}: no such file or folder", p.display());
        }
        let mut dirs = vec![p.clone()];
        let mut subs: Vec<PathBuf> = std::fs::read_dir(p)
            .with_context(|| format!("cannot read {}", p.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|d| d.is_dir())
            .collect();
        subs.sort();
        dirs.extend(subs);
        for d in dirs {
            let cap = d.join("capture.json");
            if !cap.is_file() {
                continue;
            }
            let truth = truth_for(&cap)?.with_context(|| {
                format!(
                    "{}: no truth.json beside it or in its input folder",
                    cap.display()
                )
            })?;
            out.push((cap, truth));
        }
    }
    if out.is_empty() {
        bail!("no capture.json found in the folders given");
    }
    Ok(out)
}

fn truth_for(capture: &Path) -> Result<Option<PathBuf>> {
    let beside = capture.with_file_name("truth.json");
    if beside.is_file() {
        return Ok(Some(beside));
    }
    let c = Capture::read(capture).lib()?;
    let input = c.extras.input.as_deref().map(PathBuf::from);
    Ok(input.map(|i| i.join("truth.json")).filter(|t| t.is_file()))
}

/// Runs `gaitcap eval`.
///
/// # Errors
/// If a file cannot be read or is not a capture/truth file.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    if let Some(dir) = &args.set {
        return run_set(dir, args);
    }
    let labels = if args.labels_count {
        LegLabels::AsLabelled
    } else {
        LegLabels::BestGlobalSwap
    };
    let mut results: Vec<(String, Evaluation)> = Vec::new();
    for (cap, truth) in pairs(&args.paths)? {
        let c = Capture::read(&cap).lib()?;
        let t = Capture::read(&truth).lib()?;
        if t.per_frame.iter().all(|f| f.visible.is_none()) {
            bail!(
                "{}: not a ground-truth file (no `visible` flags)",
                truth.display()
            );
        }
        results.push((cap.display().to_string(), evaluate_with(&c, &t, labels)));
    }
    if args.json {
        let v: Vec<_> = results
            .iter()
            .map(|(n, e)| serde_json::json!({"capture": n, "evaluation": e}))
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for (n, e) in &results {
            println!("{}", table(n, e));
        }
    }
    Ok(())
}

/// `gaitcap eval --set DIR`: every sequence of a rendered set, captured (or a peer's file) and scored.
#[allow(clippy::print_stdout)]
fn run_set(dir: &Path, args: &Args) -> Result<()> {
    let source = match &args.peer {
        Some(f) => Source::Peer(f.clone()),
        None => Source::Capture(Box::default()),
    };
    let quiet = args.json;
    let report = eval_set::score_set(dir, &source, &mut |name| {
        if !quiet {
            eprintln!("scoring {name}");
        }
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", eval_set::table(&report));
    }
    Ok(())
}
