"""One rendered sequence, from a spec to ``frames/``, ``masks/``, ``truth.json`` and ``meta.json``.

In: a spec (a dict: :data:`DEFAULTS` overridden by a row of ``sequences.toml`` or by command-line flags) and an
output folder. Out: the folder, written through a staging folder beside it and renamed into place when complete
(an interrupted render leaves any earlier result untouched).

Steps: a fresh empty Blender scene; the take(s) imported, cleaned, dressed (:mod:`body`), re-timed to the output
rate (:mod:`take`) and placed in scene space (walking along +X or -X at depth Y, floor at Z = 0); the camera
(:mod:`camera`) and the set (:mod:`scene`); the distractors keyed in output frames; the truth of every frame
computed from the posed armature (:mod:`truth`); then Cycles renders every frame (CPU, fixed seed and sample
count), and each frame gets sensor noise (seeded by the sequence seed and the frame) and is saved as JPEG.
"""
from __future__ import annotations

import copy
import json
import math
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

import bpy

from . import body as bd
from . import contact, palettes, scene, truth
from . import take as tk
from .camera import View

REPO = Path(__file__).resolve().parents[2]
#: Where the takes are looked up when a spec names one without a path.
MOCAP_DIR = REPO / "samples" / "mocap"

DEFAULTS = {
    "name": "sequence",
    "half": "tuning",
    "take": "cmu_35_01",
    "clothing": "jeans",
    "palette": "denim",
    "skin": "light",
    "hair": "brown",
    "sleeves": "long",
    "colours": {},
    "scene": "lab",
    "scene_options": {},
    "distractor": "none",
    "direction": "ltr",
    "width": 720,
    "height": 576,
    "fps": 25.0,
    "frames": 75,
    #: Take time (s) of output frame 0; "centre" puts the clip in the middle of the take.
    "start": "centre",
    #: The walker's depth behind the focus line (Y), and where the walker's root is at mid-clip (X).
    "depth": 0.0,
    "x_mid": 0.0,
    "camera": {"distance": 6.0, "height": 1.0, "lens": 35.0, "target_height": 0.9},
    "seed": 1,
    "samples": 4,
    "motion_blur": False,
    #: Standard deviation of the added sensor noise, in 8-bit levels.
    "noise": 1.6,
    "exposure": 0.0,
    "jpeg_quality": 90,
    "second": {},
    "cart": {},
    "board": {},
}


class SequenceError(Exception):
    """A spec or input that cannot be rendered, with a message naming the sequence and the problem."""


def resolve_take(name: str) -> Path:
    p = Path(name)
    if p.suffix.lower() == ".bvh":
        return p if p.is_absolute() else (Path.cwd() / p)
    return MOCAP_DIR / f"{name}.bvh"


def merged(spec: dict) -> dict:
    out = copy.deepcopy(DEFAULTS)
    for k, v in spec.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = {**out[k], **v}
        else:
            out[k] = v
    return out


def _fresh_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _outfit(spec: dict, seed: int) -> bd.Outfit:
    colours = palettes.outfit_colours(spec["palette"], spec["skin"], spec["hair"], spec.get("colours"))
    return bd.Outfit(clothing=spec["clothing"], sleeves=spec.get("sleeves", "long"), seed=seed, **colours)


def _clip_start(spec: dict, take: tk.Take) -> float:
    n, fps = spec["frames"], float(spec["fps"])
    span = (n - 1) / fps
    if span > take.duration_s + 1e-9:
        raise SequenceError(f"{spec['name']}: {n} frames at {fps:g} fps last {span:.2f} s but {take.path.name} "
                            f"walks for only {take.duration_s:.2f} s")
    start = spec["start"]
    if start == "centre":
        return (take.duration_s - span) / 2
    start = float(start)
    if start < 0 or start + span > take.duration_s + 1e-9:
        raise SequenceError(f"{spec['name']}: start {start:.2f} s puts the clip outside the take "
                            f"(0-{take.duration_s:.2f} s)")
    return start


def place(take: tk.Take, body: bd.Body, *, direction: int, depth: float, x_mid: float, mid_frame: float) -> dict:
    """Turns and moves the armature so the take walks along ``direction`` x X at depth Y, floor at Z = 0.

    The rotation maps the take's own walking axis (from its root's displacement) onto +-X; the root is at
    ``x_mid`` at ``mid_frame`` and its mean lateral position over the take at Y = ``depth``.
    """
    import mathutils

    wd = take.walk_dir
    yaw = math.atan2(0.0, float(direction)) - math.atan2(wd[1], wd[0])
    rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    arm = take.arm
    level = take.level if take.level is not None else np.eye(4)
    arm.matrix_world = mathutils.Matrix(level.tolist())
    scene_ = bpy.context.scene
    f = math.floor(mid_frame)
    scene_.frame_set(int(f), subframe=float(mid_frame - f))
    def root():
        return rz @ np.array(arm.matrix_world @ arm.pose.bones["Hips"].head)

    root_mid = root()
    lateral = []
    lo, hi = tk.key_frame_range(take)
    for fr in np.linspace(lo, hi, 40):
        scene_.frame_set(int(math.floor(fr)), subframe=float(fr - math.floor(fr)))
        lateral.append(root()[1])
    offset = np.array([x_mid - root_mid[0], depth - float(np.mean(lateral)), -body.floor_z])
    m = np.eye(4)
    m[:3, :3] = rz
    m[:3, 3] = offset
    arm.matrix_world = mathutils.Matrix((m @ level).tolist())
    bpy.context.view_layer.update()
    return {"yaw_deg": math.degrees(yaw), "offset_m": offset.round(6).tolist(),
            "floor_slope_removed_deg": take.floor_slope_deg}


def _render_settings(spec: dict, frames: int, out_png: Path):
    s = bpy.context.scene
    s.render.engine = "CYCLES"
    s.cycles.device = "CPU"
    s.cycles.samples = int(spec["samples"])
    s.cycles.use_adaptive_sampling = False
    s.cycles.seed = int(spec["seed"])
    s.cycles.use_animated_seed = False
    s.cycles.use_denoising = True
    s.cycles.denoiser = "OPENIMAGEDENOISE"
    s.cycles.denoising_quality = "FAST"
    s.cycles.denoising_prefilter = "FAST"
    # One diffuse bounce and fast GI (ambient occlusion past it): the direct sun and area lights carry the
    # image; this halves the time of a frame against two full bounces.
    s.cycles.max_bounces = 2
    s.cycles.diffuse_bounces = 1
    s.cycles.glossy_bounces = 0
    s.cycles.use_fast_gi = True
    s.cycles.transmission_bounces = 0
    s.cycles.transparent_max_bounces = 6
    s.cycles.caustics_reflective = s.cycles.caustics_refractive = False
    s.render.threads_mode = "FIXED"
    s.render.threads = 2
    s.render.use_persistent_data = True
    s.render.use_motion_blur = bool(spec["motion_blur"])
    # Keys are at output frames, so a shutter of half a frame is a 1/(2 fps) s exposure.
    s.render.motion_blur_shutter = 0.5
    s.view_settings.view_transform = "Standard"
    s.view_settings.look = "None"
    s.view_settings.exposure = float(spec["exposure"])
    s.render.image_settings.file_format = "PNG"
    s.render.image_settings.color_mode = "RGB"
    s.render.image_settings.color_depth = "8"
    s.render.filepath = str(out_png / "f_")
    s.frame_start, s.frame_end = 0, frames - 1
    s.render.fps = int(round(spec["fps"]))
    s.render.fps_base = s.render.fps / float(spec["fps"])


def _finish_frame(png: Path, jpg: Path, *, sigma: float, seed: int, index: int, quality: int):
    img = np.asarray(Image.open(png).convert("RGB"), dtype=np.float32)
    rng = np.random.default_rng([seed, index])
    # Sensor noise: mostly luminance, a little chroma.
    lum = rng.normal(0.0, sigma, img.shape[:2])[..., None]
    chroma = rng.normal(0.0, sigma * 0.35, img.shape)
    out = np.clip(img + lum + chroma + 0.5, 0, 255).astype(np.uint8)
    Image.fromarray(out).save(jpg, quality=quality, optimize=True)


def _walker(wspec: dict, *, label: str, fps: float, frames: int, start: float | None, direction: int,
            depth: float, x_mid: float, seed: int) -> tuple[truth.Walker, dict]:
    """Imports, dresses, re-times and places one walker; ``start`` None centres the clip in its take."""
    t = tk.import_take(resolve_take(wspec["take"]), name=label)
    lo, hi = tk.key_frame_range(t)
    s = bpy.context.scene
    s.frame_start, s.frame_end = int(math.ceil(lo)), int(math.floor(hi))
    body = bd.build_body(t, _outfit(wspec, seed))
    if start is None:
        start = _clip_start({**wspec, "frames": frames, "fps": fps}, t)
    tk.retime(t, fps=fps, start_s=start)
    mid = (frames - 1) / 2
    placement = place(t, body, direction=direction, depth=depth, x_mid=x_mid, mid_frame=mid)
    walker = truth.Walker(t, body, direction, leg_rings=body.leg_rings)
    placement["toe_keys_bent_to_floor"] = contact.keep_toes_on_floor(walker)
    info = {"take": t.name, "subject": t.subject, "file": t.path.name, "start_s": start,
            "take_duration_s": t.duration_s, "speed_m_s": t.speed_m_s, "despiked_samples": t.despiked,
            "stature_m": body.stature_m, "standing_height_m": body.standing_height_m, "body": body.info,
            "placement": placement, "outfit": {k: (list(v) if isinstance(v, tuple) else v)
                                              for k, v in _outfit(wspec, seed).__dict__.items()}}
    return walker, info


def _root_x(walker: truth.Walker, frame: float) -> float:
    s = bpy.context.scene
    s.frame_set(int(math.floor(frame)), subframe=float(frame - math.floor(frame)))
    return float(walker.bone_point("Hips")[0])


def _distractors(spec: dict, main: truth.Walker, view: View, frames: int) -> dict:
    kind = spec["distractor"]
    if kind not in ("cart", "board"):
        return {}
    opts = spec[kind]
    fps = float(spec["fps"])
    ratio = float(opts.get("speed_ratio", 1.7 if kind == "cart" else 0.6))
    y = float(opts.get("depth", 1.5 if kind == "cart" else 1.0))
    cross = float(opts.get("cross_frame", (frames - 1) / 2))
    # The ratio is of image speeds: scale the world speed by the depth ratio.
    v_w = main.take.speed_m_s
    v = ratio * v_w * (view.distance + y) / (view.distance + float(spec["depth"]))
    sign = -main.direction if kind == "cart" else main.direction
    x0 = _root_x(main, cross)
    lo, hi = -20.0, frames + 20.0
    track = [(f, x0 + sign * v * (f - cross) / fps, y) for f in (lo, hi)]
    if kind == "cart":
        scene.striped_cart("cart", track)
    else:
        scene.board("board", track)
    return {"kind": kind, "depth_m": y, "image_speed_ratio": ratio, "world_speed_m_s": v,
            "direction": "same" if sign == main.direction else "opposite", "crosses_walker_at_frame": cross}


def _hide_outside(walker: truth.Walker, frames: int, fps: float, start: float):
    """Keys the walker hidden in the output frames outside its take (it would stand frozen there)."""
    first = math.ceil(-start * fps - 1e-9)
    last = math.floor((walker.take.duration_s - start) * fps + 1e-9)
    for obj in walker.body.objects:
        for f in range(-1, frames + 1):
            obj.hide_render = not first <= f <= last
            obj.keyframe_insert("hide_render", frame=f)
    return first, last


def render(spec_in: dict, out_dir: Path, *, log=print, dry_run: bool = False, truth_only: bool = False) -> dict:
    """Renders one sequence into ``out_dir``; returns its meta.json content.

    With ``dry_run`` only the truth is computed and summarised (nothing is rendered or written). With
    ``truth_only`` the truth, masks and meta.json are written again and the frames already in ``out_dir`` kept
    (for a change that cannot alter the image, such as a new truth field).

    Raises
    ------
    SequenceError
        On a spec that cannot be rendered (unknown option, clip longer than the take, ...).
    """
    spec = merged(spec_in)
    name, frames, fps = spec["name"], int(spec["frames"]), float(spec["fps"])
    if spec["direction"] not in ("ltr", "rtl"):
        raise SequenceError(f"{name}: direction must be ltr or rtl, not `{spec['direction']}`")
    direction = 1 if spec["direction"] == "ltr" else -1
    t_start = time.time()
    _fresh_scene()
    seed = int(spec["seed"])
    main, main_info = _walker(spec, label=spec["take"], fps=fps, frames=frames,
                              start=None if spec["start"] == "centre" else float(spec["start"]),
                              direction=direction, depth=float(spec["depth"]), x_mid=float(spec["x_mid"]),
                              seed=seed)
    cam = spec["camera"]
    view = View(width=int(spec["width"]), height=int(spec["height"]), lens_mm=float(cam["lens"]),
                distance=float(cam["distance"]), cam_height=float(cam["height"]),
                target_height=float(cam["target_height"]), x=float(cam.get("x", 0.0)))
    view.build()
    second, second_info = None, None
    if spec["distractor"] == "walker":
        w2 = merged({**spec, **spec["second"]})
        d2 = 1 if w2["direction"] == "ltr" else -1
        second, second_info = _walker(w2, label=f"{w2['take']}_b", fps=fps, frames=frames,
                                      start=float(spec["second"].get("start", 0.0)), direction=d2,
                                      depth=float(spec["second"].get("depth", 1.5)),
                                      x_mid=float(spec["second"].get("x_mid", 0.0)), seed=seed + 1)
        second_info["direction"] = w2["direction"]
        second_info["visible_take_frames"] = _hide_outside(second, frames, fps, second_info["start_s"])
    set_info = scene.build({"scene": spec["scene"], **spec["scene_options"]}, view, seed=seed)
    dis_info = _distractors(spec, main, view, frames)
    stage = Path(tempfile.mkdtemp(prefix=f".{name}.", dir=out_dir.parent))
    try:
        result = _write(spec, stage, main, second, view, frames, fps, direction, log=log)
        if dry_run:
            return {"name": name, "truth": result}
        t_render = time.time()
        if truth_only:
            old_meta = json.loads((out_dir / "meta.json").read_text())
            shutil.copytree(out_dir / "frames", stage / "frames")
            render_s = old_meta["render_time_s"]
        else:
            _render_frames(spec, stage, frames, log=log)
            render_s = time.time() - t_render
        meta = _meta(spec, view, main_info, second_info, set_info, dis_info, result, render_s,
                     time.time() - t_start)
        (stage / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")
        if out_dir.exists():
            shutil.rmtree(out_dir)
        stage.rename(out_dir)
    finally:
        if stage.exists():
            shutil.rmtree(stage)
    return meta


def _truth_doc(records, walker, view, events, fps, frames, depth, heights, info_extra) -> dict:
    subj = truth.subject(records, walker, view, events, fps, depth)
    clip = {k: {s: [t for t in v[s] if -0.5 <= t <= frames - 0.5] for s in v} for k, v in events.items()}
    return {"format": "gaitcap.truth", "version": 1,
            "source": {"frames": frames, "fps": fps, "width": view.width, "height": view.height},
            "subject": subj, "per_frame": records, "heel_strikes": clip["heel_strikes"],
            "toe_offs": clip["toe_offs"],
            "extras": {"generator": "scripts/render_mocap.py", "events_whole_take": events,
                       "contact": truth.contact_stats(heights, frames), **info_extra}}


def _write(spec, stage: Path, main, second, view, frames, fps, direction, *, log) -> dict:
    (stage / "masks").mkdir()
    s = bpy.context.scene
    rec1, rec2 = [], []
    for i in range(frames):
        s.frame_set(i)
        r, tri, _ = truth.frame_record(main, view, i)
        rec1.append(r)
        truth.rasterise(tri, view.width, view.height).convert("1").save(stage / "masks" / f"{i:06d}.png",
                                                                        optimize=True)
        if second is not None:
            r2, _, _ = truth.frame_record(second, view, i)
            r2["visible"] = r2["visible"] and not second.body.objects[0].hide_render
            rec2.append(r2)
    out = {"near_leg": _near_leg(main, view, frames)}
    want = "right" if direction == 1 else "left"
    if out["near_leg"] != want:
        raise SequenceError(f"{spec['name']}: the {out['near_leg']} leg is nearer the camera, but CONVENTIONS.md "
                            f"wants the {want} leg near for direction {direction:+d}")
    for walker, recs, fname, depth in ((main, rec1, "truth.json", float(spec["depth"])),
                                       (second, rec2, "truth_walker2.json",
                                        float(spec["second"].get("depth", 1.5)))):
        if walker is None:
            continue
        heights = truth.foot_heights(walker, fps, _start_of(walker, spec, fps), walker.take.duration_s)
        events = truth.gait_events(heights)
        doc = _truth_doc(recs, walker, view, events, fps, frames, depth, heights, {"take": walker.take.name})
        # Per-frame records are already rounded where it keeps them exact (truth.py); the rest to 4 decimals.
        per_frame = doc.pop("per_frame")
        doc = _rounded(doc)
        doc["per_frame"] = per_frame
        (stage / fname).write_text(json.dumps(doc) + "\n")
        vis = [r["index"] for r in recs if r["visible"]]
        period = doc["subject"]["gait_period_frames"]
        span = (vis[-1] - vis[0] + 1) if vis else 0
        out[fname] = {"visible_frames": len(vis), "first_visible": vis[0] if vis else None,
                      "last_visible": vis[-1] if vis else None,
                      "cycles_in_view": span / period if period else 0.0, "subject": doc["subject"],
                      "contact": doc["extras"]["contact"]}
        log(f"  {fname}: {len(vis)} of {frames} frames fully in view, {out[fname]['cycles_in_view']:.2f} cycles, "
            f"height {doc['subject']['height_px']:.0f} px, lowest sole point "
            f"{100 * doc['extras']['contact']['min_sole_height_m']:+.1f} cm")
    s.frame_set(0)
    return out


def _near_leg(walker, view: View, frames: int) -> str:
    """Which leg's hip joint is nearer the camera over the clip (CONVENTIONS.md: the right one left to right)."""
    s = bpy.context.scene
    depth = {"left": 0.0, "right": 0.0}
    for i in range(0, frames, max(1, frames // 10)):
        s.frame_set(i)
        j = walker.joints_3d()
        for side in depth:
            depth[side] += float(view.project(j[side]["hip"])[1][0])
    return min(depth, key=depth.get)


def _rounded(x, digits: int = 4):
    """Floats to ``digits`` decimals (1e-4 px and degrees: far below what is measured), for smaller files."""
    if isinstance(x, float):
        return round(x, digits)
    if isinstance(x, dict):
        return {k: _rounded(v, digits) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_rounded(v, digits) for v in x]
    return x


def _start_of(walker, spec, fps) -> float:
    """Take time of output frame 0 for a walker, from its retimed keys (first key = take time 0)."""
    lo, _ = tk.key_frame_range(walker.take)
    return -lo / fps


def _render_frames(spec, stage: Path, frames: int, *, log):
    png = Path(tempfile.mkdtemp(prefix="png.", dir=stage))
    _render_settings(spec, frames, png)
    log(f"  rendering {frames} frames at {spec['width']}x{spec['height']}, {spec['samples']} samples")
    bpy.ops.render.render(animation=True)
    (stage / "frames").mkdir()
    for i in range(frames):
        src = png / f"f_{i:04d}.png"
        if not src.is_file():
            raise SequenceError(f"{spec['name']}: Blender wrote no frame {i} ({src.name})")
        _finish_frame(src, stage / "frames" / f"{i:06d}.jpg", sigma=float(spec["noise"]), seed=int(spec["seed"]),
                      index=i, quality=int(spec["jpeg_quality"]))
    shutil.rmtree(png)


def _meta(spec, view, main_info, second_info, set_info, dis_info, result, render_s, total_s) -> dict:
    distractor = spec["distractor"]
    return {"name": spec["name"], "half": spec["half"], "mocap_subject": main_info["subject"],
            "mocap_take": main_info["take"], "clothing": spec["clothing"], "scene": spec["scene"],
            "distractor": distractor, "direction": spec["direction"], "width": view.width, "height": view.height,
            "fps": float(spec["fps"]), "frames": int(spec["frames"]), "camera": view.meta(),
            "colours": {"palette": spec["palette"], "skin": spec["skin"], "hair": spec["hair"],
                        "walker": main_info["outfit"], "set": set_info},
            "seed": int(spec["seed"]), "samples": int(spec["samples"]), "denoiser": "OpenImageDenoise (fast)",
            "motion_blur": bool(spec["motion_blur"]), "sensor_noise_sigma": float(spec["noise"]),
            "jpeg_quality": int(spec["jpeg_quality"]), "view_transform": "Standard",
            "render_time_s": round(render_s, 1), "total_time_s": round(total_s, 1),
            "blender": bpy.app.version_string, "walker": main_info, "second_walker": second_info,
            "distractor_details": dis_info or None, "truth": result, "spec": spec}
