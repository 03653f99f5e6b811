"""Type stubs of the extension module ``gaitcap._gaitcap`` (python/src/lib.rs); use the package ``gaitcap``.

Arrays cross as little-endian float64 bytes, row-major, in the shapes given below (n = captured frames).
"""

from typing import List, Optional, Tuple

__version__: str

class Capture:
    def frame_indices(self) -> List[int]: ...
    def angles(self) -> bytes:
        """(n, 2 legs: left, right, 3 joints: hip, knee, ankle), degrees."""
    def confidence(self) -> bytes:
        """(n, 2 legs)."""
    def joints_px(self) -> bytes:
        """(n, 2 legs, 5 points: hip, knee, ankle, heel, toe, 2: x, y), pixels."""
    def pelvis_px(self) -> bytes:
        """(n, 2: x, y), pixels."""
    def pelvis_rotation_deg(self) -> bytes:
        """(n,), degrees."""
    def events(self) -> List[Tuple[float, str, str]]:
        """(frame, leg, kind) in time order."""
    def cycles(self) -> Tuple[List[str], List[int], List[int], List[bytes]]:
        """leg, cycle, percent, and the bytes of hip_deg, knee_deg, ankle_deg, pelvis_rotation_deg."""
    @property
    def fps(self) -> float: ...
    @property
    def period_frames(self) -> float: ...
    @property
    def direction(self) -> int: ...
    @property
    def height_m(self) -> float: ...
    @property
    def height_px(self) -> float: ...
    @property
    def source(self) -> Tuple[int, int, int]:
        """(frames in the input, width, height)."""
    @property
    def warnings(self) -> List[str]: ...
    def to_json(self) -> str: ...
    def export(
        self,
        output: str,
        formats: List[str],
        name: str,
        force: bool,
        arms: str,
        in_place: bool,
        loop_cycle: bool,
        bvh_units: str,
    ) -> List[str]: ...

def capture(
    path: str,
    height_m: Optional[float] = None,
    fps: Optional[float] = None,
    config: Optional[str] = None,
) -> Capture: ...
def load(path: str) -> Capture: ...
