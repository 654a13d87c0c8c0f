"""The blackboard ports of PlaceByTouch: which phase reads and writes which key, and the typed
values behind the keys. All keys live under the subtree's namespace (default ``/place_by_touch``).

Parameters (read): ``estimator``, ``contact_threshold``, ``descent_speed``, ``max_travel``,
``retreat_distance``, ``verify_contact``, ``probe_on_low_confidence`` (see ``place_skill.config``).
Outputs (written): ``estimate`` (``estimators.Estimate``), ``observation``
(``estimators.Observation``), ``correction`` (:class:`Correction`), ``contact`` (:class:`Contact`),
``reorientation`` (an ``estimators.Estimate`` from a probe's weighed landing on a side, for
``behaviours.reorient.TurnBaseDown``), ``result`` (:class:`PlaceResult`), ``error`` (``place_skill.errors.Failure``).
``read(namespace, key)`` and ``read_result(namespace)`` are the one way to read them from outside.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import py_trees

from place_skill.config import (
    BLACKBOARD_PARAMETERS as PARAMETERS,  # the owner of the parameter names
)

OUTPUTS = ("estimate", "observation", "correction", "contact", "reorientation", "result", "error")

# phase -> (keys read, keys written); each behaviour registers exactly these
PORTS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "estimate": (PARAMETERS, ("estimate", "observation", "correction", "contact", "reorientation", "result", "error")),
    "align": (("estimate", "max_travel"), ("correction", "result", "error")),
    "lower": (("contact_threshold", "descent_speed", "max_travel", "probe_on_low_confidence", "estimate"), ("contact", "result", "error")),
    "verify": (("verify_contact", "contact_threshold", "descent_speed", "max_travel", "estimate", "contact"),
               ("contact", "correction", "reorientation", "result", "error")),
    "release": (("retreat_distance", "contact_threshold", "contact", "estimate"), ("result", "error")),
    "timeout": ((), ("result", "error")),
    "reorient": (("reorientation",), ("estimate", "reorientation", "result", "error")),
}


@dataclass
class Correction:
    """An alignment: the corrective rotation R^G_G' (3x3), its angle (rad), the path and its length (s)."""

    R_GG: np.ndarray
    angle: float
    path_kind: str
    duration: float
    reason: str = "estimate"  # estimate | contact_tilt


@dataclass
class Contact:
    """A table contact accepted by the contact detector (``place_skill.contact``)."""

    time: float  # s, robot clock
    q: list[float]
    tcp_height: float  # m, z_W of G
    pressure_change: list[float]  # per pad, normalised units
    force_change: float | None  # N, upward change of the wrist force (None without F/T)
    tracking_error: float  # m of the descent axis
    reference: list[float]
    evidence: str  # which evidence agreed
    weight: float | None = None  # N the wrist carried just before the contact (the object's weight)
    free_wrench: list[float] | None = None  # the wrist wrench just before the contact (G axes)
    point: list[float] | None = None  # where the table pushes (W, m; ``place_skill.contact_point``), None without F/T
    pads_agree: bool = True  # False: the wrist's press alone (the release must run its loose-grip test)


PROBE = "probe"  # PlaceResult.strategy: the estimate was refused (or its press not confirmed by the pads,
# Descent._demote); the placing face is found by touch
REORIENTED = "reoriented"  # ... a probe landed a side; placed again with its base turned down (TurnBaseDown)
UNREAD = (PROBE, REORIENTED)  # the strategies whose object the run's estimator could not read


@dataclass
class PlaceResult:
    """The outcome of one run. ``success`` is True only when every check of the release passed."""

    estimator: str
    success: bool = False
    strategy: str = "estimate"  # estimate | probe (contact-based, when the estimate was low_confidence) |
    # reoriented (a probe landed a side; placed again with the base its weighing found turned down)
    z_p_G: list[float] | None = None
    confidence: float | None = None
    estimated_at: float | None = None
    correction_angle: float | None = None
    contact_height: float | None = None
    contact_tilts: list[float] = field(default_factory=list)  # rad turned by each corrective pivot (0: flat)
    corrections: int = 0
    residual_tilt: float | None = None  # rad the last contact still indicates (0 when it was flat)
    touched_table: bool = False
    stay_tilt: float | None = None  # rad of the placing axis re-estimated after the release (0..pi/2) from vertical,
    # or (UNREAD strategies) from the same estimator's axis for the object held before the release
    face_lengths: list[float] | None = None  # m: a probe's landed face along the table, the object across it (weighed)
    reorientations: int = 0  # times a side landing was turned base down and placed again (TurnBaseDown)
    retouch_offset: float | None = None  # m the re-closed fingers stopped narrower than they held the object
    failure_code: str | None = None
    failure_message: str | None = None
    failed_phase: str | None = None
    phase_times: dict[str, list[float]] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def read(namespace: str, key: str):
    """The value of ``<namespace>/<key>`` on the global blackboard, or None."""
    bb = py_trees.blackboard.Blackboard
    name = f"{namespace.rstrip('/')}/{key}"
    return bb.get(name) if bb.exists(name) else None


def read_result(namespace: str) -> PlaceResult | None:
    r = read(namespace, "result")
    return r if isinstance(r, PlaceResult) else None
