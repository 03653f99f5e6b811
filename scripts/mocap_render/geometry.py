"""Mesh building blocks for the rendered bodies and props: lofted tubes, ellipsoid caps and skin weights.

In: centre lines, cross-section sizes and per-ring bone weights, all as numpy arrays in the armature's rest
space (metres, Z up). Out: a :class:`MeshBuilder` that accumulates vertices, faces, a material slot per face and
per-vertex bone weights, and turns them into one Blender mesh object (vertex groups plus an Armature modifier).

A loft ring is a superellipse ``|a/A|^e + |b/B|^e = 1`` around its centre, in the plane spanned by the ring's
``fwd`` and ``lat`` unit vectors; ``e = 2`` is an ellipse, larger values square it off (shoe soles).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import bmesh
import bpy

from .materials import REST_ATTRIBUTE


def smoothstep(e0: float, e1: float, x):
    """0 below ``e0``, 1 above ``e1``, a cubic Hermite ramp between (works on arrays)."""
    t = np.clip((np.asarray(x, dtype=float) - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def frame_from(axis, fwd_hint) -> tuple[np.ndarray, np.ndarray]:
    """Unit ``fwd`` and ``lat`` vectors perpendicular to ``axis``, ``fwd`` as close to ``fwd_hint`` as possible."""
    a = unit(axis)
    f = np.asarray(fwd_hint, dtype=float)
    f = unit(f - (f @ a) * a)
    return f, np.cross(a, f)


@dataclass
class Ring:
    """One cross-section of a loft."""

    centre: np.ndarray
    fwd: np.ndarray
    lat: np.ndarray
    half_fwd: float
    half_lat: float
    weights: dict
    #: Extra shift along ``fwd`` of the ring's centre.
    offset_fwd: float = 0.0
    #: Superellipse exponent.
    exponent: float = 2.0
    #: Material slot of the faces between this ring and the next.
    material: int = 0


@dataclass
class MeshBuilder:
    """Accumulates one mesh: vertices, faces, material per face and bone weights per vertex."""

    verts: list = field(default_factory=list)
    faces: list = field(default_factory=list)
    face_mat: list = field(default_factory=list)
    weights: list = field(default_factory=list)

    def add_vert(self, p, weights: dict) -> int:
        self.verts.append(np.asarray(p, dtype=float))
        self.weights.append(dict(weights))
        return len(self.verts) - 1

    def add_face(self, idx, material: int):
        self.faces.append(tuple(idx))
        self.face_mat.append(material)

    def loft(self, rings: list[Ring], *, n_around: int = 16, cap_start: bool = True, cap_end: bool = True,
             start_angle: float = 0.0) -> list[list[int]]:
        """Adds a closed tube through ``rings``; returns the vertex indices of every ring.

        Parameters
        ----------
        rings : list of Ring
            Cross-sections, in order along the tube.
        n_around : int
            Vertices per ring.
        cap_start, cap_end : bool
            Close the first / last ring with a fan around its centre.
        start_angle : float
            Angle (radians) of the first vertex of each ring, from ``fwd`` towards ``lat``.

        Returns
        -------
        list of list of int
            The vertex indices of each ring.
        """
        theta = start_angle + 2.0 * np.pi * np.arange(n_around) / n_around
        c, s = np.cos(theta), np.sin(theta)
        idx = []
        for r in rings:
            e = 2.0 / r.exponent
            a = np.sign(c) * np.abs(c) ** e * r.half_fwd
            b = np.sign(s) * np.abs(s) ** e * r.half_lat
            centre = r.centre + r.offset_fwd * r.fwd
            pts = centre + np.outer(a, r.fwd) + np.outer(b, r.lat)
            idx.append([self.add_vert(p, r.weights) for p in pts])
        for k in range(len(rings) - 1):
            r0, r1 = idx[k], idx[k + 1]
            for j in range(n_around):
                jn = (j + 1) % n_around
                self.add_face((r0[j], r0[jn], r1[jn], r1[j]), rings[k].material)
        for cap, ring, flip in ((cap_start, 0, True), (cap_end, -1, False)):
            if not cap:
                continue
            r = rings[ring]
            centre = self.add_vert(r.centre + r.offset_fwd * r.fwd, r.weights)
            ids = idx[ring]
            for j in range(n_around):
                jn = (j + 1) % n_around
                tri = (centre, ids[jn], ids[j]) if flip else (centre, ids[j], ids[jn])
                self.add_face(tri, r.material)
        return idx

    def grid(self, points: np.ndarray, weights: list, material: int, *, wrap: bool, close_top: bool = False):
        """Adds a quad grid of ``points`` (rows x cols x 3); ``wrap`` joins the last column to the first.

        Parameters
        ----------
        points : numpy.ndarray
            Vertex positions, rows x cols x 3.
        weights : list of list of dict
            Bone weights per vertex, rows x cols.
        material : int
            Material slot of every face.
        wrap : bool
            Whether the columns close around (a tube or a sphere).
        close_top : bool
            Fan the last row into a single vertex at its centroid (the pole of a cap).
        """
        rows, cols, _ = points.shape
        ids = [[self.add_vert(points[i, j], weights[i][j]) for j in range(cols)] for i in range(rows)]
        last = cols if wrap else cols - 1
        for i in range(rows - 1):
            for j in range(last):
                jn = (j + 1) % cols
                self.add_face((ids[i][j], ids[i][jn], ids[i + 1][jn], ids[i + 1][j]), material)
        if close_top:
            pole = self.add_vert(points[-1].mean(axis=0), weights[-1][0])
            for j in range(last):
                jn = (j + 1) % cols
                self.add_face((ids[-1][j], ids[-1][jn], pole), material)

    def to_object(self, name: str, *, materials: list, armature=None, preserve_volume: bool = True):
        """Creates the Blender mesh object, smooth shaded, skinned to ``armature`` when given.

        Parameters
        ----------
        name : str
            Object and mesh name.
        materials : list of bpy.types.Material
            One per material slot.
        armature : bpy.types.Object, optional
            The armature to deform with (vertex groups named after its bones, Armature modifier).
        preserve_volume : bool
            Dual-quaternion skinning, so bent knees and elbows keep their thickness.

        Returns
        -------
        bpy.types.Object
            The new object, linked to the scene's collection.
        """
        mesh = bpy.data.meshes.new(name)
        verts = np.array(self.verts, dtype=np.float32)
        mesh.from_pydata(verts.tolist(), [], [list(f) for f in self.faces])
        mesh.update()
        # Consistent outward normals (the lofts and caps are wound either way).
        bm = bmesh.new()
        bm.from_mesh(mesh)
        bmesh.ops.recalc_face_normals(bm, faces=bm.faces)
        bm.to_mesh(mesh)
        bm.free()
        # Rest positions for the materials' textures, so patterns stick to the deforming cloth.
        rest = mesh.attributes.new(REST_ATTRIBUTE, "FLOAT_VECTOR", "POINT")
        rest.data.foreach_set("vector", verts.ravel())
        mesh.polygons.foreach_set("material_index", np.array(self.face_mat, dtype=np.int32))
        mesh.polygons.foreach_set("use_smooth", np.ones(len(self.faces), dtype=bool))
        for m in materials:
            mesh.materials.append(m)
        obj = bpy.data.objects.new(name, mesh)
        bpy.context.scene.collection.objects.link(obj)
        if armature is not None:
            groups = {}
            for vi, w in enumerate(self.weights):
                total = sum(w.values())
                for bone, val in w.items():
                    if val <= 1e-4:
                        continue
                    g = groups.get(bone)
                    if g is None:
                        g = groups[bone] = obj.vertex_groups.new(name=bone)
                    g.add([vi], val / total, "REPLACE")
            mod = obj.modifiers.new("Armature", "ARMATURE")
            mod.object = armature
            mod.use_deform_preserve_volume = preserve_volume
            obj.parent = armature
        return obj
