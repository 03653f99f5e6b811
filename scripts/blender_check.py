#!/usr/bin/env python3
"""Checks a gaitcap export in Blender: re-renders the skinned stick figure through the exported camera over the
source frames, and measures the reprojection of every joint against the capture's 2-D joints.

In a fresh empty Blender 5.0 scene (bpy module, headless):

- the export is imported with Blender's own importer (``.glb``/``.gltf``: ``import_scene.gltf``, the scene fps
  set to the capture's first; ``.usda``: ``wm.usd_import``; ``.bvh``: ``import_anim.bvh``, centimetres, frame 1 =
  ``camera.json first_frame``), exactly as ``blender_import_check.py`` does; Blender frame = source frame index
  for glTF and USD, ``1 + index - first_frame`` for BVH;
- the camera is the imported source camera for glTF and USD (Blender 5.0.1's USD importer makes an orthographic
  camera 10x too wide; that known factor is divided out, see ``blender_import_check.py``); BVH carries no camera,
  so it is built from ``camera.json`` by the Blender add-on's ``build_camera`` (orthographic ``ortho_scale =
  max(W, H) * metres_per_pixel``, or a pinhole with ``lens = f_px * 36 / W``; the Y-up pose turned into
  Blender's Z-up by the importers' +90 degree rotation about X, docs/formats.md 5.1);
- the stick figure is the export's own skinned mesh for glTF and USD; for BVH one is built (a cylinder per bone
  and a sphere per joint, one vertex group per bone at weight 1, with an Armature modifier, docs/formats.md 5.2);
- every ``--every``-th captured frame is rendered (Workbench by default, flat colour, transparent film,
  Standard view transform) and alpha-composited over the source frame with crosses at the capture's joints,
  into ``CHECK/frames/NNNNNN.png`` and ``CHECK/overlay.mp4`` (ffmpeg);
- on **every** captured frame (no render needed), each joint (pelvis; hip, knee, ankle, toe tip of both legs)
  is projected through Blender's camera (``bpy_extras.object_utils.world_to_camera_view`` of the evaluated
  bone heads, to pixels with y down) and compared with the capture's 2-D joint. The toe tip is the BVH toe
  bone's tail (its End Site) or, for glTF/USD, the far end of the toe's box in the evaluated stick-figure mesh
  (the exported leaf bones carry no tip length). Results go to ``CHECK/reprojection.json`` (per frame and
  joint, and max/mean/p95 per joint and overall).

When a ``truth.json`` lies in or beside the frames folder (the synthetic walker), the same numbers are also
computed against the true joints (one global left/right swap allowed, docs/conventions.md); they are reported only.

Exits 1 when any joint is more than ``--threshold-px`` (default 1 px) from the capture, naming frame and joint.

Usage: ``blender_check.py --capture OUT/capture.json --export OUT/walk.glb --frames INPUT -o CHECK
[--camera OUT/camera.json] [--threshold-px 1.0] [--engine workbench|cycles] [--every 5] [--no-video]``
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from blender_import_check import BLENDER_USD_ORTHO_FACTOR, CheckError, fresh_scene, quiet  # noqa: E402
# (blender_import_check puts blender/ on sys.path: the BVH's camera is built by the add-on's own code.)

#: Capture joint -> (bone, "head" or "tip"), per leg suffix.
LEG_JOINTS = (("hip", "thigh", "head"), ("knee", "shin", "head"), ("ankle", "foot", "head"), ("toe", "toe", "tip"))
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg")
VIDEO_EXTENSIONS = (".mp4", ".avi", ".mov", ".mkv", ".webm")
#: Stick-figure colour (Workbench flat shading) and the cross colour of the capture's joints.
FIGURE_RGB = (1.0, 0.82, 0.1)
CROSS_RGB = (0, 230, 120)
STICK_RADIUS_M = 0.018


def joint_names() -> list:
    """The checked joints, in report order."""
    return ["pelvis"] + [f"{side} {j}" for side in ("left", "right") for j, _, _ in LEG_JOINTS]


def capture_joints(record: dict) -> dict:
    """Capture joint name -> (x, y) pixels for one per-frame record (capture or truth)."""
    out = {"pelvis": tuple(record["pelvis_px"])}
    for side in ("left", "right"):
        px = record["legs"][side]["joints_px"]
        for j, _, _ in LEG_JOINTS:
            out[f"{side} {j}"] = tuple(px[j])
    return out


def swapped(joints: dict) -> dict:
    """The same joints with left and right exchanged."""
    out = {}
    for k, v in joints.items():
        if k.startswith("left "):
            out["right " + k[5:]] = v
        elif k.startswith("right "):
            out["left " + k[6:]] = v
        else:
            out[k] = v
    return out


# --- frames --------------------------------------------------------------------------------------------------

def natural_key(name: str):
    """Sort key that orders frame2 before frame10."""
    import re
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", name)]


def frame_files(frames: Path, tmp: Path) -> list:
    """The source frames as image files, in order (a video is decoded into ``tmp`` with ffmpeg)."""
    if frames.is_dir():
        files = [p for p in frames.iterdir() if p.suffix.lower() in IMAGE_EXTENSIONS]
        if not files and (frames / "frames").is_dir():
            return frame_files(frames / "frames", tmp)
        if not files:
            raise CheckError(f"{frames}: no PNG or JPEG frames")
        return sorted(files, key=lambda p: natural_key(p.name))
    if frames.suffix.lower() in VIDEO_EXTENSIONS:
        out = tmp / "source"
        out.mkdir()
        subprocess.run(["ffmpeg", "-v", "error", "-i", str(frames), "-vsync", "0", "-start_number", "0",
                        str(out / "%06d.png")], check=True)
        return sorted(out.glob("*.png"))
    raise CheckError(f"{frames}: not a frame folder or a video")


def find_truth(frames: Path):
    """``truth.json`` in or beside the frames folder, if there is one."""
    base = frames if frames.is_dir() else frames.parent
    for p in (base / "truth.json", base.parent / "truth.json"):
        if p.is_file():
            return p
    return None


# --- scene ---------------------------------------------------------------------------------------------------

def import_export(bpy, path: Path, camera: dict) -> str:
    """Imports the export into a fresh scene; returns its kind (``bvh``, ``gltf`` or ``usd``)."""
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        fresh_scene(bpy)
        with quiet():
            result = bpy.ops.import_anim.bvh(filepath=str(path), global_scale=0.01, frame_start=1,
                                             update_scene_fps=True, rotate_mode="NATIVE",
                                             axis_forward="-Z", axis_up="Y")
        kind = "bvh"
    elif suffix in (".glb", ".gltf"):
        fresh_scene(bpy, fps=camera["fps"])
        with quiet():
            result = bpy.ops.import_scene.gltf(filepath=str(path))
        kind = "gltf"
    elif suffix in (".usda", ".usd", ".usdc"):
        fresh_scene(bpy, fps=camera["fps"])
        with quiet():
            result = bpy.ops.wm.usd_import(filepath=str(path))
        kind = "usd"
    else:
        raise CheckError(f"{path}: unknown export type (use .bvh, .glb, .gltf or .usda)")
    if result != {"FINISHED"}:
        raise CheckError(f"{path}: import failed: {result}")
    return kind


def the_armature(bpy, label: str):
    """The one imported armature."""
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        raise CheckError(f"{label}: expected one armature after import, found {len(arms)}")
    return arms[0]


def scene_camera(bpy, kind: str, camera: dict, label: str):
    """The camera to check through: the imported one (glTF, USD) or one built from camera.json (BVH)."""
    if kind == "bvh":
        from gaitcap_blender.capture_scene import build_camera

        cam = build_camera(camera, "camera_json")
    else:
        cams = [o for o in bpy.data.objects if o.type == "CAMERA"]
        if len(cams) != 1:
            raise CheckError(f"{label}: expected one imported camera, found {len(cams)}")
        cam = cams[0]
        if kind == "usd" and cam.data.type == "ORTHO":
            cam.data.ortho_scale /= BLENDER_USD_ORTHO_FACTOR
    scene = bpy.context.scene
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = camera["image_width"], camera["image_height"]
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    return cam


def build_stick_figure(bpy, arm):
    """A skinned stick figure for an armature without a mesh (BVH): cylinders joint to child (to the tail for a
    leaf) and a sphere per joint, each bound at weight 1 to the bone that moves it, in the rest pose."""
    import bmesh
    from mathutils import Matrix

    mesh = bpy.data.meshes.new("stick_figure")
    obj = bpy.data.objects.new("stick_figure", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bones = list(arm.data.bones)
    for b in bones:
        obj.vertex_groups.new(name=b.name)
    bm = bmesh.new()
    deform = bm.verts.layers.deform.verify()

    def bind(verts, group):
        for v in verts:
            v[deform][group] = 1.0

    for gi, b in enumerate(bones):
        head = b.head_local
        targets = [c.head_local for c in b.children] or [b.tail_local]
        for t in targets:
            d = t - head
            length = d.length
            if length < 1e-4:
                continue
            rot = d.normalized().to_track_quat("Z", "Y").to_matrix().to_4x4()
            mat = Matrix.Translation(head + 0.5 * d) @ rot
            made = bmesh.ops.create_cone(bm, cap_ends=True, cap_tris=False, segments=10, radius1=STICK_RADIUS_M,
                                         radius2=STICK_RADIUS_M, depth=length, matrix=mat)
            bind(made["verts"], gi)
        made = bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=8, radius=1.6 * STICK_RADIUS_M,
                                         matrix=Matrix.Translation(head))
        bind(made["verts"], gi)
    bm.verts.index_update()
    bm.to_mesh(mesh)
    bm.free()
    obj.parent = arm
    obj.matrix_parent_inverse = arm.matrix_world.inverted()
    obj.matrix_world = arm.matrix_world.copy()
    mod = obj.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    return obj


def skinned_meshes(bpy, arm):
    """Mesh objects deformed by the armature."""
    return [o for o in bpy.data.objects if o.type == "MESH"
            and any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers)]


def toe_tip_vertices(mesh_obj, arm, side: str):
    """Indices of the far-end vertices of the toe box (the toe tip) in the rest pose, or None."""
    group = mesh_obj.vertex_groups.get(f"toe_{side}")
    if group is None:
        return None
    head = arm.matrix_world @ arm.data.bones[f"toe_{side}"].head_local
    rest = mesh_obj.matrix_world
    cand = []
    for v in mesh_obj.data.vertices:
        if any(g.group == group.index and g.weight > 0.5 for g in v.groups):
            cand.append((v.index, ((rest @ v.co) - head).length))
    if not cand:
        return None
    far = max(d for _, d in cand)
    return [i for i, d in cand if d > far - 1e-4]


def setup_render(bpy, engine: str, meshes):
    """Flat-coloured render of the figure on a transparent film, Standard view transform."""
    scene = bpy.context.scene
    if engine == "cycles":
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = 8
        scene.cycles.use_denoising = False
        mat = bpy.data.materials.new("figure")
        nodes = mat.node_tree.nodes
        for n in list(nodes):
            nodes.remove(n)
        em = nodes.new("ShaderNodeEmission")
        em.inputs["Color"].default_value = (*FIGURE_RGB, 1.0)
        out = nodes.new("ShaderNodeOutputMaterial")
        mat.node_tree.links.new(em.outputs["Emission"], out.inputs["Surface"])
        for m in meshes:
            m.data.materials.clear()
            m.data.materials.append(mat)
    else:
        scene.render.engine = "BLENDER_WORKBENCH"
        shading = scene.display.shading
        shading.light = "FLAT"
        shading.color_type = "SINGLE"
        shading.single_color = FIGURE_RGB
        shading.show_shadows = False
        shading.show_cavity = False
        shading.show_object_outline = False
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    # Hide everything that is not the figure (e.g. imported empties do not render anyway).
    for o in bpy.data.objects:
        if o.type == "MESH" and o not in meshes:
            o.hide_render = True


# --- measurement ---------------------------------------------------------------------------------------------

def blender_joints(bpy, arm, cam, mesh_tips, width: int, height: int) -> dict:
    """Joint name -> (x, y) pixels through Blender's camera at the current frame."""
    from bpy_extras.object_utils import world_to_camera_view

    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    to_px = lambda p: (lambda uvd: (uvd.x * width, (1.0 - uvd.y) * height))(world_to_camera_view(scene, cam, p))
    pb = arm.pose.bones
    mw = arm.matrix_world
    out = {"pelvis": to_px(mw @ pb["pelvis"].head)}
    for side, s in (("left", "l"), ("right", "r")):
        for j, bone, where in LEG_JOINTS:
            b = pb[f"{bone}_{s}"]
            if where == "head":
                world = mw @ b.head
            elif mesh_tips and mesh_tips.get(s):
                obj, idx = mesh_tips[s]
                ev = obj.evaluated_get(depsgraph)
                me = ev.to_mesh()
                pts = [ev.matrix_world @ me.vertices[i].co for i in idx]
                ev.to_mesh_clear()
                world = sum(pts[1:], pts[0].copy()) / len(pts)
            else:
                world = mw @ b.tail
            out[f"{side} {j}"] = to_px(world)
    return out


def stats(errors: dict) -> dict:
    """max/mean/p95 (px) and worst frame per joint and overall, from joint -> [(frame, error)]."""
    out = {}
    every = []
    for name, pairs in errors.items():
        e = np.array([d for _, d in pairs])
        worst = pairs[int(np.argmax(e))][0] if len(e) else None
        out[name] = {"max_px": float(e.max(initial=0.0)), "mean_px": float(e.mean()) if len(e) else 0.0,
                     "p95_px": float(np.percentile(e, 95)) if len(e) else 0.0, "worst_frame": worst}
        every += [(f, d, name) for f, d in pairs]
    e = np.array([d for _, d, _ in every])
    worst = every[int(np.argmax(e))] if every else (None, 0.0, None)
    out["overall"] = {"max_px": float(e.max(initial=0.0)), "mean_px": float(e.mean()) if len(e) else 0.0,
                      "p95_px": float(np.percentile(e, 95)) if len(e) else 0.0,
                      "worst_frame": worst[0], "worst_joint": worst[2]}
    return out


# --- compositing ---------------------------------------------------------------------------------------------

def composite(frame_path: Path, render_path: Path, joints_capture: dict, joints_blender: dict, out: Path,
              label: str):
    """Source frame + rendered figure + crosses at the capture's joints and rings at Blender's."""
    from PIL import Image, ImageDraw

    base = Image.open(frame_path).convert("RGBA")
    fig = Image.open(render_path).convert("RGBA")
    if fig.size != base.size:
        raise CheckError(f"{render_path}: render is {fig.size}, frame {frame_path} is {base.size}")
    img = Image.alpha_composite(base, fig)
    d = ImageDraw.Draw(img)
    r = max(3, round(base.size[1] / 120))
    for (x, y) in joints_capture.values():
        d.line([(x - r, y), (x + r, y)], fill=(*CROSS_RGB, 255), width=1)
        d.line([(x, y - r), (x, y + r)], fill=(*CROSS_RGB, 255), width=1)
    for (x, y) in joints_blender.values():
        d.ellipse([x - r, y - r, x + r, y + r], outline=(255, 60, 200, 255), width=1)
    d.rectangle([0, 0, 8 * len(label) + 8, 16], fill=(0, 0, 0, 150))
    d.text((4, 2), label, fill=(255, 255, 255, 255))
    img.convert("RGB").save(out)


def encode_video(frames_dir: Path, out: Path, fps: float) -> bool:
    """Encodes ``frames_dir/*.png`` (in name order) as H.264; returns False when ffmpeg is missing or fails."""
    if shutil.which("ffmpeg") is None:
        print("note: ffmpeg not found; no overlay video", flush=True)
        return False
    cmd = ["ffmpeg", "-v", "error", "-y", "-framerate", f"{fps:.6g}", "-pattern_type", "glob", "-i",
           str(frames_dir / "*.png"), "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
           "-pix_fmt", "yuv420p", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        print(f"note: ffmpeg failed: {r.stderr.strip()}", flush=True)
        return False
    return True


# --- main ----------------------------------------------------------------------------------------------------

def run(args) -> int:
    """Runs the check; returns the exit status."""
    started = time.monotonic()
    capture = json.loads(args.capture.read_text())
    camera_path = args.camera or args.export.parent / "camera.json"
    camera = json.loads(camera_path.read_text())
    width, height = camera["image_width"], camera["image_height"]
    src = capture["source"]
    if (width, height) != (src["width"], src["height"]):
        raise CheckError(f"{camera_path}: camera is {width}x{height}, the capture {src['width']}x{src['height']}")
    records = {int(r["index"]): r for r in capture["per_frame"]}
    if not records:
        raise CheckError(f"{args.capture}: no captured frames")
    with quiet():
        import bpy
    label = str(args.export)
    kind = import_export(bpy, args.export, camera)
    arm = the_armature(bpy, label)
    cam = scene_camera(bpy, kind, camera, label)
    meshes = skinned_meshes(bpy, arm)
    built = False
    if not meshes:
        if kind != "bvh":
            raise CheckError(f"{label}: the export has no mesh skinned to {arm.name}")
        meshes = [build_stick_figure(bpy, arm)]
        built = True
    mesh_tips = None
    if kind != "bvh":
        mesh_tips = {}
        for s in ("l", "r"):
            for m in meshes:
                idx = toe_tip_vertices(m, arm, s)
                if idx:
                    mesh_tips[s] = (m, idx)
                    break
            if s not in mesh_tips:
                raise CheckError(f"{label}: no stick-figure vertices bound to toe_{s}; cannot find the toe tip")
    first = int(camera.get("first_frame", 0))
    to_blender_frame = (lambda i: 1 + i - first) if kind == "bvh" else (lambda i: i)

    truth_path = find_truth(args.frames)
    truth = None
    if truth_path is not None:
        t = json.loads(truth_path.read_text())
        truth = {int(r["index"]): r for r in t["per_frame"]}

    scene = bpy.context.scene
    out = args.output
    (out / "frames").mkdir(parents=True, exist_ok=True)
    indices = sorted(records)
    render_set = set(indices[::max(1, args.every)])
    setup_render(bpy, args.engine, meshes)
    per_frame = []
    errors = {n: [] for n in joint_names()}
    truth_pairs = {"direct": {n: [] for n in joint_names()}, "swapped": {n: [] for n in joint_names()}}
    rendered = []
    with tempfile.TemporaryDirectory(prefix="gaitcap_blender_check_") as tmp:
        tmp = Path(tmp)
        files = frame_files(args.frames, tmp) if not args.no_render else []
        if files and len(files) != src["frames"]:
            raise CheckError(f"{args.frames}: {len(files)} frames, the capture was made from {src['frames']}")
        render_time = 0.0
        for i in indices:
            scene.frame_set(to_blender_frame(i))
            got = blender_joints(bpy, arm, cam, mesh_tips, width, height)
            want = capture_joints(records[i])
            entry = {"index": i, "blender_frame": to_blender_frame(i), "joints": {}}
            for n in joint_names():
                d = math.hypot(got[n][0] - want[n][0], got[n][1] - want[n][1])
                errors[n].append((i, d))
                entry["joints"][n] = {"blender_px": [round(got[n][0], 4), round(got[n][1], 4)],
                                      "capture_px": [round(want[n][0], 4), round(want[n][1], 4)],
                                      "error_px": d}
            if truth is not None and i in truth:
                tj = capture_joints(truth[i])
                for mode, ref in (("direct", tj), ("swapped", swapped(tj))):
                    for n in joint_names():
                        truth_pairs[mode][n].append((i, math.hypot(got[n][0] - ref[n][0], got[n][1] - ref[n][1])))
            per_frame.append(entry)
            if i in render_set and files:
                t0 = time.monotonic()
                rpath = tmp / f"render_{i:06d}.png"
                scene.render.filepath = str(rpath)
                with quiet():
                    bpy.ops.render.render(write_still=True)
                render_time += time.monotonic() - t0
                opath = out / "frames" / f"{i:06d}.png"
                composite(files[i], rpath, want, got, opath, f"{args.export.name} frame {i}")
                rendered.append(i)
    summary = stats(errors)
    truth_summary = None
    if truth is not None:
        direct, swap = stats(truth_pairs["direct"]), stats(truth_pairs["swapped"])
        use_swap = swap["overall"]["mean_px"] < direct["overall"]["mean_px"]
        truth_summary = {"file": str(truth_path), "left_right_swapped": use_swap,
                         "per_joint": swap if use_swap else direct}
    video = None
    if rendered and not args.no_video:
        fps = float(camera["fps"]) / max(1, args.every)
        if encode_video(out / "frames", out / "overlay.mp4", fps):
            video = str(out / "overlay.mp4")
    report = {
        "format": "gaitcap.blender_check", "version": 1,
        "capture": str(args.capture), "export": str(args.export), "export_kind": kind,
        "camera": str(camera_path) if kind == "bvh" else f"imported from {args.export.name}",
        "stick_figure": "built from the armature" if built else "the export's skinned mesh",
        "engine": args.engine, "blender": bpy.app.version_string, "threshold_px": args.threshold_px,
        "frames_checked": len(indices), "frames_rendered": rendered, "video": video,
        "summary": summary, "truth": truth_summary, "per_frame": per_frame,
    }
    (out / "reprojection.json").write_text(json.dumps(report, indent=1) + "\n")
    o = summary["overall"]
    print(f"{args.export} ({kind}, Blender {bpy.app.version_string}, {args.engine}): {len(indices)} frames, "
          f"reprojection max {o['max_px']:.4f} px mean {o['mean_px']:.4f} px p95 {o['p95_px']:.4f} px; "
          f"rendered {len(rendered)} frames in {render_time if files else 0.0:.1f} s -> {out}", flush=True)
    for n in joint_names():
        s = summary[n]
        print(f"  {n:12s} max {s['max_px']:.4f}  mean {s['mean_px']:.4f}  p95 {s['p95_px']:.4f} px "
              f"(worst frame {s['worst_frame']})", flush=True)
    if truth_summary:
        t = truth_summary["per_joint"]["overall"]
        print(f"  against truth ({truth_path.name}{', left/right swapped' if truth_summary['left_right_swapped'] else ''}, "
              f"report only): max {t['max_px']:.2f} mean {t['mean_px']:.2f} p95 {t['p95_px']:.2f} px", flush=True)
    bad = [(e["index"], n, j["error_px"]) for e in per_frame for n, j in e["joints"].items()
           if j["error_px"] > args.threshold_px]
    for i, n, d in bad[:10]:
        print(f"FAIL {args.export}: frame {i}, {n}: {d:.3f} px from the capture (threshold {args.threshold_px} px)",
              flush=True)
    if len(bad) > 10:
        print(f"FAIL ... {len(bad) - 10} more joints above the threshold", flush=True)
    ok = not bad
    print(f"blender_check: {'PASS' if ok else 'FAIL'} {args.export} ({time.monotonic() - started:.1f} s)",
          flush=True)
    return 0 if ok else 1


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--capture", type=Path, required=True, help="capture.json")
    p.add_argument("--export", type=Path, required=True, help="walk.glb, walk.gltf, walk.usda or walk.bvh")
    p.add_argument("--frames", type=Path, required=True, help="the source frame folder or video")
    p.add_argument("-o", "--output", type=Path, required=True, help="folder for frames/, overlay.mp4, reprojection.json")
    p.add_argument("--camera", type=Path, help="camera.json (default: beside the export)")
    p.add_argument("--threshold-px", type=float, default=1.0)
    p.add_argument("--engine", choices=("workbench", "cycles"), default="workbench")
    p.add_argument("--every", type=int, default=5, help="render every N-th captured frame (numbers use all)")
    p.add_argument("--no-video", action="store_true", help="do not encode overlay.mp4")
    p.add_argument("--no-render", action="store_true", help="numbers only: render nothing")
    args = p.parse_args(argv)
    try:
        return run(args)
    except CheckError as e:
        print(f"FAIL {e}", flush=True)
        return 1
    except RuntimeError as e:  # a bpy operator that raised
        print(f"FAIL {args.export}: Blender: {e}", flush=True)
        return 1


if __name__ == "__main__":
    sys.exit(main())
