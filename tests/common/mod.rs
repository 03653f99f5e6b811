//! Helpers shared by the integration tests (a subfolder, so cargo does not build it as a test of its own):
//! the synthetic accuracy tests' scenes, sequences and normative prior (`pipeline_synth`, `gait_model`), and
//! file snapshots for the command-line tests. Each test uses some of them.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use gaitcap::body::body2d::LegGeometry;
use gaitcap::body::WINTER;
use gaitcap::capture::Capture;
use gaitcap::io::{Sequence, SequenceInfo};
use gaitcap::model::normative::NormativeCurves;
use gaitcap::synth::{Background, SynthConfig, Trousers, WalkDirection};
/// The `gaitcap` binary under test, as a command to add arguments to.
pub fn gaitcap() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gaitcap"))
}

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
pub fn sequence(cfg: &SynthConfig, gray: Vec<gaitcap::io::plane::Plane<u8>>) -> Sequence {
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

/// Every file under `dir`, relative to it, sorted (none when `dir` does not exist).
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Every file under `dir` with its bytes (empty when `dir` does not exist).
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    files(dir)
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(dir.join(&f)).unwrap();
            (f, bytes)
        })
        .collect()
}
