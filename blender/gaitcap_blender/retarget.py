"""Puts a capture's walk on the selected armature through ``gaitcap retarget``.

In: an armature object in the scene (the user's rig, any rest pose and naming gaitcap maps: Mixamo, Rigify,
UE5, SMPL, CMU, or a TOML bone map) and a capture's ``capture.json``.

Out: the rig animated by the walk, as a new action on the rig itself (its meshes follow through their
Armature modifiers); the scene's rate and frame range set to the capture's.

How: a copy of the rig with its object transform applied (so gaitcap sees it upright in world metres, whatever
the object's rotation and scale, e.g. a Mixamo FBX's 90 degrees and 0.01) is written as GLB by Blender's glTF
exporter (rest pose, no animation), ``gaitcap retarget`` writes the walk on it as GLB, that is imported with
exact timing (``gltf_to_fbx.import_gltf``), and its action is moved onto the rig: pose rotations are relative
to each bone's rest and carry over as they are; pose locations are divided by the rig's object scale, which
the copy had applied. The copy, the temporary files and the imported armature are removed.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import bpy

from . import gltf_to_fbx
from .capture_scene import read_capture
from .runner import AddonError, run_gaitcap

#: gaitcap retarget's ``--preset`` values (``auto`` tries them all, then the hierarchy).
PRESETS = ("auto", "mixamo", "rigify", "ue5", "smpl", "cmu")
#: How far from uniform the rig's object scale may be (relative).
UNIFORM_SCALE_TOLERANCE = 1e-4


def uniform_scale(rig) -> float:
    """The rig object's world scale, which must be the same along every axis."""
    sx, sy, sz = rig.matrix_world.to_scale()
    if max(sx, sy, sz) - min(sx, sy, sz) > UNIFORM_SCALE_TOLERANCE * max(abs(sx), abs(sy), abs(sz)):
        raise AddonError(f"{rig.name} is scaled by {sx:.4g}, {sy:.4g}, {sz:.4g}: retargeting needs the same scale "
                         "on every axis (apply the scale first: Object > Apply > Scale)")
    return float(sx)


def export_rig(context, rig, path: Path) -> None:
    """Writes a copy of ``rig`` with its object transform applied as a GLB (rest pose, no animation)."""
    copy = rig.copy()
    copy.data = rig.data.copy()
    copy.animation_data_clear()
    context.scene.collection.objects.link(copy)
    copy.parent = None
    copy.matrix_world = rig.matrix_world.copy()
    try:
        for obj in context.view_layer.objects:
            obj.select_set(obj is copy)
        context.view_layer.objects.active = copy
        with gltf_to_fbx.quiet():
            bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
            result = bpy.ops.export_scene.gltf(filepath=str(path), export_format="GLB", use_selection=True,
                                               export_animations=False, export_cameras=False,
                                               export_lights=False)
        if result != {"FINISHED"}:
            raise AddonError(f"Blender's glTF exporter could not write {rig.name} ({', '.join(result)})")
    finally:
        data = copy.data
        bpy.data.objects.remove(copy, do_unlink=True)
        bpy.data.armatures.remove(data)


def move_action(source, rig, scale: float) -> tuple:
    """Gives ``rig`` the action of ``source`` (an armature with the same bone names); returns
    ``(action, bones of the action the rig lacks)``."""
    action = source.animation_data.action
    for fc in gltf_to_fbx.action_fcurves(action):
        if fc.data_path.endswith(".location") and scale != 1.0:
            for key in fc.keyframe_points:
                for point in (key.co, key.handle_left, key.handle_right):
                    point.y /= scale
            fc.update()
    bones = {fc.data_path.split('"')[1] for fc in gltf_to_fbx.action_fcurves(action)
             if fc.data_path.startswith("pose.bones[")}
    missing = sorted(b for b in bones if b not in rig.pose.bones)
    ad = rig.animation_data or rig.animation_data_create()
    ad.action = action
    if hasattr(ad, "action_slot") and action.slots:
        ad.action_slot = action.slots[0]
    return action, missing


def retarget(context, rig, capture_path, *, gaitcap, preset: str = "auto", bone_map: str = "",
             foot_ik: bool = True) -> tuple:
    """Retargets a capture onto ``rig`` (see the module documentation).

    Returns
    -------
    tuple
        ``(action, gaitcap's summary line, warnings)``.
    """
    if rig is None or rig.type != "ARMATURE":
        raise AddonError("select the armature to put the walk on")
    capture_file, capture = read_capture(Path(bpy.path.abspath(str(capture_path))))
    scale = uniform_scale(rig)
    tmp = Path(tempfile.mkdtemp(prefix="gaitcap_retarget_"))
    try:
        export_rig(context, rig, tmp / "rig.glb")
        args = ["retarget", capture_file, "--rig", tmp / "rig.glb", "-o", tmp / "walk.glb"]
        args += ["--map", Path(bpy.path.abspath(bone_map))] if bone_map else ["--preset", preset]
        args += [] if foot_ik else ["--no-foot-ik"]
        out = run_gaitcap(gaitcap, args)
        imported = gltf_to_fbx.import_gltf(bpy, tmp / "walk.glb", float(capture["source"]["fps"]))
    except gltf_to_fbx.ConversionError as e:
        raise AddonError(str(e)) from e
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    action, missing = move_action(imported.armature, rig, scale)
    action.name = f"gaitcap {capture_file.parent.name} on {rig.name}"
    for obj in [imported.armature, *imported.meshes, *imported.others]:
        data, kind = obj.data, obj.type
        bpy.data.objects.remove(obj, do_unlink=True)
        store = {"ARMATURE": bpy.data.armatures, "MESH": bpy.data.meshes, "CAMERA": bpy.data.cameras}.get(kind)
        if store is not None and data is not None and data.users == 0:
            store.remove(data)
    frames = [r["index"] for r in capture["per_frame"]]
    context.scene.frame_start, context.scene.frame_end = min(frames), max(frames)
    warnings = [f"{rig.name} has no bones {missing[:8]} that the retargeted walk animates"] if missing else []
    summary = next((line for line in out.splitlines() if line.startswith("retargeted")), out.strip())
    summary = summary.replace(str(tmp / "rig.glb"), rig.name)
    return action, summary, warnings
