#!/usr/bin/env python3
"""Independent check of a synthetic walker's ground truth (``gaitcap synth`` output).

Recomputes every stored joint angle from the stored 2-D joints with the formulas of ``docs/conventions.md``
(written here again in numpy, independently of the Rust code), and checks that frames flagged visible have
every joint inside the image, that the masks (when present) cover the joints, and that heel strikes recur
at the gait period.

Usage: ``check_truth.py DIR [DIR ...]``; exits 1 on the first failed check, naming the file and frame.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def segment_angle(a, b, direction):
    """Angle of a->b from the downward vertical, positive when b is forward of a."""
    d = np.subtract(b, a)
    return math.degrees(math.atan2(direction * d[0], d[1]))


def wrap(a):
    return (a + 180.0) % 360.0 - 180.0


def leg_angles(j, direction):
    thigh = segment_angle(j["hip"], j["knee"], direction)
    shank = segment_angle(j["knee"], j["ankle"], direction)
    foot = np.subtract(j["toe"], j["ankle"])
    elevation = math.degrees(math.atan2(-foot[1], direction * foot[0]))
    return thigh, wrap(thigh - shank), wrap(elevation - shank)


def check(dir_path: Path) -> list[str]:
    errors = []
    truth_path = dir_path / "truth.json"
    truth = json.loads(truth_path.read_text())
    if truth.get("format") != "gaitcap.truth":
        return [f"{truth_path}: format is {truth.get('format')!r}, expected 'gaitcap.truth'"]
    src, subj = truth["source"], truth["subject"]
    direction = subj["direction"]
    w, h = src["width"], src["height"]
    masks = dir_path / "masks"
    frames = truth["per_frame"]
    if len(frames) != src["frames"]:
        errors.append(f"{truth_path}: {len(frames)} frame records for {src['frames']} frames")
    worst = 0.0
    for rec in frames:
        i = rec["index"]
        mask = None
        mask_file = masks / f"{i:06d}.png"
        if mask_file.exists():
            mask = np.asarray(Image.open(mask_file).convert("L")) > 127
        for side in ("left", "right"):
            leg = rec["legs"][side]
            got = leg_angles(leg["joints_px"], direction)
            want = (leg["hip_deg"], leg["knee_deg"], leg["ankle_deg"])
            worst = max(worst, max(abs(wrap(g - s)) for g, s in zip(got, want)))
            for name, (x, y) in leg["joints_px"].items():
                inside = 0 <= x < w and 0 <= y < h
                if rec["visible"] and not inside:
                    errors.append(f"{truth_path}: frame {i} is visible but {side} {name} is outside")
                if mask is not None and inside:
                    xi, yi = int(round(x)), int(round(y))
                    win = mask[max(0, yi - 2): yi + 3, max(0, xi - 2): xi + 3]
                    if not win.any():
                        errors.append(f"{mask_file}: {side} {name} at ({x:.1f}, {y:.1f}) not covered")
    # Stored joints may be rounded (the realistic set keeps 1e-4 px): agreement to 1e-3 deg is exact enough.
    if worst > 1e-3:
        errors.append(f"{truth_path}: stored angles differ from recomputed ones by up to {worst:.3g} deg")
    period = subj["gait_period_frames"]
    for side, strikes in truth["heel_strikes"].items():
        gaps = np.diff(strikes)
        if len(gaps) and np.max(np.abs(gaps - period)) > 0.25 * period:
            errors.append(f"{truth_path}: {side} heel strikes {strikes} do not recur every {period:.2f} frames")
    return errors


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    failed = 0
    for d in argv[1:]:
        errs = check(Path(d))
        for e in errs:
            print(f"FAIL {e}")
        failed += bool(errs)
        if not errs:
            print(f"ok   {d}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
