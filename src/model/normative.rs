//! Normative sagittal gait curves over one cycle (heel strike to heel strike), as periodic Hermite splines.
//!
//! The data are `data/normative_gait.csv` (described in `docs/method.md` §3), kept with its
//! provenance header: Schwartz, Rozumalski & Trost (2008) "Free" speed means and SDs (typically developing
//! children), the derived image-plane `thigh_to_vertical_deg` (= hip flexion - pelvic tilt: Plug-in-Gait hip
//! flexion is femur relative to the pelvis, so it must not be used as the image-plane thigh angle), one adult
//! subject's stride from Winter's Table A.1 (`winter_*`) and Vicon's normal curves (`vicon_*`). Signs follow
//! `docs/conventions.md`. The paper (Fig. 4) used Winter (1991) means, which are not publicly available.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::hermite::PeriodicSpline;

/// The CSV as embedded in the crate.
pub const NORMATIVE_CSV: &str = include_str!("data/normative_gait.csv");

/// A problem with a normative-curve CSV.
#[derive(Debug, Error)]
pub enum NormativeError {
    /// The CSV has no header line.
    #[error("normative gait CSV has no header line")]
    NoHeader,
    /// A column the model needs is missing.
    #[error("normative gait CSV has no column `{0}`")]
    MissingColumn(String),
    /// A value does not parse as a number.
    #[error("normative gait CSV line {line}: `{value}` is not a number")]
    BadNumber {
        /// 1-based line number.
        line: usize,
        /// The offending text.
        value: String,
    },
    /// The rows are not one cycle in equal steps from 0 to 100 %.
    #[error("normative gait CSV must hold rows from 0 to 100 % in equal steps, found {0} rows")]
    BadCycle(usize),
}

/// Mean curve and its inter-subject standard deviation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Mean over subjects.
    pub mean: PeriodicSpline,
    /// One standard deviation.
    pub sd: PeriodicSpline,
}

/// The curves the gait model and the report use, all in degrees over phase in [0, 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormativeCurves {
    /// Image-plane thigh angle from the vertical (hip flexion minus pelvic tilt); SD of hip flexion.
    pub hip: Band,
    /// Knee flexion.
    pub knee: Band,
    /// Ankle dorsiflexion (clinical; the image-plane ankle differs by a foot-shape offset).
    pub ankle: Band,
    /// Pelvic axial rotation, ipsilateral side forward positive.
    pub pelvis_rotation: Band,
    /// Winter's adult subject: thigh to vertical.
    pub winter_hip: PeriodicSpline,
    /// Winter's adult subject: knee flexion.
    pub winter_knee: PeriodicSpline,
    /// Winter's adult subject: ankle dorsiflexion.
    pub winter_ankle: PeriodicSpline,
    /// Winter's adult subject: rib-cage vertical displacement, cm, up positive.
    pub winter_rib_cage_dy_cm: PeriodicSpline,
}

/// A parsed CSV: column name -> values over the cycle without the repeated 100 % row.
struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    fn parse(text: &str) -> Result<Self, NormativeError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or(NormativeError::NoHeader)?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (i, line) in lines {
            for (col, value) in columns.iter_mut().zip(line.split(',')) {
                let v: f64 = value
                    .trim()
                    .parse()
                    .map_err(|_| NormativeError::BadNumber {
                        line: i + 1,
                        value: value.to_string(),
                    })?;
                col.push(v);
            }
        }
        let pct = columns.first().cloned().unwrap_or_default();
        let rows = pct.len();
        let even = rows >= 4
            && pct[0] == 0.0
            && (pct[rows - 1] - 100.0).abs() < 1e-9
            && pct
                .windows(2)
                .all(|w| ((w[1] - w[0]) - 100.0 / (rows - 1) as f64).abs() < 1e-6);
        if !even || columns.iter().any(|c| c.len() != rows) {
            return Err(NormativeError::BadCycle(rows));
        }
        for c in &mut columns {
            c.pop(); // the 100 % row repeats 0 %
        }
        Ok(Self { names, columns })
    }

    fn spline(&self, name: &str) -> Result<PeriodicSpline, NormativeError> {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| NormativeError::MissingColumn(name.to_string()))?;
        Ok(PeriodicSpline::new(self.columns[i].clone()))
    }

    fn band(&self, mean: &str, sd: &str) -> Result<Band, NormativeError> {
        Ok(Band {
            mean: self.spline(mean)?,
            sd: self.spline(sd)?,
        })
    }
}

impl NormativeCurves {
    /// Parses curves from CSV text in the layout of `data/normative_gait.csv`.
    ///
    /// # Errors
    /// If a needed column is missing, a value is not a number, or the rows are not one even cycle.
    pub fn from_csv(text: &str) -> Result<Self, NormativeError> {
        let t = Table::parse(text)?;
        Ok(Self {
            hip: t.band("thigh_to_vertical_deg", "hip_flexion_sd")?,
            knee: t.band("knee_flexion_deg", "knee_flexion_sd")?,
            ankle: t.band("ankle_dorsiflexion_deg", "ankle_dorsiflexion_sd")?,
            pelvis_rotation: t.band("pelvis_rotation_deg", "pelvis_rotation_sd")?,
            winter_hip: t.spline("winter_thigh_to_vertical_deg")?,
            winter_knee: t.spline("winter_knee_flexion_deg")?,
            winter_ankle: t.spline("winter_ankle_dorsiflexion_deg")?,
            winter_rib_cage_dy_cm: t.spline("winter_rib_cage_dy_cm")?,
        })
    }

    /// The curves embedded in the crate.
    pub fn embedded() -> Self {
        // The embedded file is checked by the unit tests below, so this cannot fail at run time.
        Self::from_csv(NORMATIVE_CSV).expect("embedded normative_gait.csv is valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_curves_have_the_documented_key_values() {
        let c = NormativeCurves::embedded();
        // docs/method.md 3.2: thigh to vertical 23.6 at heel strike, -17.6 at 52 %; knee swing peak 59.1 at 72 %.
        assert!((c.hip.mean.sample(0.0) - 23.640).abs() < 1e-9);
        assert!((c.hip.mean.sample(0.52) + 17.6).abs() < 0.2);
        assert!((c.knee.mean.sample(0.72) - 59.1).abs() < 0.2);
        assert!((c.ankle.mean.sample(0.64) + 19.8).abs() < 0.3);
        assert_eq!(c.hip.mean.knots().len(), 50);
        // Winter's adult and the children's mean agree to within a few degrees of hip range of motion.
        let rom = |s: &PeriodicSpline| {
            let v = s.knots();
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!((rom(&c.hip.mean) - rom(&c.winter_hip)).abs() < 3.0);
    }

    #[test]
    fn bad_csv_is_a_clear_error() {
        assert!(matches!(
            NormativeCurves::from_csv("# only comments\n"),
            Err(NormativeError::NoHeader)
        ));
        let e = NormativeCurves::from_csv("percent_cycle,x\n0,1\n50,2\n100,x\n").unwrap_err();
        assert!(e.to_string().contains("not a number"), "{e}");
        let e = NormativeCurves::from_csv("percent_cycle,x\n0,1\n50,2\n75,3\n100,1\n").unwrap_err();
        assert!(matches!(e, NormativeError::BadCycle(4)), "{e}");
    }
}
