"""A CMU walking take in Blender: import, clean-up, timing and the walking axis.

In: a BVH file of the CMU database (Hahne's MotionBuilder-friendly conversion: 120 fps, ``Zrotation Yrotation
Xrotation`` channels, BVH frame 0 a T-pose reference, ASF length units of 1/0.45 inch). Out: a :class:`Take`
holding the imported armature, its walking axis and speed (from the root's own displacement, never assumed),
and the key times re-scaled so that Blender frame ``i`` is output frame ``i`` at the output frame rate.

Resampling is by time: a key at BVH frame ``k`` (time ``(k - 1) / 120`` s after the first walking frame) moves
to Blender frame ``(time - start_s) * fps``. The keys stay LINEAR, so Blender frame ``i`` samples the take at
``start_s + i / fps`` exactly as a linear interpolation of the 120 fps data.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import bpy
from bpy_extras import anim_utils

#: One CMU ASF length unit (1/0.45 inch) in metres.
CMU_UNIT_M = 0.0254 / 0.45
#: Frame rate of the CMU BVH conversion.
TAKE_FPS = 120.0
#: Blender frame of the BVH's first motion line (the T-pose reference) when imported with ``frame_start=1``.
TPOSE_FRAME = 1
#: A sample further than this from its running median, and further than ``SPIKE_MADS`` robust deviations, is a
#: glitch of the source data (SOURCES.md lists them: toe and thumb flips of up to 180 degrees for a few frames).
SPIKE_MIN_DEG = 6.0
SPIKE_MIN_M = 0.02
SPIKE_MADS = 8.0
#: A foot is flat on the floor (mid-stance) where its ankle and ball both move slower than this, m/s.
FLAT_FOOT_SPEED = 0.12
#: Running-median window of the glitch filter, in 120 fps samples (75 ms: shorter than any real gait event).
SPIKE_WINDOW = 9


class TakeError(Exception):
    """A take that cannot be used, with a message naming the file."""


@dataclass
class Take:
    """An imported take, re-timed to the output frame rate."""

    path: Path
    name: str
    subject: str
    arm: object
    #: Seconds of walking in the take (after the T-pose frame).
    duration_s: float
    #: Unit vector of the walk in Blender world XY (before the armature is placed), from the root's displacement.
    walk_dir: np.ndarray
    #: Mean ground speed over the take, m/s.
    speed_m_s: float
    #: Glitch samples replaced by the running median, per channel kind.
    despiked: dict
    #: The rotation (4x4, about the horizontal axis across the walk) that makes the take's floor level, and the
    #: floor's slope it removed (degrees; positive: the floor rose along the walk).
    level: np.ndarray | None = None
    floor_slope_deg: float = 0.0


def _channelbag(arm):
    ad = arm.animation_data
    if ad is None or ad.action is None:
        raise TakeError(f"{arm.name}: the imported armature has no action")
    bag = anim_utils.action_get_channelbag_for_slot(ad.action, ad.action_slot)
    if bag is None or not list(bag.fcurves):
        raise TakeError(f"{arm.name}: the action has no F-curves")
    return bag


def _keys(fc) -> np.ndarray:
    co = np.zeros(2 * len(fc.keyframe_points), dtype=np.float64)
    fc.keyframe_points.foreach_get("co", co)
    return co.reshape(-1, 2)


def _running_median(x: np.ndarray, window: int) -> np.ndarray:
    half = window // 2
    padded = np.pad(x, half, mode="edge")
    stack = np.lib.stride_tricks.sliding_window_view(padded, window)
    return np.median(stack, axis=1)


def despike(values: np.ndarray, *, min_jump: float) -> tuple[np.ndarray, int]:
    """Replaces isolated glitches of one channel by its running median.

    Parameters
    ----------
    values : numpy.ndarray
        The channel's samples (degrees or metres).
    min_jump : float
        Smallest deviation from the running median that can be a glitch.

    Returns
    -------
    tuple
        ``(cleaned values, number of samples replaced)``.
    """
    med = _running_median(values, SPIKE_WINDOW)
    dev = values - med
    mad = 1.4826 * np.median(np.abs(dev)) + 1e-9
    bad = np.abs(dev) > max(min_jump, SPIKE_MADS * mad)
    out = values.copy()
    out[bad] = med[bad]
    return out, int(bad.sum())


def import_take(path: Path, *, name: str | None = None) -> Take:
    """Imports a CMU BVH take, removes its source glitches and measures its walking axis.

    Parameters
    ----------
    path : pathlib.Path
        The BVH file.
    name : str, optional
        Name of the armature object (default: the file stem).

    Returns
    -------
    Take
        The take; its keys are still at BVH frames (see :func:`retime`).

    Raises
    ------
    TakeError
        When the file is missing, is not a BVH Blender can read, lacks the CMU leg bones, or does not walk.
    """
    if not path.is_file():
        raise TakeError(f"{path}: no such file")
    before = set(bpy.data.objects)
    try:
        bpy.ops.import_anim.bvh(filepath=str(path), global_scale=CMU_UNIT_M, frame_start=TPOSE_FRAME,
                                use_fps_scale=False, update_scene_fps=False, update_scene_duration=False,
                                rotate_mode="NATIVE")
    except RuntimeError as e:
        raise TakeError(f"{path}: Blender cannot import this BVH: {e}") from e
    new = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if len(new) != 1:
        raise TakeError(f"{path}: expected one armature from the import, got {len(new)}")
    arm = new[0]
    arm.name = name or path.stem
    bones = set(arm.pose.bones.keys())
    needed = {f"{s}{b}" for s in ("Left", "Right") for b in ("UpLeg", "Leg", "Foot", "ToeBase")} | {"Hips", "Head"}
    if not needed <= bones:
        raise TakeError(f"{path}: not a CMU skeleton, missing bones {sorted(needed - bones)}")
    despiked = _despike_action(arm)
    # The T-pose reference frame is not part of the walk: drop it, so the first key is the first walking sample.
    bag = _channelbag(arm)
    for fc in bag.fcurves:
        k = fc.keyframe_points
        if len(k) and abs(k[0].co.x - TPOSE_FRAME) < 1e-6:
            k.remove(k[0], fast=True)
        for kp in k:
            kp.interpolation = "LINEAR"
        fc.update()
    first, last = _key_range(arm)
    duration = (last - first) / TAKE_FPS
    root = _root_track(arm, first, last)
    disp = root[-1, :2] - root[0, :2]
    if np.linalg.norm(disp) < 1.0:
        raise TakeError(f"{path}: the root moves only {np.linalg.norm(disp):.2f} m; not a walk across")
    # Principal axis of the root's ground track, signed by its displacement.
    xy = root[:, :2] - root[:, :2].mean(axis=0)
    _, _, vt = np.linalg.svd(xy, full_matrices=False)
    axis = vt[0] / np.linalg.norm(vt[0])
    if axis @ disp < 0:
        axis = -axis
    steps = np.linalg.norm(np.diff(root[:, :2], axis=0), axis=1)
    subject = path.stem.split("_")[1] if path.stem.count("_") >= 2 else path.stem
    take = Take(path=path, name=arm.name, subject=subject, arm=arm, duration_s=duration, walk_dir=axis,
                speed_m_s=float(steps.sum() / duration), despiked=despiked)
    take.level = level_floor(take, first, last)
    return take


def flat_foot_frames(arm, first: float, last: float) -> dict:
    """Per side, the frames where the foot is flat on the floor and its ankle and ball positions there.

    Returns
    -------
    dict
        ``{"Left": {"frames": [...], "ankle": n x 3, "ball": n x 3}, "Right": ...}`` in world coordinates.
    """
    scene = bpy.context.scene
    frames = list(range(int(math.ceil(first)), int(last) + 1))
    pos = {f"{s}{b}": [] for s in ("Left", "Right") for b in ("Foot", "ToeBase")}
    for f in frames:
        scene.frame_set(f)
        mw = arm.matrix_world
        for name in pos:
            pos[name].append(np.array(mw @ arm.pose.bones[name].head))
    out = {}
    for side in ("Left", "Right"):
        a, b = np.array(pos[f"{side}Foot"]), np.array(pos[f"{side}ToeBase"])
        va = np.linalg.norm(np.gradient(a[:, :2], axis=0), axis=1) * TAKE_FPS
        vb = np.linalg.norm(np.gradient(b[:, :2], axis=0), axis=1) * TAKE_FPS
        flat = np.flatnonzero((va < FLAT_FOOT_SPEED) & (vb < FLAT_FOOT_SPEED))
        out[side] = {"frames": [frames[k] for k in flat], "ankle": a[flat], "ball": b[flat]}
    return out


def level_floor(take: Take, first: float, last: float) -> np.ndarray:
    """Levels a take whose floor was not: fits the flat-foot ankle and ball heights as one slope along the
    walk (with an intercept per joint and foot), and turns the armature about the horizontal axis across the
    walk to remove it. Some CMU takes rise or fall by up to 5 cm over the 4 m walk.

    Returns
    -------
    numpy.ndarray
        The 4x4 levelling rotation, already applied to the armature object.
    """
    import mathutils

    flat = flat_foot_frames(take.arm, first, last)
    rows, zs = [], []
    for k, (side, joint) in enumerate((s, j) for s in ("Left", "Right") for j in ("ankle", "ball")):
        pts = flat[side][joint]
        for p in pts:
            row = np.zeros(5)
            row[k] = 1.0
            row[4] = p[:2] @ take.walk_dir
            rows.append(row)
            zs.append(p[2])
    if len(rows) < 20:
        raise TakeError(f"{take.path}: the feet are flat on the floor in too few frames ({len(rows)})")
    slope = float(np.linalg.lstsq(np.array(rows), np.array(zs), rcond=None)[0][4])
    across = np.array([-take.walk_dir[1], take.walk_dir[0], 0.0])
    angle = -math.atan(slope)
    # Rotating about `across` (walk x up turned to the left) by +angle raises points ahead along the walk.
    rot = np.array(mathutils.Matrix.Rotation(angle, 4, mathutils.Vector(across)))
    ahead = rot[:3, :3] @ np.append(take.walk_dir, 0.0)
    if ahead[2] * slope > 0:
        rot = np.array(mathutils.Matrix.Rotation(-angle, 4, mathutils.Vector(across)))
    take.arm.matrix_world = mathutils.Matrix(rot.tolist())
    bpy.context.view_layer.update()
    take.floor_slope_deg = math.degrees(math.atan(slope))
    return rot


def _despike_action(arm) -> dict:
    counts = {"rotation_deg": 0, "location_m": 0}
    for fc in _channelbag(arm).fcurves:
        co = _keys(fc)
        if len(co) < SPIKE_WINDOW:
            continue
        # The T-pose sample is left alone (it is removed afterwards).
        body = co[1:, 1]
        if "rotation_euler" in fc.data_path:
            cleaned, n = despike(np.degrees(body), min_jump=SPIKE_MIN_DEG)
            co[1:, 1] = np.radians(cleaned)
            counts["rotation_deg"] += n
        elif "location" in fc.data_path:
            cleaned, n = despike(body, min_jump=SPIKE_MIN_M)
            co[1:, 1] = cleaned
            counts["location_m"] += n
        else:
            continue
        fc.keyframe_points.foreach_set("co", co.ravel())
        fc.update()
    return counts


def key_frame_range(take: Take) -> tuple[float, float]:
    """First and last Blender frame that carries a key (after :func:`retime`, in output frames)."""
    return _key_range(take.arm)


def _key_range(arm) -> tuple[float, float]:
    lo, hi = math.inf, -math.inf
    for fc in _channelbag(arm).fcurves:
        xs = _keys(fc)[:, 0]
        if len(xs):
            lo, hi = min(lo, xs.min()), max(hi, xs.max())
    return lo, hi


def _root_track(arm, first: float, last: float) -> np.ndarray:
    scene = bpy.context.scene
    out = []
    for f in range(int(math.ceil(first)), int(last) + 1):
        scene.frame_set(f)
        out.append(np.array(arm.matrix_world @ arm.pose.bones["Hips"].head))
    return np.array(out)


def retime(take: Take, *, fps: float, start_s: float) -> None:
    """Moves every key so that Blender frame ``i`` samples the take at ``start_s + i / fps`` seconds.

    Parameters
    ----------
    take : Take
        The take (its keys at BVH frames, as imported).
    fps : float
        Output frame rate.
    start_s : float
        Take time of output frame 0, seconds after the first walking sample (may be negative: the walker then
        stands in its first pose until the take starts; callers keep such frames out of view).
    """
    first, _ = _key_range(take.arm)
    scale = fps / TAKE_FPS
    for fc in _channelbag(take.arm).fcurves:
        co = _keys(fc)
        co[:, 0] = (co[:, 0] - first) * scale - start_s * fps
        fc.keyframe_points.foreach_set("co", co.ravel())
        for kp in fc.keyframe_points:
            kp.interpolation = "LINEAR"
        fc.update()
