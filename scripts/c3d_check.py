#!/usr/bin/env python3
"""Reads a gaitcap C3D export back with ezc3d and checks it against the capture it was made from.

``c3d_check.py --capture CAPTURE_DIR``: exports ``CAPTURE_DIR/capture.json`` with ``gaitcap export --format c3d``
into a temporary folder (the binary is ``$GAITCAP_BIN``, else the newer of ``target/{debug,release}/gaitcap``),
opens ``walk.c3d`` with ezc3d (PyPI) and checks, as ``docs/capture-format.md`` ("walk.c3d") specifies:

- the frame rate, first frame (source index + 1) and frame count; units ``mm``;
- every point label (``PELC``, ``LHJC`` ... ``RTOE``, ``LHipAngles`` ... ``RPelvisAngles``) and ``POINT:ANGLES``;
- each joint in mm: X forward from the first frame's pelvis, Y 0, Z up from the lowest heel or toe, at
  ``1000 * height_m / height_px`` mm per pixel, within 0.01 mm of the capture's pixels;
- each angle (flexion in X; pelvic rotation in Z, own side forward) within 0.001 deg of the capture;
- the events: ``Foot Strike`` and ``Foot Off`` for ``Left`` and ``Right``, at times inside the trial;
- ``PROCESSING:HEIGHT`` the subject's height in mm.

Exit status 0 when every check passes.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def gaitcap() -> list[str]:
    if os.environ.get("GAITCAP_BIN"):
        return [os.environ["GAITCAP_BIN"]]
    built = [p for p in (ROOT / "target" / "debug" / "gaitcap", ROOT / "target" / "release" / "gaitcap") if p.is_file()]
    return [str(max(built, key=lambda p: p.stat().st_mtime))] if built else ["cargo", "run", "-q", "--release", "--"]


def expected(cap: dict) -> tuple[dict, int, int]:
    """The tracks the C3D must hold, label -> (frames x 3) array with NaN where a frame is missing."""
    frames = cap["per_frame"]
    first, last = frames[0]["index"], frames[-1]["index"]
    n = last - first + 1
    s = cap["subject"]
    mm = 1000.0 * s["height_m"] / s["height_px"]
    direction = float(s["direction"])
    x0 = frames[0]["pelvis_px"][0]
    floor = max(f["legs"][leg]["joints_px"][j][1] for f in frames for leg in ("left", "right") for j in ("heel", "toe"))
    tracks: dict[str, np.ndarray] = {}

    def put(label, k, xyz):
        tracks.setdefault(label, np.full((n, 3), np.nan))[k] = xyz

    for f in frames:
        k = f["index"] - first
        mmp = lambda p: [direction * (p[0] - x0) * mm, 0.0, (floor - p[1]) * mm]  # noqa: E731
        put("PELC", k, mmp(f["pelvis_px"]))
        for leg, p in (("left", "L"), ("right", "R")):
            rec = f["legs"][leg]
            for name, suffix in (("hip", "HJC"), ("knee", "KJC"), ("ankle", "AJC"), ("heel", "HEE"), ("toe", "TOE")):
                put(p + suffix, k, mmp(rec["joints_px"][name]))
            put(p + "HipAngles", k, [rec["hip_deg"], 0, 0])
            put(p + "KneeAngles", k, [rec["knee_deg"], 0, 0])
            put(p + "AnkleAngles", k, [rec["ankle_deg"], 0, 0])
            sign = -1.0 if leg == "left" else 1.0
            put(p + "PelvisAngles", k, [0, 0, sign * f["pelvis_rotation_deg"]])
    return tracks, first, n


def check(c3d_path: Path, cap: dict) -> list[str]:
    import ezc3d

    c = ezc3d.c3d(str(c3d_path))
    errors = []
    tracks, first, n = expected(cap)
    header = c["header"]["points"]
    par = c["parameters"]
    if abs(header["frame_rate"] - cap["source"]["fps"]) > 1e-3:
        errors.append(f"frame rate {header['frame_rate']} != {cap['source']['fps']}")
    if header["first_frame"] != first:  # ezc3d counts from 0: header frame i + 1 is source frame i
        errors.append(f"first frame {header['first_frame']} (ezc3d, 0-based) != source index {first}")
    labels = par["POINT"]["LABELS"]["value"]
    if par["POINT"]["UNITS"]["value"][0].strip() != "mm":
        errors.append(f"units {par['POINT']['UNITS']['value']}")
    missing = set(tracks) - set(labels)
    if missing:
        errors.append(f"labels missing: {sorted(missing)}")
    angles = set(par["POINT"]["ANGLES"]["value"])
    if angles != {k for k in tracks if k.endswith("Angles")}:
        errors.append(f"POINT:ANGLES {sorted(angles)}")
    data = c["data"]["points"]  # 4 x points x frames
    if data.shape[2] != n:
        errors.append(f"{data.shape[2]} frames, want {n}")
        return errors
    for label, want in tracks.items():
        if label not in labels:
            continue
        got = data[:3, labels.index(label), :].T
        ok = ~np.isnan(want[:, 0])
        tol = 1e-3 if label.endswith("Angles") else 1e-2
        worst = float(np.max(np.abs(got[ok] - want[ok]))) if ok.any() else 0.0
        # float32 storage: compare relative to the magnitude too.
        scale = max(1.0, float(np.max(np.abs(want[ok])))) if ok.any() else 1.0
        if worst > max(tol, scale * 2e-7):
            errors.append(f"{label}: off by {worst:.4f}")
        if (~ok).any() and not np.all(np.isnan(got[~ok]) | (got[~ok] == 0)):
            errors.append(f"{label}: a missing frame holds data")
    ev = par["EVENT"]
    used = int(ev["USED"]["value"][0])
    contexts = [s.strip() for s in ev["CONTEXTS"]["value"]] if used else []
    kinds = [s.strip() for s in ev["LABELS"]["value"]] if used else []
    times = np.asarray(ev["TIMES"]["value"]).reshape(2, -1) if used else np.zeros((2, 0))
    seconds = times[0] * 60 + times[1]
    for side in ("Left", "Right"):
        for kind in ("Foot Strike", "Foot Off"):
            if not any(cx == side and k == kind for cx, k in zip(contexts, kinds)):
                errors.append(f"no {side} {kind} event")
    fps = cap["source"]["fps"]
    lo, hi = first / fps, (first + n) / fps
    if used and not np.all((seconds >= lo - 1e-6) & (seconds <= hi)):
        errors.append(f"event times {seconds} outside the trial {lo:.3f}-{hi:.3f} s")
    height = float(par["PROCESSING"]["HEIGHT"]["value"][0])
    if abs(height - 1000 * cap["subject"]["height_m"]) > 0.01:
        errors.append(f"PROCESSING:HEIGHT {height} mm")
    print(f"{c3d_path}: {len(labels)} points, {n} frames at {header['frame_rate']} Hz, {used} events, "
          f"height {height:.0f} mm")
    return errors


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--capture", required=True, type=Path, help="a capture folder holding capture.json")
    args = ap.parse_args(argv)
    cap = json.loads((args.capture / "capture.json").read_text())
    with tempfile.TemporaryDirectory(prefix="gaitcap_c3d_") as tmp:
        out = Path(tmp) / "out"
        cmd = gaitcap() + ["export", str(args.capture / "capture.json"), "-o", str(out), "--format", "c3d"]
        print(" ".join(cmd), flush=True)
        if subprocess.run(cmd, cwd=ROOT).returncode != 0:
            print("cannot export the C3D")
            return 1
        errors = check(out / "walk.c3d", cap)
    for e in errors:
        print("FAIL:", e)
    print("ok" if not errors else f"{len(errors)} problems")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
