#!/usr/bin/env python3
"""MediaPipe BlazePose (full) on a sequence's frames, written as a gaitcap capture file, so that ``gaitcap eval``
scores it exactly as it scores gaitcap.

For each sequence folder (``frames/NNNNNN.jpg`` and ``meta.json`` for the frame rate) the script runs
``mediapipe.solutions.pose.Pose`` (mediapipe 0.10.14 from PyPI: its wheel ships
``pose_landmark_full.tflite``; ``model_complexity=1`` is BlazePose *full*) over the frames in order, as a
video (landmark smoothing on), and writes ``mediapipe.json`` in the folder: format ``gaitcap.capture``, one record
per frame where a person was found, with

- the joints of each leg from BlazePose's landmarks, left and right as BlazePose labels them (the person's own
  sides): hip 23/24, knee 25/26, ankle 27/28, heel 29/30, toe = foot index 31/32;
- the angles from those joints with the formulas of CONVENTIONS.md (as in ``scripts/check_truth.py``);
- ``confidence`` the smallest landmark visibility of the leg; ``pelvis_px`` the mid-hip; no contours;
- subject: the direction and velocity from a line fitted to the mid-hip's x, the gait period from the
  autocorrelation of the ankles' horizontal separation, the height in pixels from the nose-to-heel span.

MediaPipe needs a numpy the project's bpy venv cannot have, so it lives in its own venv: ``--setup`` makes one
in ``out/mediapipe-venv`` (pinned ``mediapipe==0.10.14``) and the script re-runs itself there when started from
another Python. CI does not run this; the results are committed beside each sequence.

Usage: ``mediapipe_peer.py [--setup] (--set DIR | SEQ [SEQ ...]) [--name mediapipe.json]``
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / "out" / "mediapipe-venv"
PIN = "mediapipe==0.10.14"
#: BlazePose landmark indices per leg: (hip, knee, ankle, heel, foot index).
LEGS = {"left": (23, 25, 27, 29, 31), "right": (24, 26, 28, 30, 32)}
NOSE = 0
JOINTS = ("hip", "knee", "ankle", "heel", "toe")
#: Gait period search range, seconds.
PERIOD_RANGE_S = (0.7, 1.8)


def ensure_venv(setup: bool) -> None:
    """Re-runs this script inside the MediaPipe venv (making it first with ``--setup``)."""
    try:
        import mediapipe  # noqa: F401

        return
    except ImportError:
        pass
    py = VENV / "bin" / "python"
    if not py.exists():
        if not setup:
            raise SystemExit(f"error: mediapipe is not importable here and {VENV} does not exist\n\n"
                             "hint: run with --setup once to create it")
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", PIN], check=True)
    os.execv(str(py), [str(py), __file__, *[a for a in sys.argv[1:] if a != "--setup"]])


def segment_angle(a, b, direction):
    return math.degrees(math.atan2(direction * (b[0] - a[0]), b[1] - a[1]))


def wrap(a):
    return (a + 180.0) % 360.0 - 180.0


def leg_angles(j, direction):
    thigh = segment_angle(j["hip"], j["knee"], direction)
    shank = segment_angle(j["knee"], j["ankle"], direction)
    elevation = math.degrees(math.atan2(-(j["toe"][1] - j["ankle"][1]), direction * (j["toe"][0] - j["ankle"][0])))
    return thigh, wrap(thigh - shank), wrap(elevation - shank)


def landmarks(seq: Path) -> tuple[list, int, int, int]:
    """BlazePose landmarks per frame (None where no person was found), and the frame size and count."""
    import mediapipe as mp
    import numpy as np
    from PIL import Image

    frames = sorted((seq / "frames").glob("*.jpg"))
    if not frames:
        raise SystemExit(f"{seq}: no frames/*.jpg")
    out = []
    with mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1, smooth_landmarks=True,
                                min_detection_confidence=0.5, min_tracking_confidence=0.5) as pose:
        for f in frames:
            img = np.asarray(Image.open(f).convert("RGB"))
            h, w = img.shape[:2]
            res = pose.process(img)
            if res.pose_landmarks is None:
                out.append(None)
                continue
            out.append([(lm.x * w, lm.y * h, lm.visibility) for lm in res.pose_landmarks.landmark])
    return out, w, h, len(frames)


def gait_period(per_frame: list, fps: float) -> float:
    """Frames per gait cycle from the autocorrelation of the ankles' horizontal separation."""
    import numpy as np

    idx = [r["index"] for r in per_frame]
    if len(idx) < 10:
        return 0.0
    sep = np.array([r["legs"]["left"]["joints_px"]["ankle"][0] - r["legs"]["right"]["joints_px"]["ankle"][0]
                    for r in per_frame])
    full = np.interp(np.arange(idx[0], idx[-1] + 1), idx, sep)
    full = full - full.mean()
    ac = np.correlate(full, full, mode="full")[len(full) - 1:]
    lo, hi = int(PERIOD_RANGE_S[0] * fps), min(len(ac) - 2, int(PERIOD_RANGE_S[1] * fps))
    if hi <= lo:
        return 0.0
    k = lo + int(np.argmax(ac[lo:hi + 1]))
    # Parabolic refinement of the peak.
    a, b, c = ac[k - 1], ac[k], ac[k + 1]
    den = a - 2 * b + c
    return float(k + (0.5 * (a - c) / den if den != 0 else 0.0))


def capture(seq: Path) -> dict:
    """The capture-format document of BlazePose on one sequence."""
    import numpy as np

    meta = json.loads((seq / "meta.json").read_text())
    fps = float(meta["fps"])
    lms, w, h, n = landmarks(seq)
    found = [(i, lm) for i, lm in enumerate(lms) if lm is not None]
    if len(found) >= 2:
        xs = np.array([(lm[23][0] + lm[24][0]) / 2 for _, lm in found])
        velocity = float(np.polyfit([i for i, _ in found], xs, 1)[0])
    else:
        velocity = 0.0
    direction = 1 if velocity >= 0 else -1
    per_frame, heights = [], []
    for i, lm in found:
        legs = {}
        for side, ids in LEGS.items():
            joints = {name: [round(lm[k][0], 3), round(lm[k][1], 3)] for name, k in zip(JOINTS, ids)}
            hip, knee, ankle = leg_angles(joints, direction)
            legs[side] = {"hip_deg": round(hip, 3), "knee_deg": round(knee, 3), "ankle_deg": round(ankle, 3),
                          "confidence": round(min(lm[k][2] for k in ids), 3), "joints_px": joints}
        pelvis = [round((lm[23][0] + lm[24][0]) / 2, 3), round((lm[23][1] + lm[24][1]) / 2, 3)]
        heights.append(max(lm[29][1], lm[30][1]) - lm[NOSE][1])
        per_frame.append({"index": i, "pelvis_px": pelvis, "pelvis_rotation_deg": 0.0, "legs": legs,
                          "contours": {"left_leg": {"front": [], "back": []}, "right_leg": {"front": [], "back": []},
                                       "body": []}})
    # The nose is about 0.936 - 0.06 of the stature above the heel bottom (Winter: eye height 0.936 H).
    height_px = float(np.median(heights) / 0.88) if heights else 0.0
    return {"format": "gaitcap.capture", "version": 1,
            "source": {"frames": n, "fps": fps, "width": w, "height": h},
            "subject": {"direction": direction, "height_px": round(height_px, 3), "height_m": 1.75,
                        "velocity_px_per_frame": round(velocity, 4),
                        "gait_period_frames": round(gait_period(per_frame, fps), 3)},
            "per_frame": per_frame,
            "extras": {"generator": f"scripts/mediapipe_peer.py: {PIN}, BlazePose full (model_complexity=1), "
                                    "video mode with landmark smoothing"}}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("seqs", nargs="*", type=Path)
    p.add_argument("--set", type=Path, help="every sequence folder in this folder")
    p.add_argument("--name", default="mediapipe.json", help="file written in each sequence folder")
    p.add_argument("--setup", action="store_true", help=f"create {VENV} with {PIN} if needed")
    a = p.parse_args()
    ensure_venv(a.setup)
    seqs = list(a.seqs)
    if a.set:
        seqs += sorted(d for d in a.set.iterdir() if (d / "meta.json").is_file())
    if not seqs:
        p.error("give sequence folders or --set DIR")
    for seq in seqs:
        t0 = time.time()
        doc = capture(seq)
        (seq / a.name).write_text(json.dumps(doc) + "\n")
        print(f"{seq.name}: {len(doc['per_frame'])} of {doc['source']['frames']} frames with a person, "
              f"{time.time() - t0:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
