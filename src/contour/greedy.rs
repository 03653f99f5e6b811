//! The greedy snake of Williams & Shah (1992) with the temporal, occlusion and leg-width terms of Wagg &
//! Nixon (2004), Eqs. 5-9.
//!
//! Each contour is an open polyline `v_0 .. v_{n-1}`. One iteration visits every point in order
//! (Gauss-Seidel: moved neighbours are used at once) and moves it to the position in its `(2r+1)^2`
//! neighbourhood that minimises
//!
//! ```text
//! E = alpha E_cont + beta E_curv + gamma E_temp + o lambda E_image + rho E_side        (Eqs. 6, 8)
//! E_cont  = | d_mean - |p - v_{i-1}| |                 first-order continuity (even spacing)
//! E_curv  = | v_{i-1} - 2p + v_{i+1} |^2               second-order continuity
//! E_temp  = | p - v_i(t-1) | + | p - v_i(t+1) |         first-order temporal continuity
//! E_image = (min - I(p)) / max(max - min, floor)       smoothed edge strength, in [-1, 0] (Eq. 7)
//! E_side  = | w_i - |p - u_i| |                        leg width against the partner contour (Eq. 9)
//! ```
//!
//! Every term except the image term is normalised by its largest value in the neighbourhood, so all lie in
//! [0, 1] as Williams & Shah prescribe; the image term's floor (their "if max - min < 5, min = max - 5") keeps
//! a flat neighbourhood from turning noise into pull. End points drop the curvature term and use one-sided
//! continuity. `o` is the occlusion weight of Fig. 6 (1 visible, 0 hidden): where a leg is hidden the snake
//! leans on its internal and temporal terms, which interpolate across the occluded frames.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::io::plane::Plane;

/// Weights and search settings of the snake (the paper: "determined empirically").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SnakeWeights {
    /// Continuity weight alpha (Williams & Shah: 1).
    pub alpha: f64,
    /// Curvature weight beta (Williams & Shah: 1).
    pub beta: f64,
    /// Temporal continuity weight gamma (docs/method.md 1.6: 0.5-1).
    pub gamma: f64,
    /// Image weight lambda (Williams & Shah's gamma, 1.2).
    pub lambda: f64,
    /// Leg-width weight rho (docs/method.md 1.6: 0.5-1).
    pub rho: f64,
    /// Neighbourhood radius in pixels (1 = 3x3 as Williams & Shah, 2 = 5x5).
    pub radius: i32,
    /// Floor of (max - min) of the image term, as a fraction of the image's largest strength (Williams &
    /// Shah's 5 grey levels of 255 is about 0.02).
    pub image_floor: f64,
}

impl Default for SnakeWeights {
    fn default() -> Self {
        Self {
            alpha: 1.0,
            beta: 1.0,
            gamma: 0.8,
            lambda: 1.2,
            rho: 0.8,
            radius: 1,
            image_floor: 0.02,
        }
    }
}

/// What one point's update needs besides its own contour.
pub struct PointContext<'a> {
    /// Smoothed edge strength of this frame.
    pub image: &'a Plane<f32>,
    /// Largest value of `image` (for the floor of the image term).
    pub image_max: f32,
    /// The same point in the previous and next frame, if any.
    pub temporal: [Option<DVec2>; 2],
    /// Occlusion weight of the image term, in [0, 1].
    pub occlusion: f64,
    /// Partner point (same index on the other side of the leg) and the expected width, for E_side.
    pub side: Option<(DVec2, f64)>,
}

/// Whether a contour's ends join.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Topology {
    /// An open curve (a leg's front or back edge).
    Open,
    /// A closed curve (the upper-body outline): indices wrap.
    Closed,
}

/// Runs one greedy iteration over `points` in order, moving each point to its best neighbour position.
/// `context(i, points)` gives the per-point context. Returns how many points moved.
pub fn iterate<'a>(
    points: &mut [DVec2],
    topology: Topology,
    w: &SnakeWeights,
    mut context: impl FnMut(usize, &[DVec2]) -> PointContext<'a>,
) -> usize {
    let n = points.len();
    if n < 2 {
        return 0;
    }
    let closed = topology == Topology::Closed && n >= 3;
    let segments = if closed { n } else { n - 1 };
    let mean_spacing = (0..segments)
        .map(|i| (points[(i + 1) % n] - points[i]).length())
        .sum::<f64>()
        / segments as f64;
    let r = w.radius;
    let side = (2 * r + 1) as usize;
    let mut cand = vec![DVec2::ZERO; side * side];
    let mut terms = vec![[0.0f64; 5]; side * side];
    let mut image = vec![0.0f32; side * side];
    let mut moved = 0;
    for i in 0..n {
        let ctx = context(i, points);
        let v = points[i];
        let offsets = (-r..=r).flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)));
        for (c, (dx, dy)) in cand.iter_mut().zip(offsets) {
            *c = v + DVec2::new(f64::from(dx), f64::from(dy));
        }
        ctx.image
            .sample_bilinear_grid(v.x, v.y, r.unsigned_abs() as usize, &mut image);
        let prev = (i > 0 || closed).then(|| points[(i + n - 1) % n]);
        let next = (i + 1 < n || closed).then(|| points[(i + 1) % n]);
        let (mut imin, mut imax) = (f64::MAX, f64::MIN);
        // Largest continuity, curvature, temporal and side terms (for their normalisation).
        let (mut mc, mut mk, mut mt, mut ms) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (k, &p) in cand.iter().enumerate() {
            let cont = match (prev, next) {
                (Some(a), _) => (mean_spacing - (p - a).length()).abs(),
                (None, Some(b)) => (mean_spacing - (b - p).length()).abs(),
                (None, None) => 0.0,
            };
            let curv = match (prev, next) {
                (Some(a), Some(b)) => (a - 2.0 * p + b).length_squared(),
                _ => 0.0,
            };
            let temp: f64 = ctx
                .temporal
                .iter()
                .flatten()
                .map(|q| (p - *q).length())
                .sum();
            let img = f64::from(image[k]);
            imin = imin.min(img);
            imax = imax.max(img);
            let s = ctx
                .side
                .map_or(0.0, |(u, width)| (width - (p - u).length()).abs());
            terms[k] = [cont, curv, temp, img, s];
            (mc, mk, mt, ms) = (mc.max(cont), mk.max(curv), mt.max(temp), ms.max(s));
        }
        let (mc, mk, mt, ms) = (mc.max(1e-12), mk.max(1e-12), mt.max(1e-12), ms.max(1e-12));
        let floor = w.image_floor * f64::from(ctx.image_max.max(1e-6));
        let span = (imax - imin).max(floor);
        let mut best = (f64::MAX, 0usize);
        for (k, t) in terms.iter().enumerate() {
            let e = w.alpha * t[0] / mc
                + w.beta * t[1] / mk
                + w.gamma * t[2] / mt
                + ctx.occlusion * w.lambda * (imin - t[3]) / span
                + w.rho * t[4] / ms;
            // Ties keep the current position (the centre candidate), then the first in raster order.
            let centre = k == cand.len() / 2;
            if e < best.0 - 1e-12 || (centre && (e - best.0).abs() <= 1e-12) {
                best = (e, k);
            }
        }
        if best.1 != cand.len() / 2 {
            points[i] = cand[best.1];
            moved += 1;
        }
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vertical bright edge at x = 30.
    fn edge_image() -> Plane<f32> {
        let mut p = Plane::new(60, 60);
        for y in 0..60 {
            for x in 0..60 {
                let d = (x as f32 - 30.0).abs();
                p.row_mut(y)[x] = (-d * d / 8.0).exp();
            }
        }
        p
    }

    fn run(points: &mut [DVec2], img: &Plane<f32>, w: &SnakeWeights, occlusion: f64) -> usize {
        let mut total = 0;
        for _ in 0..30 {
            let moved = iterate(points, Topology::Open, w, |_, _| PointContext {
                image: img,
                image_max: 1.0,
                temporal: [None, None],
                occlusion,
                side: None,
            });
            total += moved;
            if moved == 0 {
                break;
            }
        }
        total
    }

    #[test]
    fn snake_is_drawn_to_the_edge_and_stays_smooth() {
        let img = edge_image();
        let mut pts: Vec<DVec2> = (0..10)
            .map(|i| DVec2::new(26.0, 5.0 + 5.0 * i as f64))
            .collect();
        let moved = run(&mut pts, &img, &SnakeWeights::default(), 1.0);
        assert!(moved > 0);
        for p in &pts {
            assert!((p.x - 30.0).abs() <= 1.0, "{pts:?}");
        }
    }

    #[test]
    fn closed_contour_shrinks_onto_a_ring_of_edges() {
        // A bright ring of radius 12 around (30, 30); the snake starts on a circle of radius 16.
        let mut img = Plane::new(60, 60);
        for y in 0..60 {
            for x in 0..60 {
                let r = ((x as f32 - 30.0).powi(2) + (y as f32 - 30.0).powi(2)).sqrt();
                img.row_mut(y)[x] = (-(r - 12.0).powi(2) / 6.0).exp();
            }
        }
        let mut pts: Vec<DVec2> = (0..16)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 16.0;
                DVec2::new(30.0 + 16.0 * a.cos(), 30.0 + 16.0 * a.sin())
            })
            .collect();
        for _ in 0..40 {
            iterate(
                &mut pts,
                Topology::Closed,
                &SnakeWeights::default(),
                |_, _| PointContext {
                    image: &img,
                    image_max: 1.0,
                    temporal: [None, None],
                    occlusion: 1.0,
                    side: None,
                },
            );
        }
        for p in &pts {
            let r = (*p - DVec2::new(30.0, 30.0)).length();
            assert!((r - 12.0).abs() < 1.6, "{r}");
        }
    }

    #[test]
    fn occluded_points_do_not_follow_the_image() {
        let img = edge_image();
        let mut pts: Vec<DVec2> = (0..10)
            .map(|i| DVec2::new(26.0, 5.0 + 5.0 * i as f64))
            .collect();
        run(&mut pts, &img, &SnakeWeights::default(), 0.0);
        for p in &pts {
            assert!(
                (p.x - 26.0).abs() < 1e-9,
                "no image force when fully occluded: {pts:?}"
            );
        }
    }

    #[test]
    fn temporal_and_width_terms_hold_points_back() {
        let img = edge_image();
        let w = SnakeWeights {
            gamma: 5.0,
            ..SnakeWeights::default()
        };
        let mut pts = vec![
            DVec2::new(27.0, 10.0),
            DVec2::new(27.0, 15.0),
            DVec2::new(27.0, 20.0),
        ];
        let anchor = pts.clone();
        iterate(&mut pts, Topology::Open, &w, |i, _| PointContext {
            image: &img,
            image_max: 1.0,
            temporal: [Some(anchor[i]), Some(anchor[i])],
            occlusion: 1.0,
            side: None,
        });
        assert_eq!(pts, anchor, "a strong temporal term keeps the points");
        // The width term pulls a point to the expected distance from its partner.
        let flat = Plane::new(60, 60);
        let mut p = vec![
            DVec2::new(10.0, 10.0),
            DVec2::new(10.0, 15.0),
            DVec2::new(10.0, 20.0),
        ];
        for _ in 0..10 {
            iterate(&mut p, Topology::Open, &SnakeWeights::default(), |i, _| {
                PointContext {
                    image: &flat,
                    image_max: 1.0,
                    temporal: [None, None],
                    occlusion: 1.0,
                    side: Some((DVec2::new(20.0, 10.0 + 5.0 * i as f64), 6.0)),
                }
            });
        }
        for q in &p {
            assert!((q.x - 14.0).abs() <= 1.0, "{p:?}");
        }
    }
}
