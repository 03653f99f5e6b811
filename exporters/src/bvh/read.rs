//! The BVH reader: a small tolerant parser (see the [module docs](super) for why not
//! `bvh_anim`), then conversion to [`Skeleton`] and [`Motion`].

use std::io::Read;

use glam::{DQuat, Quat, Vec3};

use super::{BvhError, BvhOptions};
use crate::{Joint, Motion, Skeleton};

/// The channels of every joint of a BVH file, in joint order (the order of the skeleton [`read_with`]
/// gives), as the file declares them: what [`super::write_with_channels`] needs to write a motion back in the
/// file's own layout.
///
/// # Errors
/// As [`read_with`].
pub fn read_layout(mut r: impl Read) -> Result<Vec<Vec<Channel>>, BvhError> {
    let mut bytes = Vec::new();
    r.read_to_end(&mut bytes)?;
    let parsed = parse(&String::from_utf8_lossy(&bytes))?;
    Ok(parsed
        .joints
        .into_iter()
        .map(|j| j.channels.unwrap_or_default())
        .collect())
}

/// Reads a BVH file in centimetres (the common case); see [`read_with`].
///
/// # Errors
/// As [`read_with`].
pub fn read(r: impl Read) -> Result<(Skeleton, Motion), BvhError> {
    read_with(r, &BvhOptions::default())
}

/// Reads a BVH file whose lengths are in `options.units`.
///
/// Any channel order is accepted (e.g. CMU's `Zrotation Yrotation Xrotation`): each joint's
/// rotation is the product of its rotation channels in file order. The result has identity
/// rest rotations (BVH has none), joint offsets in metres, `End Site` offsets as
/// [`Joint::tip_m`], frame indices `0..frames` and `fps = 1 / Frame Time`. The root's position
/// channels are absolute, so the motion's root translation is `position − OFFSET`. Position
/// channels on other joints (Blender writes them) must be constant over the frames; their
/// value then replaces the joint's offset.
///
/// Never panics on malformed input.
///
/// # Errors
/// [`BvhError::Parse`] with a line number for malformed text, [`BvhError::Unsupported`] for
/// several roots or animated non-root positions, [`BvhError::Skeleton`] for duplicate names,
/// [`BvhError::Io`] when reading fails.
pub fn read_with(mut r: impl Read, options: &BvhOptions) -> Result<(Skeleton, Motion), BvhError> {
    let mut bytes = Vec::new();
    r.read_to_end(&mut bytes)?;
    let text = String::from_utf8_lossy(&bytes);
    let parsed = parse(&text)?;
    convert(parsed, options.units.per_metre())
}

/// One BVH channel, by axis (0 = X, 1 = Y, 2 = Z).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// `Xposition`, `Yposition` or `Zposition`.
    Position(usize),
    /// `Xrotation`, `Yrotation` or `Zrotation`.
    Rotation(usize),
}

impl Channel {
    /// The channel's name in a BVH file (`Zrotation` ...).
    pub fn name(self) -> &'static str {
        match self {
            Channel::Position(0) => "Xposition",
            Channel::Position(1) => "Yposition",
            Channel::Position(_) => "Zposition",
            Channel::Rotation(0) => "Xrotation",
            Channel::Rotation(1) => "Yrotation",
            Channel::Rotation(_) => "Zrotation",
        }
    }

    fn parse(token: &str) -> Option<Channel> {
        let lower = token.to_ascii_lowercase();
        let axis = match lower.as_bytes().first()? {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
        match &lower[1..] {
            "position" => Some(Channel::Position(axis)),
            "rotation" => Some(Channel::Rotation(axis)),
            _ => None,
        }
    }
}

struct RawJoint {
    name: String,
    parent: Option<usize>,
    line: usize,
    offset: Option<[f64; 3]>,
    channels: Option<Vec<Channel>>,
    end_site: Option<[f64; 3]>,
}

struct Parsed {
    joints: Vec<RawJoint>,
    frame_time: f64,
    frames: usize,
    /// frames × channels, in file order.
    values: Vec<f64>,
}

struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let items = text
            .lines()
            .enumerate()
            .flat_map(|(n, line)| line.split_whitespace().map(move |t| (n + 1, t)))
            .collect();
        Tokens { items, pos: 0 }
    }

    fn peek(&self) -> Option<(usize, &'a str)> {
        self.items.get(self.pos).copied()
    }

    fn next(&mut self) -> Option<(usize, &'a str)> {
        let t = self.peek();
        self.pos += usize::from(t.is_some());
        t
    }

    fn last_line(&self) -> usize {
        self.items.last().map_or(1, |t| t.0)
    }

    fn expect(&mut self, what: &str) -> Result<(usize, &'a str), BvhError> {
        self.next().ok_or_else(|| BvhError::Parse {
            line: self.last_line(),
            message: format!("unexpected end of file, expected {what}"),
        })
    }

    fn keyword(&mut self, keyword: &str) -> Result<usize, BvhError> {
        let (line, t) = self.expect(&format!("`{keyword}`"))?;
        if t.eq_ignore_ascii_case(keyword) {
            Ok(line)
        } else {
            Err(parse_error(
                line,
                format!("expected `{keyword}`, found `{t}`"),
            ))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let (line, t) = self.expect(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(parse_error(line, format!("expected {what}, found `{t}`"))),
        }
    }

    fn vector(&mut self, what: &str) -> Result<[f64; 3], BvhError> {
        Ok([
            self.number(&format!("the x of {what}"))?,
            self.number(&format!("the y of {what}"))?,
            self.number(&format!("the z of {what}"))?,
        ])
    }
}

fn parse_error(line: usize, message: String) -> BvhError {
    BvhError::Parse { line, message }
}

fn parse(text: &str) -> Result<Parsed, BvhError> {
    let mut t = Tokens::new(text);
    t.keyword("HIERARCHY")?;
    t.keyword("ROOT")?;
    let (line, name) = t.expect("the root joint's name")?;
    t.keyword("{")?;
    let mut joints = vec![RawJoint {
        name: name.to_string(),
        parent: None,
        line,
        offset: None,
        channels: None,
        end_site: None,
    }];
    let mut open = vec![0usize];
    while let Some(&current) = open.last() {
        let name = joints[current].name.clone();
        let (line, token) = t.expect(&format!("`}}` closing joint `{name}`"))?;
        match token {
            "}" => {
                if joints[current].offset.is_none() {
                    return Err(parse_error(line, format!("joint `{name}` has no OFFSET")));
                }
                open.pop();
            }
            _ if token.eq_ignore_ascii_case("OFFSET") => {
                if joints[current].offset.is_some() {
                    return Err(parse_error(line, format!("joint `{name}` has a second OFFSET")));
                }
                joints[current].offset = Some(t.vector(&format!("the OFFSET of `{name}`"))?);
            }
            _ if token.eq_ignore_ascii_case("CHANNELS") => {
                if joints[current].channels.is_some() {
                    return Err(parse_error(line, format!("joint `{name}` has a second CHANNELS line")));
                }
                let (line, count) = t.expect("the number of channels")?;
                let count: usize = match count.parse() {
                    Ok(c) if c <= 6 => c,
                    _ => {
                        return Err(parse_error(
                            line,
                            format!("expected a channel count from 0 to 6, found `{count}`"),
                        ))
                    }
                };
                let mut channels = Vec::with_capacity(count);
                for k in 0..count {
                    let (line, c) = t.expect(&format!("channel {} of {count} of `{name}`", k + 1))?;
                    let channel = Channel::parse(c).ok_or_else(|| {
                        parse_error(
                            line,
                            format!("`{c}` is not a channel (Xposition … Zrotation); joint `{name}` declares {count} channels"),
                        )
                    })?;
                    if channels.contains(&channel) {
                        return Err(parse_error(line, format!("joint `{name}` repeats channel `{c}`")));
                    }
                    channels.push(channel);
                }
                joints[current].channels = Some(channels);
            }
            _ if token.eq_ignore_ascii_case("JOINT") => {
                let (line, child) = t.expect("a joint name after JOINT")?;
                t.keyword("{")?;
                joints.push(RawJoint {
                    name: child.to_string(),
                    parent: Some(current),
                    line,
                    offset: None,
                    channels: None,
                    end_site: None,
                });
                open.push(joints.len() - 1);
            }
            _ if token.eq_ignore_ascii_case("End") => {
                t.keyword("Site")?;
                t.keyword("{")?;
                t.keyword("OFFSET")?;
                let offset = t.vector(&format!("the End Site of `{name}`"))?;
                t.keyword("}")?;
                if joints[current].end_site.replace(offset).is_some() {
                    return Err(parse_error(line, format!("joint `{name}` has a second End Site")));
                }
            }
            _ => {
                return Err(parse_error(
                    line,
                    format!("unexpected `{token}` in joint `{name}`; expected OFFSET, CHANNELS, JOINT, End Site or `}}`"),
                ))
            }
        }
    }

    match t.peek() {
        Some((_, tok)) if tok.eq_ignore_ascii_case("ROOT") => {
            return Err(BvhError::Unsupported(
                "the file has more than one ROOT; only single-root hierarchies are supported"
                    .into(),
            ))
        }
        _ => {}
    }
    t.keyword("MOTION")?;
    let (line, tok) = t.expect("`Frames:`")?;
    if !(tok.eq_ignore_ascii_case("Frames:")
        || tok.eq_ignore_ascii_case("Frames") && t.keyword(":").is_ok())
    {
        return Err(parse_error(
            line,
            format!("expected `Frames:`, found `{tok}`"),
        ));
    }
    let (line, count) = t.expect("the number of frames")?;
    let frames: usize = count.parse().map_err(|_| {
        parse_error(
            line,
            format!("expected the number of frames, found `{count}`"),
        )
    })?;
    let line = t.keyword("Frame")?;
    let (_, tok) = t.expect("`Time:`")?;
    if !(tok.eq_ignore_ascii_case("Time:")
        || tok.eq_ignore_ascii_case("Time") && t.keyword(":").is_ok())
    {
        return Err(parse_error(
            line,
            format!("expected `Frame Time:`, found `Frame {tok}`"),
        ));
    }
    let frame_time = t.number("the frame time in seconds")?;
    if frame_time <= 0.0 {
        return Err(parse_error(
            line,
            format!("Frame Time must be positive, got {frame_time}"),
        ));
    }

    let per_frame: usize = joints
        .iter()
        .map(|j| j.channels.as_ref().map_or(0, Vec::len))
        .sum();
    let expected = frames.checked_mul(per_frame).ok_or_else(|| {
        parse_error(
            line,
            format!("{frames} frames × {per_frame} channels is too many values"),
        )
    })?;
    let mut values = Vec::with_capacity(expected.min(t.items.len() - t.pos));
    while let Some((line, tok)) = t.next() {
        match tok.parse::<f64>() {
            Ok(v) if v.is_finite() => values.push(v),
            _ => {
                return Err(parse_error(
                    line,
                    format!("expected a motion value, found `{tok}`"),
                ))
            }
        }
    }
    if values.len() != expected {
        return Err(parse_error(
            t.last_line(),
            format!(
                "the MOTION section has {} values, expected {expected} ({frames} frames × {per_frame} channels)",
                values.len()
            ),
        ));
    }
    Ok(Parsed {
        joints,
        frame_time,
        frames,
        values,
    })
}

fn convert(parsed: Parsed, per_metre: f64) -> Result<(Skeleton, Motion), BvhError> {
    let Parsed {
        joints: raw,
        frame_time,
        frames,
        values,
    } = parsed;
    let per_frame = values.len().checked_div(frames).unwrap_or(0);
    let metres = |v: [f64; 3]| {
        Vec3::new(
            (v[0] / per_metre) as f32,
            (v[1] / per_metre) as f32,
            (v[2] / per_metre) as f32,
        )
    };

    // Column of each joint's first channel in a frame.
    let mut first_column = Vec::with_capacity(raw.len());
    let mut column = 0;
    for j in &raw {
        first_column.push(column);
        column += j.channels.as_ref().map_or(0, Vec::len);
    }
    let value = |f: usize, c: usize| values[f * per_frame + c];

    let mut joints = Vec::with_capacity(raw.len());
    for (i, j) in raw.iter().enumerate() {
        let mut offset = j.offset.unwrap_or_default();
        if i > 0 {
            for (k, ch) in j.channels.iter().flatten().enumerate() {
                let Channel::Position(axis) = *ch else {
                    continue;
                };
                let c = first_column[i] + k;
                if frames == 0 {
                    continue;
                }
                let first = value(0, c);
                let tolerance = 1e-4 * first.abs().max(1.0);
                if (1..frames).any(|f| (value(f, c) - first).abs() > tolerance) {
                    return Err(BvhError::Unsupported(format!(
                        "joint `{}` (line {}) has an animated position channel; only the root may translate",
                        j.name, j.line
                    )));
                }
                offset[axis] = first;
            }
        }
        let mut joint = Joint::new(j.name.clone(), j.parent, metres(offset));
        joint.tip_m = j.end_site.map(metres);
        joints.push(joint);
    }
    let skeleton = Skeleton::new(joints)?;

    let root_offset = raw[0].offset.unwrap_or_default();
    let mut motion = Motion {
        fps: 1.0 / frame_time,
        frame_indices: (0..frames as u32).collect(),
        ..Motion::default()
    };
    motion.root_translation_m.reserve(frames);
    motion.rotations.reserve(frames * raw.len());
    for f in 0..frames {
        let mut translation = [0.0; 3];
        for (i, j) in raw.iter().enumerate() {
            let mut q = DQuat::IDENTITY;
            for (k, ch) in j.channels.iter().flatten().enumerate() {
                let v = value(f, first_column[i] + k);
                match *ch {
                    Channel::Rotation(axis) => {
                        let angle = v.to_radians();
                        q *= match axis {
                            0 => DQuat::from_rotation_x(angle),
                            1 => DQuat::from_rotation_y(angle),
                            _ => DQuat::from_rotation_z(angle),
                        };
                    }
                    Channel::Position(axis) if i == 0 => translation[axis] = v - root_offset[axis],
                    Channel::Position(_) => {}
                }
            }
            let q = q.normalize();
            motion
                .rotations
                .push(Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize());
        }
        motion.root_translation_m.push(metres(translation));
    }
    motion.validate(skeleton.len())?;
    Ok((skeleton, motion))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::BvhUnits;

    /// docs/formats.md 1.3's hand-written walk: hips −30° X, knee +45° X, cm.
    const WALK: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 100 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT LeftUpLeg
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT LeftLeg
    {
      OFFSET 0 -45 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 -45 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
0 100 0 0 0 0 0 0 0 0 0 0
5 100 0 0 -30 0 0 0 0 0 45 0
";

    #[test]
    fn reads_walk() {
        let (s, m) = read(WALK.as_bytes()).unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s.joints()[2].tip_m, Some(Vec3::new(0.0, -0.45, 0.0)));
        assert!((m.fps - 25.0).abs() < 1e-9);
        assert_eq!(m.frame_indices, vec![0, 1]);
        assert_eq!(m.root_translation_m[1], Vec3::new(0.05, 0.0, 0.0));
        let p = s.world_positions(&m, 1);
        // Hip −30° about X swings the hanging leg forwards (+Z); the knee then adds +45°.
        let (s30, c30) = (30f32.to_radians().sin(), 30f32.to_radians().cos());
        let knee = Vec3::new(0.15, 1.0 - 0.45 * c30, 0.45 * s30);
        assert!((p[2] - knee).length() < 1e-6, "{:?}", p[2]);
        let (s15, c15) = (15f32.to_radians().sin(), 15f32.to_radians().cos());
        let ankle = knee + Vec3::new(0.0, -0.45 * c15, -0.45 * s15);
        let ankle_world =
            s.world_transforms(&m, 1)[2].transform_point3(s.joints()[2].tip_m.unwrap());
        assert!((ankle_world - ankle).length() < 1e-6, "{ankle_world:?}");
        let (_, metres) = read_with(
            WALK.as_bytes(),
            &BvhOptions {
                units: BvhUnits::Metres,
            },
        )
        .unwrap();
        assert_eq!(metres.root_translation_m[1], Vec3::new(5.0, 0.0, 0.0));
    }

    #[test]
    fn channel_order_is_respected() {
        // ZYX on the thigh: R = Rz(90) · Ry(90). The knee offset (0,-45,0) → Ry does nothing to it,
        // then Rz(90) turns −Y into +X.
        let text = WALK.replace(
            "5 100 0 0 -30 0 0 0 0 0 45 0",
            "0 100 0 0 0 0 90 90 0 0 0 0",
        );
        let (s, m) = read(text.as_bytes()).unwrap();
        let p = s.world_positions(&m, 1);
        assert!(
            (p[2] - Vec3::new(0.1 + 0.45, 1.0, 0.0)).length() < 1e-6,
            "{:?}",
            p[2]
        );
    }

    #[test]
    fn malformed_input_gives_errors_not_panics() {
        let cases: &[(&str, &str)] = &[
            ("", "end of file"),
            ("HIERARCHY\nROOT Hips\n}\n", "expected `{`"),
            ("HIERARCHY\nJOINT x {", "expected `ROOT`"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0\n}", "found `}`"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation\n}", "not a channel"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 9", "0 to 6"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nJOINT a\n{\nOFFSET 0 1 0\n}\n", "closing joint `Hips`"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 nan\n}", "OFFSET"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1\n", "has 1 values, expected 2"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 0\n", "positive"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\nabc\n", "line 10"),
            ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n}\nROOT B\n{\nOFFSET 0 0 0\n}\n", "more than one ROOT"),
            ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nJOINT a\n{\nOFFSET 0 0 0\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "unique"),
            ("}}}}{{{{", "expected `HIERARCHY`"),
            ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nEnd Site\n{\nOFFSET 1 1 1\n}\nEnd Site\n{\nOFFSET 1 1 1\n}\n}", "second End Site"),
        ];
        for (text, needle) in cases {
            // The message with its causes, as the command line prints them.
            let e = read(text.as_bytes()).unwrap_err();
            let mut err = e.to_string();
            let mut cause = std::error::Error::source(&e);
            while let Some(c) = cause {
                err.push_str(&format!(": {c}"));
                cause = c.source();
            }
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }

    #[test]
    fn animated_child_positions_are_rejected_constant_ones_accepted() {
        let text = WALK
            .replace(
                "CHANNELS 3 Zrotation Yrotation Xrotation",
                "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation",
            )
            .replace(
                "0 100 0 0 0 0 0 0 0 0 0 0",
                "0 100 0 0 0 0 12 0 0 0 0 0 0 0 0",
            )
            .replace(
                "5 100 0 0 -30 0 0 0 0 0 45 0",
                "5 100 0 0 -30 0 12 0 0 0 0 0 0 45 0",
            );
        let (s, _) = read(text.as_bytes()).unwrap();
        assert_eq!(s.joints()[1].offset_m, Vec3::new(0.12, 0.0, 0.0));
        let moving = text.replace("5 100 0 0 -30 0 12 0", "5 100 0 0 -30 0 13 0");
        assert!(matches!(
            read(moving.as_bytes()),
            Err(BvhError::Unsupported(_))
        ));
    }
}
