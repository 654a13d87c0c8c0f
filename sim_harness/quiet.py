"""Silence C-level output: pybullet prints URDF warnings on stdout and its build-time banner on
stderr, so that ``--json`` output stays one JSON object on stdout and a CLI error one line."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


def _fileno(stream) -> int | None:
    try:
        return stream.fileno()
    except (AttributeError, OSError, ValueError):  # pytest capture, notebooks
        return None


@contextlib.contextmanager
def c_stdout_to_stderr(discard: bool = False) -> Iterator[None]:
    """Redirect file descriptor 1 to stderr (or to /dev/null) for the duration of the block."""
    fd = _fileno(sys.stdout)
    if fd is None:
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


@contextlib.contextmanager
def c_stderr_discarded() -> Iterator[None]:
    """Point file descriptor 2 at /dev/null for the duration of the block (Python errors raised
    in it are printed after the block, when the descriptor is back)."""
    fd = _fileno(sys.stderr)
    if fd is None:
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, fd)
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(null)
