#!/usr/bin/env python3
"""Renders the README's picture of the Blender add-on: one frame through the camera that
``gaitcap.import_capture`` sets up, the stick figure and the contour curves over the source frame.

The capture is imported by the add-on (headless, bpy 5.0.1), the scene is rendered with Workbench (flat
material colours, transparent film, Standard view transform) through the scene camera, and the render is
alpha-composited over the source frame with Pillow, because a camera's background image never shows in a
render (it is drawn in the viewport only). Not part of CI: run it when the add-on's look changes and commit
the picture.

Usage: ``render_addon_screenshot.py --capture OUT/plain --frame 40 [--source FRAMES] [--scale 2] [--full]
-o docs/images/blender_addon_camera.png`` (cropped around the walker unless ``--full``).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from blender_import_check import quiet
from gaitcap_reference import ROOT

sys.path.insert(0, str(ROOT / "blender"))
from gaitcap_blender import capture_scene  # noqa: E402

#: Stick-figure colour (the contours keep the add-on's colours).
FIGURE_RGBA = (1.0, 0.82, 0.1, 1.0)
#: Margin around the walker when cropping, as a fraction of the walker's height in the image.
CROP_MARGIN = 0.2
#: Narrowest crop, as width over height.
CROP_ASPECT = 1.0


def walker_box(capture: dict, frame: int, scale: int, size: tuple) -> tuple:
    """The render's pixel box around the walker on ``frame`` (joints and contours, with a margin)."""
    record = next(r for r in capture["per_frame"] if r["index"] == frame)
    points = [record["pelvis_px"]] + [p for leg in record["legs"].values() for p in leg["joints_px"].values()]
    points += [p for key, edge, *_ in capture_scene.CONTOURS
               for p in capture_scene.contour_points(record, key, edge)]
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    margin = CROP_MARGIN * (max(ys) - min(ys))
    half_w = max(max(xs) - min(xs) + 2 * margin, CROP_ASPECT * (max(ys) - min(ys) + 2 * margin)) / 2
    mid = (min(xs) + max(xs)) / 2
    box = (mid - half_w, min(ys) - margin, mid + half_w, max(ys) + margin)
    return tuple(int(max(0, min(v * scale, size[k % 2]))) for k, v in enumerate(box))


def render(capture: Path, frame: int, source: str, out: Path, scale: int, crop: bool) -> None:
    """Imports, renders and composites one frame (see the module documentation)."""
    with quiet():
        import bpy
    from PIL import Image

    import gaitcap_blender

    gaitcap_blender.register()
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        done = capture_scene.import_capture(bpy.context, capture, source=source)
    for warning in done.warnings:
        print(f"warning: {warning}", flush=True)
    scene = bpy.context.scene
    figure = bpy.data.materials.new("figure")
    figure.diffuse_color = FIGURE_RGBA
    for obj in bpy.data.objects:
        if obj.type == "MESH":
            obj.data.materials.clear()
            obj.data.materials.append(figure)
    scene.render.engine = "BLENDER_WORKBENCH"
    shading = scene.display.shading
    shading.light, shading.color_type = "FLAT", "MATERIAL"
    shading.show_shadows = shading.show_cavity = shading.show_object_outline = False
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.render.resolution_percentage = 100 * scale
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.frame_set(frame)
    bg = scene.camera.data.background_images[0]
    frame_file = Path(bg.image.filepath_from_user(image_user=bg.image_user))
    with tempfile.TemporaryDirectory() as tmp:
        scene.render.filepath = str(Path(tmp) / "render.png")
        with quiet():
            bpy.ops.render.render(write_still=True)
        fig = Image.open(scene.render.filepath).convert("RGBA")
        base = Image.open(frame_file).convert("RGBA").resize(fig.size, Image.LANCZOS)
        out.parent.mkdir(parents=True, exist_ok=True)
        picture = Image.alpha_composite(base, fig).convert("RGB")
        if crop:
            picture = picture.crop(walker_box(capture_scene.read_capture(capture)[1], frame, scale, fig.size))
        picture.save(out, optimize=True)
    print(f"wrote {out} ({picture.size[0]}x{picture.size[1]}): frame {frame} of {capture} over {frame_file.name}",
          flush=True)
    gaitcap_blender.unregister()


def main(argv=None) -> int:
    """Command line entry point."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--capture", type=Path, required=True, help="a capture folder")
    p.add_argument("--frame", type=int, required=True, help="the source frame to show")
    p.add_argument("--source", default="", help="the source frames or video (default: the capture's own)")
    p.add_argument("--scale", type=int, default=2, help="render size as a multiple of the source's")
    p.add_argument("--full", action="store_true", help="the whole frame (default: cropped around the walker)")
    p.add_argument("-o", "--output", type=Path, required=True)
    args = p.parse_args(argv)
    render(args.capture, args.frame, args.source, args.output, args.scale, not args.full)
    return 0


if __name__ == "__main__":
    sys.exit(main())
