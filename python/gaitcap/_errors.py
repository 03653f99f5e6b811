"""The exceptions gaitcap raises: one base class, one subclass per kind of failure."""

from __future__ import annotations


class CaptureError(Exception):
    """A gaitcap failure, with the library's message and its causes.

    ``kind`` tells what to fix and ``exit_code`` is the code ``gaitcap`` on the command line ends with for
    the same failure:

    ======================  ==============  =========
    class                   ``kind``        exit code
    ======================  ==============  =========
    :class:`BadInputError`  ``"bad_input"``  3
    :class:`NoWalkerError`  ``"no_walker"``  4
    :class:`OutputError`    ``"output"``     5
    :class:`CaptureError`   ``"other"``      1
    ======================  ==============  =========
    """

    kind: str
    exit_code: int

    def __init__(self, message: str, kind: str = "other", exit_code: int = 1) -> None:
        super().__init__(message)
        self.message = message
        self.kind = kind
        self.exit_code = exit_code


class BadInputError(CaptureError):
    """Input that cannot be read or is not valid: a frame, video or capture file."""


class NoWalkerError(CaptureError):
    """Readable input without a walker that can be captured (no motion, never fully in view, too short)."""


class OutputError(CaptureError):
    """Results that cannot be written (exist without ``force=True``, not writable, disk full)."""
