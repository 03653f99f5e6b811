//! Tests of `walker.rs`.

use super::*;

fn placed(seed: u64) -> (Person, Placement) {
    let p = Person::draw(&mut Rng::new(seed), 25.0, LegStyle::Normal);
    let place = Placement {
        trajectory: p.trajectory(-5.0, 105.0),
        x_at_0: 0.0,
        ground_y: 500.0,
        direction: Direction::LeftToRight,
        scale: 300.0,
    };
    (p, place)
}

#[test]
fn stride_and_ground_contact_are_plausible() {
    for seed in 0..30 {
        let (p, place) = placed(seed);
        let stride = place.trajectory.mean_speed() * p.period_frames;
        let (amp, low) = place.trajectory.vertical_fit(|t| p.phase(t));
        let s = p.contact_stats(0.0, 100.0, &place);
        eprintln!(
            "seed {seed} boosts {:?} {:?} stride {stride:.3} amp {amp:.4} low {low:.3} {s:?}",
            p.push_off_ankle_boost_deg, p.swing_knee_boost_deg
        );
        assert!(
            (0.65..1.05).contains(&stride),
            "seed {seed}: stride {stride} H"
        );
        assert!(s.max_stance_slide_px < 15.0, "seed {seed}: {s:?}");
        assert!(s.max_below_ground_px < 12.0, "seed {seed}: {s:?}");
        assert!(s.max_support_ground_error_px < 5.0, "seed {seed}: {s:?}");
        assert!((0.009..0.016).contains(&amp) && (0.01..0.07).contains(&low));
    }
}

#[test]
fn knee_never_hyperextends() {
    for seed in 0..30 {
        let p = Person::draw(&mut Rng::new(seed), 25.0, LegStyle::Normal);
        for i in 0..400 {
            let t = i as f64 * 0.37;
            for leg in [RIGHT, LEFT] {
                assert!(p.leg_angles(leg, t, true).1 >= 0.0);
            }
        }
    }
}
