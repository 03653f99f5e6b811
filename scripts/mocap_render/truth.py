"""Ground truth of a rendered walker: 2-D joints, sagittal angles, visibility, silhouette, gait events.

In: a placed walker (armature, body, shoe points), the :class:`camera.View`, the output frame count and rate.
Out: the per-frame records of ``truth.json`` (format ``gaitcap.truth``, the fields of ``capture.json`` per
CONVENTIONS.md plus ``visible``), heel strikes and toe-offs per leg, the subject block, and a binary mask.

- Joints: ``hip``, ``knee``, ``ankle`` are the heads of the take's ``UpLeg``, ``Leg`` and ``Foot`` bones (the
  joint centres); ``heel`` and ``toe`` are the shoe's truth points (body.py: hindmost point of the heel and front
  end of the sole, both at the bottom of the sole), carried by their bones. Left/right are the take's own
  ``Left*`` / ``Right*`` bones. All are projected through the camera.
- Angles: exactly the formulas of CONVENTIONS.md (``src/angles.rs``) on the projected joints, in the walker's
  own sagittal frame (x mirrored for a right-to-left walk).
- ``pelvis_px``: the projected midpoint of the hip joints. ``pelvis_rotation_deg``: the angle of the left->right
  hip line about the vertical, from the walker's right-hand direction, positive when the right hip is forward.
- ``visible``: every vertex of the walker's meshes inside the image. The mask is the walker's own triangles
  rasterised (nothing else in the scene hides them in this set: distractors pass behind).
- Events, on the take's own 120 Hz samples: a heel strike is where the heel point, coming down from swing, first
  gets within :data:`EVENT_HEIGHT_M` of its lowest height in the stance that follows; a toe-off is where the toe
  point last is within that height of its stance minimum before it rises into swing. Times are fractional
  output frames.
"""
from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

import bpy

from .take import TAKE_FPS

#: Height above its stance minimum at which a heel strike / toe-off is timed (metres).
EVENT_HEIGHT_M = 0.006
#: A foot point is in swing when it is at least this high above its stance minimum (metres).
SWING_HEIGHT_M = 0.04
#: Decimals of the stored pixel coordinates.
PX_DIGITS = 4
#: Points per leg contour (hip to ankle), as in the synthetic walker's truth.
CONTOUR_POINTS = 9
SIDES = (("Left", "left"), ("Right", "right"))


def segment_angle(a, b, direction: int) -> float:
    d = np.subtract(b, a)
    return math.degrees(math.atan2(direction * d[0], d[1]))


def wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def leg_angles(j: dict, direction: int) -> tuple[float, float, float]:
    """Hip, knee and ankle angles (degrees) from 2-D joints, CONVENTIONS.md."""
    thigh = segment_angle(j["hip"], j["knee"], direction)
    shank = segment_angle(j["knee"], j["ankle"], direction)
    foot = np.subtract(j["toe"], j["ankle"])
    elevation = math.degrees(math.atan2(-foot[1], direction * foot[0]))
    return thigh, wrap(thigh - shank), wrap(elevation - shank)


class Walker:
    """A placed walker: its armature, body and the walking direction in the scene (+1 along +X, -1 along -X)."""

    def __init__(self, take, body, direction: int, leg_rings: dict | None = None):
        self.take = take
        self.body = body
        self.direction = direction
        self.leg_rings = leg_rings or {}
        self.rest_inv = {b.name: np.linalg.inv(np.array(b.matrix_local)) for b in take.arm.data.bones}

    def bone_point(self, bone: str, p_rest=None) -> np.ndarray:
        """World position of a bone's head, or of a rest-space point the bone carries."""
        arm = self.take.arm
        pb = arm.pose.bones[bone]
        mw = np.array(arm.matrix_world)
        if p_rest is None:
            return (mw @ np.append(np.array(pb.head), 1.0))[:3]
        return (mw @ np.array(pb.matrix) @ self.rest_inv[bone] @ np.append(p_rest, 1.0))[:3]

    def joints_3d(self) -> dict:
        out = {}
        for bone_side, side in SIDES:
            pts = {"hip": self.bone_point(f"{bone_side}UpLeg"), "knee": self.bone_point(f"{bone_side}Leg"),
                   "ankle": self.bone_point(f"{bone_side}Foot")}
            for name in ("heel", "toe"):
                bone, p = self.body.shoe_points[bone_side][name]
                pts[name] = self.bone_point(bone, p)
            out[side] = pts
        return out

    def mesh_points(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(world vertices, triangles) of every mesh of the walker, as deformed now."""
        deps = bpy.context.evaluated_depsgraph_get()
        out = []
        for obj in self.body.objects:
            ev = obj.evaluated_get(deps)
            mesh = ev.to_mesh()
            n = len(mesh.vertices)
            co = np.zeros(3 * n, dtype=np.float64)
            mesh.vertices.foreach_get("co", co)
            co = co.reshape(-1, 3)
            mesh.calc_loop_triangles()
            tris = np.zeros(3 * len(mesh.loop_triangles), dtype=np.int64)
            mesh.loop_triangles.foreach_get("vertices", tris)
            mw = np.array(ev.matrix_world)
            world = co @ mw[:3, :3].T + mw[:3, 3]
            out.append((world, tris.reshape(-1, 3)))
            ev.to_mesh_clear()
        return out


def frame_record(walker: Walker, view, index: int) -> tuple[dict, np.ndarray | None, bool]:
    """The truth record of the current frame, the walker's projected triangles and whether it is in view."""
    j3 = walker.joints_3d()
    d = walker.direction
    legs = {}
    for side in ("left", "right"):
        px, _ = view.project(np.array([j3[side][k] for k in ("hip", "knee", "ankle", "heel", "toe")]))
        # Joints to 1e-4 px (far below what is measured) and the angles from the rounded joints, so that the
        # stored angles are exactly the CONVENTIONS formulas of the stored joints.
        joints = {k: [round(float(v), PX_DIGITS) for v in px[i]]
                  for i, k in enumerate(("hip", "knee", "ankle", "heel", "toe"))}
        hip, knee, ankle = leg_angles(joints, d)
        legs[side] = {"hip_deg": hip, "knee_deg": knee, "ankle_deg": ankle, "confidence": 1.0,
                      "joints_px": joints}
    pelvis, _ = view.project((j3["left"]["hip"] + j3["right"]["hip"]) / 2)
    hip_line = j3["right"]["hip"] - j3["left"]["hip"]
    fwd = np.array([float(d), 0.0])
    right = np.array([0.0, -float(d)])
    rot = math.degrees(math.atan2(hip_line[:2] @ fwd, hip_line[:2] @ right))
    meshes = walker.mesh_points()
    tri_px = []
    inside = True
    for world, tris in meshes:
        px, depth = view.project(world)
        if (depth <= 0).any():
            inside = False
        ok = (px[:, 0] >= 0) & (px[:, 0] <= view.width) & (px[:, 1] >= 0) & (px[:, 1] <= view.height)
        inside = inside and bool(ok.all())
        tri_px.append(px[tris])
    record = {"index": index, "pelvis_px": [round(float(v), PX_DIGITS) for v in pelvis[0]],
              "pelvis_rotation_deg": round(rot, PX_DIGITS), "legs": legs,
              "contours": _contours(walker, view), "visible": inside}
    return record, np.concatenate(tri_px), inside


def _contours(walker: Walker, view) -> dict:
    """Front and back outline of each leg (hip to ankle) from the leg tube's posed rings, and no body outline."""
    out = {"left_leg": {"front": [], "back": []}, "right_leg": {"front": [], "back": []}, "body": []}
    if not walker.leg_rings:
        return out
    obj = walker.body.objects[0]
    deps = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(deps)
    mesh = ev.to_mesh()
    co = np.zeros(3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", co)
    ev.to_mesh_clear()
    mw = np.array(ev.matrix_world)
    world = co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3]
    d = walker.direction
    for bone_side, side in SIDES:
        rings = walker.leg_rings[bone_side]
        pick = np.linspace(0, len(rings) - 1, CONTOUR_POINTS).round().astype(int)
        front, back = [], []
        for k in pick:
            px, _ = view.project(world[rings[k]])
            # The outline points are the ring's extremes across the leg (forward-most and back-most in x).
            fx = d * px[:, 0]
            front.append([round(float(v), PX_DIGITS) for v in px[int(np.argmax(fx))]])
            back.append([round(float(v), PX_DIGITS) for v in px[int(np.argmin(fx))]])
        out[f"{side}_leg"] = {"front": front, "back": back}
    return out


def rasterise(tri_px: np.ndarray, width: int, height: int) -> Image.Image:
    """A binary mask (0/255) of projected triangles."""
    img = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(img)
    # Pixel i covers [i, i + 1); PIL fills by pixel centre, so move the vertices half a pixel.
    shifted = tri_px - 0.5
    for tri in shifted:
        draw.polygon([tuple(p) for p in tri], fill=255)
    return img


def foot_heights(walker: Walker, fps: float, start_s: float, duration_s: float) -> dict:
    """Heel and toe point heights (metres above the floor) at every 120 Hz sample of the take.

    Returns ``{"t_frames": output-frame times, "left": {"heel": z, "toe": z}, "right": ...}``.
    """
    scene = bpy.context.scene
    n = int(math.floor(duration_s * TAKE_FPS)) + 1
    times = (np.arange(n) / TAKE_FPS - start_s) * fps
    out = {"t_frames": times, "left": {"heel": [], "toe": []}, "right": {"heel": [], "toe": []}}
    for t in times:
        f = math.floor(t)
        scene.frame_set(int(f), subframe=float(t - f))
        for bone_side, side in SIDES:
            for name in ("heel", "toe"):
                bone, p = walker.body.shoe_points[bone_side][name]
                out[side][name].append(walker.bone_point(bone, p)[2])
    for _, side in SIDES:
        for name in ("heel", "toe"):
            out[side][name] = np.array(out[side][name])
    return out


def _crossings(t, z, *, down: bool) -> list[float]:
    """Heel strikes (``down``: first sample near the stance minimum after a swing) or toe-offs (last one before)."""
    lo = np.min(z)
    events = []
    in_swing = z > lo + SWING_HEIGHT_M
    # Stance intervals: maximal runs between swings.
    k = 0
    n = len(z)
    while k < n:
        if in_swing[k]:
            k += 1
            continue
        j = k
        while j < n and not in_swing[j]:
            j += 1
        seg = slice(k, j)
        m = z[seg].min()
        thr = m + EVENT_HEIGHT_M
        idx = np.arange(k, j)
        near = idx[z[seg] <= thr]
        if down and k > 0:
            i = near[0]
            if i > 0:
                events.append(float(np.interp(thr, [z[i], z[i - 1]], [t[i], t[i - 1]])))
        if not down and j < n:
            i = near[-1]
            if i + 1 < n:
                events.append(float(np.interp(thr, [z[i], z[i + 1]], [t[i], t[i + 1]])))
        k = j
    return events


def gait_events(heights: dict) -> dict:
    """Heel strikes and toe-offs per leg, in output frames (all of the take, not only the clip)."""
    t = heights["t_frames"]
    return {kind: {side: _crossings(t, heights[side][pt], down=kind == "heel_strikes")
                   for side in ("left", "right")}
            for kind, pt in (("heel_strikes", "heel"), ("toe_offs", "toe"))}


def contact_stats(heights: dict, frames: int) -> dict:
    """How well the shoes meet the floor over the clip: lowest sole point and the stance heights."""
    t = heights["t_frames"]
    clip = (t >= -0.5) & (t <= frames - 0.5)
    lows = {side: np.minimum(heights[side]["heel"], heights[side]["toe"])[clip] for side in ("left", "right")}
    return {"min_sole_height_m": float(min(v.min() for v in lows.values())),
            "max_heel_min_per_side_m": {s: float(heights[s]["heel"][clip].min()) for s in ("left", "right")},
            "max_toe_min_per_side_m": {s: float(heights[s]["toe"][clip].min()) for s in ("left", "right")}}


def subject(records: list, walker: Walker, view, events: dict, fps: float, y_depth: float) -> dict:
    """The subject block: direction, standing height in px at the walker's depth, velocity, gait period."""
    vis = [r for r in records if r["visible"]] or records
    idx = np.array([r["index"] for r in vis], dtype=float)
    xs = np.array([r["pelvis_px"][0] for r in vis])
    velocity = float(np.polyfit(idx, xs, 1)[0]) if len(vis) > 1 else 0.0
    h = walker.body.standing_height_m
    # A standing person's height in pixels: a vertical segment at the walker's depth, under the mean pelvis.
    top_bottom, _ = view.project(np.array([[0.0, y_depth, 0.0], [0.0, y_depth, h]]))
    height_px = float(abs(top_bottom[0, 1] - top_bottom[1, 1]))
    periods = [b - a for side in ("left", "right") for a, b in zip(events["heel_strikes"][side],
                                                                   events["heel_strikes"][side][1:])]
    return {"direction": walker.direction, "height_px": height_px, "height_m": h,
            "velocity_px_per_frame": velocity, "gait_period_frames": float(np.mean(periods)) if periods else 0.0}
