"""Capture.cycles, Capture.export and the errors: what a researcher gets besides the arrays."""

from __future__ import annotations

import builtins
import json
import os
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

import gaitcap
from conftest import SAMPLE


CYCLES_CSV_COLUMNS = ["leg", "cycle", "percent", "hip_deg", "knee_deg", "ankle_deg", "pelvis_rotation_deg"]


def test_cycles_are_101_rows_from_heel_strike_to_heel_strike(walk: gaitcap.Capture) -> None:
    df = walk.cycles
    assert list(df.columns) == CYCLES_CSV_COLUMNS
    assert set(df["leg"]) == {"left", "right"}
    for (leg, cycle), rows in df.groupby(["leg", "cycle"]):
        assert list(rows["percent"]) == list(range(101))
        strikes = np.sort(walk.events["frame"][(walk.events["leg"] == leg) & (walk.events["kind"] == "heel_strike")])
        j = gaitcap.LEGS.index(leg)
        # Pelvic rotation with this leg's side forward positive (cycles.csv): the right leg's is the capture's.
        pelvis = walk.pelvis_rotation_deg * (1.0 if leg == "right" else -1.0)
        curves = [walk.angles[:, j, 0], walk.angles[:, j, 1], walk.angles[:, j, 2], pelvis]
        cols = ["hip_deg", "knee_deg", "ankle_deg", "pelvis_rotation_deg"]

        def samples_between(start: float, end: float) -> bool:
            t = start + (end - start) * rows["percent"].to_numpy() / 100.0
            return all(np.allclose(rows[c], np.interp(t, walk.frames, v), rtol=0, atol=1e-9) for c, v in zip(cols, curves))

        # Each sample is the capture's angle, linearly interpolated, between two successive heel strikes.
        assert any(samples_between(a, b) for a, b in zip(strikes[:-1], strikes[1:])), (leg, cycle)
    assert sorted(df[df["leg"] == "left"]["cycle"].unique()) == list(range(1, df[df["leg"] == "left"]["cycle"].max() + 1))


def test_cycles_are_the_table_of_cycles_csv(walk: gaitcap.Capture, cli_capture: Path) -> None:
    out = cli_capture
    lines = (out / "cycles.csv").read_text().splitlines()
    assert lines[0].split(",") == CYCLES_CSV_COLUMNS
    rows = [line.split(",") for line in lines[1:]]
    df = walk.cycles
    assert len(rows) == len(df) > 0
    assert [r[0] for r in rows] == list(df["leg"])
    assert [int(r[1]) for r in rows] == list(df["cycle"])
    assert [int(r[2]) for r in rows] == list(df["percent"])
    # cycles.csv keeps 3 decimals.
    csv_values = np.array([[float(v) for v in r[3:]] for r in rows])
    np.testing.assert_allclose(csv_values, df[CYCLES_CSV_COLUMNS[3:]].to_numpy(), rtol=0, atol=5.1e-4)


def test_cycles_without_pandas_says_how_to_get_it(walk: gaitcap.Capture, monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_pandas(name: str, *args, **kwargs):  # type: ignore[no-untyped-def]
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("No module named 'pandas'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match="pip install pandas"):
        walk.cycles


def test_export_writes_every_format_through_the_command_lines_writers(walk: gaitcap.Capture, tmp_path: Path) -> None:
    out = tmp_path / "exports"
    written = walk.export(out, formats=["bvh", "gltf", "glb", "usd"])
    names = {os.path.basename(p) for p in written}
    assert {"walk.bvh", "walk.csv", "walk.gltf", "walk.bin", "walk.glb", "walk.usda", "camera.json"} <= names
    bvh = (out / "walk.bvh").read_text()
    assert bvh.startswith("HIERARCHY")
    frames = int(bvh.split("Frames:")[1].split()[0])
    assert frames == walk.frames[-1] - walk.frames[0] + 1
    gltf = json.loads((out / "walk.gltf").read_text())
    assert gltf["asset"]["version"] == "2.0"
    assert (out / "walk.usda").read_text().startswith("#usda 1.0")
    assert (out / "walk.glb").read_bytes()[:4] == b"glTF"


def test_export_options_reach_the_writers(walk: gaitcap.Capture, tmp_path: Path) -> None:
    written = walk.export(tmp_path, "bvh", name="cycle", loop=True, bvh_units="m")
    assert {os.path.basename(p) for p in written} >= {"cycle.bvh", "cycle.csv"}
    bvh = (tmp_path / "cycle.bvh").read_text()
    frames = int(bvh.split("Frames:")[1].split()[0])
    assert frames < len(walk.frames)  # one cycle of the loop, not the whole walk
    assert abs(frames - walk.period_frames) <= 2


def test_export_refuses_to_overwrite_without_force(walk: gaitcap.Capture, tmp_path: Path) -> None:
    walk.export(tmp_path, ["bvh"])
    with pytest.raises(gaitcap.OutputError) as e:
        walk.export(tmp_path, ["bvh"])
    assert e.value.kind == "output" and e.value.exit_code == 5
    assert "already exists" in str(e.value) and "force" in str(e.value)
    walk.export(tmp_path, ["bvh"], force=True)


def test_export_names_an_unknown_format(walk: gaitcap.Capture, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown format `obj`; use bvh, gltf, glb, usd, fbx or c3d"):
        walk.export(tmp_path, ["bvh", "obj"])
    with pytest.raises(ValueError, match="unknown arms"):
        walk.export(tmp_path, ["bvh"], arms="wave")
    assert not any(tmp_path.iterdir())


def test_a_missing_input_is_bad_input(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere"
    with pytest.raises(gaitcap.BadInputError) as e:
        gaitcap.capture(missing)
    assert isinstance(e.value, gaitcap.CaptureError)
    assert (e.value.kind, e.value.exit_code) == ("bad_input", 3)
    assert "nowhere" in str(e.value)


def test_a_capture_file_of_another_format_is_bad_input(tmp_path: Path) -> None:
    bad = tmp_path / "capture.json"
    bad.write_text(json.dumps({"format": "something.else", "version": 1}))
    with pytest.raises(gaitcap.BadInputError, match="capture.json"):
        gaitcap.load(bad)


def _png(path: Path, width: int, height: int, grey: int) -> None:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    raw = b"".join(b"\x00" + bytes([grey]) * width for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def test_frames_without_motion_have_no_walker(tmp_path: Path) -> None:
    for i in range(40):
        _png(tmp_path / f"{i:06}.png", 160, 120, 90)
    with pytest.raises(gaitcap.NoWalkerError) as e:
        gaitcap.capture(tmp_path)
    assert (e.value.kind, e.value.exit_code) == ("no_walker", 4)
    assert str(e.value)


def test_a_height_out_of_range_is_named(tmp_path: Path) -> None:
    with pytest.raises(gaitcap.CaptureError, match="height_m") as e:
        gaitcap.capture(SAMPLE / "frames", height_m=12.0)
    assert (e.value.kind, e.value.exit_code) == ("other", 1)


def test_a_settings_file_with_an_unknown_key_is_named(tmp_path: Path) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("walker_speed = 3\n")
    with pytest.raises(gaitcap.CaptureError, match="bad.toml") as e:
        gaitcap.capture(SAMPLE / "frames", config=cfg)
    assert "walker_speed" in str(e.value)
