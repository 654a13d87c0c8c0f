"""The simulated tactile sensor: the sensor profile's ``model`` section -> a :class:`PadSensor`.

``PadModelParams`` lists every parameter of the pad model (contact: :mod:`sim_harness.pad_contact`,
electronics: :mod:`sim_harness.pad_readout`); its values live in the sensor profile YAML, where
each is documented with its source (docs/sensor_model.md). ``randomised`` draws a sensor around
those values from the profile's ``randomisation`` section (domain randomisation for ``collect``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from estimators.sensor_profile import PADS, SensorProfile, load_sensor_profile
from sim_harness.materials import Material
from sim_harness.pad_contact import ContactSnapshot, IdealContact, WinklerContact
from sim_harness.pad_readout import Readout, ReadoutConfig, StuckTaxel


class PadModelError(ValueError):
    """A sensor profile's model or randomisation section is invalid (names the field)."""


@dataclass(frozen=True)
class PadModelParams:
    """All parameters of the simulated pad; units: m, N, N/m, deg, taxels."""

    contact: str = "winkler"  # winkler | ideal
    supersample: int = 4
    shear_crosstalk: float = 0.3
    misalignment_deg: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    misalignment_random_deg: float = 0.0
    taxel_stiffness: float = 2.0e4
    edge_gain_scale: float = 1.0
    compliance: float = 1.0e-3
    transfer: str = "hyperbolic"
    half_scale_force: float = 0.16
    full_scale_force: float = 1.5
    saturation_knee: float = 1.0
    pad_gain: tuple[float, float] = (1.0, 1.0)
    gain_spread: float = 0.08
    crosstalk_sigma: float = 0.0
    offset_fraction: float = 0.0
    offset_range: tuple[float, float] = (0.02, 0.05)
    noise_std: float = 0.0
    noise_relative: float = 0.0
    stuck_taxels: tuple[StuckTaxel, ...] = ()
    dead_fraction: float = 0.0
    bits: int = 12

    def readout(self) -> ReadoutConfig:
        return ReadoutConfig(
            self.transfer, self.half_scale_force, self.full_scale_force, self.saturation_knee, self.pad_gain,
            self.gain_spread, self.crosstalk_sigma, self.offset_fraction, self.offset_range, self.noise_std,
            self.noise_relative, self.stuck_taxels, self.dead_fraction, self.bits,
        )

    def as_dict(self) -> dict:
        d = asdict(self)
        d["stuck_taxels"] = [{"pad": PADS[s.pad], "row": s.row, "column": s.column, "value": s.value} for s in self.stuck_taxels]
        return d


_CHOICES = {"contact": ("winkler", "ideal"), "transfer": ("hyperbolic", "linear")}
_RANGES = {  # (lo, hi) inclusive
    "supersample": (1, 8), "shear_crosstalk": (0, 2), "misalignment_random_deg": (0, 10), "taxel_stiffness": (1.0, 1e8),
    "edge_gain_scale": (0, 10), "compliance": (1e-5, 0.01), "half_scale_force": (1e-3, 100), "full_scale_force": (1e-3, 100),
    "saturation_knee": (0.05, 1), "gain_spread": (0, 0.5), "crosstalk_sigma": (0, 3), "offset_fraction": (0, 0.5),
    "noise_std": (0, 0.2), "noise_relative": (0, 0.5), "dead_fraction": (0, 0.5), "bits": (1, 16),
}


def _number(v, key: str, where: str, integer: bool = False) -> float:
    ok = isinstance(v, int) if integer else isinstance(v, int | float)
    if isinstance(v, bool) or not ok or not np.isfinite(v):
        raise PadModelError(f"{where}: field 'model.{key}' must be {'an integer' if integer else 'a number'}, got {v!r}")
    lo, hi = _RANGES.get(key, (-np.inf, np.inf))
    if not lo <= v <= hi:
        raise PadModelError(f"{where}: field 'model.{key}' must lie in [{lo}, {hi}], got {v}")
    return v


def _per_pad(v, key: str, where: str, width: int):
    if not isinstance(v, Mapping) or set(v) != set(PADS):
        raise PadModelError(f"{where}: field 'model.{key}' must be a mapping with 'left' and 'right'")
    out = []
    for p in PADS:
        x = v[p]
        vals = [x] if width == 1 else x
        if not isinstance(vals, list | tuple) or len(vals) != width:
            raise PadModelError(f"{where}: field 'model.{key}.{p}' must be {width} number(s)")
        nums = tuple(float(_number(e, f"{key}.{p}", where)) for e in vals)
        out.append(nums[0] if width == 1 else nums)
    return tuple(out)


def parse_params(model: Mapping, profile: SensorProfile) -> PadModelParams:
    """Validate a profile's ``model`` section (every error names the field)."""
    where = profile.source or profile.name
    known = {f.name for f in fields(PadModelParams)}
    extra = sorted(set(model) - known)
    if extra:
        raise PadModelError(f"{where}: unknown field(s) {['model.' + e for e in extra]}; known: {sorted(known)}")
    kw: dict = {}
    for key, v in model.items():
        if key in _CHOICES:
            if v not in _CHOICES[key]:
                raise PadModelError(f"{where}: field 'model.{key}' must be one of {_CHOICES[key]}, got {v!r}")
            kw[key] = v
        elif key == "misalignment_deg":
            kw[key] = _per_pad(v, key, where, 2)
        elif key == "pad_gain":
            kw[key] = _per_pad(v, key, where, 1)
        elif key == "offset_range":
            if not isinstance(v, list | tuple) or len(v) != 2 or not 0 <= v[0] <= v[1] <= 1:
                raise PadModelError(f"{where}: field 'model.offset_range' must be [lo, hi] with 0 <= lo <= hi <= 1")
            kw[key] = (float(v[0]), float(v[1]))
        elif key == "stuck_taxels":
            kw[key] = tuple(_stuck(s, i, profile, where) for i, s in enumerate(v or []))
        else:
            kw[key] = _number(v, key, where, integer=key in ("supersample", "bits"))
    return PadModelParams(**kw)


def _stuck(s, i: int, profile: SensorProfile, where: str) -> StuckTaxel:
    lay = profile.layout
    if not isinstance(s, Mapping) or set(s) != {"pad", "row", "column", "value"}:
        raise PadModelError(f"{where}: field 'model.stuck_taxels[{i}]' must have pad, row, column, value")
    if s["pad"] not in PADS:
        raise PadModelError(f"{where}: field 'model.stuck_taxels[{i}].pad' must be left or right")
    r, c, v = s["row"], s["column"], s["value"]
    if not (isinstance(r, int) and 0 <= r < lay.rows and isinstance(c, int) and 0 <= c < lay.columns):
        raise PadModelError(f"{where}: field 'model.stuck_taxels[{i}]': row/column outside the {lay.rows}x{lay.columns} grid")
    if not (isinstance(v, int | float) and 0 <= v <= 1):
        raise PadModelError(f"{where}: field 'model.stuck_taxels[{i}].value' must lie in [0, 1]")
    return StuckTaxel(PADS.index(s["pad"]), r, c, float(v))


class PadSensor:
    """A simulated pair of pads: contact model + readout. ``read(snapshot)`` -> float32 readings."""

    def __init__(self, profile: SensorProfile, params: PadModelParams | None = None, seed: int = 0):
        self.profile = profile
        self.layout = profile.layout
        self.params = params if params is not None else parse_params(profile.model, profile)
        p = self.params
        if p.contact == "winkler":
            self.contact = WinklerContact(
                self.layout, np.radians(np.asarray(p.misalignment_deg)), np.radians(p.misalignment_random_deg),
                p.taxel_stiffness, p.supersample, p.shear_crosstalk,
            )
        else:
            self.contact = IdealContact(self.layout, p.compliance, p.supersample, p.shear_crosstalk)
        self.readout = Readout(p.readout(), self.layout.shape, seed)

    def new_grasp(self, rng: np.random.Generator) -> None:
        self.contact.new_grasp(rng)

    def reseed_noise(self, seed: int) -> None:
        self.readout.reseed_noise(seed)

    def forces(self, snap: ContactSnapshot) -> np.ndarray:
        if snap.material is not None and self.params.edge_gain_scale != 1.0:
            m = snap.material
            snap = replace(snap, material=Material(m.name, m.edge_gain * self.params.edge_gain_scale, m.edge_length))
        return self.contact.forces(snap)

    def read(self, snap: ContactSnapshot) -> np.ndarray:
        return self.readout.read(self.forces(snap))


def sensor(name_or_path: str | None = None, seed: int = 0) -> PadSensor:
    """The simulated sensor of a profile (default: the calibrated Myrmex)."""
    return PadSensor(load_sensor_profile(name_or_path), seed=seed)


# -- domain randomisation ------------------------------------------------------------------------
_RANDOM_KEYS = {
    "misalignment_deg": "+- deg added to each pad's two tilts (uniform)",
    "taxel_stiffness": "[lo, hi] log-uniform factor",
    "half_scale_force": "[lo, hi] log-uniform factor",
    "pad_gain": "[lo, hi] log-uniform factor per pad",
    "edge_gain_scale": "[lo, hi] log-uniform factor",
    "crosstalk_sigma": "[lo, hi] uniform, taxels",
    "offset_fraction": "[lo, hi] uniform",
    "stuck_taxels": "[lo, hi] count of extra stuck taxels at random places",
    "stuck_value": "[lo, hi] their readings",
}


def _pair(rnd: Mapping, key: str, where: str, positive: bool) -> tuple[float, float]:
    v = rnd[key]
    if not isinstance(v, list | tuple) or len(v) != 2 or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v) \
            or v[0] > v[1] or (positive and v[0] <= 0):
        raise PadModelError(f"{where}: field 'randomisation.{key}' must be {_RANDOM_KEYS[key]}")
    return float(v[0]), float(v[1])


def check_randomisation(profile: SensorProfile) -> None:
    where = profile.source or profile.name
    extra = sorted(set(profile.randomisation) - set(_RANDOM_KEYS))
    if extra:
        raise PadModelError(f"{where}: unknown field(s) {['randomisation.' + e for e in extra]}; known: {sorted(_RANDOM_KEYS)}")
    for key in profile.randomisation:
        if key == "misalignment_deg":
            v = profile.randomisation[key]
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v <= 10:
                raise PadModelError(f"{where}: field 'randomisation.misalignment_deg' must be a number in [0, 10]")
        else:
            _pair(profile.randomisation, key, where, key in ("taxel_stiffness", "half_scale_force", "pad_gain", "edge_gain_scale"))


def randomised_params(profile: SensorProfile, rng: np.random.Generator, base: PadModelParams | None = None) -> PadModelParams:
    """Draw pad-model parameters around ``base`` (default: the profile's) from its ``randomisation``."""
    check_randomisation(profile)
    base = base if base is not None else parse_params(profile.model, profile)
    rnd = profile.randomisation
    where = profile.source or profile.name
    kw: dict = {}

    def logu(key):
        lo, hi = _pair(rnd, key, where, True)
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))

    if "misalignment_deg" in rnd:
        m = float(rnd["misalignment_deg"])
        kw["misalignment_deg"] = tuple(tuple(float(a + rng.uniform(-m, m)) for a in pad) for pad in base.misalignment_deg)
    for key in ("taxel_stiffness", "half_scale_force", "edge_gain_scale"):
        if key in rnd:
            kw[key] = getattr(base, key) * logu(key)
    if "pad_gain" in rnd:
        kw["pad_gain"] = tuple(float(np.clip(g * logu("pad_gain"), 0.05, 1.5)) for g in base.pad_gain)
    for key in ("crosstalk_sigma", "offset_fraction"):
        if key in rnd:
            kw[key] = float(rng.uniform(*_pair(rnd, key, where, False)))
    if "stuck_taxels" in rnd:
        lo, hi = _pair(rnd, "stuck_taxels", where, False)
        vlo, vhi = _pair(rnd, "stuck_value", where, False) if "stuck_value" in rnd else (0.3, 0.9)
        n = int(rng.integers(int(lo), int(hi) + 1))
        lay = profile.layout
        extra = tuple(
            StuckTaxel(int(rng.integers(2)), int(rng.integers(lay.rows)), int(rng.integers(lay.columns)), float(rng.uniform(vlo, vhi)))
            for _ in range(n)
        )
        kw["stuck_taxels"] = base.stuck_taxels + extra
    return replace(base, **kw)


def randomised_sensor(profile: SensorProfile, rng: np.random.Generator) -> PadSensor:
    """A sensor drawn around the profile's calibrated values, with its own gains and offsets."""
    return PadSensor(profile, randomised_params(profile, rng), seed=int(rng.integers(2**31)))
