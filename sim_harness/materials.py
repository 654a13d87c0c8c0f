"""Object materials and how they press on a pad (``sim_harness/data/materials.yaml``).

A flat face pressed into the pad's compliant layer does not load it evenly: near the face's
boundary the support is stiffer (a rigid punch on an elastic layer concentrates pressure at its
rim; a cardboard face is carried by the box walls at its edges and yields in the middle). The pad
model scales the local stiffness of the layer by ``1 + edge_gain * exp(-d / edge_length)`` at a
hit point ``d`` metres from the face boundary. See the data file for each value's source.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from estimators.yaml_input import parse_yaml_mapping


@dataclass(frozen=True)
class Material:
    name: str
    edge_gain: float  # stiffness increase at the face boundary (dimensionless, >= 0)
    edge_length: float  # m, decay length of that increase
    description: str = ""


@lru_cache(maxsize=1)
def materials() -> dict[str, Material]:
    text = resources.files("sim_harness.data").joinpath("materials.yaml").read_text()
    doc = parse_yaml_mapping(text, "materials.yaml")
    out = {}
    for name, m in doc["materials"].items():
        out[name] = Material(name, float(m["edge_gain"]), float(m["edge_length"]), str(m.get("source", "")))
    return out


def material(name: str) -> Material:
    lib = materials()
    if name not in lib:
        raise KeyError(f"unknown material {name!r}; known: {', '.join(sorted(lib))}")
    return lib[name]
