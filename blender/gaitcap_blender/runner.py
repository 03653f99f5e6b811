"""Finds and runs the ``gaitcap`` command for the add-on (``gaitcap export`` when a capture folder has no glTF,
``gaitcap retarget`` for retargeting), and the add-on's one error type.

In: the add-on preference's path to gaitcap (may be empty), ``$GAITCAP_BIN``, ``PATH``.
Out: the command's standard output, or an ``AddonError`` that says what failed and how to fix it.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

#: Longest a gaitcap command may run, seconds (a retarget or export of a long capture takes a few).
TIMEOUT_S = 600
#: How much of gaitcap's error output an error message quotes, characters.
STDERR_TAIL = 600

NOT_FOUND_HINT = ("gaitcap not found: set its path in the add-on's preferences (Edit > Preferences > Add-ons > "
                  "gaitcap), or put `gaitcap` on PATH (in the gaitcap source: `cargo install --path .`), or set "
                  "GAITCAP_BIN")


class AddonError(Exception):
    """A failure the add-on reports to the user as it is (the message names the file and the problem)."""


def find_gaitcap(preferred: str = "") -> str | None:
    """The gaitcap executable: the preference if it is an executable file, else ``$GAITCAP_BIN``, else the
    ``gaitcap`` on PATH; None when there is none."""
    for candidate in (preferred, os.environ.get("GAITCAP_BIN", "")):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    return shutil.which("gaitcap")


def run_gaitcap(executable: str | None, args: list) -> str:
    """Runs ``gaitcap ARGS``; returns its standard output.

    Raises
    ------
    AddonError
        When there is no gaitcap, or it fails (its own error message is quoted).
    """
    if executable is None:
        raise AddonError(NOT_FOUND_HINT)
    try:
        done = subprocess.run([executable, *map(str, args)], capture_output=True, text=True, timeout=TIMEOUT_S)
    except OSError as e:
        raise AddonError(f"cannot run {executable}: {e.strerror or e}") from e
    except subprocess.TimeoutExpired as e:
        raise AddonError(f"`gaitcap {args[0]}` took longer than {TIMEOUT_S} s and was stopped") from e
    if done.returncode != 0:
        detail = (done.stderr.strip() or done.stdout.strip())[-STDERR_TAIL:]
        raise AddonError(f"`gaitcap {' '.join(map(str, args))}` failed (exit {done.returncode}): {detail}")
    return done.stdout
