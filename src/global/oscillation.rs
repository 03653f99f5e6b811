//! Step 6 of global motion: the vertical oscillation of Eq. 3, `dy_t = A_y sin(2(ωt + φ_h) + ψ)` (y down).
//!
//! **In:** the tracked torso heights ([`Tracked::used`]), the gait phase ([`Phase`]) and the
//! [`GlobalConfig`]. **Out:** the [`VerticalOscillation`] and `dy_t` for every frame. The amplitude and offset
//! are fitted to the tracked heights by least squares when that fit is plausible (0.2-4 % of stature:
//! Winter's trunk moves with a 1.3 % amplitude), else the paper's `ψ = π/4` and
//! [`GlobalConfig::dy_amplitude`] are used.

use std::f64::consts::{PI, TAU};

use super::phase::{InView, Phase};
use super::track::Tracked;
use super::{GlobalConfig, GlobalWarning, VerticalOscillation};

/// Fitted amplitudes outside this range of the walker's height are taken as failed fits, fractions of H.
const PLAUSIBLE_AMPLITUDE: (f64, f64) = (0.002, 0.04);

/// The vertical oscillation and `dy_t` for `n` frames; warns when the default had to be used.
pub(super) fn vertical(
    config: &GlobalConfig,
    (tracked, view, phase): (&Tracked, &InView, &Phase),
    t_ref: f64,
    n: usize,
    warnings: &mut Vec<GlobalWarning>,
) -> (VerticalOscillation, Vec<f64>) {
    let hh = tracked.body.height();
    let default_amp = config.dy_amplitude * hh;
    let omega = TAU / phase.period;
    let samples: Vec<(f64, f64)> = tracked
        .used
        .iter()
        .filter(|t| (view.first..=view.last).contains(&t.t))
        .map(|t| (t.t as f64, t.y))
        .collect();
    let fitted = if !config.fit_dy {
        Err("fitting is off".to_string())
    } else if (samples.len() as f64) < phase.period {
        Err(format!(
            "{} tracked frames, fewer than one cycle",
            samples.len()
        ))
    } else {
        match fit_oscillation(&samples, t_ref, omega, phase.phase_rad) {
            Some((sa, sb)) => {
                let amp = sa.hypot(sb);
                if (PLAUSIBLE_AMPLITUDE.0 * hh..=PLAUSIBLE_AMPLITUDE.1 * hh).contains(&amp) {
                    Ok((amp, sb.atan2(sa)))
                } else {
                    Err(format!(
                        "fitted amplitude {amp:.2} px is outside 0.2-4 % of the height"
                    ))
                }
            }
            None => Err("singular fit".to_string()),
        }
    };
    let oscillation = match fitted {
        Ok((amplitude_px, offset_rad)) => VerticalOscillation {
            amplitude_px,
            offset_rad,
            fitted: true,
        },
        Err(reason) => {
            if config.fit_dy {
                warnings.push(GlobalWarning::DefaultOscillation {
                    reason,
                    amplitude_px: default_amp,
                });
            }
            VerticalOscillation {
                amplitude_px: default_amp,
                offset_rad: PI / 4.0,
                fitted: false,
            }
        }
    };
    let dy: Vec<f64> = (0..n)
        .map(|t| oscillation.at(omega, phase.phase_rad, t as f64))
        .collect();
    (oscillation, dy)
}

impl VerticalOscillation {
    /// `dy` at frame `t` (fractional) for the gait's angular frequency `omega` and phase `phase_rad`.
    pub fn at(&self, omega: f64, phase_rad: f64, t: f64) -> f64 {
        self.amplitude_px * (2.0 * (omega * t + phase_rad) + self.offset_rad).sin()
    }
}

/// Least squares of `y = c0 + c1 τ + a sin θ + b cos θ` (τ = t − t_ref, θ = 2(ωt + φ_h)); returns `(a, b)`.
fn fit_oscillation(samples: &[(f64, f64)], t_ref: f64, omega: f64, phi: f64) -> Option<(f64, f64)> {
    let mut m = [[0f64; 4]; 4];
    let mut r = [0f64; 4];
    for &(t, y) in samples {
        let th = 2.0 * (omega * t + phi);
        let f = [1.0, t - t_ref, th.sin(), th.cos()];
        for i in 0..4 {
            for j in 0..4 {
                m[i][j] += f[i] * f[j];
            }
            r[i] += f[i] * y;
        }
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..4 {
        let piv = (col..4).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[piv][col].abs() < 1e-9 {
            return None;
        }
        m.swap(col, piv);
        r.swap(col, piv);
        for row in 0..4 {
            if row != col {
                let k = m[row][col] / m[col][col];
                let pivot_row = m[col];
                for (x, p) in m[row].iter_mut().zip(pivot_row) {
                    *x -= k * p;
                }
                r[row] -= k * r[col];
            }
        }
    }
    Some((r[2] / m[2][2], r[3] / m[3][3]))
}
