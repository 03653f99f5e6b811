#!/usr/bin/env python3
"""Runs the FBX converter (``blender/gaitcap_blender/gltf_to_fbx.py``) on bad inputs and outputs and checks that
each gives gaitcap's exit code, one ``error:`` line naming the file and the problem, and writes nothing (an
existing output stays byte-identical, no temporary file is left beside it).

Cases: a missing input, a text file named ``.glb``, a GLB cut short, a glTF without gaitcap's frame rate (the
message says to give ``--fps``), a glTF without an armature, an existing output without ``--force``, an output
in a missing folder, bad usage, and a Python without bpy (the message says how to get it). A good conversion
with ``--force`` over an existing output must replace it.

Usage: ``fbx_converter_errors.py`` (inside the project's venv, which has bpy); exits 1 when a case fails.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from self_test_checks import gltf_json_edit

ROOT = Path(__file__).resolve().parent.parent
CONVERTER = ROOT / "blender" / "gaitcap_blender" / "gltf_to_fbx.py"
GOLDEN_GLB = ROOT / "tests" / "golden" / "normative" / "walk.glb"
EXIT_USAGE, EXIT_INPUT, EXIT_OUTPUT = 2, 3, 5


def drop_fps(doc: dict) -> None:
    """Removes gaitcap's extras (with the frame rate) from the animation."""
    doc["animations"][0].pop("extras", None)


def drop_skin(doc: dict) -> None:
    """Removes the skin and the mesh: Blender then imports the joints as empties, with no armature."""
    doc.pop("skins", None)
    doc.pop("meshes", None)
    for node in doc["nodes"]:
        node.pop("skin", None)
        node.pop("mesh", None)


def run(args: list, env=None) -> subprocess.CompletedProcess:
    """Runs the converter with ``args``."""
    return subprocess.run([sys.executable, str(CONVERTER), *args], capture_output=True, text=True, env=env)


def without_bpy(folder: Path) -> dict:
    """An environment in which ``import bpy`` fails (a module of that name that raises ImportError)."""
    fake = folder / "no_bpy"
    fake.mkdir()
    (fake / "bpy.py").write_text('raise ImportError("no bpy here")\n')
    return {**os.environ, "PYTHONPATH": str(fake)}


def expect(name: str, proc, code: int, pattern: str, folder: Path, keep: dict) -> bool:
    """Checks one case: exit code, an ``error:`` line matching ``pattern``, and the folder as it was."""
    files = {p.name: p.read_bytes() for p in folder.iterdir()}
    problems = []
    if proc.returncode != code:
        problems.append(f"exit {proc.returncode}, expected {code}")
    if code and not re.search(pattern, proc.stderr):
        problems.append(f"stderr {proc.stderr.strip()!r} does not match {pattern!r}")
    if code and files != keep:
        problems.append(f"the folder changed: {sorted(set(files) ^ set(keep)) or 'a file was rewritten'}")
    ok = not problems
    print(f"{'ok  ' if ok else 'FAIL'} {name}: exit {proc.returncode}: "
          f"{(proc.stderr.strip() or proc.stdout.strip()).splitlines()[-1:] if (proc.stderr or proc.stdout) else ''}"
          + ("" if ok else "; " + "; ".join(problems)), flush=True)
    return ok


def main() -> int:
    """Runs every case; returns the exit status."""
    results = []
    with tempfile.TemporaryDirectory(prefix="gaitcap_fbx_errors_") as tmp:
        d = Path(tmp)
        (d / "notes.glb").write_text("these are my notes, not a glTF\n")
        (d / "cut.glb").write_bytes(GOLDEN_GLB.read_bytes()[:5000])
        for name, edit in (("nofps.glb", drop_fps), ("noskin.glb", drop_skin), ("walk.glb", None)):
            (d / name).write_bytes(GOLDEN_GLB.read_bytes())
            if edit:
                gltf_json_edit(d / name, edit)
        (d / "walk.fbx").write_bytes(b"an earlier result")
        keep = {p.name: p.read_bytes() for p in d.iterdir()}
        out = str(d / "out.fbx")
        cases = [
            ("missing input", [str(d / "missing.glb"), out], EXIT_INPUT, r"^error: .*missing\.glb: cannot read"),
            ("a text file named .glb", [str(d / "notes.glb"), out], EXIT_INPUT, r"^error: .*notes\.glb: not a glTF"),
            ("a GLB cut short", [str(d / "cut.glb"), out], EXIT_INPUT,
             r"^error: .*cut\.glb: not a glTF file: the GLB header says \d+ bytes, the file has 5000 \(cut short\?\)"),
            ("no frame rate in the glTF", [str(d / "nofps.glb"), out], EXIT_INPUT,
             r"^error: .*nofps\.glb: no frame rate .*give it with --fps"),
            ("no armature", [str(d / "noskin.glb"), out], EXIT_INPUT,
             r"^error: .*noskin\.glb: expected one armature \(a glTF skin\), found 0"),
            ("existing output without --force", [str(d / "walk.glb"), str(d / "walk.fbx")], EXIT_OUTPUT,
             r"^error: .*walk\.fbx: exists; use --force"),
            ("output in a missing folder", [str(d / "walk.glb"), str(d / "no" / "such" / "walk.fbx")], EXIT_OUTPUT,
             r"^error: cannot write .*walk\.fbx: .*no/such is not a folder"),
            ("bad usage (no output)", [str(d / "walk.glb")], EXIT_USAGE, r"error: the following arguments"),
        ]
        for name, args, code, pattern in cases:
            results.append(expect(name, run(args), code, pattern, d, keep))
        with tempfile.TemporaryDirectory() as other:
            proc = run([str(d / "walk.glb"), out], env=without_bpy(Path(other)))
        results.append(expect("a Python without bpy", proc, 1,
                              r"^error: this Python cannot import bpy; run it with a Python that has the bpy module "
                              r".*blender -b --python gltf_to_fbx\.py -- IN OUT", d, keep))
        good = run([str(d / "walk.glb"), str(d / "walk.fbx"), "--force"])
        replaced = (d / "walk.fbx").read_bytes()
        ok = good.returncode == 0 and replaced[:18] == b"Kaydara FBX Binary" and not list(d.glob(".*partial"))
        print(f"{'ok  ' if ok else 'FAIL'} --force over an existing output: exit {good.returncode}, "
              f"{len(replaced)} bytes, starts {replaced[:18]!r}", flush=True)
        results.append(ok)
    print(f"fbx_converter_errors: {sum(results)} of {len(results)} cases as expected")
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
