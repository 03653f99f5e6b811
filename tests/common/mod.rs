//! Helpers shared by the synthetic accuracy tests (`pipeline_synth`, `gait_model`): the scene of each seed
//! the in-memory sequence of a render and the raw normative prior at the true phase.

use gaitcap::body::WINTER;
use gaitcap::capture::Capture;
use gaitcap::io::{Sequence, SequenceInfo};
use gaitcap::model::body2d::LegGeometry;
use gaitcap::model::normative::NormativeCurves;
use gaitcap::synth::{Background, SynthConfig, Trousers, WalkDirection};

/// How many seeds to run: `GAITCAP_SEEDS` if set (for a quicker look), else 20.
pub fn seed_count() -> u64 {
    std::env::var("GAITCAP_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20)
}

/// The scene of a seed: cluttered on even seeds, right to left on multiples of 3, a distractor on multiples
/// of 5, wide trousers on multiples of 7.
pub fn scene(seed: u64) -> SynthConfig {
    SynthConfig {
        seed,
        background: if seed.is_multiple_of(2) {
            Background::Clutter
        } else {
            Background::Plain
        },
        direction: if seed.is_multiple_of(3) {
            WalkDirection::Rtl
        } else {
            WalkDirection::Ltr
        },
        distractor: seed.is_multiple_of(5),
        trousers: if seed.is_multiple_of(7) {
            Trousers::Wide
        } else {
            Trousers::Normal
        },
        ..SynthConfig::default()
    }
}

/// A short name of a scene for the per-seed tables.
pub fn scene_name(cfg: &SynthConfig) -> String {
    format!(
        "seed {:2} {:?} {:?}{}{}",
        cfg.seed,
        cfg.background,
        cfg.direction,
        if cfg.distractor { " distractor" } else { "" },
        if cfg.trousers == Trousers::Wide {
            " wide"
        } else {
            ""
        }
    )
}

/// The in-memory sequence of a synthetic render, as the frame reader would give it.
pub fn sequence(cfg: &SynthConfig, gray: Vec<gaitcap::plane::Plane<u8>>) -> Sequence {
    Sequence {
        info: SequenceInfo {
            width: cfg.width as usize,
            height: cfg.height as usize,
            fps: cfg.fps,
            frames: gray.len(),
            source: format!("synth seed {}", cfg.seed).into(),
        },
        gray,
        colour: None,
    }
}

/// The normative mean at the TRUE phase of each leg: what a method that only replays the prior would give.
pub fn prior_capture(truth: &Capture) -> Capture {
    let curves = NormativeCurves::embedded();
    let offset = LegGeometry::new(&WINTER, 1.0).ankle_offset_deg;
    let hs = truth.heel_strikes.clone().unwrap();
    let period = truth.subject.gait_period_frames;
    let mut c = truth.clone();
    for f in &mut c.per_frame {
        for (leg, strikes) in [(&mut f.legs.left, &hs.left), (&mut f.legs.right, &hs.right)] {
            let t0 = strikes[0];
            let phase = ((f.index as f64 - t0) / period).rem_euclid(1.0);
            leg.hip_deg = curves.hip.mean.sample(phase);
            leg.knee_deg = curves.knee.mean.sample(phase);
            // The clinical ankle plus the model's own image-plane foot offset (what the model starts from).
            leg.ankle_deg = curves.ankle.mean.sample(phase) + offset;
        }
    }
    c
}
