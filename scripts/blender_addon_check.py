#!/usr/bin/env python3
"""Tests the Blender add-on ``blender/gaitcap_blender`` headless (bpy 5.0.1): registers it, runs its operators
on captures made here by the ``gaitcap`` binary and checks the scene they make.

Captures (into a temporary folder), all from one capture of ``samples/synth-plain`` (``--capture``, else made
here): its ``capture.json`` at 30000/1001 fps re-exported by ``gaitcap export`` (a frame folder the capture
names as its source), the same without frames 30-33 (frames left out), the capture as it is with the frames
encoded as a 25 fps H.264 video by ffmpeg and given as the import's ``source`` (a video), and the golden capture
``tests/golden/normative`` (frame 20 left out, no contours, no source named: the add-on must warn and go on).

For each, in a fresh empty scene, ``bpy.ops.gaitcap.import_capture(filepath=FOLDER)`` must finish and:

- the scene's rate is exactly the capture's (29.97 as fps 30, fps_base 1.001; 25 as 25 / 1), its frame range
  the first to last captured frame, the render size the source's;
- the scene camera is the capture's: orthographic, ``ortho_scale = max(W, H) * metres_per_pixel``;
- its background is the source: for frames an image sequence, for the video a movie, and at every captured
  frame Blender's image user shows that source frame (the file, or the movie frame ``index + 1``);
- through the scene camera every joint (pelvis; hip, knee, ankle and toe tip of both legs; as
  ``blender_check.py`` measures them) lands within 1 px of the capture's 2-D joint at every captured frame;
- the five contour curves exist (none for a capture without contours), are keyed on every captured frame, and
  their points project within 1 px of the capture's contour points at every captured frame; they are hidden
  on frames the capture left out;
- every pose bone the glTF has confidence for carries an animated custom property ``confidence`` equal to it at
  every captured frame (1e-6) and 0 on frames left out.

Then: a folder with only ``capture.json`` imports through ``gaitcap export`` when gaitcap is found, and fails
with the add-on's message when it is not; ``bpy.ops.gaitcap.retarget_capture`` on ``samples/rigs/mixamo.glb``
imported as the user's rig, once as it is and once with the object turned 90 degrees about X and scaled by
0.01 (how Blender imports a Mixamo FBX, with the same world rest pose), puts every bone head within 1 mm of
``gaitcap retarget`` run directly on the rig file at every captured frame, and fails with the add-on's message
when gaitcap is not found. Last, Blender's extension tool validates ``blender_manifest.toml`` and builds the
extension zip.

The binary is ``$GAITCAP_BIN``, else the newer of ``target/{debug,release}/gaitcap``, else ``cargo run
--release``. Usage: ``blender_addon_check.py [--capture DIR] [--keep DIR]``, or ``--folder DIR`` to check only
the import of one capture folder (whose source is not there); exits 1 when a check fails.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from blender_check import blender_joints, capture_joints, joint_names, toe_tip_vertices
from blender_import_check import quiet
from gaitcap_reference import ROOT
from run_python_checks import gaitcap_command

sys.path.insert(0, str(ROOT / "blender"))
from gaitcap_blender import capture_scene, gltf_to_fbx  # noqa: E402

ADDON = ROOT / "blender" / "gaitcap_blender"
BL_EXT = "addons_core/bl_pkg/cli/blender_ext.py"
TOLERANCE_PX = 1.0
TOLERANCE_M = 1e-3
SAMPLE = ROOT / "samples" / "synth-plain"
GOLDEN = ROOT / "tests" / "golden" / "normative"
RIG = ROOT / "samples" / "rigs" / "mixamo.glb"
#: Frames taken out of a capture to check how the add-on handles frames the capture left out.
GAP = range(30, 34)


class Failures:
    """Collects failed checks; prints each as it comes."""

    def __init__(self):
        self.items = []

    def check(self, ok: bool, message: str) -> bool:
        if not ok:
            self.items.append(message)
            print(f"FAIL {message}", flush=True)
        return ok


# --- captures -----------------------------------------------------------------------------------------------

def gaitcap(args: list) -> None:
    """Runs the gaitcap binary (it must succeed)."""
    subprocess.run(gaitcap_command() + [str(a) for a in args], cwd=ROOT, check=True, capture_output=True)


def derived(tmp: Path, base: Path, name: str, edit) -> Path:
    """A capture folder ``tmp/name`` from ``base``'s capture.json changed by ``edit``, exported by gaitcap."""
    capture = json.loads((base / "capture.json").read_text())
    edit(capture)
    (tmp / name).mkdir()
    (tmp / name / "capture.json").write_text(json.dumps(capture))
    gaitcap(["export", tmp / name / "capture.json", "-o", tmp / name, "--format", "glb"])
    return tmp / name


def make_captures(tmp: Path, base) -> dict:
    """The captures the import is checked on: name -> (folder, source frames or video or None, source given)."""
    if base is None:
        base = tmp / "base"
        gaitcap(["capture", SAMPLE, "-o", base, "--quiet"])

    def ntsc(capture):
        capture["source"]["fps"] = 30000 / 1001

    def gaps(capture):
        ntsc(capture)
        capture["per_frame"] = [r for r in capture["per_frame"] if r["index"] not in GAP]

    video = tmp / "synth-plain.mp4"
    subprocess.run(["ffmpeg", "-v", "error", "-framerate", "25", "-i", str(SAMPLE / "frames" / "%06d.jpg"),
                    "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "12", str(video)], check=True)
    shutil.copytree(base, tmp / "video", ignore=shutil.ignore_patterns("contours", "report.html"))
    shutil.copytree(GOLDEN, tmp / "golden")
    return {"ntsc": (derived(tmp, base, "ntsc", ntsc), SAMPLE / "frames", False),
            "video": (tmp / "video", video, True),
            "gaps": (derived(tmp, base, "gaps", gaps), SAMPLE / "frames", False),
            "golden": (tmp / "golden", None, False)}


# --- the import ---------------------------------------------------------------------------------------------

def fresh_scene(bpy) -> None:
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)


def run_import(bpy, folder: Path, source: str = ""):
    """Runs the import operator; returns its result (``{'FINISHED'}``) or the error text."""
    try:
        with quiet():
            return bpy.ops.gaitcap.import_capture(filepath=str(folder), source=source)
    except RuntimeError as e:
        return str(e)


def check_rate_and_camera(bpy, f: Failures, label: str, capture: dict, camera: dict) -> object:
    """Rate, frame range, render size and the scene camera; returns the camera object."""
    scene = bpy.context.scene
    fps, base = gltf_to_fbx.scene_rate(float(capture["source"]["fps"]))
    f.check(scene.render.fps == fps and abs(scene.render.fps_base - base) < 1e-6,
            f"{label}: scene rate {scene.render.fps} / {scene.render.fps_base:.7f}, expected {fps} / {base:.7f}")
    frames = sorted(r["index"] for r in capture["per_frame"])
    f.check((scene.frame_start, scene.frame_end) == (frames[0], frames[-1]),
            f"{label}: frame range {scene.frame_start}-{scene.frame_end}, captured {frames[0]}-{frames[-1]}")
    w, h = camera["image_width"], camera["image_height"]
    f.check((scene.render.resolution_x, scene.render.resolution_y) == (w, h),
            f"{label}: render size {scene.render.resolution_x}x{scene.render.resolution_y}, source {w}x{h}")
    cam = scene.camera
    if not f.check(cam is not None and cam.data.type == "ORTHO", f"{label}: no orthographic scene camera"):
        return None
    want = max(w, h) * camera["projection"]["metres_per_pixel"]
    f.check(abs(cam.data.ortho_scale - want) < 1e-6 * want,
            f"{label}: ortho_scale {cam.data.ortho_scale:.6f}, expected {want:.6f}")
    print(f"{label}: {scene.render.fps} / {scene.render.fps_base:.7f} fps, frames {scene.frame_start}-"
          f"{scene.frame_end}, camera {cam.name} ortho_scale {cam.data.ortho_scale:.6f}", flush=True)
    return cam


def check_background(bpy, f: Failures, label: str, cam, source, frames: list) -> None:
    """The camera's background shows source frame i at scene frame i."""
    scene = bpy.context.scene
    if source is None:
        f.check(len(cam.data.background_images) == 0, f"{label}: a background without a source")
        return
    if not f.check(len(cam.data.background_images) == 1 and cam.data.show_background_images,
                   f"{label}: expected one shown background image, found {len(cam.data.background_images)}"):
        return
    bg = cam.data.background_images[0]
    image, user = bg.image, bg.image_user
    files = capture_scene.frame_files(source) if source.is_dir() else None
    bad = []
    for i in frames:
        scene.frame_set(i)
        if files is not None:
            shown = Path(image.filepath_from_user(image_user=user))
            if shown != files[i]:
                bad.append(f"frame {i} shows {shown.name}, expected {files[i].name}")
        elif user.frame_current != i + 1:
            bad.append(f"frame {i} shows movie frame {user.frame_current}, expected {i + 1}")
    kind = "SEQUENCE" if files is not None else "MOVIE"
    f.check(image.source == kind, f"{label}: background image source {image.source}, expected {kind}")
    f.check(not bad, f"{label}: background: {'; '.join(bad[:5])}")
    print(f"{label}: background {image.source} {Path(image.filepath).name}: source frame i at scene frame i on "
          f"{len(frames) - len(bad)} of {len(frames)} frames", flush=True)


def check_joints(bpy, f: Failures, label: str, arm, cam, capture: dict, camera: dict) -> None:
    """Every joint through the scene camera within 1 px of the capture at every captured frame."""
    mesh = next(o for o in bpy.data.objects if o.type == "MESH" and o.parent == arm)
    tips = {s: (mesh, toe_tip_vertices(mesh, arm, s)) for s in ("l", "r")}
    w, h = camera["image_width"], camera["image_height"]
    worst = (0.0, -1, "")
    for record in capture["per_frame"]:
        bpy.context.scene.frame_set(record["index"])
        got, want = blender_joints(bpy, arm, cam, tips, w, h), capture_joints(record)
        for name in joint_names():
            d = math.dist(got[name], want[name])
            worst = max(worst, (d, record["index"], name))
    f.check(worst[0] <= TOLERANCE_PX, f"{label}: joint {worst[2]} at frame {worst[1]} is {worst[0]:.3f} px from "
                                      "the capture through the scene camera")
    print(f"{label}: joints through the scene camera: max {worst[0]:.4f} px from the capture "
          f"({len(capture['per_frame'])} frames x {len(joint_names())} joints)", flush=True)


def project(bpy, cam, point, w: int, h: int) -> tuple:
    """Pixel of a world point through ``cam`` (x right, y down)."""
    from bpy_extras.object_utils import world_to_camera_view

    uvd = world_to_camera_view(bpy.context.scene, cam, point)
    return uvd.x * w, (1.0 - uvd.y) * h


def check_contours(bpy, f: Failures, label: str, cam, capture: dict, camera: dict) -> None:
    """The contour curves: keyed on every captured frame that has the contour, on the capture's contour
    pixels there, hidden on the other frames; none for a capture without contours."""
    scene = bpy.context.scene
    prefix = f"gaitcap {Path(capture['_folder']).name}"
    records = {r["index"]: r for r in capture["per_frame"]}
    span = range(min(records), max(records) + 1)
    w, h = camera["image_width"], camera["image_height"]
    worst, wrong, made = (0.0, -1, ""), [], 0
    for key, edge, name, _, _ in capture_scene.CONTOURS:
        has = {i for i, r in records.items() if capture_scene.contour_points(r, key, edge)}
        obj = bpy.data.objects.get(f"{prefix} {name}")
        if not has:
            f.check(obj is None, f"{label}: a curve {name} for a contour the capture does not have")
            continue
        if not f.check(obj is not None and obj.type == "CURVE", f"{label}: no curve {prefix} {name}"):
            continue
        made += 1
        keyed = {round(k.co.x) for fc in gltf_to_fbx.action_fcurves(obj.data.animation_data.action)
                 for k in fc.keyframe_points}
        f.check(keyed == has, f"{label}: curve {name} keyed on {len(keyed)} frames, the capture has it on {len(has)}")
        for i in span:
            scene.frame_set(i)
            if (i in has) == obj.hide_render or (i in has) == obj.hide_viewport:
                wrong.append(f"{name} frame {i}")
            if i not in has:
                continue
            ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
            pts = [ev.matrix_world @ p.co.to_3d() for p in ev.data.splines[0].points]
            for p, want in zip(pts, capture_scene.contour_points(records[i], key, edge)):
                worst = max(worst, (math.dist(project(bpy, cam, p, w, h), want), i, name))
    f.check(worst[0] <= TOLERANCE_PX, f"{label}: contour {worst[2]} at frame {worst[1]} is {worst[0]:.3f} px off")
    f.check(not wrong, f"{label}: curves shown without a contour or hidden with one: {wrong[:5]}")
    print(f"{label}: {made} contour curves keyed on the captured frames, points within {worst[0]:.4f} px of the "
          f"capture's, hidden on the {len(span) - len(records)} frames left out", flush=True)


def check_confidence(bpy, f: Failures, label: str, arm, gltf: Path, capture: dict) -> None:
    """Every joint's animated ``confidence`` equals the glTF's per frame, 0 on gaps."""
    extras = gltf_to_fbx.gltf_json(gltf)["animations"][0]["extras"]["gaitcap"]
    table = dict(zip(extras["frame_indices"], extras["confidence"]))
    records = sorted(r["index"] for r in capture["per_frame"])
    bones = [b for b in extras["joints"] if b in arm.pose.bones]
    paths = {fc.data_path for fc in gltf_to_fbx.action_fcurves(arm.animation_data.action)}
    f.check(all(f'pose.bones["{b}"]["confidence"]' in paths for b in bones),
            f"{label}: not every bone's confidence is animated")
    worst = (0.0, -1, "")
    for i in range(records[0], records[-1] + 1):
        bpy.context.scene.frame_set(i)
        row = table.get(i, [0.0] * len(extras["joints"]))
        for j, b in enumerate(extras["joints"]):
            if b in arm.pose.bones:
                worst = max(worst, (abs(arm.pose.bones[b].get("confidence", math.nan) - row[j]), i, b))
    f.check(worst[0] <= 1e-6, f"{label}: confidence of {worst[2]} at frame {worst[1]} off by {worst[0]:.2e}")
    print(f"{label}: confidence on {len(bones)} pose bones, within {worst[0]:.1e} of the glTF's on every frame "
          "(0 where left out)", flush=True)


def check_import(bpy, f: Failures, label: str, folder: Path, source, give_source: bool = False) -> None:
    """One capture through the import operator (see the module documentation); ``give_source``: pass the source
    as the operator's ``source`` instead of letting it find the one the capture names."""
    fresh_scene(bpy)
    result = run_import(bpy, folder, str(source) if give_source else "")
    if not f.check(result == {"FINISHED"}, f"{label}: import_capture gave {result}"):
        return
    capture = json.loads((folder / "capture.json").read_text())
    capture["_folder"] = str(folder)
    camera = json.loads((folder / "camera.json").read_text())
    cam = check_rate_and_camera(bpy, f, label, capture, camera)
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    if cam is None or not f.check(len(arms) == 1, f"{label}: {len(arms)} armatures"):
        return
    frames = sorted(r["index"] for r in capture["per_frame"])
    check_background(bpy, f, label, cam, source, frames)
    check_joints(bpy, f, label, arms[0], cam, capture, camera)
    check_contours(bpy, f, label, cam, capture, camera)
    check_confidence(bpy, f, label, arms[0], folder / "walk.glb", capture)
    if source is None:
        check_warnings(bpy, f, label, folder, capture)


def check_warnings(bpy, f: Failures, label: str, folder: Path, capture: dict) -> None:
    """A capture whose source is not found (and which has no contours) imports with warnings saying so."""
    fresh_scene(bpy)
    with quiet():
        warnings = capture_scene.import_capture(bpy.context, folder).warnings
    want = ["; give them as the source to see them behind the camera"]
    if not any(capture_scene.contour_points(r, "body", None) for r in capture["per_frame"]):
        want.append("the capture has no contours")
    missing = [w for w in want if not any(w in text for text in warnings)]
    f.check(not missing, f"{label}: warnings {warnings} lack {missing}")
    print(f"{label}: warnings: {'; '.join(w[:90] for w in warnings)}", flush=True)


def without_gaitcap():
    """Environment changes that hide gaitcap (no GAITCAP_BIN, an empty PATH); returns the old values."""
    saved = {k: os.environ.get(k) for k in ("GAITCAP_BIN", "PATH")}
    os.environ.pop("GAITCAP_BIN", None)
    os.environ["PATH"] = ""
    return saved


def restore(saved: dict) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def check_bare_folder(bpy, f: Failures, tmp: Path, gaitcap_bin: str) -> None:
    """A folder with only capture.json: an error naming what to do without gaitcap, an import with it."""
    bare = tmp / "bare"
    bare.mkdir()
    shutil.copy(GOLDEN / "capture.json", bare / "capture.json")
    fresh_scene(bpy)
    saved = without_gaitcap()
    try:
        result = run_import(bpy, bare)
    finally:
        restore(saved)
    f.check(isinstance(result, str) and "gaitcap to export them is not found" in result
            and "gaitcap export" in result, f"bare folder without gaitcap: {result}")
    print(f"bare folder without gaitcap: {str(result).strip().splitlines()[0][:160]}", flush=True)
    fresh_scene(bpy)
    os.environ["GAITCAP_BIN"] = gaitcap_bin
    result = run_import(bpy, bare)
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    f.check(result == {"FINISHED"} and len(arms) == 1 and bpy.context.scene.camera is not None,
            f"bare folder with gaitcap: {result}, {len(arms)} armatures")
    f.check(sorted(p.name for p in bare.iterdir()) == ["capture.json"], "bare folder: files were written into it")
    print(f"bare folder with gaitcap: {result}, the export made in a temporary folder", flush=True)


# --- retarget -----------------------------------------------------------------------------------------------

def world_heads(bpy, arm, frames) -> dict:
    """Frame -> bone -> world head position."""
    out = {}
    for i in frames:
        bpy.context.scene.frame_set(i)
        out[i] = {b.name: np.array(arm.matrix_world @ b.head) for b in arm.pose.bones}
    return out


def user_rig(bpy, transformed: bool):
    """``samples/rigs/mixamo.glb`` imported as a user's rig; ``transformed``: its object turned 90 degrees about
    X and scaled by 0.01 with the rest pose changed to keep the same world pose (a Mixamo FBX in Blender)."""
    from mathutils import Matrix

    fresh_scene(bpy)
    with quiet():
        bpy.ops.import_scene.gltf(filepath=str(RIG))
    rig = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    if transformed:
        turn = Matrix.Rotation(math.pi / 2, 4, "X") @ Matrix.Scale(0.01, 4)
        for obj in bpy.context.view_layer.objects:
            obj.select_set(obj is rig or obj.parent is rig)
        bpy.context.view_layer.objects.active = rig
        rig.matrix_world = turn.inverted()
        bpy.context.view_layer.update()
        with quiet():
            bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
        rig.matrix_world = turn
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj is rig)
    bpy.context.view_layer.objects.active = rig
    return rig


def check_retarget(bpy, f: Failures, tmp: Path, gaitcap_bin: str) -> None:
    """The retarget operator against ``gaitcap retarget`` run directly on the rig file."""
    capture = GOLDEN / "capture.json"
    direct = tmp / "direct_mixamo.glb"
    subprocess.run([gaitcap_bin, "retarget", str(capture), "--rig", str(RIG), "-o", str(direct)], check=True,
                   capture_output=True)
    frames = sorted(r["index"] for r in json.loads(capture.read_text())["per_frame"])
    fresh_scene(bpy)
    ref = world_heads(bpy, gltf_to_fbx.import_gltf(bpy, direct, 25.0).armature, frames)
    os.environ["GAITCAP_BIN"] = gaitcap_bin
    for transformed in (False, True):
        label = f"retarget onto {RIG.name}{' (object turned 90 deg about X, scale 0.01)' if transformed else ''}"
        rig = user_rig(bpy, transformed)
        try:
            with quiet():
                result = bpy.ops.gaitcap.retarget_capture(capture=str(capture))
        except RuntimeError as e:
            result = str(e)
        if not f.check(result == {"FINISHED"}, f"{label}: {result}"):
            continue
        got = world_heads(bpy, rig, frames)
        worst = max((float(np.linalg.norm(got[i][b] - ref[i][b])), i, b) for i in frames for b in ref[i])
        f.check(worst[0] <= TOLERANCE_M, f"{label}: bone {worst[2]} at frame {worst[1]} is {worst[0] * 1e3:.3f} mm "
                                         "from gaitcap retarget's")
        print(f"{label}: {len(ref[frames[0]])} bones at {len(frames)} frames within {worst[0] * 1e3:.4f} mm of "
              f"`gaitcap retarget` on the rig file; action {rig.animation_data.action.name}", flush=True)
    rig = user_rig(bpy, False)
    saved = without_gaitcap()
    try:
        with quiet():
            result = bpy.ops.gaitcap.retarget_capture(capture=str(capture))
    except RuntimeError as e:
        result = str(e)
    finally:
        restore(saved)
    f.check(isinstance(result, str) and "gaitcap not found" in result, f"retarget without gaitcap: {result}")
    print(f"retarget without gaitcap: {str(result).strip().splitlines()[0][:160]}", flush=True)


# --- the extension ------------------------------------------------------------------------------------------

def check_extension(f: Failures, tmp: Path) -> None:
    """Blender's extension tool validates the manifest and builds the zip, which holds the add-on's files."""
    import bpy

    tool = Path(bpy.utils.system_resource("SCRIPTS")) / BL_EXT
    for cmd in (["validate", str(ADDON)], ["build", "--source-dir", str(ADDON), "--output-dir", str(tmp)]):
        r = subprocess.run([sys.executable, str(tool), *cmd], capture_output=True, text=True)
        f.check(r.returncode == 0, f"extension {cmd[0]}: {r.stdout.strip()} {r.stderr.strip()}")
    built = sorted(tmp.glob("gaitcap_blender-*.zip"))
    if f.check(len(built) == 1, f"extension build: {len(built)} zips"):
        names = set(zipfile.ZipFile(built[0]).namelist())
        want = {"__init__.py", "blender_manifest.toml", "capture_scene.py", "gltf_to_fbx.py", "retarget.py",
                "runner.py"}
        f.check(want <= names, f"extension zip lacks {sorted(want - names)}")
        print(f"extension: manifest valid, built {built[0].name} with {sorted(names)}", flush=True)


# --- main ---------------------------------------------------------------------------------------------------

def gaitcap_binary() -> str:
    """A gaitcap executable path (built with cargo when only ``cargo run`` is at hand)."""
    cmd = gaitcap_command()
    if len(cmd) == 1:
        return cmd[0]
    subprocess.run(["cargo", "build", "-q", "--release"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "release" / "gaitcap")


def run(keep, folder=None, capture=None) -> bool:
    """Runs every check (only the import of ``folder`` when given; from the capture of ``samples/synth-plain``
    in ``capture`` when given); returns True when all passed."""
    f = Failures()
    with quiet():
        import bpy
    import gaitcap_blender

    gaitcap_blender.register()
    if folder is not None:
        check_import(bpy, f, str(folder), folder, None)
        print(f"blender_addon_check: {'PASS' if not f.items else f'FAIL ({len(f.items)} checks)'}", flush=True)
        return not f.items
    gaitcap_bin = gaitcap_binary()
    with tempfile.TemporaryDirectory(prefix="gaitcap_addon_check_") as tmp:
        tmp = Path(keep) if keep else Path(tmp)
        tmp.mkdir(parents=True, exist_ok=True)
        for label, (folder, source, give) in make_captures(tmp, capture).items():
            check_import(bpy, f, label, folder, source, give)
        check_bare_folder(bpy, f, tmp, gaitcap_bin)
        check_retarget(bpy, f, tmp, gaitcap_bin)
        check_extension(f, tmp)
    gaitcap_blender.unregister()
    print(f"blender_addon_check: {'PASS' if not f.items else f'FAIL ({len(f.items)} checks)'}", flush=True)
    return not f.items


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--keep", type=Path, help="make the captures in this folder and keep them")
    p.add_argument("--folder", type=Path, help="only check the import of this capture folder (no source)")
    p.add_argument("--capture", type=Path, help="a capture of samples/synth-plain to start from (default: make one)")
    args = p.parse_args(argv)
    return 0 if run(args.keep, args.folder, args.capture) else 1


if __name__ == "__main__":
    sys.exit(main())
