#!/usr/bin/env python3
"""Validates a gaitcap ``.usda`` export with usd-core (Pixar's own library) and reads its UsdSkel animation back.

Checks, each failure naming file, frame and joint:

1. ``pxr.UsdValidation`` with every registered validator reports nothing (usd-core 26.11 has no
   ``usdchecker`` binary; docs/formats.md section 3.3).
2. Stage metadata: ``metersPerUnit`` authored and 1, ``upAxis`` Y, ``timeCodesPerSecond`` and
   ``framesPerSecond`` equal to the capture's fps, ``startTimeCode``/``endTimeCode`` the first and last source
   frame, a default prim that is a SkelRoot.
3. UsdSkel read-back: the skeleton topology is valid, the animation is keyed at exactly the captured source
   frames (time code = source frame index), and ``SkeletonQuery.ComputeJointWorldTransforms`` at every
   keyed time code puts every joint at the reference world position (``tests/golden/reference/joints.json``)
   within 0.1 mm.
4. The skinned stick figure: at every keyed time code, ``ComputeSkinnedPoints`` moves each vertex rigidly with
   the joint it is bound to (``inverse(joint world) * point`` equals ``inverse(bind) * geomBind * rest point``)
   within 0.1 mm.
5. The source camera: usd-core's own camera model (``UsdGeom.Camera.GetCamera().frustum``, apertures in tenths
   of a scene unit) projects every joint at every keyed frame onto the reference pixel (the rig camera's
   projection) within 0.01 px, in an image of ``camera.json``'s size.

Usage: ``validate_usd.py [FILE.usda] [--reference joints.json]``; exit 1 on a failed check.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel, UsdValidation, Vt

from gaitcap_reference import GOLDEN, REFERENCE, compare_positions, load_reference, report

TOLERANCE_M = 1e-4
TOLERANCE_PX = 0.01


def matrix(m) -> np.ndarray:
    """A ``Gf.Matrix4d`` as a numpy array (USD row-vector convention: translation in the last row)."""
    return np.array(m, dtype=float).reshape(4, 4)


def validation_errors(stage: Usd.Stage) -> list:
    """Runs every registered ``UsdValidation`` validator.

    Parameters
    ----------
    stage : pxr.Usd.Stage
        The opened stage.

    Returns
    -------
    list of str
        One line per validation error (empty when the stage is clean).
    """
    registry = UsdValidation.ValidationRegistry()
    validators = registry.GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    print(f"UsdValidation: {len(validators)} validators, {len(errors)} issues")
    out = []
    for e in errors:
        sites = ", ".join(str(s.GetPrim().GetPath()) for s in e.GetSites() if s.IsPrim()) or "(stage)"
        out.append(f"{e.GetType()} {e.GetName()} at {sites}: {e.GetMessage()}")
    return out


def metadata_errors(stage: Usd.Stage, *, fps: float, first: int, last: int) -> list:
    """Checks the stage metadata against the capture's timing.

    Parameters
    ----------
    stage : pxr.Usd.Stage
        The opened stage.
    fps : float
        Frames per second of the source video.
    first, last : int
        First and last captured source frame.

    Returns
    -------
    list of str
        One line per wrong or missing field.
    """
    errs = []
    if not stage.HasAuthoredMetadata("metersPerUnit"):
        errs.append("metersPerUnit is not authored (readers then assume 0.01, centimetres)")
    checks = [
        ("metersPerUnit", UsdGeom.GetStageMetersPerUnit(stage), 1.0),
        ("timeCodesPerSecond", stage.GetTimeCodesPerSecond(), fps),
        ("framesPerSecond", stage.GetFramesPerSecond(), fps),
        ("startTimeCode", stage.GetStartTimeCode(), float(first)),
        ("endTimeCode", stage.GetEndTimeCode(), float(last)),
    ]
    for name, got, want in checks:
        if abs(got - want) > 1e-9:
            errs.append(f"{name} is {got}, expected {want}")
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y:
        errs.append(f"upAxis is {UsdGeom.GetStageUpAxis(stage)}, expected Y")
    prim = stage.GetDefaultPrim()
    if not prim or not prim.IsA(UsdSkel.Root):
        errs.append(f"the default prim {prim.GetPath() if prim else '(none)'} is not a SkelRoot")
    return errs


def check(path: Path, *, reference_path: Path = REFERENCE) -> bool:
    """Runs every check on one ``.usda`` file and prints the results.

    Parameters
    ----------
    path : pathlib.Path
        The export to check.
    reference_path : pathlib.Path, optional
        Reference joint positions.

    Returns
    -------
    bool
        ``True`` when every check passed.
    """
    ref = load_reference(reference_path)
    stage = Usd.Stage.Open(str(path))
    if stage is None:
        print(f"FAIL {path}: usd-core cannot open it")
        return False
    keyed = sorted(ref.frames)
    problems = [f"{path}: {m}" for m in validation_errors(stage)]
    problems += [f"{path}: stage metadata: {m}" for m in
                 metadata_errors(stage, fps=ref.fps, first=keyed[0], last=keyed[-1])]

    root = UsdSkel.Root(stage.GetDefaultPrim())
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    skels = [UsdSkel.Skeleton(p) for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]
    if len(skels) != 1:
        problems.append(f"{path}: expected one Skeleton, found {len(skels)}")
        print("\n".join(f"FAIL {m}" for m in problems))
        return False
    query = cache.GetSkelQuery(skels[0])
    ok_topology, why = query.GetTopology().Validate() if query else (False, "no skeleton query")
    if not ok_topology:
        problems.append(f"{path}: skeleton topology invalid: {why}")
    names = [str(j).rsplit("/", 1)[-1] for j in query.GetJointOrder()]
    anim = query.GetAnimQuery()
    if not anim:
        problems.append(f"{path}: the skeleton has no animation source")
        times = []
    else:
        times = [float(t) for t in anim.GetJointTransformTimeSamples()]
        if times != [float(i) for i in keyed]:
            missing = sorted(set(keyed) - set(times))
            extra = sorted(set(times) - set(float(i) for i in keyed))
            problems.append(f"{path}: SkelAnimation keyed at the wrong time codes: missing {missing}, extra {extra}")

    got = {}
    for index in keyed:
        world = query.ComputeJointWorldTransforms(UsdGeom.XformCache(Usd.TimeCode(index)))
        got[index] = {n: matrix(m)[3, :3] for n, m in zip(names, world)}
    comparison = compare_positions(label=f"{path} (usd-core UsdSkel joint world transforms)", got=got,
                                   want=ref.frames, joints=ref.joints, tolerance=TOLERANCE_M)
    problems += skinning_errors(path, cache, root, query, keyed)
    camera_check = camera_comparison(path, stage, got, ref)
    if isinstance(camera_check, str):
        problems.append(camera_check)
        camera_check = None

    ok = report([c for c in (comparison, camera_check) if c is not None]) and not problems
    for m in problems:
        print(f"FAIL {m}")
    return ok


def camera_comparison(path: Path, stage: Usd.Stage, joints_world: dict, ref):
    """Projects the joints read back from the file through the file's camera, as usd-core models it.

    Parameters
    ----------
    path : pathlib.Path
        The file; its folder holds ``camera.json`` (image size).
    stage : pxr.Usd.Stage
        The opened stage.
    joints_world : dict of int to dict of str to numpy.ndarray
        Source frame -> joint -> world position read back from the file.
    ref : gaitcap_reference.Reference
        Reference pixels.

    Returns
    -------
    gaitcap_reference.Comparison or str
        The pixel comparison, or a failure message when there is no single camera.
    """
    cameras = [UsdGeom.Camera(p) for p in stage.Traverse() if p.IsA(UsdGeom.Camera)]
    if len(cameras) != 1:
        return f"{path}: expected one camera (the source camera), found {len(cameras)}"
    info = json.loads((path.parent / "camera.json").read_text())
    width, height = info["image_width"], info["image_height"]
    got = {}
    for index, joints in joints_world.items():
        frustum = cameras[0].GetCamera(Usd.TimeCode(index)).frustum
        # The apertures give the window (metres = tenths of a unit x 0.1); NDC [-1, 1] spans the image.
        view_proj = frustum.ComputeViewMatrix() * frustum.ComputeProjectionMatrix()
        got[index] = {}
        for name, p in joints.items():
            ndc = view_proj.Transform(Gf.Vec3d(*p))
            got[index][name] = ((ndc[0] + 1.0) * 0.5 * width, (1.0 - ndc[1]) * 0.5 * height)
    return compare_positions(label=f"{path} (usd-core camera {cameras[0].GetPath()}: joints in pixels)", got=got,
                             want=ref.pixels, joints=ref.joints, tolerance=TOLERANCE_PX, unit="px", scale=1.0)


def skinning_errors(path: Path, cache, root, query, times) -> list:
    """Checks that each vertex of every skinned mesh moves rigidly with the joint it is bound to.

    Parameters
    ----------
    path : pathlib.Path
        The file (for messages).
    cache : pxr.UsdSkel.Cache
        A populated cache.
    root : pxr.UsdSkel.Root
        The SkelRoot.
    query : pxr.UsdSkel.SkeletonQuery
        The skeleton's query.
    times : list of int
        Time codes to check.

    Returns
    -------
    list of str
        Failure messages (empty when the meshes follow their joints).
    """
    errs = []
    bindings = cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate)
    targets = [t for b in bindings for t in b.GetSkinningTargets()]
    if not targets:
        return [f"{path}: no skinned mesh bound to the skeleton"]
    bind = np.array([matrix(m) for m in query.GetSkeleton().GetBindTransformsAttr().Get()])
    joint_order = [str(j).rsplit("/", 1)[-1] for j in query.GetJointOrder()]
    for target in targets:
        mesh = UsdGeom.Mesh(target.GetPrim())
        rest = np.array(mesh.GetPointsAttr().Get(), dtype=float)
        indices, weights = target.ComputeJointInfluences()
        k = target.GetNumInfluencesPerComponent()
        indices = np.array(indices).reshape(-1, k)
        weights = np.array(weights, dtype=float).reshape(-1, k)
        dominant = indices[np.arange(len(rest)), weights.argmax(axis=1)]
        rigid = weights.max(axis=1) > 0.999
        geom = matrix(target.GetGeomBindTransform())
        homog = np.c_[rest, np.ones(len(rest))] @ geom
        # Each rigid vertex in its joint's bind frame: row vectors, p_local = p_world * inverse(bind).
        local = np.einsum("ni,nij->nj", homog, np.linalg.inv(bind[dominant]))
        worst, where = 0.0, None
        for t in times:
            world = np.array([matrix(m) for m in query.ComputeJointWorldTransforms(UsdGeom.XformCache(t))])
            skinning = query.ComputeSkinningTransforms(Usd.TimeCode(t))
            pts = Vt.Vec3fArray([tuple(p) for p in rest.tolist()])
            if not target.ComputeSkinnedPoints(skinning, pts, Usd.TimeCode(t)):
                errs.append(f"{path}: frame {t}: ComputeSkinnedPoints failed for {target.GetPrim().GetPath()}")
                continue
            skinned = np.array(pts, dtype=float)
            expected = np.einsum("nj,njk->nk", local, world[dominant])[:, :3]
            d = np.linalg.norm(skinned - expected, axis=1)
            d[~rigid] = 0.0
            v = int(d.argmax())
            if d[v] > worst:
                worst, where = float(d[v]), (t, v, joint_order[dominant[v]])
        msg = (f"{path}: skinned mesh {target.GetPrim().GetPath()} ({len(rest)} vertices, {int(rigid.sum())} "
               f"bound to one joint): max deviation from its joint {worst * 1e3:.4f} mm")
        if where is not None:
            msg += f" at frame {where[0]} vertex {where[1]} (joint {where[2]})"
        print(msg)
        if worst > TOLERANCE_M:
            errs.append(msg + f" > {TOLERANCE_M * 1e3:g} mm")
    return errs


def main(argv=None) -> int:
    """Command line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", nargs="?", type=Path, default=GOLDEN / "walk.usda")
    parser.add_argument("--reference", type=Path, default=REFERENCE)
    args = parser.parse_args(argv)
    ok = check(args.file, reference_path=args.reference)
    print(f"validate_usd: {'PASS' if ok else 'FAIL'} {args.file}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
