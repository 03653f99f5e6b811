#!/usr/bin/env python3
"""Checks the FBX that ``blender/gaitcap_blender/gltf_to_fbx.py`` makes from a gaitcap glTF, with Blender and
with assimp.

Unless ``--fbx`` is given, the converter is run first (as a command, into a temporary folder): it must exit 0.
Then, with ``--input-forward`` the glTF's known facing (``+x`` for gaitcap's own exports, ``+z`` for the sample
rigs), so the turn the FBX must have is known here and not taken from the converter:

- **Blender** (bpy 5.0.1, fresh empty scenes): the glTF is imported with exact timing (keys on the source frames
  of ``animations[0].extras.gaitcap.frame_indices``, which is checked), and the FBX with Blender's FBX importer.
  The FBX import must set the scene's rate to the glTF's exactly (29.97 as fps 30, fps_base 1.001), have one
  armature with exactly the glTF's bones and a key on every frame from the first captured frame to the last,
  and at every one of those frames every bone head must be within 1 mm of the glTF's, turned to face Blender's
  -Y (FBX +Z), and every vertex of each skinned mesh within 1 mm of the glTF's mesh. Blender 5.0.1's FBX
  importer places keys at ``seconds * fps`` without ``fps_base`` (its ``import_fbx.py``), so NTSC keys land
  0.1 % late; the check measures where they land, accepts only that or the exact frames, and samples there
  (a note says which).
- **assimp** (``assimp info`` and ``assimp dump -x``, the Debian package assimp-utils): one animation named
  after the file, ticks per second equal to the frame rate, duration = last - first captured frame (assimp
  starts the take at 0), a key on every frame for every bone, nodes named exactly like the glTF's joints under
  one ``Armature`` node, the skinned meshes with their bones, every joint below the root joint with the glTF
  node's own local rotation (0.05 degrees) and translation (x 100, 1 mm) at every keyed frame, so a rig keeps
  its joint axes in the engine, and, by forward kinematics over assimp's nodes and keys, every joint within
  1 mm of the glTF's at every frame in the file's own axes: Y up, centimetres, facing +Z. That the character
  is upright, in centimetres and facing +Z is checked as such too: in the first frame the highest joint is at
  least 1 m above the lowest, the lowest joints are within 15 cm of the floor,
  and the low bones (ankle to toe) point along +Z.

With ``--reference joints.json`` (the golden exports' reference joints, ``tests/reference_joints.rs``) the glTF
import is first checked against it at every captured frame (1 mm).

Usage: ``fbx_check.py --gltf walk.glb --input-forward +x [--fbx walk.fbx] [--fps F] [--reference joints.json]
[--keep DIR]``; prints the numbers and exits 1 when a check fails, naming file, frame and bone.
"""
from __future__ import annotations

import argparse
import math
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from gaitcap_reference import ROOT, Y_UP_TO_Z_UP, compare_positions, load_reference, report

sys.path.insert(0, str(ROOT / "blender"))
from gaitcap_blender import gltf_to_fbx  # noqa: E402
from gaitcap_blender.gltf_to_fbx import ConversionError, quiet  # noqa: E402

CONVERTER = ROOT / "blender" / "gaitcap_blender" / "gltf_to_fbx.py"
TOLERANCE_M = 1e-3
#: How far an imported key may be from where it should be, frames.
KEY_TOLERANCE = 1e-3
#: The lowest joints of the first frame must be this close to the floor (FBX y = 0), centimetres.
FLOOR_CM = 15.0
#: The highest joint must be this far above the lowest in the first frame, centimetres.
MIN_HEIGHT_CM = 100.0
#: A joint's local rotation in the FBX must be this close to the glTF node's, degrees. Blender's glTF import
#: of a bone pointing straight down (the thighs, 180 degrees from the pelvis) already rounds its roll by about
#: 0.02 degrees; the FBX adds nothing measurable to that.
JOINT_AXES_DEG = 0.05
#: The facing heuristic's height fraction (the converter's): bones this low are feet and toes.
FOOT_FRACTION = gltf_to_fbx.FOOT_HEIGHT_FRACTION


class CheckError(Exception):
    """A failed check that stops the run, with a message naming the file."""


def turn_to_front(forward: str) -> np.ndarray:
    """Blender-axes rotation that makes a glTF facing ``forward`` face Blender's -Y."""
    dx, dy = gltf_to_fbx.FORWARD_AXES[forward]
    # The rotation sending (dx, dy) to (0, -1): its columns are the images of X and Y.
    return np.array([[-dy, dx, 0.0], [-dx, -dy, 0.0], [0.0, 0.0, 1.0]])


# --- Blender ------------------------------------------------------------------------------------------------

def sample(bpy, arm, meshes, frames) -> tuple:
    """Bone heads and evaluated mesh vertices at the given Blender frames (floats allowed).

    Returns
    -------
    tuple
        ``(heads, vertices)``: list per frame of ``{bone: (3,) array}`` and of ``{mesh: (n, 3) array}``,
        world positions in metres.
    """
    scene = bpy.context.scene
    heads, verts = [], []
    for frame in frames:
        scene.frame_set(int(math.floor(frame)), subframe=frame - math.floor(frame))
        world = arm.matrix_world
        heads.append({pb.name: np.array(world @ pb.head, dtype=float) for pb in arm.pose.bones})
        depsgraph = bpy.context.evaluated_depsgraph_get()
        per_mesh = {}
        for obj in meshes:
            ev = obj.evaluated_get(depsgraph)
            me = ev.to_mesh()
            co = np.empty(len(me.vertices) * 3)
            me.vertices.foreach_get("co", co)
            mw = np.array(ev.matrix_world)
            per_mesh[obj.name] = co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3]
            ev.to_mesh_clear()
        verts.append(per_mesh)
    return heads, verts


def gltf_in_blender(bpy, path: Path, fps: float, reference) -> dict:
    """Imports the glTF with exact timing; checks its keys (and the reference joints); samples every frame."""
    doc = gltf_to_fbx.gltf_json(path)
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)
    imported = gltf_to_fbx.import_gltf(bpy, path, fps)
    arm = imported.armature
    errs = []
    indices = ((doc["animations"][0].get("extras") or {}).get("gaitcap") or {}).get("frame_indices")
    if indices:
        keyed = sorted({round(k.co.x, 4) for fc in gltf_to_fbx.action_fcurves(arm.animation_data.action)
                        for k in fc.keyframe_points})
        if keyed != [float(i) for i in indices]:
            errs.append(f"{path} (Blender glTF import): keys on frames {keyed[:8]}..., the file's frame_indices "
                        f"are {indices[:8]}...")
    frames = list(range(imported.first_frame, imported.last_frame + 1))
    heads, verts = sample(bpy, arm, imported.meshes, frames)
    comparisons = []
    if reference is not None:
        got = {i: heads[frames.index(i)] for i in reference.frames if i in frames}
        want = {i: p @ Y_UP_TO_Z_UP.T for i, p in reference.frames.items()}
        comparisons.append(compare_positions(label=f"{path} (Blender glTF import) vs reference joints",
                                             got=got, want=want, joints=reference.joints, tolerance=TOLERANCE_M))
    return {"frames": frames, "heads": heads, "verts": verts, "bones": [b.name for b in arm.data.bones],
            "parents": {b.name: b.parent.name if b.parent else None for b in arm.data.bones},
            "meshes": [m.name for m in imported.meshes], "errors": errs, "comparisons": comparisons}


def key_factor(label: str, keyed: list, first: int, last: int, rate: float, fps_int: int) -> tuple:
    """Where Blender's FBX importer put the keys: ``(factor, note)`` with keys at ``frame * factor``."""
    if len(keyed) != last - first + 1:
        raise CheckError(f"{label}: {len(keyed)} keyed frames, expected one on every frame {first}..{last} "
                         f"({last - first + 1})")
    factor = (keyed[-1] - keyed[0]) / (last - first) if last > first else 1.0
    for want, note in ((1.0, None),
                       (fps_int / rate, f"note: Blender's FBX importer keys at seconds x {fps_int} (it ignores "
                                        f"fps_base): keys land at frame x {fps_int / rate:.6f}; sampled there")):
        if abs(factor - want) < 1e-6 and abs(keyed[0] - first * want) < KEY_TOLERANCE:
            return want, note
    raise CheckError(f"{label}: keys at frames {keyed[0]:.4f}..{keyed[-1]:.4f}, expected {first}..{last}")


def fbx_in_blender(bpy, path: Path, ref: dict, fps: float, turn: np.ndarray) -> tuple:
    """Imports the FBX and compares bone heads and mesh vertices with the (turned) glTF at every frame."""
    label = f"{path} (Blender FBX import)"
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        result = bpy.ops.import_scene.fbx(filepath=str(path), anim_offset=0.0)
    if result != {"FINISHED"}:
        raise CheckError(f"{label}: import failed: {result}")
    scene = bpy.context.scene
    errs, notes = [], []
    want_rate = gltf_to_fbx.scene_rate(fps)
    if scene.render.fps != want_rate[0] or abs(scene.render.fps_base - want_rate[1]) > 1e-6:
        errs.append(f"{label}: scene rate {scene.render.fps} / {scene.render.fps_base:.7f}, expected "
                    f"{want_rate[0]} / {want_rate[1]:.7f} ({fps:.6g} fps; Blender stores fps_base as float32)")
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        raise CheckError(f"{label}: expected one armature, found {len(arms)}")
    arm = arms[0]
    bones = [b.name for b in arm.data.bones]
    if sorted(bones) != sorted(ref["bones"]):
        errs.append(f"{label}: bones {sorted(set(bones) ^ set(ref['bones']))} differ from the glTF's")
    if arm.animation_data is None or arm.animation_data.action is None:
        raise CheckError(f"{label}: the armature has no animation")
    keyed = sorted({k.co.x for fc in gltf_to_fbx.action_fcurves(arm.animation_data.action)
                    for k in fc.keyframe_points})
    first, last = ref["frames"][0], ref["frames"][-1]
    try:
        factor, note = key_factor(label, keyed, first, last, fps, scene.render.fps)
    except CheckError as e:
        return [], errs + [str(e)], notes
    if note:
        notes.append(note)
    meshes = gltf_to_fbx.skinned_meshes(bpy, arm)
    if sorted(m.name for m in meshes) != sorted(ref["meshes"]):
        errs.append(f"{label}: skinned meshes {[m.name for m in meshes]}, the glTF has {ref['meshes']}")
    meshes = [m for m in meshes if m.name in ref["meshes"]]
    heads, verts = sample(bpy, arm, meshes, [f * factor for f in ref["frames"]])
    got = {f: heads[k] for k, f in enumerate(ref["frames"])}
    want = {f: np.array([turn @ ref["heads"][k][b] for b in bones]) for k, f in enumerate(ref["frames"])}
    comparisons = [compare_positions(label=f"{label}: bone heads vs the glTF's, turned to face -Y", got=got,
                                     want=want, joints=bones, tolerance=TOLERANCE_M)]
    for name in (m.name for m in meshes):
        worst = 0.0
        for k, f in enumerate(ref["frames"]):
            a, b = verts[k][name], ref["verts"][k][name] @ turn.T
            if a.shape != b.shape:
                errs.append(f"{label}: mesh {name} has {len(a)} vertices, the glTF's {len(b)}")
                break
            worst = max(worst, float(np.linalg.norm(a - b, axis=1).max(initial=0.0)))
            if worst > TOLERANCE_M:
                errs.append(f"{label}: mesh {name} frame {f}: a vertex {worst * 1e3:.3f} mm from the glTF's")
                break
        print(f"{label}: mesh {name}: every vertex at every frame within {worst * 1e3:.4f} mm of the glTF's",
              flush=True)
    return comparisons, errs, notes


# --- assimp -------------------------------------------------------------------------------------------------

def run_assimp(args: list, label: str) -> str:
    """Runs ``assimp ARGS``; returns its stdout."""
    exe = shutil.which("assimp")
    if exe is None:
        raise CheckError(f"{label}: `assimp` is not on PATH (Debian package assimp-utils; scripts/test installs it)")
    r = subprocess.run([exe, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise CheckError(f"{label}: `assimp {' '.join(args)}` failed ({r.returncode}): {r.stderr.strip()[-400:]}")
    return r.stdout


def assimp_info(path: Path) -> dict:
    """The counts ``assimp info`` prints (``Bones``, ``Meshes``, ``Animations``, ...)."""
    text = run_assimp(["info", str(path)], f"{path} (assimp info)")
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^([A-Za-z][A-Za-z .]*?):\s+(\d+)\s*$", text, re.M)}


def node_matrix(node) -> np.ndarray:
    """A dump node's 4x4 transform (row-major, column vectors)."""
    return np.array(node.find("Matrix4").text.split(), dtype=float).reshape(4, 4)


def trs(position, rotation_xyzw, scale) -> np.ndarray:
    """4x4 transform from a translation, a unit quaternion (x, y, z, w as assimp's dump writes it), a scale."""
    x, y, z, w = rotation_xyzw
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * np.asarray(scale)
    m[:3, 3] = position
    return m


def read_dump(path: Path, tmp: Path) -> tuple:
    """``assimp dump -x`` of the FBX: ``(root node element, animation element or None, mesh elements)``."""
    out = tmp / (path.stem + ".assimp.xml")
    run_assimp(["dump", str(path), str(out), "-x"], f"{path} (assimp dump)")
    try:
        scene = ET.parse(out).getroot().find("Scene")
    except ET.ParseError as e:
        raise CheckError(f"{path} (assimp dump): unreadable XML: {e}") from e
    animations = scene.findall("AnimationList/Animation")
    return scene.find("Node"), animations, scene.findall("MeshList/Mesh")


def node_keys(label: str, node_anim, count: int) -> list:
    """The local transforms of one animated node at ticks 0..count-1 (a key on every tick required)."""
    lists = []
    for tag in ("PositionKey", "RotationKey", "ScalingKey"):
        keys = [(float(k.get("time")), np.array(k.text.split(), dtype=float)) for k in node_anim.iter(tag)]
        times = np.array([t for t, _ in keys])
        if len(keys) != count or np.abs(times - np.arange(count)).max(initial=0.0) > KEY_TOLERANCE:
            raise CheckError(f"{label}: node {node_anim.get('node')}: {len(keys)} {tag}s, expected one on every "
                             f"tick 0..{count - 1}")
        lists.append([v for _, v in keys])
    return [trs(p, q, s) for p, q, s in zip(*lists)]


def assimp_world(root, animated: dict, count: int) -> dict:
    """Forward kinematics over assimp's nodes: tick -> node name -> world position (file units, axes)."""
    out = [dict() for _ in range(count)]

    def walk(node, parents):
        name = node.get("name")
        static = node_matrix(node)
        locals_ = animated.get(name) or [static] * count
        worlds = [p @ m for p, m in zip(parents, locals_)]
        for k in range(count):
            out[k][name] = worlds[k][:3, 3]
        for child in node.findall("NodeList/Node"):
            walk(child, worlds)

    walk(root, [np.eye(4)] * count)
    return out


def upright_facing_errors(label: str, first: dict, bones: list, parents: dict) -> list:
    """Upright (Y up), centimetres, on the floor and facing +Z, from the joints of the first frame."""
    errs = []
    p = np.array([first[b] for b in bones])
    low, high = p[:, 1].min(), p[:, 1].max()
    if high - low < MIN_HEIGHT_CM:
        errs.append(f"{label}: the joints span only {high - low:.1f} units along +Y in the first frame; a "
                    f"standing person in centimetres spans over {MIN_HEIGHT_CM:.0f} (lying down, or not in cm?)")
    if abs(low) > FLOOR_CM:
        errs.append(f"{label}: the lowest joint is at y = {low:.1f} cm in the first frame, not on the floor")
    limit = low + FOOT_FRACTION * (high - low)
    s = np.zeros(3)
    for b in bones:
        parent = parents.get(b)
        if parent in first and first[b][1] <= limit and first[parent][1] <= limit:
            s += first[b] - first[parent]
    if not (s[2] > 0 and s[2] > 2.0 * abs(s[0])):
        errs.append(f"{label}: the feet (ankle to toe) point along ({s[0]:.1f}, {s[2]:.1f}) in x, z, not +Z")
    print(f"{label}: first frame: joints from y = {low:.2f} to {high:.2f} cm, feet point along x {s[0]:+.1f}, "
          f"z {s[2]:+.1f} (facing +Z)", flush=True)
    return errs


def check_assimp(path: Path, gltf: Path, ref: dict, fps: float, turn: np.ndarray, tmp: Path) -> tuple:
    """assimp's reading of the FBX: counts, take, ticks, nodes, keys and joint positions (module docs)."""
    label = f"{path} (assimp)"
    info = assimp_info(path)
    errs = []
    print(f"{label}: assimp info: " + ", ".join(f"{k} {v}" for k, v in info.items()), flush=True)
    if info.get("Animations") != 1:
        errs.append(f"{label}: assimp info reports {info.get('Animations')} animations, expected 1")
    if info.get("Meshes") != len(ref["meshes"]):
        errs.append(f"{label}: assimp info reports {info.get('Meshes')} meshes, the glTF has {len(ref['meshes'])}")
    if not 1 <= info.get("Bones", 0) <= len(ref["bones"]):
        errs.append(f"{label}: assimp info reports {info.get('Bones')} bones, the glTF has {len(ref['bones'])}")
    root, animations, meshes = read_dump(path, tmp)
    if len(animations) != 1:
        raise CheckError(f"{label}: {len(animations)} animations in the dump, expected 1")
    anim = animations[0]
    ticks, duration = float(anim.get("tick_cnt")), float(anim.get("duration"))
    count = ref["frames"][-1] - ref["frames"][0] + 1
    if anim.get("name") != path.stem:
        errs.append(f"{label}: the take is named {anim.get('name')!r}, expected {path.stem!r}")
    if abs(ticks - fps) > gltf_to_fbx.RATE_TOLERANCE * fps:
        errs.append(f"{label}: {ticks:.6f} ticks per second, the capture has {fps:.6f} fps")
    if abs(duration - (count - 1)) > KEY_TOLERANCE:
        errs.append(f"{label}: duration {duration:g} ticks, expected {count - 1} (frames {ref['frames'][0]}.."
                    f"{ref['frames'][-1]})")
    names = {n.get("name") for n in root.iter("Node")}
    missing = sorted(set(ref["bones"]) - names)
    if missing:
        errs.append(f"{label}: joints missing from the node hierarchy: {missing[:10]}")
    arm_nodes = [n for n in root.findall("NodeList/Node") if n.get("name") == gltf_to_fbx.ARMATURE_NAME]
    if len(arm_nodes) != 1:
        errs.append(f"{label}: no single {gltf_to_fbx.ARMATURE_NAME} node under the root")
    mesh_nodes = sorted(n.get("name") for n in root.iter("Node") if n.find("MeshRefs") is not None)
    if mesh_nodes != sorted(ref["meshes"]):
        errs.append(f"{label}: mesh nodes {mesh_nodes}, the glTF's skinned meshes are {sorted(ref['meshes'])}")
    for k, mesh in enumerate(meshes):
        bones = [b.get("name") for b in mesh.iter("Bone")]
        if not bones or not set(bones) <= set(ref["bones"]):
            errs.append(f"{label}: mesh {k} is bound to {bones[:5]}..., not to the glTF's joints")
    try:
        animated = {na.get("node"): node_keys(label, na, count) for na in anim.iter("NodeAnim")}
    except CheckError as e:
        return [], errs + [str(e)]
    unanimated = sorted(set(ref["bones"]) - set(animated))
    if unanimated:
        errs.append(f"{label}: joints without keys: {unanimated[:10]}")
    world = assimp_world(root, animated, count)
    errs += joint_frame_errors(label, gltf_local_transforms(gltf, fps), animated, ref)
    to_file = Y_UP_TO_Z_UP.T @ turn * gltf_to_fbx.CM_PER_M
    got = {f: {b: world[k][b] / gltf_to_fbx.CM_PER_M for b in ref["bones"] if b in world[k]}
           for k, f in enumerate(ref["frames"])}
    want = {f: np.array([to_file @ ref["heads"][k][b] / gltf_to_fbx.CM_PER_M for b in ref["bones"]])
            for k, f in enumerate(ref["frames"])}
    comparison = compare_positions(label=f"{label}: joints by forward kinematics (Y up, cm) vs the glTF's",
                                   got=got, want=want, joints=ref["bones"], tolerance=TOLERANCE_M)
    errs += upright_facing_errors(label, world[0], ref["bones"], ref["parents"])
    print(f"{label}: take {anim.get('name')!r}, {ticks:.6f} ticks/s, duration {duration:g} ticks, "
          f"{len(animated)} animated nodes, mesh nodes {mesh_nodes} with "
          f"{[len(list(m.iter('Bone'))) for m in meshes]} bones", flush=True)
    return [comparison], errs


def gltf_local_transforms(path: Path, fps: float) -> dict:
    """Local rotations and translations of the glTF's nodes at its keyed frames, read from the file itself.

    Returns
    -------
    dict of str to dict of int to tuple
        Node name -> source frame index -> ``(quaternion x, y, z, w, translation)``; nodes without a channel
        keep their rest TRS at every keyed frame.
    """
    doc = gltf_to_fbx.gltf_json(path)
    data = Path(path).read_bytes()
    if data[:4] == b"glTF":
        json_len = int.from_bytes(data[12:16], "little")
        blob = data[28 + json_len:28 + json_len + int.from_bytes(data[20 + json_len:24 + json_len], "little")]
    else:
        blob = (Path(path).parent / doc["buffers"][0]["uri"]).read_bytes()
    widths = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}

    def accessor(i):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        n = widths[a["type"]]
        return np.frombuffer(blob, dtype="<f4", count=a["count"] * n, offset=start).reshape(a["count"], n)

    anim = doc["animations"][0]
    tracks = {}
    for ch in anim["channels"]:
        sampler = anim["samplers"][ch["sampler"]]
        times = accessor(sampler["input"])[:, 0]
        tracks[(ch["target"]["node"], ch["target"]["path"])] = (np.rint(times * fps).astype(int),
                                                                accessor(sampler["output"]))
    frames = sorted({int(f) for fr, _ in tracks.values() for f in fr})
    out = {}
    for i, node in enumerate(doc["nodes"]):
        rest = {"rotation": node.get("rotation", [0.0, 0.0, 0.0, 1.0]),
                "translation": node.get("translation", [0.0, 0.0, 0.0])}
        per = {}
        for f in frames:
            value = dict(rest)
            for key in value:
                fr, vals = tracks.get((i, key), (np.array([], dtype=int), None))
                hit = np.nonzero(fr == f)[0]
                if len(hit):
                    value[key] = vals[hit[0]]
            per[f] = (np.asarray(value["rotation"], dtype=float), np.asarray(value["translation"], dtype=float))
        out[node.get("name")] = per
    return out


def joint_frame_errors(label: str, gltf: dict, animated: dict, ref: dict) -> list:
    """Compares assimp's local rotations and translations of every joint below the root joint with the
    glTF's at every keyed frame: the FBX must keep the glTF's joint axes (translations x 100, in cm)."""
    errs, worst_deg, worst_mm = [], 0.0, 0.0
    first = ref["frames"][0]
    for bone, parent in ref["parents"].items():
        if parent is None or bone not in animated:
            continue
        for f, (q, t) in gltf[bone].items():
            m = animated[bone][f - first]
            r = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0)
            want = trs(t * gltf_to_fbx.CM_PER_M, q, (1.0, 1.0, 1.0))
            cos = (np.trace(want[:3, :3].T @ r) - 1.0) / 2.0
            deg = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
            mm = float(np.linalg.norm(m[:3, 3] - want[:3, 3])) * 10.0
            worst_deg, worst_mm = max(worst_deg, deg), max(worst_mm, mm)
            if deg > JOINT_AXES_DEG or mm > TOLERANCE_M * 1e3:
                errs.append(f"{label}: joint {bone} frame {f}: local rotation {deg:.4f} deg and translation "
                            f"{mm:.4f} mm from the glTF node's (the FBX must keep the joint axes)")
                break
    print(f"{label}: every joint's local frame at every keyed frame within {worst_deg:.5f} deg and "
          f"{worst_mm:.5f} mm of the glTF node's", flush=True)
    return errs


# --- main ---------------------------------------------------------------------------------------------------

def convert(gltf: Path, out: Path, fps) -> None:
    """Runs the converter as a command (as gaitcap will); it must exit 0."""
    cmd = [sys.executable, str(CONVERTER), str(gltf), str(out)] + (["--fps", repr(fps)] if fps else [])
    print(" ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(r.stdout)
    if r.returncode != 0 or not out.is_file():
        raise CheckError(f"{gltf}: the converter exited {r.returncode}: {r.stderr.strip()}")


def run(args) -> bool:
    """Runs every check; returns True when all passed."""
    fps = args.fps or gltf_to_fbx.gltf_fps(args.gltf)
    if fps is None:
        raise CheckError(f"{args.gltf}: no frame rate in the file; give --fps")
    turn = turn_to_front(args.input_forward)
    reference = load_reference(args.reference) if args.reference else None
    with tempfile.TemporaryDirectory(prefix="gaitcap_fbx_check_") as tmp:
        tmp = Path(tmp)
        fbx = args.fbx
        if fbx is None:
            fbx = (args.keep or tmp) / (args.gltf.stem + ".fbx")
            fbx.parent.mkdir(parents=True, exist_ok=True)
            fbx.unlink(missing_ok=True)
            convert(args.gltf, fbx, args.fps)
        with quiet():
            import bpy
        ref = gltf_in_blender(bpy, args.gltf, fps, reference)
        comparisons, errs, notes = fbx_in_blender(bpy, fbx, ref, fps, turn)
        more, assimp_errs = check_assimp(fbx, args.gltf, ref, fps, turn, tmp)
    for note in notes:
        print(note, flush=True)
    errs = ref["errors"] + errs + assimp_errs
    for e in errs:
        print(f"FAIL {e}", flush=True)
    ok = report(ref["comparisons"] + comparisons + more) and not errs
    print(f"fbx_check: {'PASS' if ok else 'FAIL'} {fbx} ({len(ref['frames'])} frames at {fps:.6g} fps, "
          f"{len(ref['bones'])} bones)", flush=True)
    return ok


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--gltf", type=Path, required=True, help="the gaitcap .glb/.gltf")
    p.add_argument("--input-forward", required=True, choices=sorted(gltf_to_fbx.FORWARD_AXES),
                   help="which way the glTF's walker faces (glTF axes)")
    p.add_argument("--fbx", type=Path, help="the FBX to check (default: convert the glTF now)")
    p.add_argument("--fps", type=float, help="the glTF's frame rate (default: from the file)")
    p.add_argument("--reference", type=Path, help="reference joints.json for the glTF")
    p.add_argument("--keep", type=Path, help="folder to keep the converted FBX in")
    args = p.parse_args(argv)
    try:
        return 0 if run(args) else 1
    except (CheckError, ConversionError) as e:
        print(f"FAIL {e}", flush=True)
        return 1


if __name__ == "__main__":
    sys.exit(main())
