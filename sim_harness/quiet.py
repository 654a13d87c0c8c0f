"""Silence C-level output: pybullet prints URDF warnings on stdout and its build-time banner on
stderr, so that ``--json`` output stays one JSON object on stdout and a CLI error one line."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from typing import TextIO


@contextlib.contextmanager
def _redirected(stream: TextIO, to: TextIO | None) -> Iterator[None]:
    """Point ``stream``'s file descriptor at ``to`` (None: /dev/null) for the duration of the
    block; a no-op where the stream has no descriptor (pytest capture, notebooks). Python errors
    raised in the block are printed after it, when the descriptor is back."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    target = os.open(os.devnull, os.O_WRONLY) if to is None else os.dup(to.fileno())
    stream.flush()
    saved = os.dup(fd)
    try:
        os.dup2(target, fd)
        yield
    finally:
        stream.flush()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(target)


def c_stdout_to_stderr(discard: bool = False) -> contextlib.AbstractContextManager[None]:
    """Redirect file descriptor 1 to stderr (or to /dev/null) for the duration of the block."""
    return _redirected(sys.stdout, None if discard else sys.stderr)


def c_stderr_discarded() -> contextlib.AbstractContextManager[None]:
    """Point file descriptor 2 at /dev/null for the duration of the block."""
    return _redirected(sys.stderr, None)
