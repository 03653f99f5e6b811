//! `gaitcap capture` on a batch: several inputs, a folder of sequences, or a manifest.
//!
//! In: the parsed `capture` arguments. Out: one output folder per sequence (each staged and renamed into
//! place on its own, as a single capture is), one overall progress bar, a summary table on stdout, an
//! optional summary file, and an error (exit code 1) when any sequence failed.
//!
//! Parallelism: `--jobs N` worker threads each take the next sequence from a shared counter, so at most N
//! sequences (and their decoded frames) are in memory at once. Inside a sequence the pipeline's own rayon
//! work goes to the one global rayon pool (one thread per core, or `RAYON_NUM_THREADS`), shared by all
//! workers: the cores stay busy while one sequence is in a serial step, without N x cores threads. Workers
//! are plain threads rather than tasks in a rayon pool because a rayon thread that waits inside one
//! sequence may steal and start another whole sequence, which would not bound memory.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use super::capture::{capture_one, Args, Settings, Target};
use crate::cli::batch::{
    check_summary_path, finished_capture, jobs_from_inputs, read_manifest, write_summary, Job,
    Status, SummaryNumbers, SummaryRow,
};
use crate::cli::exit::Lib;
use crate::output::Overwrite;

/// Most sequences run at once when `--jobs` is not given, whatever the core count. Each sequence's pipeline
/// already spreads its parallel stages over every core, so more sequences at once only fill its serial
/// steps, while each holds its decoded frames and edges in memory (190 MB for 100 frames at 720x576, 1.3 GB
/// for 230 frames at 1768x994, measured 2026-12-12); the cap bounds that memory on many-core machines. It is
/// a judgement, not a measured optimum: `--jobs` overrides it.
const DEFAULT_JOBS_CAP: usize = 4;

/// How often the progress bar redraws its elapsed time and ETA.
const TICK: Duration = Duration::from_millis(200);

/// Runs a batch capture.
///
/// # Errors
/// A manifest or summary path that is wrong (before any work), or any sequence failed.
pub fn run(args: &Args, settings: &Settings) -> Result<()> {
    let jobs = plan(args)?;
    if let Some(p) = &args.summary {
        check_summary_path(p, settings.overwrite).lib()?;
    }
    let total = jobs.len();
    let started = Instant::now();
    // Already captured: skipped without --force (checked up front so the ETA counts only real work).
    let finished: Vec<Option<SummaryNumbers>> = jobs
        .par_iter()
        .map(|j| match settings.overwrite {
            Overwrite::Refuse => finished_capture(&j.output).map(|c| SummaryNumbers::of(&c)),
            Overwrite::Force => None,
        })
        .collect();
    let todo: Vec<usize> = (0..total).filter(|&k| finished[k].is_none()).collect();
    let workers = args
        .jobs
        .map_or_else(
            || {
                std::thread::available_parallelism()
                    .map_or(1, usize::from)
                    .min(DEFAULT_JOBS_CAP)
            },
            usize::from,
        )
        .min(todo.len())
        .max(1);
    if !args.quiet {
        eprintln!(
            "capturing {} of {total} sequences with {workers} at a time{}",
            todo.len(),
            match total - todo.len() {
                0 => String::new(),
                n => format!(" ({n} already captured, skipped; --force redoes them)"),
            }
        );
    }
    let bar = progress_bar(todo.len(), args.quiet);
    let rows: Vec<Mutex<Option<SummaryRow>>> = (0..total).map(|_| Mutex::new(None)).collect();
    for (k, gait) in finished.iter().enumerate() {
        if let Some(g) = gait {
            *lock(&rows[k]) = Some(SummaryRow::new(
                &jobs[k],
                Status::Skipped,
                Some(g),
                0.0,
                None,
            ));
        }
    }
    let next = AtomicUsize::new(0);
    let running: Mutex<Vec<usize>> = Mutex::new(Vec::new());
    let names = |running: &[usize]| {
        let names: Vec<&str> = running.iter().map(|&k| jobs[k].name.as_str()).collect();
        names.join(", ")
    };
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                while let Some(&k) = todo.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let job = &jobs[k];
                    bar.set_message({
                        let mut r = lock(&running);
                        r.push(k);
                        names(&r)
                    });
                    let r = capture_job(job, args, settings);
                    if let Some(e) = &r.error {
                        // Name the sequence unless the message already starts with it.
                        let name = if e.starts_with(&job.name) {
                            String::new()
                        } else {
                            format!("{}: ", job.name)
                        };
                        bar.suspend(|| eprintln!("error: {name}{e}"));
                    }
                    *lock(&rows[k]) = Some(r);
                    bar.set_message({
                        let mut r = lock(&running);
                        r.retain(|&j| j != k);
                        names(&r)
                    });
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let rows: Vec<SummaryRow> = rows
        .into_iter()
        .filter_map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()))
        .collect();
    if !args.quiet {
        print_table(&rows, started.elapsed().as_secs_f64(), workers);
    }
    if let Some(p) = &args.summary {
        write_summary(p, &rows, settings.overwrite).lib()?;
    }
    let failed = rows.iter().filter(|r| r.status == Status::Failed).count();
    if failed > 0 {
        bail!(
            "{failed} of {} sequences failed (named above); the others are in place",
            rows.len()
        );
    }
    Ok(())
}

/// The jobs of this command: from the manifest or the inputs, then this shard's share.
fn plan(args: &Args) -> Result<Vec<Job>> {
    let jobs = if let Some(m) = &args.manifest {
        read_manifest(m).lib()?
    } else {
        let Some(out) = &args.output else {
            bail!("a batch needs --output, the folder that gets one folder per sequence");
        };
        let (jobs, ignored) = jobs_from_inputs(&args.inputs, out);
        if !ignored.is_empty() && !args.quiet {
            eprintln!(
                "note: passed over {} file(s) that are neither videos nor folders, e.g. {}",
                ignored.len(),
                ignored[0].display()
            );
        }
        jobs
    };
    if jobs.is_empty() {
        bail!("no sequences to capture");
    }
    Ok(match args.shard {
        Some(s) => s.select(jobs),
        None => jobs,
    })
}

/// Captures one job, turning every failure (a panic too) into a `failed` row.
fn capture_job(job: &Job, args: &Args, settings: &Settings) -> SummaryRow {
    let started = Instant::now();
    let target = Target {
        input: &job.input,
        output: &job.output,
        height_m: job.height_m.unwrap_or(settings.pipeline.height_m),
        fps: job.fps.or(args.fps),
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        capture_one(&target, settings, &mut |_| {})
    }));
    let time = started.elapsed().as_secs_f64();
    match result {
        Ok(Ok(c)) => {
            let gait = SummaryNumbers::of(&c.capture);
            SummaryRow::new(job, Status::Ok, Some(&gait), time, None)
        }
        Ok(Err(e)) => SummaryRow::new(job, Status::Failed, None, time, Some(one_line(&e))),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(ToString::to_string)
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            let msg = format!("internal error (a bug in gaitcap, please report it): {what}");
            SummaryRow::new(job, Status::Failed, None, time, Some(msg))
        }
    }
}

/// An error chain on one line: each cause's first paragraph (hints dropped), joined by `: `.
fn one_line(e: &anyhow::Error) -> String {
    let line = e
        .chain()
        .map(|c| {
            let s = c.to_string();
            s.split("\n\n")
                .next()
                .unwrap_or_default()
                .replace('\n', " ")
        })
        .collect::<Vec<_>>()
        .join(": ");
    crate::output::without_staging_names(&line)
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn progress_bar(len: usize, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "[{elapsed_precise}] {bar:30} {pos}/{len} sequences, ETA {eta} {wide_msg}",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(TICK);
    bar
}

/// Prints the summary table: one row per sequence, then the totals.
#[allow(clippy::print_stdout)]
fn print_table(rows: &[SummaryRow], seconds: f64, workers: usize) {
    let header = [
        "sequence",
        "status",
        "frames",
        "period s",
        "steps/min",
        "speed m/s",
        "time s",
        "error",
    ];
    let fmt = |v: Option<f64>, digits: usize| v.map_or("-".into(), |v| format!("{v:.digits$}"));
    let cells: Vec<[String; 8]> = rows
        .iter()
        .map(|r| {
            [
                r.sequence.clone(),
                r.status.label().into(),
                match (r.captured, r.frames) {
                    (Some(c), Some(f)) => format!("{c}/{f}"),
                    _ => "-".into(),
                },
                fmt(r.period_s, 2),
                fmt(r.cadence_steps_per_min, 1),
                fmt(r.speed_m_per_s, 2),
                fmt(Some(r.time_s), 1),
                r.error.clone().unwrap_or_default(),
            ]
        })
        .collect();
    let mut width = header.map(str::len);
    for c in &cells {
        for (w, s) in width.iter_mut().zip(c) {
            *w = (*w).max(s.chars().count());
        }
    }
    let line = |c: &[String]| {
        let mut s = String::new();
        for (k, (cell, w)) in c.iter().zip(width).enumerate() {
            if k + 1 == c.len() {
                s.push_str(cell);
            } else if (2..7).contains(&k) {
                s.push_str(&format!("{cell:>w$}  "));
            } else {
                s.push_str(&format!("{cell:<w$}  "));
            }
        }
        s.trim_end().to_string()
    };
    println!("{}", line(&header.map(String::from)));
    for c in &cells {
        println!("{}", line(c));
    }
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    println!(
        "{} sequences: {} ok, {} skipped, {} failed in {seconds:.1} s ({workers} at a time)",
        rows.len(),
        count(Status::Ok),
        count(Status::Skipped),
        count(Status::Failed),
    );
}
