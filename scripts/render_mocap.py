#!/usr/bin/env python3
"""Renders real motion-capture walks with Blender (bpy 5.0.1, Cycles on the CPU) into gaitcap test sequences.

Each sequence folder gets ``frames/NNNNNN.jpg`` (from 0), ``masks/NNNNNN.png`` (the main walker's silhouette,
0/255), ``truth.json`` (format ``gaitcap.truth``: per frame the fields of ``capture.json`` plus ``visible``;
``heel_strikes``, ``toe_offs``, ``subject``), ``truth_walker2.json`` when a second person walks in view, and
``meta.json`` (take, clothing, scene, distractor, direction, size, fps, camera, colours, seed, samples, render
time, half of the set). The person is built from lofted primitives skinned to the take's own armature; see
``scripts/mocap_render/`` (one module per stage: take, body, materials, scene, camera, truth, sequence, check).

The same spec gives the same frames: fixed Cycles seed and sample count, fixed thread count, seeded sensor
noise. Rendering is never part of CI; the rendered set is committed.

Usage::

    render_mocap.py --all [--only NAME,NAME] [--missing] [--set DIR]   # the set of sequences.toml
    render_mocap.py --check [--only NAME,NAME] [--set DIR] [--sheets DIR] # contact sheets of the truth
    render_mocap.py --list                                              # the table of sequences
    render_mocap.py TAKE.bvh -o DIR [flags]                             # one sequence, every variant a flag

Run it with the project's venv: ``.venv/bin/python scripts/render_mocap.py ...`` (under ``nice -n 10``: a
720x576 frame takes a few seconds of both cores).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

TABLE = HERE / "mocap_render" / "sequences.toml"
SET_DIR = ROOT / "tests" / "data" / "realistic"


def load_table(path: Path = TABLE) -> list[dict]:
    """The sequences of the committed set, in table order."""
    data = tomllib.loads(path.read_text())
    seqs = data.get("sequence", [])
    names = [s["name"] for s in seqs]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise SystemExit(f"{path}: duplicate sequence names {sorted(dup)}")
    return seqs


def _colour(text: str) -> list:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != 3 or not all(0 <= v <= 1 for v in vals):
        raise argparse.ArgumentTypeError(f"`{text}` is not R,G,B with each in 0-1")
    return vals


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"`{text}` is not WIDTHxHEIGHT") from None
    return w, h


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("take", nargs="?", type=Path, help="a BVH take (CMU skeleton) for a single sequence")
    p.add_argument("-o", "--output", type=Path, help="output folder of a single sequence")
    g = p.add_argument_group("the committed set")
    g.add_argument("--all", action="store_true", help="render every sequence of the table into --set")
    g.add_argument("--check", action="store_true", help="draw a contact sheet of every sequence in --set")
    g.add_argument("--list", action="store_true", help="print the table of sequences (Markdown)")
    g.add_argument("--only", help="comma-separated sequence names (with --all or --check)")
    g.add_argument("--missing", action="store_true", help="with --all: only sequences not rendered yet")
    g.add_argument("--truth-only", action="store_true",
                   help="with --all: write truth, masks and meta.json again, keep the rendered frames")
    g.add_argument("--dry-run", action="store_true",
                   help="with --all: compute the truth and print how long each walker is in view; render nothing")
    g.add_argument("--set", type=Path, default=SET_DIR, help="folder of the set (default tests/data/realistic)")
    g.add_argument("--sheets", type=Path, default=ROOT / "out" / "realistic-sheets",
                   help="where --check writes its PNGs (default out/realistic-sheets)")
    g.add_argument("--table", type=Path, default=TABLE, help="the table of sequences")
    s = p.add_argument_group("one sequence (defaults: scripts/mocap_render/sequence.py DEFAULTS)")
    s.add_argument("--name")
    s.add_argument("--half", choices=["tuning", "held_out"])
    s.add_argument("--clothing", choices=["jeans", "chinos", "wide", "shorts", "skirt", "coat"])
    s.add_argument("--palette", help="a palette of scripts/mocap_render/palettes.py (e.g. black, beige, denim)")
    s.add_argument("--skin", choices=["light", "medium", "dark"])
    s.add_argument("--hair", choices=["black", "brown", "blond", "grey"])
    s.add_argument("--sleeves", choices=["long", "short"])
    s.add_argument("--trousers-colour", type=_colour, metavar="R,G,B")
    s.add_argument("--shoe-colour", type=_colour, metavar="R,G,B", help="the shoes' upper")
    s.add_argument("--sole-colour", type=_colour, metavar="R,G,B")
    s.add_argument("--scene", choices=["lab", "outdoor", "hedge"])
    s.add_argument("--wall-colour", type=_colour, metavar="R,G,B", help="lab backdrop")
    s.add_argument("--floor-colour", type=_colour, metavar="R,G,B", help="lab floor")
    s.add_argument("--path-colour", type=_colour, metavar="R,G,B", help="outdoor path")
    s.add_argument("--distractor", choices=["none", "cart", "board", "walker"])
    s.add_argument("--distractor-speed", type=float, help="image speed of the cart/board over the walker's")
    s.add_argument("--distractor-depth", type=float, help="metres behind the walker")
    s.add_argument("--second-take", help="the second walker's BVH (with --distractor walker)")
    s.add_argument("--second-direction", choices=["ltr", "rtl"])
    s.add_argument("--second-depth", type=float)
    s.add_argument("--second-start", type=float, help="take time (s) of frame 0 for the second walker")
    s.add_argument("--second-x", type=float, help="the second walker's position (m) at mid-clip")
    s.add_argument("--direction", choices=["ltr", "rtl"])
    s.add_argument("--size", type=_size, metavar="WxH")
    s.add_argument("--fps", type=float)
    s.add_argument("--frames", type=int)
    s.add_argument("--start", help="take time (s) of frame 0, or `centre`")
    s.add_argument("--camera-distance", type=float, help="metres from the walking line")
    s.add_argument("--camera-height", type=float, help="metres above the floor")
    s.add_argument("--lens", type=float, help="focal length in mm on a 36 mm sensor")
    s.add_argument("--target-height", type=float, help="the height the camera looks at, on the walking line")
    s.add_argument("--seed", type=int)
    s.add_argument("--samples", type=int)
    s.add_argument("--motion-blur", action=argparse.BooleanOptionalAction, default=None)
    s.add_argument("--noise", type=float, help="sensor noise sigma in 8-bit levels")
    s.add_argument("--exposure", type=float, help="view exposure in stops")
    return p


def spec_from_args(a) -> dict:
    """A sequence spec from the single-sequence flags (only what was given; DEFAULTS fill the rest)."""
    spec: dict = {"take": str(a.take)}
    simple = ("name", "half", "clothing", "palette", "skin", "hair", "sleeves", "scene", "distractor",
              "direction", "fps", "frames", "seed", "samples", "motion_blur", "noise", "exposure")
    for k in simple:
        v = getattr(a, k)
        if v is not None:
            spec[k] = v
    if a.start is not None:
        spec["start"] = a.start if a.start == "centre" else float(a.start)
    if a.size:
        spec["width"], spec["height"] = a.size
    colours = {k: v for k, v in (("trousers", a.trousers_colour), ("shoe_upper", a.shoe_colour),
                                 ("shoe_sole", a.sole_colour)) if v is not None}
    if colours:
        spec["colours"] = colours
    scene_opts = {k: v for k, v in (("wall", a.wall_colour), ("floor", a.floor_colour), ("path", a.path_colour))
                  if v is not None}
    if scene_opts:
        spec["scene_options"] = scene_opts
    cam = {k: v for k, v in (("distance", a.camera_distance), ("height", a.camera_height), ("lens", a.lens),
                             ("target_height", a.target_height)) if v is not None}
    if cam:
        spec["camera"] = cam
    dist = {k: v for k, v in (("speed_ratio", a.distractor_speed), ("depth", a.distractor_depth)) if v is not None}
    if dist and spec.get("distractor") in ("cart", "board"):
        spec[spec["distractor"]] = dist
    second = {k: v for k, v in (("take", a.second_take), ("direction", a.second_direction),
                                ("depth", a.second_depth), ("start", a.second_start), ("x_mid", a.second_x))
              if v is not None}
    if second:
        spec["second"] = second
    if spec.get("distractor") == "walker" and "take" not in spec.get("second", {}):
        raise SystemExit("error: --distractor walker needs --second-take")
    return spec


def _selected(table: list[dict], only: str | None) -> list[dict]:
    if not only:
        return table
    want = [n.strip() for n in only.split(",") if n.strip()]
    names = {s["name"] for s in table}
    unknown = [n for n in want if n not in names]
    if unknown:
        raise SystemExit(f"error: no sequence named {', '.join(unknown)} in the table")
    # In the order asked for (so the most needed sequences can be rendered first).
    by_name = {s["name"]: s for s in table}
    return [by_name[n] for n in want]


def sequence_table(table: list[dict], set_dir: Path) -> str:
    """The table of sequences in Markdown, with whether each is rendered in ``set_dir``."""
    from mocap_render.sequence import merged

    head = ["name", "half", "subject", "take", "clothing", "scene", "distractor", "size", "fps", "direction",
            "frames", "rendered"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in table:
        m = merged(s)
        dist = m["distractor"]
        if dist == "walker":
            dist = f"second walker ({m['second']['take']}, {m['second'].get('clothing', 'jeans')})"
        rendered = "yes" if (set_dir / m["name"] / "meta.json").is_file() else "not yet"
        lines.append("| " + " | ".join([m["name"], m["half"], m["take"].split("_")[1], m["take"], m["clothing"],
                                        m["scene"], dist, f"{m['width']}x{m['height']}", f"{m['fps']:g}",
                                        m["direction"], str(m["frames"]), rendered]) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    if a.list:
        print(sequence_table(load_table(a.table), a.set))
        return 0
    if a.check:
        from mocap_render import check

        for s in _selected(load_table(a.table), a.only):
            seq = a.set / s["name"]
            if not (seq / "truth.json").is_file():
                print(f"{seq}: not rendered yet", file=sys.stderr)
                continue
            print(check.sheet(seq, a.sheets / f"{s['name']}.png"))
        return 0
    from mocap_render import sequence  # imports bpy

    if a.all:
        a.set.mkdir(parents=True, exist_ok=True)
        todo = _selected(load_table(a.table), a.only)
        if a.missing:
            todo = [s for s in todo if not (a.set / s["name"] / "meta.json").is_file()]
        t0 = time.time()
        for k, s in enumerate(todo, 1):
            print(f"[{k}/{len(todo)}] {s['name']}", flush=True)
            meta = sequence.render(s, a.set / s["name"], log=lambda m: print(m, flush=True), dry_run=a.dry_run,
                                   truth_only=a.truth_only)
            if not a.dry_run:
                print(f"  done in {meta['total_time_s']:.0f} s (render {meta['render_time_s']:.0f} s)", flush=True)
        print(f"rendered {len(todo)} sequences in {time.time() - t0:.0f} s")
        return 0
    if a.take is None or a.output is None:
        parser().error("give TAKE.bvh and -o DIR, or --all, --check or --list")
    spec = spec_from_args(a)
    spec.setdefault("name", a.output.name)
    a.output.parent.mkdir(parents=True, exist_ok=True)
    try:
        meta = sequence.render(spec, a.output, log=lambda m: print(m, flush=True))
    except (sequence.SequenceError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(json.dumps({k: meta[k] for k in ("name", "frames", "render_time_s", "total_time_s")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
