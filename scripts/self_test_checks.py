#!/usr/bin/env python3
"""Shows that every export check can fail: runs each on deliberately broken copies of the golden exports.

Each case copies ``tests/golden/normative`` into a temporary folder, breaks one thing in one file (a joint moved
by 3 mm at one frame or in the rest pose, a missing accessor bound, a mesh under a joint, metersPerUnit or the
animation's scales removed, a wrong frame rate, a camera moved; for the FBX check, an FBX converted from a
broken glTF, turned the wrong way, at the wrong rate or in metres), runs the check on it, and expects exit
status 1 with messages that name the broken file, frame and joint. A check that passes a broken input fails this script.

Usage: ``self_test_checks.py [--only NAME]``; run inside the project's venv (bpy, usd-core) with node on PATH.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from gaitcap_reference import GOLDEN, ROOT

PY = sys.executable
SCRIPTS = ROOT / "scripts"
FBX_CONVERTER = ROOT / "blender" / "gaitcap_blender" / "gltf_to_fbx.py"
#: How far the broken copies move a joint, metres (beyond both the 0.1 mm and 1 mm tolerances).
SHIFT_M = 0.003
#: How far the broken copies move the source camera, metres (about 5 px at the fixture's 5.8 mm per pixel).
CAMERA_SHIFT_M = 0.03


# --- breaking files ------------------------------------------------------------------------------------------

def bvh_shift_root(path: Path, *, bvh_frame: int, dx_m: float) -> None:
    """Moves the root's Xposition of one BVH motion line (0-based frame) by ``dx_m`` (file in centimetres)."""
    lines = path.read_text().splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith("Frame Time:")) + 1
    values = lines[start + bvh_frame].split()
    values[0] = f"{float(values[0]) + dx_m * 100.0:.6f}"
    lines[start + bvh_frame] = " ".join(values) + "\n"
    path.write_text("".join(lines))


def bvh_set_frame_time(path: Path, *, seconds: float) -> None:
    """Rewrites the BVH ``Frame Time`` line."""
    text = re.sub(r"^Frame Time: .*$", f"Frame Time: {seconds:.10f}", path.read_text(), flags=re.M)
    path.write_text(text)


def gltf_json_edit(path: Path, edit) -> None:
    """Applies ``edit(json_dict)`` to a .gltf file, or to the JSON chunk of a .glb (rebuilt with padding)."""
    data = path.read_bytes()
    if path.suffix == ".gltf":
        doc = json.loads(data)
        edit(doc)
        path.write_text(json.dumps(doc, indent=1))
        return
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2, path
    json_len, json_type = struct.unpack_from("<I4s", data, 12)
    assert json_type == b"JSON"
    doc = json.loads(data[20:20 + json_len])
    rest = data[20 + json_len:]
    edit(doc)
    chunk = json.dumps(doc, separators=(",", ":")).encode()
    chunk += b" " * (-len(chunk) % 4)
    body = struct.pack("<I4s", len(chunk), b"JSON") + chunk + rest
    path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)


def node_named(doc: dict, name: str) -> dict:
    """The glTF node called ``name``."""
    return next(n for n in doc["nodes"] if n.get("name") == name)


def shift_node(name: str, dy_m: float):
    """An edit that moves node ``name``'s rest translation along Y."""
    def edit(doc):
        node = node_named(doc, name)
        t = node.get("translation", [0.0, 0.0, 0.0])
        node["translation"] = [t[0], t[1] + dy_m, t[2]]
    return edit


def drop_animation_input_bounds(doc: dict) -> None:
    """Removes min/max of the first animation sampler's input accessor (a validator error)."""
    acc = doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]
    acc.pop("min", None)
    acc.pop("max", None)


def mesh_under_joint(doc: dict) -> None:
    """Moves the skinned mesh node under the root joint (validator warnings only)."""
    mesh = next(i for i, n in enumerate(doc["nodes"]) if "skin" in n and "mesh" in n)
    for scene in doc["scenes"]:
        scene["nodes"] = [i for i in scene["nodes"] if i != mesh]
    doc["nodes"][0].setdefault("children", []).append(mesh)


def usd_shift_root(path: Path, *, time_code: int, dx_m: float) -> None:
    """Moves the root joint's translation at one time code of the SkelAnimation (text .usda)."""
    text = path.read_text()
    block = text.index("float3[] translations.timeSamples")
    pattern = re.compile(rf"^(\s+{time_code}: \[\()([-0-9.e]+)", re.M)
    m = pattern.search(text, block)
    assert m, f"no time sample {time_code} in {path}"
    text = text[:m.start(2)] + f"{float(m.group(2)) + dx_m:.7g}" + text[m.end(2):]
    path.write_text(text)


def usd_move_camera(path: Path, *, dx_m: float) -> None:
    """Moves the source camera's ``xformOp:translate`` along X (text .usda)."""
    text = path.read_text()
    block = text.index('def Camera "SourceCamera"')
    m = re.compile(r"(double3 xformOp:translate = \()([-0-9.e]+)").search(text, block)
    assert m, f"no camera translation in {path}"
    path.write_text(text[:m.start(2)] + f"{float(m.group(2)) + dx_m:.9g}" + text[m.end(2):])


def moved_camera(path: Path, dx_m: float) -> dict:
    """``camera.json`` with the camera moved along X."""
    camera = json.loads(path.read_text())
    camera["world_from_camera"]["position"][0] += dx_m
    return camera


def shift_camera(dx_m: float):
    """An edit that moves the glTF node holding the camera along X."""
    def edit(doc):
        node = next(n for n in doc["nodes"] if "camera" in n)
        t = node.get("translation", [0.0, 0.0, 0.0])
        node["translation"] = [t[0] + dx_m, t[1], t[2]]
    return edit


def usd_drop(path: Path, *, pattern: str) -> None:
    """Removes the lines (or the multi-line time-sampled block) of a .usda attribute matching ``pattern``."""
    out, skipping = [], False
    for line in path.read_text().splitlines(keepends=True):
        if skipping:
            skipping = line.strip() != "}"
            continue
        if re.search(pattern, line):
            skipping = line.rstrip().endswith("{")
            continue
        out.append(line)
    path.write_text("".join(out))


def convert_fbx(folder: Path, source: str, *options: str, metres: bool = False) -> None:
    """Converts ``folder/source`` into ``folder/walk.fbx`` with the FBX converter (options passed on); with
    ``metres``, as a converter that left the data in metres and wrote the unit into the file instead."""
    args = [str(folder / source), str(folder / "walk.fbx"), "--force", *options]
    if metres:
        code = ("import sys; sys.path.insert(0, sys.argv[1]); from gaitcap_blender import gltf_to_fbx as g; "
                "g.CM_PER_M = 1.0; g.SCENE_UNIT_M = 1.0; sys.exit(g.main(['x', *sys.argv[2:]]))")
        cmd = [PY, "-c", code, str(ROOT / "blender"), *args]
    else:
        cmd = [PY, str(FBX_CONVERTER), *args]
    subprocess.run(cmd, check=True, capture_output=True)


def copy_with(edit, source: str, target: str):
    """A break that writes ``target`` as a copy of ``source`` with ``edit`` applied (the original stays)."""
    def breaks(folder: Path) -> None:
        shutil.copy(folder / source, folder / target)
        gltf_json_edit(folder / target, edit)
    return breaks


# --- cases ---------------------------------------------------------------------------------------------------

@dataclass
class Case:
    """One broken input and what the check must say about it.

    Attributes
    ----------
    name : str
        Case name (``--only`` selects by substring).
    breaks : callable
        ``breaks(folder)`` damages the copy in ``folder``.
    command : callable
        ``command(folder)`` gives the check's argument list.
    expect : list of str
        Substrings (regular expressions) the check's output must contain.
    """

    name: str
    breaks: object
    command: object
    expect: list = field(default_factory=list)


def cases() -> list:
    """All self-test cases."""
    node = ["node"]
    blender = [PY, str(SCRIPTS / "blender_import_check.py")]
    usd = [PY, str(SCRIPTS / "validate_usd.py")]
    three = node + [str(SCRIPTS / "threejs_check.mjs")]
    gltfv = node + [str(SCRIPTS / "validate_gltf.js")]
    fbx = lambda d: [PY, str(SCRIPTS / "fbx_check.py"), "--gltf", str(d / "walk.glb"), "--fbx", str(d / "walk.fbx"),
                     "--input-forward", "+x"]
    mm = f"{SHIFT_M * 1e3:.3f} mm"
    return [
        Case("gltf-validator: animation input without min/max (.gltf)",
             lambda d: gltf_json_edit(d / "walk.gltf", drop_animation_input_bounds),
             lambda d: gltfv + [str(d / "walk.gltf")],
             [r"walk\.gltf:.*ERROR ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS"]),
        Case("gltf-validator: skinned mesh under a joint, warnings only (.glb)",
             lambda d: gltf_json_edit(d / "walk.glb", mesh_under_joint),
             lambda d: gltfv + [str(d / "walk.glb")],
             [r"walk\.glb:.* 0 errors, [1-9]\d* warnings", r"WARNING NODE_SKINNED_MESH_NON_ROOT"]),
        Case("usd: root translation moved 3 mm at time code 7",
             lambda d: usd_shift_root(d / "walk.usda", time_code=7, dx_m=SHIFT_M),
             lambda d: usd + [str(d / "walk.usda")],
             [rf"walk\.usda \(usd-core.*frame 7 joint pelvis: .*error {mm}", r"FAIL \(21 joint positions"]),
        Case("usd: metersPerUnit missing",
             lambda d: usd_drop(d / "walk.usda", pattern=r"^\s*metersPerUnit ="),
             lambda d: usd + [str(d / "walk.usda")],
             [r"MissingMetersPerUnitMetadata", r"metersPerUnit is 0\.01"]),
        Case("usd: SkelAnimation without scales (UsdSkel then ignores the animation)",
             lambda d: usd_drop(d / "walk.usda", pattern=r"half3\[\] scales"),
             lambda d: usd + [str(d / "walk.usda")],
             [r"frame 0 joint pelvis: got \[0\.0, 0\.9275, 0\.0\].*error 21\.\d+ mm", r"FAIL \(\d{3,} joint positions"]),
        Case("blender: every format broken (BVH frame 7 root +3 mm, glTF/GLB shin_l +3 mm, USD frame 7 root +3 mm)",
             lambda d: (bvh_shift_root(d / "walk.bvh", bvh_frame=7, dx_m=SHIFT_M),
                        gltf_json_edit(d / "walk.gltf", shift_node("shin_l", SHIFT_M)),
                        gltf_json_edit(d / "walk.glb", shift_node("shin_l", SHIFT_M)),
                        usd_shift_root(d / "walk.usda", time_code=7, dx_m=SHIFT_M)),
             lambda d: blender + ["--dir", str(d)],
             [rf"walk\.bvh \(Blender BVH import\): frame 7 joint pelvis: .*error {mm}",
              r"walk\.bvh \(Blender BVH import\): FAIL \(21 ",
              rf"walk\.glb \(Blender glTF import\): frame 0 joint shin_l: .*error {mm}",
              rf"walk\.gltf \(Blender glTF import\): frame 0 joint foot_l: .*error {mm}",
              r"walk\.gltf \(Blender glTF import\): FAIL \(177 ",
              rf"walk\.usda \(Blender USD import\): frame 7 joint pelvis: .*error {mm}",
              r"walk\.usda \(Blender USD import\): FAIL \(21 "]),
        Case("blender: BVH written at 24 fps (Frame Time 1/24), capture at 25",
             lambda d: bvh_set_frame_time(d / "walk.bvh", seconds=1 / 24),
             lambda d: blender + ["--dir", str(d), "--formats", "bvh"],
             [r"walk\.bvh \(Blender BVH import\): scene fps after import is 24\.0+, camera\.json says 25"]),
        Case("blender: glTF keys at the wrong times (camera.json says 24 fps, keys are at index / 25)",
             lambda d: (d / "camera.json").write_text(
                 json.dumps({**json.loads((d / "camera.json").read_text()), "fps": 24.0})),
             lambda d: blender + ["--dir", str(d), "--formats", "glb"],
             [r"walk\.glb \(Blender glTF import\): F-curve pose\.bones\[\"pelvis\"\]\.location\[0\]: 59 keys, "
              r"expected 59 on the captured frames; missing keys at frames \[1\.0,",
              r"walk\.glb \(Blender glTF import\): frame 1 joint pelvis: .*error 1\.4\d+ mm"]),
        Case("usd: source camera moved 3 cm along X (about 5 px)",
             lambda d: usd_move_camera(d / "walk.usda", dx_m=CAMERA_SHIFT_M),
             lambda d: usd + [str(d / "walk.usda")],
             [r"usd-core camera /Walker/SourceCamera: joints in pixels\): FAIL \(1239 ",
              r"frame 0 joint pelvis: got \[194\.857\d*, 252\.853\d*\], want \[200\.0, 252\.853\d*\], error 5\.143 px"]),
        Case("blender: source camera moved 3 cm along X in the GLB and the USD",
             lambda d: (gltf_json_edit(d / "walk.glb", shift_camera(CAMERA_SHIFT_M)),
                        usd_move_camera(d / "walk.usda", dx_m=CAMERA_SHIFT_M)),
             lambda d: blender + ["--dir", str(d), "--formats", "glb,usd"],
             [r"walk\.glb \(Blender glTF import\): camera source_camera \(joints in pixels\): FAIL \(1239 ",
              r"walk\.usda \(Blender USD import\): camera SourceCamera \(joints in pixels\): FAIL \(1239 ",
              r"walk\.glb \(Blender glTF import\): ok; 59 frames"]),
        Case("three.js: source camera moved 3 cm along X (.glb)",
             lambda d: gltf_json_edit(d / "walk.glb", shift_camera(CAMERA_SHIFT_M)),
             lambda d: three + [str(d / "walk.glb"), "--every", "5"],
             [r"walk\.glb: camera: frame 0 joint pelvis: projects to \[194\.857\d,252\.853\d\] px, want "
              r"\[200\.0000,252\.853\d\], error 5\.14\d+ px", r"max error 0\.000\d mm .*: max 5\.14\d+ px"]),
        Case("three.js: shin_l moved 3 mm in the rest pose (.glb)",
             lambda d: gltf_json_edit(d / "walk.glb", shift_node("shin_l", SHIFT_M)),
             lambda d: three + [str(d / "walk.glb"), "--every", "5"],
             [rf"walk\.glb: frame 0 \(t=0\.0000 s\) joint shin_l: .*error {mm}",
              r"FAIL \(\d+ problems\); 12 frames, 21 bones, max error 3\.000\d mm at frame \d+ joint (shin|foot|toe)_l",
              r"threejs_check: FAIL"]),
        Case("blender add-on: camera.json moved 3 cm along X (about 5 px)",
             lambda d: (d / "camera.json").write_text(json.dumps(moved_camera(d / "camera.json", CAMERA_SHIFT_M))),
             lambda d: [PY, str(SCRIPTS / "blender_addon_check.py"), "--folder", str(d)],
             [r"broken: joint \w+ \w* ?at frame \d+ is 5\.14\d px from the capture through the scene camera",
              r"blender_addon_check: FAIL"]),
        Case("fbx: the FBX of a glTF whose shin_l is 3 mm longer",
             lambda d: (copy_with(shift_node("shin_l", SHIFT_M), "walk.glb", "broken.glb")(d),
                        convert_fbx(d, "broken.glb")),
             fbx,
             [rf"walk\.fbx \(Blender FBX import\): bone heads .*: frame 0 joint shin_l: .*error {mm}",
              r"walk\.fbx \(Blender FBX import\): mesh stick_figure frame 0: a vertex 3\.000 mm",
              r"walk\.fbx \(assimp\): joints by forward kinematics .*: frame 0 joint shin_l: .*error (2\.999|3\.000) mm",
              r"walk\.fbx \(assimp\): joint shin_l frame 0: local rotation 0\.0+ deg and translation "
              r"(2\.999|3\.000)\d mm", r"fbx_check: FAIL"]),
        Case("fbx: the FBX turned to face -X (converter told the walker faces -z)",
             lambda d: convert_fbx(d, "walk.glb", "--forward=-z"),
             fbx,
             [r"walk\.fbx \(Blender FBX import\): bone heads vs the glTF's, turned to face -Y: FAIL",
              r"walk\.fbx \(assimp\): the feet \(ankle to toe\) point along \(-\d+\.\d, 0\.0\) in x, z, not \+Z"]),
        Case("fbx: the FBX written at 24 fps from a 25 fps glTF",
             lambda d: convert_fbx(d, "walk.glb", "--fps", "24"),
             fbx,
             [r"walk\.fbx \(Blender FBX import\): scene rate 24 / 1\.0+, expected 25 / 1\.0+",
              r"walk\.fbx \(Blender FBX import\): 58 keyed frames, expected one on every frame 0\.\.59",
              r"walk\.fbx \(assimp\): 24\.0+ ticks per second, the capture has 25\.0+ fps",
              r"walk\.fbx \(assimp\): duration 57 ticks, expected 59"]),
        Case("fbx: the FBX in metres with UnitScaleFactor 100 (what Unreal and assimp read 100x too small)",
             lambda d: convert_fbx(d, "walk.glb", metres=True),
             fbx,
             [r"walk\.fbx \(Blender FBX import\): bone heads vs the glTF's, turned to face -Y: ok",
              r"walk\.fbx \(assimp\): the joints span only 1\.\d+ units along \+Y",
              r"walk\.fbx \(assimp\): joints by forward kinematics .*: FAIL"]),
    ]


def run_case(case: Case) -> bool:
    """Runs one case in a fresh copy of the golden folder; ``True`` when the check failed as expected."""
    with tempfile.TemporaryDirectory(prefix="gaitcap-selftest-") as tmp:
        folder = Path(tmp) / "broken"
        shutil.copytree(GOLDEN, folder)
        case.breaks(folder)
        proc = subprocess.run(case.command(folder), cwd=ROOT, capture_output=True, text=True)
        output = proc.stdout + proc.stderr
    missing = [e for e in case.expect if not re.search(e, output)]
    ok = proc.returncode == 1 and not missing
    print(f"{'ok  ' if ok else 'FAIL'} {case.name}: exit {proc.returncode}"
          + ("" if ok else f" (expected 1); output lacks {missing}"), flush=True)
    if not ok:
        print("  " + "\n  ".join(output.strip().splitlines()[-30:]), flush=True)
    return ok


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="", help="run the cases whose name contains this text")
    args = parser.parse_args(argv)
    selected = [c for c in cases() if args.only in c.name]
    results = [run_case(c) for c in selected]
    print(f"self_test_checks: {sum(results)} of {len(results)} broken inputs caught")
    return 0 if selected and all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
