"""gaitcap: markerless capture of walking people from side-on video (Wagg & Nixon 2004), in Python.

:func:`capture` runs the same pipeline as ``gaitcap capture`` on the command line (the Rust library's
``gaitcap::capture``, with the GIL released) and returns a :class:`Capture` whose per-frame values are numpy
arrays; :func:`load` reads a ``capture.json`` written by the command line. Conventions (the repository's
``docs/conventions.md``):

- rows are the captured frames, ascending; :attr:`Capture.frames` holds their source frame indices (frames in
  which the walker is not fully in view are absent, never filled in);
- legs are the walker's own, in the order :data:`LEGS` = ``("left", "right")``;
- joints of :attr:`Capture.angles` are :data:`JOINTS` = ``("hip", "knee", "ankle")``: hip = thigh angle from
  the downward vertical, flexion positive; knee = flexion, 0 straight; ankle = dorsiflexion, toes towards the
  shin positive, 0 with the ankle->toe line square to the shank; degrees;
- points of :attr:`Capture.joints_px` are :data:`POINTS` = ``("hip", "knee", "ankle", "heel", "toe")`` as
  ``(x, y)`` pixels, x right, y down, origin top-left.
"""

from __future__ import annotations

import os
from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _gaitcap
from ._errors import BadInputError, CaptureError, NoWalkerError, OutputError

__version__: str = _gaitcap.__version__

LEGS: Tuple[str, str] = ("left", "right")
JOINTS: Tuple[str, str, str] = ("hip", "knee", "ankle")
POINTS: Tuple[str, str, str, str, str] = ("hip", "knee", "ankle", "heel", "toe")
FORMATS: Tuple[str, str, str, str] = ("bvh", "gltf", "glb", "usd")
EVENT_DTYPE = np.dtype([("frame", "<f8"), ("leg", "<U5"), ("kind", "<U11")])
"""The fields of :attr:`Capture.events`: fractional source frame, ``"left"``/``"right"``,
``"heel_strike"``/``"toe_off"``."""

PathLike = Union[str, "os.PathLike[str]"]

__all__ = [
    "BadInputError",
    "Capture",
    "CaptureError",
    "EVENT_DTYPE",
    "FORMATS",
    "JOINTS",
    "LEGS",
    "NoWalkerError",
    "OutputError",
    "POINTS",
    "__version__",
    "capture",
    "load",
]


def _array(raw: bytes, *shape: int) -> np.ndarray:
    return np.frombuffer(raw, dtype="<f8").reshape(shape).copy()


class Capture:
    """A capture: what ``capture.json`` holds, as numpy arrays. Made by :func:`capture` or :func:`load`."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self.frames: np.ndarray = np.asarray(native.frame_indices(), dtype=np.int64)
        """Source frame index of each row, shape ``(frames,)``."""
        n = len(self.frames)
        self.angles: np.ndarray = _array(native.angles(), n, len(LEGS), len(JOINTS))
        """Sagittal angles in degrees, shape ``(frames, 2, 3)``: [row, leg (:data:`LEGS`), joint (:data:`JOINTS`)]."""
        self.confidence: np.ndarray = _array(native.confidence(), n, len(LEGS))
        """Confidence in [0, 1] per leg, shape ``(frames, 2)``: low where the leg is hidden or its edges weak."""
        self.joints_px: np.ndarray = _array(native.joints_px(), n, len(LEGS), len(POINTS), 2)
        """Joint positions in pixels, shape ``(frames, 2, 5, 2)``: [row, leg, point (:data:`POINTS`), x/y]."""
        self.pelvis_px: np.ndarray = _array(native.pelvis_px(), n, 2)
        """Pelvis centre (mid-hip) in pixels, shape ``(frames, 2)``."""
        self.pelvis_rotation_deg: np.ndarray = _array(native.pelvis_rotation_deg(), n)
        """Pelvic axial rotation, right hip forward positive, degrees, shape ``(frames,)``."""
        self.events: np.ndarray = np.array(native.events(), dtype=EVENT_DTYPE)
        """Heel strikes and toe-offs in time order, a structured array of :data:`EVENT_DTYPE`."""
        self.fps: float = native.fps
        """Frames per second."""
        self.period_frames: float = native.period_frames
        """One stride (heel strike to heel strike of the same foot), frames."""
        self.direction: int = native.direction
        """+1 walking towards +x (left to right on screen), -1 right to left."""
        self.height_m: float = native.height_m
        """The walker's standing height, metres (sets the pixel-to-metre scale)."""
        self.height_px: float = native.height_px
        """The walker's standing height, pixels."""
        self.source_frames, self.width, self.height = native.source
        self.warnings: List[str] = list(native.warnings)
        """What may be wrong with the capture, as sentences."""

    def __repr__(self) -> str:
        walk = "left to right" if self.direction > 0 else "right to left"
        return (
            f"<gaitcap.Capture: {len(self.frames)} of {self.source_frames} frames at {self.fps:g} fps, "
            f"{walk}, period {self.period_frames:.1f} frames, {len(self.events)} events>"
        )

    def angle(self, leg: str, joint: str) -> np.ndarray:
        """One leg's angle of one joint per row, degrees: ``angle("left", "knee")``."""
        return self.angles[:, LEGS.index(leg), JOINTS.index(joint)]

    @property
    def time_s(self) -> np.ndarray:
        """Time of each row, seconds (source frame index / fps)."""
        return self.frames / self.fps

    @property
    def cycles(self) -> Any:
        """Every complete gait cycle of each leg (heel strike to the next heel strike of the same foot),
        normalised to 0..100 % in 101 rows, as a pandas DataFrame: the table of ``cycles.csv``
        (``docs/capture-format.md``), unrounded, with its columns ``leg``, ``cycle`` (1 for a leg's first
        complete cycle), ``percent``, ``hip_deg``, ``knee_deg``, ``ankle_deg``, ``pelvis_rotation_deg`` (this
        leg's side forward positive). A cycle over frames that were not captured, or far from one gait period
        long, is left out. Needs pandas.
        """
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                "Capture.cycles is a pandas DataFrame and pandas is not installed; "
                "install it with `pip install pandas` (or `pip install gaitcap[pandas]`)"
            ) from e
        legs, cycle, percent, columns = self._native.cycles()
        hip, knee, ankle, pelvis = (np.frombuffer(c, dtype="<f8").copy() for c in columns)
        return pd.DataFrame(
            {
                "leg": pd.Series(legs, dtype="string"),
                "cycle": np.asarray(cycle, dtype=np.int64),
                "percent": np.asarray(percent, dtype=np.int64),
                "hip_deg": hip,
                "knee_deg": knee,
                "ankle_deg": ankle,
                "pelvis_rotation_deg": pelvis,
            }
        )

    def to_json(self) -> str:
        """The capture as ``capture.json`` text (``docs/capture-format.md``)."""
        return str(self._native.to_json())

    def export(
        self,
        path: PathLike,
        formats: Sequence[str] = FORMATS,
        *,
        name: str = "walk",
        force: bool = False,
        arms: str = "rest",
        in_place: bool = False,
        loop: bool = False,
        bvh_units: str = "cm",
    ) -> List[str]:
        """Writes the skeleton and its motion into the folder ``path`` (created if missing) with the same
        writers as ``gaitcap export``: ``NAME.bvh`` (+ ``NAME.csv`` of confidence and events), ``NAME.gltf``
        (+ ``.bin``), ``NAME.glb``, ``NAME.usda``, plus ``camera.json``, the root curve and the contour SVGs.
        Returns the paths written.

        ``formats``: any of :data:`FORMATS` (the default), ``"fbx"`` (needs Blender or a Python with ``bpy``)
        and ``"c3d"`` (``docs/capture-format.md``); ``force``: overwrite files of the same names; ``arms``: ``"rest"``
        or ``"swing"`` (a normative swing, marked as synthesised); ``in_place``: remove the root's horizontal
        motion; ``loop``: cut one clean cycle that loops; ``bvh_units``: ``"cm"`` or ``"m"``.

        Raises :class:`OutputError` when a file exists (without ``force``) or cannot be written.
        """
        if isinstance(formats, str):
            formats = [formats]
        written = self._native.export(
            os.fspath(path), list(formats), name, force, arms, in_place, loop, bvh_units
        )
        return [os.fspath(p) for p in written]


def capture(
    path: PathLike,
    height_m: Optional[float] = None,
    fps: Optional[float] = None,
    config: Optional[PathLike] = None,
) -> Capture:
    """Captures the walker in a frame folder (PNG/JPEG) or a video, as ``gaitcap capture`` does.

    ``height_m``: the walker's height in metres (sets the scale; default the settings file's, else 1.75);
    ``fps``: the frame rate (default the video's own, 25 for a frame folder); ``config``: a settings file
    (TOML, as ``gaitcap capture --config`` reads; ``gaitcap capture --print-config`` prints every key).

    Raises :class:`BadInputError` (input that cannot be read), :class:`NoWalkerError` (no walker that can be
    captured) or :class:`CaptureError` (settings out of range, anything else); each carries ``kind`` and
    ``exit_code``.
    """
    native = _gaitcap.capture(
        os.fspath(path),
        height_m=None if height_m is None else float(height_m),
        fps=None if fps is None else float(fps),
        config=None if config is None else os.fspath(config),
    )
    return Capture(native)


def load(path: PathLike) -> Capture:
    """Reads a ``capture.json`` written by ``gaitcap capture`` (or a ground-truth ``truth.json``).

    Raises :class:`BadInputError` when the file cannot be read or is not a gaitcap capture.
    """
    return Capture(_gaitcap.load(os.fspath(path)))
