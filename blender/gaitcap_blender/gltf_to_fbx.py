#!/usr/bin/env python3
"""Converts a gaitcap glTF export into FBX with Blender's own FBX exporter, for Unity, Unreal and Mixamo.

In: a ``.glb`` or ``.gltf`` written by ``gaitcap capture``, ``export`` or ``retarget``: one skinned armature,
its animation keyed at ``source frame / fps`` seconds, the frame rate in ``animations[0].extras.gaitcap.fps``
(or given with ``--fps``).

Out: a binary FBX (Blender's exporter, FBX 7.4) holding the armature, every mesh skinned to it (the stick
figure, a rig's own mesh), and one take named after the output file, baked on every frame from the first
captured frame to the last (frames a capture left out are the interpolation Blender shows there), keyed at
``frame / fps`` seconds like the glTF, with the exact frame rate (29.97 is FBX's NTSC time mode). The source
camera stays in the glTF and USD exports: engines want the character, not the shot.

Orientation and size, for engines (``FBX_EXPORT`` below has the reason for every exporter setting):

- The file is Y up, right-handed, in centimetres (``UnitScaleFactor`` 1) with every node at scale 1, and the
  walker faces +Z, as Maya and Mixamo write FBX. Unity turns the centimetres into its metres (file scale
  0.01) and Unreal uses them as they are, both with their default import settings. Centimetres are baked into
  the data instead of written as a unit scale because Unreal (and assimp) read an FBX's numbers as
  centimetres whatever its ``UnitScaleFactor`` says.
- gaitcap's own exports face the walking direction +X (the capture's scene, lined up with its camera); a
  retargeted rig faces where the rig faces (+Z for the sample rigs). The converter finds the walker's facing
  from the feet of the rest pose (ankle to toe points forward), snaps it to the nearest horizontal axis and
  turns the whole character about the vertical so that it faces +Z (``--forward`` overrides the detection).
  Unity shows it facing +Z (forward), Unreal facing +Y, like the UE mannequin (a Character blueprint turns
  its mesh by -90 degrees of yaw).
- Joint orientations are the glTF's own (Blender's primary bone axis Y and secondary X, its defaults, write
  each bone's rest frame as the glTF node's), so a rig retargeted by gaitcap keeps its axes in the engine.

Timing: Blender 5.0.1's glTF importer turns seconds into frames with ``fps * fps_base`` (its
``animation_node.py``), which is wrong for NTSC rates, so the glTF is imported at a whole-number rate with
``fps_base`` 1 and its keys are retimed to the exact rate. ``scene_rate`` gives the exact ``(fps,
fps_base)`` of any rate: 29.97 is 30 / 1.001, 25 is 25 / 1.

Usage (a Python with ``bpy`` 5.0, or Blender itself)::

    python gltf_to_fbx.py walk.glb walk.fbx [--fps 29.97] [--forward=auto|+x|-x|+z|-z] [--force]
    blender -b --python gltf_to_fbx.py -- walk.glb walk.fbx

The FBX is written to a temporary file beside the output and renamed into place when complete; an existing
output is kept unless ``--force``. Exit codes (gaitcap's): 0 written, 2 bad usage, 3 bad input (an unreadable
glTF, no armature or no animation, an unknown frame rate, a facing that cannot be told), 5 the output
cannot be written, 1 any other failure. Errors name the file and the problem.

The Blender add-on (``gaitcap_blender``) imports glTF with the same exact timing through ``import_gltf``.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import struct
import sys
from dataclasses import dataclass
from pathlib import Path

#: Exit codes, as gaitcap's command line has them.
EXIT_OK, EXIT_OTHER, EXIT_USAGE, EXIT_INPUT, EXIT_OUTPUT = 0, 1, 2, 3, 5

#: Two rates closer than this (relative) are the same rate: 30 / 1.001 and a typed 29.97 differ by 1e-6.
RATE_TOLERANCE = 1e-5
#: The NTSC frame-rate divisor: 29.97 = 30 / 1.001, 23.976 = 24 / 1.001, 59.94 = 60 / 1.001.
NTSC_BASE = 1.001
#: Imported keys this close to a whole frame are put on it (float32 key times drift by about 1e-4 frames).
FRAME_SNAP = 1e-3

#: Centimetres per metre: the FBX is written in centimetres (see the module documentation).
CM_PER_M = 100.0
#: The scene's length unit while exporting, in metres: Blender writes ``UnitScaleFactor = 100 * scale_length``.
SCENE_UNIT_M = 0.01
#: Bones whose head and parent's head both lie this low (fraction of the rest height above the lowest head)
#: are the feet and toes: their parent-to-head vectors (ankle to toe) tell which way the rig faces.
FOOT_HEIGHT_FRACTION = 0.2
#: The facing must be this much more along one horizontal axis than along the other to be told.
FACING_DOMINANCE = 2.0

#: Blender's FBX exporter settings, each for a reason:
FBX_EXPORT = dict(
    # The character only: its skeleton and skin. Cameras, lights and empties are left out.
    object_types={"ARMATURE", "MESH"},
    # Y up, -Z forward for Blender's +Y (so a character facing Blender's -Y faces FBX +Z): the file's declared
    # axes are those Unity and Unreal expect from Blender, so neither turns the character on import.
    axis_forward="-Z",
    axis_up="Y",
    # Rotations go to the root nodes (use_space_transform), never baked into the data (bake_space_transform is
    # "known to be broken with armatures/animations", the exporter's own description).
    use_space_transform=True,
    bake_space_transform=False,
    # The scene unit is 1 cm while exporting, so UnitScaleFactor is 1 and no node gets a 100x scale.
    apply_unit_scale=True,
    apply_scale_options="FBX_SCALE_UNITS",
    global_scale=1.0,
    # Exactly the glTF's joints: no "_end" leaf bones, the bone rest frames as the glTF nodes (Blender's
    # defaults Y and X), every bone written even if it deforms nothing.
    add_leaf_bones=False,
    primary_bone_axis="Y",
    secondary_bone_axis="X",
    use_armature_deform_only=False,
    armature_nodetype="NULL",
    # One take over the scene's frame range (the capture's), a key on every frame for every bone, nothing
    # simplified away, and times kept at frame / fps like the glTF (no per-action takes, which start at 0).
    bake_anim=True,
    bake_anim_use_all_bones=True,
    bake_anim_use_nla_strips=False,
    bake_anim_use_all_actions=False,
    bake_anim_force_startend_keying=True,
    bake_anim_step=1.0,
    bake_anim_simplify_factor=0.0,
    # Face smoothing, so Unreal does not warn that smoothing groups are missing.
    mesh_smooth_type="FACE",
    use_mesh_modifiers=True,
    use_custom_props=False,
    path_mode="AUTO",
    embed_textures=False,
)
#: Name of the armature object in the FBX: Unreal's importer takes a root null of this name for Blender's
#: armature object and makes no extra bone of it.
ARMATURE_NAME = "Armature"
#: ``--forward`` values: the walker's facing in glTF axes (Y up), and its direction in Blender's (Z up).
FORWARD_AXES = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+z": (0.0, -1.0), "-z": (0.0, 1.0)}


class ConversionError(Exception):
    """A conversion that cannot be done; ``exit_code`` says whether the input or the output is at fault."""

    def __init__(self, message: str, exit_code: int = EXIT_INPUT):
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class Imported:
    """What one glTF import brought into the scene.

    Attributes
    ----------
    armature : bpy.types.Object
        The one armature.
    meshes : list of bpy.types.Object
        Meshes deformed by the armature.
    others : list of bpy.types.Object
        Every other new object (the source camera, empties).
    first_frame, last_frame : int
        The first and last keyed frame (source frame indices).
    """

    armature: object
    meshes: list
    others: list
    first_frame: int
    last_frame: int


@dataclass
class Converted:
    """Summary of one conversion, for the command line and the checks.

    Attributes
    ----------
    fps : float
        The frame rate written.
    first_frame, last_frame : int
        The take's frame range (source frame indices).
    bones : int
        Bones in the armature.
    meshes : list of str
        Names of the skinned meshes written.
    forward : str
        The input's facing in glTF axes (``+x``, ``-x``, ``+z``, ``-z``), detected or given.
    yaw_deg : float
        The turn about the vertical that made it face +Z.
    """

    fps: float
    first_frame: int
    last_frame: int
    bones: int
    meshes: list
    forward: str
    yaw_deg: float


# --- frame rate ---------------------------------------------------------------------------------------------

def scene_rate(fps: float) -> tuple:
    """Blender's exact ``(fps, fps_base)`` for a frame rate: NTSC rates get base 1.001, whole rates base 1,
    any other rate the nearest whole fps over the base that makes it exact.

    Parameters
    ----------
    fps : float
        Frames per second, > 0.

    Returns
    -------
    tuple of (int, float)
        ``scene.render.fps`` and ``scene.render.fps_base``.
    """
    if not (fps > 0.0 and math.isfinite(fps)):
        raise ConversionError(f"frame rate {fps} is not a positive number")
    whole = round(fps)
    if whole >= 1 and abs(fps - whole) <= RATE_TOLERANCE * fps:
        return int(whole), 1.0
    ntsc = round(fps * NTSC_BASE)
    if ntsc >= 1 and abs(fps * NTSC_BASE - ntsc) <= RATE_TOLERANCE * fps:
        return int(ntsc), NTSC_BASE
    whole = max(1, whole)
    return int(whole), whole / fps


def set_scene_rate(scene, fps: float) -> None:
    """Sets the scene's frame rate to exactly ``fps`` (``scene_rate``)."""
    scene.render.fps, scene.render.fps_base = scene_rate(fps)


def gltf_json(path: Path) -> dict:
    """The JSON document of a ``.gltf`` or ``.glb`` file."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise ConversionError(f"{path}: cannot read: {e.strerror or e}") from e
    try:
        if data[:4] == b"glTF":
            declared = struct.unpack_from("<I", data, 8)[0]
            if declared > len(data):
                raise ValueError(f"the GLB header says {declared} bytes, the file has {len(data)} (cut short?)")
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != 0x4E4F534A:
                raise ValueError("the first GLB chunk is not JSON")
            return json.loads(data[20:20 + length])
        return json.loads(data)
    except (ValueError, struct.error) as e:
        raise ConversionError(f"{path}: not a glTF file: {e}") from e


def gltf_fps(path: Path):
    """The frame rate gaitcap wrote into a glTF (``animations[0].extras.gaitcap.fps``), or None."""
    doc = gltf_json(path)
    for anim in doc.get("animations") or []:
        fps = ((anim.get("extras") or {}).get("gaitcap") or {}).get("fps")
        if isinstance(fps, (int, float)) and fps > 0:
            return float(fps)
    return None


# --- import -------------------------------------------------------------------------------------------------

@contextlib.contextmanager
def quiet():
    """Silences Blender's and the add-ons' chatter on stdout (C-level output included) inside the block."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "wb") as null:
        os.dup2(null.fileno(), 1)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def action_fcurves(action):
    """Every F-curve of an action (Blender 5.0 layered actions: layers, strips, channel bags)."""
    return [fc for layer in action.layers for strip in layer.strips for bag in strip.channelbags
            for fc in bag.fcurves]


def retime(action, factor: float) -> None:
    """Multiplies every key's frame (and its handles) by ``factor``, putting keys that land within
    ``FRAME_SNAP`` of a whole frame exactly on it."""
    for fc in action_fcurves(action):
        for key in fc.keyframe_points:
            scaled = key.co.x * factor
            frame = float(round(scaled)) if abs(scaled - round(scaled)) < FRAME_SNAP else scaled
            key.co.x = frame
            key.handle_left.x = key.handle_left.x * factor + (frame - scaled)
            key.handle_right.x = key.handle_right.x * factor + (frame - scaled)
        fc.update()


def skinned_meshes(bpy, armature) -> list:
    """Mesh objects deformed by ``armature`` through an Armature modifier."""
    return [o for o in bpy.data.objects if o.type == "MESH"
            and any(m.type == "ARMATURE" and m.object == armature for m in o.modifiers)]


def import_gltf(bpy, path: Path, fps: float) -> Imported:
    """Imports a glTF into the current scene with its keys on the source frames at exactly ``fps``, and sets
    the scene's frame rate to ``fps``.

    Parameters
    ----------
    bpy : module
        Blender's module.
    path : pathlib.Path
        The ``.glb`` or ``.gltf``.
    fps : float
        The glTF's frame rate (keys at ``index / fps`` seconds land on frame ``index``).

    Returns
    -------
    Imported
        The new armature, its meshes, the other new objects and the keyed frame range.
    """
    scene = bpy.context.scene
    whole = max(1, round(fps))
    objects_before, actions_before = set(bpy.data.objects), set(bpy.data.actions)
    # fps_base 1 while importing: the importer's frame = seconds * fps * fps_base is then right whatever
    # it does with fps_base.
    scene.render.fps, scene.render.fps_base = whole, 1.0
    try:
        with quiet():
            result = bpy.ops.import_scene.gltf(filepath=str(path), disable_bone_shape=True)
    except RuntimeError as e:
        raise ConversionError(f"{path}: Blender's glTF importer failed: {str(e).strip()}") from e
    if result != {"FINISHED"}:
        raise ConversionError(f"{path}: Blender's glTF importer did not finish ({', '.join(result)})")
    new_actions = [a for a in bpy.data.actions if a not in actions_before]
    for action in new_actions:
        retime(action, fps / whole)
    set_scene_rate(scene, fps)
    new = [o for o in bpy.data.objects if o not in objects_before]
    armatures = [o for o in new if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise ConversionError(f"{path}: expected one armature (a glTF skin), found {len(armatures)}")
    arm = armatures[0]
    ad = arm.animation_data
    if ad is None or ad.action is None or not action_fcurves(ad.action):
        raise ConversionError(f"{path}: the armature {arm.name} has no animation")
    frames = [k.co.x for fc in action_fcurves(ad.action) for k in fc.keyframe_points]
    meshes = [m for m in skinned_meshes(bpy, arm) if m in new]
    others = [o for o in new if o is not arm and o not in meshes]
    return Imported(arm, meshes, others, int(math.floor(min(frames))), int(math.ceil(max(frames))))


# --- facing and engine space --------------------------------------------------------------------------------

def detect_forward(armature) -> str:
    """The rig's facing in glTF axes (``+x``, ``-x``, ``+z`` or ``-z``), from its rest pose: the sum of the
    horizontal parent-to-head vectors of the bones low on the rig (ankle to toe, toe to toe tip) points
    forward.

    Raises
    ------
    ConversionError
        When the rig has no such bones or they point along no one axis.
    """
    world = armature.matrix_world
    heads = {b.name: world @ b.head_local for b in armature.data.bones}
    if not heads:
        raise ConversionError(f"the armature {armature.name} has no bones")
    low = min(h.z for h in heads.values())
    height = max(h.z for h in heads.values()) - low
    limit = low + FOOT_HEIGHT_FRACTION * height
    sx = sy = 0.0
    for bone in armature.data.bones:
        if bone.parent is None:
            continue
        head, parent = heads[bone.name], heads[bone.parent.name]
        if head.z <= limit and parent.z <= limit:
            sx += head.x - parent.x
            sy += head.y - parent.y
    ax, ay = abs(sx), abs(sy)
    if max(ax, ay) < 1e-3 * max(height, 1e-6) or max(ax, ay) < FACING_DOMINANCE * min(ax, ay):
        raise ConversionError(
            f"cannot tell which way the armature {armature.name} faces from its feet (ankle-to-toe sum "
            f"{sx:.3f}, {sy:.3f} in Blender's X, Y); give --forward=+x, -x, +z or -z (glTF axes)")
    if ax > ay:
        return "+x" if sx > 0 else "-x"
    return "-z" if sy > 0 else "+z"


def yaw_to_face_front(forward: str) -> float:
    """The turn about Blender's Z (radians) that makes a rig facing ``forward`` (glTF axes) face Blender's -Y,
    which the FBX settings write as +Z."""
    dx, dy = FORWARD_AXES[forward]
    return -math.pi / 2.0 - math.atan2(dy, dx)


def bake_engine_space(bpy, imported: Imported, yaw: float) -> None:
    """Turns the character by ``yaw`` about the vertical and scales it to centimetres, into the data: the rest
    pose, the mesh vertices and the animated bone locations, so every object ends at identity.

    Turning the rest pose turns the root's animated location with it (pose locations are in the rest frame of
    each bone); the scale does not reach pose locations, keyed or not (a glTF node whose translation differs
    from its bind pose has a static one), so those are scaled here.
    """
    from mathutils import Matrix

    arm = imported.armature
    if arm.animation_data.action is not None:
        for fc in action_fcurves(arm.animation_data.action):
            if not fc.data_path.startswith("pose.bones["):
                raise ConversionError(f"the armature object {arm.name} itself is animated ({fc.data_path}); "
                                      "only its bones may be")
    objects = [arm] + imported.meshes
    turn = Matrix.Rotation(yaw, 4, "Z") @ Matrix.Scale(CM_PER_M, 4)
    for obj in objects:
        if obj.parent is None or obj.parent not in objects:
            obj.matrix_world = turn @ obj.matrix_world
    bpy.context.view_layer.update()
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = arm
    with quiet():
        bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
    for bone in arm.pose.bones:
        bone.location = bone.location * CM_PER_M
    for fc in action_fcurves(arm.animation_data.action):
        if fc.data_path.endswith(".location"):
            for key in fc.keyframe_points:
                for point in (key.co, key.handle_left, key.handle_right):
                    point.y *= CM_PER_M
            fc.update()


def write_fbx(bpy, path: Path, *, force: bool) -> None:
    """Runs Blender's FBX exporter into a temporary file beside ``path``, then renames it into place."""
    path = Path(path)
    if path.exists() and not force:
        raise ConversionError(f"{path}: exists; use --force to overwrite it", EXIT_OUTPUT)
    if not path.parent.is_dir():
        raise ConversionError(f"cannot write {path}: {path.parent} is not a folder", EXIT_OUTPUT)
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        with quiet():
            result = bpy.ops.export_scene.fbx(filepath=str(partial), check_existing=False, **FBX_EXPORT)
        if result != {"FINISHED"} or not partial.is_file():
            raise ConversionError(f"cannot write {path}: Blender's FBX exporter did not finish", EXIT_OUTPUT)
        os.replace(partial, path)
    except OSError as e:
        raise ConversionError(f"cannot write {path}: {e.strerror or e}", EXIT_OUTPUT) from e
    except RuntimeError as e:
        raise ConversionError(f"cannot write {path}: Blender's FBX exporter failed: {str(e).strip()}",
                              EXIT_OUTPUT) from e
    finally:
        if partial.exists():
            partial.unlink()


def convert(bpy, gltf: Path, fbx: Path, *, fps=None, forward: str = "auto", force: bool = False) -> Converted:
    """Converts one glTF into FBX in a fresh empty scene (see the module documentation).

    Parameters
    ----------
    bpy : module
        Blender's module.
    gltf, fbx : pathlib.Path
        Input and output files.
    fps : float, optional
        The glTF's frame rate; default: the one gaitcap wrote into it.
    forward : str
        ``auto`` (from the rest pose's feet) or the input's facing in glTF axes: ``+x``, ``-x``, ``+z``, ``-z``.
    force : bool
        Overwrite an existing output.

    Returns
    -------
    Converted
        What was written.
    """
    gltf, fbx = Path(gltf), Path(fbx)
    if fbx.exists() and not force:
        raise ConversionError(f"{fbx}: exists; use --force to overwrite it", EXIT_OUTPUT)
    if fps is None:
        fps = gltf_fps(gltf)
        if fps is None:
            raise ConversionError(f"{gltf}: no frame rate in animations[0].extras.gaitcap.fps (not written by "
                                  "gaitcap?); give it with --fps")
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    imported = import_gltf(bpy, gltf, fps)
    for obj in imported.others:
        bpy.data.objects.remove(obj, do_unlink=True)
    if forward == "auto":
        forward = detect_forward(imported.armature)
    yaw = yaw_to_face_front(forward)
    bake_engine_space(bpy, imported, yaw)
    imported.armature.name = ARMATURE_NAME
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = SCENE_UNIT_M
    scene.frame_start, scene.frame_end = imported.first_frame, imported.last_frame
    scene.frame_set(imported.first_frame)
    # The exporter names the take after the scene.
    scene.name = fbx.stem
    write_fbx(bpy, fbx, force=force)
    return Converted(fps=fps, first_frame=imported.first_frame, last_frame=imported.last_frame,
                     bones=len(imported.armature.data.bones), meshes=[m.name for m in imported.meshes],
                     forward=forward, yaw_deg=math.degrees(yaw))


# --- command line -------------------------------------------------------------------------------------------

def script_arguments(argv) -> list:
    """The script's own arguments: those after ``--`` when Blender runs it (``blender -b --python X -- ...``),
    else all but the program name."""
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(prog="gltf_to_fbx.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("gltf", type=Path, help="the .glb or .gltf written by gaitcap")
    parser.add_argument("fbx", type=Path, help="the .fbx to write")
    parser.add_argument("--fps", type=float, help="frame rate of the glTF (default: the one gaitcap wrote in it)")
    parser.add_argument("--forward", choices=["auto", *FORWARD_AXES], default="auto",
                        help="the walker's facing in glTF axes (default: from the rest pose's feet)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing output")
    try:
        args = parser.parse_args(script_arguments(sys.argv if argv is None else argv))
    except SystemExit as e:
        return EXIT_USAGE if e.code else EXIT_OK
    try:
        with quiet():
            import bpy
    except ImportError:
        print("error: this Python cannot import bpy; run it with a Python that has the bpy module "
              "(`pip install bpy==5.0.1` in a Python 3.11) or inside Blender: "
              "`blender -b --python gltf_to_fbx.py -- IN OUT`", file=sys.stderr)
        return EXIT_OTHER
    try:
        done = convert(bpy, args.gltf, args.fbx, fps=args.fps, forward=args.forward, force=args.force)
    except ConversionError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    rate = "{:.6g}".format(done.fps)
    print(f"wrote {args.fbx}: {done.bones} bones, meshes {', '.join(done.meshes) or 'none'}, frames "
          f"{done.first_frame}-{done.last_frame} at {rate} fps; the walker faced {done.forward} (glTF) and was "
          f"turned {done.yaw_deg:+.0f} deg to face +Z")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
