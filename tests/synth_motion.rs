//! `gaitcap synth --motion FILE.bvh` (issue 16): the synthetic walker driven by a real CMU take. Its truth
//! angles are the take's own sagittal angles at the same take times, and a capture on it runs end to end.

use std::path::PathBuf;

use gaitcap::analysis::eval::{evaluate_with, LegLabels};
use gaitcap::pipeline::{self, PipelineConfig};
use gaitcap::synth::motion::TakeMotion;
use gaitcap::synth::{self, SynthConfig};

mod common;

fn take_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/mocap/cmu_16_15.bvh")
}

#[test]
fn the_truth_follows_the_take_and_a_capture_runs() {
    let cfg = SynthConfig {
        frames: 75,
        motion: Some(take_path()),
        ..SynthConfig::default()
    };
    let out = synth::render(&cfg).unwrap();
    let take = TakeMotion::from_bvh(&take_path()).unwrap();
    let start = out.truth.extras.other["motion"]["take_start_s"]
        .as_f64()
        .unwrap();
    let mut worst = [0.0f64; 2];
    for f in &out.truth.per_frame {
        let s = take.sample(start + f.index as f64 / cfg.fps);
        for (k, leg) in [&f.legs.right, &f.legs.left].into_iter().enumerate() {
            worst[0] = worst[0].max((leg.hip_deg - s.thigh_deg[k]).abs());
            worst[1] = worst[1].max((leg.knee_deg - s.knee_deg[k]).abs());
        }
    }
    // The drawn skeleton is posed with the take's angles; the truth measures them back from the 2-D joints.
    assert!(
        worst[0] < 0.01 && worst[1] < 0.01,
        "truth vs take: hip {:.4}, knee {:.4} deg",
        worst[0],
        worst[1]
    );
    let period = out.truth.subject.gait_period_frames;
    assert!(
        (period - take.period_s * cfg.fps).abs() < 1e-6,
        "period {period}"
    );
    let seq = common::sequence(&cfg, out.gray);
    let pcfg = PipelineConfig {
        height_m: out.truth.subject.height_m,
        ..PipelineConfig::default()
    };
    let res = pipeline::run(&seq, &pcfg, &mut |_| {}).unwrap();
    let e = evaluate_with(&res.capture, &out.truth, LegLabels::AsLabelled);
    println!(
        "capture on the take-driven walker: hip {:.2} knee {:.2} ankle {:.2} deg RMS, coverage {:.2}, swapped {}",
        e.angles.hip.rms, e.angles.knee.rms, e.angles.ankle.rms, e.coverage, e.legs_swapped
    );
    assert!(e.coverage > 0.9, "coverage {}", e.coverage);
    assert!(
        e.period_error_frames.abs() < 1.0,
        "period error {}",
        e.period_error_frames
    );
}

#[test]
fn a_take_too_short_for_the_clip_is_refused_with_the_numbers() {
    let cfg = SynthConfig {
        frames: 400,
        motion: Some(take_path()),
        ..SynthConfig::default()
    };
    let e = synth::render(&cfg).err().unwrap().to_string();
    assert!(
        e.contains("cmu_16_15.bvh") && e.contains("walks for"),
        "{e}"
    );
}
