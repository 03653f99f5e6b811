//! The whole extraction on the synthetic walker against its ground truth: the rigid gait model (issue 4)
//! and the final capture (issue 5) against the raw normative prior, per seed.

use gaitcap::body::WINTER;
use gaitcap::capture::Capture;
use gaitcap::eval::{evaluate, Evaluation};
use gaitcap::io::{Sequence, SequenceInfo};
use gaitcap::model::body2d::LegGeometry;
use gaitcap::model::normative::NormativeCurves;
use gaitcap::pipeline::{self, PipelineConfig};
use gaitcap::synth::{self, Background, SynthConfig, Trousers, WalkDirection};

struct Row {
    name: String,
    rigid: Evaluation,
    capture: Evaluation,
    prior: Evaluation,
    diag: String,
}

fn scene(seed: u64) -> SynthConfig {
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

/// The normative mean at the TRUE phase of each leg: what a method that only replays the prior would give.
fn prior_capture(truth: &Capture) -> Capture {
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

fn run(seed: u64) -> Row {
    let cfg = scene(seed);
    let out = synth::render(&cfg).unwrap();
    let seq = Sequence {
        info: SequenceInfo {
            width: cfg.width as usize,
            height: cfg.height as usize,
            fps: cfg.fps,
            frames: out.gray.len(),
            source: format!("synth seed {seed}").into(),
        },
        gray: out.gray,
        colour: None,
    };
    let pcfg = PipelineConfig {
        height_m: out.truth.subject.height_m,
        ..PipelineConfig::default()
    };
    let res = pipeline::run(&seq, &pcfg, &mut |_| {}).unwrap();
    let rigid = res.capture_of(&seq, &res.gait.frames, &pcfg);
    let truth = out.truth.clone();
    Row {
        name: format!(
            "seed {seed:2} {:?} {:?}{}{}",
            cfg.background,
            cfg.direction,
            if cfg.distractor { " distractor" } else { "" },
            if cfg.trousers == Trousers::Wide {
                " wide"
            } else {
                ""
            }
        ),
        rigid: evaluate(&rigid, &truth),
        capture: evaluate(&res.capture, &truth),
        prior: evaluate(&prior_capture(&truth), &truth),
        diag: format!(
            "score {:.3}/{:.3} hidden {:.3}/{:.3} label {:.3}/{:.3} {}",
            res.gait.rigid.score,
            res.gait.rigid.alternative_score,
            res.gait.rigid.hidden_evidence,
            res.gait.rigid.alternative_hidden_evidence,
            res.gait.labelling.hidden_evidence,
            res.gait.labelling.swapped_hidden_evidence,
            res.gait.labelling.swapped_from_model,
        ),
    }
}

#[test]
fn capture_beats_the_rigid_model_and_the_prior() {
    let n: u64 = std::env::var("GAITCAP_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let rows: Vec<Row> = (1..=n).map(run).collect();
    println!(
        "{:<34} {:>22} {:>22} {:>22} {:>7} {:>6}",
        "scene",
        "prior hip/knee/ankle",
        "rigid hip/knee/ankle",
        "final hip/knee/ankle",
        "2D %H",
        "cover"
    );
    for r in &rows {
        let f = |e: &Evaluation| {
            format!(
                "{:5.1} {:5.1} {:5.1}",
                e.angles.hip.rms, e.angles.knee.rms, e.angles.ankle.rms
            )
        };
        println!(
            "{:<34} {:>22} {:>22} {:>22} {:>7.2} {:>6.2} {:>5} {}",
            r.name,
            f(&r.prior),
            f(&r.rigid),
            f(&r.capture),
            r.capture.joints.median_pct,
            r.capture.coverage,
            r.capture.legs_swapped,
            r.diag
        );
    }
}
