//! Synthetic walker with ground truth: frames, silhouette masks and `truth.json` for every accuracy test.
//!
//! [`render`] draws a side-on walker from a seed and returns the frames, their gray versions, the walker's
//! silhouette masks and the truth ([`Capture`] with format [`TRUTH_FORMAT`]); [`write()`] stores them as
//! `frames/000000.png`, `masks/000000.png` and `truth.json` (the `gaitcap synth` command).
//!
//! Every seed draws its own person (see `walker.rs` for the ranges): stature 1.5-1.95 m, pixel height 0.45-0.6
//! of the image height, cadence 90-125 steps/min, joint curves from Winter's adult subject changed per joint
//! by +-20 % in amplitude and a few degrees in offset, with left/right asymmetry and smooth cycle-to-cycle
//! drift; pelvic rotation of 4-6 degrees (Eq. 2) shifting the hips in antiphase; vertical oscillation of
//! 0.011-0.015 H lowest just after heel strike; the pelvis path keeps the stance foot planted, which fixes the
//! stride length from the leg geometry. The truth angles are computed from the drawn joints with
//! [`crate::body::angles::leg_angles`], so they equal what any stage would measure from those joints.
//!
//! `truth.json` `extras` holds `generator` (the [`SynthConfig`]), `person` (everything drawn for the walker,
//! including `leg_widths_px` at the hip, above and below the knee and at the ankle, `cadence_steps_per_min`,
//! `stride_px`, `stride_m`, `stride_over_height`), `contact` (the largest stance-foot slide in px over one
//! stance, the largest supporting-foot distance from the ground line and the deepest any foot dips below
//! it), `ground_y_px`, `seed`, and `distractor` when there is one.

#[cfg(test)]
pub(crate) mod test_walker;

mod figure;
pub mod motion;
mod palette;
mod raster;
mod rng;
mod scene;
mod walker;

use std::path::{Path, PathBuf};

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::body::angles::leg_angles;
use crate::body::Direction;
use crate::capture::Extras;
use crate::capture::{
    Capture, Contours, FrameRecord, HeelStrikes, LegContour, LegJoints, LegRecord, Legs, Source,
    Subject, CAPTURE_VERSION, TRUTH_FORMAT,
};
use crate::io::plane::Plane;
use crate::output::{OutputError, Overwrite, StagedDir};

use raster::Canvas;
use rng::Rng;
use walker::{LegStyle, Person, Placement, HEEL_INDEX, LEFT, RIGHT, TOE_INDEX};

/// The backdrop behind the walker.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Background {
    /// A studio backdrop: near-uniform, with a slight gradient.
    #[default]
    Plain,
    /// A street: textured buildings, trees and poles at several depths, uneven light, sensor noise and slight
    /// per-frame brightness flicker.
    Clutter,
}

/// Walking direction on screen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WalkDirection {
    /// Left to right (`direction` = +1; the near leg is the right leg).
    #[default]
    Ltr,
    /// Right to left (`direction` = -1; the near leg is the left leg).
    Rtl,
}

impl WalkDirection {
    /// The walking direction: [`Direction::LeftToRight`] for [`WalkDirection::Ltr`].
    pub fn direction(self) -> Direction {
        match self {
            Self::Ltr => Direction::LeftToRight,
            Self::Rtl => Direction::RightToLeft,
        }
    }
}

/// The walker's trousers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Trousers {
    /// Ordinary trousers, tapering from thigh to ankle.
    #[default]
    Normal,
    /// Wide trousers: 1.4-1.6 times wider at the hip, nearly straight outlines.
    Wide,
}

/// Image format of the written frames (masks are always PNG).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameFormat {
    /// Lossless PNG.
    #[default]
    Png,
    /// JPEG at quality [`JPEG_QUALITY`].
    Jpg,
}

/// JPEG quality of `--format jpg`: 90, visually lossless for these images at a tenth of the PNG size.
pub const JPEG_QUALITY: u8 = 90;

/// What to render. Every field has a default (`SynthConfig::default()`), the `gaitcap synth` defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SynthConfig {
    /// Number of frames, at least 1. Default 100.
    pub frames: usize,
    /// Frame rate, frames per second (sets the gait period in frames). Default 25.
    pub fps: f64,
    /// Frame width in pixels, 64-8192. Default 720.
    pub width: u32,
    /// Frame height in pixels, 64-8192. Default 576.
    pub height: u32,
    /// Backdrop. Default plain.
    pub background: Background,
    /// Walking direction. Default left to right.
    pub direction: WalkDirection,
    /// Add a second, smaller and brighter person-like figure walking behind the walker at a clearly different
    /// velocity. Default false.
    pub distractor: bool,
    /// Trousers. Default normal.
    pub trousers: Trousers,
    /// Seed: the same seed gives the same person, motion and images on every run and machine. Default 1.
    pub seed: u64,
    /// Format of the written frames (used by [`write()`] only). Default PNG.
    pub format: FrameFormat,
    /// A BVH take (CMU skeleton) whose sagittal angles, pelvic rotation, cadence and vertical oscillation
    /// drive the walker instead of the normative curves (`--motion`); the clip is taken from the middle of the
    /// take. Default none (and then left out of the truth's `extras.generator`, as before it existed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion: Option<PathBuf>,
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self {
            frames: 100,
            fps: 25.0,
            width: 720,
            height: 576,
            background: Background::Plain,
            direction: WalkDirection::Ltr,
            distractor: false,
            trousers: Trousers::Normal,
            seed: 1,
            format: FrameFormat::Png,
            motion: None,
        }
    }
}

/// A rendered sequence with its truth.
#[derive(Clone, Debug)]
pub struct SynthOutput {
    /// Colour frames.
    pub frames: Vec<Plane<[u8; 3]>>,
    /// The frames in gray, converted exactly as the frame reader converts decoded PNGs (the `image` crate's
    /// luma).
    pub gray: Vec<Plane<u8>>,
    /// The walker's silhouette per frame: 255 where the walker covers at least half a pixel, else 0. The
    /// distractor and the background are not in it.
    pub masks: Vec<Plane<u8>>,
    /// Ground truth, format `gaitcap.truth`: every frame, with `visible` and `heel_strikes` set.
    pub truth: Capture,
}

/// A synthetic sequence that cannot be rendered or written.
#[derive(Debug, Error)]
pub enum SynthError {
    /// A setting is out of range.
    #[error("invalid synth setting: {0}")]
    Config(String),
    /// Writing the results failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A frame could not be encoded.
    #[error("cannot encode {path}")]
    Encode {
        /// The file.
        path: String,
        /// The cause.
        source: image::ImageError,
    },
    /// The truth could not be serialised.
    #[error("cannot write truth.json")]
    Json(#[from] serde_json::Error),
    /// The take given to drive the walker cannot be used.
    #[error(transparent)]
    Take(#[from] motion::MotionError),
    /// The take cannot drive this sequence (too short).
    #[error("{0}")]
    Motion(String),
}

/// Largest frame side accepted (pixels).
const MAX_SIDE: u32 = 8192;
/// Smallest frame side accepted (pixels): below this the walker is a few pixels tall.
const MIN_SIDE: u32 = 64;
/// Random streams, so each part of the generator draws independently of the others.
const STREAM_PERSON: u64 = 1;
const STREAM_PLACE: u64 = 2;
const STREAM_SCENE: u64 = 3;
const STREAM_DISTRACTOR: u64 = 4;
/// Pixel height of the walker as a fraction of the image height (the issue: 0.45-0.6).
pub const HEIGHT_FRACTION: (f64, f64) = (0.45, 0.6);
/// Strides that must fit across the width with the walker fully in view; the pixel height is capped so that
/// 2.2 strides plus the walker's own extent (about 0.7 H with the legs apart) fit, so a long enough sequence
/// holds at least 2 full gait cycles in view.
const STRIDES_IN_VIEW: f64 = 2.2;
/// Walker extent along x with the legs apart and the arms swinging, units of H (measured on the drawn figure).
const EXTENT_H: f64 = 0.7;

fn check(config: &SynthConfig) -> Result<(), SynthError> {
    let bad = |m: String| Err(SynthError::Config(m));
    if config.frames == 0 {
        return bad("`frames` must be at least 1".into());
    }
    if !(config.fps.is_finite() && config.fps > 0.0) {
        return bad(format!(
            "`fps` must be a positive number, got {}",
            config.fps
        ));
    }
    for (name, v) in [("width", config.width), ("height", config.height)] {
        if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
            return bad(format!(
                "`{name}` must be {MIN_SIDE}-{MAX_SIDE} pixels, got {v}"
            ));
        }
    }
    Ok(())
}

/// One rendered frame: colour, gray, mask and truth record.
type RenderedFrame = (Plane<[u8; 3]>, Plane<u8>, Plane<u8>, FrameRecord);

/// A person placed in the image.
struct Walk {
    person: Person,
    place: Placement,
}

/// Bright, saturated clothes for the distractor, so it has stronger edges than the walker.
const DISTRACTOR_COLOURS: [[f32; 3]; 5] = [
    [250.0, 235.0, 60.0],
    [250.0, 70.0, 40.0],
    [245.0, 245.0, 245.0],
    [40.0, 230.0, 250.0],
    [250.0, 120.0, 220.0],
];

/// Renders the sequence described by `config`.
///
/// # Errors
/// [`SynthError::Config`] if a setting is out of range.
pub fn render(config: &SynthConfig) -> Result<SynthOutput, SynthError> {
    check(config)?;
    let (w, h) = (config.width as usize, config.height as usize);
    let (wf, hf) = (f64::from(config.width), f64::from(config.height));
    let n = config.frames;
    let direction = config.direction.direction();
    let style = match config.trousers {
        Trousers::Normal => LegStyle::Normal,
        Trousers::Wide => LegStyle::Wide,
    };
    let t0 = -2.0;
    // The pelvis path spans whole gait cycles, so its mean speed is the stride over the period however short
    // the sequence is.
    // A take has no cycles beyond its own: the path of a take-driven walker spans just the frames drawn.
    let span = |p: &Person| {
        if p.take.is_some() {
            n as f64 + 4.0
        } else {
            p.period_frames * ((n as f64 + 4.0) / p.period_frames).ceil()
        }
    };

    let mut prng = Rng::stream(config.seed, STREAM_PERSON);
    let mut person = Person::draw(&mut prng, config.fps, style);
    if let Some(path) = &config.motion {
        drive_from_take(&mut person, path, config, t0)?;
    }
    let trajectory = person.trajectory(t0, t0 + span(&person));
    let stride_h = trajectory.mean_speed() * person.period_frames;

    let mut rng = Rng::stream(config.seed, STREAM_PLACE);
    let wanted = rng.range(HEIGHT_FRACTION.0, HEIGHT_FRACTION.1) * hf;
    let scale = wanted.min(wf / (STRIDES_IN_VIEW * stride_h + EXTENT_H));
    let ground_y = hf * rng.range(0.88, 0.95);
    // Frames the walker can be fully in view, and the frame at which it crosses the centre of the image: the
    // middle of the sequence, moved at random by up to 5 % of it where the sequence is longer than that.
    let speed_px = trajectory.mean_speed() * scale;
    let in_view = (wf - EXTENT_H * scale) / speed_px;
    let slack = (0.5 * (n as f64 - in_view)).clamp(0.0, 0.05 * n as f64);
    let t_centre = 0.5 * (n as f64 - 1.0) + rng.sym(slack);
    let place_at = |traj: walker::Trajectory, tc: f64, ground: f64, dir: Direction, s: f64| {
        let (x_c, _) = traj.at(tc);
        let (x_0, _) = traj.at(0.0);
        Placement {
            x_at_0: 0.5 * wf - dir.sign() * (x_c - x_0) * s,
            trajectory: traj,
            ground_y: ground,
            direction: dir,
            scale: s,
        }
    };
    let walk = Walk {
        place: place_at(trajectory, t_centre, ground_y, direction, scale),
        person,
    };

    let distractor = config.distractor.then(|| {
        let mut r = Rng::stream(config.seed, STREAM_DISTRACTOR);
        let mut p = Person::draw(&mut r, config.fps, LegStyle::Normal);
        p.palette.trousers = DISTRACTOR_COLOURS[r.index(DISTRACTOR_COLOURS.len())];
        p.palette.shirt = DISTRACTOR_COLOURS[r.index(DISTRACTOR_COLOURS.len())];
        let s = scale * r.range(0.55, 0.75);
        let g = ground_y - r.range(0.06, 0.12) * scale;
        let dir = if r.chance(0.5) { -direction } else { direction };
        let tc = t_centre + r.sym(0.1 * n as f64);
        let traj = p.trajectory(t0, t0 + span(&p));
        Walk {
            place: place_at(traj, tc, g, dir, s),
            person: p,
        }
    });

    let mut srng = Rng::stream(config.seed, STREAM_SCENE);
    let kind = match config.background {
        Background::Plain => scene::Kind::Plain,
        Background::Clutter => scene::Kind::Clutter,
    };
    let scene = scene::Scene::new(kind, w, h, ground_y, scale, &mut srng);
    let texture_key = srng.next_u64();

    let rendered: Vec<RenderedFrame> = (0..n)
        .into_par_iter()
        .map(|i| {
            let t = i as f64;
            let mut canvas = Canvas::from_background(w, h, &scene.image);
            if let Some(d) = &distractor {
                let pose = d.place.pose(&d.person, t);
                let fig = figure::build(
                    &d.person,
                    &pose,
                    d.place.scale,
                    d.place.direction,
                    texture_key ^ 0xD15,
                );
                fig.draw(&mut canvas, false);
            }
            let pose = walk.place.pose(&walk.person, t);
            let fig = figure::build(&walk.person, &pose, scale, direction, texture_key);
            fig.draw(&mut canvas, true);
            let rgb = scene.finish(&canvas, i);
            let img = image::RgbImage::from_raw(
                w as u32,
                h as u32,
                rgb.iter().flatten().copied().collect(),
            )
            .expect("buffer size matches the frame");
            let gray = image::DynamicImage::ImageRgb8(img).to_luma8();
            let mask: Vec<u8> = canvas
                .mask
                .iter()
                .map(|&m| if m >= 0.5 { 255 } else { 0 })
                .collect();
            let record = frame_record(i, &pose, &fig, direction, scale, wf, hf);
            (
                Plane::from_vec(w, h, rgb),
                Plane::from_vec(w, h, gray.into_raw()),
                Plane::from_vec(w, h, mask),
                record,
            )
        })
        .collect();

    let mut frames = Vec::with_capacity(n);
    let mut gray = Vec::with_capacity(n);
    let mut masks = Vec::with_capacity(n);
    let mut per_frame = Vec::with_capacity(n);
    for (f, g, m, r) in rendered {
        frames.push(f);
        gray.push(g);
        masks.push(m);
        per_frame.push(r);
    }

    let p = &walk.person;
    let strikes = |offset: f64| -> Vec<f64> {
        let k0 = (p.phase0 - offset).floor() as i64;
        (k0..)
            .map(|k| (k as f64 + offset - p.phase0) * p.period_frames)
            .skip_while(|&t| t < 0.0)
            .take_while(|&t| t <= (n - 1) as f64)
            .collect()
    };
    let extras = truth_extras(config, &walk, distractor.as_ref(), ground_y, stride_h);
    let truth = Capture {
        format: TRUTH_FORMAT.into(),
        version: CAPTURE_VERSION,
        source: Source {
            frames: n,
            fps: config.fps,
            width: config.width,
            height: config.height,
        },
        subject: Subject {
            direction,
            height_px: scale,
            height_m: p.height_m,
            velocity_px_per_frame: direction.sign() * speed_px,
            gait_period_frames: p.period_frames,
        },
        per_frame,
        heel_strikes: Some(HeelStrikes {
            left: strikes(0.5),
            right: strikes(0.0),
        }),
        extras: Extras::from_json(extras),
    };
    Ok(SynthOutput {
        frames,
        gray,
        masks,
        truth,
    })
}

/// The person's whole ground truth as drawn (trajectory, widths, contact figures, the take and distractor
/// when there are), kept in the truth file's extras.
fn truth_extras(
    config: &SynthConfig,
    walk: &Walk,
    distractor: Option<&Walk>,
    ground_y: f64,
    stride_h: f64,
) -> serde_json::Value {
    let (p, scale, n) = (&walk.person, walk.place.scale, config.frames);
    let hf = f64::from(config.height);
    let contact = p.contact_stats(0.0, (n - 1) as f64, &walk.place);
    let (bob_amp, bob_low) = walk.place.trajectory.vertical_fit(|t| p.phase(t));
    let widths_px = |w: &walker::LegWidths| {
        serde_json::json!({
            "hip": w.hip * scale, "knee_above": w.knee_above * scale,
            "knee_below": w.knee_below * scale, "ankle": w.ankle * scale,
        })
    };
    let mut extras = serde_json::json!({
        "generator": config,
        "seed": config.seed,
        "ground_y_px": ground_y,
        "person": {
            "height_m": p.height_m,
            "height_px": scale,
            "height_fraction_of_image": scale / hf,
            "cadence_steps_per_min": p.cadence_steps_per_min,
            "gait_period_frames": p.period_frames,
            "stride_over_height": stride_h,
            "stride_px": stride_h * scale,
            "stride_m": stride_h * p.height_m,
            "speed_m_per_s": stride_h * p.height_m / p.period_frames * config.fps,
            "leg_widths_px": widths_px(&p.widths),
            "vertical_oscillation_px": bob_amp * scale,
            "vertical_lowest_phase": bob_low,
            "drawn": p,
        },
        "contact": contact,
    });
    if let Some(take) = &p.take {
        extras["motion"] = serde_json::json!({
            "take_start_s": take.start_s,
            "take_fps": take.motion.fps,
            "take_period_s": take.motion.period_s,
            "take_stature_m": take.motion.stature_m,
        });
    }
    if let Some(d) = distractor {
        extras["distractor"] = serde_json::json!({
            "height_px": d.place.scale,
            "direction": d.place.direction,
            "velocity_px_per_frame": d.place.direction.sign() * d.place.trajectory.mean_speed() * d.place.scale,
            "ground_y_px": d.place.ground_y,
        });
    }
    extras
}

/// Makes the take at `path` drive `person` (`synth --motion`), its middle under the frames drawn.
fn drive_from_take(
    person: &mut Person,
    path: &std::path::Path,
    config: &SynthConfig,
    t0: f64,
) -> Result<(), SynthError> {
    let n = config.frames;
    let take = motion::TakeMotion::from_bvh(path)?;
    // The pelvis path spans frames t0..t0 + span; the take must cover it, centred.
    let needed_s = (n as f64 + 4.0) / config.fps;
    if needed_s > take.duration_s() {
        return Err(SynthError::Motion(format!(
            "{}: the take walks for {:.2} s, but {n} frames at {} fps need {needed_s:.2} s of it",
            path.display(),
            take.duration_s(),
            config.fps
        )));
    }
    let start_s = 0.5 * (take.duration_s() - needed_s) - t0 / config.fps;
    person.drive_with(take, start_s, config.fps);
    Ok(())
}

fn px(p: DVec2) -> [f64; 2] {
    [p.x, p.y]
}

/// The truth record of one frame.
fn frame_record(
    index: usize,
    pose: &walker::Pose,
    fig: &figure::Figure,
    direction: Direction,
    scale: f64,
    width: f64,
    height: f64,
) -> FrameRecord {
    let leg = |i: usize| {
        let l = &pose.legs[i];
        let heel = l.foot_point(
            walker::FOOT_OUTLINE[HEEL_INDEX].0,
            walker::FOOT_OUTLINE[HEEL_INDEX].1,
            scale,
        );
        let toe = l.foot_point(
            walker::FOOT_OUTLINE[TOE_INDEX].0,
            walker::FOOT_OUTLINE[TOE_INDEX].1,
            scale,
        );
        let a = leg_angles(l.hip, l.knee, l.ankle, toe, direction);
        LegRecord {
            hip_deg: a.hip_deg,
            knee_deg: a.knee_deg,
            ankle_deg: a.ankle_deg,
            confidence: 1.0,
            joints_px: LegJoints {
                hip: px(l.hip),
                knee: px(l.knee),
                ankle: px(l.ankle),
                heel: px(heel),
                toe: px(toe),
            },
        }
    };
    let contour = |i: usize| LegContour {
        front: fig.leg_contours[i].0.iter().map(|p| px(*p)).collect(),
        back: fig.leg_contours[i].1.iter().map(|p| px(*p)).collect(),
    };
    let (lo, hi) = fig.bbox();
    FrameRecord {
        index,
        pelvis_px: px(pose.pelvis),
        pelvis_rotation_deg: pose.pelvis_rotation_deg,
        legs: Legs {
            left: leg(LEFT),
            right: leg(RIGHT),
        },
        contours: Contours {
            left_leg: contour(LEFT),
            right_leg: contour(RIGHT),
            body: fig.body.iter().map(|p| px(*p)).collect(),
        },
        visible: Some(lo.x >= 0.0 && lo.y >= 0.0 && hi.x <= width && hi.y <= height),
        raw: None,
    }
}

/// Writes `output` to `dir`: `frames/NNNNNN.png` (or `.jpg`), `masks/NNNNNN.png` and `truth.json`, through a
/// staging folder so a failed run leaves nothing half-written. `progress` is called once per frame written.
///
/// # Errors
/// [`SynthError::Output`] if `dir` holds results and `overwrite` is [`Overwrite::Refuse`], or a write fails;
/// [`SynthError::Encode`] if a frame cannot be encoded.
pub fn write(
    output: &SynthOutput,
    config: &SynthConfig,
    dir: &Path,
    overwrite: Overwrite,
    progress: &(dyn Fn() + Sync),
) -> Result<PathBuf, SynthError> {
    let staged = StagedDir::new(dir, overwrite)?;
    let root = staged.path().to_path_buf();
    let mkdir = |p: &Path| {
        std::fs::create_dir_all(p).map_err(|source| OutputError::Write {
            path: p.display().to_string(),
            source,
        })
    };
    mkdir(&root.join("frames"))?;
    mkdir(&root.join("masks"))?;
    let ext = match config.format {
        FrameFormat::Png => "png",
        FrameFormat::Jpg => "jpg",
    };
    (0..output.frames.len())
        .into_par_iter()
        .try_for_each(|i| -> Result<(), SynthError> {
            let f = &output.frames[i];
            let (w, h) = (f.width() as u32, f.height() as u32);
            let frame_path = root.join("frames").join(format!("{i:06}.{ext}"));
            let rgb: Vec<u8> = f.as_slice().iter().flatten().copied().collect();
            encode(
                &frame_path,
                &rgb,
                w,
                h,
                image::ExtendedColorType::Rgb8,
                config.format,
            )?;
            let mask_path = root.join("masks").join(format!("{i:06}.png"));
            encode(
                &mask_path,
                output.masks[i].as_slice(),
                w,
                h,
                image::ExtendedColorType::L8,
                FrameFormat::Png,
            )?;
            progress();
            Ok(())
        })?;
    let truth_path = root.join("truth.json");
    // Compact JSON: a 100-frame truth is about a third of the pretty-printed size.
    let mut text = serde_json::to_string(&output.truth)?;
    text.push('\n');
    crate::output::write_bytes_atomic(&truth_path, text.as_bytes())?;
    Ok(staged.commit()?)
}

fn encode(
    path: &Path,
    data: &[u8],
    w: u32,
    h: u32,
    colour: image::ExtendedColorType,
    format: FrameFormat,
) -> Result<(), SynthError> {
    use image::ImageEncoder;
    let err = |source| SynthError::Encode {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(path).map_err(|e| err(image::ImageError::IoError(e)))?;
    let mut out = std::io::BufWriter::new(file);
    match format {
        FrameFormat::Png => image::codecs::png::PngEncoder::new(&mut out)
            .write_image(data, w, h, colour)
            .map_err(err),
        FrameFormat::Jpg => {
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, JPEG_QUALITY)
                .write_image(data, w, h, colour)
                .map_err(err)
        }
    }
}

#[cfg(test)]
mod tests;
