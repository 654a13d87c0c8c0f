"""Which face of a grasped box is its base, once one of its sides has landed (pure math, frame G).

A parallel gripper holds a box by two opposite faces, so the grasp axis (the pads' normal, y_G) is
one of the box's three face normals. A side that landed flat on the table is a second one: its
normal is the table's normal seen from G at the landing. The base is then the third pair, normal to
both; of its two faces the one farther from G goes down, so that the fingers stay clear of the
table, and the weighed centre of mass c says which that is (the base lies at the far end of c).
"""

from __future__ import annotations

import numpy as np

GRASP_AXIS_G = np.array([0.0, 1.0, 0.0])  # the pads' normal in G (the fingers close along y_G)
MAX_SKEW = np.radians(20.0)  # rad a landed side's normal may be off perpendicular to the grasp axis


def base_normal(up_G: np.ndarray, c_G: np.ndarray, grasp_axis_G: np.ndarray = GRASP_AXIS_G,
                max_skew: float = MAX_SKEW) -> np.ndarray | None:
    """The placing normal z_p (G, unit: from the base into the object) of a box whose side landed
    with the table's normal ``up_G`` (G) and whose centre of mass is ``c_G`` (G, m): the axis normal
    to the grasp axis and to the landed side, pointing away from the far end of c (so
    ``c_G @ z_p <= 0``). None where the landed face is not normal to the pads within ``max_skew``
    (not a side of a box held by two faces)."""
    a = np.asarray(grasp_axis_G, dtype=float)
    a = a / np.linalg.norm(a)
    u = np.asarray(up_G, dtype=float)
    u = u / np.linalg.norm(u)
    b = np.cross(a, u)
    s = float(np.linalg.norm(b))  # sin of the angle between the grasp axis and the landed normal
    if s < np.cos(max_skew):
        return None
    b /= s
    return -b if float(np.asarray(c_G, dtype=float) @ b) >= 0.0 else b


def turning_radius(c_G: np.ndarray, along: float, across: float, grasp_axis_G: np.ndarray = GRASP_AXIS_G) -> float:
    """m from the grasp axis through G that the box reaches at most while it turns about that axis:
    c's distance from the axis plus half the diagonal of its section normal to the axis (``along``
    the landed face, ``across`` it, m)."""
    a = np.asarray(grasp_axis_G, dtype=float)
    a = a / np.linalg.norm(a)
    c = np.asarray(c_G, dtype=float)
    return float(np.linalg.norm(c - (c @ a) * a) + 0.5 * np.hypot(along, across))
