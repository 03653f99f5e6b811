"""The rendered person: a body built from lofted primitives, skinned to the take's own armature, dressed.

In: an imported :class:`take.Take` (its armature at rest and its motion), an :class:`Outfit` and the anthropometry
table (``src/model/data/anthropometry.csv``, Winter's fractions of stature H). Out: a :class:`Body` with the mesh
objects (skin, clothes, shoes, hair in one skinned mesh; a skirt or coat as its own mesh), the stature H and the
shoe's heel and toe points, each attached to one bone, so that the truth can pose them exactly.

- Sizes: the stature is H = (thigh + shank) / (0.245 + 0.246) from the take's bone lengths; limb, torso and
  head radii are fractions of H (table rows ``*_depth_approx``, ``hip_width``, ``chest_width``, ...).
- Skinning: every ring of a tube carries smooth weights between the bones on either side of a joint (a cubic
  ramp over a few centimetres), and the Armature modifier uses dual quaternions, so knees and hips bend like a
  body. A skirt or coat is a cone whose weights go from the pelvis at the waist to a blend of both thighs
  below, split by the side of the body, so it hangs as a sheet between the legs instead of a tube per leg.
- Shoes: a sole (its own colour) and an upper with heel counter and toe box, lofted along the foot's long
  axis. They are laid out on the floor in the take's flat-foot (mid-stance) frames, so the sole is flat on the
  floor in mid-stance; the part ahead of the ball of the foot is skinned to the toe bone and bends with it.
- Truth points (the project's definition): ``toe`` is the front end of the sole at its bottom, the foremost
  point of the shoe along the foot's long axis; ``heel`` is the hindmost point of the heel at the bottom of the
  sole. Both are vertices weighted to a single bone (toe: the toe bone, heel: the foot bone).
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import bpy

from . import materials as mats
from .geometry import MeshBuilder, Ring, frame_from, smoothstep, unit
from . import take as tk
from .take import Take

ANTHRO_CSV = Path(__file__).resolve().parents[2] / "src" / "model" / "data" / "anthropometry.csv"
#: Rest-pose forward and up in the armature's space (the BVH importer turns BVH +Z forward into -Y, Y up into Z).
REST_FWD = np.array([0.0, -1.0, 0.0])
REST_UP = np.array([0.0, 0.0, 1.0])
SIDES = ("Left", "Right")
#: Sole thickness under the heel and under the ball, fractions of H.
SOLE_HEEL = 0.015
SOLE_FORE = 0.010
#: Toe spring: the sole's front end rises this far above the floor (fraction of H) when the foot is flat.
TOE_SPRING = 0.004
#: The heel's back edge: how far behind the ankle joint (fraction of H) and how far its bevel lifts it.
HEEL_BEHIND_ANKLE = 0.034
HEEL_BEVEL = 0.0045
#: Foot length (Winter: 0.152 H); the shoe is this plus its allowance.
FOOT_LENGTH = 0.152


def anthro_foot_length(H: float) -> float:
    return FOOT_LENGTH * H
#: The floor may go down by up to FLOOR_DROP_MAX (m) so that the heel's HEEL_LOW_PERCENTILE-th percentile height
#: over the take is no lower than -HEEL_SINK_ALLOWED (m): a sole gives that much at loading response.
HEEL_LOW_PERCENTILE = 2.0
HEEL_SINK_ALLOWED = 0.006
FLOOR_DROP_MAX = 0.006
#: Half-width (as a sine of the angle around the body) of the front and back seam where a skirt or coat
#: passes from following the left thigh to following the right.
GARMENT_SPLIT = 0.3
#: Superellipse exponent of a skirt's or coat's cross-section.
GARMENT_EXPONENT = 2.6
#: Extra stand-off of a skirt's or coat's front over the upper thighs, fraction of H.
GARMENT_FRONT_EASE = 0.03
#: Blend half-widths of the skin weights at the joints, fractions of H.
BLEND_HIP = 0.03
BLEND_KNEE = 0.022
BLEND_ELBOW = 0.02
BLEND_SPINE = 0.05
#: Knee-length shorts end this far down the leg (fraction of hip->ankle; the knee is at about 0.5).
SHORTS_HEM = 0.47

# Leg cross-sections (fractions of H): position along the segment, half depth (sagittal), half width (lateral),
# forward shift of the centre. Thigh positions are fractions of the thigh from the hip joint (negative: above
# it, inside the pelvis); shank positions are fractions of the shank from the knee.
THIGH = [(-0.20, 0.038, 0.042, -0.012), (0.0, 0.050, 0.052, -0.006), (0.15, 0.056, 0.054, 0.0),
         (0.5, 0.046, 0.044, 0.002), (0.8, 0.037, 0.036, 0.001), (0.95, 0.032, 0.033, 0.002)]
SHANK = [(0.0, 0.031, 0.032, 0.002), (0.12, 0.031, 0.031, -0.002), (0.32, 0.036, 0.031, -0.007),
         (0.55, 0.030, 0.026, -0.004), (0.8, 0.022, 0.021, -0.001), (1.0, 0.021, 0.023, 0.0),
         (1.06, 0.020, 0.021, 0.0)]
# Torso cross-sections: position between the hip joints (0) and the shoulder joints (1), half width, half depth,
# forward shift of the centre (fractions of H).
TORSO = [(-0.24, 0.062, 0.036, -0.002), (-0.21, 0.084, 0.050, -0.004), (-0.14, 0.096, 0.060, -0.006),
         (-0.04, 0.099, 0.064, -0.006), (0.08, 0.095, 0.063, -0.002), (0.20, 0.087, 0.060, 0.004),
         (0.30, 0.080, 0.058, 0.006), (0.5, 0.084, 0.062, 0.008), (0.66, 0.091, 0.070, 0.012),
         (0.84, 0.099, 0.066, 0.008), (0.97, 0.106, 0.056, 0.002), (1.04, 0.094, 0.048, -0.002),
         (1.10, 0.046, 0.034, -0.002)]
# Arm cross-sections: position along the upper arm (0 = shoulder joint, 1 = elbow) then the forearm
# (1 = elbow, 2 = wrist), radius (fraction of H).
ARM = [(-0.14, 0.0), (-0.12, 0.016), (-0.07, 0.025), (0.0, 0.028), (0.12, 0.029), (0.5, 0.026),
       (0.9, 0.023), (1.0, 0.022), (1.2, 0.024), (1.6, 0.020), (2.0, 0.016)]


@dataclass
class Outfit:
    """What the person wears; colours are sRGB in [0, 1]."""

    clothing: str = "jeans"
    skin: tuple = (0.80, 0.60, 0.48)
    hair: tuple = (0.12, 0.09, 0.07)
    shirt: tuple = (0.55, 0.18, 0.16)
    trousers: tuple = (0.16, 0.22, 0.36)
    shoe_upper: tuple = (0.12, 0.12, 0.13)
    shoe_sole: tuple = (0.78, 0.76, 0.72)
    socks: tuple = (0.9, 0.9, 0.88)
    #: The skirt's or coat's colour.
    garment: tuple = (0.35, 0.30, 0.26)
    sleeves: str = "long"
    seed: int = 0


@dataclass
class Body:
    """The built person."""

    objects: list
    stature_m: float
    #: Height of the floor in the take's own coordinates (the armature is lifted by minus this).
    floor_z: float
    #: Per side: {"heel": (bone, rest point), "toe": (bone, rest point)}.
    shoe_points: dict
    #: The mesh's top at rest above the floor, m (the standing height of the built person).
    standing_height_m: float
    #: Per side ("Left"/"Right"): the vertex indices of each ring of the leg tube, hip to ankle (for contours).
    leg_rings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)


def load_anthropometry(path: Path = ANTHRO_CSV) -> dict:
    """Reads the anthropometry table: name -> fraction of stature."""
    rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    return {r["name"]: float(r["fraction_of_height"]) for r in csv.DictReader(rows)}


class Rest:
    """Bone heads and tails of an armature at rest, in its object space."""

    def __init__(self, arm):
        self.bones = {b.name: (np.array(b.head_local), np.array(b.tail_local)) for b in arm.data.bones}

    def head(self, name: str) -> np.ndarray:
        return self.bones[name][0]

    def tail(self, name: str) -> np.ndarray:
        return self.bones[name][1]


def stature(rest: Rest, anthro: dict) -> float:
    """H from the thigh and shank lengths of both legs (Winter: 0.245 H + 0.246 H)."""
    legs = [np.linalg.norm(rest.head(f"{s}Leg") - rest.head(f"{s}UpLeg"))
            + np.linalg.norm(rest.head(f"{s}Foot") - rest.head(f"{s}Leg")) for s in SIDES]
    return float(np.mean(legs) / (anthro["thigh"] + anthro["shank"]))


def _interp_table(table, x):
    cols = np.array(table, dtype=float)
    return [float(np.interp(x, cols[:, 0], cols[:, k])) for k in range(1, cols.shape[1])]


# --- stance calibration of the shoes ---------------------------------------------------------------------------

def _pose_tracks(take: Take, frames: list[int], bones: list[str]) -> dict:
    """World-space 4x4 matrices of ``bones`` at ``frames`` (the armature as imported, identity object)."""
    scene = bpy.context.scene
    out = {b: [] for b in bones}
    for f in frames:
        scene.frame_set(f)
        mw = take.arm.matrix_world
        for b in bones:
            out[b].append(np.array(mw @ take.arm.pose.bones[b].matrix))
    return {b: np.array(v) for b, v in out.items()}


def _average_rigid(mats4: np.ndarray) -> np.ndarray:
    """The rigid transform nearest the mean of several (rotation by SVD, mean translation)."""
    m = mats4.mean(axis=0)
    u, _, vt = np.linalg.svd(m[:3, :3])
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = m[:3, 3]
    return out


def calibrate_feet(take: Take, rest: Rest, H: float, anthro: dict) -> dict:
    """Finds the floor and, per foot, where a flat shoe sits in the foot and toe bones' rest space.

    Returns
    -------
    dict
        ``floor_z``, ``tracks`` (world matrices of the foot and toe bones at every frame) and per side: ``foot``
        / ``toe`` (4x4 maps from the shoe frame, origin on the floor under the ankle, axes forward along the
        foot, to the left, up, into the bone's rest space), ``ball_u`` and ``end_u`` (forward distances of the
        ball joint and the toe bone's end from the ankle), ``flat_frames``, ``ankle_z``.
    """
    scene = bpy.context.scene
    frames = list(range(int(scene.frame_start), int(scene.frame_end) + 1))
    bones = [f"{s}{b}" for s in SIDES for b in ("Foot", "ToeBase")]
    tracks = _pose_tracks(take, frames, bones)
    flat_all = tk.flat_foot_frames(take.arm, frames[0], frames[-1])
    ankle_sole = anthro["ankle_height"] * H + SOLE_HEEL * H
    per_side = {}
    for side in SIDES:
        flat = np.array([frames.index(f) for f in flat_all[side]["frames"]], dtype=int)
        if len(flat) < 10:
            raise ValueError(f"{take.path}: the {side.lower()} foot is flat on the floor in only {len(flat)} frames")
        per_side[side] = {"flat": flat, "ankle_z": float(np.median(tracks[f"{side}Foot"][flat, 2, 3]))}
    floor_z = min(v["ankle_z"] for v in per_side.values()) - ankle_sole
    out = {"floor_z": floor_z, "tracks": tracks}
    for side in SIDES:
        flat = per_side[side]["flat"]
        foot, toe = tracks[f"{side}Foot"], tracks[f"{side}ToeBase"]
        maps = {"foot": [], "toe": []}
        ball_u, end_u = [], []
        for k in flat:
            a, b = foot[k, :3, 3], toe[k, :3, 3]
            f = b - a
            f[2] = 0.0
            f = unit(f)
            # A right-handed frame (forward, left, up) for both feet; the shoe is symmetric about its long axis.
            lat = np.cross(REST_UP, f)
            shoe = np.eye(4)
            shoe[:3, 0], shoe[:3, 1], shoe[:3, 2] = f, lat, REST_UP
            shoe[:3, 3] = [a[0], a[1], floor_z]
            for key, bone, track in (("foot", f"{side}Foot", foot), ("toe", f"{side}ToeBase", toe)):
                bone_rest = np.array(take.arm.data.bones[bone].matrix_local)
                # world -> armature rest space through this bone: rest @ posed^-1 (posed includes the object).
                maps[key].append(bone_rest @ np.linalg.inv(track[k]) @ shoe)
            toe_rest_m = np.array(take.arm.data.bones[f"{side}ToeBase"].matrix_local)
            tail_w = track_point(toe[k], toe_rest_m, rest.tail(f"{side}ToeBase"))
            ball_u.append(float((b - a) @ f))
            end_u.append(float((tail_w - a) @ f))
        out[side] = {"foot": _average_rigid(np.array(maps["foot"])), "toe": _average_rigid(np.array(maps["toe"])),
                     "ball_u": float(np.median(ball_u)), "end_u": float(np.median(end_u)),
                     "flat_frames": int(len(flat)), "ankle_z": per_side[side]["ankle_z"]}
    return out


def track_point(posed: np.ndarray, bone_rest: np.ndarray, p_rest: np.ndarray) -> np.ndarray:
    """A rest-space point carried by a bone: posed @ rest^-1 @ p (``posed`` a world matrix of the bone)."""
    return (posed @ np.linalg.inv(bone_rest) @ np.append(p_rest, 1.0))[:3]


def _settle_floor(take: Take, cal: dict, shoe_points: dict) -> tuple[float, float]:
    """Lowers the floor a little when the heels of the take dip below it.

    The shoes sit flat on the floor in the take's mid-stance frames, but marker-based feet ride lower at
    loading response (the ankle drops a centimetre below its mid-stance height), so the heel would sink. A real
    sole gives by about half a centimetre there: the floor goes down until the heel's low percentile is at
    ``-HEEL_SINK_ALLOWED`` (never by more than ``FLOOR_DROP_MAX``), and the mid-stance sole floats by as much.

    Returns
    -------
    tuple
        ``(floor height, the heel's low percentile after the change)`` in the take's coordinates.
    """
    lows = []
    for side in SIDES:
        bone, p = shoe_points[side]["heel"]
        rest_m = np.array(take.arm.data.bones[bone].matrix_local)
        track = cal["tracks"][bone]
        lows.append(np.array([track_point(track[k], rest_m, p)[2] for k in range(len(track))]))
    low = float(np.percentile(np.concatenate(lows), HEEL_LOW_PERCENTILE)) - cal["floor_z"]
    drop = float(np.clip(-(low + HEEL_SINK_ALLOWED), 0.0, FLOOR_DROP_MAX))
    return cal["floor_z"] - drop, low + drop


# --- legs ------------------------------------------------------------------------------------------------------

@dataclass
class LegStyle:
    """How a leg tube is dressed: extra radius, material per region and the knee blend."""

    ease_thigh: float = 0.0
    ease_shank: float = 0.0
    #: Lower-leg radius at least this (straight-cut trousers), fraction of H.
    min_shank: float = 0.0
    #: Extra flare added towards the hem (fraction of H at the hem).
    flare: float = 0.0
    knee_blend: float = BLEND_KNEE
    #: Where the knee blend is centred, as a shift below the knee (fraction of H).
    knee_shift: float = 0.0
    #: (start along the leg as a fraction of hip->ankle, material) from the top; the last one reaches the end.
    regions: list = field(default_factory=list)
    #: How far below the ankle the tube ends, fraction of H.
    end_below_ankle: float = 0.012
    #: A garment hem part-way down (fraction of hip->ankle) with this much extra radius above it (fraction of H).
    hem: float | None = None
    hem_ease: float = 0.0


def leg_style(outfit: Outfit) -> tuple[LegStyle, list]:
    """The leg tube's style for the clothing and the material names it uses."""
    c = outfit.clothing
    if c in ("jeans", "chinos"):
        return LegStyle(ease_thigh=0.006, ease_shank=0.006, min_shank=0.030, flare=0.002,
                        regions=[(-1.0, "trousers")], end_below_ankle=0.016), ["trousers"]
    if c == "wide":
        return LegStyle(ease_thigh=0.016, ease_shank=0.02, min_shank=0.05, flare=0.022, knee_blend=0.09,
                        knee_shift=0.02, regions=[(-1.0, "trousers")], end_below_ankle=0.03), ["trousers"]
    if c == "coat":
        return LegStyle(ease_thigh=0.006, ease_shank=0.007, min_shank=0.031, flare=0.003,
                        regions=[(-1.0, "trousers")], end_below_ankle=0.016), ["trousers"]
    if c == "shorts":
        # Knee-length shorts: a wider tube that ends in a hem just above the knee, bare shins below.
        return LegStyle(regions=[(-1.0, "trousers"), (SHORTS_HEM, "skin"), (0.93, "socks")], hem=SHORTS_HEM,
                        hem_ease=0.017, end_below_ankle=0.012), ["trousers", "skin", "socks"]
    # Bare legs under a skirt: skin down to a short sock above the shoe.
    return LegStyle(regions=[(-1.0, "skin"), (0.93, "socks")], end_below_ankle=0.012), ["skin", "socks"]


def _leg_rings(rest: Rest, side: str, H: float, style: LegStyle, slot: dict) -> list[Ring]:
    hip, knee, ankle = (rest.head(f"{side}{b}") for b in ("UpLeg", "Leg", "Foot"))
    lt, ls = np.linalg.norm(knee - hip), np.linalg.norm(ankle - knee)
    axis = unit(ankle - hip)
    fwd, lat = frame_from(axis, REST_FWD)
    total = lt + ls
    u_end = total + style.end_below_ankle * H
    us = np.concatenate([np.linspace(THIGH[0][0] * lt, lt, 18, endpoint=False), np.linspace(lt, u_end, 20)])
    if style.hem is not None:
        # Two rings at the hem: the garment's edge, then the leg inside it.
        us = np.sort(np.concatenate([us[np.abs(us - style.hem * total) > 0.01 * H], [style.hem * total] * 2]))
    hem_u = None if style.hem is None else style.hem * total
    rings = []
    seen_hem = 0
    for u in us:
        if u < lt:
            d, w, off = _interp_table(THIGH, u / lt)
            ease, seg = style.ease_thigh, "thigh"
        else:
            d, w, off = _interp_table(SHANK, (u - lt) / ls)
            ease, seg = style.ease_shank, "shank"
        d, w = d + ease, w + ease
        if seg == "shank" or u > 0.8 * lt:
            d, w = max(d, style.min_shank), max(w, style.min_shank)
        flare = style.flare * smoothstep(0.3, 1.0, u / total)
        d, w = d + flare, w + flare
        frac = u / total
        mat = [m for start, m in style.regions if frac >= start][-1]
        if hem_u is not None and u <= hem_u:
            first_hem_ring = u < hem_u or seen_hem == 0
            seen_hem += u == hem_u
            if first_hem_ring:
                # Above the hem and at its edge: the garment, wider than the leg; the face from the edge ring to
                # the leg ring inside it is the hem's underside.
                d, w = d + style.hem_ease, w + style.hem_ease
                mat = "trousers"
        w_hips = 1.0 - smoothstep(-BLEND_HIP * H, BLEND_HIP * H, u)
        k0 = lt + style.knee_shift * H
        w_leg = smoothstep(k0 - style.knee_blend * H, k0 + style.knee_blend * H, u)
        weights = {"Hips": w_hips, f"{side}UpLeg": (1 - w_hips) * (1 - w_leg), f"{side}Leg": (1 - w_hips) * w_leg}
        rings.append(Ring(centre=hip + u * axis, fwd=fwd, lat=lat, half_fwd=d * H, half_lat=w * H,
                          offset_fwd=off * H, weights=weights, material=slot[mat]))
    return rings


# --- torso, arms, head -----------------------------------------------------------------------------------------

def _spine_chain(rest: Rest) -> list[tuple[str, float]]:
    """(bone, z of its head) up the spine, for the torso's weights."""
    return [(b, float(rest.head(b)[2])) for b in ("Hips", "LowerBack", "Spine", "Spine1")]


def _chain_weights(chain, z: float, blend: float) -> dict:
    """Smooth weights along a chain of bones stacked in z: bone i owns [z_i, z_i+1], blended at each joint."""
    w = {chain[0][0]: 1.0}
    for (_, _), (b1, z1) in zip(chain, chain[1:]):
        t = float(smoothstep(z1 - blend, z1 + blend, z))
        w = {k: v * (1 - t) for k, v in w.items()}
        w[b1] = w.get(b1, 0.0) + t
    return w


def _torso_rings(rest: Rest, H: float, ease: float, slot: dict, outfit: Outfit) -> list[Ring]:
    z_hip = float(np.mean([rest.head(f"{s}UpLeg")[2] for s in SIDES]))
    z_sh = float(np.mean([rest.head(f"{s}Arm")[2] for s in SIDES]))
    chain = _spine_chain(rest)
    spine = np.array([rest.head(b) for b, _ in chain] + [rest.head("Neck1")])
    waist_f = 0.30
    rings = []
    for f in np.linspace(TORSO[0][0], TORSO[-1][0], 30):
        w, d, off = _interp_table(TORSO, f)
        z = z_hip + f * (z_sh - z_hip)
        x = float(np.interp(z, spine[:, 2], spine[:, 0]))
        y = float(np.interp(z, spine[:, 2], spine[:, 1]))
        top = f >= waist_f
        e = ease if top or outfit.clothing == "coat" else 0.004
        if outfit.clothing == "wide" and not top:
            e = 0.01
        mat = "shirt" if top else "trousers"
        if outfit.clothing == "coat" and f > 0.15:
            mat = "garment"
        if outfit.clothing == "skirt" and not top:
            mat = "garment"
        rings.append(Ring(centre=np.array([x, y, z]), fwd=REST_FWD, lat=np.array([1.0, 0, 0]),
                          half_fwd=(d + e) * H, half_lat=(w + e) * H, offset_fwd=off * H, exponent=2.2,
                          weights=_chain_weights(chain, z, BLEND_SPINE * H), material=slot[mat]))
    return rings


def _arm_rings(rest: Rest, side: str, H: float, ease: float, slot: dict, sleeve_mat: str,
               sleeve_end: float) -> list[Ring]:
    sh, el, wr = (rest.head(f"{side}{b}") for b in ("Arm", "ForeArm", "Hand"))
    la, lf = np.linalg.norm(el - sh), np.linalg.norm(wr - el)
    axis = unit(wr - sh)
    fwd, lat = frame_from(axis, REST_FWD)
    rings = []
    for t in np.linspace(ARM[0][0], ARM[-1][0], 26):
        (r,) = _interp_table(ARM, t)
        u = t * la if t <= 1 else la + (t - 1) * lf
        w_fore = float(smoothstep(la - BLEND_ELBOW * H, la + BLEND_ELBOW * H, u))
        weights = {f"{side}Arm": 1 - w_fore, f"{side}ForeArm": w_fore}
        sleeve = t < sleeve_end
        rr = r + (ease if sleeve else 0.0) if r > 0 else 0.0
        rings.append(Ring(centre=sh + u * axis, fwd=fwd, lat=lat, half_fwd=max(rr * H, 1e-4),
                          half_lat=max(rr * H * 0.95, 1e-4), weights=weights,
                          material=slot[sleeve_mat if sleeve else "skin"]))
    return rings


def _ellipsoid(mb: MeshBuilder, centre, axes, semi, weights, material: int, *, lat_min=None, n_lon=20,
               n_lat=12):
    """An ellipsoid (or its part above a latitude that may vary with longitude), as a lat-long grid.

    ``axes`` are three unit vectors (fwd, lat, up), ``semi`` their semi-axes; ``lat_min(lon)`` in radians gives
    the lowest latitude kept at each longitude (a hair line), default the south pole.
    """
    lons = 2 * np.pi * np.arange(n_lon) / n_lon
    pts = np.zeros((n_lat, n_lon, 3))
    for j, lon in enumerate(lons):
        lo = -np.pi / 2 + 1e-3 if lat_min is None else lat_min(lon)
        for i, la in enumerate(np.linspace(lo, np.pi / 2 - 1e-3, n_lat)):
            p = (np.cos(la) * np.cos(lon) * semi[0] * axes[0] + np.cos(la) * np.sin(lon) * semi[1] * axes[1]
                 + np.sin(la) * semi[2] * axes[2])
            pts[i, j] = centre + p
    mb.grid(pts, [[weights] * n_lon for _ in range(n_lat)], material, wrap=True, close_top=True)
    if lat_min is None:
        # Close the bottom too.
        pole = mb.add_vert(centre - semi[2] * axes[2], weights)
        first = len(mb.verts) - 1 - (n_lat * n_lon + 1)
        for j in range(n_lon):
            jn = (j + 1) % n_lon
            mb.add_face((first + jn, first + j, pole), material)


def _head_and_hands(mb: MeshBuilder, rest: Rest, H: float, slot: dict, outfit: Outfit):
    head = rest.head("Head")
    up = unit(rest.tail("Head") - head)
    fwd, lat = frame_from(up, REST_FWD)
    centre = head + 0.054 * H * up + 0.006 * H * fwd
    semi = (0.062 * H, 0.050 * H, 0.072 * H)
    _ellipsoid(mb, centre, (fwd, lat, up), semi, {"Head": 1.0}, slot["skin"])
    _ellipsoid(mb, centre + 0.058 * H * fwd - 0.006 * H * up, (fwd, lat, up), (0.012 * H, 0.008 * H, 0.016 * H),
               {"Head": 1.0}, slot["skin"], n_lon=8, n_lat=6)
    # A face a person detector recognises in profile: eyes, brows, mouth and ears.
    for s in (-1.0, 1.0):
        eye = centre + 0.049 * H * fwd + 0.012 * H * up + s * 0.021 * H * lat
        _ellipsoid(mb, eye, (fwd, lat, up), (0.007 * H, 0.007 * H, 0.005 * H), {"Head": 1.0}, slot["eye_white"],
                   n_lon=8, n_lat=5)
        _ellipsoid(mb, eye + 0.006 * H * fwd, (fwd, lat, up), (0.003 * H, 0.004 * H, 0.004 * H), {"Head": 1.0},
                   slot["eye_dark"], n_lon=6, n_lat=4)
        _ellipsoid(mb, eye + 0.011 * H * up - 0.002 * H * fwd, (fwd, lat, up), (0.006 * H, 0.011 * H, 0.002 * H),
                   {"Head": 1.0}, slot["hair"], n_lon=8, n_lat=4)
        _ellipsoid(mb, centre - 0.004 * H * fwd + s * 0.048 * H * lat, (fwd, lat, up),
                   (0.011 * H, 0.006 * H, 0.019 * H), {"Head": 1.0}, slot["skin"], n_lon=8, n_lat=5)
    _ellipsoid(mb, centre + 0.052 * H * fwd - 0.033 * H * up, (fwd, lat, up), (0.006 * H, 0.016 * H, 0.004 * H),
               {"Head": 1.0}, slot["lips"], n_lon=8, n_lat=4)
    # Hair: a slightly larger cap, down to the brow at the front and the nape at the back.
    hair_c = centre + 0.004 * H * up - 0.004 * H * fwd
    hair_semi = (semi[0] * 1.07, semi[1] * 1.08, semi[2] * 1.05)
    _ellipsoid(mb, hair_c, (fwd, lat, up), hair_semi, {"Head": 1.0}, slot["hair"],
               lat_min=lambda lon: np.radians(20.0 - 45.0 * (1 - np.cos(lon)) / 2), n_lat=8)
    # Neck.
    n0, n1 = rest.head("Neck"), head + 0.02 * H * up
    naxis = unit(n1 - n0)
    nf, nl = frame_from(naxis, REST_FWD)
    rings = []
    for t in np.linspace(-0.3, 1.0, 8):
        z = n0 + t * (n1 - n0)
        w_head = float(smoothstep(0.6, 1.0, t))
        rings.append(Ring(centre=z, fwd=nf, lat=nl, half_fwd=0.031 * H, half_lat=0.029 * H,
                          weights={"Neck1": 1 - w_head, "Head": w_head}, material=slot["skin"]))
    mb.loft(rings, n_around=14, cap_start=False, cap_end=False)
    for side in SIDES:
        wr = rest.head(f"{side}Hand")
        hand_axis = unit(wr - rest.head(f"{side}ForeArm"))
        hf, hl = frame_from(hand_axis, REST_FWD)
        # The palm faces the body: its thin axis is the hand's lateral one.
        _ellipsoid(mb, wr + 0.042 * H * hand_axis, (hf, hl, hand_axis), (0.021 * H, 0.010 * H, 0.047 * H),
                   {f"{side}Hand": 1.0}, slot["skin"], n_lon=12, n_lat=8)


# --- shoes -----------------------------------------------------------------------------------------------------

def _shoe_profile(H: float, cal: dict) -> dict:
    """Stations of the shoe along the foot (u, from the ankle forward) with the sole and upper sizes."""
    heel_u = -HEEL_BEHIND_ANKLE * H
    end_u = max(cal["end_u"] + 0.015, heel_u + anthro_foot_length(H) + 0.015)
    ball_u = cal["ball_u"]
    u = np.linspace(heel_u, end_u, 26)
    x = (u - heel_u) / (end_u - heel_u)
    half_w = np.interp(x, [0, 0.08, 0.35, 0.68, 0.85, 1.0], [0.5, 0.8, 0.78, 1.0, 0.9, 0.55]) * 0.03 * H
    sole_t = np.interp(x, [0, 0.3, 0.6, 1.0], [SOLE_HEEL, SOLE_HEEL, SOLE_FORE, SOLE_FORE * 0.9]) * H
    # A bevelled heel (it rolls at heel strike) and a little toe spring.
    bottom = np.interp(x, [0, 0.04, 0.09, 0.8, 1.0], [HEEL_BEVEL * H, 0.3 * HEEL_BEVEL * H, 0.0, 0.0,
                                                     TOE_SPRING * H])
    top = np.interp(x, [0, 0.12, 0.3, 0.45, 0.7, 0.9, 1.0],
                    [0.062, 0.066, 0.060, 0.052, 0.036, 0.030, 0.022]) * H
    return {"u": u, "x": x, "half_w": half_w, "sole_t": sole_t, "bottom": bottom, "top": top,
            "ball_u": ball_u, "heel_u": heel_u, "end_u": end_u}


def _shoe(mb: MeshBuilder, side: str, H: float, cal: dict, slot: dict) -> dict:
    """Adds one shoe; returns its heel and toe truth points as (bone, rest point)."""
    prof = _shoe_profile(H, cal)
    foot_m, toe_m = cal["foot"], cal["toe"]
    foot, toe = f"{side}Foot", f"{side}ToeBase"
    flex = 0.015

    def to_rest(p, w_toe):
        ph = np.append(p, 1.0)
        return ((1 - w_toe) * (foot_m @ ph) + w_toe * (toe_m @ ph))[:3]

    def weights(u):
        w = float(smoothstep(prof["ball_u"] - flex, prof["ball_u"] + flex, u))
        return w, {foot: 1 - w, toe: w}

    n = len(prof["u"])
    # Rounded ends in the top view: the half width falls as a quarter circle over the last few centimetres.
    round_heel, round_toe = 0.022 * H, 0.03
    for part in ("sole", "upper"):
        rings = []
        for k in range(n):
            u = prof["u"][k]
            d_heel, d_toe = u - prof["heel_u"], prof["end_u"] - u
            s = 1.0
            if d_heel < round_heel:
                s = np.sqrt(max(0.0, 1 - ((round_heel - d_heel) / round_heel) ** 2))
            if d_toe < round_toe:
                s = min(s, np.sqrt(max(0.0, 1 - ((round_toe - d_toe) / round_toe) ** 2)))
            w_toe, wts = weights(u)
            if part == "sole":
                lo, hi = prof["bottom"][k], prof["bottom"][k] + prof["sole_t"][k]
                half_w = (prof["half_w"][k] + 0.003 * H) * max(s, 0.02)
                exp = 6.0
            else:
                lo = prof["bottom"][k] + prof["sole_t"][k] * 0.8
                hi = lo + (prof["top"][k] - lo) * max(s, 0.35) ** 0.7
                half_w = prof["half_w"][k] * max(s, 0.02)
                exp = 2.6
            centre = np.array([u, 0.0, 0.5 * (lo + hi)])
            rings.append((centre, 0.5 * (hi - lo), half_w, wts, w_toe, exp))
        ring_objs = []
        for centre, half_h, half_w, wts, w_toe, exp in rings:
            ring_objs.append(Ring(centre=centre, fwd=np.array([0.0, 0.0, 1.0]), lat=np.array([0.0, 1.0, 0.0]),
                                  half_fwd=half_h, half_lat=half_w, weights=wts, exponent=exp,
                                  material=slot["shoe_sole" if part == "sole" else "shoe_upper"]))
        first = len(mb.verts)
        mb.loft(ring_objs, n_around=16)
        # Map the shoe-frame vertices into the bones' rest space (the loft was built in the shoe frame).
        for vi in range(first, len(mb.verts)):
            u = mb.verts[vi][0]
            w_toe, _ = weights(u)
            mb.verts[vi] = to_rest(mb.verts[vi], w_toe)
    heel_p = np.array([prof["heel_u"], 0.0, prof["bottom"][0]])
    toe_p = np.array([prof["end_u"], 0.0, prof["bottom"][-1]])
    return {"heel": (foot, (foot_m @ np.append(heel_p, 1.0))[:3]),
            "toe": (toe, (toe_m @ np.append(toe_p, 1.0))[:3]),
            "length_m": float(prof["end_u"] - prof["heel_u"])}


# --- skirt and coat --------------------------------------------------------------------------------------------

def _hanging_garment(rest: Rest, H: float, floor_rest_z: float, hem_height: float, top_f: float,
                     flare: float, ease: float, slot: int) -> MeshBuilder:
    """A skirt (or a coat's lower part): a cone from the torso at ``top_f`` to a hem ``hem_height`` x H above the
    floor, skinned from the pelvis at the top to a blend of both thighs below, split by the side of the body."""
    mb = MeshBuilder()
    z_hip = float(np.mean([rest.head(f"{s}UpLeg")[2] for s in SIDES]))
    z_sh = float(np.mean([rest.head(f"{s}Arm")[2] for s in SIDES]))
    z_top = z_hip + top_f * (z_sh - z_hip)
    z_hem = floor_rest_z + hem_height * H
    # At rest the legs splay sideways (the CMU rest pose); the cone must enclose them at the hem.
    knee_x = [rest.head(f"{s}UpLeg")[0] + (rest.head(f"{s}Leg")[0] - rest.head(f"{s}UpLeg")[0])
              * (z_hip - z_hem) / max(1e-6, z_hip - rest.head(f"{s}Leg")[2]) for s in SIDES]
    splay = max(abs(k) for k in knee_x) + 0.055 * H
    chain = _spine_chain(rest)
    n_rings, n_around = 16, 28
    theta = 2 * np.pi * np.arange(n_around) / n_around
    pts = np.zeros((n_rings, n_around, 3))
    wts = []
    for i, z in enumerate(np.linspace(z_top, z_hem, n_rings)):
        f = (z - z_hip) / (z_sh - z_hip)
        w, d, off = _interp_table(TORSO, max(f, -0.1))
        t = (z_top - z) / (z_top - z_hem)
        half_w = (w + ease) * H + t ** 1.5 * max(0.0, splay - (w + ease) * H) + flare * H * t ** 2
        half_d = (d + ease) * H + flare * 0.8 * H * t ** 2
        cx = float(np.interp(z, [c[1] for c in chain], [rest.head(b)[0] for b, _ in chain]))
        cy = float(np.interp(z, [c[1] for c in chain], [rest.head(b)[1] for b, _ in chain]))
        # The share of the thighs grows from nothing at the waistband to all of it just above the hem, fast at
        # first: a flexed thigh's front pushes the cloth forward from just below the waist.
        g = float(smoothstep(z_top, z_hem + 0.06 * H, z)) ** 0.6
        row = []
        for j, th in enumerate(theta):
            # A squarer section than the torso's (exponent 2.2), so the hips never show through at 45 degrees.
            s_, c_ = np.sin(th), np.cos(th)
            x = cx + half_w * np.sign(s_) * abs(s_) ** (2 / GARMENT_EXPONENT)
            y = cy - off * H - half_d * np.sign(c_) * abs(c_) ** (2 / GARMENT_EXPONENT)
            # The front stands off the body over the upper thighs, where a swinging thigh pushes it.
            y -= GARMENT_FRONT_EASE * H * np.sin(np.pi * t) * max(c_, 0.0)
            pts[i, j] = [x, y, z]
            # Each side follows its own thigh; a narrow blend at the front and back centre lets the cloth
            # stretch as a sheet between the legs when one swings forward and the other back.
            lam = float(smoothstep(-GARMENT_SPLIT, GARMENT_SPLIT, np.sin(th)))
            base = _chain_weights(chain, z, BLEND_SPINE * H)
            ww = {k: v * (1 - g) for k, v in base.items()}
            ww["LeftUpLeg"] = g * lam
            ww["RightUpLeg"] = g * (1 - lam)
            row.append(ww)
        wts.append(row)
    mb.grid(pts, wts, slot, wrap=True)
    return mb


# --- the whole person ------------------------------------------------------------------------------------------

SLOTS = ("skin", "hair", "shirt", "trousers", "shoe_upper", "shoe_sole", "socks", "garment", "eye_white", "eye_dark",
         "lips")


def build_body(take: Take, outfit: Outfit, *, anthro: dict | None = None) -> Body:
    """Builds, dresses and skins the person for ``take`` (call before :func:`take.retime`).

    Parameters
    ----------
    take : Take
        The imported take, keys still at BVH frames.
    outfit : Outfit
        Clothing and colours.
    anthro : dict, optional
        The anthropometry table (default: read from the repository).

    Returns
    -------
    Body
        The skinned mesh objects, the stature, the floor height and the shoes' truth points.
    """
    anthro = anthro or load_anthropometry()
    rest = Rest(take.arm)
    H = stature(rest, anthro)
    cal = calibrate_feet(take, rest, H, anthro)
    material_list = mats.outfit_materials(outfit, take.name)
    slot = {name: i for i, name in enumerate(SLOTS)}
    mb = MeshBuilder()
    style, _ = leg_style(outfit)
    leg_rings = {}
    for side in SIDES:
        rings = _leg_rings(rest, side, H, style, slot)
        ids = mb.loft(rings, n_around=18)
        hip, ankle = rest.head(f"{side}UpLeg"), rest.head(f"{side}Foot")
        axis, total = unit(ankle - hip), np.linalg.norm(ankle - hip)
        # The rings from the hip joint to the ankle (the tube also reaches into the pelvis and the shoe).
        leg_rings[side] = [ids[k] for k, r in enumerate(rings) if -1e-6 <= (r.centre - hip) @ axis <= total + 1e-6]
    shirt_ease = 0.008 if outfit.clothing != "coat" else 0.02
    mb.loft(_torso_rings(rest, H, shirt_ease, slot, outfit), n_around=24)
    sleeve_mat = "garment" if outfit.clothing == "coat" else "shirt"
    sleeve_end = 1.95 if (outfit.sleeves == "long" or outfit.clothing == "coat") else 0.45
    arm_ease = 0.012 if outfit.clothing == "coat" else 0.004
    for side in SIDES:
        mb.loft(_arm_rings(rest, side, H, arm_ease, slot, sleeve_mat, sleeve_end), n_around=12)
    _head_and_hands(mb, rest, H, slot, outfit)
    shoe_points = {}
    for side in SIDES:
        shoe_points[side] = _shoe(mb, side, H, cal[side], slot)
    # The floor of an upright stance in rest coordinates: the straight legs hang below the hip joints (at rest the
    # CMU legs splay sideways, so their ankles sit higher than when standing).
    z_hip = float(np.mean([rest.head(f"{s}UpLeg")[2] for s in SIDES]))
    floor_rest_z = z_hip - H * (anthro["thigh"] + anthro["shank"]) - (anthro["ankle_height"] + SOLE_HEEL) * H
    floor_z, heel_low = _settle_floor(take, cal, shoe_points)
    objects = [mb.to_object(f"{take.name}_body", materials=material_list, armature=take.arm)]
    if outfit.clothing == "skirt":
        g = _hanging_garment(rest, H, floor_rest_z, 0.315, 0.26, flare=0.04, ease=0.018, slot=slot["garment"])
        objects.append(g.to_object(f"{take.name}_skirt", materials=material_list, armature=take.arm))
    elif outfit.clothing == "coat":
        g = _hanging_garment(rest, H, floor_rest_z, 0.22, 0.15, flare=0.045, ease=0.024, slot=slot["garment"])
        objects.append(g.to_object(f"{take.name}_coat", materials=material_list, armature=take.arm))
    top = max(np.array(mb.verts)[:, 2])
    standing = float(top - floor_rest_z)
    info = {"stature_from_legs_m": H, "shoe_length_m": shoe_points["Left"]["length_m"],
            "flat_frames": {s: cal[s]["flat_frames"] for s in SIDES},
            "ankle_above_floor_m": {s: cal[s]["ankle_z"] - cal["floor_z"] for s in SIDES}}
    info["floor_lowered_m"] = cal["floor_z"] - floor_z
    info["heel_low_percentile_m"] = heel_low
    return Body(objects=objects, stature_m=H, floor_z=floor_z, shoe_points=shoe_points,
                standing_height_m=standing, leg_rings=leg_rings, info=info)
