#!/usr/bin/env python3
"""Retargets the golden capture onto every sample rig with the ``gaitcap`` binary, then imports each result into
Blender (bpy 5.0.1, headless) and checks what Blender makes of it.

Runs (``samples/rigs/`` -> output): Mixamo BVH -> BVH, Mixamo GLB -> GLB, Rigify glTF -> glTF, UE5 mannequin GLB
-> GLB, BVH and USD, SMPL GLB -> BVH, CMU BVH -> BVH and GLB. For each output, in a fresh empty scene with
Blender's own importers (``import_anim.bvh`` with the rig's unit as ``global_scale``, ``import_scene.gltf``,
``wm.usd_import``):

- exactly one armature, whose bones are exactly the rig's joints by name (USD: as UsdSkel identifiers);
- the action is keyed on the expected frames: the BVH on 1..N for the N contiguous frames from the capture's
  first to last frame, glTF and USD on exactly the captured source frames (the golden capture leaves frame 20
  out);
- a GLB made from a rig with a skinned mesh still has that mesh (same vertex count) bound to the armature
  by an Armature modifier;
- no head of a foot bone or of a bone below it (toes, toe ends, heel bones) goes more than 1 mm below the ground
  (Blender z = 0, or the rig's rest sole where it is lower) at any keyed frame (other bones may: UE's ``root`` sits on the floor and carries the pelvis bob);
- the same rig written as GLB, BVH and USD (UE5), and as BVH and GLB (CMU), puts every bone head at the same
  world position in Blender, within 1 mm (Y-up to Z-up done by each importer), at every captured frame; between
  a BVH and a glTF/USD only at frames more than 8 from a frame the capture left out (the BVH is retargeted with
  the filled frames, which the foot pass smooths over).

The binary is ``$GAITCAP_BIN``, else ``cargo run -q --`` (the dev build that ``cargo test`` has just made in
``scripts/test``, rebuilt by cargo if the sources changed). Usage: ``blender_retarget_check.py [--out DIR] [--keep]``; exits 1 when a check
fails, naming file, frame and bone.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from blender_import_check import CheckError, armature_and_action, fresh_scene, key_errors, quiet

ROOT = Path(__file__).resolve().parent.parent
CAPTURE = ROOT / "tests/golden/normative/capture.json"
RIGS = ROOT / "samples/rigs"
TOLERANCE_M = 1e-3
#: Source frames this close to a frame the capture left out are not compared between BVH and glTF/USD.
GAP_MARGIN = 8
#: Metres per unit of the BVH files written for each rig (the rig's own unit; cm for glTF rigs).
CMU_UNIT = 0.0254 / 0.45
#: The rigs' foot bones (the ground check covers them and every bone below them).
FEET = {
    "mixamo": ("mixamorig:LeftFoot", "mixamorig:RightFoot"),
    "rigify": ("foot.L", "foot.R"),
    "ue5": ("foot_l", "foot_r"),
    "smpl": ("L_Ankle", "R_Ankle"),
    "cmu": ("LeftFoot", "RightFoot"),
}
#: (rig file, output file, metres per BVH unit of the output, group for the cross-format comparison)
RUNS = [
    ("mixamo.bvh", "mixamo_from_bvh.bvh", 0.01, None),
    ("mixamo.glb", "mixamo.glb", None, None),
    ("rigify.gltf", "rigify.gltf", None, None),
    ("ue5_mannequin.glb", "ue5.glb", None, "ue5"),
    ("ue5_mannequin.glb", "ue5.bvh", 0.01, "ue5"),
    ("ue5_mannequin.glb", "ue5.usda", None, "ue5"),
    ("smpl.glb", "smpl.bvh", 0.01, None),
    ("cmu.bvh", "cmu.bvh", CMU_UNIT, "cmu"),
    ("cmu.bvh", "cmu.glb", None, "cmu"),
]


def gaitcap_command() -> list:
    """The command that runs gaitcap (see the module docs)."""
    if os.environ.get("GAITCAP_BIN"):
        return [os.environ["GAITCAP_BIN"]]
    return ["cargo", "run", "-q", "--bin", "gaitcap", "--"]


def gltf_json(path: Path) -> dict:
    """The JSON of a .gltf or .glb file."""
    data = path.read_bytes()
    if data[:4] == b"glTF":
        length, kind = struct.unpack_from("<II", data, 12)
        if kind != 0x4E4F534A:
            raise CheckError(f"{path}: first GLB chunk is not JSON")
        return json.loads(data[20:20 + length])
    return json.loads(data)


def rig_info(path: Path) -> tuple:
    """The rig's joint names and the vertex count of its skinned mesh (``None`` without one)."""
    if path.suffix.lower() == ".bvh":
        tokens = path.read_text().split()
        names = [tokens[i + 1] for i, t in enumerate(tokens) if t in ("ROOT", "JOINT")]
        return names, None
    doc = gltf_json(path)
    skin = doc["skins"][0]
    names = [doc["nodes"][j].get("name", f"joint_{j}") for j in skin["joints"]]
    vertices = None
    for node in doc["nodes"]:
        if "mesh" in node and node.get("skin") == 0:
            prims = doc["meshes"][node["mesh"]]["primitives"]
            vertices = sum(doc["accessors"][p["attributes"]["POSITION"]]["count"] for p in prims)
    return names, vertices


def usd_identifier(name: str) -> str:
    """A joint name as gaitcap's USD writer spells it (ASCII letters, digits and ``_``)."""
    s = "".join(c if (c.isascii() and c.isalnum()) or c == "_" else "_" for c in name)
    return "_" + s if not s or s[0].isdigit() else s


def heads(bpy, arm, frames) -> dict:
    """Blender frame -> bone name -> world head position."""
    out = {}
    scene = bpy.context.scene
    for frame in frames:
        scene.frame_set(frame)
        out[frame] = {pb.name: np.array(arm.matrix_world @ pb.head, dtype=float) for pb in arm.pose.bones}
    return out


def check_one(bpy, path: Path, rig: Path, bvh_unit, capture: dict) -> tuple:
    """Imports one output; returns (source frame -> bone -> head, notes, errors)."""
    names, vertices = rig_info(rig)
    captured = [f["index"] for f in capture["per_frame"]]
    fps = capture["source"]["fps"]
    first, last = captured[0], captured[-1]
    kind = path.suffix.lower()
    label = f"{path.name} (from {rig.name}, Blender {kind[1:]} import)"
    errs = []
    if kind == ".bvh":
        fresh_scene(bpy)
        with quiet():
            result = bpy.ops.import_anim.bvh(filepath=str(path), global_scale=bvh_unit, frame_start=1,
                                             update_scene_fps=True, rotate_mode="NATIVE",
                                             axis_forward="-Z", axis_up="Y")
        expected_keys = list(range(1, last - first + 2))
        to_source = {1 + s - first: s for s in captured}
    elif kind in (".glb", ".gltf"):
        fresh_scene(bpy, fps=fps)
        with quiet():
            result = bpy.ops.import_scene.gltf(filepath=str(path))
        expected_keys = captured
        to_source = {s: s for s in captured}
    else:
        fresh_scene(bpy)
        with quiet():
            result = bpy.ops.wm.usd_import(filepath=str(path))
        expected_keys = captured
        to_source = {s: s for s in captured}
        names = [usd_identifier(n) for n in names]
    if result != {"FINISHED"}:
        raise CheckError(f"{label}: import failed: {result}")
    arm, action, fcurves = armature_and_action(bpy, label)
    bones = sorted(b.name for b in arm.data.bones)
    if bones != sorted(names):
        missing = sorted(set(names) - set(bones))
        extra = sorted(set(bones) - set(names))
        errs.append(f"{label}: bones differ from the rig's joints: missing {missing[:8]}, unexpected {extra[:8]}")
    errs += key_errors(label, fcurves, expected_keys)
    notes = [f"{len(bones)} bones as in the rig", f"keys on {len(expected_keys)} frames"]
    if vertices is not None and kind in (".glb", ".gltf"):
        meshes = [o for o in bpy.data.objects if o.type == "MESH"]
        bound = [o for o in meshes
                 if any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers)]
        if not bound:
            errs.append(f"{label}: the rig's skinned mesh is gone (no mesh with an Armature modifier on {arm.name})")
        elif sum(len(o.data.vertices) for o in bound) != vertices:
            errs.append(f"{label}: the bound mesh has {sum(len(o.data.vertices) for o in bound)} vertices, "
                        f"the rig's has {vertices}")
        else:
            notes.append(f"the rig's mesh kept ({vertices} vertices, Armature modifier)")
    got = heads(bpy, arm, sorted(to_source))
    family = rig.stem.split("_")[0]
    feet = set()
    for name in FEET[family]:
        name = usd_identifier(name) if kind == ".usda" else name
        bone = arm.data.bones.get(name)
        if bone is None:
            errs.append(f"{label}: no foot bone {name}")
            continue
        feet |= {name} | {b.name for b in bone.children_recursive}
    # The ground: z = 0, or the rig's rest sole where it stands lower (the CMU rig's toes are at -1 cm).
    ground = min([0.0] + [float((arm.matrix_world @ arm.data.bones[b].head_local)[2]) for b in feet])
    low = min(((p[2] - ground, f, b) for f, per in got.items() for b, p in per.items() if b in feet),
              default=(0.0, None, None))
    if low[0] < -TOLERANCE_M:
        errs.append(f"{label}: bone {low[2]} is {-1000 * low[0]:.1f} mm below the ground at Blender frame {low[1]}")
    notes.append(f"lowest head of a foot bone {1000 * low[0]:+.1f} mm above the ground (z = {1000 * ground:+.1f} mm)")
    by_source = {to_source[f]: per for f, per in got.items()}
    return by_source, notes, errs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, help="folder for the retargeted files (default: a temporary one)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="gaitcap-retarget-"))
    out.mkdir(parents=True, exist_ok=True)
    ok = True
    try:
        cmd = gaitcap_command()
        for rig, name, _, _ in RUNS:
            run = cmd + ["retarget", str(CAPTURE), "--rig", str(RIGS / rig), "-o", str(out / name), "--force"]
            done = subprocess.run(run, cwd=ROOT, capture_output=True, text=True)
            if done.returncode != 0:
                print(f"FAIL {' '.join(run)}: exit {done.returncode}\n{done.stdout}{done.stderr}", flush=True)
                return 1
        with quiet():
            import bpy
        print(f"Blender {bpy.app.version_string} (bpy module, background {bpy.app.background})", flush=True)
        capture = json.loads(CAPTURE.read_text())
        groups = {}
        for rig, name, unit, group in RUNS:
            try:
                positions, notes, errs = check_one(bpy, out / name, RIGS / rig, unit, capture)
            except CheckError as e:
                print(f"FAIL {e}", flush=True)
                ok = False
                continue
            except RuntimeError as e:
                print(f"FAIL {name}: Blender could not import it: {e}", flush=True)
                ok = False
                continue
            print(f"[{name} from {rig}] {'; '.join(notes)}", flush=True)
            for m in errs:
                print(f"FAIL {m}", flush=True)
            ok &= not errs
            if group:
                groups.setdefault(group, []).append((name, positions))
        for group, members in groups.items():
            (ref_name, ref), others = members[0], members[1:]
            captured = [f["index"] for f in capture["per_frame"]]
            gaps = sorted(set(range(captured[0], captured[-1] + 1)) - set(captured))
            for name, positions in others:
                worst = (0.0, None, None)
                # A BVH has the frames the capture left out, retargeted with them (the foot pass smooths over
                # +-6 frames), so BVH and glTF/USD agree only away from the gaps.
                mixed = name.endswith(".bvh") != ref_name.endswith(".bvh")
                frames = [f for f in ref if not (mixed and any(abs(f - g) <= GAP_MARGIN for g in gaps))]
                for frame in frames:
                    per = ref[frame]
                    for bone, p in per.items():
                        q = positions.get(frame, {}).get(bone)
                        if q is None:
                            print(f"FAIL {name}: no bone {bone} at source frame {frame}", flush=True)
                            ok = False
                            break
                        d = float(np.linalg.norm(p - q))
                        if d > worst[0]:
                            worst = (d, frame, bone)
                status = "ok" if worst[0] <= TOLERANCE_M else "FAIL"
                print(f"{status} {name} vs {ref_name}: largest bone-head difference {1000 * worst[0]:.3f} mm over "
                      f"{len(frames)} source frames"
                      f"{'' if worst[1] is None else f' (source frame {worst[1]}, {worst[2]})'}", flush=True)
                ok &= worst[0] <= TOLERANCE_M
    finally:
        if args.out is None and not args.keep:
            shutil.rmtree(out, ignore_errors=True)
    print(f"blender_retarget_check: {'PASS' if ok else 'FAIL'}", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
