"""Sensor profiles: the single owner of the tactile pads' geometry and value range.

A profile is a YAML file (built in: ``estimators/sensors/<name>.yaml``) with four sections:

``layout``
    ``rows``, ``columns`` (taxels per pad), ``pitch`` (m, centre to centre), and the G axis along
    which the row and the column index increase, per pad: ``row_axis: {left: -z, right: -z}``,
    ``column_axis: {left: +x, right: -x}`` (one of ``+x``, ``-x``, ``+z``, ``-z``; a row axis and
    the column axis of the same pad must be perpendicular). The sensing area is centred on the pad
    frame (the finger link's contact surface), optionally shifted by ``centre: [x, z]`` (m, in G).
``normalisation``
    ``raw_max`` (e.g. 4095 for 12 bits) and ``inverted`` (true when the driver reports ``raw_max``
    for no load, as the Myrmex readout does): value = 1 - raw/raw_max (or raw/raw_max).
``model``, ``randomisation``
    parameters of the simulated pad and the ranges of domain randomisation. They belong to the
    simulator (``sim_harness.pad_model``), which validates them; this room keeps them as data.

Tactile observations are float32 ``(2, rows, columns)``: channel 0 the left pad, 1 the right pad.
:meth:`PadLayout.canonical` turns one pad's image into the canonical view shared by both pads
(row index along -z_G, so row 0 is at the fingertips; column index along +x_G); line fits work in it.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from estimators.yaml_input import YamlInputError, load_yaml_mapping

DEFAULT_SENSOR = "myrmex_16x16"
PADS = ("left", "right")
AXES = ("+x", "-x", "+z", "-z")
_SECTIONS = {"name", "description", "layout", "normalisation", "model", "randomisation"}
_LAYOUT_KEYS = {"rows", "columns", "pitch", "row_axis", "column_axis", "centre"}


class SensorProfileError(ValueError):
    """A sensor profile is missing or invalid; the message names the file and the field."""


@dataclass(frozen=True)
class PadLayout:
    """Taxel grid of both pads. ``row_axis[i]``/``column_axis[i]``: G axis along which pad i's row
    and column indices increase; ``centre``: (x, z) of the grid centre in the pad frame (m)."""

    rows: int
    columns: int
    pitch: float
    row_axis: tuple[str, str] = ("-z", "-z")
    column_axis: tuple[str, str] = ("+x", "-x")
    centre: tuple[float, float] = (0.0, 0.0)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape of a tactile observation: (2, rows, columns)."""
        return (2, self.rows, self.columns)

    @property
    def taxels(self) -> int:
        return self.rows * self.columns

    def taxel_xz(self, pad: int) -> tuple[np.ndarray, np.ndarray]:
        """(x_G, z_G) of every taxel centre of pad ``pad`` (0 left, 1 right), each (rows, columns), m."""
        r = np.arange(self.rows, dtype=float) - (self.rows - 1) / 2
        c = np.arange(self.columns, dtype=float) - (self.columns - 1) / 2
        R, C = np.meshgrid(r, c, indexing="ij")
        coords = {"x": np.zeros_like(R), "z": np.zeros_like(R)}
        for grid, axis in ((R, self.row_axis[pad]), (C, self.column_axis[pad])):
            sign = 1.0 if axis[0] == "+" else -1.0
            coords[axis[1]] = sign * grid * self.pitch
        return coords["x"] + self.centre[0], coords["z"] + self.centre[1]

    def canonical(self, image: np.ndarray, pad: int) -> np.ndarray:
        """One pad's image (rows, columns) in the canonical view: axis 0 along -z_G (index 0 at
        the fingertips), axis 1 along +x_G. Both pads' canonical images overlay point by point."""
        img = np.asarray(image)
        if self.row_axis[pad][1] == "x":  # rows run along x: make axis 0 the z axis
            img = img.T
            z_axis, x_axis = self.column_axis[pad], self.row_axis[pad]
        else:
            z_axis, x_axis = self.row_axis[pad], self.column_axis[pad]
        if z_axis == "+z":
            img = img[::-1, :]
        if x_axis == "-x":
            img = img[:, ::-1]
        return img

    def canonical_xz(self) -> tuple[np.ndarray, np.ndarray]:
        """(x_G, z_G) of the canonical view's taxel centres (the left pad's, shifted by ``centre``)."""
        x, z = self.taxel_xz(0)
        return self.canonical(x, 0), self.canonical(z, 0)

    def merge(self, tactile: np.ndarray) -> np.ndarray:
        """(left + right) / 2 in the canonical view: the line baselines' input."""
        t = np.asarray(tactile, dtype=float)
        return (self.canonical(t[0], 0) + self.canonical(t[1], 1)) / 2.0

    def as_dict(self) -> dict:
        return {
            "rows": self.rows, "columns": self.columns, "pitch": self.pitch,
            "row_axis": dict(zip(PADS, self.row_axis, strict=True)),
            "column_axis": dict(zip(PADS, self.column_axis, strict=True)), "centre": list(self.centre),
        }


@dataclass(frozen=True)
class SensorProfile:
    """A tactile sensor: layout, normalisation, and the simulator's model parameters (as data)."""

    name: str
    layout: PadLayout
    raw_max: int = 4095
    inverted: bool = True
    description: str = ""
    model: Mapping = field(default_factory=dict)
    randomisation: Mapping = field(default_factory=dict)
    source: str = ""

    def normalise(self, raw: np.ndarray) -> np.ndarray:
        """Raw driver counts -> float32 values in [0, 1] (1 = the taxel's full scale)."""
        v = np.asarray(raw, dtype=float) / self.raw_max
        return np.clip(1.0 - v if self.inverted else v, 0.0, 1.0).astype(np.float32)

    def fingerprint(self) -> dict:
        """What a model file records about the sensor it was trained for (layout + value range)."""
        return {"name": self.name, "layout": self.layout.as_dict(), "raw_max": self.raw_max, "inverted": self.inverted}

    def layout_id(self) -> str:
        """Short hash of the layout: two profiles with the same id produce comparable images."""
        text = json.dumps(self.layout.as_dict(), sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:10]


def _axis_pair(value, where: str, key: str) -> tuple[str, str]:
    if isinstance(value, str):
        value = {"left": value, "right": value}
    if not isinstance(value, Mapping) or set(value) != set(PADS):
        raise SensorProfileError(f"{where}: field 'layout.{key}' must be an axis or a mapping with 'left' and 'right'")
    out = tuple(str(value[p]) for p in PADS)
    for a in out:
        if a not in AXES:
            raise SensorProfileError(f"{where}: field 'layout.{key}': axis must be one of {AXES}, got {a!r}")
    return out  # type: ignore[return-value]


def _positive_int(d: Mapping, key: str, where: str, hi: int) -> int:
    v = d.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or not (1 <= v <= hi):
        raise SensorProfileError(f"{where}: field 'layout.{key}' must be an integer in [1, {hi}], got {v!r}")
    return v


def parse_layout(d: Mapping, where: str) -> PadLayout:
    if not isinstance(d, Mapping):
        raise SensorProfileError(f"{where}: field 'layout' must be a mapping")
    extra = sorted(set(d) - _LAYOUT_KEYS)
    if extra:
        raise SensorProfileError(f"{where}: unknown field(s) {['layout.' + e for e in extra]}; known: {sorted(_LAYOUT_KEYS)}")
    rows = _positive_int(d, "rows", where, 256)
    cols = _positive_int(d, "columns", where, 256)
    pitch = d.get("pitch")
    if isinstance(pitch, bool) or not isinstance(pitch, int | float) or not (1e-4 <= pitch <= 0.05):
        raise SensorProfileError(f"{where}: field 'layout.pitch' must be a number in [0.0001, 0.05] m, got {pitch!r}")
    row_axis = _axis_pair(d.get("row_axis", "-z"), where, "row_axis")
    col_axis = _axis_pair(d.get("column_axis", {"left": "+x", "right": "-x"}), where, "column_axis")
    for i, p in enumerate(PADS):
        if row_axis[i][1] == col_axis[i][1]:
            raise SensorProfileError(f"{where}: layout of the {p} pad: row and column axes must be perpendicular")
    centre = d.get("centre", [0.0, 0.0])
    if not isinstance(centre, list | tuple) or len(centre) != 2 or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) and abs(v) < 0.1 for v in centre
    ):
        raise SensorProfileError(f"{where}: field 'layout.centre' must be two numbers [x, z] in m (|v| < 0.1)")
    return PadLayout(rows, cols, float(pitch), row_axis, col_axis, (float(centre[0]), float(centre[1])))


def parse_profile(doc: Mapping, where: str) -> SensorProfile:
    if not isinstance(doc, Mapping):
        raise SensorProfileError(f"{where}: a sensor profile must be a mapping")
    extra = sorted(set(doc) - _SECTIONS)
    if extra:
        raise SensorProfileError(f"{where}: unknown field(s) {extra}; known: {sorted(_SECTIONS)}")
    name = doc.get("name")
    if not isinstance(name, str) or not name.strip():
        raise SensorProfileError(f"{where}: missing or empty field 'name'")
    if "layout" not in doc:
        raise SensorProfileError(f"{where}: missing field 'layout'")
    layout = parse_layout(doc["layout"], where)
    norm = doc.get("normalisation", {})
    if not isinstance(norm, Mapping) or set(norm) - {"raw_max", "inverted"}:
        raise SensorProfileError(f"{where}: field 'normalisation' must be a mapping with 'raw_max' and 'inverted'")
    raw_max = norm.get("raw_max", 4095)
    if isinstance(raw_max, bool) or not isinstance(raw_max, int) or not (1 <= raw_max <= 2**24):
        raise SensorProfileError(f"{where}: field 'normalisation.raw_max' must be an integer in [1, 2^24], got {raw_max!r}")
    inverted = norm.get("inverted", True)
    if not isinstance(inverted, bool):
        raise SensorProfileError(f"{where}: field 'normalisation.inverted' must be true or false")
    for sec in ("model", "randomisation"):
        if not isinstance(doc.get(sec, {}), Mapping):
            raise SensorProfileError(f"{where}: field '{sec}' must be a mapping")
    return SensorProfile(
        name.strip(), layout, raw_max, inverted, str(doc.get("description", "")),
        dict(doc.get("model", {})), dict(doc.get("randomisation", {})), where,
    )


def builtin_sensors() -> list[str]:
    """Names of the profiles shipped in ``estimators/sensors``."""
    folder = resources.files("estimators") / "sensors"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


_CACHE: dict[str, SensorProfile] = {}


def load_sensor_profile(name_or_path: str | Path | None = None) -> SensorProfile:
    """A built-in profile by name (default ``myrmex_16x16``) or a YAML file by path."""
    key = str(name_or_path or DEFAULT_SENSOR)
    if key in _CACHE:
        return _CACHE[key]
    if key.endswith((".yaml", ".yml")) or "/" in key:
        path, where = Path(key), key
    else:
        if key not in builtin_sensors():
            raise SensorProfileError(f"unknown sensor profile {key!r}; built in: {', '.join(builtin_sensors())} (or give a .yaml path)")
        path, where = Path(str(resources.files("estimators") / "sensors" / f"{key}.yaml")), f"{key}.yaml"
    try:
        doc = load_yaml_mapping(path)
    except YamlInputError as exc:
        raise SensorProfileError(str(exc)) from exc
    prof = parse_profile(doc, where)
    _CACHE[key] = prof
    return prof


def default_layout() -> PadLayout:
    return load_sensor_profile().layout
