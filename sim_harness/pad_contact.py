"""From contact geometry to per-taxel forces (N): where on the pad the contact force goes.

Input is a :class:`ContactSnapshot` taken from the physics (pad poses, the object's pose and
primitives, the pads' contact forces). Two models:

* :class:`WinklerContact` (realistic, the default): the pad's sensing plane is misaligned against
  the finger by a small fixed tilt plus a per-grasp random part (an adapter, finger compliance);
  its compliant layer is a Winkler foundation of ``taxel_stiffness`` N/m per taxel, locally
  stiffened near the object's face boundary by the object's :class:`~sim_harness.materials.Material`.
  The indentation depth is solved so that the layer carries exactly the pad's load, so contact
  area and peak pressure follow from force, stiffness and geometry.
* :class:`IdealContact` (``--sensor ideal``): the first model of this project: the gap becomes a
  virtual indentation ``max(0, compliance - gap)`` on a perfectly aligned pad, scaled to the load.

Both add the shear crosstalk: the foam reads ``shear_crosstalk`` of the pads' *net* tangential load
as pressure (it makes a table contact visible while the grip force is held). pybullet's per-pad
friction forces also carry internal forces that wind up between the pads (measured 3 -> 11 N per
pad over 8 s of arm motion with a 1 N object), which a real foam would not feel.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from estimators.sensor_profile import PadLayout
from motion.rotation import axis_angle
from sim_harness.materials import Material
from sim_harness.pad_geometry import Primitive, pad_points, ray_hits

RayCast = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class ContactSnapshot:
    """Physics state the pad models need, in W. ``pads[i]`` = (R_WP, p_WP) of pad i's frame;
    ``normal_force`` (2,) N and ``tangential_force`` (2, 3) N per pad; ``cast`` intersects rays (origins (3, N))
    with a mesh/URDF object (then ``primitives`` is empty and edge distances are unknown)."""

    pads: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    normal_force: np.ndarray
    tangential_force: np.ndarray
    R_WO: np.ndarray | None = None
    p_WO: np.ndarray | None = None
    primitives: list[Primitive] = field(default_factory=list)
    material: Material | None = None
    cast: RayCast | None = None

    def pad_loads(self, shear_crosstalk: float) -> np.ndarray:
        """Load each pad carries (N): its normal force plus its share of the net shear crosstalk."""
        touching = self.normal_force > 0.0
        shear = shear_crosstalk * float(np.linalg.norm(self.tangential_force.sum(axis=0))) / max(1, int(touching.sum()))
        return np.where(touching, self.normal_force + shear, 0.0)

    def hits(self, origins: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(gap, edge distance) per ray (m) for ray origins (3, N) and one direction (3,), in W."""
        if self.primitives:
            return ray_hits(origins, direction, self.R_WO, self.p_WO, self.primitives)
        if self.cast is not None:
            return self.cast(origins, direction)
        return np.full(origins.shape[1], np.inf), np.full(origins.shape[1], np.inf)


def _inward(pad: int) -> np.ndarray:
    """Inward normal of pad ``pad`` in its own frame: the left pad looks along -y_G, the right along +y_G."""
    return np.array([0.0, -1.0 if pad == 0 else 1.0, 0.0])


class _RayModel:
    def __init__(self, layout: PadLayout, supersample: int):
        self.layout = layout
        self.k = supersample
        self._pts = [np.ascontiguousarray(pad_points(layout, i, supersample).T) for i in (0, 1)]  # (3, N)

    def _rays(self, snap: ContactSnapshot, pad: int, R_tilt: np.ndarray | None = None):
        """(ray origins (3, N) in W, direction (3,) in W) of pad ``pad``'s rays."""
        R, t = snap.pads[pad]
        Rp = R if R_tilt is None else R @ R_tilt
        return t[:, None] + Rp @ self._pts[pad], Rp @ _inward(pad)

    def _per_taxel(self, per_ray: np.ndarray) -> np.ndarray:
        return per_ray.reshape(self.layout.rows, self.layout.columns, self.k * self.k)


class IdealContact(_RayModel):
    """Aligned pad, virtual indentation ``max(0, compliance - gap)`` (capped at 3x), scaled to the load."""

    def __init__(self, layout: PadLayout, compliance: float = 1e-3, supersample: int = 4, shear_crosstalk: float = 0.3):
        super().__init__(layout, supersample)
        self.compliance, self.shear_crosstalk = compliance, shear_crosstalk

    def new_grasp(self, rng: np.random.Generator) -> None:
        """Nothing varies per grasp in the ideal model."""

    def forces(self, snap: ContactSnapshot) -> np.ndarray:
        out = np.zeros(self.layout.shape)
        loads = snap.pad_loads(self.shear_crosstalk)
        for i in (0, 1):
            if loads[i] <= 0:
                continue
            gap, _ = snap.hits(*self._rays(snap, i))
            ind = self._per_taxel(np.clip(self.compliance - gap, 0.0, 3.0 * self.compliance)).mean(axis=2)
            s = float(ind.sum())
            if s > 0:
                out[i] = ind * (loads[i] / s)
        return out


WINKLER_PROBE = 64  # rays whose gaps bound the indentation depth before the sort (a speed setting only)
WINKLER_STRIDE = 4  # the probe is drawn from every 4th ray (a speed setting only: 1.3x faster solve, same forces)


def _depth_bound(g: np.ndarray, k_of: Callable[[np.ndarray], np.ndarray], load: float) -> float:
    """An upper bound (m) on the Winkler depth delta for gaps ``g`` (+inf for misses, more than
    WINKLER_PROBE finite), ``k_of(rays)`` the stiffness of rays: for any set M of rays with finite
    gaps, delta <= max(max_M g, (load + sum_M k g) / sum_M k), since above every gap of M those
    rays alone carry sum_M k (delta - g) <= load. M: the WINKLER_PROBE smallest gaps of every
    WINKLER_STRIDE-th ray (of all rays if those have too few hits): nearly as tight as the
    smallest of all, and a quarter of the partition's work. Widened by a relative 1e-9 against rounding."""
    stride = WINKLER_STRIDE if np.count_nonzero(g[::WINKLER_STRIDE] < np.inf) >= WINKLER_PROBE else 1
    m = np.argpartition(g[::stride], WINKLER_PROBE - 1)[:WINKLER_PROBE] * stride
    gm, km = g[m], k_of(m)
    bound = max(float(gm.max()), (load + float((km * gm).sum())) / float(km.sum()))
    return bound + 1e-9 * abs(bound) + 1e-15


def winkler_forces(gap: np.ndarray, stiffness: np.ndarray | Callable[[np.ndarray], np.ndarray], load: float) -> np.ndarray:
    """Per-ray forces of a Winkler layer: f = k * max(0, delta - gap) with the depth delta chosen so
    that sum(f) = load. Exact: the total force is piecewise linear in delta (gaps sorted). Only
    gaps up to a bound on delta (``_depth_bound``) are sorted: a ray beyond it carries nothing and
    the total force at its gap already exceeds the load, so the solve is the same without it.
    ``stiffness``: per ray (N/m), or a function of ray indices giving theirs (then only the rays
    the solve needs are evaluated)."""
    k_of = stiffness.__getitem__ if isinstance(stiffness, np.ndarray) else stiffness
    finite = np.isfinite(gap)
    cand = np.flatnonzero(finite)
    out = np.zeros(len(gap))
    if load <= 0 or len(cand) == 0:
        return out
    g = np.where(finite, gap, np.inf)
    if len(cand) > WINKLER_PROBE:
        cand = np.flatnonzero(g <= _depth_bound(g, k_of, load))
    order = cand[np.argsort(g[cand])]
    gs, ks = g[order], k_of(order)
    cum_k, cum_kg = np.cumsum(ks), np.cumsum(ks * gs)
    at_gap = cum_k * gs - cum_kg  # total force when delta reaches each sorted gap
    i = max(int(np.searchsorted(at_gap, load)) - 1, 0)
    delta = (load + cum_kg[i]) / cum_k[i]
    out[order] = np.maximum(0.0, delta - gs) * ks  # every other ray lies beyond delta
    return out


class WinklerContact(_RayModel):
    """Misaligned pad on a Winkler layer, stiffened at object face edges (see the module docstring).

    ``misalignment``: per pad (tilt about x, tilt about z) of the sensing plane, rad;
    ``misalignment_random``: std (rad) of a per-grasp tilt added to both axes of both pads."""

    def __init__(
        self, layout: PadLayout, misalignment: np.ndarray, misalignment_random: float, taxel_stiffness: float,
        supersample: int = 4, shear_crosstalk: float = 0.3,
    ):
        super().__init__(layout, supersample)
        self.misalignment = np.asarray(misalignment, dtype=float).reshape(2, 2)
        self.misalignment_random = float(misalignment_random)
        self.taxel_stiffness = float(taxel_stiffness)
        self.shear_crosstalk = shear_crosstalk
        self._grasp_tilt = np.zeros((2, 2))
        self._tilts = [self._rotation(i) for i in (0, 1)]

    def _rotation(self, pad: int) -> np.ndarray:
        ax, az = self.misalignment[pad] + self._grasp_tilt[pad]
        return axis_angle([1.0, 0.0, 0.0], ax) @ axis_angle([0.0, 0.0, 1.0], az)

    def new_grasp(self, rng: np.random.Generator) -> None:
        """Draw the per-grasp part of the misalignment (call once per grasp)."""
        self._grasp_tilt = self.misalignment_random * rng.standard_normal((2, 2))
        self._tilts = [self._rotation(i) for i in (0, 1)]

    def forces(self, snap: ContactSnapshot) -> np.ndarray:
        out = np.zeros(self.layout.shape)
        loads = snap.pad_loads(self.shear_crosstalk)
        k_ray = self.taxel_stiffness / (self.k * self.k)
        mat = snap.material
        for i in (0, 1):
            if loads[i] <= 0:
                continue
            gap, edge = snap.hits(*self._rays(snap, i, self._tilts[i]))
            out[i] = self._per_taxel(winkler_forces(gap, self._stiffness(edge, mat, k_ray), float(loads[i]))).sum(axis=2)
        return out

    @staticmethod
    def _stiffness(edge: np.ndarray, mat: Material | None, k_ray: float) -> Callable[[np.ndarray], np.ndarray]:
        """Stiffness (N/m) of rays by index: ``k_ray``, stiffened near a face edge by the material
        (a ray without a face edge, distance +inf, gets exp(-inf) = 0: exactly ``k_ray``)."""
        if mat is None or mat.edge_gain <= 0:
            return lambda rays: np.full(len(rays), k_ray)
        return lambda rays: k_ray * (1.0 + mat.edge_gain * np.exp(-edge[rays] / mat.edge_length))
