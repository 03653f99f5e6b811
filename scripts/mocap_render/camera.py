"""The side-on camera: placement, Blender camera data and the pinhole projection used for the truth.

In: distance from the walking line, height, lens (mm on a 36 mm wide sensor), the point it looks at, the image
size. Out: a :class:`View` that creates the Blender camera and projects scene points to pixels exactly as Blender
renders them (x right, y down, origin at the top-left corner of the image, pixel ``i`` covering ``[i, i+1)``;
checked against ``bpy_extras.object_utils.world_to_camera_view`` when the camera is built).

The camera stands at ``(x, -distance, height)`` and looks at ``(x, 0, target_height)``: straight along +Y,
pitched down (or up) towards the target, never rolled. Image right is scene +X.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import bpy

#: The sensor width every camera is given (the focal length in pixels is ``lens * width / SENSOR_MM``).
SENSOR_MM = 36.0


@dataclass
class View:
    """A pinhole camera looking across the walking line."""

    width: int
    height: int
    lens_mm: float
    distance: float
    cam_height: float
    target_height: float
    x: float = 0.0

    @property
    def f_px(self) -> float:
        return self.lens_mm * self.width / SENSOR_MM

    @property
    def pitch(self) -> float:
        """Downward tilt of the optical axis, radians (negative: looking up)."""
        return math.atan2(self.cam_height - self.target_height, self.distance)

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, -self.distance, self.cam_height])

    def world_from_camera(self) -> np.ndarray:
        """3x3 rotation whose columns are the camera's right, up and backward (-view) axes in the scene."""
        p = self.pitch
        fwd = np.array([0.0, math.cos(p), -math.sin(p)])
        right = np.array([1.0, 0.0, 0.0])
        up = np.cross(right, fwd)
        return np.column_stack([right, up, -fwd])

    def project(self, pts) -> np.ndarray:
        """Scene points (n x 3) to pixels (n x 2) and depth along the view (n,), as ``(px, depth)``."""
        pts = np.atleast_2d(np.asarray(pts, dtype=float))
        cam = (pts - self.position) @ self.world_from_camera()
        depth = -cam[:, 2]
        u = self.width / 2 + self.f_px * cam[:, 0] / depth
        v = self.height / 2 - self.f_px * cam[:, 1] / depth
        return np.column_stack([u, v]), depth

    def half_width_at(self, y: float) -> float:
        """Half the width of the field of view on the floor plane's line ``Y = y`` (metres, with margin)."""
        depth = self.distance + y
        return 1.15 * depth * (self.width / 2) / self.f_px / max(0.2, math.cos(self.pitch))

    def metres_per_px_at(self, y: float) -> float:
        return (self.distance + y) / self.f_px

    def build(self):
        """Creates the Blender camera object and makes it the scene's camera; checks the projection."""
        import mathutils
        from bpy_extras.object_utils import world_to_camera_view

        data = bpy.data.cameras.new("camera")
        data.type = "PERSP"
        data.sensor_fit = "HORIZONTAL"
        data.sensor_width = SENSOR_MM
        data.lens = self.lens_mm
        data.clip_start = 0.05
        data.clip_end = 200.0
        obj = bpy.data.objects.new("camera", data)
        bpy.context.scene.collection.objects.link(obj)
        m = mathutils.Matrix.Identity(4)
        r = self.world_from_camera()
        for i in range(3):
            for j in range(3):
                m[i][j] = r[i, j]
        m.translation = mathutils.Vector(self.position)
        obj.matrix_world = m
        scene = bpy.context.scene
        scene.camera = obj
        scene.render.resolution_x, scene.render.resolution_y = self.width, self.height
        scene.render.resolution_percentage = 100
        scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
        bpy.context.view_layer.update()
        probe = np.array([[0.3, 0.2, 1.1], [-1.2, 1.5, 0.1], [2.0, -0.5, 1.7]]) + [self.x, 0, 0]
        mine, _ = self.project(probe)
        for p, q in zip(probe, mine):
            ndc = world_to_camera_view(scene, obj, mathutils.Vector(p))
            theirs = np.array([ndc.x * self.width, (1 - ndc.y) * self.height])
            if np.abs(theirs - q).max() > 1e-3:
                raise RuntimeError(f"camera projection disagrees with Blender's: {q} vs {theirs}")
        return obj

    def meta(self) -> dict:
        """The camera for meta.json."""
        r = self.world_from_camera()
        return {"type": "perspective", "position_m": self.position.round(6).tolist(),
                "world_from_camera": r.round(9).tolist(),
                "rotation_note": "columns: camera right, up and backward (it looks along minus the third) in the "
                                 "scene frame (X along the walking line, Y away from the camera, Z up)",
                "pitch_down_deg": math.degrees(self.pitch), "lens_mm": self.lens_mm, "sensor_width_mm": SENSOR_MM,
                "f_px": self.f_px, "cx_px": self.width / 2, "cy_px": self.height / 2,
                "distance_m": self.distance, "height_m": self.cam_height, "target_height_m": self.target_height}
