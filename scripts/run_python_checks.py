#!/usr/bin/env python3
"""Runs the project's Python and Node checks (called by scripts/test, inside .venv) and prints a summary line.

Each check is a command; its exit status decides pass or fail. The last line reads
``python: N passed, N failed``.

The export checks open the golden export (``tests/golden/normative``, and a right-to-left case in
``tests/golden/reference/rtl``) in the tools users open them in and compare with the reference joint positions
written by ``tests/reference_joints.rs``:

- the Khronos glTF-Validator (``scripts/validate_gltf.js``),
- usd-core's UsdValidation and a UsdSkel read-back (``scripts/validate_usd.py``),
- Blender 5.0.1's BVH, glTF and USD importers (``scripts/blender_import_check.py``),
- three.js GLTFLoader + AnimationMixer in headless Chromium (``scripts/threejs_check.mjs``),
- the golden capture retargeted onto ``samples/rigs/`` by the ``gaitcap`` binary and imported into Blender
  (``scripts/blender_retarget_check.py``, through ``cargo run``, or ``$GAITCAP_BIN``),
- the Blender add-on ``blender/gaitcap_blender`` registered headless and run on captures made for it
  (``scripts/blender_addon_check.py``),
- Blender's FBX exporter through ``blender/gaitcap_blender/gltf_to_fbx.py``, checked by ``scripts/fbx_check.py``
  (Blender re-import and assimp, within 1 mm of the glTF at every frame) on the golden exports, and on the
  FBX the binary writes itself (``--format fbx``, ``retarget -o X.fbx``) of the same capture re-exported at
  29.97 fps from frame 3 and of it retargeted onto the UE5 sample rig; and the converter's errors on bad
  inputs (``scripts/fbx_converter_errors.py``),
- and each of them run on deliberately broken copies, where it must fail (``scripts/self_test_checks.py``).

The capture checks run ``gaitcap capture`` on ``samples/synth-plain`` once, into a temporary folder (the binary
is ``$GAITCAP_BIN``, else the newer of ``target/{debug,release}/gaitcap``, else ``cargo run --release``), then:

- ``report.html`` in headless Chromium with the network blocked (``scripts/check_report.mjs``): no external
  request, every image decodes, every SVG plot renders; its full-page screenshot must not be blank (Pillow),
- ``scripts/blender_check.py`` on the BVH, GLB and USD exports: Blender's reprojection of every joint on every
  frame within 1 px of the capture, with a stick-figure render over every 10th source frame,
- ``scripts/fbx_check.py`` on the FBX the binary wrote beside its GLB (``--format ...,fbx``),
- ``scripts/c3d_check.py``: its C3D export read back with ezc3d and compared with the capture.

Usage: ``run_python_checks.py [--only TEXT] [--list]``; ``--only`` runs the checks whose name contains TEXT.
The Node checks need ``node`` on PATH (or ``GAITCAP_NODE``) and ``scripts/node_modules`` (``npm ci --prefix
scripts``).
"""
import argparse
import atexit
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
NODE = os.environ.get("GAITCAP_NODE") or shutil.which("node") or "node"
GOLDEN = "tests/golden/normative"
#: Second case, a right-to-left walker with two frames left out (exports and joints.json, tests/reference_joints.rs).
RTL = "tests/golden/reference/rtl"
#: The bundled sample the capture checks run on.
SAMPLE = "samples/synth-plain"
#: Placeholder in a check's command for the folder the sample was captured into.
OUT = "{capture_out}"

#: The rendered sequences of the realistic set (tests/data/realistic; issue 16).
REALISTIC = sorted(str(p.parent.relative_to(ROOT)) for p in (ROOT / "tests" / "data" / "realistic").glob("*/truth.json"))

CHECKS = [
    ("synthetic truth of the bundled samples",
     [PY, "scripts/check_truth.py", "samples/synth-plain", "samples/synth-clutter"]),
    ("truth of the realistic set: angles recomputed from the joints, joints in view and on the masks, heel strikes",
     [PY, "scripts/check_truth.py", *REALISTIC]),
    ("glTF-Validator: walk.gltf and walk.glb have 0 errors and 0 warnings (normative and rtl)",
     [NODE, "scripts/validate_gltf.js", f"{GOLDEN}/walk.gltf", f"{GOLDEN}/walk.glb", f"{RTL}/walk.gltf",
      f"{RTL}/walk.glb"]),
    ("usd-core: UsdValidation, stage metadata and UsdSkel read-back of walk.usda (normative)",
     [PY, "scripts/validate_usd.py", f"{GOLDEN}/walk.usda"]),
    ("usd-core: UsdValidation, stage metadata and UsdSkel read-back of walk.usda (rtl)",
     [PY, "scripts/validate_usd.py", f"{RTL}/walk.usda", "--reference", f"{RTL}/joints.json"]),
    ("Blender 5.0.1: BVH, GLB, glTF and USD imports match the reference joints (normative)",
     [PY, "scripts/blender_import_check.py", "--dir", GOLDEN]),
    ("Blender 5.0.1: BVH, GLB, glTF and USD imports match the reference joints (rtl)",
     [PY, "scripts/blender_import_check.py", "--dir", RTL, "--reference", f"{RTL}/joints.json"]),
    ("Blender 5.0.1: retargeted BVH, glTF, GLB and USD on the sample rigs keep the rigs' bones, frames and mesh",
     [PY, "scripts/blender_retarget_check.py"]),
    ("three.js in headless Chromium: walk.glb bones match the reference joints (normative)",
     [NODE, "scripts/threejs_check.mjs", f"{GOLDEN}/walk.glb"]),
    ("three.js in headless Chromium: walk.glb bones match the reference joints (rtl)",
     [NODE, "scripts/threejs_check.mjs", f"{RTL}/walk.glb", "--reference", f"{RTL}/joints.json"]),
    ("export checks fail on deliberately broken exports",
     [PY, "scripts/self_test_checks.py"]),
    ("report.html of a capture of samples/synth-plain in headless Chromium: self-contained, images and plots render",
     "check_report"),
    ("usd-core: walk_contours.usda of a capture of samples/synth-plain validates and reprojects onto the contours",
     [PY, "scripts/validate_contours_usd.py", "--dir", OUT]),
] + [
    (f"Blender 5.0.1 re-render of walk.{ext} captured from samples/synth-plain: reprojection within 1 px",
     [PY, "scripts/blender_check.py", "--capture", f"{OUT}/capture.json", "--export", f"{OUT}/walk.{ext}",
      "--frames", SAMPLE, "-o", f"{OUT}/blender_check_{ext}", "--every", "10"])
    for ext in ("bvh", "glb", "usda")
] + [
    ("FBX written by gaitcap capture --format fbx on samples/synth-plain: Blender re-import and assimp within 1 mm "
     "of its walk.glb",
     [PY, "scripts/fbx_check.py", "--gltf", f"{OUT}/walk.glb", "--fbx", f"{OUT}/walk.fbx", "--input-forward", "+x"]),
    ("FBX of the golden walk.glb (normative): Blender re-import and assimp within 1 mm, glTF on the reference joints",
     [PY, "scripts/fbx_check.py", "--gltf", f"{GOLDEN}/walk.glb", "--input-forward", "+x",
      "--reference", "tests/golden/reference/joints.json"]),
    ("FBX of the golden walk.glb (rtl, frames left out): Blender re-import and assimp within 1 mm",
     [PY, "scripts/fbx_check.py", "--gltf", f"{RTL}/walk.glb", "--input-forward", "+x",
      "--reference", f"{RTL}/joints.json"]),
    ("FBX at 29.97 fps starting at frame 3 (golden capture re-exported): exact NTSC rate, every frame within 1 mm",
     "fbx_ntsc"),
    ("FBX of the golden capture retargeted onto samples/rigs/ue5_mannequin.glb: rig axes and mesh kept, within 1 mm",
     "fbx_retarget"),
    ("FBX converter: bad inputs and outputs give clear errors and gaitcap's exit codes, nothing written",
     [PY, "scripts/fbx_converter_errors.py"]),
    ("C3D export of the sample capture read back with ezc3d: labels, mm joints, Plug-in Gait angles, events, height",
     [PY, "scripts/c3d_check.py", "--capture", OUT]),
    ("Blender add-on: import_capture (rate, range, camera, background, joints within 1 px, contours, confidence), "
     "retarget_capture within 1 mm, the extension builds",
     [PY, "scripts/blender_addon_check.py", "--capture", OUT]),
]

_capture_out = None


def gaitcap_command():
    """The gaitcap command line: ``$GAITCAP_BIN``, the newest built binary, or ``cargo run --release``."""
    if os.environ.get("GAITCAP_BIN"):
        return [os.environ["GAITCAP_BIN"]]
    target = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
    built = [p for p in (target / "debug" / "gaitcap", target / "release" / "gaitcap") if p.is_file()]
    if built:
        return [str(max(built, key=lambda p: p.stat().st_mtime))]
    return ["cargo", "run", "-q", "--release", "--"]


def capture_out():
    """Captures the sample once into a temporary folder (removed at exit); returns it, or None on failure."""
    global _capture_out
    if _capture_out is None:
        tmp = Path(tempfile.mkdtemp(prefix="gaitcap_checks_"))
        atexit.register(shutil.rmtree, tmp, ignore_errors=True)
        cmd = gaitcap_command() + ["capture", SAMPLE, "-o", str(tmp / "capture"), "--quiet",
                                   "--format", "bvh,gltf,glb,usd,fbx"]
        print(f"(capturing {SAMPLE}: {' '.join(cmd)})", flush=True)
        ok = subprocess.run(cmd, cwd=ROOT).returncode == 0
        _capture_out = tmp / "capture" if ok else False
    return _capture_out or None


def check_report():
    """report.html in headless Chromium, then its screenshot must show a real page (not blank)."""
    out = capture_out()
    if out is None:
        print("cannot capture the sample", flush=True)
        return False
    shot = out / "report_screenshot.png"
    cmd = [NODE, "scripts/check_report.mjs", str(out / "report.html"), "--screenshot", str(shot),
           "--min-images", "1", "--min-svgs", "9"]
    print(" ".join(cmd), flush=True)
    if subprocess.run(cmd, cwd=ROOT).returncode != 0:
        return False
    from PIL import Image

    img = Image.open(shot).convert("RGB")
    small = img.resize((max(1, img.width // 4), max(1, img.height // 4)))
    pixels = list(small.getdata())
    colours = len(set(pixels))
    inked = sum(1 for p in pixels if min(p) < 200) / len(pixels)
    ok = img.height > 1500 and colours > 200 and inked > 0.03
    print(f"screenshot {img.width}x{img.height}: {colours} distinct colours, {100 * inked:.1f}% non-light pixels "
          f"-> {'ok' if ok else 'BLANK or broken page'}", flush=True)
    return ok


def run_gaitcap(args: list, label: str) -> bool:
    """Runs ``gaitcap ARGS``; prints the command and returns whether it succeeded."""
    cmd = gaitcap_command() + args
    print(" ".join(cmd), flush=True)
    ok = subprocess.run(cmd, cwd=ROOT).returncode == 0
    if not ok:
        print(f"cannot {label}", flush=True)
    return ok


def fbx_ntsc():
    """Re-exports the golden capture at 30000/1001 fps without its first 3 frames as GLB and FBX (the binary's
    own), then checks the FBX against the GLB."""
    import json

    tmp = Path(tempfile.mkdtemp(prefix="gaitcap_fbx_ntsc_"))
    atexit.register(shutil.rmtree, tmp, ignore_errors=True)
    capture = json.loads((ROOT / GOLDEN / "capture.json").read_text())
    capture["source"]["fps"] = 30000 / 1001
    capture["per_frame"] = capture["per_frame"][3:]
    (tmp / "capture.json").write_text(json.dumps(capture))
    if not run_gaitcap(["export", str(tmp / "capture.json"), "-o", str(tmp / "out"), "--format", "glb,fbx"],
                       "export the 29.97 fps capture"):
        return False
    cmd = [PY, "scripts/fbx_check.py", "--gltf", str(tmp / "out" / "walk.glb"), "--fbx", str(tmp / "out" / "walk.fbx"),
           "--input-forward", "+x", "--fps", str(30000 / 1001)]
    return subprocess.run(cmd, cwd=ROOT).returncode == 0


def fbx_retarget():
    """Retargets the golden capture from frame 21 (after the frame it leaves out: the FBX retarget fills gaps
    before the foot pass, the GLB keeps them, so only a gap-free capture gives both the same keys) onto the UE5
    sample rig (GLB with a skinned mesh) as GLB and as FBX (the binary's own), then checks the FBX against the
    GLB."""
    import json

    tmp = Path(tempfile.mkdtemp(prefix="gaitcap_fbx_retarget_"))
    atexit.register(shutil.rmtree, tmp, ignore_errors=True)
    capture = json.loads((ROOT / GOLDEN / "capture.json").read_text())
    capture["per_frame"] = [f for f in capture["per_frame"] if f["index"] > 20]
    (tmp / "capture.json").write_text(json.dumps(capture))
    out = tmp / "walk_ue5.glb"
    for o in (out, out.with_suffix(".fbx")):
        if not run_gaitcap(["retarget", str(tmp / "capture.json"), "--rig", "samples/rigs/ue5_mannequin.glb", "-o",
                            str(o)], "retarget onto the UE5 sample rig"):
            return False
    cmd = [PY, "scripts/fbx_check.py", "--gltf", str(out), "--fbx", str(out.with_suffix(".fbx")),
           "--input-forward", "+z"]
    return subprocess.run(cmd, cwd=ROOT).returncode == 0


CALLABLE = {"check_report": check_report, "fbx_ntsc": fbx_ntsc, "fbx_retarget": fbx_retarget}


def main(argv=None):
    """Runs the selected checks; returns 1 when one failed."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="", help="run only the checks whose name contains this text")
    parser.add_argument("--list", action="store_true", help="list the checks and exit")
    args = parser.parse_args(argv)
    selected = [(n, c) for n, c in CHECKS if args.only.lower() in n.lower()]
    if args.list:
        for name, cmd in selected:
            print(f"{name}: {cmd if isinstance(cmd, str) else ' '.join(str(c) for c in cmd)}")
        return 0
    uses_node = any(isinstance(cmd, str) or cmd[0] == NODE for _, cmd in selected)
    if uses_node and not (ROOT / "scripts" / "node_modules").is_dir():
        print("note: scripts/node_modules is missing; run `npm ci --prefix scripts` (scripts/test does)", flush=True)
    passed = failed = 0
    for name, cmd in selected:
        shown = cmd if isinstance(cmd, str) else " ".join(str(c) for c in cmd)
        print(f"--- {name}: {shown}", flush=True)
        start = time.monotonic()
        try:
            if isinstance(cmd, str):
                ok = CALLABLE[cmd]()
            elif any(OUT in str(c) for c in cmd):
                out = capture_out()
                ok = out is not None and subprocess.run(
                    [str(c).replace(OUT, str(out)) for c in cmd], cwd=ROOT).returncode == 0
            else:
                ok = subprocess.run(cmd, cwd=ROOT).returncode == 0
        except OSError as e:  # the interpreter itself is missing
            print(f"cannot run {shown}: {e}", flush=True)
            ok = False
        print(f"{'PASS' if ok else 'FAIL'} {name} ({time.monotonic() - start:.1f} s)", flush=True)
        passed += ok
        failed += not ok
    print(f"python: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
