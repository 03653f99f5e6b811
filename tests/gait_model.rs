//! The rigid gait model (issue 4) on the synthetic walker against its ground truth, per seed: joint angles of
//! the fitted model beside the raw normative prior at the true phase, and the Hough leg widths (Eq. 4)
//! beside the widths the walker was drawn with.
//!
//! Only the stages up to the model run here (moving edges, global motion, gait model); the final capture is
//! scored by `pipeline_synth`.

use gaitcap::analysis::eval::{evaluate, Evaluation};
use gaitcap::capture::Capture;
use gaitcap::global::{self, GlobalConfig};
use gaitcap::model::{self, GaitFit, ModelConfig};
use gaitcap::preprocess::{self, PreprocessConfig};
use gaitcap::synth::{self, SynthConfig, Trousers};

mod common;
use common::{prior_capture, scene, scene_name, seed_count, sequence};

/// Issue 4's targets, asserted on every scene: RMS error of the rigid model, degrees (hip, knee, ankle), and
/// the relative error of a Hough leg width against the drawn width. Reached: worst scene rigid hip 5.1,
/// knee 8.6, ankle 7.4 deg; worst width 9.3 % (the ankle, seed 19 wide), 4.3 % above the knee.
const TARGET_RIGID_RMS_DEG: [f64; 3] = [6.0, 9.0, 9.0];
const TARGET_WIDTH_ERROR: f64 = 0.10;

/// Seeds whose scene is re-rendered with wide trousers besides the 20 scenes of [`scene`] (which give wide
/// trousers only on seeds 7 and 14): a plain and a cluttered background, both directions, a distractor.
const EXTRA_WIDE_SEEDS: [u64; 3] = [3, 10, 19];

struct Row {
    name: String,
    prior: Evaluation,
    rigid: Evaluation,
    /// Measured and drawn widths, px: hip, knee (thigh), knee (shank), ankle.
    widths: [(f64, f64); 4],
    diag: String,
}

/// The rigid model's angles as a capture scored like any other: the truth's frames where the model is posed,
/// with the model's angles (joints are not scored here).
fn rigid_capture(gait: &GaitFit, truth: &Capture) -> Capture {
    let mut c = truth.clone();
    c.per_frame
        .retain(|f| gait.frames.iter().any(|g| g.index == f.index));
    for f in &mut c.per_frame {
        let g = gait.frames.iter().find(|g| g.index == f.index).unwrap();
        for (leg, pose) in [
            (&mut f.legs.left, &g.legs.left),
            (&mut f.legs.right, &g.legs.right),
        ] {
            leg.hip_deg = pose.hip_deg;
            leg.knee_deg = pose.knee_deg;
            leg.ankle_deg = pose.ankle_deg;
        }
    }
    c
}

/// The model settings for the synthetic walker's body. Its trunk is drawn upright, so its hip joints lie
/// under the centre of the trunk's outline (`hip_behind_trunk` 0); a real walker's lean puts them behind it,
/// which is what the default is for.
fn synthetic_body() -> ModelConfig {
    let mut m = ModelConfig::default();
    m.proportions.hip_behind_trunk = 0.0;
    m
}

fn run(cfg: &SynthConfig) -> Row {
    let out = synth::render(cfg).unwrap();
    let seq = sequence(cfg, out.gray);
    let edges = preprocess::moving_edges(&seq, &PreprocessConfig::default()).unwrap();
    let global = global::estimate(&edges, &GlobalConfig::default()).unwrap();
    let gait = model::estimate(&edges, &global, &synthetic_body()).unwrap();
    let truth = &out.truth;
    let drawn = &truth.extras.other["person"]["leg_widths_px"];
    let d = |k: &str| drawn[k].as_f64().unwrap();
    let w = gait.leg_widths_px;
    let p = gait.rigid.params;
    Row {
        name: scene_name(cfg),
        prior: evaluate(&prior_capture(truth), truth),
        rigid: evaluate(&rigid_capture(&gait, truth), truth),
        widths: [
            (w.hip, d("hip")),
            (w.knee_upper, d("knee_above")),
            (w.knee_lower, d("knee_below")),
            (w.ankle, d("ankle")),
        ],
        diag: format!(
            "score {:.3}/{:.3} scale {:.2}/{:.2}/{:.2} offset {:.1}/{:.1}/{:.1} hough frames {:?}",
            gait.rigid.score,
            gait.rigid.alternative_score,
            p.hip.scale,
            p.knee.scale,
            p.ankle.scale,
            p.hip.offset_deg,
            p.knee.offset_deg,
            p.ankle.offset_deg,
            gait.hough_frames,
        ),
    }
}

fn rel(m: f64, d: f64) -> f64 {
    (m - d) / d
}

/// 20 seeds of `scene` plus wide-trouser variants: prints the per-seed angle and width tables
/// (`cargo test --release --test gait_model -- --nocapture`) and asserts issue 4's targets on every
/// scene.
#[test]
fn rigid_model_and_leg_widths_per_seed() {
    let n = seed_count();
    let scenes: Vec<SynthConfig> = (1..=n)
        .map(scene)
        .chain(EXTRA_WIDE_SEEDS.iter().map(|&s| SynthConfig {
            trousers: Trousers::Wide,
            ..scene(s)
        }))
        .collect();
    let rows: Vec<Row> = scenes.iter().map(run).collect();
    println!(
        "{:<36} {:>17} {:>17}   width error % hip/knee above/knee below/ankle (drawn px)",
        "scene (RMS deg)", "prior hip/kn/ank", "rigid hip/kn/ank",
    );
    let f = |e: &Evaluation| {
        format!(
            "{:5.1} {:5.1} {:5.1}",
            e.angles.hip.rms, e.angles.knee.rms, e.angles.ankle.rms
        )
    };
    for r in &rows {
        let widths: Vec<String> = r
            .widths
            .iter()
            .map(|&(m, d)| format!("{:+5.1} ({d:4.1})", 100.0 * rel(m, d)))
            .collect();
        println!(
            "{:<36} {:>17} {:>17}   {}  {}",
            r.name,
            f(&r.prior),
            f(&r.rigid),
            widths.join(" "),
            r.diag
        );
    }
    let mean = |g: &dyn Fn(&Row) -> f64| rows.iter().map(g).sum::<f64>() / rows.len() as f64;
    let worst = |g: &dyn Fn(&Row) -> f64| rows.iter().map(g).fold(0.0, f64::max);
    println!(
        "mean RMS (deg): prior {:.2}/{:.2}/{:.2}, rigid {:.2}/{:.2}/{:.2}; worst rigid {:.2}/{:.2}/{:.2}",
        mean(&|r| r.prior.angles.hip.rms),
        mean(&|r| r.prior.angles.knee.rms),
        mean(&|r| r.prior.angles.ankle.rms),
        mean(&|r| r.rigid.angles.hip.rms),
        mean(&|r| r.rigid.angles.knee.rms),
        mean(&|r| r.rigid.angles.ankle.rms),
        worst(&|r| r.rigid.angles.hip.rms),
        worst(&|r| r.rigid.angles.knee.rms),
        worst(&|r| r.rigid.angles.ankle.rms),
    );
    let level = ["hip", "knee above", "knee below", "ankle"];
    let worst_width: Vec<String> = (0..4)
        .map(|i| {
            format!(
                "{} {:.1} %",
                level[i],
                100.0 * worst(&|r| rel(r.widths[i].0, r.widths[i].1).abs())
            )
        })
        .collect();
    println!("worst width error: {}", worst_width.join(", "));
    let missing: Vec<&str> = rows
        .iter()
        .filter(|r| {
            let a = &r.rigid.angles;
            let rms = [a.hip.rms, a.knee.rms, a.ankle.rms];
            (0..3).any(|j| rms[j] > TARGET_RIGID_RMS_DEG[j])
                || r.widths
                    .iter()
                    .any(|&(m, d)| rel(m, d).abs() > TARGET_WIDTH_ERROR)
        })
        .map(|r| r.name.as_str())
        .collect();
    println!(
        "{} of {} scenes meet issue 4's targets; missing: {}",
        rows.len() - missing.len(),
        rows.len(),
        missing.join(", ")
    );
    for r in &rows {
        let a = &r.rigid.angles;
        let rms = [a.hip.rms, a.knee.rms, a.ankle.rms];
        for (j, name) in ["hip", "knee", "ankle"].iter().enumerate() {
            assert!(
                rms[j] <= TARGET_RIGID_RMS_DEG[j],
                "{}: rigid {name} RMS {:.2} deg > {}",
                r.name,
                rms[j],
                TARGET_RIGID_RMS_DEG[j]
            );
        }
        for (i, &(m, d)) in r.widths.iter().enumerate() {
            assert!(
                rel(m, d).abs() <= TARGET_WIDTH_ERROR,
                "{}: {} width {m:.1} px against {d:.1} px drawn",
                r.name,
                level[i]
            );
        }
    }
}
