//! Scoring a set of rendered sequences (`gaitcap eval --set DIR`): the realistic set of `tests/data/realistic`.
//!
//! In: a folder whose sub-folders are sequences written by `scripts/render_mocap.py`, each with `frames/`,
//! `truth.json` (format `gaitcap.truth`) and `meta.json` (the half of the set, the frame rate, the scene). Out: a
//! [`SetReport`]: for every sequence either the [`Evaluation`] of its capture against the truth or why no walker
//! was found, and a summary per half (`tuning`, `held_out`).
//!
//! - The capture is either made here ([`Source::Capture`]: the whole pipeline on the frames, at the frame rate
//!   of `meta.json` and the walker's height from the truth, as a user who knows both would run it), or read from
//!   a file beside the truth ([`Source::Peer`], e.g. `mediapipe.json` written by `scripts/mediapipe_peer.py`), so
//!   another tool is scored by the same code.
//! - The leg labels count ([`LegLabels::AsLabelled`]): a capture that gets the near and far legs the wrong way
//!   round is scored as it labels them and reported as swapped, never silently swapped back.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::analysis::eval::{evaluate_with, ErrorStats, Evaluation, LegLabels};
use crate::analysis::event_truth::{self, EventScore, TruthEvents};
use crate::analysis::events;
use crate::capture::{Capture, CaptureFileError};
use crate::io::{self, InputConfig};
use crate::pipeline::{self, PipelineConfig};

/// A set that cannot be scored.
#[derive(Debug, Error)]
pub enum SetError {
    /// The folder cannot be listed.
    #[error("cannot read {path}")]
    Read {
        /// The folder.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A sequence's `meta.json` is missing or not valid.
    #[error("{path}: {message}")]
    Meta {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A truth file cannot be read.
    #[error(transparent)]
    Truth(#[from] CaptureFileError),
    /// The folder holds no sequence.
    #[error("{path} holds no sequence (sub-folders with frames/, truth.json and meta.json)")]
    Empty {
        /// The folder.
        path: String,
    },
}

/// What `meta.json` says about a sequence (the fields the scoring uses; the file has more).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceMeta {
    /// `tuning` or `held_out`.
    pub half: String,
    /// Frames per second of the render.
    pub fps: f64,
    /// The set the walker walks through (`lab`, `outdoor`, `hedge`).
    pub scene: String,
    /// What the walker wears.
    pub clothing: String,
    /// The moving distractor (`none`, `cart`, `board`, `walker`).
    pub distractor: String,
    /// `ltr` or `rtl`.
    pub direction: String,
    /// Frame width, px.
    pub width: u32,
    /// Frame height, px.
    pub height: u32,
}

/// One sequence of a set.
#[derive(Clone, Debug)]
pub struct SetSequence {
    /// The folder's name.
    pub name: String,
    /// The folder.
    pub dir: PathBuf,
    /// Its `meta.json`.
    pub meta: SequenceMeta,
}

/// Where a sequence's capture comes from.
#[derive(Clone, Debug)]
pub enum Source {
    /// Capture the frames with these settings (the height is replaced by the truth's, the rate by meta.json's).
    Capture(Box<PipelineConfig>),
    /// Read this file in the sequence's folder (a capture-format file written by another tool).
    Peer(String),
}

/// The score of one sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceScore {
    /// The sequence.
    pub name: String,
    /// Its half of the set.
    pub half: String,
    /// Scene, clothing, distractor, direction, size and rate, for the table.
    pub meta: SequenceMeta,
    /// Whether a walker was captured.
    pub found: bool,
    /// Why not, when not.
    pub error: Option<String>,
    /// The score, when found (leg labels as captured).
    pub evaluation: Option<Evaluation>,
    /// The gait events' timing against the truth's, when found and the truth lists events.
    #[serde(default)]
    pub events: Option<EventScore>,
}

/// The summary of one half.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HalfSummary {
    /// `tuning` or `held_out`.
    pub half: String,
    /// Sequences in the half.
    pub sequences: usize,
    /// Sequences whose walker was found.
    pub found: usize,
    /// Sequences with the legs the wrong way round.
    pub swapped: usize,
    /// Median over the found sequences of the hip, knee and ankle RMS, degrees.
    pub median_rms_deg: [f64; 3],
    /// Largest hip, knee and ankle RMS, degrees.
    pub max_rms_deg: [f64; 3],
    /// Median of the hip, knee and ankle mean bias, degrees.
    pub median_bias_deg: [f64; 3],
    /// Mean coverage of the found sequences.
    pub mean_coverage: f64,
}

/// The scores of a whole set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetReport {
    /// `gaitcap`, or the peer file scored.
    pub tool: String,
    /// Per sequence, in name order.
    pub sequences: Vec<SequenceScore>,
    /// Per half.
    pub halves: Vec<HalfSummary>,
}

/// The sequences of a set folder, in name order.
///
/// # Errors
/// If the folder cannot be read, holds no sequence, or a sequence's `meta.json` is not valid.
pub fn discover(dir: &Path) -> Result<Vec<SetSequence>, SetError> {
    let entries = std::fs::read_dir(dir).map_err(|source| SetError::Read {
        path: dir.display().to_string(),
        source,
    })?;
    let mut out = Vec::new();
    for e in entries.filter_map(Result::ok) {
        let d = e.path();
        // Hidden folders are a renderer's staging, not sequences.
        let hidden = e.file_name().to_string_lossy().starts_with('.');
        if hidden || !(d.join("truth.json").is_file() && d.join("frames").is_dir()) {
            continue;
        }
        let meta_path = d.join("meta.json");
        let text = std::fs::read_to_string(&meta_path).map_err(|e| SetError::Meta {
            path: meta_path.display().to_string(),
            message: e.to_string(),
        })?;
        let meta: SequenceMeta = serde_json::from_str(&text).map_err(|e| SetError::Meta {
            path: meta_path.display().to_string(),
            message: format!("not a sequence's meta.json: {e}"),
        })?;
        let name = e.file_name().to_string_lossy().into_owned();
        out.push(SetSequence { name, dir: d, meta });
    }
    if out.is_empty() {
        return Err(SetError::Empty {
            path: dir.display().to_string(),
        });
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

fn capture_of(seq: &SetSequence, truth: &Capture, source: &Source) -> Result<Capture, String> {
    match source {
        Source::Peer(file) => {
            let p = seq.dir.join(file);
            Capture::read(&p).map_err(|e| e.to_string())
        }
        Source::Capture(cfg) => {
            let input = InputConfig {
                fps: Some(seq.meta.fps),
                keep_colour: false,
            };
            let frames = io::open(&seq.dir.join("frames"), &input).map_err(|e| e.to_string())?;
            let cfg = PipelineConfig {
                height_m: truth.subject.height_m,
                ..(**cfg).clone()
            };
            pipeline::run(&frames, &cfg, &mut |_| {})
                .map(|out| out.capture)
                .map_err(|e| e.to_string())
        }
    }
}

/// Scores one sequence.
///
/// # Errors
/// If its truth cannot be read (a capture that fails is a score, not an error).
pub fn score(seq: &SetSequence, source: &Source) -> Result<SequenceScore, SetError> {
    let truth_path = seq.dir.join("truth.json");
    let truth = Capture::read(&truth_path)?;
    let truth_events = std::fs::read_to_string(&truth_path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| TruthEvents::from_json(&v));
    let (found, error, evaluation, events) = match capture_of(seq, &truth, source) {
        Ok(c) => (
            true,
            None,
            Some(evaluate_with(&c, &truth, LegLabels::AsLabelled)),
            truth_events.map(|t| event_truth::score(&c, &events::detect(&c), &t)),
        ),
        Err(e) => (false, Some(e), None, None),
    };
    Ok(SequenceScore {
        name: seq.name.clone(),
        half: seq.meta.half.clone(),
        meta: seq.meta.clone(),
        found,
        error,
        evaluation,
        events,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn joints(e: &Evaluation) -> [ErrorStats; 3] {
    [e.angles.hip, e.angles.knee, e.angles.ankle]
}

/// The summary of the scores of one half.
pub fn summarise(half: &str, scores: &[SequenceScore]) -> HalfSummary {
    let in_half: Vec<&SequenceScore> = scores.iter().filter(|s| s.half == half).collect();
    let evals: Vec<&Evaluation> = in_half
        .iter()
        .filter_map(|s| s.evaluation.as_ref())
        .collect();
    let per = |f: &dyn Fn(&ErrorStats) -> f64, k: usize| -> Vec<f64> {
        evals.iter().map(|e| f(&joints(e)[k])).collect()
    };
    let rms = |k| per(&|s| s.rms, k);
    let bias = |k| per(&|s| s.bias, k);
    let max = |v: Vec<f64>| v.into_iter().fold(0.0, f64::max);
    HalfSummary {
        half: half.to_string(),
        sequences: in_half.len(),
        found: evals.len(),
        swapped: evals.iter().filter(|e| e.legs_swapped).count(),
        median_rms_deg: [median(rms(0)), median(rms(1)), median(rms(2))],
        max_rms_deg: [max(rms(0)), max(rms(1)), max(rms(2))],
        median_bias_deg: [median(bias(0)), median(bias(1)), median(bias(2))],
        mean_coverage: if evals.is_empty() {
            0.0
        } else {
            evals.iter().map(|e| e.coverage).sum::<f64>() / evals.len() as f64
        },
    }
}

/// Scores every sequence of the set in `dir`.
///
/// # Errors
/// If the set cannot be read (see [`discover`] and [`score`]).
pub fn score_set(
    dir: &Path,
    source: &Source,
    progress: &mut dyn FnMut(&str),
) -> Result<SetReport, SetError> {
    let mut sequences = Vec::new();
    for seq in discover(dir)? {
        progress(&seq.name);
        sequences.push(score(&seq, source)?);
    }
    let halves = ["tuning", "held_out"]
        .iter()
        .map(|h| summarise(h, &sequences))
        .collect();
    let tool = match source {
        Source::Capture(_) => "gaitcap".to_string(),
        Source::Peer(f) => f.clone(),
    };
    Ok(SetReport {
        tool,
        sequences,
        halves,
    })
}

/// The per-sequence table and the halves' summaries, as text.
pub fn table(report: &SetReport) -> String {
    let mut out = format!(
        "{} on the set: RMS / mean bias (capture minus truth), degrees\n{:<26} {:<8} {:>13} {:>13} {:>13} {:>6} {:>7} {:>6} {:>5}\n",
        report.tool, "sequence", "half", "hip", "knee", "ankle", "cover", "period", "vel %", "legs"
    );
    for s in &report.sequences {
        match &s.evaluation {
            Some(e) => {
                let j = joints(e);
                let cell = |x: &ErrorStats| format!("{:5.1} / {:+5.1}", x.rms, x.bias);
                out += &format!(
                    "{:<26} {:<8} {:>13} {:>13} {:>13} {:>5.0}% {:>+7.2} {:>6.1} {:>5}\n",
                    s.name,
                    s.half,
                    cell(&j[0]),
                    cell(&j[1]),
                    cell(&j[2]),
                    100.0 * e.coverage,
                    e.period_error_frames,
                    e.velocity_error_pct,
                    if e.legs_swapped { "SWAP" } else { "ok" }
                );
            }
            None => {
                out += &format!(
                    "{:<26} {:<8} walker not found: {}\n",
                    s.name,
                    s.half,
                    s.error.as_deref().unwrap_or("")
                );
            }
        }
    }
    for h in &report.halves {
        out += &format!(
            "{}: {} of {} found, {} swapped; median RMS hip {:.1} knee {:.1} ankle {:.1} (worst {:.1} / {:.1} / {:.1}); median bias {:+.1} / {:+.1} / {:+.1}; mean coverage {:.0}%\n",
            h.half, h.found, h.sequences, h.swapped, h.median_rms_deg[0], h.median_rms_deg[1],
            h.median_rms_deg[2], h.max_rms_deg[0], h.max_rms_deg[1], h.max_rms_deg[2],
            h.median_bias_deg[0], h.median_bias_deg[1], h.median_bias_deg[2], 100.0 * h.mean_coverage
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score_with(half: &str, hip: f64, swapped: bool) -> SequenceScore {
        let mut e = Evaluation::default();
        e.angles.hip.rms = hip;
        e.angles.hip.bias = -hip / 2.0;
        e.coverage = 1.0;
        e.legs_swapped = swapped;
        SequenceScore {
            name: format!("{half}{hip}"),
            half: half.into(),
            meta: SequenceMeta {
                half: half.into(),
                fps: 25.0,
                scene: "lab".into(),
                clothing: "jeans".into(),
                distractor: "none".into(),
                direction: "ltr".into(),
                width: 720,
                height: 576,
            },
            found: true,
            error: None,
            evaluation: Some(e),
            events: None,
        }
    }

    #[test]
    fn halves_are_summarised_apart_and_swaps_counted() {
        let mut scores = vec![
            score_with("tuning", 2.0, false),
            score_with("tuning", 4.0, true),
            score_with("tuning", 9.0, false),
            score_with("held_out", 5.0, false),
        ];
        scores.push(SequenceScore {
            found: false,
            error: Some("no moving walker".into()),
            evaluation: None,
            ..score_with("held_out", 1.0, false)
        });
        let t = summarise("tuning", &scores);
        assert_eq!((t.sequences, t.found, t.swapped), (3, 3, 1));
        assert_eq!(t.median_rms_deg[0], 4.0);
        assert_eq!(t.max_rms_deg[0], 9.0);
        assert_eq!(t.median_bias_deg[0], -2.0);
        let h = summarise("held_out", &scores);
        assert_eq!((h.sequences, h.found, h.swapped), (2, 1, 0));
        let report = SetReport {
            tool: "gaitcap".into(),
            sequences: scores,
            halves: vec![t, h],
        };
        let text = table(&report);
        assert!(text.contains("SWAP") && text.contains("walker not found: no moving walker"));
    }

    #[test]
    fn a_folder_without_sequences_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let e = discover(dir.path()).unwrap_err();
        assert!(e.to_string().contains("holds no sequence"), "{e}");
    }
}
