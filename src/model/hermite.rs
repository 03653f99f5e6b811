//! Periodic cubic Hermite splines: the normative joint curves, evaluable at any gait phase.
//!
//! The paper scales its mean rotation curves to the subject's gait frequency and phase "using Hermite spline
//! interpolation". Knots are uniform over one cycle (the CSV's 2 % rows, with the 100 % row dropped because it
//! repeats 0 %); tangents are Catmull-Rom (central finite differences, wrapping around the cycle), so the curve
//! passes through every knot and is C1 everywhere, including across the cycle boundary.

use serde::{Deserialize, Serialize};

/// A periodic curve over phase in [0, 1), sampled at any real phase (wrapped).
///
/// Its mean and lowest knot are worked out once, at construction: the gait model reads them for every
/// joint angle it poses. Serialised as its knots alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "Knots", into = "Knots")]
pub struct PeriodicSpline {
    values: Vec<f64>,
    mean: f64,
    min: f64,
}

/// The serialised form of a [`PeriodicSpline`].
#[derive(Clone, Serialize, Deserialize)]
struct Knots {
    values: Vec<f64>,
}

impl From<Knots> for PeriodicSpline {
    fn from(k: Knots) -> Self {
        Self::from_knots(k.values)
    }
}

impl From<PeriodicSpline> for Knots {
    fn from(s: PeriodicSpline) -> Self {
        Self { values: s.values }
    }
}

impl PeriodicSpline {
    /// A spline through `values` at phases `k / n`, k = 0..n.
    ///
    /// # Panics
    /// If fewer than 3 knots are given.
    pub fn new(values: Vec<f64>) -> Self {
        assert!(
            values.len() >= 3,
            "a periodic spline needs at least 3 knots"
        );
        Self::from_knots(values)
    }

    fn from_knots(values: Vec<f64>) -> Self {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        Self { values, mean, min }
    }

    /// Knot values.
    pub fn knots(&self) -> &[f64] {
        &self.values
    }

    /// The domain of phases: one cycle, [0, 1).
    pub fn domain(&self) -> std::ops::Range<f64> {
        0.0..1.0
    }

    fn knot(&self, i: isize) -> f64 {
        let n = self.values.len() as isize;
        self.values[i.rem_euclid(n) as usize]
    }

    fn tangent(&self, i: isize) -> f64 {
        // Central difference in knot units (per knot interval).
        0.5 * (self.knot(i + 1) - self.knot(i - 1))
    }

    /// The knot interval holding `phase`: the position `t` in it, end values and end tangents.
    fn interval(&self, phase: f64) -> (f64, [f64; 4]) {
        let u = phase.rem_euclid(1.0) * self.values.len() as f64;
        let i = u.floor();
        let k = i as isize;
        (
            u - i,
            [
                self.knot(k),
                self.knot(k + 1),
                self.tangent(k),
                self.tangent(k + 1),
            ],
        )
    }

    /// Value at `phase` (cycles; wrapped into [0, 1)).
    pub fn sample(&self, phase: f64) -> f64 {
        let (t, [p0, p1, m0, m1]) = self.interval(phase);
        let t2 = t * t;
        let t3 = t2 * t;
        (2.0 * t3 - 3.0 * t2 + 1.0) * p0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * p1
            + (t3 - t2) * m1
    }

    /// Derivative with respect to phase (units per cycle).
    pub fn derivative(&self, phase: f64) -> f64 {
        let n = self.values.len() as f64;
        let (t, [p0, p1, m0, m1]) = self.interval(phase);
        let t2 = t * t;
        let d = (6.0 * t2 - 6.0 * t) * p0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * p1
            + (3.0 * t2 - 2.0 * t) * m1;
        d * n
    }

    /// The lowest knot (the spline may dip a little below it between knots).
    pub fn min(&self) -> f64 {
        self.min
    }

    /// Mean over one cycle (exact for the spline: the mean of the knots).
    pub fn mean(&self) -> f64 {
        self.mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Serialised as its knots alone; read back with its mean and minimum worked out again.
    #[test]
    fn serialises_as_its_knots() {
        let s = PeriodicSpline::new(vec![1.0, 4.0, -2.0, 5.0]);
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(json, r#"{"values":[1.0,4.0,-2.0,5.0]}"#);
        let back: PeriodicSpline = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!((back.mean(), back.min()), (2.0, -2.0));
    }

    #[test]
    fn passes_through_knots_and_wraps() {
        let s = PeriodicSpline::new(vec![0.0, 1.0, 0.0, -1.0]);
        for (k, v) in [0.0, 1.0, 0.0, -1.0].iter().enumerate() {
            assert!((s.sample(k as f64 / 4.0) - v).abs() < 1e-12);
        }
        assert!((s.sample(1.25) - s.sample(0.25)).abs() < 1e-12);
        assert!((s.sample(-0.75) - s.sample(0.25)).abs() < 1e-12);
    }

    #[test]
    fn approximates_a_sinusoid_and_its_derivative() {
        let n = 50;
        let vals = (0..n)
            .map(|k| (std::f64::consts::TAU * k as f64 / n as f64).sin())
            .collect();
        let s = PeriodicSpline::new(vals);
        for i in 0..200 {
            let p = i as f64 / 200.0;
            let tau = std::f64::consts::TAU;
            assert!((s.sample(p) - (tau * p).sin()).abs() < 2e-4);
            assert!((s.derivative(p) - tau * (tau * p).cos()).abs() < 2e-2);
        }
    }

    #[test]
    fn is_continuous_across_the_cycle_boundary() {
        let s = PeriodicSpline::new(vec![3.0, 5.0, 4.0, 1.0, 2.0]);
        let eps = 1e-9;
        assert!((s.sample(1.0 - eps) - s.sample(0.0)).abs() < 1e-6);
        assert!((s.derivative(1.0 - eps) - s.derivative(eps)).abs() < 1e-4);
    }
}
