use gaitcap::io::{Sequence, SequenceInfo};
use gaitcap::pipeline::{self, PipelineConfig};
use gaitcap::synth::{self, Background, SynthConfig};

#[test]
fn diag() {
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let cfg = SynthConfig {
        seed,
        background: if seed % 2 == 0 {
            Background::Clutter
        } else {
            Background::Plain
        },
        distractor: seed % 5 == 0,
        ..SynthConfig::default()
    };
    let out = synth::render(&cfg).unwrap();
    let seq = Sequence {
        info: SequenceInfo {
            width: 720,
            height: 576,
            fps: 25.0,
            frames: out.gray.len(),
            source: "x".into(),
        },
        gray: out.gray,
        colour: None,
    };
    let pcfg = PipelineConfig {
        height_m: out.truth.subject.height_m,
        ..PipelineConfig::default()
    };
    let res = pipeline::run(&seq, &pcfg, &mut |_| {}).unwrap();
    for (k, c) in res.contours.iter().enumerate() {
        let t = out.truth.frame(c.index).unwrap();
        let m = &res.refit_frames[k];
        let r = &t.legs.right;
        let l = &t.legs.left;
        println!("{:3} R meas {:6.1} {:6.1} model {:6.1} {:6.1} sup {:.2} | L meas {:6.1} {:6.1} model {:6.1} {:6.1} vis {:.2} sup {:.2}",
            c.index,
            c.right_measured.hip_deg - r.hip_deg, c.right_measured.knee_deg - r.knee_deg,
            m.right.hip_deg - r.hip_deg, m.right.knee_deg - r.knee_deg, c.right_measured.support,
            c.left_measured.hip_deg - l.hip_deg, c.left_measured.knee_deg - l.knee_deg,
            m.left.hip_deg - l.hip_deg, m.left.knee_deg - l.knee_deg, c.left_measured.visibility, c.left_measured.support);
    }
}
