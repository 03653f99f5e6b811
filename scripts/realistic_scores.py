#!/usr/bin/env python3
"""Measures gaitcap and MediaPipe on the realistic set and writes the committed table.

Runs ``gaitcap eval --set DIR --json`` (gaitcap captures every sequence) and ``gaitcap eval --set DIR --peer
mediapipe.json --json`` (the committed BlazePose results of ``scripts/mediapipe_peer.py``), writes both to
``DIR/scores.json`` (what ``tests/realistic.rs`` compares against), and prints the README's per-sequence table in
Markdown: hip / knee / ankle RMS and mean bias, coverage, gait period error, legs, for gaitcap and MediaPipe side
by side, and each half's summary.

The binary is ``$GAITCAP_BIN``, else ``target/release/gaitcap`` (build it with ``cargo build --release``).

Usage: ``realistic_scores.py [--set DIR] [--markdown-only]`` (``--markdown-only`` reads ``scores.json`` as it
is and only prints the table).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run_eval(binary: str, set_dir: Path, peer: str | None) -> dict:
    cmd = [binary, "eval", "--set", str(set_dir), "--json"] + (["--peer", peer] if peer else [])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def cell(e, joint):
    s = e["angles"][joint]
    return f"{s['rms']:.1f} / {s['bias']:+.1f}"


def row(seq: dict) -> list[str]:
    e = seq.get("evaluation")
    if e is None:
        return ["lost", "", "", "", "", ""]
    return [cell(e, "hip"), cell(e, "knee"), cell(e, "ankle"), f"{100 * e['coverage']:.0f} %",
            f"{e['period_error_frames']:+.1f}", "**swapped**" if e["legs_swapped"] else "ok"]


def markdown(scores: dict) -> str:
    g, m = scores["gaitcap"], scores.get("mediapipe")
    mp = {s["name"]: s for s in m["sequences"]} if m else {}
    head = ["sequence", "half", "scene", "clothing", "size, fps",
            "gaitcap hip", "knee", "ankle", "cover", "period", "legs",
            "MediaPipe hip", "knee", "ankle", "cover", "legs"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in g["sequences"]:
        meta = s["meta"]
        dist = "" if meta["distractor"] == "none" else f" + {meta['distractor']}"
        mrow = row(mp[s["name"]]) if s["name"] in mp else ["-"] * 6
        lines.append("| " + " | ".join(
            [s["name"], s["half"], meta["scene"] + dist, meta["clothing"],
             f"{meta['width']}x{meta['height']}, {meta['fps']:g}"] + row(s)
            + [mrow[0], mrow[1], mrow[2], mrow[3], mrow[5]]) + " |")
    lines.append("")
    for tool, rep in (("gaitcap", g), ("MediaPipe", m)):
        if rep is None:
            continue
        for h in rep["halves"]:
            r, b, w = h["median_rms_deg"], h["median_bias_deg"], h["max_rms_deg"]
            lines.append(f"- {tool}, {h['half']}: walker found in {h['found']} of {h['sequences']}, "
                         f"legs swapped in {h['swapped']}; median RMS hip {r[0]:.1f}, knee {r[1]:.1f}, "
                         f"ankle {r[2]:.1f} deg (worst {w[0]:.1f} / {w[1]:.1f} / {w[2]:.1f}); median bias "
                         f"{b[0]:+.1f} / {b[1]:+.1f} / {b[2]:+.1f} deg; mean coverage {100 * h['mean_coverage']:.0f} %")
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--set", type=Path, default=ROOT / "tests" / "data" / "realistic")
    p.add_argument("--markdown-only", action="store_true")
    a = p.parse_args()
    path = a.set / "scores.json"
    if not a.markdown_only:
        binary = os.environ.get("GAITCAP_BIN") or str(ROOT / "target" / "release" / "gaitcap")
        scores = {"about": "gaitcap eval --set (leg labels as captured) and the same scoring of mediapipe.json; "
                           "written by scripts/realistic_scores.py, compared by tests/realistic.rs",
                  "gaitcap": run_eval(binary, a.set, None)}
        if any((d / "mediapipe.json").is_file() for d in a.set.iterdir() if d.is_dir()):
            scores["mediapipe"] = run_eval(binary, a.set, "mediapipe.json")
        path.write_text(json.dumps(scores, indent=1) + "\n")
    print(markdown(json.loads(path.read_text())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
