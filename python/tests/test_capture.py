"""gaitcap.capture: the command line's pipeline, its arrays and their conventions, measured on the bundled walk."""

from __future__ import annotations

import json
import threading
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

import gaitcap
from conftest import ROOT, SAMPLE


def test_version_is_the_crate_version() -> None:
    from importlib.metadata import version

    with open(ROOT / "Cargo.toml", "rb") as f:
        crate = tomllib.load(f)["package"]["version"]
    assert gaitcap.__version__ == crate
    assert version("gaitcap") == crate


def test_arrays_have_the_documented_shapes(walk: gaitcap.Capture) -> None:
    n = len(walk.frames)
    assert n > 50
    assert np.all(np.diff(walk.frames) > 0)
    assert walk.angles.shape == (n, 2, 3)
    assert walk.confidence.shape == (n, 2)
    assert walk.joints_px.shape == (n, 2, 5, 2)
    assert walk.pelvis_px.shape == (n, 2)
    assert walk.pelvis_rotation_deg.shape == (n,)
    assert np.isfinite(walk.angles).all() and np.isfinite(walk.joints_px).all()
    assert ((walk.confidence >= 0) & (walk.confidence <= 1)).all()
    assert walk.fps == 25.0
    assert walk.direction == 1
    assert (walk.source_frames, walk.width, walk.height) == (75, 480, 384)
    assert walk.height_m == pytest.approx(1.8186)
    assert 25 < walk.period_frames < 40
    np.testing.assert_allclose(walk.time_s, walk.frames / 25.0)
    assert "75 frames at 25 fps" in repr(walk)


def test_angles_follow_the_truth_in_the_documented_order(walk: gaitcap.Capture, truth: gaitcap.Capture) -> None:
    rows = np.searchsorted(truth.frames, walk.frames)
    assert (truth.frames[rows] == walk.frames).all()
    # Every joint of every leg within a few degrees RMS of the truth; a swapped leg or joint axis is tens off.
    err = walk.angles - truth.angles[rows]
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert rms.shape == (2, 3)
    assert (rms < 8.0).all(), rms
    np.testing.assert_array_equal(walk.angle("right", "ankle"), walk.angles[:, 1, 2])
    # Joints in pixels: the captured knee within a few pixels of the true knee, x and y not exchanged.
    k = gaitcap.POINTS.index("knee")
    dist = np.linalg.norm(walk.joints_px[:, :, k, :] - truth.joints_px[rows][:, :, k, :], axis=-1)
    assert np.median(dist) < 6.0, np.median(dist)


def test_events_are_heel_strikes_and_toe_offs_near_the_truth(walk: gaitcap.Capture, truth: gaitcap.Capture) -> None:
    ev = walk.events
    assert ev.dtype == gaitcap.EVENT_DTYPE
    assert np.all(np.diff(ev["frame"]) >= 0)
    assert set(ev["kind"]) == {"heel_strike", "toe_off"}
    assert set(ev["leg"]) == {"left", "right"}
    truth_strikes = json.loads((SAMPLE / "truth.json").read_text())["heel_strikes"]
    for leg in gaitcap.LEGS:
        found = ev["frame"][(ev["leg"] == leg) & (ev["kind"] == "heel_strike")]
        assert len(found) >= 1
        nearest = [min(abs(f - t) for t in truth_strikes[leg]) for f in found]
        assert max(nearest) <= 2.0, (leg, found, truth_strikes[leg])


def test_the_same_pipeline_as_the_command_line(walk: gaitcap.Capture, cli_capture: Path) -> None:
    out = cli_capture
    cli = json.loads((out / "capture.json").read_text())
    ours = json.loads(walk.to_json())
    assert ours["subject"] == cli["subject"]
    assert ours["per_frame"] == cli["per_frame"]
    # capture.json keeps the values to the last digit or so (the JSON reader may round the last bit).
    from_cli = gaitcap.load(out / "capture.json")
    np.testing.assert_allclose(from_cli.angles, walk.angles, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(from_cli.events[["leg", "kind"]], walk.events[["leg", "kind"]])
    np.testing.assert_allclose(from_cli.events["frame"], walk.events["frame"], rtol=0, atol=1e-9)


def test_load_reads_back_what_to_json_writes(walk: gaitcap.Capture, tmp_path: Path) -> None:
    path = tmp_path / "capture.json"
    path.write_text(walk.to_json())
    again = gaitcap.load(path)
    np.testing.assert_array_equal(again.frames, walk.frames)
    np.testing.assert_allclose(again.angles, walk.angles, rtol=0, atol=1e-9)
    np.testing.assert_allclose(again.joints_px, walk.joints_px, rtol=0, atol=1e-9)
    assert again.period_frames == walk.period_frames


def test_capture_releases_the_gil() -> None:
    done = threading.Event()
    result: list = []

    def work() -> None:
        result.append(gaitcap.capture(SAMPLE / "frames"))
        done.set()

    worker = threading.Thread(target=work)
    start = time.perf_counter()
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.005)
    worker.join()
    elapsed = time.perf_counter() - start
    assert len(result[0].frames) > 50
    # Holding the GIL, the capture would stop this loop for its whole run (a tick or two in all).
    assert elapsed > 0.2, "the capture was too quick to tell"
    assert ticks > elapsed / 0.005 * 0.2, (ticks, elapsed)


def test_a_settings_file_is_read_and_the_height_given_wins(tmp_path: Path) -> None:
    cfg = tmp_path / "settings.toml"
    cfg.write_text("height_m = 1.6\n")
    walk = gaitcap.capture(SAMPLE / "frames", height_m=1.9, config=cfg)
    assert walk.height_m == pytest.approx(1.9)
    # The file is read: its own height, out of range, is refused when none is given.
    cfg.write_text("height_m = 7.0\n")
    with pytest.raises(gaitcap.CaptureError, match="height_m"):
        gaitcap.capture(SAMPLE / "frames", config=cfg)
