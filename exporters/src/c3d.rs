//! C3D writer (`.c3d`): 3-D point trajectories, gait events and the subject's height, as gait laboratories
//! exchange them.
//!
//! Written against the C3D file format specification (C3D.org, "The C3D File Format User Guide", 2008):
//! Intel byte order (processor type 84), floating-point data (`POINT:SCALE` negative), 512-byte blocks: the
//! header (block 1), the parameter section (from block 2) and the 3-D data, frame by frame, each point as
//! `X, Y, Z, residual` (`f32`; residual `-1` marks a point that is missing in a frame). There are no analog
//! channels. Parameters written:
//!
//! - `POINT`: `USED`, `FRAMES`, `SCALE` (-1), `RATE`, `DATA_START`, `UNITS` (`mm`), `LABELS`, `DESCRIPTIONS`,
//!   `ANGLES` and `ANGLE_UNITS` (`deg`) for the tracks that are angles (Plug-in Gait's convention of storing
//!   angles as points);
//! - `ANALOG`: `USED` (0), `RATE`; `TRIAL`: `ACTUAL_START_FIELD`, `ACTUAL_END_FIELD`;
//! - `EVENT`: `USED`, `CONTEXTS` (`Left`, `Right`), `LABELS` (`Foot Strike`, `Foot Off`), `DESCRIPTIONS`,
//!   `TIMES` (minutes, seconds), `SUBJECTS`, `ICON_IDS`, `GENERIC_FLAGS`;
//! - `SUBJECTS`: `USED`, `NAMES`; `PROCESSING`: `Height` (mm, as Plug-in Gait reads it).
//!
//! Frame numbers are 1-based: source frame `i` (0-based) is C3D frame `i + 1`, at `i / rate` seconds.

use std::io::{self, Write};

use crate::motion::{GaitEventKind, Side};

/// One labelled track of the point section.
#[derive(Clone, Debug, PartialEq)]
pub struct PointTrack {
    /// Label (at most 32 characters are kept).
    pub label: String,
    /// Description.
    pub description: String,
    /// Whether the track is an angle (degrees) rather than a position (mm).
    pub angle: bool,
    /// One sample per frame from the trial's first; `None` where missing.
    pub samples: Vec<Option<[f32; 3]>>,
}

/// A gait event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct C3dEvent {
    /// Which foot (`EVENT:CONTEXTS`).
    pub side: Side,
    /// Foot strike or foot off (`EVENT:LABELS`).
    pub kind: GaitEventKind,
    /// Seconds from frame 1 (`(C3D frame - 1) / rate`).
    pub time_s: f64,
}

/// What a C3D file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct C3dTrial {
    /// Frames per second.
    pub rate_hz: f64,
    /// Source index (0-based) of the first frame of every track.
    pub first_frame: usize,
    /// The tracks, all of the same length.
    pub points: Vec<PointTrack>,
    /// Gait events.
    pub events: Vec<C3dEvent>,
    /// The subject's name (`SUBJECTS:NAMES`).
    pub subject: String,
    /// The subject's standing height, mm (`PROCESSING:Height`).
    pub height_mm: f64,
}

const BLOCK: usize = 512;
/// Processor type of the parameter section: Intel.
const INTEL: u8 = 84;
/// Largest interpolation gap in the header, frames.
const MAX_GAP: u16 = 10;

/// A parameter's value.
enum Value {
    Int(Vec<i16>, Vec<u8>),
    Float(Vec<f32>, Vec<u8>),
    Chars(Vec<u8>, Vec<u8>),
}

fn int(v: i16) -> Value {
    Value::Int(vec![v], vec![])
}

fn float(v: f32) -> Value {
    Value::Float(vec![v], vec![])
}

fn chars(s: &str) -> Value {
    Value::Chars(s.as_bytes().to_vec(), vec![s.len() as u8])
}

/// A column of strings padded to the longest (at least one character), dimensions `[width, n]`.
fn strings(v: &[String], max: usize) -> Value {
    let width = v.iter().map(|s| s.len().min(max)).max().unwrap_or(1).max(1);
    let mut data = Vec::with_capacity(width * v.len());
    for s in v {
        let mut b: Vec<u8> = s.bytes().take(width).collect();
        b.resize(width, b' ');
        data.extend(b);
    }
    Value::Chars(data, vec![width as u8, v.len() as u8])
}

fn ascii(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii() { c } else { '?' })
        .collect()
}

struct Params {
    bytes: Vec<u8>,
    /// Where the last item's offset-to-next word is: the spec ends the section with an offset of 0.
    last_offset: usize,
}

impl Params {
    fn group(&mut self, id: u8, name: &str) {
        self.bytes.push(name.len() as u8);
        self.bytes.push((-(id as i8)) as u8);
        self.bytes.extend(name.as_bytes());
        // Offset to the next item: this word (2) and the empty description's length byte (1).
        self.last_offset = self.bytes.len();
        self.bytes.extend(3u16.to_le_bytes());
        self.bytes.push(0);
    }

    fn param(&mut self, group: u8, name: &str, value: Value) {
        let (kind, dims, data): (i8, Vec<u8>, Vec<u8>) = match value {
            Value::Int(v, d) => (2, d, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            Value::Float(v, d) => (4, d, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            Value::Chars(v, d) => (-1, d, v),
        };
        let name = name.to_ascii_uppercase();
        self.bytes.push(name.len() as u8);
        self.bytes.push(group);
        self.bytes.extend(name.as_bytes());
        // Offset: itself (2), type (1), dimension count (1), dimensions, data, description length (1).
        let offset = 2 + 1 + 1 + dims.len() + data.len() + 1;
        self.last_offset = self.bytes.len();
        self.bytes.extend((offset as u16).to_le_bytes());
        self.bytes.push(kind as u8);
        self.bytes.push(dims.len() as u8);
        self.bytes.extend(dims);
        self.bytes.extend(data);
        self.bytes.push(0);
    }
}

/// Frames of a trial (the longest track).
fn frame_count(t: &C3dTrial) -> usize {
    t.points.iter().map(|p| p.samples.len()).max().unwrap_or(0)
}

fn parameters(t: &C3dTrial, data_start: u16) -> Params {
    let mut p = Params {
        bytes: vec![1, 0x50, 0, INTEL],
        last_offset: 0,
    };
    let frames = frame_count(t);
    let labels: Vec<String> = t.points.iter().map(|p| ascii(&p.label)).collect();
    let descriptions: Vec<String> = t.points.iter().map(|p| ascii(&p.description)).collect();
    let angles: Vec<String> = t
        .points
        .iter()
        .filter(|p| p.angle)
        .map(|p| ascii(&p.label))
        .collect();
    let (point, analog, trial, event, subjects, processing) = (1, 2, 3, 4, 5, 6);
    for (id, name) in [
        (point, "POINT"),
        (analog, "ANALOG"),
        (trial, "TRIAL"),
        (event, "EVENT"),
        (subjects, "SUBJECTS"),
        (processing, "PROCESSING"),
    ] {
        p.group(id, name);
    }
    p.param(point, "USED", int(t.points.len() as i16));
    p.param(point, "FRAMES", int(frames.min(i16::MAX as usize) as i16));
    p.param(point, "SCALE", float(-1.0));
    p.param(point, "RATE", float(t.rate_hz as f32));
    p.param(point, "DATA_START", int(data_start as i16));
    p.param(point, "UNITS", chars("mm"));
    p.param(point, "LABELS", strings(&labels, 32));
    p.param(point, "DESCRIPTIONS", strings(&descriptions, 64));
    if !angles.is_empty() {
        p.param(point, "ANGLES", strings(&angles, 32));
        p.param(point, "ANGLE_UNITS", chars("deg"));
    }
    p.param(analog, "USED", int(0));
    p.param(analog, "RATE", float(t.rate_hz as f32));
    let first = (t.first_frame + 1) as u32;
    let last = first + frames.saturating_sub(1) as u32;
    let field = |f: u32| Value::Int(vec![(f & 0xffff) as u16 as i16, (f >> 16) as i16], vec![2]);
    p.param(trial, "ACTUAL_START_FIELD", field(first));
    p.param(trial, "ACTUAL_END_FIELD", field(last));
    event_params(&mut p, event, t);
    p.param(subjects, "USED", int(1));
    p.param(subjects, "NAMES", strings(&[ascii(&t.subject)], 32));
    p.param(processing, "Height", float(t.height_mm as f32));
    let end = p.last_offset;
    p.bytes[end..end + 2].copy_from_slice(&0u16.to_le_bytes());
    p
}

fn event_params(p: &mut Params, group: u8, t: &C3dTrial) {
    let n = t.events.len();
    let contexts: Vec<String> = t
        .events
        .iter()
        .map(|e| match e.side {
            Side::Left => "Left".to_string(),
            Side::Right => "Right".to_string(),
        })
        .collect();
    let labels: Vec<String> = t
        .events
        .iter()
        .map(|e| match e.kind {
            GaitEventKind::HeelStrike => "Foot Strike".to_string(),
            GaitEventKind::ToeOff => "Foot Off".to_string(),
        })
        .collect();
    let descriptions: Vec<String> = t
        .events
        .iter()
        .map(|e| match e.kind {
            GaitEventKind::HeelStrike => "The instant the heel strikes the ground".to_string(),
            GaitEventKind::ToeOff => "The instant the toe leaves the ground".to_string(),
        })
        .collect();
    let times: Vec<f32> = t
        .events
        .iter()
        .flat_map(|e| {
            let minutes = (e.time_s / 60.0).floor();
            [minutes as f32, (e.time_s - 60.0 * minutes) as f32]
        })
        .collect();
    p.param(group, "USED", int(n as i16));
    if n == 0 {
        return;
    }
    p.param(group, "CONTEXTS", strings(&contexts, 16));
    p.param(group, "LABELS", strings(&labels, 32));
    p.param(group, "DESCRIPTIONS", strings(&descriptions, 64));
    p.param(group, "TIMES", Value::Float(times, vec![2, n as u8]));
    p.param(group, "SUBJECTS", strings(&vec![ascii(&t.subject); n], 32));
    // Plug-in Gait's icons: 1 foot strike, 2 foot off; generic flag 0 (a subject's own event).
    let icons: Vec<i16> = t
        .events
        .iter()
        .map(|e| match e.kind {
            GaitEventKind::HeelStrike => 1,
            GaitEventKind::ToeOff => 2,
        })
        .collect();
    p.param(group, "ICON_IDS", Value::Int(icons, vec![n as u8]));
    p.param(
        group,
        "GENERIC_FLAGS",
        Value::Int(vec![0; n], vec![n as u8]),
    );
}

fn header(t: &C3dTrial, data_start: u16) -> [u8; BLOCK] {
    let mut h = [0u8; BLOCK];
    let frames = frame_count(t);
    let first = (t.first_frame + 1).min(u16::MAX as usize) as u16;
    let last = (t.first_frame + frames.max(1)).min(u16::MAX as usize) as u16;
    h[0] = 2;
    h[1] = 0x50;
    let mut put16 =
        |word: usize, v: u16| h[2 * word..2 * word + 2].copy_from_slice(&v.to_le_bytes());
    put16(1, t.points.len() as u16);
    put16(2, 0);
    put16(3, first);
    put16(4, last);
    put16(5, MAX_GAP);
    put16(8, data_start);
    put16(9, 0);
    h[12..16].copy_from_slice(&(-1.0f32).to_le_bytes());
    h[20..24].copy_from_slice(&(t.rate_hz as f32).to_le_bytes());
    h
}

/// Writes `trial` as a C3D file.
///
/// # Errors
/// The writer's; [`io::ErrorKind::InvalidInput`] for more than 255 points or events, or tracks of different
/// lengths.
pub fn write<W: Write>(w: &mut W, trial: &C3dTrial) -> io::Result<()> {
    let frames = frame_count(trial);
    if trial.points.len() > 255 || trial.events.len() > 255 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "a C3D file written here holds at most 255 points and 255 events",
        ));
    }
    if trial.points.iter().any(|p| p.samples.len() != frames) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "every C3D point track must have one sample per frame",
        ));
    }
    // The parameter section's size does not depend on DATA_START's value, so size it once, then write.
    let size = parameters(trial, 0).bytes.len();
    let blocks = size.div_ceil(BLOCK);
    let data_start = (2 + blocks) as u16;
    let mut params = parameters(trial, data_start).bytes;
    params[2] = blocks as u8;
    params.resize(blocks * BLOCK, 0);
    w.write_all(&header(trial, data_start))?;
    w.write_all(&params)?;
    let mut data = Vec::with_capacity(frames * trial.points.len() * 16);
    for f in 0..frames {
        for p in &trial.points {
            let (xyz, residual) = match p.samples[f] {
                Some(v) => (v, 0.0f32),
                None => ([0.0; 3], -1.0),
            };
            for v in xyz.iter().chain(std::iter::once(&residual)) {
                data.extend(v.to_le_bytes());
            }
        }
    }
    let padded = data.len().div_ceil(BLOCK) * BLOCK;
    data.resize(padded, 0);
    w.write_all(&data)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial() -> C3dTrial {
        C3dTrial {
            rate_hz: 25.0,
            first_frame: 4,
            points: vec![
                PointTrack {
                    label: "LHJC".into(),
                    description: "left hip".into(),
                    angle: false,
                    samples: vec![Some([1.0, 0.0, 900.0]), None, Some([3.0, 0.0, 901.0])],
                },
                PointTrack {
                    label: "LKneeAngles".into(),
                    description: "left knee".into(),
                    angle: true,
                    samples: vec![Some([10.0, 0.0, 0.0]); 3],
                },
            ],
            events: vec![C3dEvent {
                side: Side::Left,
                kind: GaitEventKind::HeelStrike,
                time_s: 0.2,
            }],
            subject: "walker".into(),
            height_mm: 1750.0,
        }
    }

    #[test]
    fn lays_out_header_parameters_and_data_in_blocks() {
        let mut out = Vec::new();
        write(&mut out, &trial()).unwrap();
        assert_eq!(out.len() % BLOCK, 0);
        assert_eq!((out[0], out[1]), (2, 0x50));
        assert_eq!(u16::from_le_bytes([out[2], out[3]]), 2, "points");
        assert_eq!(
            u16::from_le_bytes([out[6], out[7]]),
            5,
            "first frame, 1-based"
        );
        assert_eq!(u16::from_le_bytes([out[8], out[9]]), 7, "last frame");
        let data_start = u16::from_le_bytes([out[16], out[17]]) as usize;
        let p = &out[BLOCK..];
        assert_eq!((p[1], p[3]), (0x50, INTEL));
        assert_eq!(data_start, 2 + p[2] as usize);
        let data = &out[(data_start - 1) * BLOCK..];
        let f = |i: usize| f32::from_le_bytes(data[4 * i..4 * i + 4].try_into().unwrap());
        assert_eq!([f(0), f(1), f(2), f(3)], [1.0, 0.0, 900.0, 0.0]);
        // Frame 2, point 1 is missing: residual -1.
        assert_eq!(f(8 + 3), -1.0);
        let text = String::from_utf8_lossy(p);
        for needle in [
            "POINT",
            "LKneeAngles",
            "ANGLES",
            "Foot Strike",
            "Left",
            "HEIGHT",
        ] {
            assert!(text.contains(needle), "{needle}");
        }
    }

    #[test]
    fn refuses_ragged_tracks() {
        let mut t = trial();
        t.points[1].samples.pop();
        assert!(write(&mut Vec::new(), &t).is_err());
    }
}
