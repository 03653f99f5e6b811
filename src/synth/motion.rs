//! A real motion-capture take driving the synthetic walker (`gaitcap synth --motion FILE.bvh`).
//!
//! In: a BVH file with the CMU skeleton of Hahne's conversion (`Hips`, `{Left,Right}{UpLeg,Leg,Foot,ToeBase}`;
//! lengths in CMU units of 1/0.45 inch; its first frame a reference pose, skipped). Out: a [`TakeMotion`]:
//! per take frame, from the take's own forward kinematics projected onto its plane of progression (the
//! root's displacement, never assumed, and the vertical):
//!
//! - the thigh, knee and clinical ankle angles of both legs (`CONVENTIONS.md`'s thigh and knee; the ankle is the
//!   foot's (ankle -> ball) dorsiflexion from the shank's perpendicular less its value in the rest pose, so 0 when
//!   the foot is as in standing, the synthetic walker's convention);
//! - the pelvic rotation (the left->right hip line about the vertical, right hip forward positive);
//! - the root's height, for the vertical oscillation (Eq. 3's `A_y` and phase, fitted as the second harmonic);
//! - the gait period and the right heel strikes (where the ankle's forward speed falls through a fifth of its
//!   swing speed), which set the walker's phase.
//!
//! [`TakeMotion::sample`] interpolates linearly in time, so any output frame rate is resampled by time.

use std::path::Path;

use glam::Vec3;
use thiserror::Error;

use gaitcap_exporters::bvh::{self, BvhOptions, BvhUnits};

/// One CMU length unit (1/0.45 inch) in metres.
pub const CMU_UNIT_M: f64 = 0.0254 / 0.45;
/// A heel strike is where the ankle's forward speed falls through this fraction of its swing speed.
const STRIKE_SPEED_FRACTION: f64 = 0.2;
/// Winter's thigh + shank, fraction of stature (the stature of a take from its leg lengths).
const LEG_FRACTION: f64 = 0.245 + 0.246;

/// A take that cannot drive the walker.
#[derive(Debug, Error)]
pub enum MotionError {
    /// The file cannot be read.
    #[error("cannot read {path}")]
    Read {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a BVH the reader accepts.
    #[error("{path}: not a BVH take gaitcap reads")]
    Bvh {
        /// The file.
        path: String,
        /// The cause.
        source: bvh::BvhError,
    },
    /// The skeleton lacks a bone the walker needs, or the take does not walk.
    #[error("{path}: {message}")]
    Take {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// The sagittal angles of one take frame, legs `[right, left]`, degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TakeFrame {
    /// Thigh angle from the downward vertical, knee forward positive.
    pub thigh_deg: [f64; 2],
    /// Knee flexion.
    pub knee_deg: [f64; 2],
    /// Clinical ankle: dorsiflexion from the rest pose's.
    pub ankle_deg: [f64; 2],
    /// Pelvic axial rotation, right hip forward positive.
    pub pelvis_rotation_deg: f64,
    /// Root height, metres.
    pub root_height_m: f64,
}

/// A take, as sagittal angles over time.
#[derive(Clone, Debug, PartialEq)]
pub struct TakeMotion {
    /// Frame rate of the take.
    pub fps: f64,
    /// Per take frame (the reference pose left out).
    pub frames: Vec<TakeFrame>,
    /// Stature from the leg lengths, metres.
    pub stature_m: f64,
    /// Gait period, seconds.
    pub period_s: f64,
    /// Right heel strikes, seconds from the first frame.
    pub right_strikes_s: Vec<f64>,
    /// Vertical oscillation: amplitude (fraction of stature) and phase (cycles after a right heel strike) of
    /// the lowest root position, from the second harmonic of the root height.
    pub bob_amp: f64,
    /// See [`TakeMotion::bob_amp`].
    pub bob_low_phase: f64,
}

const LEGS: [&str; 2] = ["Right", "Left"];

fn angle_from_down(d: [f64; 2]) -> f64 {
    d[0].atan2(-d[1]).to_degrees()
}

fn wrap(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

struct Plane {
    forward: Vec3,
    up: Vec3,
    right: Vec3,
}

impl Plane {
    fn at(&self, p: Vec3) -> [f64; 2] {
        [f64::from(p.dot(self.forward)), f64::from(p.dot(self.up))]
    }
}

fn leg_angles(plane: &Plane, hip: Vec3, knee: Vec3, ankle: Vec3, ball: Vec3) -> (f64, f64, f64) {
    let sub = |a: Vec3, b: Vec3| plane.at(b - a);
    let thigh = angle_from_down(sub(hip, knee));
    let shank = angle_from_down(sub(knee, ankle));
    let foot = sub(ankle, ball);
    let dorsi = wrap(foot[1].atan2(foot[0]).to_degrees() - shank);
    (thigh, wrap(thigh - shank), dorsi)
}

impl TakeMotion {
    /// Reads a CMU BVH take.
    ///
    /// # Errors
    /// If the file cannot be read, is not a BVH, lacks the CMU leg bones, or its root does not move across.
    pub fn from_bvh(path: &Path) -> Result<Self, MotionError> {
        let shown = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|source| MotionError::Read {
            path: shown.clone(),
            source,
        })?;
        let opts = BvhOptions {
            units: BvhUnits::Metres,
        };
        let (skel, motion) =
            bvh::read_with(std::io::BufReader::new(file), &opts).map_err(|source| {
                MotionError::Bvh {
                    path: shown.clone(),
                    source,
                }
            })?;
        let take_err = |message: String| MotionError::Take {
            path: shown.clone(),
            message,
        };
        let bone = |name: &str| {
            skel.find(name)
                .ok_or_else(|| take_err(format!("no `{name}` bone (a CMU skeleton is needed)")))
        };
        let ids: Vec<[usize; 4]> = LEGS
            .iter()
            .map(|s| {
                Ok([
                    bone(&format!("{s}UpLeg"))?,
                    bone(&format!("{s}Leg"))?,
                    bone(&format!("{s}Foot"))?,
                    bone(&format!("{s}ToeBase"))?,
                ])
            })
            .collect::<Result<_, MotionError>>()?;
        let root = bone("Hips")?;
        let n = motion.frame_count();
        if n < 3 {
            return Err(take_err(format!("{n} frames is too short")));
        }
        let scale = CMU_UNIT_M as f32;
        let world: Vec<Vec<Vec3>> = (1..n)
            .map(|f| {
                skel.world_positions(&motion, f)
                    .into_iter()
                    .map(|p| p * scale)
                    .collect()
            })
            .collect();
        let up = Vec3::Y;
        let disp = world[world.len() - 1][root] - world[0][root];
        let flat = disp - up * disp.dot(up);
        if flat.length() < 1.0 {
            return Err(take_err(format!(
                "the root moves {:.2} m across; not a walk",
                flat.length()
            )));
        }
        let forward = flat.normalize();
        let plane = Plane {
            forward,
            up,
            right: forward.cross(up),
        };
        let rest: Vec<Vec3> = skel
            .world_positions(&gaitcap_exporters::Motion::rest(&skel, motion.fps, 0), 0)
            .into_iter()
            .map(|p| p * scale)
            .collect();
        let rest_dorsi = [0, 1].map(|k| {
            let j = ids[k];
            leg_angles(&plane, rest[j[0]], rest[j[1]], rest[j[2]], rest[j[3]]).2
        });
        let frames = world
            .iter()
            .map(|w| frame_of(&plane, w, &ids, rest_dorsi, root))
            .collect::<Vec<_>>();
        let leg_len = |k: usize| {
            f64::from(
                (rest[ids[k][1]] - rest[ids[k][0]]).length()
                    + (rest[ids[k][2]] - rest[ids[k][1]]).length(),
            )
        };
        let stature_m = 0.5 * (leg_len(0) + leg_len(1)) / LEG_FRACTION;
        let fps = motion.fps;
        let ankle_fwd: Vec<f64> = world.iter().map(|w| plane.at(w[ids[0][2]])[0]).collect();
        let right_strikes_s = strikes(&ankle_fwd, fps);
        if right_strikes_s.len() < 2 {
            return Err(take_err(format!(
                "{} right heel strikes found; a take of at least one whole gait cycle is needed",
                right_strikes_s.len()
            )));
        }
        let period_s = (right_strikes_s[right_strikes_s.len() - 1] - right_strikes_s[0])
            / (right_strikes_s.len() - 1) as f64;
        let mut take = Self {
            fps,
            frames,
            stature_m,
            period_s,
            right_strikes_s,
            bob_amp: 0.0,
            bob_low_phase: 0.0,
        };
        take.fit_bob();
        Ok(take)
    }

    /// Seconds the take lasts.
    pub fn duration_s(&self) -> f64 {
        (self.frames.len() - 1) as f64 / self.fps
    }

    /// Gait phase (cycles, 0 = a right heel strike) at take time `s`.
    pub fn phase(&self, s: f64) -> f64 {
        (s - self.right_strikes_s[0]) / self.period_s
    }

    /// The take at time `s` seconds, linearly interpolated (clamped to the take).
    pub fn sample(&self, s: f64) -> TakeFrame {
        let x = (s * self.fps).clamp(0.0, (self.frames.len() - 1) as f64);
        let i = (x.floor() as usize).min(self.frames.len() - 2);
        let t = x - i as f64;
        let (a, b) = (&self.frames[i], &self.frames[i + 1]);
        let lerp = |p: f64, q: f64| p + (q - p) * t;
        let lerp2 = |p: [f64; 2], q: [f64; 2]| [lerp(p[0], q[0]), lerp(p[1], q[1])];
        TakeFrame {
            thigh_deg: lerp2(a.thigh_deg, b.thigh_deg),
            knee_deg: lerp2(a.knee_deg, b.knee_deg),
            ankle_deg: lerp2(a.ankle_deg, b.ankle_deg),
            pelvis_rotation_deg: lerp(a.pelvis_rotation_deg, b.pelvis_rotation_deg),
            root_height_m: lerp(a.root_height_m, b.root_height_m),
        }
    }

    fn fit_bob(&mut self) {
        // Second harmonic of the root height against the gait phase, over whole cycles.
        let (s0, s1) = (
            self.right_strikes_s[0],
            self.right_strikes_s[self.right_strikes_s.len() - 1],
        );
        let (mut c, mut s, mut n) = (0.0, 0.0, 0.0);
        let mut mean = 0.0;
        let samples: Vec<(f64, f64)> = (0..self.frames.len())
            .map(|i| (i as f64 / self.fps, self.frames[i].root_height_m))
            .filter(|(t, _)| *t >= s0 && *t <= s1)
            .collect();
        for (_, h) in &samples {
            mean += h / samples.len() as f64;
        }
        for (t, h) in &samples {
            let w = 2.0 * std::f64::consts::TAU * self.phase(*t);
            c += (h - mean) * w.cos();
            s += (h - mean) * w.sin();
            n += 1.0;
        }
        let (c, s) = (2.0 * c / n, 2.0 * s / n);
        self.bob_amp = c.hypot(s) / self.stature_m;
        // h = A cos(2 (2 pi phase) - delta) is highest at phase delta / (4 pi); lowest a quarter cycle later.
        let delta = s.atan2(c);
        self.bob_low_phase = (delta / (2.0 * std::f64::consts::TAU) + 0.25).rem_euclid(0.5);
    }
}

fn frame_of(
    plane: &Plane,
    w: &[Vec3],
    ids: &[[usize; 4]],
    rest_dorsi: [f64; 2],
    root: usize,
) -> TakeFrame {
    let mut f = TakeFrame::default();
    for k in 0..2 {
        let j = ids[k];
        let (thigh, knee, dorsi) = leg_angles(plane, w[j[0]], w[j[1]], w[j[2]], w[j[3]]);
        f.thigh_deg[k] = thigh;
        f.knee_deg[k] = knee;
        f.ankle_deg[k] = wrap(dorsi - rest_dorsi[k]);
    }
    let hips = w[ids[0][0]] - w[ids[1][0]];
    f.pelvis_rotation_deg = f64::from(hips.dot(plane.forward))
        .atan2(f64::from(hips.dot(plane.right)))
        .to_degrees();
    f.root_height_m = plane.at(w[root])[1];
    f
}

/// Times (seconds) where the forward speed of `pos` falls through a fraction of its swing speed: heel strikes.
fn strikes(pos: &[f64], fps: f64) -> Vec<f64> {
    let v: Vec<f64> = (0..pos.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 2).min(pos.len() - 1));
            (pos[b] - pos[a]) * fps / (b - a) as f64
        })
        .collect();
    let peak = v.iter().cloned().fold(f64::MIN, f64::max);
    let thr = STRIKE_SPEED_FRACTION * peak;
    let mut out = Vec::new();
    let mut armed = false;
    for i in 1..v.len() {
        if v[i - 1] > 0.6 * peak {
            armed = true;
        }
        if armed && v[i - 1] >= thr && v[i] < thr {
            let t = (i - 1) as f64 + (v[i - 1] - thr) / (v[i - 1] - v[i]);
            out.push(t / fps);
            armed = false;
        }
    }
    out
}

/// A take and the take time of output frame 0: what drives a synthetic person in `synth --motion`.
#[derive(Clone, Debug)]
pub(crate) struct DrivenBy {
    pub(crate) motion: TakeMotion,
    pub(crate) start_s: f64,
    pub(crate) fps: f64,
}

impl DrivenBy {
    /// The take's frame at output frame time `t` (frames, fractional).
    pub(crate) fn at(&self, t: f64) -> TakeFrame {
        self.motion.sample(self.start_s + t / self.fps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn take() -> TakeMotion {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/mocap/cmu_35_01.bvh");
        TakeMotion::from_bvh(&p).unwrap()
    }

    #[test]
    fn a_cmu_walk_has_human_sagittal_angles_and_cadence() {
        let t = take();
        assert!((t.fps - 120.0).abs() < 0.01, "{}", t.fps);
        assert!(
            (1.6..1.95).contains(&t.stature_m),
            "stature {}",
            t.stature_m
        );
        assert!((0.9..1.4).contains(&t.period_s), "period {}", t.period_s);
        let hip: Vec<f64> = t.frames.iter().map(|f| f.thigh_deg[0]).collect();
        let knee: Vec<f64> = t.frames.iter().map(|f| f.knee_deg[0]).collect();
        let range = |v: &[f64]| {
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!(
            (30.0..60.0).contains(&range(&hip)),
            "hip range {}",
            range(&hip)
        );
        assert!(
            (45.0..80.0).contains(&range(&knee)),
            "knee range {}",
            range(&knee)
        );
        assert!(knee.iter().all(|k| *k > -10.0), "no hyperextended knee");
        assert!((0.005..0.04).contains(&t.bob_amp), "bob {}", t.bob_amp);
    }

    #[test]
    fn sampling_is_linear_in_time() {
        let t = take();
        let a = t.sample(10.0 / t.fps);
        let b = t.sample(11.0 / t.fps);
        let m = t.sample(10.5 / t.fps);
        assert!((m.thigh_deg[1] - 0.5 * (a.thigh_deg[1] + b.thigh_deg[1])).abs() < 1e-9);
    }

    #[test]
    fn a_file_that_is_not_a_walk_is_refused_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("broken.bvh");
        std::fs::write(&p, "HIERARCHY\nROOT Hips\n{\n").unwrap();
        let e = TakeMotion::from_bvh(&p).unwrap_err().to_string();
        assert!(e.contains("broken.bvh"), "{e}");
    }
}
