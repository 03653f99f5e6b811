//! The whole extraction, frames to capture: pre-processing, global motion, the gait model, contours (two
//! passes with the skeletal re-estimation between them) and the capture assembly.
//!
//! A frame at least twice [`WorkingConfig::search_height_px`] tall (1080p, 4K) is captured at a working
//! resolution ([`crate::io::working`]): the walker is found in a coarse, reduced decode, then the input is
//! decoded again cropped to the walker's path and reduced by an integer factor to a walker of
//! [`WorkingConfig::target_height_px`]-2x that, every stage runs there, and the capture is mapped back to source
//! pixels exactly ([`crate::capture::source`]).

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::body::body2d::LegGeometry;
use crate::body::PerLeg;
use crate::capture::filter::{self, FilterConfig};
use crate::capture::{assemble, Capture};
use crate::config::ConfigError;
use crate::contour::labelling::choose_near_leg;
use crate::contour::reestimate::{combine, refit, FinalLeg};
use crate::contour::track::{track, TrackConfig, TrackInput};
use crate::contour::{self, ContourConfig, ContourFrame, ContourInput};
use crate::global::{self, GlobalConfig, GlobalError, GlobalMotion};
use crate::io::working::{self, Reduction, SearchResult, WorkingConfig};
use crate::io::{InputConfig, Sequence, SequenceInfo};
use crate::model::fit::{Model, RigidFit, RigidFrame};
use crate::model::normative::NormativeCurves;
use crate::model::{self, GaitFit, ModelConfig, ModelError};
use crate::preprocess::{self, MotionEdges, PreprocessConfig, PreprocessError};

/// Smoothing of the evidence the snakes see (Eq. 7's "smoothed edge intensity"), fraction of height:
/// 0.004 H, about 1 px for a 300 px walker.
pub const SNAKE_BLUR: f64 = 0.004;

/// Every stage's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PipelineConfig {
    /// The walker's height in metres (sets the pixel-to-metre scale).
    pub height_m: f64,
    /// Pre-processing.
    pub preprocess: PreprocessConfig,
    /// Global motion.
    pub global: GlobalConfig,
    /// Gait model.
    pub model: ModelConfig,
    /// Contours.
    pub contour: ContourConfig,
    /// Per-frame pose tracking between the model and the contours.
    pub track: TrackConfig,
    /// The zero-lag low-pass on the capture's angles and joints.
    pub filter: FilterConfig,
    /// The working resolution of large frames.
    pub working: WorkingConfig,
}

/// Default walker height when none is given (`docs/conventions.md`).
pub const DEFAULT_HEIGHT_M: f64 = 1.75;

impl Default for PipelineConfig {
    fn default() -> Self {
        Self {
            height_m: DEFAULT_HEIGHT_M,
            preprocess: PreprocessConfig::default(),
            global: GlobalConfig::default(),
            model: ModelConfig::default(),
            contour: ContourConfig::default(),
            track: TrackConfig::default(),
            filter: FilterConfig::default(),
            working: WorkingConfig::default(),
        }
    }
}

impl PipelineConfig {
    /// Checks every setting that can be checked without the input: the walker's height and each stage's
    /// ranges.
    ///
    /// # Errors
    /// [`ConfigError::Range`] naming the first setting out of range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let range = |key: &str, value: f64, reason: &str| ConfigError::Range {
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        };
        if !(self.height_m.is_finite() && self.height_m > 0.3 && self.height_m < 3.0) {
            return Err(range(
                "height_m",
                self.height_m,
                "it must be a human height (0.3-3 m)",
            ));
        }
        let p = &self.preprocess;
        for (key, value) in [
            (
                "preprocess.background_half_window_s",
                p.background_half_window_s,
            ),
            ("preprocess.background_step_s", p.background_step_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(range(key, value, "it must be a positive number of seconds"));
            }
        }
        if !(self.filter.cutoff_hz.is_finite() && self.filter.cutoff_hz > 0.0) {
            return Err(range(
                "filter.cutoff_hz",
                self.filter.cutoff_hz,
                "it must be a positive frequency in Hz",
            ));
        }
        let w = &self.working;
        if !(w.target_height_px.is_finite() && w.target_height_px >= 50.0) {
            return Err(range(
                "working.target_height_px",
                w.target_height_px,
                "it must be at least 50 pixels",
            ));
        }
        if w.search_height_px < 100 {
            return Err(range(
                "working.search_height_px",
                w.search_height_px as f64,
                "it must be at least 100 pixels",
            ));
        }
        if !(w.margin.is_finite() && (0.0..=2.0).contains(&w.margin)) {
            return Err(range(
                "working.margin",
                w.margin,
                "it must be a fraction of the walker's height, 0-2",
            ));
        }
        if let Err(GlobalError::BadConfig {
            name,
            value,
            reason,
        }) = global::check_config(&self.global)
        {
            return Err(range(&format!("global.{name}"), value, reason));
        }
        let l = &self.contour.labelling;
        let [from, to] = l.flat_stance;
        if !(0.0..to).contains(&from) || to > 1.0 {
            return Err(range(
                "contour.labelling.flat_stance",
                from,
                "it must be two phases 0 <= from < to <= 1",
            ));
        }
        for (key, value) in [
            ("contour.labelling.sole_search_depth", l.sole_search_depth),
            ("contour.labelling.sole_edge_level", l.sole_edge_level),
            (
                "contour.labelling.expected_floor_difference",
                l.expected_floor_difference,
            ),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= 1.0) {
                return Err(range(key, value, "it must be in (0, 1]"));
            }
        }
        Ok(())
    }
}

/// A failed extraction.
#[derive(Debug, Error)]
pub enum PipelineError {
    /// Pre-processing failed.
    #[error(transparent)]
    Preprocess(#[from] PreprocessError),
    /// No walker could be found.
    #[error(transparent)]
    Global(#[from] GlobalError),
    /// The gait model could not be fitted.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A setting is out of range.
    #[error("invalid setting: {0}")]
    Config(String),
}

/// A pipeline stage, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The coarse walker search that sets a large input's working resolution.
    Search,
    /// Decoding a large input at its working resolution.
    Decode,
    /// Moving edges.
    Preprocess,
    /// Global motion.
    Global,
    /// Rigid gait model.
    Model,
    /// First contour pass.
    Contours1,
    /// Second contour pass.
    Contours2,
    /// Writing the capture.
    Assemble,
}

impl Stage {
    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            Stage::Search => "walker search",
            Stage::Decode => "working decode",
            Stage::Preprocess => "moving edges",
            Stage::Global => "global motion",
            Stage::Model => "gait model",
            Stage::Contours1 => "contours, pass 1",
            Stage::Contours2 => "contours, pass 2",
            Stage::Assemble => "capture",
        }
    }
}

/// Every intermediate result, for tests, benchmarks and diagnostics.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// Moving edges.
    pub edges: MotionEdges,
    /// Global motion.
    pub global: GlobalMotion,
    /// Rigid model fit.
    pub gait: GaitFit,
    /// The tracked poses after the re-estimation from the first contour pass (the second pass's start).
    pub refit_frames: Vec<RigidFrame>,
    /// Second-pass contours.
    pub contours: Vec<ContourFrame>,
    /// The capture.
    pub capture: Capture,
}

/// How to capture a walker from a frame folder or video ([`capture`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaptureOptions {
    /// Every stage's settings, the walker's height among them (default 1.75 m).
    pub settings: PipelineConfig,
    /// Frame rate; `None` for the video's own, or 25 for a folder of frames.
    pub fps: Option<f64>,
}

/// Captures the walker in a frame folder (PNG/JPEG) or video: reads it, runs every stage and assembles the
/// capture (the contents of `capture.json`, `docs/capture-format.md`).
///
/// # Errors
/// [`Error`](crate::Error): settings out of range, input that cannot be read, no walker found. Its
/// [`kind`](crate::Error::kind) tells bad input from no walker.
///
/// # Example
/// ```
/// use gaitcap::{capture, CaptureOptions};
///
/// let frames = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/synth-plain");
/// let mut options = CaptureOptions::default();
/// options.settings.height_m = 1.8;
/// let walk = capture(&frames, &options)?;
/// let first = &walk.per_frame[0];
/// println!("frame {}: left knee {:.1} deg", first.index, first.legs.left.knee_deg);
/// assert!(walk.per_frame.len() > 50);
/// # Ok::<(), gaitcap::Error>(())
/// ```
pub fn capture(input: &Path, options: &CaptureOptions) -> Result<Capture, crate::Error> {
    Ok(capture_with(input, options, &mut |_| {})?.capture)
}

/// [`capture`], calling `progress` as each stage starts, and returning every stage's result.
///
/// # Errors
/// As [`capture`].
pub fn capture_with(
    input: &Path,
    options: &CaptureOptions,
    progress: &mut dyn FnMut(Stage),
) -> Result<Outputs, crate::Error> {
    let cfg = &options.settings;
    cfg.validate()?;
    let config = InputConfig {
        fps: options.fps,
        keep_colour: false,
    };
    let source = crate::io::probe(input, &config)?;
    if let Some(coarse) = working::search_reduction(source.width, source.height, &cfg.working) {
        progress(Stage::Search);
        if let Some(work) = working_reduction(input, &config, &source, &coarse, cfg)? {
            progress(Stage::Decode);
            let seq = crate::io::open_reduced(input, &config, &work)?;
            let mut out = run(&seq, cfg, progress)?;
            let warnings = source_warnings(&out.global, &work, &cfg.global);
            crate::capture::source::to_source(&mut out.capture, &work, &source, warnings);
            return Ok(out);
        }
    }
    let seq = crate::io::open(input, &config)?;
    Ok(run(&seq, cfg, progress)?)
}

/// The working reduction of a large input: the walker found in the `coarse` decode, its path cropped and
/// reduced to its working height. `None` when that is the whole frame at full resolution, or when the
/// coarse search finds no walker (then the full resolution decides, and says why if it finds none either).
fn working_reduction(
    input: &Path,
    config: &InputConfig,
    source: &SequenceInfo,
    coarse: &Reduction,
    cfg: &PipelineConfig,
) -> Result<Option<Reduction>, crate::Error> {
    let small = crate::io::open_reduced(input, config, coarse)?;
    let Ok(edges) = preprocess::moving_edges(&small, &cfg.preprocess) else {
        return Ok(None);
    };
    let Ok(global) = global::estimate(&edges, &cfg.global) else {
        return Ok(None);
    };
    let (w, h) = (small.info.width as f64, small.info.height as f64);
    let extent = global
        .per_frame
        .iter()
        .map(|f| f.bbox_px)
        .filter(|b| b[2] > 0.0 && b[0] < w && b[3] > 0.0 && b[1] < h)
        .fold(None, |acc: Option<[f64; 4]>, b| {
            let b = [b[0].max(0.0), b[1].max(0.0), b[2].min(w), b[3].min(h)];
            Some(acc.map_or(b, |a| {
                [
                    a[0].min(b[0]),
                    a[1].min(b[1]),
                    a[2].max(b[2]),
                    a[3].max(b[3]),
                ]
            }))
        });
    let Some(extent_px) = extent else {
        return Ok(None);
    };
    let search = SearchResult {
        height_px: global.height_px,
        extent_px,
    };
    let work =
        working::working_reduction(source.width, source.height, coarse, &search, &cfg.working);
    Ok((!work.is_identity(source.width, source.height)).then_some(work))
}

/// The capture's warnings with their pixel figures in source pixels.
fn source_warnings(global: &GlobalMotion, r: &Reduction, cfg: &GlobalConfig) -> Vec<String> {
    let mut g = global.clone();
    let k = |v: &mut f64| *v = r.length_to_source(*v);
    k(&mut g.velocity_px_per_frame);
    for c in &mut g.quality.candidates {
        k(&mut c.velocity_px_per_frame);
        k(&mut c.height_px);
    }
    for w in &mut g.warnings {
        match w {
            global::GlobalWarning::DistractorRejected {
                velocity_px_per_frame,
                ..
            } => k(velocity_px_per_frame),
            global::GlobalWarning::DefaultOscillation { amplitude_px, .. } => k(amplitude_px),
            _ => {}
        }
    }
    crate::capture::assemble::warnings(&g, cfg)
        .iter()
        .map(ToString::to_string)
        .collect()
}

/// Runs the whole extraction on a sequence, calling `progress` as each stage starts.
///
/// # Errors
/// A stage's error: no walker, too few frames, invalid settings.
pub fn run(
    seq: &Sequence,
    cfg: &PipelineConfig,
    progress: &mut dyn FnMut(Stage),
) -> Result<Outputs, PipelineError> {
    if !(cfg.height_m.is_finite() && cfg.height_m > 0.3 && cfg.height_m < 3.0) {
        return Err(PipelineError::Config(format!(
            "walker height {} m is not a human height (0.3-3 m)",
            cfg.height_m
        )));
    }
    progress(Stage::Preprocess);
    let edges = preprocess::moving_edges(seq, &cfg.preprocess)?;
    progress(Stage::Global);
    let global = global::estimate(&edges, &cfg.global)?;
    progress(Stage::Model);
    let (gait, fit_evidence) = model::estimate_with_evidence(&edges, &global, &cfg.model)?;

    let curves = NormativeCurves::embedded();
    let mut m = Model::new(
        &curves,
        &cfg.model.proportions,
        &cfg.model.fit.motion,
        &gait.occlusion,
        &gait.track,
    );
    m.widths = gait.leg_widths_px;
    let evidence = model::track_evidence(&edges, &gait.track, SNAKE_BLUR);
    fn input<'a>(
        evidence: &'a [crate::model::evidence::FrameEvidence],
        frames: &'a [RigidFrame],
        gait: &'a GaitFit,
        cfg: &PipelineConfig,
    ) -> ContourInput<'a> {
        ContourInput {
            evidence,
            frames,
            widths: gait.leg_widths_px,
            occlusion: &gait.occlusion,
            near: gait.near_leg,
            direction: gait.track.direction,
            height_px: gait.track.height_px,
            proportions: cfg.model.proportions,
        }
    }
    let tracking = |frames: &[RigidFrame]| {
        track(
            &TrackInput {
                evidence: &fit_evidence,
                frames,
                widths: gait.leg_widths_px,
                geometry: LegGeometry::new(&cfg.model.proportions, gait.track.height_px),
                occlusion: &gait.occlusion,
                near: gait.near_leg,
                direction: gait.track.direction,
            },
            &cfg.track,
        )
    };
    progress(Stage::Contours1);
    let choice = choose_near_leg(&gait, &m, &evidence, tracking, &cfg.contour.labelling);
    let tracked = choice.tracked;
    let first = contour::adapt(&input(&evidence, &tracked, &gait, cfg), &cfg.contour);
    // The paper's second pass: re-estimate the skeletal model from the contours, then adapt again.
    let params = refit(
        &m,
        choice.params,
        &first,
        (&cfg.model.fit, &cfg.contour.refit),
    );
    let model_frames: Vec<RigidFrame> = (0..gait.track.frames.len())
        .map(|k| m.pose(&params, k))
        .collect();
    progress(Stage::Contours2);
    let refit_frames = tracking(&model_frames);
    let contours = contour::adapt(&input(&evidence, &refit_frames, &gait, cfg), &cfg.contour);
    progress(Stage::Assemble);
    let gait = GaitFit {
        rigid: RigidFit {
            params: choice.params,
            ..gait.rigid
        },
        frames: choice.frames.unwrap_or(gait.frames),
        labelling: choice.labelling,
        ..gait
    };
    let finals = combine(&refit_frames, &contours);
    let mut capture = assemble::assemble(
        seq,
        &global,
        &gait,
        &refit_frames,
        &contours,
        &finals,
        cfg,
        params.period_frames,
    );
    filter::apply(&mut capture, &cfg.filter);
    Ok(Outputs {
        edges,
        global,
        gait,
        refit_frames,
        contours,
        capture,
    })
}

impl Outputs {
    /// The rigid model's frames as a capture (each leg with confidence 1), to score a stage against truth.
    pub fn capture_of(
        &self,
        seq: &Sequence,
        frames: &[RigidFrame],
        cfg: &PipelineConfig,
    ) -> Capture {
        let finals: Vec<PerLeg<FinalLeg>> = frames
            .iter()
            .map(|f| {
                f.legs.as_ref().map(|l| FinalLeg {
                    hip_deg: l.hip_deg,
                    knee_deg: l.knee_deg,
                    ankle_deg: l.ankle_deg,
                    confidence: 1.0,
                })
            })
            .collect();
        let period = frames
            .first()
            .map_or(self.gait.rigid.params.period_frames, |_| {
                self.gait.rigid.params.period_frames
            });
        assemble::assemble(
            seq,
            &self.global,
            &self.gait,
            frames,
            &self.contours,
            &finals,
            cfg,
            period,
        )
    }
}
