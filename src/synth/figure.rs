//! The drawn figure: polygons with paints for one pose, in drawing order (far arm, far leg, body and head,
//! near leg, near arm), and the truth outlines of the legs and body exactly as drawn.

use glam::DVec2;

use super::palette::Palette;
use super::raster::{capsule, ellipse, Canvas, Rgb};
use super::rng::{fractal_noise, value_noise};
use super::walker::{LegPose, LegWidths, Person, Pose, LEFT, RIGHT};
use crate::body::Direction;
use crate::body::WINTER;

/// Brightness of the far-side limbs relative to the near side: they are in the body's shadow and further from
/// the light (0.68 reads clearly as "behind" without hiding the far leg's edges).
pub(crate) const FAR_SHADE: f32 = 0.68;

/// Leg outline stations along the thigh and shank (fractions of the segment), the knee between them.
const STATIONS: [f64; 4] = [0.0, 0.25, 0.5, 0.75];

/// How a shape is coloured.
#[derive(Clone, Debug)]
pub(crate) enum Paint {
    /// One colour with fine noise.
    Flat { colour: Rgb, key: u64 },
    /// A limb: colour with cylindrical shading across the segment, twill texture along it.
    Limb {
        colour: Rgb,
        key: u64,
        /// (origin, unit axis, radius at origin, radius per unit length) per segment; the second segment is used
        /// beyond the `split` line.
        segs: [(DVec2, DVec2, f64, f64); 2],
        /// Point and normal of the line between the segments (the knee or elbow bisector).
        split: (DVec2, DVec2),
        /// Texture scale, pixels.
        cell: f64,
    },
    /// Torso, neck and head, by height in the trunk frame.
    Body {
        palette: Palette,
        key: u64,
        frame: super::walker::LocalFrame,
        shade: f32,
    },
}

fn scale(c: Rgb, f: f32) -> Rgb {
    c.map(|v| (v * f).clamp(0.0, 255.0))
}

impl Paint {
    pub(crate) fn at(&self, p: DVec2) -> Rgb {
        match self {
            Paint::Flat { colour, key } => scale(
                *colour,
                1.0 + 0.04 * value_noise(*key, p.x / 2.0, p.y / 2.0),
            ),
            Paint::Limb {
                colour,
                key,
                segs,
                split,
                cell,
            } => {
                let seg = if (p - split.0).dot(split.1) > 0.0 {
                    &segs[1]
                } else {
                    &segs[0]
                };
                let d = p - seg.0;
                let along = d.dot(seg.1);
                let across = d.perp_dot(seg.1);
                let r = (seg.2 + seg.3 * along).max(1.0);
                let x = (across / r).clamp(-1.0, 1.0) as f32;
                // Cylindrical shading: 18 % darker at the silhouette than along the middle.
                let shade = 1.0 - 0.18 * x * x;
                let twill =
                    0.03 * ((along + across) / cell * std::f64::consts::TAU / 2.0).sin() as f32;
                let noise = 0.05 * fractal_noise(*key, along / cell, across / cell);
                scale(*colour, shade * (1.0 + twill + noise))
            }
            Paint::Body {
                palette,
                key,
                frame,
                shade,
            } => {
                let (u, v) = frame.to_local(p);
                let (cell_u, cell_v) = (u / 0.012, v / 0.012);
                let colour = if v > NECK_TOP {
                    let hair_line = HEAD_CENTRE.1 - 0.005 + 0.8 * (u - HEAD_CENTRE.0);
                    if v > hair_line || v > HEAD_CENTRE.1 + 0.045 {
                        palette.hair
                    } else {
                        palette.skin
                    }
                } else if v > SHOULDER_LINE {
                    palette.skin
                } else if v > WAIST {
                    // Low-contrast horizontal stripes on the shirt (period 0.03 H).
                    let stripe = 0.07 * (v / 0.03 * std::f64::consts::TAU).sin() as f32;
                    scale(palette.shirt, 1.0 + stripe)
                } else if v > WAIST - 0.012 {
                    scale(palette.trousers, 0.6) // belt
                } else {
                    palette.trousers
                };
                scale(
                    colour,
                    *shade * (1.0 + 0.05 * fractal_noise(*key, cell_u, cell_v)),
                )
            }
        }
    }
}

/// Heights in the trunk frame (units of H above the hip joint): waist 0.12 H up (about 0.65 H above the floor),
/// the shirt collar, the top of the neck, the head centre (Winter: chin 0.870 H, vertex 1.0 H).
const WAIST: f64 = 0.11;
const SHOULDER_LINE: f64 = 0.3175;
const NECK_TOP: f64 = 0.345;
const HEAD_CENTRE: (f64, f64) = (0.0, 0.405);
/// Head semi-axes: depth 0.11 H (front to back), height 0.13 H (Winter's head height, vertex to chin).
const HEAD_RADII: (f64, f64) = (0.056, 0.065);

/// The torso-neck-head outline in the trunk frame (u forward, v up, units of H, origin at the hip joint
/// centre), scaled in depth by the person's build. Torso depths follow typical adult sagittal profiles
/// (buttocks and chest about 0.14 H deep, waist 0.11 H).
fn body_outline(build: f64) -> Vec<(f64, f64)> {
    let torso_back: [(f64, f64); 9] = [
        (0.035, -0.080),
        (-0.045, -0.090),
        (-0.075, -0.045),
        (-0.073, 0.020),
        (-0.052, 0.120),
        (-0.063, 0.200),
        (-0.058, 0.270),
        (-0.040, 0.305),
        (-0.022, 0.325),
    ];
    let torso_front: [(f64, f64); 7] = [
        (0.024, 0.330),
        (0.028, 0.300),
        (0.052, 0.275),
        (0.070, 0.210),
        (0.056, 0.130),
        (0.060, 0.050),
        (0.055, -0.030),
    ];
    let mut out: Vec<(f64, f64)> = torso_back.iter().map(|&(u, v)| (u * build, v)).collect();
    out.push((-0.026 * build, 0.352)); // back of the neck at the skull
                                       // Head: over the back and the top to the forehead (angles from the +u axis, degrees), then nose and chin.
    for deg in (0..=14).map(|i| 205.0 - 15.0 * i as f64) {
        let a = f64::to_radians(deg);
        out.push((
            HEAD_CENTRE.0 + HEAD_RADII.0 * a.cos(),
            HEAD_CENTRE.1 + HEAD_RADII.1 * a.sin(),
        ));
    }
    out.push((HEAD_CENTRE.0 + HEAD_RADII.0 + 0.012, HEAD_CENTRE.1 - 0.010)); // nose tip
    out.push((HEAD_CENTRE.0 + HEAD_RADII.0 - 0.002, HEAD_CENTRE.1 - 0.028));
    out.push((0.032, 0.345)); // chin
    out.extend(torso_front.iter().map(|&(u, v)| (u * build, v)));
    out
}

/// A shape to draw.
pub(crate) struct Shape {
    pub(crate) poly: Vec<DVec2>,
    pub(crate) paint: Paint,
}

/// The drawn figure of one frame.
pub(crate) struct Figure {
    pub(crate) shapes: Vec<Shape>,
    /// Leg outlines `[right, left]`: (front, back), hip to ankle.
    pub(crate) leg_contours: [(Vec<DVec2>, Vec<DVec2>); 2],
    /// The body outline (closed).
    pub(crate) body: Vec<DVec2>,
}

impl Figure {
    /// Bounding box (min, max) of everything drawn.
    pub(crate) fn bbox(&self) -> (DVec2, DVec2) {
        let mut lo = DVec2::splat(f64::MAX);
        let mut hi = DVec2::splat(f64::MIN);
        for s in &self.shapes {
            for p in &s.poly {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        (lo, hi)
    }

    /// Draws the figure; `to_mask` adds it to the canvas's silhouette mask.
    pub(crate) fn draw(&self, canvas: &mut Canvas, to_mask: bool) {
        for s in &self.shapes {
            canvas.fill(&s.poly, &|p| s.paint.at(p), 1.0, to_mask);
        }
    }
}

/// The forward normal of a segment with unit direction `d` (down the limb).
fn forward_normal(d: DVec2, dir: f64) -> DVec2 {
    DVec2::new(dir * d.y, -dir * d.x)
}

/// The outline of a leg: front and back chains from hip to ankle, tapered linearly between the four widths
/// (px), mitred at the knee.
fn leg_outline(l: &LegPose, w: &LegWidths, px: f64, dir: f64) -> (Vec<DVec2>, Vec<DVec2>) {
    let dt = (l.knee - l.hip).normalize();
    let ds = (l.ankle - l.knee).normalize();
    let (nt, ns) = (forward_normal(dt, dir), forward_normal(ds, dir));
    let mut front = Vec::with_capacity(9);
    let mut back = Vec::with_capacity(9);
    let mut push = |c: DVec2, n: DVec2, half: f64| {
        front.push(c + n * half);
        back.push(c - n * half);
    };
    for f in STATIONS {
        let half = 0.5 * px * (w.hip + f * (w.knee_above - w.hip));
        push(l.hip.lerp(l.knee, f), nt, half);
    }
    let nk = (nt + ns).normalize();
    let half_k = 0.25 * px * (w.knee_above + w.knee_below) / nk.dot(nt).max(0.5);
    push(l.knee, nk, half_k);
    for f in STATIONS.iter().skip(1).chain(std::iter::once(&1.0)) {
        let half = 0.5 * px * (w.knee_below + f * (w.ankle - w.knee_below));
        push(l.knee.lerp(l.ankle, *f), ns, half);
    }
    (front, back)
}

/// Builds the figure of `person` in `pose` (pixels per H = `px`) walking towards `direction`; `near` is the
/// leg index nearer the camera. `key` seeds the texture noise.
pub(crate) fn build(
    person: &Person,
    pose: &Pose,
    px: f64,
    direction: Direction,
    key: u64,
) -> Figure {
    let dir = direction.sign();
    let near = if direction == Direction::LeftToRight {
        RIGHT
    } else {
        LEFT
    };
    let far = 1 - near;
    let pal = person.palette;
    let w = person.widths;
    let mut leg_contours: [(Vec<DVec2>, Vec<DVec2>); 2] = Default::default();
    let mut limb_shapes: [Vec<Shape>; 2] = Default::default();
    let mut arm_shapes: [Vec<Shape>; 2] = Default::default();
    for leg in [RIGHT, LEFT] {
        let l = &pose.legs[leg];
        let shade = if leg == far { FAR_SHADE } else { 1.0 };
        let (front, back) = leg_outline(l, &w, px, dir);
        let mut poly = front.clone();
        poly.extend(back.iter().rev());
        let dt = (l.knee - l.hip).normalize();
        let ds = (l.ankle - l.knee).normalize();
        let lt = WINTER.thigh() * px;
        let ls = WINTER.shank() * px;
        let paint = Paint::Limb {
            colour: scale(pal.trousers, shade),
            key: key ^ (0x100 + leg as u64),
            segs: [
                (
                    l.hip,
                    dt,
                    0.5 * w.hip * px,
                    0.5 * (w.knee_above - w.hip) * px / lt,
                ),
                (
                    l.knee,
                    ds,
                    0.5 * w.knee_below * px,
                    0.5 * (w.ankle - w.knee_below) * px / ls,
                ),
            ],
            split: (l.knee, (dt + ds).normalize()),
            cell: (0.012 * px).max(1.5),
        };
        let shapes = &mut limb_shapes[leg];
        // The hip cap rounds the top of the thigh into the pelvis.
        shapes.push(Shape {
            poly: ellipse(l.hip, DVec2::splat(0.5 * w.hip * px), 0.0, 20),
            paint: paint.clone(),
        });
        shapes.push(Shape { poly, paint });
        shapes.push(Shape {
            poly: l.foot_outline(px),
            paint: Paint::Flat {
                colour: scale(pal.shoes, shade),
                key: key ^ (0x200 + leg as u64),
            },
        });
        leg_contours[leg] = (front, back);

        let a = &pose.arms[leg];
        let sleeve = if pal.long_sleeves {
            pal.shirt
        } else {
            pal.skin
        };
        // Arm radii: upper arm 0.026-0.022 H, forearm 0.021-0.016 H (typical adult arm depths, clothed).
        let (ru0, ru1, rf0, rf1) = (0.026 * px, 0.022 * px, 0.021 * px, 0.016 * px);
        let du = (a.elbow - a.shoulder).normalize();
        let df = (a.wrist - a.elbow).normalize();
        let limb = |colour: Rgb, k: u64| Paint::Limb {
            colour: scale(colour, shade),
            key: key ^ k,
            segs: [
                (a.shoulder, du, ru0, (ru1 - ru0) / (WINTER.upper_arm * px)),
                (a.elbow, df, rf0, (rf1 - rf0) / (WINTER.forearm * px)),
            ],
            split: (a.elbow, (du + df).normalize()),
            cell: (0.012 * px).max(1.5),
        };
        let arm = &mut arm_shapes[leg];
        arm.push(Shape {
            poly: capsule(a.elbow, a.wrist, rf0, rf1),
            paint: limb(sleeve, 0x300 + leg as u64),
        });
        arm.push(Shape {
            poly: capsule(a.shoulder, a.elbow, ru0, ru1),
            paint: limb(pal.shirt, 0x310 + leg as u64),
        });
        // Hand: the fingers curled, about 0.08 H long and 0.045 H deep, hanging on from the forearm.
        arm.push(Shape {
            poly: ellipse(
                a.wrist + df * 0.035 * px,
                DVec2::new(0.042 * px, 0.022 * px),
                df.y.atan2(df.x),
                16,
            ),
            paint: Paint::Flat {
                colour: scale(pal.skin, shade),
                key: key ^ (0x320 + leg as u64),
            },
        });
    }
    let body: Vec<DVec2> = body_outline(person.build)
        .into_iter()
        .map(|(u, v)| pose.frame.to_image(u, v))
        .collect();
    let mut shapes = Vec::new();
    shapes.append(&mut arm_shapes[far]);
    shapes.append(&mut limb_shapes[far]);
    shapes.push(Shape {
        poly: body.clone(),
        paint: Paint::Body {
            palette: pal,
            key: key ^ 0x400,
            frame: pose.frame,
            shade: 1.0,
        },
    });
    shapes.append(&mut limb_shapes[near]);
    shapes.append(&mut arm_shapes[near]);
    Figure {
        shapes,
        leg_contours,
        body,
    }
}
