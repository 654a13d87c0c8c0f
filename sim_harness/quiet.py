"""Silence C-level stdout (pybullet prints its build time and URDF warnings there), so that
``--json`` output stays one JSON object on stdout."""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def c_stdout_to_stderr(discard: bool = False):
    """Redirect file descriptor 1 to stderr (or to /dev/null) for the duration of the block."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # pytest capture, notebooks
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        if discard:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, fd)
            os.close(null)
        else:
            os.dup2(sys.stderr.fileno(), fd)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)
