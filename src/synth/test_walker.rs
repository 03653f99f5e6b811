//! A small stand-in walker for unit tests: a textured head, torso and two swinging two-segment legs drawn
//! anti-aliased (signed distances) over a plain or cluttered background, with an optional bright box moving at
//! another speed. Not the project's synthetic walker (`synth`), only enough to test the kernels.

use std::path::PathBuf;

use crate::io::plane::Plane;
use crate::io::{Sequence, SequenceInfo};

/// Scene settings.
#[derive(Clone, Debug)]
pub struct TestScene {
    /// Frame width, px.
    pub width: usize,
    /// Frame height, px.
    pub img_height: usize,
    /// Frames.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// Walker stature, px.
    pub height: f64,
    /// Signed image velocity, px/frame.
    pub velocity: f64,
    /// Stride period, frames.
    pub period: f64,
    /// Pelvis x at frame 0.
    pub start_x: f64,
    /// Floor (sole) y.
    pub floor_y: f64,
    /// Cluttered background.
    pub clutter: bool,
    /// A bright box moving at this velocity (px/frame), if any.
    pub distractor: Option<f64>,
    /// Phase offset of the legs, fraction of a stride.
    pub phase: f64,
}

impl Default for TestScene {
    fn default() -> Self {
        Self {
            width: 320,
            img_height: 240,
            frames: 60,
            fps: 25.0,
            height: 150.0,
            velocity: 3.0,
            period: 26.0,
            start_x: 60.0,
            floor_y: 220.0,
            clutter: false,
            distractor: None,
            phase: 0.0,
        }
    }
}

/// Walker pose at a time.
#[derive(Clone, Copy, Debug)]
pub struct TestWalker {
    /// Pelvis x.
    pub x: f64,
    /// Pelvis y.
    pub y: f64,
    /// Front-leg thigh swing angle, radians.
    pub swing: f64,
}

fn hash(mut v: u64) -> u64 {
    v ^= v >> 33;
    v = v.wrapping_mul(0xff51_afd7_ed55_8ccd);
    v ^= v >> 33;
    v = v.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    v ^ (v >> 33)
}

fn seg_dist(px: f64, py: f64, a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = (((px - a.0) * dx + (py - a.1) * dy) / l2).clamp(0.0, 1.0);
    ((px - a.0 - t * dx).powi(2) + (py - a.1 - t * dy).powi(2)).sqrt()
}

impl TestScene {
    /// Pose at frame `t`.
    pub fn walker_at(&self, t: f64) -> TestWalker {
        let w = 2.0 * std::f64::consts::PI / self.period;
        let bob = 0.01 * self.height * (2.0 * w * t).cos();
        TestWalker {
            x: self.start_x + self.velocity * t,
            y: self.floor_y - 0.53 * self.height + bob,
            swing: 0.45 * (w * t + self.phase * 2.0 * std::f64::consts::PI).sin(),
        }
    }

    fn background(&self, x: usize, y: usize) -> f64 {
        if !self.clutter {
            return 120.0;
        }
        let cell = 23;
        let h = hash((x / cell) as u64 * 7919 + (y / cell) as u64 * 104_729);
        let base = 60.0 + (h % 140) as f64;
        let stripe = if (x + y / 3) % 9 < 4 { 25.0 } else { 0.0 };
        base + stripe
    }

    /// Walker intensity and coverage at a pixel centre.
    fn walker_pixel(&self, p: &TestWalker, x: f64, y: f64) -> Option<(f64, f64)> {
        let h = self.height;
        let dir = self.velocity.signum();
        let head = (p.x + dir * 0.02 * h, p.y - 0.405 * h);
        let dh = (((x - head.0) / (0.055 * h)).powi(2) + ((y - head.1) / (0.065 * h)).powi(2))
            .sqrt()
            - 1.0;
        let d_head = dh * 0.06 * h;
        let d_torso = seg_dist(x, y, (p.x, p.y - 0.05 * h), (p.x, p.y - 0.28 * h)) - 0.085 * h;
        let mut best = d_head.min(d_torso);
        let mut tone = 70.0 + 40.0 * (((y / (0.04 * h)).floor() as i64 % 2) as f64);
        for side in [1.0, -1.0] {
            let a = side * p.swing;
            let knee = (p.x + dir * a.sin() * 0.245 * h, p.y + a.cos() * 0.245 * h);
            let b = a - 0.25 * (1.0 - side * (p.swing / 0.45)).max(0.0);
            let ankle = (
                knee.0 + dir * b.sin() * 0.246 * h,
                knee.1 + b.cos() * 0.246 * h,
            );
            let d_thigh = seg_dist(x, y, (p.x, p.y), knee) - 0.05 * h;
            let d_shank = seg_dist(x, y, knee, ankle) - 0.032 * h;
            let d_foot =
                seg_dist(x, y, ankle, (ankle.0 + dir * 0.11 * h, ankle.1 + 0.02 * h)) - 0.02 * h;
            let d = d_thigh.min(d_shank).min(d_foot);
            if d < best {
                best = d;
                tone = if side > 0.0 { 40.0 } else { 200.0 };
            }
        }
        let cover = (0.5 - best).clamp(0.0, 1.0);
        (cover > 0.0).then_some((tone, cover))
    }

    /// Renders the gray frames.
    pub fn render(&self) -> Sequence {
        let gray = (0..self.frames)
            .map(|t| {
                let p = self.walker_at(t as f64);
                let mut plane = Plane::<u8>::new(self.width, self.img_height);
                for y in 0..self.img_height {
                    for x in 0..self.width {
                        let (fx, fy) = (x as f64, y as f64);
                        let mut v = self.background(x, y);
                        if let Some(vd) = self.distractor {
                            let cx = self.width as f64 * 0.5
                                + vd * (t as f64 - self.frames as f64 * 0.5);
                            let cy = self.floor_y - 0.7 * self.height;
                            if (fx - cx).abs() < 0.25 * self.height
                                && (fy - cy).abs() < 0.15 * self.height
                            {
                                v = if (x / 4 + y / 4) % 2 == 0 {
                                    255.0
                                } else {
                                    10.0
                                };
                            }
                        }
                        if let Some((tone, c)) = self.walker_pixel(&p, fx, fy) {
                            v = v * (1.0 - c) + tone * c;
                        }
                        let noise = (hash((t * 1_000_003 + y * 4099 + x) as u64) % 5) as f64 - 2.0;
                        plane.row_mut(y)[x] = (v + noise).round().clamp(0.0, 255.0) as u8;
                    }
                }
                plane
            })
            .collect();
        Sequence {
            info: SequenceInfo {
                width: self.width,
                height: self.img_height,
                fps: self.fps,
                frames: self.frames,
                source: PathBuf::from("test-walker"),
            },
            gray,
            colour: None,
        }
    }
}
