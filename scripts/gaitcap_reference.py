"""Reference world joint positions of the golden export, and the comparison every export check shares.

The reference is ``tests/golden/reference/joints.json``, written by the Rust test ``tests/reference_joints.rs``
from ``Skeleton::world_positions`` (metres, Y up), so the checks compare what a tool reads from a file with
what gaitcap meant to write, never with a re-reading of the same file.

Used by ``validate_usd.py`` and ``blender_import_check.py`` (the node checks read the same JSON themselves).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden" / "normative"
REFERENCE = ROOT / "tests" / "golden" / "reference" / "joints.json"

#: Blender's importers turn Y-up data into Z-up by a +90 degree rotation about X: (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class Reference:
    """Reference joint positions.

    Attributes
    ----------
    fps : float
        Frames per second of the source video.
    joints : list of str
        Joint names, in skeleton order.
    frames : dict of int to numpy.ndarray
        Captured frames: source frame index -> (joints, 3) world positions in metres, Y up.
    bvh_frames : dict of int to numpy.ndarray
        The contiguous frames the BVH is written from (gaps filled by interpolation), same layout.
    filled : set of int
        Source frame indices that are in ``bvh_frames`` only (filled gaps).
    pixels : dict of int to numpy.ndarray
        Captured frames: source frame index -> (joints, 2) pixel positions of the joints through the rig's
        camera (x right, y down, origin at the top-left corner).
    """

    fps: float
    joints: list
    frames: dict
    bvh_frames: dict
    filled: set
    pixels: dict


def load_reference(path: Path = REFERENCE) -> Reference:
    """Reads the reference file.

    Parameters
    ----------
    path : pathlib.Path, optional
        The JSON written by ``tests/reference_joints.rs``.

    Returns
    -------
    Reference
        The parsed reference.
    """
    data = json.loads(Path(path).read_text())
    if data.get("format") != "gaitcap.reference_joints":
        raise ValueError(f"{path}: not a gaitcap.reference_joints file")

    def table(entries):
        return {int(e["index"]): np.asarray(e["world_m"], dtype=float) for e in entries}

    return Reference(
        fps=float(data["fps"]),
        joints=list(data["joints"]),
        frames=table(data["frames"]),
        bvh_frames=table(data["bvh_frames"]),
        filled={int(e["index"]) for e in data["bvh_frames"] if e["filled"]},
        pixels={int(e["index"]): np.asarray(e["pixel"], dtype=float) for e in data["frames"]},
    )


@dataclass
class Comparison:
    """Result of comparing joint positions read from a file with the reference.

    Attributes
    ----------
    label : str
        What was compared (file and tool).
    max_error : float
        Largest joint distance over every frame and joint, in the compared quantity's unit (metres for
        positions, pixels for projections).
    worst : tuple
        ``(source frame, joint name)`` where ``max_error`` occurs.
    failures : list of str
        One message per frame and joint beyond the tolerance, naming file, frame and joint.
    frames : int
        Number of frames compared.
    """

    label: str
    max_error: float
    worst: tuple
    failures: list
    frames: int
    unit: str = "mm"
    scale: float = 1e3

    @property
    def ok(self) -> bool:
        """``True`` when no joint of any frame is beyond the tolerance."""
        return not self.failures and self.frames > 0

    def summary(self) -> str:
        """One line: label, verdict, frames compared and the worst error in millimetres."""
        verdict = "ok" if self.ok else f"FAIL ({len(self.failures)} joint positions beyond tolerance)"
        return (f"{self.label}: {verdict}; {self.frames} frames, max error {self.max_error * self.scale:.4f} "
                f"{self.unit} "
                f"at frame {self.worst[0]} joint {self.worst[1]}")


def compare_positions(*, label: str, got: dict, want: dict, joints: list, tolerance: float,
                      unit: str = "mm", scale: float = 1e3) -> Comparison:
    """Compares joint positions frame by frame.

    Parameters
    ----------
    label : str
        Names the file and tool in messages.
    got : dict of int to dict of str to array_like
        Source frame index -> joint name -> position read from the file (metres, in the reference's axes).
    want : dict of int to numpy.ndarray
        Source frame index -> (joints, 3) reference positions.
    joints : list of str
        Joint names in the order of the rows of ``want``.
    tolerance : float
        Largest allowed distance, metres (or pixels, with ``unit="px", scale=1``).
    unit : str, optional
        Unit printed in messages.
    scale : float, optional
        Factor from the compared quantity to ``unit`` (1000 for metres shown in millimetres).

    Returns
    -------
    Comparison
        Worst error and one failure message per offending frame and joint; a frame or joint missing from
        ``got`` is a failure too.
    """
    failures = []
    max_err, worst = 0.0, (None, None)
    for index in sorted(want):
        if index not in got:
            failures.append(f"{label}: frame {index}: not read from the file")
            continue
        frame = got[index]
        for j, name in enumerate(joints):
            if name not in frame:
                failures.append(f"{label}: frame {index} joint {name}: missing in the file")
                continue
            p = np.asarray(frame[name], dtype=float)
            err = float(np.linalg.norm(p - want[index][j]))
            if not np.isfinite(err):
                err = float("inf")
            if err > max_err or worst[0] is None:
                max_err, worst = max(max_err, err), (index, name)
            if err > tolerance:
                failures.append(
                    f"{label}: frame {index} joint {name}: got {np.round(p, 6).tolist()}, "
                    f"want {np.round(want[index][j], 6).tolist()}, error {err * scale:.3f} {unit} "
                    f"> {tolerance * scale:g} {unit}")
    return Comparison(label=label, max_error=max_err, worst=worst, failures=failures,
                      frames=sum(1 for i in want if i in got), unit=unit, scale=scale)


def report(comparisons, *, max_messages: int = 20) -> bool:
    """Prints each comparison's summary and its first failure messages.

    Parameters
    ----------
    comparisons : iterable of Comparison
        Results to print.
    max_messages : int, optional
        Failure messages printed per comparison.

    Returns
    -------
    bool
        ``True`` when every comparison passed.
    """
    ok = True
    for c in comparisons:
        print(c.summary(), flush=True)
        for msg in c.failures[:max_messages]:
            print(f"  {msg}", flush=True)
        if len(c.failures) > max_messages:
            print(f"  ... and {len(c.failures) - max_messages} more", flush=True)
        ok &= c.ok
    return ok
