"""Shape domain randomisation for data collection: primitives of random size, mass and material.

The paper trains on two 3D-printed primitives (a cylinder and a cuboid). A group of hand-overs
(one arm pose, ten in-hand poses) may instead hold a *variant* of its primitive: the same shape
family (cylinder or box) with its dimensions, mass, friction and face material drawn afresh. The
ranges come from the hardware, not from any evaluation object: the squeezed width spans what the
gripper can hold (from ``MIN_WIDTH`` to its opening less the grasp margin and ``WIDTH_MARGIN``), the
face width along the pads and the height span a household range wider than a pad (16 x 5 mm) so
that the face's edges are sometimes on the pad and sometimes beyond it. Units: m, kg.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim_harness.materials import materials
from sim_harness.objects import SHAPES, ObjectSpec

MIN_WIDTH = 0.025  # m: narrowest squeezed width drawn (a thinner object barely lights the pads)
WIDTH_MARGIN = 0.005  # m: kept free of the gripper's full opening beyond the grasp margin
FACE_WIDTH = (0.025, 0.17)  # m: a box face's width in the pads' plane (x_O)
HEIGHT = (0.08, 0.24)  # m: along the placing axis z_O
MASS = (0.04, 0.35)  # kg
FRICTION = (0.7, 1.0)


@dataclass(frozen=True)
class ShapeDraw:
    """One variant as recorded in a dataset's metadata."""

    size: tuple[float, float, float]
    mass: float
    friction: float
    material: str

    def as_dict(self) -> dict:
        return {"size": [round(v, 5) for v in self.size], "mass": round(self.mass, 4),
                "friction": round(self.friction, 3), "material": self.material}


def draw_variant(spec: ObjectSpec, max_width: float, rng: np.random.Generator) -> tuple[ObjectSpec, ShapeDraw]:
    """A random member of ``spec``'s shape family (cylinder or box) whose squeezed width is at
    most ``max_width`` (m). URDF objects have no family: ValueError."""
    if spec.shape not in SHAPES:
        raise ValueError(f"object {spec.name!r}: shape variation needs a cylinder or a box, not {spec.shape!r}")
    if max_width < MIN_WIDTH:
        raise ValueError(f"shape variation: the gripper holds at most {max_width:.3f} m, below {MIN_WIDTH} m")
    width = float(rng.uniform(MIN_WIDTH, max_width))
    height = float(rng.uniform(*HEIGHT))
    if spec.shape == "cylinder":
        size = (width, width, height)
    else:
        size = (float(rng.uniform(*FACE_WIDTH)), width, height)
    draw = ShapeDraw(size, float(rng.uniform(*MASS)), float(rng.uniform(*FRICTION)),
                     str(rng.choice(sorted(materials()))))
    scale = np.array(size) / np.array(spec.size)  # the placing frame keeps its place relative to the box
    variant = replace(spec, size=size, mass=draw.mass, friction=draw.friction, material=draw.material,
                      placing_xyz=np.asarray(spec.placing_xyz) * scale)
    return variant, draw
