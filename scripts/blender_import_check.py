#!/usr/bin/env python3
"""Imports gaitcap's exports into Blender (bpy 5.0.1, headless) and checks what Blender makes of them.

For each of ``walk.bvh``, ``walk.glb``, ``walk.gltf`` and ``walk.usda``, in a fresh empty scene
(``wm.read_factory_settings(use_empty=True)``), with Blender's own importers:

- **BVH** (``import_anim.bvh``, ``global_scale=0.01`` for centimetres, ``update_scene_fps=True``, the default
  ``frame_start=1``: the importer refuses to start before frame 1): the scene fps becomes the capture's
  (``camera.json`` ``fps``), the action spans exactly the BVH's 60 frames, keyed on every frame, so Blender frame
  ``1 + k`` shows source frame ``camera.json first_frame + k``; the reference for the frame filled in the gap
  (20) is the interpolated one the BVH was written from.
- **glTF** (``import_scene.gltf``, defaults; the scene fps is set to the capture's first, since glTF has no fps
  and Blender maps ``t`` seconds to frame ``t * scene fps``): every F-curve is keyed at exactly the captured
  source frame indices (frame 20 missing).
- **USD** (``wm.usd_import``, defaults): the scene frame range is set to the stage's start/end time codes and
  every F-curve is keyed at exactly the captured source frames (time code = frame). Blender 5.0.1 does not take
  the scene fps from ``timeCodesPerSecond``; that is printed as a note (validate_usd.py checks the metadata).

At every keyed frame, the world position of every bone head (``armature.matrix_world @ pose_bone.head``)
must equal the reference joint position (``tests/golden/reference/joints.json``) within 1 mm, after the
importers' documented Y-up to Z-up conversion (docs/formats.md 1.2, 2.2, 3.4): ``(x, y, z) -> (x, -z, y)``. BVH and
glTF bake it into the bones; USD puts a +90 degree X rotation on the SkelRoot empty, which ``matrix_world``
includes.

The imported source camera (glTF and USD) must put every bone head on its reference pixel within 0.01 px
(``bpy_extras.object_utils.world_to_camera_view`` with the render size from ``camera.json``), so a render from
that camera lines up with the video. Blender 5.0.1's USD importer sets an orthographic camera's ``ortho_scale``
to the raw ``horizontalAperture`` and ignores that USD apertures are in tenths of a scene unit (its reader says
"USD Orthographic cameras have very limited support"), so it comes in 10x too wide; the check requires exactly
that factor, divides it out, and prints a note (usd-core's camera model is checked in validate_usd.py).

Usage: ``blender_import_check.py [--dir DIR] [--reference joints.json] [--formats bvh,glb,gltf,usd]``; prints
the maximum error per format and exits 1 when a check fails, naming file, frame and joint.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from gaitcap_reference import GOLDEN, REFERENCE, ROOT, Y_UP_TO_Z_UP, compare_positions, load_reference, report

sys.path.insert(0, str(ROOT / "blender"))
from gaitcap_blender.gltf_to_fbx import quiet  # noqa: E402  (re-exported: the other Blender checks import it here)

TOLERANCE_M = 1e-3
TOLERANCE_PX = 0.01
#: Blender 5.0.1 reads a USD orthographic camera's aperture (tenths of a scene unit) as its ortho_scale.
BLENDER_USD_ORTHO_FACTOR = 10.0
#: Largest distance of a key from the frame it should be on, in frames.
KEY_TOLERANCE = 1e-3
FORMATS = ("bvh", "glb", "gltf", "usd")


def fresh_scene(bpy, *, fps: float | None = None):
    """Resets Blender to an empty factory scene, optionally with a whole-number frame rate."""
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)
    if fps is not None:
        bpy.context.scene.render.fps = int(round(fps))
        bpy.context.scene.render.fps_base = 1.0


def armature_and_action(bpy, label: str):
    """The one imported armature, its action and the action's F-curves.

    Parameters
    ----------
    bpy : module
        Blender's module.
    label : str
        Names the file in messages.

    Returns
    -------
    tuple
        ``(armature object, action, list of F-curves)``.
    """
    from bpy_extras import anim_utils

    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        raise CheckError(f"{label}: expected one armature after import, found {len(arms)}")
    arm = arms[0]
    ad = arm.animation_data
    if ad is None or ad.action is None:
        raise CheckError(f"{label}: the armature {arm.name} has no action")
    # Blender 5.0 has no Action.fcurves: read the channel bag of the armature's slot (docs/formats.md 2.2).
    bag = anim_utils.action_get_channelbag_for_slot(ad.action, ad.action_slot)
    fcurves = list(bag.fcurves) if bag else []
    if not fcurves:
        raise CheckError(f"{label}: the action {ad.action.name} has no F-curves")
    return arm, ad.action, fcurves


class CheckError(Exception):
    """A failed check, with a message naming the file (and frame/joint where it applies)."""


def key_errors(label: str, fcurves, expected_frames) -> list:
    """Checks that every F-curve has a key on exactly the expected frames.

    Parameters
    ----------
    label : str
        Names the file in messages.
    fcurves : list of bpy.types.FCurve
        The action's curves.
    expected_frames : iterable of float
        Frames that must carry a key, and no others.

    Returns
    -------
    list of str
        One message per F-curve whose keys differ (at most 5, then a count).
    """
    want = np.array(sorted(expected_frames), dtype=float)
    errs = []
    for fc in fcurves:
        got = np.array(sorted(k.co.x for k in fc.keyframe_points))
        name = f"{fc.data_path}[{fc.array_index}]"
        if len(got) != len(want) or np.abs(got - want).max(initial=0.0) > KEY_TOLERANCE:
            extra = sorted(set(np.round(got, 3)) - set(np.round(want, 3)))
            missing = sorted(set(np.round(want, 3)) - set(np.round(got, 3)))
            errs.append(f"{label}: F-curve {name}: {len(got)} keys, expected {len(want)} on the captured "
                        f"frames; missing keys at frames {missing[:10]}, unexpected keys at {extra[:10]}")
    if len(errs) > 5:
        errs = errs[:5] + [f"{label}: ... {len(errs) - 5} more F-curves with wrong keys"]
    return errs


def sample_heads(bpy, arm, frames: dict) -> dict:
    """World bone-head positions at Blender frames.

    Parameters
    ----------
    bpy : module
        Blender's module.
    arm : bpy.types.Object
        The armature.
    frames : dict of int to int
        Source frame index -> Blender frame to evaluate.

    Returns
    -------
    dict of int to dict of str to numpy.ndarray
        Source frame index -> bone name -> world head position (Blender axes, metres).
    """
    out = {}
    scene = bpy.context.scene
    for index, frame in frames.items():
        scene.frame_set(frame)
        world = arm.matrix_world
        out[index] = {pb.name: np.array(world @ pb.head, dtype=float) for pb in arm.pose.bones}
    return out


def camera_comparison(bpy, label: str, camera: dict, ref, *, ortho_factor: float = 1.0):
    """Projects the bone heads through the imported camera and compares with the reference pixels.

    Parameters
    ----------
    bpy : module
        Blender's module.
    label : str
        Names the file in messages.
    camera : dict
        ``camera.json`` (image size, projection).
    ref : gaitcap_reference.Reference
        Reference pixels.
    ortho_factor : float, optional
        Known factor by which the importer's ``ortho_scale`` is too large; it must match exactly (to 1e-5)
        and is divided out before projecting.

    Returns
    -------
    tuple
        ``(Comparison, list of error messages)``.
    """
    from bpy_extras.object_utils import world_to_camera_view

    label = f"{label}: camera"
    cams = [o for o in bpy.data.objects if o.type == "CAMERA"]
    if len(cams) != 1:
        raise CheckError(f"{label}: expected one imported camera, found {len(cams)}")
    cam, errs = cams[0], []
    scene = bpy.context.scene
    width, height = camera["image_width"], camera["image_height"]
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    proj = camera["projection"]
    if proj["type"] == "orthographic":
        want_scale = max(width, height) * proj["metres_per_pixel"]
        if cam.data.type != "ORTHO":
            errs.append(f"{label} {cam.name} is {cam.data.type}, expected ORTHO")
        elif abs(cam.data.ortho_scale - want_scale * ortho_factor) > 1e-5 * want_scale * ortho_factor:
            errs.append(f"{label} {cam.name}: ortho_scale {cam.data.ortho_scale:.6f}, expected "
                        f"{want_scale * ortho_factor:.6f} ({want_scale:.6f} m x importer factor {ortho_factor:g})")
        cam.data.ortho_scale /= ortho_factor
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    got = {}
    for index in sorted(ref.frames):
        scene.frame_set(index)
        got[index] = {}
        for pb in arm.pose.bones:
            uvd = world_to_camera_view(scene, cam, arm.matrix_world @ pb.head)
            got[index][pb.name] = (uvd.x * width, (1.0 - uvd.y) * height)
    comparison = compare_positions(label=f"{label} {cam.name} (joints in pixels)", got=got, want=ref.pixels,
                                   joints=ref.joints, tolerance=TOLERANCE_PX, unit="px", scale=1.0)
    return comparison, errs


def to_blender(ref_frames: dict) -> dict:
    """Reference positions (Y up) in Blender's Z-up axes."""
    return {i: p @ Y_UP_TO_Z_UP.T for i, p in ref_frames.items()}


def check_bvh(bpy, path: Path, ref, camera: dict) -> tuple:
    """Imports a BVH and checks fps, frame range, keys and joint positions (see the module docs)."""
    label = f"{path} (Blender BVH import)"
    fresh_scene(bpy)
    with quiet():
        result = bpy.ops.import_anim.bvh(filepath=str(path), global_scale=0.01, frame_start=1,
                                         update_scene_fps=True, rotate_mode="NATIVE",
                                         axis_forward="-Z", axis_up="Y")
    if result != {"FINISHED"}:
        raise CheckError(f"{label}: import failed: {result}")
    scene = bpy.context.scene
    arm, action, fcurves = armature_and_action(bpy, label)
    errs = []
    fps = scene.render.fps / scene.render.fps_base
    if abs(fps - camera["fps"]) > 1e-4:
        errs.append(f"{label}: scene fps after import is {fps:.6f}, camera.json says {camera['fps']}")
    first = int(camera["first_frame"])
    sources = sorted(ref.bvh_frames)
    if sources[0] != first:
        errs.append(f"{label}: camera.json first_frame is {first}, the reference BVH frames start at {sources[0]}")
    n = len(sources)
    start, end = action.frame_range
    if abs(start - 1) > KEY_TOLERANCE or abs(end - n) > KEY_TOLERANCE:
        errs.append(f"{label}: action {action.name} spans frames {start:g}..{end:g}, expected 1..{n} "
                    f"(the BVH's {n} frames from source frame {first})")
    errs += key_errors(label, fcurves, range(1, n + 1))
    got = sample_heads(bpy, arm, {s: 1 + s - first for s in sources})
    comparison = compare_positions(label=label, got=got, want=to_blender(ref.bvh_frames), joints=ref.joints,
                                   tolerance=TOLERANCE_M)
    return [comparison], errs, f"fps {fps:g}, frames 1..{n} = source {first}..{first + n - 1}"


def check_gltf(bpy, path: Path, ref, camera: dict) -> tuple:
    """Imports a .glb or .gltf and checks keys and joint positions (see the module docs)."""
    label = f"{path} (Blender glTF import)"
    fresh_scene(bpy, fps=camera["fps"])
    with quiet():
        result = bpy.ops.import_scene.gltf(filepath=str(path))
    if result != {"FINISHED"}:
        raise CheckError(f"{label}: import failed: {result}")
    arm, action, fcurves = armature_and_action(bpy, label)
    captured = sorted(ref.frames)
    errs = key_errors(label, fcurves, captured)
    start, end = action.frame_range
    if abs(start - captured[0]) > KEY_TOLERANCE or abs(end - captured[-1]) > KEY_TOLERANCE:
        errs.append(f"{label}: action {action.name} spans frames {start:g}..{end:g}, "
                    f"expected {captured[0]}..{captured[-1]}")
    got = sample_heads(bpy, arm, {s: s for s in captured})
    comparison = compare_positions(label=label, got=got, want=to_blender(ref.frames), joints=ref.joints,
                                   tolerance=TOLERANCE_M)
    pixels, cam_errs = camera_comparison(bpy, label, camera, ref)
    return ([comparison, pixels], errs + cam_errs,
            f"fps {camera['fps']:g} (set before import), keys on {len(captured)} source frames")


def check_usd(bpy, path: Path, ref, camera: dict) -> tuple:
    """Imports a .usda and checks frame range, keys and joint positions (see the module docs)."""
    label = f"{path} (Blender USD import)"
    fresh_scene(bpy)
    with quiet():
        result = bpy.ops.wm.usd_import(filepath=str(path))
    if result != {"FINISHED"}:
        raise CheckError(f"{label}: import failed: {result}")
    scene = bpy.context.scene
    arm, action, fcurves = armature_and_action(bpy, label)
    captured = sorted(ref.frames)
    errs = []
    if (scene.frame_start, scene.frame_end) != (captured[0], captured[-1]):
        errs.append(f"{label}: scene frame range {scene.frame_start}..{scene.frame_end}, expected the "
                    f"stage's time codes {captured[0]}..{captured[-1]}")
    errs += key_errors(label, fcurves, captured)
    fps = scene.render.fps / scene.render.fps_base
    note = f"scene range {scene.frame_start}..{scene.frame_end}, keys on {len(captured)} source frames"
    if abs(fps - camera["fps"]) > 1e-4:
        note += (f"; NOTE: Blender left the scene at {fps:g} fps (it does not read timeCodesPerSecond "
                 f"{camera['fps']:g}); set the scene fps by hand")
    got = sample_heads(bpy, arm, {s: s for s in captured})
    comparison = compare_positions(label=label, got=got, want=to_blender(ref.frames), joints=ref.joints,
                                   tolerance=TOLERANCE_M)
    pixels, cam_errs = camera_comparison(bpy, label, camera, ref, ortho_factor=BLENDER_USD_ORTHO_FACTOR)
    if camera["projection"]["type"] == "orthographic":
        note += (f"; NOTE: Blender's USD importer made the orthographic camera {BLENDER_USD_ORTHO_FACTOR:g}x too "
                 f"wide (aperture read as ortho_scale, tenths of a unit ignored); divided out for the pixel check")
    return [comparison, pixels], errs + cam_errs, note


CHECKS = {
    "bvh": ("walk.bvh", check_bvh),
    "glb": ("walk.glb", check_gltf),
    "gltf": ("walk.gltf", check_gltf),
    "usd": ("walk.usda", check_usd),
}


def run(*, directory: Path, reference_path: Path, formats) -> bool:
    """Runs the chosen format checks and prints one summary per format.

    Parameters
    ----------
    directory : pathlib.Path
        Folder with the exports and ``camera.json``.
    reference_path : pathlib.Path
        Reference joint positions.
    formats : iterable of str
        Any of ``bvh``, ``glb``, ``gltf``, ``usd``.

    Returns
    -------
    bool
        ``True`` when every check passed.
    """
    with quiet():
        import bpy
    print(f"Blender {bpy.app.version_string} (bpy module, background {bpy.app.background})", flush=True)
    ref = load_reference(reference_path)
    camera = json.loads((directory / "camera.json").read_text())
    ok = True
    for fmt in formats:
        name, fn = CHECKS[fmt]
        try:
            comparisons, errs, note = fn(bpy, directory / name, ref, camera)
        except CheckError as e:
            print(f"FAIL {e}", flush=True)
            ok = False
            continue
        except RuntimeError as e:  # a bpy operator that raised (unreadable file, importer error)
            print(f"FAIL {directory / name}: Blender could not import it: {e}", flush=True)
            ok = False
            continue
        print(f"[{fmt}] {note}", flush=True)
        passed = report(comparisons)
        for m in errs:
            print(f"FAIL {m}", flush=True)
        ok &= passed and not errs
    return ok


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dir", type=Path, default=GOLDEN, help="folder with walk.* and camera.json")
    parser.add_argument("--reference", type=Path, default=REFERENCE)
    parser.add_argument("--formats", default=",".join(FORMATS),
                        help="comma-separated subset of " + ",".join(FORMATS))
    args = parser.parse_args(argv)
    formats = [f for f in args.formats.split(",") if f]
    unknown = [f for f in formats if f not in CHECKS]
    if unknown:
        parser.error(f"unknown formats {unknown}")
    ok = run(directory=args.dir, reference_path=args.reference, formats=formats)
    print(f"blender_import_check: {'PASS' if ok else 'FAIL'} {args.dir} ({', '.join(formats)})", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
