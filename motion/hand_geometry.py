"""The gripper's own shape, as the corners of its links' collision boxes in the TCP frame G.

A motion that turns the held object about a point on the table (``motion.pivot``) also turns the
hand: past some angle the palm or a finger meets the table before the object's face does, and
the wrist then reads the hand's contact as the face landing (measured: a palm corner touching at
16-22 deg of turn, docs/safety.md). :func:`lowest_point` tells how low the hand reaches at a pose.

Boxes, cylinders and spheres are read (a cylinder or sphere as its bounding box; the Myrmex
gripper is made of boxes); a mesh raises HandShapeError, so a gripper whose shape is not known
is never silently assumed to clear the table. The fingers are taken at the URDF's neutral
(closed) position: they open along y_G, the axis the pivot turns about, which changes how low
they reach by at most the opening times the grasp axis' slope.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from itertools import product
from pathlib import Path

import numpy as np
import pinocchio as pin


class HandShapeError(ValueError):
    """A hand link whose collision shape cannot be read (a mesh, or no collision geometry)."""


def collision_box_corners(urdf: str | Path, links: Sequence[str]) -> dict[str, np.ndarray]:
    """The 8 corners (m) of every collision box of each link, in that link's frame: {link: (8k, 3)}.
    Raises ValueError for a missing link, HandShapeError for a link without collision geometry or
    with a mesh."""
    root = ET.parse(str(urdf)).getroot()
    by_name = {e.get("name"): e for e in root.findall("link")}
    out = {}
    for name in links:
        link = by_name.get(name)
        if link is None:
            raise ValueError(f"{urdf}: link {name!r} not found")
        pts = []
        for col in link.findall("collision"):
            half = _half_extents(col.find("geometry"))
            if half is None:
                raise HandShapeError(f"{urdf}: link {name!r} has a collision shape other than a box, cylinder or sphere")
            origin = col.find("origin")
            xyz = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
            rpy = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
            R = pin.rpy.rpyToMatrix(*rpy)
            pts += [xyz + R @ (half * np.array(s)) for s in product((-1.0, 1.0), repeat=3)]
        if not pts:
            raise HandShapeError(f"{urdf}: link {name!r} has no collision geometry")
        out[name] = np.array(pts)
    return out


def _half_extents(geometry) -> np.ndarray | None:
    """Half extents (m) of a box, or of a cylinder's (axis z) or sphere's bounding box; None otherwise."""
    if geometry is None:
        return None
    if (box := geometry.find("box")) is not None:
        return np.array([float(v) for v in box.get("size").split()]) / 2.0
    if (cyl := geometry.find("cylinder")) is not None:
        r = float(cyl.get("radius"))
        return np.array([r, r, float(cyl.get("length")) / 2.0])
    if (sph := geometry.find("sphere")) is not None:
        return np.full(3, float(sph.get("radius")))
    return None


def lowest_point(T_WG: np.ndarray, points_G: np.ndarray) -> float:
    """The lowest height (m, W z) of the hand's points (N, 3 in G) with G at T_WG."""
    return float(np.min(points_G @ T_WG[:3, :3].T[:, 2] + T_WG[2, 3]))
