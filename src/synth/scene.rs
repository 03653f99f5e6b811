//! Backgrounds: a plain studio backdrop, or a cluttered street scene with several depths, uneven light, sensor
//! noise and brightness flicker. Everything static is rendered once per sequence.

use glam::DVec2;

use super::raster::{ellipse, Canvas, Rgb};
use super::rng::{fractal_noise, hash01, value_noise, Rng};

/// Which backdrop to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Plain,
    Clutter,
}

/// A static background and its per-frame effects.
pub(crate) struct Scene {
    pub(crate) width: usize,
    pub(crate) image: Vec<Rgb>,
    kind: Kind,
    key: u64,
    flicker_phase: [f64; 2],
}

/// Sensor noise of the clutter scene: triangular noise of +-6 levels (standard deviation about 2.4 levels,
/// a typical compressed camcorder).
const SENSOR_NOISE: f32 = 6.0;
/// Per-frame brightness flicker of the clutter scene: up to +-2.5 % (mains-lit or auto-exposure pumping).
const FLICKER: f64 = 0.025;

impl Scene {
    /// Renders the static background for a walker `walker_px` tall on ground line `ground_y`.
    pub(crate) fn new(
        kind: Kind,
        width: usize,
        height: usize,
        ground_y: f64,
        walker_px: f64,
        rng: &mut Rng,
    ) -> Self {
        let key = rng.next_u64();
        let image = match kind {
            Kind::Plain => plain(width, height, ground_y, rng),
            Kind::Clutter => clutter(width, height, ground_y, walker_px, rng),
        };
        Self {
            width,
            image,
            kind,
            key,
            flicker_phase: [rng.unit(), rng.unit()],
        }
    }

    /// Brightness gain of frame `index` (1 for the plain backdrop).
    pub(crate) fn gain(&self, index: usize) -> f32 {
        match self.kind {
            Kind::Plain => 1.0,
            Kind::Clutter => {
                let t = index as f64;
                // Two slow components (periods 23 and 7.3 frames) and a little frame-to-frame jitter.
                let s = 0.6 * (std::f64::consts::TAU * (t / 23.0 + self.flicker_phase[0])).sin()
                    + 0.3 * (std::f64::consts::TAU * (t / 7.3 + self.flicker_phase[1])).sin()
                    + 0.2 * (2.0 * f64::from(hash01(self.key, index as i64, 7)) - 1.0);
                (1.0 + FLICKER * s / 1.1) as f32
            }
        }
    }

    /// Converts a finished canvas of frame `index` to 8-bit RGB with this scene's gain and sensor noise.
    pub(crate) fn finish(&self, canvas: &Canvas, index: usize) -> Vec<[u8; 3]> {
        let gain = self.gain(index);
        let noisy = self.kind == Kind::Clutter;
        let key = self.key ^ (index as u64).wrapping_mul(0x9E37_79B9);
        canvas
            .rgb
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let n = if noisy {
                    let (x, y) = ((i % self.width) as i64, (i / self.width) as i64);
                    SENSOR_NOISE * (hash01(key, x, y) + hash01(key ^ 1, x, y) - 1.0)
                } else {
                    0.0
                };
                c.map(|v| (v * gain + n).round().clamp(0.0, 255.0) as u8)
            })
            .collect()
    }
}

/// Studio: a light backdrop with a slight vertical and horizontal gradient, the floor a little darker.
fn plain(width: usize, height: usize, ground_y: f64, rng: &mut Rng) -> Vec<Rgb> {
    let base = rng.range(185.0, 215.0) as f32;
    let tint = [
        rng.range(-6.0, 6.0) as f32,
        0.0,
        rng.range(-6.0, 6.0) as f32,
    ];
    let gx = rng.range(-8.0, 8.0) as f32;
    let mut out = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let fx = x as f32 / width as f32 - 0.5;
            let fy = y as f32 / height as f32 - 0.5;
            // The floor, below the feet's line, is 6 levels darker, blending over 3 % of the height.
            let floor = ((y as f64 - ground_y + 0.5 * 0.03 * height as f64)
                / (0.03 * height as f64))
                .clamp(0.0, 1.0) as f32;
            let v = base + gx * fx - 10.0 * fy - 6.0 * floor;
            out.push([v + tint[0], v + tint[1], v + tint[2]]);
        }
    }
    out
}

/// A street: sky, far buildings with windows, trees and poles at middle depth, pavement with a kerb,
/// textured surfaces and uneven light.
fn clutter(width: usize, height: usize, ground_y: f64, walker_px: f64, rng: &mut Rng) -> Vec<Rgb> {
    let (w, h) = (width as f64, height as f64);
    let horizon = (ground_y - 0.62 * walker_px).max(0.1 * h);
    let mut c = Canvas::filled(width, height, [0.0; 3]);
    // Sky gradient.
    let sky = [
        rng.range(150.0, 190.0),
        rng.range(170.0, 205.0),
        rng.range(200.0, 235.0),
    ];
    let sky_key = rng.next_u64();
    c.fill(
        &rect(0.0, 0.0, w, horizon + 2.0),
        &|p| {
            let f = (p.y / horizon) as f32;
            let n = 6.0 * fractal_noise(sky_key, p.x / 60.0, p.y / 30.0);
            [
                sky[0] as f32 + 25.0 * f + n,
                sky[1] as f32 + 15.0 * f + n,
                sky[2] as f32 + n,
            ]
        },
        1.0,
        false,
    );
    // Far buildings: blocks with window grids.
    let mut x = -rng.range(0.0, 60.0);
    while x < w {
        let bw = rng.range(0.25, 0.6) * walker_px;
        let top = horizon - rng.range(0.3, 1.3) * walker_px;
        let base: Rgb = [
            rng.range(110.0, 175.0) as f32,
            rng.range(100.0, 160.0) as f32,
            rng.range(90.0, 150.0) as f32,
        ];
        let (wx, wy) = (rng.range(10.0, 18.0), rng.range(12.0, 20.0));
        let k = rng.next_u64();
        let (x0, t0) = (x, top);
        c.fill(
            &rect(x, top, x + bw, horizon + 2.0),
            &move |p| {
                let (u, v) = ((p.x - x0) / wx, (p.y - t0) / wy);
                let window = u.fract() > 0.3
                    && u.fract() < 0.75
                    && v.fract() > 0.35
                    && v.fract() < 0.8
                    && u > 0.5;
                let n = 1.0 + 0.06 * fractal_noise(k, p.x / 8.0, p.y / 8.0);
                let f = if window {
                    0.55 + 0.2 * hash01(k, u as i64, v as i64)
                } else {
                    1.0
                };
                base.map(|b| b * f * n)
            },
            1.0,
            false,
        );
        x += bw + rng.range(0.0, 0.2) * walker_px;
    }
    // Pavement from the horizon down, with a kerb line and paving joints.
    let pave: Rgb = [
        rng.range(120.0, 150.0) as f32,
        rng.range(115.0, 140.0) as f32,
        rng.range(105.0, 130.0) as f32,
    ];
    let pk = rng.next_u64();
    let kerb = horizon + 0.35 * (ground_y - horizon);
    c.fill(
        &rect(0.0, horizon, w, h),
        &move |p| {
            let depth = ((p.y - horizon) / (h - horizon)).clamp(0.0, 1.0);
            let slab = 0.25 * walker_px * (0.3 + depth);
            let joint =
                (p.x / slab).fract() < 0.04 || ((p.y - horizon) / (0.4 * slab)).fract() < 0.06;
            let mut f = 1.0 + 0.10 * fractal_noise(pk, p.x / 6.0, p.y / 6.0);
            if joint && p.y > kerb {
                f *= 0.85;
            }
            if (p.y - kerb).abs() < 0.012 * walker_px {
                f *= 1.25;
            }
            pave.map(|v| v * f)
        },
        1.0,
        false,
    );
    // Middle depth: trees and poles standing on the far side of the pavement.
    let n_objects = ((w / walker_px) * 2.5).ceil() as usize;
    for _ in 0..n_objects {
        let x = rng.range(0.0, w);
        let foot = kerb - rng.range(0.0, 0.05) * walker_px;
        if rng.chance(0.5) {
            let trunk_w = rng.range(0.04, 0.08) * walker_px;
            let trunk_h = rng.range(0.7, 1.1) * walker_px;
            let bark: Rgb = [
                rng.range(60.0, 90.0) as f32,
                rng.range(45.0, 65.0) as f32,
                rng.range(30.0, 50.0) as f32,
            ];
            let k = rng.next_u64();
            c.fill(
                &rect(x - trunk_w / 2.0, foot - trunk_h, x + trunk_w / 2.0, foot),
                &move |p| bark.map(|v| v * (1.0 + 0.2 * value_noise(k, p.x / 2.0, p.y / 9.0))),
                1.0,
                false,
            );
            let crown = DVec2::new(x + rng.sym(0.05 * walker_px), foot - trunk_h);
            let radii = DVec2::new(rng.range(0.25, 0.4), rng.range(0.22, 0.35)) * walker_px;
            let leaf: Rgb = [
                rng.range(40.0, 80.0) as f32,
                rng.range(80.0, 130.0) as f32,
                rng.range(30.0, 60.0) as f32,
            ];
            let k2 = rng.next_u64();
            c.fill(
                &ellipse(crown, radii, 0.0, 40),
                &move |p| leaf.map(|v| v * (1.0 + 0.35 * fractal_noise(k2, p.x / 5.0, p.y / 5.0))),
                1.0,
                false,
            );
        } else {
            let pw = rng.range(0.015, 0.03) * walker_px;
            let ph = rng.range(0.9, 1.4) * walker_px;
            let grey = rng.range(60.0, 120.0) as f32;
            c.fill(
                &rect(x - pw / 2.0, foot - ph, x + pw / 2.0, foot),
                &move |p| {
                    let f = 1.0 - 0.3 * (((p.x - x) / pw) as f32 + 0.5);
                    [grey * f, grey * f, grey * f * 1.05]
                },
                1.0,
                false,
            );
            c.fill(
                &rect(x - pw / 2.0, foot - ph, x + 3.0 * pw, foot - ph + pw),
                &|_| [grey, grey, grey],
                1.0,
                false,
            );
        }
    }
    // Uneven light: a left-right gradient and large soft patches, +-20 %.
    let lk = rng.next_u64();
    let gx = rng.sym(0.12);
    c.rgb
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let (x, y) = ((i % width) as f64, (i / width) as f64);
            let l = 1.0
                + gx * (x / w - 0.5) * 2.0
                + 0.1
                    * f64::from(value_noise(
                        lk,
                        x / (0.6 * walker_px),
                        y / (0.6 * walker_px),
                    ));
            v.map(|c| c * l as f32)
        })
        .collect()
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> [DVec2; 4] {
    [
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ]
}
