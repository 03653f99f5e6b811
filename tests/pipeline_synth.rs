//! The whole extraction on the synthetic walker against its ground truth: the rigid gait model (issue 4)
//! and the final capture (issue 5) against the raw normative prior, per seed.

use gaitcap::analysis::eval::{evaluate, Evaluation};
use gaitcap::capture::Capture;
use gaitcap::pipeline::{self, PipelineConfig};
use gaitcap::synth::{self, Background, SynthConfig, WalkDirection};

mod common;
use common::{prior_capture, scene, scene_name, seed_count, sequence};

struct Row {
    name: String,
    rigid: Evaluation,
    capture: Evaluation,
    prior: Evaluation,
    diag: String,
}

fn run(seed: u64) -> Row {
    let cfg = scene(seed);
    let out = synth::render(&cfg).unwrap();
    let seq = sequence(&cfg, out.gray);
    let pcfg = PipelineConfig {
        height_m: out.truth.subject.height_m,
        ..PipelineConfig::default()
    };
    let res = pipeline::run(&seq, &pcfg, &mut |_| {}).unwrap();
    let rigid = res.capture_of(&seq, &res.gait.frames, &pcfg);
    let truth = out.truth.clone();
    Row {
        name: scene_name(&cfg),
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

fn mean(rows: &[Row], f: impl Fn(&Row) -> f64) -> f64 {
    rows.iter().map(f).sum::<f64>() / rows.len() as f64
}

/// 20 seeds mixing plain and cluttered backgrounds, both directions, distractors and wide trousers (the
/// scene of each seed is in `scene`). Prints the per-seed table (`-- --nocapture`) and asserts the levels
/// gaitcap reaches: see README.md for the measured table.
#[test]
fn capture_beats_the_rigid_model_and_the_prior() {
    let n = seed_count();
    let rows: Vec<Row> = (1..=n).map(run).collect();
    println!(
        "{:<34} {:>17} {:>17} {:>17} {:>6} {:>6} {:>5}",
        "scene (RMS deg)",
        "prior hip/kn/ank",
        "rigid hip/kn/ank",
        "final hip/kn/ank",
        "2D %H",
        "cover",
        "swap"
    );
    let f = |e: &Evaluation| {
        format!(
            "{:5.1} {:5.1} {:5.1}",
            e.angles.hip.rms, e.angles.knee.rms, e.angles.ankle.rms
        )
    };
    for r in &rows {
        println!(
            "{:<34} {:>17} {:>17} {:>17} {:>6.2} {:>6.2} {:>5}  {}",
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
    type Pick = fn(&Evaluation) -> f64;
    let joints: [(&str, Pick); 3] = [
        ("hip", |e| e.angles.hip.rms),
        ("knee", |e| e.angles.knee.rms),
        ("ankle", |e| e.angles.ankle.rms),
    ];
    let mut summary = String::from("mean RMS over seeds (deg):");
    for (name, pick) in joints {
        let (p, r, c) = (
            mean(&rows, |x| pick(&x.prior)),
            mean(&rows, |x| pick(&x.rigid)),
            mean(&rows, |x| pick(&x.capture)),
        );
        summary += &format!(" {name} prior {p:.2} rigid {r:.2} final {c:.2};");
        assert!(
            c < r && c < p,
            "{name}: the capture must beat the rigid model and the prior: {summary}"
        );
    }
    let pelvis = mean(&rows, |x| x.capture.angles.pelvis_rotation.rms);
    println!("{summary} pelvis rotation final {pelvis:.2}");
    // Means over seeds: issue 5's targets (hip 4, knee 5, ankle 7, pelvis 3) and issue 4's for the rigid
    // model (hip 6, knee 9, ankle 9).
    assert!(
        mean(&rows, |x| x.capture.angles.hip.rms) <= 4.0,
        "{summary}"
    );
    assert!(
        mean(&rows, |x| x.capture.angles.knee.rms) <= 5.0,
        "{summary}"
    );
    assert!(
        mean(&rows, |x| x.capture.angles.ankle.rms) <= 7.0,
        "{summary}"
    );
    assert!(pelvis <= 3.0, "{summary}");
    assert!(mean(&rows, |x| x.rigid.angles.hip.rms) <= 6.0, "{summary}");
    assert!(mean(&rows, |x| x.rigid.angles.knee.rms) <= 9.0, "{summary}");
    assert!(
        mean(&rows, |x| x.rigid.angles.ankle.rms) <= 9.0,
        "{summary}"
    );
    // Every seed: no left/right swap, the walker covered, joints where they are, no angle far off.
    for r in &rows {
        let c = &r.capture;
        assert!(!c.legs_swapped, "{}: legs swapped", r.name);
        assert!(c.direction_correct, "{}: direction", r.name);
        assert!(c.coverage >= 0.95, "{}: coverage {:.3}", r.name, c.coverage);
        assert!(
            c.joints.median_pct <= 1.5,
            "{}: 2-D joint median {:.2} %H",
            r.name,
            c.joints.median_pct
        );
        assert!(
            c.angles.hip.rms <= 6.0 && c.angles.knee.rms <= 6.0 && c.angles.ankle.rms <= 7.0,
            "{}: {:?}",
            r.name,
            c.angles
        );
        assert!(
            c.period_error_frames.abs() <= 0.5,
            "{}: period error {:.2}",
            r.name,
            c.period_error_frames
        );
    }
}

/// Mean leg width (front-to-back contour distance) at each of the contour points, hip (0) to ankle (last),
/// over all captured frames and both legs, as a percentage of the walker's height in pixels.
fn mean_leg_shape(c: &Capture) -> Vec<f64> {
    let n = c.per_frame[0].contours.left_leg.front.len();
    let mut sum = vec![0.0; n];
    let mut count = 0.0;
    for f in &c.per_frame {
        for leg in [&f.contours.left_leg, &f.contours.right_leg] {
            for (i, (a, b)) in leg.front.iter().zip(&leg.back).enumerate() {
                sum[i] += (a[0] - b[0]).hypot(a[1] - b[1]);
            }
            count += 1.0;
        }
    }
    sum.iter()
        .map(|s| 100.0 * s / count / c.subject.height_px)
        .collect()
}

/// Eq. 10 of the paper: for each synthetic person (a seed draws the person), the standard deviation over
/// sequences of that person (four scenes: plain and cluttered, both directions, a distractor) of the mean leg
/// width at each leg-length index. The paper reports it for its database (Fig. 11); here it is printed and
/// must stay small next to the width itself.
#[test]
fn leg_shape_is_consistent_across_sequences_of_one_person() {
    let scenes = [
        (Background::Plain, WalkDirection::Ltr, false),
        (Background::Clutter, WalkDirection::Ltr, false),
        (Background::Plain, WalkDirection::Rtl, false),
        (Background::Clutter, WalkDirection::Ltr, true),
    ];
    println!("Eq. 10 leg-shape consistency (sigma over 4 sequences, % of height), hip -> ankle:");
    let mut worst = 0.0f64;
    for person in 1..=3u64 {
        let shapes: Vec<Vec<f64>> = scenes
            .iter()
            .map(|&(background, direction, distractor)| {
                let cfg = SynthConfig {
                    seed: person,
                    background,
                    direction,
                    distractor,
                    ..SynthConfig::default()
                };
                let out = synth::render(&cfg).unwrap();
                let seq = sequence(&cfg, out.gray);
                let res = pipeline::run(&seq, &PipelineConfig::default(), &mut |_| {}).unwrap();
                mean_leg_shape(&res.capture)
            })
            .collect();
        let n = shapes[0].len();
        let k = shapes.len() as f64;
        let mu: Vec<f64> = (0..n)
            .map(|i| shapes.iter().map(|s| s[i]).sum::<f64>() / k)
            .collect();
        let sigma: Vec<f64> = (0..n)
            .map(|i| {
                (shapes.iter().map(|s| (s[i] - mu[i]).powi(2)).sum::<f64>() / (k - 1.0)).sqrt()
            })
            .collect();
        let row: Vec<String> = sigma.iter().map(|s| format!("{s:.2}")).collect();
        let rel = sigma
            .iter()
            .zip(&mu)
            .map(|(s, m)| s / m)
            .fold(0.0, f64::max);
        println!(
            "  person {person}: sigma {}  (mean width {:.1} %H, worst sigma/mean {:.1} %)",
            row.join(" "),
            mu.iter().sum::<f64>() / n as f64,
            100.0 * rel
        );
        worst = worst.max(rel);
    }
    assert!(
        worst < 0.15,
        "leg shape varies by up to {:.1} % of its width between sequences of one person",
        100.0 * worst
    );
}
