"""Shared fixtures: the bundled synthetic walk, captured once per test session."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Optional

import pytest

import gaitcap

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "samples" / "synth-plain"


def gaitcap_binary() -> Optional[Path]:
    """The command-line gaitcap to compare with: ``GAITCAP_BIN``, else the workspace's release or debug build."""
    given = os.environ.get("GAITCAP_BIN")
    if given:
        return Path(given)
    for profile in ("release", "debug"):
        built = ROOT / "target" / profile / "gaitcap"
        if built.is_file():
            return built
    found = shutil.which("gaitcap")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def walk() -> gaitcap.Capture:
    return gaitcap.capture(SAMPLE / "frames", height_m=1.8186)


@pytest.fixture(scope="session")
def truth() -> gaitcap.Capture:
    return gaitcap.load(SAMPLE / "truth.json")


@pytest.fixture(scope="session")
def cli_capture(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder `gaitcap capture` writes for the bundled walk (capture.json and the tables, no exports), made
    once per session with the same height as :func:`walk`; skips when there is no binary."""
    exe = gaitcap_binary()
    if exe is None:
        pytest.skip("no gaitcap binary (set GAITCAP_BIN or build target/release/gaitcap)")
    out = tmp_path_factory.mktemp("cli") / "capture"
    subprocess.run(
        [str(exe), "capture", str(SAMPLE / "frames"), "-o", str(out), "--height-m", "1.8186", "--format", "none"],
        check=True,
        capture_output=True,
    )
    return out
