//! Shape from the accumulation: bounding box and height, the anatomical shape template used to tell the walker
//! from other moving objects (paper Fig. 2c-d), and the head and torso ellipses (Fig. 2e).
//!
//! Proportions are Winter's (`crate::body`, fractions of stature H, heights above the floor); everything is
//! scaled to the height measured from the accumulation, so no size is in pixels.

use serde::{Deserialize, Serialize};

use super::GlobalError;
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

/// Settings of the walker's shape in an accumulation: its box, the row background, the head and torso
/// ellipses and the shape template (`[global.shape]` in a settings file). Lengths named "fraction of H" are
/// fractions of the walker's height measured in the accumulation, so none is in pixels unless its name says
/// so.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeConfig {
    /// The walker's box ([`measure_body`]).
    pub body: BodyBoxConfig,
    /// Quantile of each row taken as its smear level by [`remove_row_background`] (default 0.3, the 30th
    /// percentile: a walker covers well under 70 % of a row, the smear of an object at another speed covers
    /// its whole path; sensible 0.1-0.5).
    pub row_background_quantile: f64,
    /// The ellipse grid search ([`fit_ellipse`]).
    pub ellipse: EllipseFitConfig,
    /// The head ellipse's search (default: centre within ±0.08 H across and ±0.03 H up and down,
    /// semi-axes 0.6-1.2 of half Winter's head height across and 0.75-1.25 of it up and down).
    pub head: EllipsePrior,
    /// The torso ellipse's search (default: centre within ±0.06 H across and ±0.05 H up and down,
    /// semi-axes 0.6-1.5 of half Winter's chest width across and 0.8-1.3 of half the shoulder-to-hip length
    /// up and down).
    pub torso: EllipsePrior,
    /// The shape template ([`shape_template`], [`template_score`]).
    pub template: TemplateConfig,
}

impl Default for ShapeConfig {
    fn default() -> Self {
        Self {
            body: BodyBoxConfig::default(),
            row_background_quantile: 0.3,
            ellipse: EllipseFitConfig::default(),
            head: EllipsePrior {
                reach: [0.08, 0.03],
                ax: [0.6, 1.2],
                ay: [0.75, 1.25],
            },
            torso: EllipsePrior {
                reach: [0.06, 0.05],
                ax: [0.6, 1.5],
                ay: [0.8, 1.3],
            },
            template: TemplateConfig::default(),
        }
    }
}

impl ShapeConfig {
    /// The shape settings' ranges: fractions in (0, 1), sizes positive, counts at least 1 (the grid at
    /// least 2).
    pub(crate) fn check(&self) -> Result<(), GlobalError> {
        let s = self;
        let (b, e, t) = (&s.body, &s.ellipse, &s.template);
        let fractions = [
            ("shape.row_background_quantile", s.row_background_quantile),
            ("shape.body.row_fraction", b.row_fraction),
            ("shape.body.col_fraction", b.col_fraction),
        ];
        for (name, value) in fractions {
            if !(value > 0.0 && value < 1.0) {
                return Err(GlobalError::BadConfig {
                    name,
                    value,
                    reason: "it must lie between 0 and 1",
                });
            }
        }
        let positive = [
            ("shape.body.start_half_window", b.start_half_window),
            ("shape.body.axis_rows", b.axis_rows),
            ("shape.body.axis_reach", b.axis_reach),
            ("shape.body.leg_spread", b.leg_spread),
            ("shape.body.extent_reach", b.extent_reach),
            ("shape.ellipse.inner_ring", e.inner_ring),
            ("shape.ellipse.outer_ring", e.outer_ring),
            ("shape.template.width", t.width),
            ("shape.template.height", t.height),
            ("shape.template.ridge_sigma", t.ridge_sigma),
            ("shape.template.head_aspect", t.head_aspect),
            ("shape.template.anchor_step", t.anchor_step),
        ];
        super::check_positive(&positive)?;
        let counts = [
            ("shape.body.iterations", b.iterations, 1),
            ("shape.body.row_gap_per_rows", b.row_gap_per_rows, 1),
            ("shape.body.col_gap_per_cols", b.col_gap_per_cols, 1),
            ("shape.ellipse.ring_points", e.ring_points, 1),
            ("shape.ellipse.grid_steps", e.grid_steps, 2),
            ("shape.ellipse.levels", e.levels, 1),
        ];
        for (name, value, least) in counts {
            if value < least {
                return Err(GlobalError::BadConfig {
                    name,
                    value: value as f64,
                    reason: "it is too small (see its documented range)",
                });
            }
        }
        if t.anchor_steps < 0 {
            return Err(GlobalError::BadConfig {
                name: "shape.template.anchor_steps",
                value: f64::from(t.anchor_steps),
                reason: "it must be 0 or more",
            });
        }
        Ok(())
    }
}

/// Settings of [`measure_body`], the walker's box in an accumulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BodyBoxConfig {
    /// Fraction of the strongest row sum that counts as body (default 0.06: a row with the head's top edge
    /// is about 1/4 of the strongest, the row of the feet smeared along the floor, and 0.06 leaves a margin
    /// for faint hair edges; sensible 0.02-0.2).
    pub row_fraction: f64,
    /// Fraction of the strongest column sum that counts as body for the left/right extent (default 0.05;
    /// sensible 0.02-0.2).
    pub col_fraction: f64,
    /// Half width of the first window around the column hint, fraction of the frame height (default 0.1:
    /// a walker is at most one frame height tall and its head and torso are about 0.2 H deep, so the window
    /// holds the body axis without much of anything else; sensible 0.05-0.3).
    pub start_half_window: f64,
    /// Rounds of measuring the rows and re-centring the window on the body axis (default 3; 1-10).
    pub iterations: usize,
    /// Gaps in the row profile of up to one row per this many frame rows, plus one, are bridged (default
    /// 50: 3 rows at 100 lines, 12 at 576; at least 1).
    pub row_gap_per_rows: usize,
    /// Gaps in the column profile of up to one column per this many frame columns, plus one, are bridged
    /// (default 100; at least 1).
    pub col_gap_per_cols: usize,
    /// Smallest box height, px, taken as a body (default 4; below it nothing stands out).
    pub min_height_px: f64,
    /// Rows whose column centroid is the body axis, from the head's top, fraction of H (default 0.47: the
    /// head and torso, top to hip; sensible 0.3-0.5).
    pub axis_rows: f64,
    /// Reach of the axis centroid either side of the window's centre, fraction of H (default 0.3; 0.1-0.5).
    pub axis_reach: f64,
    /// Half width of the next round's window, fraction of H (default 0.35: the legs spread up to about that
    /// in the averaged view, half a stride plus a foot; sensible 0.25-0.5).
    pub leg_spread: f64,
    /// Reach of the left/right extent search either side of the axis, fraction of H (default 0.7; 0.4-1).
    pub extent_reach: f64,
}

impl Default for BodyBoxConfig {
    fn default() -> Self {
        Self {
            row_fraction: 0.06,
            col_fraction: 0.05,
            start_half_window: 0.1,
            iterations: 3,
            row_gap_per_rows: 50,
            col_gap_per_cols: 100,
            min_height_px: 4.0,
            axis_rows: 0.47,
            axis_reach: 0.3,
            leg_spread: 0.35,
            extent_reach: 0.7,
        }
    }
}

/// Settings of [`fit_ellipse`]: the outline score and the coarse-to-fine grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EllipseFitConfig {
    /// Points sampled on each ring of the score (default 48; sensible 16-128).
    pub ring_points: usize,
    /// Scale of the inner ring, whose mean the score subtracts, fraction of the ellipse (default 0.7;
    /// 0.5-0.9).
    pub inner_ring: f64,
    /// Scale of the outer ring, fraction of the ellipse (default 1.35; 1.1-1.6).
    pub outer_ring: f64,
    /// Values per parameter in each level of the grid (default 5; 3-9, the cost grows as its fourth
    /// power).
    pub grid_steps: usize,
    /// Levels of the grid, each one grid step either side of the last level's best (default 3; 1-5).
    pub levels: usize,
    /// Smallest semi-axis searched, px (default 1).
    pub min_semi_axis_px: f64,
}

impl Default for EllipseFitConfig {
    fn default() -> Self {
        Self {
            ring_points: 48,
            inner_ring: 0.7,
            outer_ring: 1.35,
            grid_steps: 5,
            levels: 3,
            min_semi_axis_px: 1.0,
        }
    }
}

/// Search ranges of one ellipse relative to the walker: the centre offsets as fractions of H and the
/// semi-axis ranges as fractions of the body part's half-size by Winter's proportions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EllipsePrior {
    /// Largest centre offset `[across, up and down]`, fraction of H (sensible 0.01-0.15).
    pub reach: [f64; 2],
    /// Horizontal semi-axis range `[low, high]`, fraction of the half-size (sensible 0.4-2).
    pub ax: [f64; 2],
    /// Vertical semi-axis range `[low, high]`, fraction of the half-size (sensible 0.4-2).
    pub ay: [f64; 2],
}

/// Settings of the walker's shape template ([`shape_template`]) and its placement ([`template_score`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TemplateConfig {
    /// Template width, fraction of H (default 1.2, ±0.6 H: an object wider than a walker puts strength where
    /// the template is empty, which the zero-mean correlation penalises; sensible 0.8-1.6).
    pub width: f64,
    /// Template height, fraction of H (default 1.08; at least 1 plus [`Self::head_margin`]).
    pub height: f64,
    /// Empty band above the head, fraction of H (default 0.06: an object with edges above its "head" is
    /// penalised like a wide one; sensible 0-0.1).
    pub head_margin: f64,
    /// Width (sigma) of the Gaussian ridge of the head and torso outlines, fraction of H (default 0.015;
    /// sensible 0.005-0.04).
    pub ridge_sigma: f64,
    /// Smallest ridge width, px (default 0.8).
    pub min_ridge_sigma_px: f64,
    /// Width of the head outline over its height (default 0.85; 0.7-1).
    pub head_aspect: f64,
    /// Weight of the legs' wedge relative to the head and torso outlines (default 0.5: the averaged legs
    /// are about as bright as the torso outline in an accumulation but spread, and a compact object (box,
    /// pole) has nothing beside its lower half, so the wedge is what sets a walker apart; sensible 0.2-1).
    pub leg_wedge_weight: f64,
    /// Half width of the wedge at the floor, fraction of H (default 0.3: half a stride plus the foot;
    /// sensible 0.2-0.45).
    pub foot_spread: f64,
    /// Step of the anchor offsets tried, fraction of H (default 0.01; 0.005-0.03).
    pub anchor_step: f64,
    /// Smallest anchor step, px (default 1).
    pub min_anchor_step_px: f64,
    /// Anchor steps tried either way across and up and down (default 5, so up to 0.05 H; 1-10).
    pub anchor_steps: i32,
}

impl Default for TemplateConfig {
    fn default() -> Self {
        Self {
            width: 1.2,
            height: 1.08,
            head_margin: 0.06,
            ridge_sigma: 0.015,
            min_ridge_sigma_px: 0.8,
            head_aspect: 0.85,
            leg_wedge_weight: 0.5,
            foot_spread: 0.3,
            anchor_step: 0.01,
            min_anchor_step_px: 1.0,
            anchor_steps: 5,
        }
    }
}

/// How far, px, the 3x3 Sobel response reaches beyond an outline: the measured top and floor are moved in by
/// this much, so the height is the outline's, not the edge response's. A fact of the kernel, not a setting.
const EDGE_REACH_PX: f64 = 1.0;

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
pub fn measure_body(acc: &Plane<f32>, x_hint: f64, c: &BodyBoxConfig) -> Option<BodyBox> {
    let (w, h) = (acc.width(), acc.height());
    let mut centre = x_hint.clamp(0.0, w as f64 - 1.0);
    let mut half = c.start_half_window * h as f64;
    let mut top_bottom = None;
    for _ in 0..c.iterations {
        let (x0, x1) = clamp_range(centre - half, centre + half, w);
        if x1 <= x0 {
            return None;
        }
        let rows = row_profile(acc, x0, x1);
        let (seed, &max) = rows.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        if max <= 0.0 {
            return None;
        }
        let gap = 1 + h / c.row_gap_per_rows;
        let (top, bottom) = run_around(&rows, seed, c.row_fraction * max, gap)?;
        let height = bottom - top;
        if height < c.min_height_px {
            return None;
        }
        // Body axis: centroid of the head-and-torso rows, within the axis reach.
        let (y0, y1) = clamp_range(top, top + c.axis_rows * height, h);
        let cols = col_profile(acc, y0, y1);
        let (c0, c1) = clamp_range(
            centre - c.axis_reach * height,
            centre + c.axis_reach * height,
            w,
        );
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
        half = c.leg_spread * height;
        top_bottom = Some((top, bottom));
    }
    let (top, bottom) = top_bottom?;
    let (top, bottom) = (top + EDGE_REACH_PX, bottom - EDGE_REACH_PX);
    let (y0, y1) = clamp_range(top, bottom + 1.0, h);
    let cols = col_profile(acc, y0, y1);
    let (c0, c1) = clamp_range(
        centre - c.extent_reach * (bottom - top),
        centre + c.extent_reach * (bottom - top),
        w,
    );
    let window = &cols[c0..c1];
    let max = window.iter().copied().fold(0.0, f64::max);
    let seed = (centre.round() as usize).clamp(c0, c1.saturating_sub(1)) - c0;
    let (left, right) = run_around(
        window,
        seed,
        c.col_fraction * max,
        1 + w / c.col_gap_per_cols,
    )
    .unwrap_or((0.0, window.len() as f64 - 1.0));
    Some(BodyBox {
        centre_x: centre,
        top,
        bottom,
        left: c0 as f64 + left,
        right: c0 as f64 + right,
    })
}

/// Removes from each row of an accumulation its `quantile` level (clamping at 0; see
/// [`ShapeConfig::row_background_quantile`]). Objects moving at another speed smear into long horizontal
/// streaks; a coherent body is compact in x, so it survives.
pub fn remove_row_background(acc: &Plane<f32>, quantile: f64) -> Plane<f32> {
    let mut out = acc.clone();
    let mut scratch = Vec::with_capacity(acc.width());
    for row in out.rows_mut() {
        scratch.clear();
        scratch.extend_from_slice(row);
        if scratch.is_empty() {
            continue;
        }
        let k = ((scratch.len() - 1) as f64 * quantile) as usize;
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

fn ring_mean(acc: &Plane<f32>, c: Px, ax: Px, scale: f64, points: usize) -> f64 {
    let mut s = 0.0;
    for k in 0..points {
        let a = k as f64 * std::f64::consts::TAU / points as f64;
        let x = c[0] + scale * ax[0] * a.cos();
        let y = c[1] + scale * ax[1] * a.sin();
        s += f64::from(acc.sample_bilinear(x as f32, y as f32));
    }
    s / points as f64
}

/// The outline's ring mean minus the mean of the inner and outer rings.
fn ellipse_score(acc: &Plane<f32>, c: Px, ax: Px, f: &EllipseFitConfig) -> f64 {
    let ring = |scale: f64| ring_mean(acc, c, ax, scale, f.ring_points);
    ring(1.0) - 0.5 * (ring(f.inner_ring) + ring(f.outer_ring))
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

/// Grid search, coarse then fine ([`EllipseFitConfig::grid_steps`] values per parameter each level), of the
/// best ellipse.
pub fn fit_ellipse(acc: &Plane<f32>, s: &EllipseSearch, f: &EllipseFitConfig) -> Ellipse {
    let steps = f.grid_steps;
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
    for _level in 0..f.levels {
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
                        let v = ellipse_score(acc, [p[0], p[1]], [p[2], p[3]], f);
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
        lo[2] = lo[2].max(f.min_semi_axis_px);
        lo[3] = lo[3].max(f.min_semi_axis_px);
    }
    Ellipse {
        centre_px: [best.1[0], best.1[1]],
        semi_axes_px: [best.1[2], best.1[3]],
        score: best.0,
    }
}

/// The search of an ellipse of half-size `half` (fractions of the height `h`, horizontal and vertical)
/// centred at `centre`, by the prior `e`.
fn ellipse_search(centre: Px, half: (f64, f64), h: f64, e: &EllipsePrior) -> EllipseSearch {
    EllipseSearch {
        centre,
        reach: [e.reach[0] * h, e.reach[1] * h],
        ax: (e.ax[0] * half.0 * h, e.ax[1] * half.0 * h),
        ay: (e.ay[0] * half.1 * h, e.ay[1] * half.1 * h),
    }
}

/// Search for the head ellipse of a walker of box `b` (Winter: vertex at H, chin at 0.870 H).
pub fn head_search(b: &BodyBox, p: &Proportions, e: &EllipsePrior) -> EllipseSearch {
    let h = b.height();
    let half = 0.5 * p.head_height;
    ellipse_search([b.centre_x, b.top + half * h], (half, half), h, e)
}

/// Search for the torso ellipse (Winter: shoulder 0.818 H to hip 0.530 H, depth about the chest width).
pub fn torso_search(b: &BodyBox, p: &Proportions, e: &EllipsePrior) -> EllipseSearch {
    let h = b.height();
    let mid = 0.5 * (p.shoulder_height + p.hip_height);
    let half_len = 0.5 * (p.shoulder_height - p.hip_height);
    let half_depth = 0.5 * p.chest_width;
    ellipse_search(
        [b.centre_x, b.bottom - mid * h],
        (half_depth, half_len),
        h,
        e,
    )
}

/// Edge template of the averaged walker: head and torso outlines (Gaussian ridges) and a faint filled wedge
/// for the legs, which average into a blur between the hips and the spread feet. Returns the template and
/// the template pixel that sits on the body axis at the top of the head.
pub fn shape_template(h: f64, p: &Proportions, c: &TemplateConfig) -> (Plane<f32>, (f64, f64)) {
    // A pixel of margin above the head and three around the whole, so no ridge is cut at the border.
    let width = (c.width * h).ceil() as usize + 3;
    let height = (c.height * h).ceil() as usize + 3;
    let anchor = (width as f64 / 2.0, 1.0 + c.head_margin * h);
    let sigma = (c.ridge_sigma * h).max(c.min_ridge_sigma_px);
    let head_c = (anchor.0, anchor.1 + 0.5 * p.head_height * h);
    let head_ax = (
        0.5 * p.head_height * h * c.head_aspect,
        0.5 * p.head_height * h,
    );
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
                // Wedge: thigh depth at the hip, the feet's spread at the floor.
                let f = (y - hip_y) / (floor_y - hip_y);
                let half = 0.5 * p.thigh_depth * h * (1.0 - f) + c.foot_spread * h * f;
                if (x - anchor.0).abs() < half {
                    s = s.max(c.leg_wedge_weight);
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

/// Best NCC of the shape template of a walker with box `b`, over anchor offsets of up to
/// [`TemplateConfig::anchor_steps`] steps of [`TemplateConfig::anchor_step`] either way.
pub fn template_score(acc: &Plane<f32>, b: &BodyBox, p: &Proportions, c: &TemplateConfig) -> f64 {
    let h = b.height();
    let (t, anchor) = shape_template(h, p, c);
    let step = (c.anchor_step * h).max(c.min_anchor_step_px);
    let n = c.anchor_steps;
    let mut best = f64::NEG_INFINITY;
    for i in -n..=n {
        for j in -n..=n {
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
            &EllipseFitConfig::default(),
        );
        assert!((e.centre_px[0] - 52.0).abs() < 1.0, "{e:?}");
        assert!((e.centre_px[1] - 47.0).abs() < 1.0, "{e:?}");
        assert!((e.semi_axes_px[0] - 10.0).abs() < 1.0, "{e:?}");
        assert!((e.semi_axes_px[1] - 16.0).abs() < 1.0, "{e:?}");
    }

    #[test]
    fn template_matches_itself_better_than_a_box() {
        let c = ShapeConfig::default();
        let (t, anchor) = shape_template(80.0, &WINTER, &c.template);
        let mut acc = Plane::<f32>::new(200, 120);
        for (y, row) in t.rows().enumerate() {
            acc.row_mut(y + 10)[50..50 + row.len()].copy_from_slice(row);
        }
        let b = measure_body(&acc, 50.0 + anchor.0, &c.body).unwrap();
        assert!((b.height() - 80.0).abs() < 4.0, "{b:?}");
        let s_self = template_score(&acc, &b, &WINTER, &c.template);
        let mut boxy = Plane::<f32>::new(200, 120);
        for y in 20..60 {
            for x in 60..140 {
                if y == 20 || y == 59 || x == 60 || x == 139 || (x / 4 + y / 4) % 2 == 0 {
                    boxy.row_mut(y)[x] = 1.0;
                }
            }
        }
        let bb = measure_body(&boxy, 100.0, &c.body).unwrap();
        let s_box = template_score(&boxy, &bb, &WINTER, &c.template);
        assert!(s_self > 0.8 && s_box < 0.5 * s_self, "{s_self} {s_box}");
    }
}
