//! Which bone of a target rig plays which joint of ours: presets for common rigs, auto-detection from names
//! and hierarchy, and user map files.
//!
//! Keys are always OUR joint names ([`JOINTS`]); values are the target rig's bone names. A map file is TOML:
//!
//! ```toml
//! # optional: start from a preset, then override
//! preset = "mixamo"
//! [bones]
//! thigh_l = "LeftUpLeg"
//! shin_l = "LeftLeg"
//! ```
//!
//! Name matching normalises both the table's names and the rig's: namespaces (`rig:`, `Armature|`) and
//! prefixes (`mixamorig:`, `mixamorig1_`, `DEF-`, `ORG-`, `MCH-`, `Bip01 `, `m_avg_`, `f_avg_`) are removed, the
//! name is split at separators and camel-case boundaries, side tokens (`L`, `R`, `Left`, `Right`, `.L`, `_l`,
//! `L_`, ...) are taken out as the side, and the rest is compared case-insensitively without separators. So
//! `mixamorig1:LeftUpLeg`, `LeftUpLeg` and `Left_Up_Leg` are all `(left, "upleg")`, and `DEF-thigh.L`,
//! `thigh_l` and `L_Thigh` are all `(left, "thigh")`.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::exporters::Skeleton;

/// Our joint names, in the order of the rig's skeleton ([`crate::rig::joints`]).
pub const JOINTS: [&str; 21] = [
    "pelvis",
    "spine",
    "chest",
    "neck",
    "head",
    "shoulder_l",
    "upper_arm_l",
    "forearm_l",
    "hand_l",
    "shoulder_r",
    "upper_arm_r",
    "forearm_r",
    "hand_r",
    "thigh_l",
    "shin_l",
    "foot_l",
    "toe_l",
    "thigh_r",
    "shin_r",
    "foot_r",
    "toe_r",
];

/// Joints every map must cover: the root and both legs down to the foot.
pub const REQUIRED: [&str; 7] = [
    "pelvis", "thigh_l", "shin_l", "foot_l", "thigh_r", "shin_r", "foot_r",
];

/// A bone-name preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Preset {
    /// Mixamo (`mixamorig:Hips`, `LeftUpLeg`, `LeftLeg`, `LeftFoot`, `LeftToeBase`).
    Mixamo,
    /// Blender Rigify: the human metarig (`spine`, `thigh.L`, `shin.L`) or its `DEF-` deform bones.
    Rigify,
    /// Unreal Engine 5 mannequin (`pelvis`, `thigh_l`, `calf_l`, `foot_l`, `ball_l`); UE4 works too.
    Ue5,
    /// SMPL's 24 joints (`Pelvis`, `L_Hip`, `L_Knee`, `L_Ankle`, `L_Foot`; also `m_avg_*` and lower case).
    Smpl,
    /// CMU motion-capture BVH (cgspeed conversion: `Hips`, `LHipJoint`, `LeftUpLeg`, `LowerBack`).
    Cmu,
    /// Try every preset on normalised names, keep the best, then find missing legs from the hierarchy.
    Auto,
}

impl Preset {
    /// The concrete presets, in the order auto-detection tries them.
    pub const CONCRETE: [Preset; 5] = [
        Preset::Mixamo,
        Preset::Rigify,
        Preset::Ue5,
        Preset::Smpl,
        Preset::Cmu,
    ];

    /// Lower-case name as used on the command line and in map files.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Mixamo => "mixamo",
            Preset::Rigify => "rigify",
            Preset::Ue5 => "ue5",
            Preset::Smpl => "smpl",
            Preset::Cmu => "cmu",
            Preset::Auto => "auto",
        }
    }

    fn parse(text: &str) -> Option<Preset> {
        [Preset::Auto]
            .into_iter()
            .chain(Preset::CONCRETE)
            .find(|p| p.name().eq_ignore_ascii_case(text.trim()))
    }

    /// Candidate target names for our joint `ours`, best first. `{Side}` is `Left`/`Right`, `{S}` `L`/`R`,
    /// `{s}` `l`/`r`.
    fn candidates(self, ours: &str) -> Vec<String> {
        let (base, side) = match ours.rsplit_once('_') {
            Some((b, "l")) => (b, Some(Side::Left)),
            Some((b, "r")) => (b, Some(Side::Right)),
            _ => (ours, None),
        };
        let patterns: &[&str] = match (self, base) {
            (Preset::Mixamo, "pelvis") => &["mixamorig:Hips"],
            (Preset::Mixamo, "spine") => &["mixamorig:Spine"],
            (Preset::Mixamo, "chest") => &["mixamorig:Spine2", "mixamorig:Spine1"],
            (Preset::Mixamo, "neck") => &["mixamorig:Neck"],
            (Preset::Mixamo, "head") => &["mixamorig:Head"],
            (Preset::Mixamo, "shoulder") => &["mixamorig:{Side}Shoulder"],
            (Preset::Mixamo, "upper_arm") => &["mixamorig:{Side}Arm"],
            (Preset::Mixamo, "forearm") => &["mixamorig:{Side}ForeArm"],
            (Preset::Mixamo, "hand") => &["mixamorig:{Side}Hand"],
            (Preset::Mixamo, "thigh") => &["mixamorig:{Side}UpLeg"],
            (Preset::Mixamo, "shin") => &["mixamorig:{Side}Leg"],
            (Preset::Mixamo, "foot") => &["mixamorig:{Side}Foot"],
            (Preset::Mixamo, "toe") => &["mixamorig:{Side}ToeBase"],
            (Preset::Rigify, "pelvis") => &["spine", "DEF-spine"],
            (Preset::Rigify, "spine") => &["spine.001", "DEF-spine.001"],
            (Preset::Rigify, "chest") => &["spine.003", "DEF-spine.003"],
            (Preset::Rigify, "neck") => &["spine.004", "DEF-spine.004"],
            (Preset::Rigify, "head") => &["spine.006", "DEF-spine.006"],
            (Preset::Rigify, "shoulder") => &["shoulder.{S}", "DEF-shoulder.{S}"],
            (Preset::Rigify, "upper_arm") => &["upper_arm.{S}", "DEF-upper_arm.{S}"],
            (Preset::Rigify, "forearm") => &["forearm.{S}", "DEF-forearm.{S}"],
            (Preset::Rigify, "hand") => &["hand.{S}", "DEF-hand.{S}"],
            (Preset::Rigify, "thigh") => &["thigh.{S}", "DEF-thigh.{S}"],
            (Preset::Rigify, "shin") => &["shin.{S}", "DEF-shin.{S}"],
            (Preset::Rigify, "foot") => &["foot.{S}", "DEF-foot.{S}"],
            (Preset::Rigify, "toe") => &["toe.{S}", "DEF-toe.{S}"],
            (Preset::Ue5, "pelvis") => &["pelvis"],
            (Preset::Ue5, "spine") => &["spine_01"],
            (Preset::Ue5, "chest") => &["spine_04", "spine_03"],
            (Preset::Ue5, "neck") => &["neck_01"],
            (Preset::Ue5, "head") => &["head"],
            (Preset::Ue5, "shoulder") => &["clavicle_{s}"],
            (Preset::Ue5, "upper_arm") => &["upperarm_{s}"],
            (Preset::Ue5, "forearm") => &["lowerarm_{s}"],
            (Preset::Ue5, "hand") => &["hand_{s}"],
            (Preset::Ue5, "thigh") => &["thigh_{s}"],
            (Preset::Ue5, "shin") => &["calf_{s}"],
            (Preset::Ue5, "foot") => &["foot_{s}"],
            (Preset::Ue5, "toe") => &["ball_{s}"],
            (Preset::Smpl, "pelvis") => &["Pelvis"],
            (Preset::Smpl, "spine") => &["Spine1"],
            (Preset::Smpl, "chest") => &["Spine3"],
            (Preset::Smpl, "neck") => &["Neck"],
            (Preset::Smpl, "head") => &["Head"],
            (Preset::Smpl, "shoulder") => &["{S}_Collar"],
            (Preset::Smpl, "upper_arm") => &["{S}_Shoulder"],
            (Preset::Smpl, "forearm") => &["{S}_Elbow"],
            (Preset::Smpl, "hand") => &["{S}_Wrist"],
            (Preset::Smpl, "thigh") => &["{S}_Hip"],
            (Preset::Smpl, "shin") => &["{S}_Knee"],
            (Preset::Smpl, "foot") => &["{S}_Ankle"],
            (Preset::Smpl, "toe") => &["{S}_Foot"],
            (Preset::Cmu, "pelvis") => &["Hips"],
            (Preset::Cmu, "spine") => &["LowerBack"],
            (Preset::Cmu, "chest") => &["Spine1"],
            (Preset::Cmu, "neck") => &["Neck"],
            (Preset::Cmu, "head") => &["Head"],
            (Preset::Cmu, "shoulder") => &["{Side}Shoulder"],
            (Preset::Cmu, "upper_arm") => &["{Side}Arm"],
            (Preset::Cmu, "forearm") => &["{Side}ForeArm"],
            (Preset::Cmu, "hand") => &["{Side}Hand"],
            (Preset::Cmu, "thigh") => &["{Side}UpLeg"],
            (Preset::Cmu, "shin") => &["{Side}Leg"],
            (Preset::Cmu, "foot") => &["{Side}Foot"],
            (Preset::Cmu, "toe") => &["{Side}ToeBase"],
            _ => &[],
        };
        patterns
            .iter()
            .map(|p| match side {
                Some(s) => {
                    let (long, upper, lower) = match s {
                        Side::Left => ("Left", "L", "l"),
                        Side::Right => ("Right", "R", "r"),
                    };
                    p.replace("{Side}", long)
                        .replace("{S}", upper)
                        .replace("{s}", lower)
                }
                None => (*p).to_string(),
            })
            .collect()
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A side token found in a bone name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    /// Left.
    Left,
    /// Right.
    Right,
}

/// A bone name reduced for comparison: the side (if any) and the rest, lower case, without separators.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NormalisedName {
    /// Side token, if the name has one.
    pub side: Option<Side>,
    /// Everything else, lower case, joined without separators.
    pub base: String,
}

/// Normalises a bone name (see the [module docs](self)).
pub fn normalise(name: &str) -> NormalisedName {
    // Namespaces: keep what follows the last `:` or `|` (`mixamorig:Hips`, `Armature|Hips`).
    let mut s = name
        .rsplit([':', '|'])
        .next()
        .unwrap_or(name)
        .trim()
        .to_string();
    let lower = s.to_ascii_lowercase();
    // Prefixes without a namespace separator.
    let strip = |s: &mut String, prefix_len: usize| *s = s[prefix_len..].to_string();
    if let Some(rest) = lower.strip_prefix("mixamorig") {
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        if rest[digits..].starts_with('_') {
            strip(&mut s, "mixamorig".len() + digits + 1);
        }
    } else {
        for prefix in [
            "def-", "org-", "mch-", "m_avg_", "f_avg_", "bip001", "bip01",
        ] {
            if lower.starts_with(prefix) && lower.len() > prefix.len() {
                strip(&mut s, prefix.len());
                break;
            }
        }
    }
    // Tokens: split at non-alphanumerics and camel-case boundaries (`LeftUpLeg`, `LHipJoint`).
    let mut tokens: Vec<String> = Vec::new();
    for part in s.split(|c: char| !c.is_ascii_alphanumeric()) {
        let chars: Vec<char> = part.chars().collect();
        let mut current = String::new();
        for (i, &c) in chars.iter().enumerate() {
            let prev = i.checked_sub(1).map(|k| chars[k]);
            let next = chars.get(i + 1).copied();
            let boundary = c.is_ascii_uppercase()
                && prev.is_some_and(|p| {
                    p.is_ascii_lowercase()
                        || p.is_ascii_digit()
                        || (p.is_ascii_uppercase() && next.is_some_and(|n| n.is_ascii_lowercase()))
                });
            if boundary && !current.is_empty() {
                tokens.push(std::mem::take(&mut current));
            }
            current.push(c);
        }
        if !current.is_empty() {
            tokens.push(current);
        }
    }
    let mut side = None;
    let mut base = String::new();
    for t in tokens {
        let l = t.to_ascii_lowercase();
        let this = match l.as_str() {
            "l" | "left" => Some(Side::Left),
            "r" | "right" => Some(Side::Right),
            _ => None,
        };
        match this {
            Some(s) if side.is_none() => side = Some(s),
            _ => base.push_str(&l),
        }
    }
    NormalisedName { side, base }
}

/// A bone map that could not be read or does not fit the rig.
#[derive(Debug, Error)]
pub enum BoneMapError {
    /// The map file could not be read.
    #[error("cannot read the bone map {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The map file is not valid TOML or not in the expected shape.
    #[error("{path}:{line}:{column}: {message}\n\nhint: a bone map looks like\n  [bones]\n  thigh_l = \"LeftUpLeg\"\n  shin_l = \"LeftLeg\"\nwith OUR joint names as keys ({})", JOINTS.join(", "))]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A key that is not one of our joints.
    #[error("{path}:{line}: `{key}` is not a gaitcap joint; keys of [bones] are gaitcap's joint names: {}", JOINTS.join(", "))]
    UnknownJoint {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The key.
        key: String,
    },
    /// A map entry names a bone the rig does not have.
    #[error("{origin}: `{ours}` is mapped to `{bone}`, but the rig has no bone of that name{}; the rig's bones: {}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default(), rig_bones.join(", "))]
    NotInRig {
        /// Where the entry came from (`FILE:LINE`).
        origin: String,
        /// Our joint.
        ours: String,
        /// The bone name given.
        bone: String,
        /// A rig bone with the same normalised name, if any.
        suggestion: Option<String>,
        /// Every bone of the rig.
        rig_bones: Vec<String>,
    },
    /// Two of our joints mapped to the same bone.
    #[error("`{first}` and `{second}` are both mapped to the rig's bone `{bone}`; each bone can play one joint")]
    SharedBone {
        /// The bone.
        bone: String,
        /// Our first joint.
        first: String,
        /// Our second joint.
        second: String,
    },
    /// Required joints are not covered.
    #[error("the bone map ({origin}) does not cover the required joint(s) {}; found in the map: {}; the rig's {} bones: {}\n\nhint: pass `--preset` for a known rig, or `--map MAP.toml` with a [bones] table, e.g. {} = \"<rig bone>\"", missing.join(", "), if found.is_empty() { "nothing".to_string() } else { found.iter().map(|(o, b)| format!("{o} = {b}")).collect::<Vec<_>>().join(", ") }, rig_bones.len(), rig_bones.join(", "), missing.first().map_or("thigh_l", String::as_str))]
    MissingRequired {
        /// How the map was made (preset, auto, file).
        origin: String,
        /// Our required joints that are not mapped.
        missing: Vec<String>,
        /// What was mapped, ours = rig bone.
        found: Vec<(String, String)>,
        /// Every bone of the rig.
        rig_bones: Vec<String>,
    },
}

/// One resolved pair: our joint and the rig bone that plays it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pair {
    /// Index of our joint in [`JOINTS`].
    pub ours: usize,
    /// Index of the bone in the target skeleton.
    pub target: usize,
    /// How the pair was found (`preset mixamo`, `map.toml:4`, `hierarchy`).
    pub how: String,
}

/// The resolved map: for each of our joints, the target bone (if any).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResolvedMap {
    /// Pairs, in our joint order.
    pub pairs: Vec<Pair>,
    /// How the map as a whole was made (`preset ue5`, `auto: rigify`, `map FILE`).
    pub origin: String,
}

impl ResolvedMap {
    /// The target bone of our joint `name`.
    pub fn target_of(&self, name: &str) -> Option<usize> {
        let ours = JOINTS.iter().position(|j| *j == name)?;
        self.pairs.iter().find(|p| p.ours == ours).map(|p| p.target)
    }
}

/// A user's map file, parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct MapFile {
    /// The file.
    pub path: PathBuf,
    /// Preset to start from, if the file names one.
    pub preset: Option<Preset>,
    /// Our joint -> (rig bone, 1-based line).
    pub bones: BTreeMap<String, (String, usize)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMapFile {
    preset: Option<toml::Spanned<String>>,
    bones: BTreeMap<toml::Spanned<String>, toml::Spanned<String>>,
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |p| p + 1) + 1;
    (line, column)
}

impl MapFile {
    /// Reads and checks a map file: TOML with a `[bones]` table whose keys are our joint names, and an
    /// optional `preset`.
    ///
    /// # Errors
    /// [`BoneMapError::Read`], or [`BoneMapError::Syntax`] / [`BoneMapError::UnknownJoint`] naming the file
    /// and line.
    pub fn read(path: &Path) -> Result<MapFile, BoneMapError> {
        let text = std::fs::read_to_string(path).map_err(|source| BoneMapError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses map text (`path` is only used in messages).
    ///
    /// # Errors
    /// As [`MapFile::read`].
    pub fn parse(text: &str, path: &Path) -> Result<MapFile, BoneMapError> {
        let syntax = |offset: usize, message: String| {
            let (line, column) = line_column(text, offset);
            BoneMapError::Syntax {
                path: path.to_path_buf(),
                line,
                column,
                message,
            }
        };
        let raw: RawMapFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            syntax(offset, e.message().trim().to_string())
        })?;
        let preset = match raw.preset {
            None => None,
            Some(p) => Some(Preset::parse(p.get_ref()).ok_or_else(|| {
                syntax(
                    p.span().start,
                    format!(
                        "unknown preset `{}`; use one of mixamo, rigify, ue5, smpl, cmu, auto",
                        p.get_ref()
                    ),
                )
            })?),
        };
        let mut bones = BTreeMap::new();
        for (key, value) in raw.bones {
            let line = line_column(text, key.span().start).0;
            let k = key.get_ref().trim();
            if !JOINTS.contains(&k) {
                return Err(BoneMapError::UnknownJoint {
                    path: path.to_path_buf(),
                    line,
                    key: k.to_string(),
                });
            }
            if value.get_ref().trim().is_empty() {
                return Err(syntax(
                    value.span().start,
                    format!("the bone for `{k}` is empty"),
                ));
            }
            bones.insert(k.to_string(), (value.get_ref().trim().to_string(), line));
        }
        Ok(MapFile {
            path: path.to_path_buf(),
            preset,
            bones,
        })
    }
}

/// Index of the rig bone best matching `wanted`: the exact name, else the same normalised name (preferring
/// `DEF-` deform bones, then the first in hierarchy order).
fn find_bone(skeleton: &Skeleton, wanted: &str, taken: &[bool]) -> Option<usize> {
    if let Some(i) = skeleton.find(wanted).filter(|&i| !taken[i]) {
        return Some(i);
    }
    let key = normalise(wanted);
    let matches: Vec<usize> = skeleton
        .joints()
        .iter()
        .enumerate()
        .filter(|(i, j)| !taken[*i] && normalise(&j.name) == key)
        .map(|(i, _)| i)
        .collect();
    matches
        .iter()
        .copied()
        .find(|&i| {
            skeleton.joints()[i]
                .name
                .to_ascii_lowercase()
                .starts_with("def-")
        })
        .or_else(|| matches.first().copied())
}

/// Pairs found by a preset's table.
fn preset_pairs(skeleton: &Skeleton, preset: Preset) -> Vec<Pair> {
    let mut taken = vec![false; skeleton.len()];
    let mut pairs = Vec::new();
    for (ours, name) in JOINTS.iter().enumerate() {
        let found = preset
            .candidates(name)
            .iter()
            .find_map(|c| find_bone(skeleton, c, &taken));
        if let Some(target) = found {
            taken[target] = true;
            pairs.push(Pair {
                ours,
                target,
                how: format!("preset {preset}"),
            });
        }
    }
    pairs
}

fn score(pairs: &[Pair]) -> usize {
    pairs
        .iter()
        .map(|p| {
            if REQUIRED.contains(&JOINTS[p.ours]) {
                3
            } else {
                1
            }
        })
        .sum()
}

/// Legs found from the hierarchy alone: the two lowest leaf chains that branch from a common ancestor (the
/// pelvis); on each, the first three bones that drop by more than a tenth of the rig's height are thigh,
/// shin and foot, the next bone the toe. The chain with the larger x is the left leg (a rig facing +Z with
/// Y up, the glTF and BVH convention).
fn hierarchy_legs(skeleton: &Skeleton) -> Vec<(&'static str, usize)> {
    let rest = skeleton.rest_positions();
    let (lo, hi) = rest.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p.y), hi.max(p.y))
    });
    let height = hi - lo;
    if height <= 0.0 {
        return Vec::new();
    }
    let chain_to_root = |mut i: usize| {
        let mut c = vec![i];
        while let Some(p) = skeleton.joints()[i].parent {
            c.push(p);
            i = p;
        }
        c.reverse();
        c
    };
    // Leaves near the floor, lowest first; keep one per distinct branch.
    let mut leaves: Vec<usize> = (0..skeleton.len())
        .filter(|&i| skeleton.children(i).is_empty() && rest[i].y < lo + 0.15 * height)
        .collect();
    leaves.sort_by(|a, b| rest[*a].y.total_cmp(&rest[*b].y));
    let mut best: Option<(usize, usize, usize)> = None; // (leaf a, leaf b, branch point)
    'outer: for (n, &a) in leaves.iter().enumerate() {
        for &b in &leaves[n + 1..] {
            let (ca, cb) = (chain_to_root(a), chain_to_root(b));
            let common = ca.iter().zip(&cb).take_while(|(x, y)| x == y).count();
            if common == 0 || common >= ca.len() || common >= cb.len() {
                continue;
            }
            let branch = ca[common - 1];
            // Both legs must start well above the floor.
            if rest[branch].y - lo > 0.3 * height {
                best = Some((a, b, branch));
                break 'outer;
            }
        }
    }
    let Some((a, b, branch)) = best else {
        return Vec::new();
    };
    let leg = |leaf: usize| -> Option<[Option<usize>; 4]> {
        let chain = chain_to_root(leaf);
        let start = chain.iter().position(|&i| i == branch)? + 1;
        let below = &chain[start..];
        let drops: Vec<usize> = (0..below.len().saturating_sub(1))
            .filter(|&n| rest[below[n]].y - rest[below[n + 1]].y > 0.1 * height)
            .collect();
        if drops.len() < 2 {
            return None;
        }
        Some([
            Some(below[drops[0]]),
            Some(below[drops[1]]),
            Some(below[drops[1] + 1]),
            below.get(drops[1] + 2).copied(),
        ])
    };
    let (Some(la), Some(lb)) = (leg(a), leg(b)) else {
        return Vec::new();
    };
    let x = |l: &[Option<usize>; 4]| l[0].map_or(0.0, |i| rest[i].x);
    let (left, right) = if x(&la) >= x(&lb) { (la, lb) } else { (lb, la) };
    let mut out = vec![("pelvis", branch)];
    for (side, l) in [("l", left), ("r", right)] {
        for (name, bone) in ["thigh", "shin", "foot", "toe"].iter().zip(l) {
            if let Some(bone) = bone {
                let ours: &'static str = JOINTS
                    .iter()
                    .find(|j| **j == format!("{name}_{side}"))
                    .expect("leg joint names");
                out.push((ours, bone));
            }
        }
    }
    out
}

/// Resolves a map for `skeleton`: a preset (or auto-detection), then the entries of `file` on top.
///
/// With neither a preset nor a file, auto-detection is used. A file's `preset` is used when `preset` is
/// `None`.
///
/// # Errors
/// A file entry naming a bone the rig does not have, two joints on one bone, or required joints missing
/// ([`REQUIRED`]), listing what was found and the rig's bones.
pub fn resolve(
    skeleton: &Skeleton,
    preset: Option<Preset>,
    file: Option<&MapFile>,
) -> Result<ResolvedMap, BoneMapError> {
    let rig_bones: Vec<String> = skeleton.joints().iter().map(|j| j.name.clone()).collect();
    let preset = preset.or(file.and_then(|f| f.preset));
    let preset = match (preset, file) {
        (None, None) => Some(Preset::Auto),
        (p, _) => p,
    };
    let (mut pairs, mut origin) = match preset {
        None => (Vec::new(), String::new()),
        Some(Preset::Auto) => {
            let (best, pairs) = Preset::CONCRETE
                .iter()
                .map(|&p| (p, preset_pairs(skeleton, p)))
                .max_by_key(|(_, pairs)| score(pairs))
                .expect("presets");
            let mut pairs = pairs;
            let mut how = format!("auto: {best}");
            let has = |pairs: &[Pair], name: &str| pairs.iter().any(|p| JOINTS[p.ours] == name);
            if REQUIRED.iter().any(|r| !has(&pairs, r)) {
                let legs = hierarchy_legs(skeleton);
                let mut added = false;
                for (name, bone) in legs {
                    let ours = JOINTS.iter().position(|j| *j == name).expect("joint");
                    if !has(&pairs, name) && pairs.iter().all(|p| p.target != bone) {
                        pairs.push(Pair {
                            ours,
                            target: bone,
                            how: "hierarchy".into(),
                        });
                        added = true;
                    }
                }
                if added {
                    how.push_str(" + hierarchy");
                }
            }
            (pairs, how)
        }
        Some(p) => (preset_pairs(skeleton, p), format!("preset {p}")),
    };
    if let Some(file) = file {
        origin = if origin.is_empty() {
            format!("map {}", file.path.display())
        } else {
            format!("{origin} + map {}", file.path.display())
        };
        for (ours_name, (bone, line)) in &file.bones {
            let ours = JOINTS
                .iter()
                .position(|j| j == ours_name)
                .expect("checked when read");
            let Some(target) = skeleton.find(bone) else {
                let key = normalise(bone);
                return Err(BoneMapError::NotInRig {
                    origin: format!("{}:{line}", file.path.display()),
                    ours: ours_name.clone(),
                    bone: bone.clone(),
                    suggestion: rig_bones.iter().find(|n| normalise(n) == key).cloned(),
                    rig_bones,
                });
            };
            pairs.retain(|p| p.ours != ours && p.target != target);
            pairs.push(Pair {
                ours,
                target,
                how: format!("{}:{line}", file.path.display()),
            });
        }
    }
    pairs.sort_by_key(|p| p.ours);
    for (n, a) in pairs.iter().enumerate() {
        if let Some(b) = pairs[n + 1..].iter().find(|b| b.target == a.target) {
            return Err(BoneMapError::SharedBone {
                bone: rig_bones[a.target].clone(),
                first: JOINTS[a.ours].into(),
                second: JOINTS[b.ours].into(),
            });
        }
    }
    let missing: Vec<String> = REQUIRED
        .iter()
        .filter(|r| !pairs.iter().any(|p| JOINTS[p.ours] == **r))
        .map(|r| (*r).to_string())
        .collect();
    if !missing.is_empty() {
        return Err(BoneMapError::MissingRequired {
            origin,
            missing,
            found: pairs
                .iter()
                .map(|p| (JOINTS[p.ours].to_string(), rig_bones[p.target].clone()))
                .collect(),
            rig_bones,
        });
    }
    Ok(ResolvedMap { pairs, origin })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(name: &str) -> (Option<Side>, String) {
        let k = normalise(name);
        (k.side, k.base)
    }

    #[test]
    fn normalising_names() {
        let left = Some(Side::Left);
        let right = Some(Side::Right);
        assert_eq!(n("mixamorig:LeftUpLeg"), (left, "upleg".into()));
        assert_eq!(n("mixamorig1_LeftUpLeg"), (left, "upleg".into()));
        assert_eq!(n("LeftUpLeg"), (left, "upleg".into()));
        assert_eq!(n("DEF-thigh.L"), (left, "thigh".into()));
        assert_eq!(n("thigh_l"), (left, "thigh".into()));
        assert_eq!(n("L_Thigh"), (left, "thigh".into()));
        assert_eq!(n("Bip01 R Thigh"), (right, "thigh".into()));
        assert_eq!(n("LHipJoint"), (left, "hipjoint".into()));
        assert_eq!(n("m_avg_R_Knee"), (right, "knee".into()));
        assert_eq!(n("DEF-thigh.L.001"), (left, "thigh001".into()));
        assert_eq!(n("spine_01"), (None, "spine01".into()));
        assert_eq!(n("Armature|Hips"), (None, "hips".into()));
        assert_eq!(n("LowerBack"), (None, "lowerback".into()));
        assert_eq!(n("RightToeBase"), (right, "toebase".into()));
    }

    #[test]
    fn candidates_fill_sides() {
        assert_eq!(Preset::Ue5.candidates("shin_r"), vec!["calf_r".to_string()]);
        assert_eq!(
            Preset::Smpl.candidates("thigh_l"),
            vec!["L_Hip".to_string()]
        );
        assert_eq!(
            Preset::Rigify.candidates("foot_l"),
            vec!["foot.L".to_string(), "DEF-foot.L".to_string()]
        );
        for p in Preset::CONCRETE {
            for j in JOINTS {
                assert!(!p.candidates(j).is_empty(), "{p} {j}");
            }
        }
    }

    #[test]
    fn map_file_errors_name_file_and_line() {
        let path = Path::new("my_map.toml");
        let ok =
            MapFile::parse("preset = \"ue5\"\n[bones]\nthigh_l = \"LeftUpLeg\"\n", path).unwrap();
        assert_eq!(ok.preset, Some(Preset::Ue5));
        assert_eq!(ok.bones["thigh_l"], ("LeftUpLeg".to_string(), 3));
        let e = MapFile::parse("[bones]\nthigh_l = \"a\"\nthigh_r = b\n", path).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("my_map.toml:3:"), "{text}");
        let e = MapFile::parse("[bones]\nthigh_l = \"a\"\nknee_l = \"b\"\n", path).unwrap_err();
        assert!(e.to_string().starts_with("my_map.toml:3: `knee_l`"), "{e}");
        let e = MapFile::parse("[bone]\nthigh_l = \"a\"\n", path).unwrap_err();
        assert!(e.to_string().starts_with("my_map.toml:1:"), "{e}");
        let e = MapFile::parse("preset = \"maya\"\n[bones]\n", path).unwrap_err();
        assert!(e.to_string().contains("unknown preset `maya`"), "{e}");
    }
}
