//! The `extras` of a capture file: what a capture says about itself beyond the per-frame records.
//!
//! **In:** the fields the pipeline knows ([`GaitSummary`], warnings, the input, the near leg) and any others
//! (the model's parameters and leg widths; the synthetic walker's settings in a truth file). **Out:** one JSON
//! object whose keys are written in sorted order, as every gaitcap has written them. Reading keeps every key:
//! a known key whose value does not have the expected shape stays among the others, so a hand-edited or older
//! file still reads, and readers see the typed field as absent. `docs/capture-format.md` lists the fields.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::{Map, Value};

use crate::body::{Direction, Leg};

/// Gait parameters of a capture (`extras.gait`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitSummary {
    /// One stride (heel strike to heel strike of the same foot), seconds.
    pub period_s: f64,
    /// Steps per minute (`120 / period_s`).
    pub cadence_steps_per_min: f64,
    /// Stride length, metres.
    pub stride_m: f64,
    /// Step length (half a stride), metres.
    pub step_m: f64,
    /// Walking speed, metres per second.
    pub speed_m_per_s: f64,
    /// Walking direction, written `"left to right"` or `"right to left"`.
    #[serde(with = "direction_label")]
    pub direction: Direction,
}

mod direction_label {
    use serde::{Deserialize, Deserializer, Serializer};

    use crate::body::Direction;

    pub fn serialize<S: Serializer>(d: &Direction, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(d.label())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Direction, D::Error> {
        let s = String::deserialize(d)?;
        [Direction::LeftToRight, Direction::RightToLeft]
            .into_iter()
            .find(|d| d.label() == s)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown direction `{s}`")))
    }
}

/// The `extras` object of a capture or truth file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extras {
    /// The input path as given (`input`).
    pub input: Option<String>,
    /// The program that wrote a capture, `"gaitcap VERSION"` (`generator`; a truth file's generator settings
    /// are an object and stay in [`Self::other`]).
    pub generator: Option<String>,
    /// Gait parameters (`gait`).
    pub gait: Option<GaitSummary>,
    /// The leg nearer the camera (`near_leg`).
    pub near_leg: Option<Leg>,
    /// What may be wrong with the capture, one sentence each (`warnings`).
    pub warnings: Option<Vec<String>>,
    /// Every other key, as read or as the pipeline wrote it.
    pub other: BTreeMap<String, Value>,
}

impl Extras {
    /// Whether there is nothing to write.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// The warnings, none when absent.
    pub fn warnings(&self) -> &[String] {
        self.warnings.as_deref().unwrap_or_default()
    }

    /// Extras from free-form JSON: an object's known keys become typed fields, `null` none.
    pub fn from_json(v: Value) -> Self {
        match v {
            Value::Object(m) => Self::from_map(m),
            Value::Null => Self::default(),
            other => Self {
                other: BTreeMap::from([("value".to_string(), other)]),
                ..Self::default()
            },
        }
    }

    fn to_map(&self) -> Result<Map<String, Value>, serde_json::Error> {
        let mut m: Map<String, Value> = self.other.clone().into_iter().collect();
        let mut put = |k: &str, v: Option<Value>| {
            if let Some(v) = v {
                m.insert(k.to_string(), v);
            }
        };
        put("input", self.input.clone().map(Value::String));
        put("generator", self.generator.clone().map(Value::String));
        put("gait", self.gait.map(serde_json::to_value).transpose()?);
        put(
            "near_leg",
            self.near_leg.map(serde_json::to_value).transpose()?,
        );
        put(
            "warnings",
            self.warnings
                .as_ref()
                .map(serde_json::to_value)
                .transpose()?,
        );
        Ok(m)
    }

    fn from_map(mut m: Map<String, Value>) -> Self {
        fn take<T: serde::de::DeserializeOwned>(
            m: &mut Map<String, Value>,
            key: &str,
        ) -> Option<T> {
            let v = m.get(key)?;
            let t = T::deserialize(v).ok()?;
            m.remove(key);
            Some(t)
        }
        let input = take(&mut m, "input");
        let generator = take(&mut m, "generator");
        let gait = take(&mut m, "gait");
        let near_leg = take(&mut m, "near_leg");
        let warnings = take(&mut m, "warnings");
        Self {
            input,
            generator,
            gait,
            near_leg,
            warnings,
            other: m.into_iter().collect(),
        }
    }
}

impl Serialize for Extras {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_map()
            .map_err(serde::ser::Error::custom)?
            .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Extras {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Self::from_json(Value::deserialize(d)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_written_sorted_and_read_back() {
        let e = Extras {
            input: Some("walk.mp4".into()),
            generator: Some("gaitcap 0.1.0".into()),
            gait: Some(GaitSummary {
                period_s: 1.0,
                cadence_steps_per_min: 120.0,
                stride_m: 1.2,
                step_m: 0.6,
                speed_m_per_s: 1.2,
                direction: Direction::RightToLeft,
            }),
            near_leg: Some(Leg::Left),
            warnings: Some(vec!["w".into()]),
            other: BTreeMap::from([("leg_widths_px".to_string(), Value::from(3))]),
        };
        let s = serde_json::to_string(&e).unwrap();
        assert_eq!(
            s,
            r#"{"gait":{"cadence_steps_per_min":120.0,"direction":"right to left","period_s":1.0,"speed_m_per_s":1.2,"step_m":0.6,"stride_m":1.2},"generator":"gaitcap 0.1.0","input":"walk.mp4","leg_widths_px":3,"near_leg":"left","warnings":["w"]}"#
        );
        assert_eq!(serde_json::from_str::<Extras>(&s).unwrap(), e);
    }

    #[test]
    fn a_known_key_of_another_shape_is_kept_as_it_was() {
        let s = r#"{"gait":{"period_s":"slow"},"generator":{"seed":1}}"#;
        let e: Extras = serde_json::from_str(s).unwrap();
        assert_eq!((e.gait, e.generator.as_deref()), (None, None));
        assert_eq!(serde_json::to_string(&e).unwrap(), s);
    }
}
