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
- and each of them run on deliberately broken copies, where it must fail (``scripts/self_test_checks.py``).

Usage: ``run_python_checks.py [--only TEXT] [--list]``; ``--only`` runs the checks whose name contains TEXT.
The Node checks need ``node`` on PATH (or ``GAITCAP_NODE``) and ``scripts/node_modules`` (``npm ci --prefix
scripts``).
"""
import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
NODE = os.environ.get("GAITCAP_NODE") or shutil.which("node") or "node"
GOLDEN = "tests/golden/normative"
#: Second case, a right-to-left walker with two frames left out (exports and joints.json, tests/reference_joints.rs).
RTL = "tests/golden/reference/rtl"

CHECKS = [
    ("synthetic truth of the bundled samples",
     [PY, "scripts/check_truth.py", "samples/synth-plain", "samples/synth-clutter"]),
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
]


def main(argv=None):
    """Runs the selected checks; returns 1 when one failed."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="", help="run only the checks whose name contains this text")
    parser.add_argument("--list", action="store_true", help="list the checks and exit")
    args = parser.parse_args(argv)
    selected = [(n, c) for n, c in CHECKS if args.only.lower() in n.lower()]
    if args.list:
        for name, cmd in selected:
            print(f"{name}: {' '.join(str(c) for c in cmd)}")
        return 0
    uses_node = any(cmd[0] == NODE for _, cmd in selected)
    if uses_node and not (ROOT / "scripts" / "node_modules").is_dir():
        print("note: scripts/node_modules is missing; run `npm ci --prefix scripts` (scripts/test does)", flush=True)
    passed = failed = 0
    for name, cmd in selected:
        print(f"--- {name}: {' '.join(str(c) for c in cmd)}", flush=True)
        start = time.monotonic()
        try:
            ok = subprocess.run(cmd, cwd=ROOT).returncode == 0
        except OSError as e:  # the interpreter itself is missing
            print(f"cannot run {cmd[0]}: {e}", flush=True)
            ok = False
        print(f"{'PASS' if ok else 'FAIL'} {name} ({time.monotonic() - start:.1f} s)", flush=True)
        passed += ok
        failed += not ok
    print(f"python: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
