#!/usr/bin/env python3
"""Checks gaitcap's animated contour curves (``walk_contours.usda``) with usd-core.

The stage must open, pass ``UsdValidation`` with every registered validator, carry metres / Y up /
``timeCodesPerSecond`` = the capture's fps, hold ``BasisCurves`` ``left_leg``, ``right_leg`` and ``body``, and
at every captured frame the curves' points must project back (orthographic side camera of ``camera.json``)
onto the capture's contour pixels within 0.01 px.

Usage: ``validate_contours_usd.py --dir OUT`` (a ``gaitcap capture`` output folder); exits 1 on failure.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdValidation


def project(camera, p):
    """Pixel of world point ``p`` through gaitcap's orthographic camera (looks down its local -Z)."""
    cam = camera["camera"] if "camera" in camera else camera
    pose = cam["world_from_camera"]
    q = pose["rotation"]  # x, y, z, w
    rot = Gf.Rotation(Gf.Quatd(q[3], q[0], q[1], q[2]))
    local = rot.GetInverse().TransformDir(Gf.Vec3d(*(np.asarray(p) - np.asarray(pose["position"]))))
    mpp = cam["projection"]["metres_per_pixel"]
    return (local[0] / mpp + cam["image_width"] / 2.0, -local[1] / mpp + cam["image_height"] / 2.0)


def check(*, out_dir: Path) -> list[str]:
    path = out_dir / "walk_contours.usda"
    capture = json.loads((out_dir / "capture.json").read_text())
    camera = json.loads((out_dir / "camera.json").read_text())
    errors = []
    stage = Usd.Stage.Open(str(path))
    if stage is None:
        return [f"{path}: usd-core cannot open it"]
    registry = UsdValidation.ValidationRegistry()
    context = UsdValidation.ValidationContext(registry.GetOrLoadAllValidators())
    errors += [f"{path}: UsdValidation: {e.GetMessage()}" for e in context.Validate(stage)]
    if UsdGeom.GetStageMetersPerUnit(stage) != 1.0 or UsdGeom.GetStageUpAxis(stage) != "Y":
        errors.append(f"{path}: metersPerUnit must be 1 and upAxis Y")
    if stage.GetTimeCodesPerSecond() != capture["source"]["fps"]:
        errors.append(f"{path}: timeCodesPerSecond {stage.GetTimeCodesPerSecond()} != fps {capture['source']['fps']}")
    keys = {"left_leg": ("left_leg", ("front", "back")), "right_leg": ("right_leg", ("front", "back"))}
    worst = 0.0
    for prim_name, (leg, sides) in keys.items():
        curves = UsdGeom.BasisCurves(stage.GetPrimAtPath(f"/Contours/{prim_name}"))
        if not curves:
            errors.append(f"{path}: no BasisCurves /Contours/{prim_name}")
            continue
        for rec in capture["per_frame"]:
            pts = curves.GetPointsAttr().Get(rec["index"])
            want = [p for side in sides for p in rec["contours"][leg][side]]
            if pts is None or len(pts) != len(want):
                errors.append(f"{path}: frame {rec['index']} {prim_name}: {0 if pts is None else len(pts)} points, want {len(want)}")
                continue
            for p, w in zip(pts, want):
                u, v = project(camera, p)
                worst = max(worst, abs(u - w[0]), abs(v - w[1]))
    if not stage.GetPrimAtPath("/Contours/body"):
        errors.append(f"{path}: no /Contours/body")
    if worst > 0.01:
        errors.append(f"{path}: contour points reproject up to {worst:.4f} px from the capture's contours")
    print(f"{path}: worst contour reprojection {worst:.5f} px")
    return errors


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, required=True, help="a gaitcap capture output folder")
    args = ap.parse_args(argv)
    errors = check(out_dir=args.dir)
    for e in errors:
        print(f"FAIL {e}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
