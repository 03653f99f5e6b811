//! Unit tests of the synthetic walker (integration tests that write files are in `tests/synth.rs`).

use super::*;
use crate::body::angles::leg_angles;

fn small(seed: u64) -> SynthConfig {
    SynthConfig {
        frames: 40,
        width: 320,
        height: 240,
        seed,
        ..SynthConfig::default()
    }
}

fn v(p: [f64; 2]) -> DVec2 {
    DVec2::new(p[0], p[1])
}

#[test]
fn contact_sheet_probe() {
    if std::env::var("SYNTH_SHEET").is_err() {
        return;
    }
    for (name, cfg) in [
        (
            "plain",
            SynthConfig {
                seed: 3,
                ..SynthConfig::default()
            },
        ),
        (
            "clutter",
            SynthConfig {
                seed: 5,
                background: Background::Clutter,
                distractor: true,
                direction: WalkDirection::Rtl,
                ..SynthConfig::default()
            },
        ),
        (
            "wide",
            SynthConfig {
                seed: 7,
                trousers: Trousers::Wide,
                ..SynthConfig::default()
            },
        ),
    ] {
        let t = std::time::Instant::now();
        let out = render(&cfg).unwrap();
        eprintln!("{name}: {:?}", t.elapsed());
        let (w, h) = (cfg.width as usize, cfg.height as usize);
        let picks = [30usize, 34, 38, 42, 46, 50, 54, 58];
        let mut sheet = image::RgbImage::new((w * 4) as u32, (h * 2) as u32);
        for (k, &i) in picks.iter().enumerate() {
            let f = &out.frames[i];
            for y in 0..h {
                for x in 0..w {
                    let p = f.as_slice()[y * w + x];
                    sheet.put_pixel(
                        ((k % 4) * w + x) as u32,
                        ((k / 4) * h + y) as u32,
                        image::Rgb(p),
                    );
                }
            }
        }
        let sheet = image::imageops::resize(
            &sheet,
            (w * 2) as u32,
            h as u32,
            image::imageops::FilterType::Triangle,
        );
        sheet.save(format!("/tmp/sheet-{name}.png")).unwrap();
        let crop = image::RgbImage::from_fn(300, 300, |x, y| {
            let f = &out.frames[40];
            let c = out.truth.per_frame[40].pelvis_px;
            let (px, py) = (
                (c[0] as i64 - 150 + x as i64).clamp(0, w as i64 - 1) as usize,
                (c[1] as i64 - 120 + y as i64).clamp(0, h as i64 - 1) as usize,
            );
            image::Rgb(f.as_slice()[py * w + px])
        });
        crop.save(format!("/tmp/crop-{name}.png")).unwrap();
    }
}

#[test]
fn truth_angles_are_the_angles_of_the_truth_joints() {
    let out = render(&small(11)).unwrap();
    let d = out.truth.subject.direction;
    for f in &out.truth.per_frame {
        for l in [&f.legs.left, &f.legs.right] {
            let j = &l.joints_px;
            let a = leg_angles(v(j.hip), v(j.knee), v(j.ankle), v(j.toe), d);
            assert!((a.hip_deg - l.hip_deg).abs() < 1e-6);
            assert!((a.knee_deg - l.knee_deg).abs() < 1e-6);
            assert!((a.ankle_deg - l.ankle_deg).abs() < 1e-6);
            assert!(l.knee_deg > -2.0, "hyperextended knee {}", l.knee_deg);
        }
    }
}

#[test]
fn invalid_settings_are_refused() {
    for cfg in [
        SynthConfig {
            frames: 0,
            ..SynthConfig::default()
        },
        SynthConfig {
            fps: 0.0,
            ..SynthConfig::default()
        },
        SynthConfig {
            width: 10,
            ..SynthConfig::default()
        },
    ] {
        assert!(matches!(render(&cfg), Err(SynthError::Config(_))));
    }
}

#[test]
fn same_seed_same_output_other_seed_differs() {
    let hash = |o: &SynthOutput| {
        o.frames.iter().fold(0u64, |h, f| {
            f.as_slice()
                .iter()
                .flatten()
                .fold(h, |h, &b| rng::mix64(h ^ u64::from(b)))
        })
    };
    let a = render(&small(5)).unwrap();
    let b = render(&small(5)).unwrap();
    let c = render(&small(6)).unwrap();
    assert_eq!(a.truth, b.truth);
    assert_eq!(hash(&a), hash(&b));
    assert_eq!(a.masks, b.masks);
    assert_ne!(a.truth, c.truth);
    assert_ne!(hash(&a), hash(&c));
}

#[test]
fn masks_cover_every_joint_and_visible_flags_follow_the_mask() {
    for seed in [1, 2, 3] {
        for direction in [WalkDirection::Ltr, WalkDirection::Rtl] {
            let cfg = SynthConfig {
                direction,
                ..small(seed)
            };
            let out = render(&cfg).unwrap();
            let (w, h) = (cfg.width as i64, cfg.height as i64);
            for (f, m) in out.truth.per_frame.iter().zip(&out.masks) {
                let covered = |p: [f64; 2]| {
                    let (cx, cy) = (p[0].floor() as i64, p[1].floor() as i64);
                    // Within 2 px (heel and toe tip lie on the outline).
                    (-2..=2).any(|dy| {
                        (-2..=2).any(|dx| {
                            let (x, y) = (cx + dx, cy + dy);
                            x >= 0
                                && y >= 0
                                && x < w
                                && y < h
                                && m.get(x as usize, y as usize) == Some(255)
                        })
                    })
                };
                let on_border = (0..w as usize)
                    .any(|x| m.get(x, 0) == Some(255) || m.get(x, h as usize - 1) == Some(255))
                    || (0..h as usize)
                        .any(|y| m.get(0, y) == Some(255) || m.get(w as usize - 1, y) == Some(255));
                let visible = f.visible.unwrap();
                if visible {
                    assert!(
                        !on_border,
                        "frame {} visible but the mask touches the border",
                        f.index
                    );
                    for l in [&f.legs.left, &f.legs.right] {
                        let j = &l.joints_px;
                        for p in [j.hip, j.knee, j.ankle, j.heel, j.toe] {
                            assert!(
                                covered(p),
                                "seed {seed} frame {} joint {p:?} not in the mask",
                                f.index
                            );
                        }
                    }
                }
            }
            let n_visible = out
                .truth
                .per_frame
                .iter()
                .filter(|f| f.visible == Some(true))
                .count();
            assert!(n_visible > 0);
            assert_eq!(out.truth.per_frame.len(), cfg.frames);
        }
    }
}

#[test]
fn default_sequences_keep_two_cycles_in_view() {
    for seed in 0..6 {
        let out = render(&SynthConfig {
            seed,
            frames: 100,
            ..SynthConfig::default()
        })
        .unwrap();
        let visible = out
            .truth
            .per_frame
            .iter()
            .filter(|f| f.visible == Some(true))
            .count() as f64;
        let period = out.truth.subject.gait_period_frames;
        assert!(
            visible >= 2.0 * period,
            "seed {seed}: {visible} frames in view, period {period}"
        );
    }
}

#[test]
fn per_seed_parameters_are_in_range() {
    for seed in 0..30 {
        let out = render(&SynthConfig {
            frames: 2,
            seed,
            ..SynthConfig::default()
        })
        .unwrap();
        let p = &out.truth.extras.other["person"];
        let f = |k: &str| p[k].as_f64().unwrap();
        assert!((1.5..=1.95).contains(&f("height_m")));
        assert!((90.0..=125.0).contains(&f("cadence_steps_per_min")));
        assert!(
            (0.3..=0.6 + 1e-9).contains(&f("height_fraction_of_image")),
            "{}",
            f("height_fraction_of_image")
        );
        assert!(
            (0.65..1.05).contains(&f("stride_over_height")),
            "seed {seed}: stride {}",
            f("stride_over_height")
        );
        let drawn = &p["drawn"];
        for leg in 0..2 {
            for j in ["hip", "knee", "ankle"] {
                let s = drawn["legs"][leg][j]["scale"].as_f64().unwrap();
                assert!((0.8 * 0.95..=1.2 * 1.05).contains(&s), "{j} scale {s}");
            }
        }
        let rot = out.truth.per_frame[0].pelvis_rotation_deg.abs();
        assert!(rot <= 6.0);
    }
}

#[test]
fn motion_differs_from_the_prior_and_heel_strikes_follow_the_period() {
    let prior = crate::model::normative::NormativeCurves::embedded();
    let mut rms_sum = 0.0;
    let seeds = 0..12u64;
    let n_seeds = seeds.clone().count() as f64;
    for seed in seeds {
        let out = render(&SynthConfig {
            frames: 60,
            width: 320,
            height: 240,
            seed,
            ..SynthConfig::default()
        })
        .unwrap();
        let t = &out.truth;
        let hs = t.heel_strikes.as_ref().unwrap();
        let period = t.subject.gait_period_frames;
        for w in hs.right.windows(2).chain(hs.left.windows(2)) {
            assert!((w[1] - w[0] - period).abs() < 1e-9);
        }
        let (r0, l0) = (hs.right[0], hs.left[0]);
        let half = (l0 - r0).rem_euclid(period);
        assert!((half - 0.5 * period).abs() < 1e-9);
        let mut se = 0.0;
        for f in &t.per_frame {
            let phase = ((f.index as f64 - r0) / period).rem_euclid(1.0);
            se += (f.legs.right.hip_deg - prior.hip.mean.sample(phase)).powi(2);
        }
        rms_sum += (se / t.per_frame.len() as f64).sqrt();
    }
    let mean_rms = rms_sum / n_seeds;
    assert!(mean_rms > 3.0, "hip RMS vs prior {mean_rms}");
}

#[test]
fn near_leg_occludes_the_far_leg() {
    let inside = |poly: &[DVec2], p: DVec2| {
        let mut wn = false;
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                wn = !wn;
            }
        }
        wn
    };
    for direction in [WalkDirection::Ltr, WalkDirection::Rtl] {
        let cfg = SynthConfig {
            direction,
            ..small(4)
        };
        let out = render(&cfg).unwrap();
        let near_is_right = direction == WalkDirection::Ltr;
        let (mut both, mut far_only, mut nb, mut nf) = (0.0, 0.0, 0, 0);
        for (f, g) in out.truth.per_frame.iter().zip(&out.gray) {
            if f.visible != Some(true) {
                continue;
            }
            let poly = |c: &crate::capture::LegContour| {
                let mut p: Vec<DVec2> = c.front.iter().map(|&q| v(q)).collect();
                p.extend(c.back.iter().rev().map(|&q| v(q)));
                p
            };
            let (near, far) = if near_is_right {
                (poly(&f.contours.right_leg), poly(&f.contours.left_leg))
            } else {
                (poly(&f.contours.left_leg), poly(&f.contours.right_leg))
            };
            let body: Vec<DVec2> = f.contours.body.iter().map(|&q| v(q)).collect();
            for y in 0..g.height() {
                for x in 0..g.width() {
                    let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    if !inside(&far, p) || inside(&body, p) {
                        continue;
                    }
                    let val = f64::from(g.get(x, y).unwrap());
                    if inside(&near, p) {
                        both += val;
                        nb += 1;
                    } else {
                        far_only += val;
                        nf += 1;
                    }
                }
            }
        }
        assert!(nb > 100 && nf > 100, "{nb} {nf}");
        let (both, far_only) = (both / nb as f64, far_only / nf as f64);
        // Where the legs overlap the near (brighter) leg shows.
        assert!(
            both > far_only * 1.2,
            "overlap {both} vs far-only {far_only}"
        );
    }
}

#[test]
fn right_to_left_is_mirrored_with_the_left_leg_near() {
    let out = render(&SynthConfig {
        direction: WalkDirection::Rtl,
        ..small(9)
    })
    .unwrap();
    let t = &out.truth;
    assert_eq!(t.subject.direction, Direction::RightToLeft);
    assert!(t.subject.velocity_px_per_frame < 0.0);
    let first = &t.per_frame[0];
    let last = &t.per_frame[t.per_frame.len() - 1];
    assert!(last.pelvis_px[0] < first.pelvis_px[0]);
    for f in &t.per_frame {
        // Toes point the way the walker goes (toe tip left of the heel).
        for l in [&f.legs.left, &f.legs.right] {
            assert!(l.joints_px.toe[0] < l.joints_px.heel[0]);
        }
    }
    assert!(!t.heel_strikes.as_ref().unwrap().left.is_empty());
}
