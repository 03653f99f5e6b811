//! A capture made at a working resolution ([`crate::io::working`]) mapped back to source pixels.
//!
//! **In:** a [`Capture`] whose pixel fields are in working pixels, the [`Reduction`] it was made at, the
//! source's size, and the capture's warnings rewritten in source pixels. **Out:** the same capture in source
//! pixels: every point through [`Reduction::to_source`], every length and velocity times the factor. Angles,
//! confidences, frame indices and timings do not depend on the pixel grid and stay as they are.

use serde_json::Value;

use super::{Capture, Contours, LegContour, LegJoints, Px};
use crate::io::working::Reduction;
use crate::io::SequenceInfo;

/// Maps `capture` from the working pixels of `r` to the pixels of `source`; `warnings` replace its warnings.
pub fn to_source(
    capture: &mut Capture,
    r: &Reduction,
    source: &SequenceInfo,
    warnings: Vec<String>,
) {
    let point = |p: &mut Px| *p = r.to_source(*p);
    capture.source.width = source.width as u32;
    capture.source.height = source.height as u32;
    capture.subject.height_px = r.length_to_source(capture.subject.height_px);
    capture.subject.velocity_px_per_frame =
        r.length_to_source(capture.subject.velocity_px_per_frame);
    for f in &mut capture.per_frame {
        point(&mut f.pelvis_px);
        for leg in [&mut f.legs.left, &mut f.legs.right] {
            let LegJoints {
                hip,
                knee,
                ankle,
                heel,
                toe,
            } = &mut leg.joints_px;
            [hip, knee, ankle, heel, toe].into_iter().for_each(point);
        }
        let Contours {
            left_leg,
            right_leg,
            body,
        } = &mut f.contours;
        for LegContour { front, back } in [left_leg, right_leg] {
            front.iter_mut().chain(back.iter_mut()).for_each(point);
        }
        body.iter_mut().for_each(point);
    }
    let extras = &mut capture.extras;
    extras.warnings = Some(warnings);
    if let Some(Value::Object(widths)) = extras.other.get_mut("leg_widths_px") {
        widths.values_mut().for_each(|v| scale(v, r));
    }
    if let Some(Value::Array(xy)) = extras
        .other
        .get_mut("model")
        .and_then(|m| m.pointer_mut("/params/pelvis_offset_px"))
    {
        xy.iter_mut().for_each(|v| scale(v, r));
    }
}

fn scale(v: &mut Value, r: &Reduction) {
    if let Some(x) = v.as_f64() {
        *v = Value::from(r.length_to_source(x));
    }
}
