"""Object library: the paper's training primitives and unseen household objects, plus user files.

An object file is YAML with a top-level ``objects`` list. Each entry is either a primitive::

    {name: mug, shape: cylinder, radius: 0.04, height: 0.1, mass: 0.3, friction: 0.8, material: glass}
    {name: box, shape: box, size: [sx, sy, sz], mass: 0.2, friction: 1.0, material: cardboard}

or a URDF (its base link is the object frame O)::

    {name: duck, urdf: duck.urdf, mass: 0.1, friction: 0.9, grasp_width: 0.05,
     height: 0.12, placing_frame: {xyz: [0, 0, -0.06], rpy: [0, 0, 0]}}

Frame O: centroid, z_O along the height. The placing frame O' defaults to the bottom face
(xyz [0, 0, -height/2], z_O' = +z_O, pointing into the object). Optional: ``set`` (train|unseen|
user), ``material`` (see ``sim_harness/data/materials.yaml``; default pla), ``spinning_friction``,
``grip_force`` (N), ``placing_frame``. A URDF path is relative to the YAML file and must stay inside
its folder (``allow_outside=True`` lifts that). Errors name the file, the entry and the field, and
never echo long values; YAML aliases are refused (they can expand without bound).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from estimators.yaml_input import YamlInputError, load_yaml_mapping, parse_yaml_mapping, short
from motion.rotation import axis_angle
from sim_harness.materials import materials

SHAPES = ("cylinder", "box")
MAX_SIZE = 0.5  # m: any object dimension; whether it fits a gripper is the robot's question
MAX_MASS = 5.0  # kg
MAX_GRIP = 200.0  # N


class ObjectFileError(ValueError):
    """An object file or entry is invalid; the message names the file, entry and field."""


def _rpy(rpy) -> np.ndarray:
    r, p, y = (float(v) for v in rpy)
    return axis_angle([0, 0, 1], y) @ axis_angle([0, 1, 0], p) @ axis_angle([1, 0, 0], r)


@dataclass(frozen=True)
class ObjectSpec:
    """One object. ``size`` = (sx, sy, sz) extents of its bounding box in O (m)."""

    name: str
    shape: str  # cylinder | box | urdf
    size: tuple[float, float, float]
    mass: float
    friction: float
    spinning_friction: float = 0.01
    grip_force: float = 15.0
    set: str = "user"
    urdf: Path | None = None
    placing_xyz: np.ndarray = field(default_factory=lambda: np.zeros(3))
    placing_R: np.ndarray = field(default_factory=lambda: np.eye(3))
    material: str = "pla"

    @property
    def radius(self) -> float:
        return self.size[0] / 2.0

    @property
    def height(self) -> float:
        return self.size[2]

    @property
    def grasp_width(self) -> float:
        """Extent along the squeezed axis y_O."""
        return self.size[1]

    @property
    def rest_height(self) -> float:
        """Height of O's origin above the surface when standing on the placing face (m)."""
        return float(-(self.placing_R.T @ self.placing_xyz)[2])

    def placing_normal_O(self) -> np.ndarray:
        return self.placing_R[:, 2].copy()


def _num(entry: dict, key: str, where: str, lo: float, hi: float, default=None, open_lo: bool = True) -> float:
    if key not in entry:
        if default is not None:
            return float(default)
        raise ObjectFileError(f"{where}: missing field '{key}'")
    v = entry[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
        raise ObjectFileError(f"{where}: field '{key}' must be a number, got {short(v)}")
    if (v <= lo if open_lo else v < lo) or v > hi:
        if lo == 0 and open_lo and v <= 0:
            raise ObjectFileError(f"{where}: field '{key}' must be positive, got {v}")
        raise ObjectFileError(f"{where}: field '{key}' must lie in {'(' if open_lo else '['}{lo}, {hi}], got {v}")
    return float(v)


_KNOWN = {
    "name", "set", "shape", "radius", "height", "size", "mass", "friction", "urdf", "grasp_width", "placing_frame",
    "spinning_friction", "grip_force", "material",
}


def _urdf_path(entry: dict, where: str, base_dir: Path | None, allow_outside: bool) -> Path:
    raw = entry["urdf"]
    if not isinstance(raw, str) or not raw:
        raise ObjectFileError(f"{where}: field 'urdf' must be a file name, got {short(raw)}")
    urdf = Path(raw)
    if base_dir is not None and not urdf.is_absolute():
        urdf = base_dir / urdf
    if base_dir is not None and not allow_outside and not urdf.resolve().is_relative_to(base_dir.resolve()):
        raise ObjectFileError(f"{where}: field 'urdf': {short(raw)} lies outside the object file's folder")
    if not urdf.is_file():
        raise ObjectFileError(f"{where}: field 'urdf': file {short(str(urdf), 120)} not found")
    head = urdf.read_bytes()[:2048].lstrip()
    if not head.startswith(b"<") or b"<robot" not in urdf.read_bytes()[:200_000]:
        raise ObjectFileError(f"{where}: field 'urdf': {urdf.name} is not a URDF (XML with a <robot> element)")
    return urdf


def _placing_frame(entry: dict, where: str, size) -> tuple[np.ndarray, np.ndarray]:
    xyz, R = np.array([0.0, 0.0, -size[2] / 2]), np.eye(3)
    if "placing_frame" not in entry:
        return xyz, R
    pf = entry["placing_frame"]
    if not isinstance(pf, dict) or set(pf) - {"xyz", "rpy"}:
        raise ObjectFileError(f"{where}: field 'placing_frame' must be a mapping with 'xyz' and/or 'rpy'")
    for k in ("xyz", "rpy"):
        if k in pf:
            v = pf[k]
            if not isinstance(v, list | tuple) or len(v) != 3 or not all(
                isinstance(x, int | float) and not isinstance(x, bool) and np.isfinite(x) and abs(x) <= 10 for x in v
            ):
                raise ObjectFileError(f"{where}: field 'placing_frame.{k}' must be 3 numbers")
    if "xyz" in pf:
        xyz = np.array(pf["xyz"], dtype=float)
        if np.abs(xyz).max() > MAX_SIZE:
            raise ObjectFileError(f"{where}: field 'placing_frame.xyz' lies outside the object")
    if "rpy" in pf:
        R = _rpy(pf["rpy"])
    return xyz, R


def parse_object(entry: dict, where: str, base_dir: Path | None = None, allow_outside: bool = False) -> ObjectSpec:
    """Validate one entry of an object file."""
    if not isinstance(entry, dict):
        raise ObjectFileError(f"{where}: an object must be a mapping, got {type(entry).__name__}")
    name = entry.get("name")
    if not isinstance(name, str) or not name.strip() or len(name) > 64:
        raise ObjectFileError(f"{where}: missing or empty field 'name' (at most 64 characters)")
    where = f"{where} ('{name}')"
    extra = sorted(set(map(str, entry)) - _KNOWN)
    if extra:
        raise ObjectFileError(f"{where}: unknown field(s) {short(extra, 120)}")
    mass = _num(entry, "mass", where, 0, MAX_MASS)
    friction = _num(entry, "friction", where, 0, 3.0)
    spin = _num(entry, "spinning_friction", where, 0, 1.0, default=0.01, open_lo=False)
    grip = _num(entry, "grip_force", where, 0, MAX_GRIP, default=15.0)
    mat = entry.get("material", "pla")
    if mat not in materials():
        raise ObjectFileError(f"{where}: field 'material' must be one of {sorted(materials())}, got {short(mat)}")
    urdf = None
    if "urdf" in entry:
        if "shape" in entry:
            raise ObjectFileError(f"{where}: give either 'shape' or 'urdf', not both")
        urdf = _urdf_path(entry, where, base_dir, allow_outside)
        width = _num(entry, "grasp_width", where, 0, MAX_SIZE)
        height = _num(entry, "height", where, 0, MAX_SIZE)
        size, shape = (width, width, height), "urdf"
    else:
        shape = entry.get("shape")
        if shape not in SHAPES:
            raise ObjectFileError(f"{where}: field 'shape' must be one of {SHAPES} (or give 'urdf'), got {short(shape)}")
        if shape == "cylinder":
            r = _num(entry, "radius", where, 0, MAX_SIZE / 2)
            h = _num(entry, "height", where, 0, MAX_SIZE)
            size = (2 * r, 2 * r, h)
        else:
            s = entry.get("size")
            if not isinstance(s, list | tuple) or len(s) != 3:
                raise ObjectFileError(f"{where}: field 'size' must be a list [sx, sy, sz]")
            size = tuple(_num({"size": v}, "size", where, 0, MAX_SIZE) for v in s)
    xyz, R = _placing_frame(entry, where, size)
    obj_set = entry.get("set", "user")
    if obj_set not in ("train", "unseen", "user"):
        raise ObjectFileError(f"{where}: field 'set' must be train, unseen or user")
    return ObjectSpec(name, shape, size, mass, friction, spin, grip, obj_set, urdf, xyz, R, mat)


def load_objects(path: str | Path | None = None, allow_outside: bool = False) -> dict[str, ObjectSpec]:
    """Objects of a YAML file (default: the built-in library), keyed by name."""
    try:
        if path is None:
            text = resources.files("sim_harness.data").joinpath("objects.yaml").read_text()
            where, base = "objects.yaml", None
            doc = parse_yaml_mapping(text, where)
        else:
            where, base = str(path), Path(path).parent
            doc = load_yaml_mapping(path)
    except YamlInputError as exc:
        raise ObjectFileError(str(exc).replace("no such file", "no such object file")) from None
    if not isinstance(doc.get("objects"), list) or not doc["objects"]:
        raise ObjectFileError(f"{where}: expected a top-level 'objects' list with at least one entry")
    out: dict[str, ObjectSpec] = {}
    for i, e in enumerate(doc["objects"]):
        spec = parse_object(e, f"{where}: objects[{i}]", base, allow_outside)
        if spec.name in out:
            raise ObjectFileError(f"{where}: objects[{i}]: duplicate name '{spec.name}'")
        out[spec.name] = spec
    return out


def select_objects(selector: str) -> list[ObjectSpec]:
    """``train``, ``unseen``, ``all``, a comma list of built-in names, or a YAML path."""
    if selector.endswith((".yaml", ".yml")):
        return list(load_objects(selector).values())
    lib = load_objects()
    if selector in ("train", "unseen"):
        return [o for o in lib.values() if o.set == selector]
    if selector == "all":
        return list(lib.values())
    names = [s.strip() for s in selector.split(",") if s.strip()]
    unknown = [n for n in names if n not in lib]
    if unknown or not names:
        raise ObjectFileError(f"unknown object(s) {short(unknown or selector)}; known: {sorted(lib)}")
    return [lib[n] for n in names]
