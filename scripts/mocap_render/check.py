"""Contact sheets: the truth drawn over a sequence's frames, for a person to look at.

In: a sequence folder (``frames/``, ``masks/``, ``truth.json``, optionally ``truth_walker2.json``). Out: one PNG
with a grid of frames spread over the sequence. On each: the mask's outline (yellow), both legs' skeletons
(hip-knee-ankle, and the foot as ankle-heel-toe) in the walker's own colours (left leg blue, right leg red), the
heel and toe points, the pelvis, the frame number and whether the truth calls the walker fully in view, and
``HS``/``TO`` next to a leg whose heel strike or toe-off falls within half a frame. A second walker is drawn in
thinner lines. Nothing here needs Blender.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFilter

LEFT = (40, 120, 255)
RIGHT = (255, 50, 40)
OUTLINE = (255, 230, 0)


def _draw_walker(draw, rec, scale, width, events, index):
    for side, colour in (("left", LEFT), ("right", RIGHT)):
        j = {k: np.array(v) * scale for k, v in rec["legs"][side]["joints_px"].items()}
        draw.line([tuple(j["hip"]), tuple(j["knee"]), tuple(j["ankle"])], fill=colour, width=width)
        draw.line([tuple(j["ankle"]), tuple(j["heel"]), tuple(j["toe"]), tuple(j["ankle"])], fill=colour,
                  width=max(1, width - 1))
        for k in ("hip", "knee", "ankle"):
            x, y = j[k]
            draw.ellipse([x - width, y - width, x + width, y + width], outline=colour)
        for k, c in (("heel", (255, 255, 255)), ("toe", (0, 255, 120))):
            x, y = j[k]
            draw.rectangle([x - width, y - width, x + width, y + width], fill=c)
        tags = [tag for tag, kind in (("HS", "heel_strikes"), ("TO", "toe_offs"))
                if any(abs(t - index) <= 0.5 for t in events.get(kind, {}).get(side, []))]
        if tags:
            x, y = j["toe"]
            draw.text((x + 4, y - 12), "/".join(tags), fill=colour)
    px, py = np.array(rec["pelvis_px"]) * scale
    draw.ellipse([px - 3, py - 3, px + 3, py + 3], fill=(255, 255, 255))


def sheet(seq: Path, out: Path, *, count: int = 12, cols: int = 4, tile_w: int = 480) -> Path:
    """Draws the contact sheet of ``seq`` into ``out`` (a PNG file); returns ``out``."""
    doc = json.loads((seq / "truth.json").read_text())
    second = None
    if (seq / "truth_walker2.json").is_file():
        second = json.loads((seq / "truth_walker2.json").read_text())
    n = doc["source"]["frames"]
    picks = np.linspace(0, n - 1, count).round().astype(int)
    w, h = doc["source"]["width"], doc["source"]["height"]
    scale = tile_w / w
    tile_h = int(round(h * scale))
    rows = (count + cols - 1) // cols
    canvas = Image.new("RGB", (cols * tile_w, rows * tile_h + 24), (20, 20, 20))
    events = {"heel_strikes": doc.get("heel_strikes", {}), "toe_offs": doc.get("toe_offs", {})}
    for k, i in enumerate(picks):
        frame = Image.open(seq / "frames" / f"{i:06d}.jpg").convert("RGB").resize((tile_w, tile_h))
        mask = Image.open(seq / "masks" / f"{i:06d}.png").convert("L").resize((tile_w, tile_h))
        edge = mask.filter(ImageFilter.FIND_EDGES)
        frame.paste(Image.new("RGB", frame.size, OUTLINE), mask=edge.point(lambda v: 255 if v > 60 else 0))
        draw = ImageDraw.Draw(frame)
        rec = doc["per_frame"][i]
        _draw_walker(draw, rec, scale, 2, events, i)
        if second is not None:
            _draw_walker(draw, second["per_frame"][i], scale, 1, {}, i)
        label = f"{i}  {'in view' if rec['visible'] else 'NOT fully in view'}"
        draw.rectangle([0, 0, 9 * len(label), 14], fill=(0, 0, 0))
        draw.text((3, 2), label, fill=(255, 255, 255) if rec["visible"] else (255, 120, 120))
        canvas.paste(frame, ((k % cols) * tile_w, (k // cols) * tile_h))
    subj = doc["subject"]
    ImageDraw.Draw(canvas).text(
        (6, rows * tile_h + 6),
        f"{seq.name}: direction {subj['direction']:+d}, height {subj['height_px']:.0f} px, velocity "
        f"{subj['velocity_px_per_frame']:+.2f} px/frame, period {subj['gait_period_frames']:.1f} frames; "
        "left leg blue, right leg red, heel white, toe green, mask outline yellow", fill=(230, 230, 230))
    out.parent.mkdir(parents=True, exist_ok=True)
    canvas.save(out)
    return out
