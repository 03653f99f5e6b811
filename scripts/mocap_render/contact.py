"""Floor contact of the toes: a shoe bends at the ball of the foot instead of sinking into the floor.

In: a placed walker (its take re-timed and its armature in scene space, floor at Z = 0) and its shoes' toe
points. Out: the take's toe-bone rotation keys changed where the front of the sole would go below the floor
(late stance, when the heel is up and the foot rolls over the ball): the toe bone is turned up about its own
joint, around the horizontal axis across the foot, just enough to put the front end of the sole on the floor.
Everything the truth reads (the toe point included) is posed from the changed keys, so truth and render agree.

The heel has no such joint; its shape (body.py: a short, bevelled heel) keeps it within about a centimetre of
the floor at heel strike, and the truth's ``extras.contact`` reports how low any sole point goes.
"""
from __future__ import annotations

import math

import numpy as np

import bpy
from bpy_extras import anim_utils

#: Below this height (metres) the toe is lifted back to the floor.
FLOOR_TOLERANCE_M = 0.0
#: The most a toe bone is bent up to meet the floor, degrees.
MAX_BEND_DEG = 35.0


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _lift_angle(head: np.ndarray, point: np.ndarray, axis: np.ndarray) -> float:
    """The smallest rotation about ``axis`` through ``head`` that brings ``point`` up to Z = 0."""
    lo, hi = 0.0, math.radians(MAX_BEND_DEG)
    z = lambda a: (head + _rotation(axis, a) @ (point - head))[2]  # noqa: E731
    if z(hi) < 0:
        return hi
    for _ in range(40):
        mid = (lo + hi) / 2
        if z(mid) < 0:
            lo = mid
        else:
            hi = mid
    return hi


def keep_toes_on_floor(walker) -> dict:
    """Turns the toe bones up wherever the sole's front end would be below the floor; returns counts per side."""
    arm = walker.take.arm
    scene = bpy.context.scene
    ad = arm.animation_data
    bag = anim_utils.action_get_channelbag_for_slot(ad.action, ad.action_slot)
    fixed = {}
    for side in ("Left", "Right"):
        bone, p_rest = walker.body.shoe_points[side]["toe"]
        path = f'pose.bones["{bone}"].rotation_euler'
        curves = sorted((fc for fc in bag.fcurves if fc.data_path == path), key=lambda fc: fc.array_index)
        if len(curves) != 3:
            raise RuntimeError(f"{arm.name}: {bone} has {len(curves)} rotation curves, expected 3")
        pb = arm.pose.bones[bone]
        mw = np.array(arm.matrix_world)
        mw_inv = np.linalg.inv(mw)
        count = 0
        for k in range(len(curves[0].keyframe_points)):
            t = curves[0].keyframe_points[k].co.x
            scene.frame_set(int(math.floor(t)), subframe=float(t - math.floor(t)))
            toe = walker.bone_point(bone, p_rest)
            if toe[2] >= FLOOR_TOLERANCE_M:
                continue
            head = walker.bone_point(bone)
            along = toe - head
            axis = np.cross(along, [0.0, 0.0, 1.0])
            if np.linalg.norm(axis) < 1e-9:
                continue
            if head[2] <= 0.0:
                # The ball itself is at the floor: bending the toe cannot lift its tip.
                continue
            # Turn the toes up (the axis' sign is arbitrary: take the sense that lifts the tip).
            if (head + _rotation(axis, 0.1) @ along)[2] < toe[2]:
                axis = -axis
            angle = _lift_angle(head, toe, axis)
            r_world = np.eye(4)
            r_world[:3, :3] = _rotation(axis, angle)
            r_world[:3, 3] = head - r_world[:3, :3] @ head
            posed = mw @ np.array(pb.matrix)
            new_arm = mw_inv @ r_world @ posed
            import mathutils

            prev = pb.rotation_euler.copy()
            pb.matrix = mathutils.Matrix(new_arm.tolist())
            e = pb.rotation_euler.copy()
            e.make_compatible(prev)
            for i, fc in enumerate(curves):
                fc.keyframe_points[k].co.y = e[i]
            count += 1
        for fc in curves:
            fc.update()
        fixed[side] = count
    return fixed
