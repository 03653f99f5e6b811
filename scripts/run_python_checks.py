#!/usr/bin/env python3
"""Runs the project's Python checks (called by scripts/test, inside .venv) and prints a summary line.

Each check is a command; its exit status decides pass or fail. The last line reads ``N passed, N failed``.
"""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable

CHECKS = [
    ("synthetic truth of the bundled samples",
     [PY, "scripts/check_truth.py", "samples/synth-plain", "samples/synth-clutter"]),
]


def main():
    passed = failed = 0
    for name, cmd in CHECKS:
        print(f"--- {name}: {' '.join(str(c) for c in cmd)}", flush=True)
        ok = subprocess.run(cmd, cwd=ROOT).returncode == 0
        print(f"{'PASS' if ok else 'FAIL'} {name}", flush=True)
        passed += ok
        failed += not ok
    print(f"python: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
