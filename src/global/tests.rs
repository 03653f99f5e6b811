use super::phase::longest_run;
use super::track::dot;
use super::*;
use crate::preprocess::{moving_edges, PreprocessConfig};
use crate::synth::test_walker::TestScene;

fn run(scene: &TestScene) -> Result<GlobalMotion, GlobalError> {
    let seq = scene.render();
    let edges = moving_edges(&seq, &PreprocessConfig::default()).unwrap();
    estimate(&edges, &GlobalConfig::default())
}

fn check(scene: &TestScene, g: &GlobalMotion) {
    eprintln!("{:#?}", g.quality);
    let verr = (g.velocity_px_per_frame - scene.velocity).abs() / scene.velocity.abs();
    assert!(
        verr < 0.01,
        "velocity {} vs {}",
        g.velocity_px_per_frame,
        scene.velocity
    );
    assert_eq!(g.direction.sign(), scene.velocity.signum());
    assert!(
        (g.gait.period_frames - scene.period).abs() < 0.5,
        "period {} vs {}",
        g.gait.period_frames,
        scene.period
    );
    // The test walker's head top is at 0.53 H + 0.405 H + 0.065 H = 1.0 H above the floor; its feet swing
    // up to 0.01 H above it and the body bobs ±0.01 H, so 5 % (the synthetic-walker test holds 3 %).
    assert!(
        (g.height_px - scene.height).abs() < 0.05 * scene.height,
        "height {} vs {}",
        g.height_px,
        scene.height
    );
}

#[test]
fn plain_walker_left_to_right() {
    let scene = TestScene::default();
    let g = run(&scene).unwrap();
    check(&scene, &g);
    let t = g.reference_frame;
    let truth = scene.walker_at(t);
    assert!(
        (g.mid_px[0] - truth.x).abs() < 0.03 * scene.height,
        "{:?} vs {truth:?}",
        g.mid_px
    );
    assert!(
        (g.mid_px[1] - truth.y).abs() < 0.04 * scene.height,
        "{:?} vs {truth:?}",
        g.mid_px
    );
    let json = serde_json::to_string(&g).unwrap();
    let back: GlobalMotion = serde_json::from_str(&json).unwrap();
    assert_eq!(back.direction, Direction::LeftToRight);
}

#[test]
fn cluttered_right_to_left_with_a_brighter_distractor() {
    let scene = TestScene {
        velocity: -3.4,
        start_x: 290.0,
        clutter: true,
        distractor: Some(6.5),
        period: 24.0,
        ..TestScene::default()
    };
    let g = run(&scene).unwrap();
    check(&scene, &g);
    assert_eq!(g.direction, Direction::RightToLeft);
}

#[test]
fn resolution_and_frame_rate_independence() {
    // The same walk at twice the size and twice the frame rate: per-frame speeds and periods scale.
    let small = TestScene::default();
    let big = TestScene {
        width: 640,
        img_height: 480,
        frames: 120,
        fps: 50.0,
        height: 300.0,
        velocity: 3.0,
        period: 52.0,
        start_x: 120.0,
        floor_y: 440.0,
        ..TestScene::default()
    };
    let gs = run(&small).unwrap();
    let gb = run(&big).unwrap();
    check(&small, &gs);
    check(&big, &gb);
    let speed = |g: &GlobalMotion| g.velocity_px_per_frame * g.fps / g.height_px;
    assert!((speed(&gs) - speed(&gb)).abs() / speed(&gs) < 0.04);
}

#[test]
fn no_walker_is_an_error_not_a_guess() {
    let mut seq = TestScene::default().render();
    let still = seq.gray[0].clone();
    seq.gray.iter_mut().for_each(|f| *f = still.clone());
    let edges = moving_edges(&seq, &PreprocessConfig::default()).unwrap();
    let err = estimate(&edges, &GlobalConfig::default()).unwrap_err();
    assert!(matches!(err, GlobalError::NoMotion { .. }), "{err}");
    assert!(err.to_string().contains("no moving walker"), "{err}");
}

#[test]
fn too_short_a_sequence_is_refused_with_numbers() {
    let scene = TestScene {
        frames: 18,
        ..TestScene::default()
    };
    let err = run(&scene).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            GlobalError::TooFewInView { .. } | GlobalError::ShorterThanCycle { .. }
        ),
        "{msg}"
    );
    assert!(msg.chars().any(|c| c.is_ascii_digit()), "{msg}");
}

#[test]
fn walker_leaving_early_is_reported() {
    let scene = TestScene {
        frames: 90,
        velocity: 3.0,
        start_x: 40.0,
        ..TestScene::default()
    };
    let g = run(&scene).unwrap();
    check(&scene, &g);
    assert!(g.in_view.1 < 89, "{:?}", g.in_view);
    assert!(g
        .warnings
        .iter()
        .any(|w| matches!(w, GlobalWarning::PartlyInView { .. })));
    // Frames after it left are flagged, not made up.
    assert!(!g.per_frame[89].in_view);
}

#[test]
fn longest_run_and_reference_frame() {
    assert_eq!(
        longest_run(&[false, true, true, false, true, true, true]),
        Some((4, 6))
    );
    assert_eq!(longest_run(&[false, false]), None);
    assert_eq!(reference_frame(0.0, 2.0, 100, 200), 25.0);
}

/// The lane-split dot product against a plain f64 sum, for lengths around the lane count.
#[test]
fn dot_matches_a_plain_sum() {
    for n in [0usize, 1, 7, 8, 9, 23, 64, 101] {
        let a: Vec<f32> = (0..n).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<u8> = (0..n).map(|i| (i * 53 % 256) as u8).collect();
        let want: f64 = a
            .iter()
            .zip(&b)
            .map(|(&x, &y)| f64::from(x) * f64::from(y))
            .sum();
        let got = f64::from(dot(&a, &b));
        assert!(
            (got - want).abs() <= 1e-4 * (1.0 + want.abs()),
            "n {n}: {got} vs {want}"
        );
    }
}
