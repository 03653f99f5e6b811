//! Shape from the accumulation: bounding box and height, the anatomical shape template used to tell the walker
//! from other moving objects (paper Fig. 2c-d), and the head and torso ellipses (Fig. 2e).
//!
//! Proportions are Winter's (`crate::body`, fractions of stature H, heights above the floor); everything is
//! scaled to the height measured from the accumulation, so no size is in pixels.

use serde::{Deserialize, Serialize};

use crate::body::Proportions;
use crate::capture::Px;
use crate::io::plane::Plane;

/// The walker's extent in an accumulation (its pixels, at the reference frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyBox {
    /// Body axis x (centroid of the head and torso edges).
    pub centre_x: f64,
    /// Top of the head, y.
    pub top: f64,
    /// Floor (bottom of the feet), y.
    pub bottom: f64,
    /// Leftmost x of the averaged body (legs spread included).
    pub left: f64,
    /// Rightmost x.
    pub right: f64,
}

impl BodyBox {
    /// Height, top of head to floor.
    pub fn height(&self) -> f64 {
        self.bottom - self.top
    }
}

/// Fraction of the strongest row sum that counts as body (a row with the head's top edge is ~1/4 of the
/// strongest, the row of the feet smeared along the floor; 0.06 leaves a margin for faint hair edges).
const ROW_FRACTION: f64 = 0.06;
/// How far, px, the 3x3 Sobel response reaches beyond an outline: the measured top and floor are moved in by
/// this much, so the height is the outline's, not the edge response's.
const EDGE_REACH_PX: f64 = 1.0;
/// Fraction of the strongest column sum that counts as body for the left/right extent.
const COL_FRACTION: f64 = 0.05;

/// Longest run of `profile[i] > thr` that contains `seed`, bridging gaps up to `gap` samples; sub-sample ends
/// by linear interpolation of the threshold crossing.
fn run_around(profile: &[f64], seed: usize, thr: f64, gap: usize) -> Option<(f64, f64)> {
    if profile.get(seed).is_none_or(|&v| v <= thr) {
        return None;
    }
    let n = profile.len();
    let mut lo = seed;
    let mut i = seed;
    while i > 0 {
        let mut j = i;
        let mut found = None;
        while j > 0 && i - j < gap + 1 {
            j -= 1;
            if profile[j] > thr {
                found = Some(j);
                break;
            }
        }
        match found {
            Some(j) => {
                lo = j;
                i = j;
            }
            None => break,
        }
    }
    let mut hi = seed;
    let mut i = seed;
    while i + 1 < n {
        let mut j = i;
        let mut found = None;
        while j + 1 < n && j - i < gap + 1 {
            j += 1;
            if profile[j] > thr {
                found = Some(j);
                break;
            }
        }
        match found {
            Some(j) => {
                hi = j;
                i = j;
            }
            None => break,
        }
    }
    let cross = |inside: usize, outside: Option<usize>| -> f64 {
        match outside {
            Some(o) => {
                let (a, b) = (profile[inside], profile[o]);
                let f = ((a - thr) / (a - b).max(1e-12)).clamp(0.0, 1.0);
                inside as f64 + f * (o as f64 - inside as f64)
            }
            None => inside as f64,
        }
    };
    Some((
        cross(lo, lo.checked_sub(1)),
        cross(hi, (hi + 1 < n).then_some(hi + 1)),
    ))
}

fn row_profile(acc: &Plane<f32>, x0: usize, x1: usize) -> Vec<f64> {
    acc.rows()
        .map(|r| r[x0..x1].iter().map(|&v| f64::from(v)).sum())
        .collect()
}

fn col_profile(acc: &Plane<f32>, y0: usize, y1: usize) -> Vec<f64> {
    let mut out = vec![0f64; acc.width()];
    for y in y0..y1 {
        for (o, &v) in out.iter_mut().zip(acc.row(y)) {
            *o += f64::from(v);
        }
    }
    out
}

fn clamp_range(a: f64, b: f64, n: usize) -> (usize, usize) {
    let lo = a.floor().clamp(0.0, n as f64) as usize;
    let hi = b.ceil().clamp(0.0, n as f64) as usize;
    (lo, hi.max(lo))
}

/// Finds the walker's box in `acc` near column `x_hint`; `None` when nothing there stands out.
pub fn measure_body(acc: &Plane<f32>, x_hint: f64) -> Option<BodyBox> {
    let (w, h) = (acc.width(), acc.height());
    // Start with a window 0.2 frame heights wide: a walker is at most one frame height tall and its head
    // and torso are about 0.2 H deep, so this holds the body axis without much of anything else.
    let mut centre = x_hint.clamp(0.0, w as f64 - 1.0);
    let mut half = 0.1 * h as f64;
    let mut top_bottom = None;
    for _ in 0..3 {
        let (x0, x1) = clamp_range(centre - half, centre + half, w);
        if x1 <= x0 {
            return None;
        }
        let rows = row_profile(acc, x0, x1);
        let (seed, &max) = rows.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        if max <= 0.0 {
            return None;
        }
        let gap = 1 + h / 50;
        let (top, bottom) = run_around(&rows, seed, ROW_FRACTION * max, gap)?;
        let height = bottom - top;
        if height < 4.0 {
            return None;
        }
        // Body axis: centroid of the head-and-torso rows (top to hip, 0.47 H), within ±0.3 H.
        let (y0, y1) = clamp_range(top, top + 0.47 * height, h);
        let cols = col_profile(acc, y0, y1);
        let (c0, c1) = clamp_range(centre - 0.3 * height, centre + 0.3 * height, w);
        let mass: f64 = cols[c0..c1].iter().sum();
        if mass <= 0.0 {
            return None;
        }
        centre = cols[c0..c1]
            .iter()
            .enumerate()
            .map(|(i, &v)| (c0 + i) as f64 * v)
            .sum::<f64>()
            / mass;
        // Legs spread up to about ±0.35 H in the averaged view (half a stride plus a foot).
        half = 0.35 * height;
        top_bottom = Some((top, bottom));
    }
    let (top, bottom) = top_bottom?;
    let (top, bottom) = (top + EDGE_REACH_PX, bottom - EDGE_REACH_PX);
    let (y0, y1) = clamp_range(top, bottom + 1.0, h);
    let cols = col_profile(acc, y0, y1);
    let (c0, c1) = clamp_range(
        centre - 0.7 * (bottom - top),
        centre + 0.7 * (bottom - top),
        w,
    );
    let window = &cols[c0..c1];
    let max = window.iter().copied().fold(0.0, f64::max);
    let seed = (centre.round() as usize).clamp(c0, c1.saturating_sub(1)) - c0;
    let (left, right) = run_around(window, seed, COL_FRACTION * max, 1 + w / 100)
        .unwrap_or((0.0, window.len() as f64 - 1.0));
    Some(BodyBox {
        centre_x: centre,
        top,
        bottom,
        left: c0 as f64 + left,
        right: c0 as f64 + right,
    })
}

/// Fraction of each row taken as its smear level by [`remove_row_background`] (30th percentile: a walker
/// covers well under 70 % of a row, the smear of an object at another speed covers its whole path).
const ROW_BACKGROUND_QUANTILE: f64 = 0.3;

/// Removes from each row of an accumulation its 30th-percentile level (clamping at 0). Objects moving at
/// another speed smear into long horizontal streaks; a coherent body is compact in x, so it survives.
pub fn remove_row_background(acc: &Plane<f32>) -> Plane<f32> {
    let mut out = acc.clone();
    let mut scratch = Vec::with_capacity(acc.width());
    for row in out.rows_mut() {
        scratch.clear();
        scratch.extend_from_slice(row);
        if scratch.is_empty() {
            continue;
        }
        let k = ((scratch.len() - 1) as f64 * ROW_BACKGROUND_QUANTILE) as usize;
        let (_, &mut level, _) = scratch.select_nth_unstable_by(k, f32::total_cmp);
        for v in row.iter_mut() {
            *v = (*v - level).max(0.0);
        }
    }
    out
}

/// An axis-aligned ellipse in image pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ellipse {
    /// Centre `[x, y]`, px.
    pub centre_px: Px,
    /// Semi-axes `[horizontal, vertical]`, px.
    pub semi_axes_px: Px,
    /// Template-matching score: mean accumulated edge strength per frame on the outline minus that just inside
    /// and outside (higher is a better fit).
    pub score: f64,
}

/// Points sampled on each ellipse ring.
const RING_POINTS: usize = 48;

fn ring_mean(acc: &Plane<f32>, c: Px, ax: Px, scale: f64) -> f64 {
    let mut s = 0.0;
    for k in 0..RING_POINTS {
        let a = k as f64 * std::f64::consts::TAU / RING_POINTS as f64;
        let x = c[0] + scale * ax[0] * a.cos();
        let y = c[1] + scale * ax[1] * a.sin();
        s += f64::from(acc.sample_bilinear(x as f32, y as f32));
    }
    s / RING_POINTS as f64
}

fn ellipse_score(acc: &Plane<f32>, c: Px, ax: Px) -> f64 {
    ring_mean(acc, c, ax, 1.0) - 0.5 * (ring_mean(acc, c, ax, 0.7) + ring_mean(acc, c, ax, 1.35))
}

/// Search ranges of one ellipse: centre offsets and semi-axis ranges, all in px.
#[derive(Clone, Copy, Debug)]
pub struct EllipseSearch {
    /// Prior centre.
    pub centre: Px,
    /// Largest centre offset `[x, y]`.
    pub reach: Px,
    /// Horizontal semi-axis range.
    pub ax: (f64, f64),
    /// Vertical semi-axis range.
    pub ay: (f64, f64),
}

/// Grid search, coarse then fine (5 values per parameter each level), of the best ellipse.
pub fn fit_ellipse(acc: &Plane<f32>, s: &EllipseSearch) -> Ellipse {
    let steps = 5usize;
    let lin = |lo: f64, hi: f64, i: usize| lo + (hi - lo) * i as f64 / (steps - 1) as f64;
    let mut lo = [
        s.centre[0] - s.reach[0],
        s.centre[1] - s.reach[1],
        s.ax.0,
        s.ay.0,
    ];
    let mut hi = [
        s.centre[0] + s.reach[0],
        s.centre[1] + s.reach[1],
        s.ax.1,
        s.ay.1,
    ];
    let mut best = (f64::NEG_INFINITY, [0.0; 4]);
    for _level in 0..3 {
        best.0 = f64::NEG_INFINITY;
        for i in 0..steps {
            for j in 0..steps {
                for k in 0..steps {
                    for l in 0..steps {
                        let p = [
                            lin(lo[0], hi[0], i),
                            lin(lo[1], hi[1], j),
                            lin(lo[2], hi[2], k),
                            lin(lo[3], hi[3], l),
                        ];
                        let v = ellipse_score(acc, [p[0], p[1]], [p[2], p[3]]);
                        if v > best.0 {
                            best = (v, p);
                        }
                    }
                }
            }
        }
        for d in 0..4 {
            let step = (hi[d] - lo[d]) / (steps - 1) as f64;
            lo[d] = best.1[d] - step;
            hi[d] = best.1[d] + step;
        }
        lo[2] = lo[2].max(1.0);
        lo[3] = lo[3].max(1.0);
    }
    Ellipse {
        centre_px: [best.1[0], best.1[1]],
        semi_axes_px: [best.1[2], best.1[3]],
        score: best.0,
    }
}

/// Search for the head ellipse of a walker of box `b` (Winter: vertex at H, chin at 0.870 H).
pub fn head_search(b: &BodyBox, p: &Proportions) -> EllipseSearch {
    let h = b.height();
    let half = 0.5 * p.head_height;
    EllipseSearch {
        centre: [b.centre_x, b.top + half * h],
        reach: [0.08 * h, 0.03 * h],
        ax: (0.6 * half * h, 1.2 * half * h),
        ay: (0.75 * half * h, 1.25 * half * h),
    }
}

/// Search for the torso ellipse (Winter: shoulder 0.818 H to hip 0.530 H, depth about the chest width).
pub fn torso_search(b: &BodyBox, p: &Proportions) -> EllipseSearch {
    let h = b.height();
    let mid = 0.5 * (p.shoulder_height + p.hip_height);
    let half_len = 0.5 * (p.shoulder_height - p.hip_height);
    let half_depth = 0.5 * p.chest_width;
    EllipseSearch {
        centre: [b.centre_x, b.bottom - mid * h],
        reach: [0.06 * h, 0.05 * h],
        ax: (0.6 * half_depth * h, 1.5 * half_depth * h),
        ay: (0.8 * half_len * h, 1.3 * half_len * h),
    }
}

/// Template weight of the legs' wedge relative to the head and torso outlines: the averaged legs are about as
/// bright as the torso outline in an accumulation but spread, and a compact object (box, pole) has nothing
/// beside its lower half, so the wedge is what sets a walker apart.
const LEG_WEDGE_WEIGHT: f64 = 0.5;

/// Edge template of the averaged walker: head and torso outlines (Gaussian ridge of width `0.015 H`) and a
/// faint filled wedge for the legs, which average into a blur between the hips and the spread feet. Returns
/// the template and the template pixel that sits on the body axis at the top of the head.
pub fn shape_template(h: f64, p: &Proportions) -> (Plane<f32>, (f64, f64)) {
    // ±0.6 H wide and 0.06 H above the head: an object wider than a walker, or with edges above its
    // "head", puts strength where the template is empty, which the zero-mean correlation penalises.
    let width = (1.2 * h).ceil() as usize + 3;
    let height = (1.08 * h).ceil() as usize + 3;
    let anchor = (width as f64 / 2.0, 1.0 + 0.06 * h);
    let sigma = (0.015 * h).max(0.8);
    let head_c = (anchor.0, anchor.1 + 0.5 * p.head_height * h);
    let head_ax = (0.5 * p.head_height * h * 0.85, 0.5 * p.head_height * h);
    let mid = 0.5 * (p.shoulder_height + p.hip_height);
    let torso_c = (anchor.0, anchor.1 + (1.0 - mid) * h);
    let torso_ax = (
        0.5 * p.chest_width * h,
        0.5 * (p.shoulder_height - p.hip_height) * h,
    );
    let ridge = |x: f64, y: f64, c: (f64, f64), ax: (f64, f64)| {
        let r = (((x - c.0) / ax.0).powi(2) + ((y - c.1) / ax.1).powi(2)).sqrt();
        let d = (r - 1.0) * 0.5 * (ax.0 + ax.1);
        (-(d * d) / (2.0 * sigma * sigma)).exp()
    };
    let hip_y = anchor.1 + (1.0 - p.hip_height) * h;
    let floor_y = anchor.1 + h;
    let mut t = Plane::<f32>::new(width, height);
    for (yi, row) in t.rows_mut().enumerate() {
        let y = yi as f64;
        for (xi, v) in row.iter_mut().enumerate() {
            let x = xi as f64;
            let mut s = ridge(x, y, head_c, head_ax).max(ridge(x, y, torso_c, torso_ax));
            if y > hip_y && y <= floor_y {
                // Wedge: thigh depth at the hip, about ±0.3 H at the floor (half a stride plus the foot).
                let f = (y - hip_y) / (floor_y - hip_y);
                let half = 0.5 * p.thigh_depth * h * (1.0 - f) + 0.3 * h * f;
                if (x - anchor.0).abs() < half {
                    s = s.max(LEG_WEDGE_WEIGHT);
                }
            }
            *v = s as f32;
        }
    }
    (t, anchor)
}

/// Normalised cross-correlation of `template` (anchor at `anchor`) placed with its anchor at `(x, y)` of
/// `acc`. Outside the plane counts as 0.
pub fn ncc_at(
    acc: &Plane<f32>,
    template: &Plane<f32>,
    anchor: (f64, f64),
    x: isize,
    y: isize,
) -> f64 {
    let ox = x - anchor.0.round() as isize;
    let oy = y - anchor.1.round() as isize;
    let (mut st, mut sa, mut stt, mut saa, mut sta) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    let n = (template.width() * template.height()) as f64;
    for (ty, trow) in template.rows().enumerate() {
        let ay = oy + ty as isize;
        let arow = (ay >= 0 && (ay as usize) < acc.height()).then(|| acc.row(ay as usize));
        for (tx, &tv) in trow.iter().enumerate() {
            let ax = ox + tx as isize;
            let av = match arow {
                Some(r) if ax >= 0 && (ax as usize) < r.len() => f64::from(r[ax as usize]),
                _ => 0.0,
            };
            let tv = f64::from(tv);
            st += tv;
            sa += av;
            stt += tv * tv;
            saa += av * av;
            sta += tv * av;
        }
    }
    let cov = sta - st * sa / n;
    let vt = stt - st * st / n;
    let va = saa - sa * sa / n;
    if vt <= 0.0 || va <= 0.0 {
        0.0
    } else {
        cov / (vt * va).sqrt()
    }
}

/// Best NCC of the shape template of a walker with box `b`, over anchor offsets up to `0.05 H` (in steps of
/// `0.01 H`, at least 1 px).
pub fn template_score(acc: &Plane<f32>, b: &BodyBox, p: &Proportions) -> f64 {
    let h = b.height();
    let (t, anchor) = shape_template(h, p);
    let step = (0.01 * h).max(1.0);
    let mut best = f64::NEG_INFINITY;
    for i in -5..=5 {
        for j in -5..=5 {
            let x = (b.centre_x + f64::from(i) * step).round() as isize;
            let y = (b.top + f64::from(j) * step).round() as isize;
            best = best.max(ncc_at(acc, &t, anchor, x, y));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::WINTER;

    fn draw_ellipse(p: &mut Plane<f32>, c: Px, ax: Px) {
        for k in 0..400 {
            let a = f64::from(k) * std::f64::consts::TAU / 400.0;
            let x = (c[0] + ax[0] * a.cos()).round() as usize;
            let y = (c[1] + ax[1] * a.sin()).round() as usize;
            p.row_mut(y)[x] = 1.0;
        }
    }

    #[test]
    fn ellipse_fit_finds_a_drawn_ellipse() {
        let mut p = Plane::<f32>::new(100, 100);
        draw_ellipse(&mut p, [52.0, 47.0], [10.0, 16.0]);
        let e = fit_ellipse(
            &p,
            &EllipseSearch {
                centre: [50.0, 50.0],
                reach: [6.0, 6.0],
                ax: (6.0, 16.0),
                ay: (10.0, 22.0),
            },
        );
        assert!((e.centre_px[0] - 52.0).abs() < 1.0, "{e:?}");
        assert!((e.centre_px[1] - 47.0).abs() < 1.0, "{e:?}");
        assert!((e.semi_axes_px[0] - 10.0).abs() < 1.0, "{e:?}");
        assert!((e.semi_axes_px[1] - 16.0).abs() < 1.0, "{e:?}");
    }

    #[test]
    fn template_matches_itself_better_than_a_box() {
        let (t, anchor) = shape_template(80.0, &WINTER);
        let mut acc = Plane::<f32>::new(200, 120);
        for (y, row) in t.rows().enumerate() {
            acc.row_mut(y + 10)[50..50 + row.len()].copy_from_slice(row);
        }
        let b = measure_body(&acc, 50.0 + anchor.0).unwrap();
        assert!((b.height() - 80.0).abs() < 4.0, "{b:?}");
        let s_self = template_score(&acc, &b, &WINTER);
        let mut boxy = Plane::<f32>::new(200, 120);
        for y in 20..60 {
            for x in 60..140 {
                if y == 20 || y == 59 || x == 60 || x == 139 || (x / 4 + y / 4) % 2 == 0 {
                    boxy.row_mut(y)[x] = 1.0;
                }
            }
        }
        let bb = measure_body(&boxy, 100.0).unwrap();
        let s_box = template_score(&boxy, &bb, &WINTER);
        assert!(s_self > 0.8 && s_box < 0.5 * s_self, "{s_self} {s_box}");
    }
}
