"""Render a tree to dot (always) and PNG/SVG (when graphviz's ``dot`` is installed)."""

from __future__ import annotations

import contextlib
import shutil
import sys
from pathlib import Path

import py_trees


def render_tree(root: py_trees.behaviour.Behaviour, out_dir: str | Path, name: str = "tree") -> dict[str, str]:
    """Write ``name.dot`` and, with ``dot`` available, ``name.png`` and ``name.svg``; return paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if shutil.which("dot"):
        with contextlib.redirect_stdout(sys.stderr):  # py_trees prints "Writing ..." lines: keep stdout for --json
            return py_trees.display.render_dot_tree(root, name=name, target_directory=str(out))
    graph = py_trees.display.dot_tree(root)
    path = out / f"{name}.dot"
    path.write_text(graph.to_string())
    return {"dot": str(path)}
