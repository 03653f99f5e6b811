//! Acceptance of the first two stages (`preprocess`, `global`) on the synthetic walker.
//!
//! 32 seeds at 576x432 (0.8 of PAL size each way, to keep CI time down), 25 fps, 100 frames: 12 without a
//! distractor (plain/cluttered, left-to-right/right-to-left, normal/wide trousers) and 20 with a smaller,
//! brighter walker at another velocity. Targets: velocity error <= 1 %, gait period error <= 0.5 frames, height
//! error <= 3 %, direction always right, and with a distractor the walker chosen in at least 19 of 20 seeds.
//! The per-seed table is printed (`cargo test --test global_motion -- --nocapture`).

use std::path::PathBuf;

use gaitcap::global::{estimate, GlobalConfig, GlobalMotion};
use gaitcap::io::{Sequence, SequenceInfo};
use gaitcap::preprocess::{moving_edges, PreprocessConfig};
use gaitcap::synth::{render, Background, SynthConfig, Trousers, WalkDirection};

const WIDTH: u32 = 576;
const HEIGHT: u32 = 432;
const FRAMES: usize = 100;

struct Row {
    seed: u64,
    scene: String,
    v_err: f64,
    v_err_mean: f64,
    t_err: f64,
    h_err: f64,
    dir_ok: bool,
    walker_chosen: Option<bool>,
}

fn scene(seed: u64, distractor: bool) -> SynthConfig {
    SynthConfig {
        frames: FRAMES,
        fps: 25.0,
        width: WIDTH,
        height: HEIGHT,
        background: if seed.is_multiple_of(2) {
            Background::Plain
        } else {
            Background::Clutter
        },
        direction: if (seed / 2).is_multiple_of(2) {
            WalkDirection::Ltr
        } else {
            WalkDirection::Rtl
        },
        distractor,
        trousers: if seed % 5 == 4 {
            Trousers::Wide
        } else {
            Trousers::Normal
        },
        seed,
        ..SynthConfig::default()
    }
}

/// The in-memory sequence of a render of `cfg`, as the frame reader would give it.
fn sequence(cfg: &SynthConfig, gray: Vec<gaitcap::io::plane::Plane<u8>>) -> Sequence {
    Sequence {
        info: SequenceInfo {
            width: cfg.width as usize,
            height: cfg.height as usize,
            fps: cfg.fps,
            frames: cfg.frames,
            source: PathBuf::from(format!("synth-seed-{}", cfg.seed)),
        },
        gray,
        colour: None,
    }
}

fn run(cfg: &SynthConfig) -> (Row, GlobalMotion) {
    let out = render(cfg).expect("synthetic walker renders");
    let seq = sequence(cfg, out.gray);
    let edges = moving_edges(&seq, &PreprocessConfig::default()).expect("pre-processing");
    let g = match estimate(&edges, &GlobalConfig::default()) {
        Ok(g) => g,
        Err(e) => panic!("seed {}: global motion failed: {e}", cfg.seed),
    };
    let truth = &out.truth.subject;
    // The synthetic walker's speed drifts smoothly from cycle to cycle, so its whole-path mean
    // (`subject.velocity_px_per_frame`) can differ by a few per cent from its speed while it is in view, which
    // is all an image can measure: score against the least-squares pelvis speed over the visible frames, and
    // print the other error too.
    let vis: Vec<(f64, f64)> = out
        .truth
        .per_frame
        .iter()
        .filter(|f| f.visible == Some(true))
        .map(|f| (f.index as f64, f.pelvis_px[0]))
        .collect();
    let nv = vis.len() as f64;
    let (mt, mx) = (
        vis.iter().map(|p| p.0).sum::<f64>() / nv,
        vis.iter().map(|p| p.1).sum::<f64>() / nv,
    );
    let v_vis = vis.iter().map(|p| (p.0 - mt) * (p.1 - mx)).sum::<f64>()
        / vis.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    let v_err = (g.velocity_px_per_frame - v_vis).abs() / v_vis.abs();
    let v_err_mean = (g.velocity_px_per_frame - truth.velocity_px_per_frame).abs()
        / truth.velocity_px_per_frame.abs();
    let walker_chosen = out.truth.extras.other.get("distractor").map(|d| {
        let dv = d["velocity_px_per_frame"].as_f64().unwrap_or(f64::NAN);
        (g.velocity_px_per_frame - truth.velocity_px_per_frame).abs()
            < (g.velocity_px_per_frame - dv).abs()
    });
    let row = Row {
        seed: cfg.seed,
        scene: format!(
            "{:?}/{:?}/{:?}{}",
            cfg.background,
            cfg.direction,
            cfg.trousers,
            if cfg.distractor { "+distractor" } else { "" }
        ),
        v_err,
        v_err_mean,
        t_err: (g.gait.period_frames - truth.gait_period_frames).abs(),
        h_err: (g.height_px - truth.height_px).abs() / truth.height_px,
        dir_ok: g.direction == truth.direction,
        walker_chosen,
    };
    (row, g)
}

#[test]
fn synthetic_walker_velocity_period_height_direction_and_distractors() {
    let mut rows = Vec::new();
    for seed in 1..=12 {
        rows.push(run(&scene(seed, false)).0);
    }
    for seed in 101..=120 {
        rows.push(run(&scene(seed, true)).0);
    }
    println!(
        "{:>5} {:<34} {:>8} {:>10} {:>9} {:>8} {:>4} {:>7}",
        "seed", "scene", "v err %", "v(mean) %", "T err fr", "H err %", "dir", "walker"
    );
    for r in &rows {
        println!(
            "{:>5} {:<34} {:>8.3} {:>10.3} {:>9.3} {:>8.2} {:>4} {:>7}",
            r.seed,
            r.scene,
            100.0 * r.v_err,
            100.0 * r.v_err_mean,
            r.t_err,
            100.0 * r.h_err,
            if r.dir_ok { "ok" } else { "BAD" },
            match r.walker_chosen {
                Some(true) => "ok",
                Some(false) => "MISSED",
                None => "-",
            }
        );
    }
    let max = |f: fn(&Row) -> f64| rows.iter().map(f).fold(0.0, f64::max);
    let (v, t, h) = (max(|r| r.v_err), max(|r| r.t_err), max(|r| r.h_err));
    println!(
        "max: velocity {:.3} %, period {:.3} frames, height {:.2} %",
        100.0 * v,
        t,
        100.0 * h
    );
    let chosen = rows
        .iter()
        .filter(|r| r.walker_chosen == Some(true))
        .count();
    let with = rows.iter().filter(|r| r.walker_chosen.is_some()).count();
    println!("walker chosen over the distractor in {chosen} of {with} seeds");
    assert!(
        chosen >= 19 && with == 20,
        "walker chosen in {chosen}/{with}"
    );
    // Accuracy targets hold on every seed where the walker was chosen.
    let ok: Vec<&Row> = rows
        .iter()
        .filter(|r| r.walker_chosen != Some(false))
        .collect();
    assert!(ok.iter().all(|r| r.dir_ok), "a direction is wrong");
    for r in &ok {
        assert!(
            r.v_err <= 0.01,
            "seed {}: velocity error {:.3} %",
            r.seed,
            100.0 * r.v_err
        );
        assert!(
            r.t_err <= 0.5,
            "seed {}: period error {:.3} frames",
            r.seed,
            r.t_err
        );
        assert!(
            r.h_err <= 0.03,
            "seed {}: height error {:.2} %",
            r.seed,
            100.0 * r.h_err
        );
    }
}

#[test]
fn resolution_and_frame_rate_need_no_flags() {
    // The same seed at 320x240/25 fps and 1280x720/60 fps (1920x1080 is the same code at more cost).
    for (w, h, fps, frames) in [(320, 240, 25.0, 100), (1280, 720, 60.0, 200)] {
        let cfg = SynthConfig {
            width: w,
            height: h,
            fps,
            frames,
            ..scene(7, false)
        };
        let (r, g) = run(&cfg);
        println!(
            "{w}x{h} at {fps} fps: velocity error {:.3} %, period error {:.3} frames, height error {:.2} %",
            100.0 * r.v_err,
            r.t_err,
            100.0 * r.h_err
        );
        assert!(r.dir_ok && r.v_err <= 0.01 && r.t_err <= 0.5 && r.h_err <= 0.03);
        assert!(g.warnings.len() < 4, "{:?}", g.warnings);
    }
}

/// Global motion of `cfg` with `config`, scored like [`run`]'s rows (velocity against the walker's, not a
/// distractor's), or the error.
fn with_config(cfg: &SynthConfig, config: &GlobalConfig) -> Result<(f64, f64), String> {
    let out = render(cfg).unwrap();
    let edges = moving_edges(&sequence(cfg, out.gray), &PreprocessConfig::default()).unwrap();
    let g = estimate(&edges, config).map_err(|e| e.to_string())?;
    let t = &out.truth.subject;
    Ok((
        (g.velocity_px_per_frame - t.velocity_px_per_frame).abs() / t.velocity_px_per_frame.abs(),
        (g.height_px - t.height_px).abs() / t.height_px,
    ))
}

/// Two cluttered 720x576 scenes of the accuracy tests' seeds 21-40 that the coarse velocity spectrum
/// failed on:
/// - seed 22: the walker's peak lay 1.9 bins from its velocity, every candidate's refining grid had its
///   best point at an end and was dropped, and the capture failed with "no moving walker"; with no walker
///   left, the grids may move towards their best end (`GlobalConfig::refine_extensions`);
/// - seed 30: the walker, 2.5 bins slower than a brighter second walker going the same way, was within
///   the 2-bin peak radius of the other's peak and never a candidate, so the capture followed the other
///   walker; every local maximum is a candidate now (`GlobalConfig::peak_radius_bins` = 1).
#[test]
fn walkers_near_a_stronger_peak_are_still_found() {
    let seed22 = SynthConfig {
        seed: 22,
        background: Background::Clutter,
        direction: WalkDirection::Ltr,
        ..SynthConfig::default()
    };
    let seed30 = SynthConfig {
        seed: 30,
        background: Background::Clutter,
        direction: WalkDirection::Rtl,
        distractor: true,
        ..SynthConfig::default()
    };
    let default = GlobalConfig::default();
    let wide_peaks = GlobalConfig {
        peak_radius_bins: 2,
        ..GlobalConfig::default()
    };
    for (name, cfg) in [("seed 22", &seed22), ("seed 30", &seed30)] {
        let (v, h) = with_config(cfg, &default).unwrap();
        println!(
            "{name} at 720x576: velocity error {:.3} %, height error {:.2} %",
            100.0 * v,
            100.0 * h
        );
        assert!(v <= 0.01 && h <= 0.03, "{name}");
    }
    // Seed 22 with the 2-bin peaks of before: found only through the moving grids.
    let (v, h) = with_config(&seed22, &wide_peaks).unwrap();
    assert!(v <= 0.01 && h <= 0.03, "seed 22, 2-bin peaks: {v} {h}");
    // Without the moving grids (and without the two-lag fallback, which also finds it) it is lost.
    let fixed = GlobalConfig {
        refine_extensions: 0,
        alias_lag_fraction: 1.0,
        ..wide_peaks.clone()
    };
    assert!(with_config(&seed22, &fixed).is_err());
    // Seed 30 with the 2-bin peaks: the other walker (26 % off the subject's velocity).
    let (v, _) = with_config(&seed30, &wide_peaks).unwrap();
    assert!(v > 0.2, "seed 30, 2-bin peaks: {v}");
}

#[test]
fn bad_input_gets_a_clear_error() {
    // Too few frames for one gait cycle.
    let cfg = SynthConfig {
        frames: 15,
        ..scene(3, false)
    };
    let out = render(&cfg).unwrap();
    let seq = Sequence {
        info: SequenceInfo {
            width: WIDTH as usize,
            height: HEIGHT as usize,
            fps: 25.0,
            frames: 15,
            source: PathBuf::from("short"),
        },
        gray: out.gray,
        colour: None,
    };
    let edges = moving_edges(&seq, &PreprocessConfig::default()).unwrap();
    let err = estimate(&edges, &GlobalConfig::default()).unwrap_err();
    println!("15 frames: {err}");
    assert!(err.to_string().chars().any(|c| c.is_ascii_digit()));
    // No walker: the first frame repeated.
    let still = vec![seq.gray[0].clone(); 60];
    let seq = Sequence {
        info: SequenceInfo {
            frames: 60,
            ..seq.info
        },
        gray: still,
        colour: None,
    };
    let edges = moving_edges(&seq, &PreprocessConfig::default()).unwrap();
    let err = estimate(&edges, &GlobalConfig::default()).unwrap_err();
    println!("still scene: {err}");
    assert!(err.to_string().contains("no moving walker"), "{err}");
}
