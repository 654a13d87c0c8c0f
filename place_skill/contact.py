"""Evidence of a table contact (paper Sec. III-C, made safe): force, touch and motion, each
against a free-air reference, and the decision rule that makes them agree.

Per frame the :class:`ContactDetector` reports :class:`Evidence`:

* **force**: the drop of the load the wrist carries (``place_skill.robot.carried_load``; the table
  takes part of it), on a robot with a wrist F/T sensor: more than ``force`` N.
* **touch**: how far each pad's image has moved from its free-air trend (the L1 distance from an
  exponential moving average of the image), in units of that distance's own free-air spread (a
  z-score against the running mean and standard deviation of the distance). A support force from
  below changes the friction load both pads carry, which both read (the foam's shear crosstalk),
  and redistributes the pressure: the pattern changes even where the mean barely does (measured:
  a 7 N contact moved a pad's mean by 1e-4 but its L1 distance 5-fold).
  The pads' largest |z| over the last ``agreement_frames`` frames must add up to twice
  ``threshold``: both pads moving, or one moving strongly while the other is saturated or sees
  its contact change little (the realistic pads react unevenly: one dips while the other rises;
  the sign is not used). The z-score adapts to the sensor: a sparse, saturating pad whose pattern
  wanders in free air needs a larger step than a clean one.
* **stall**: the descent lags behind its command by more than ``stall_error`` m.
* **overload**: the load changed by more than ``force_limit`` N: stop, whatever else is seen.
* **slip**: a pad's reading fell by more than ``slip_fraction`` of its free-air value for two
  frames while no force says "table": the object slides out of the grasp.

The rule (``place_skill.behaviours.descent``): the descent stops at the *first* frame of force
evidence (without F/T: of touch evidence), which keeps the table force low (at 3 cm/s it builds
~3 N per 10 ms tick), then holds still and accepts the contact only if, within ``confirm_time``,
touch agrees with force (without F/T: touch persists, the press changes the pads further, and
the press ends or stalls).
While it holds (``freeze``), touch is measured against the pads' images *just before the stop*
(the mean of ``onset_frames`` frames ending ``agreement_frames`` frames before it), not against the
free-air trend: a pattern that changed earlier in free air (the object shifted in the hand; the
trend does not follow a moved pad) is not evidence of this contact. Without that, the fingertips
meeting the table below a short object confirmed themselves (docs/safety.md, "fingers first").
Without F/T touch itself stops the descent, so the change that stopped it is part of that measure:
there the press must also change the pads beyond the stop frame (``pressed``: the table pushes
back harder as G goes on down; in free air, after a pattern change, nothing does). A
force glitch the pads do not confirm, a noise burst or a spike on the pads that no force
confirms, a single pad: none is a contact. Measurements behind the thresholds: docs/design.md.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ContactConfig:
    threshold: float = 4.0  # free-air standard deviations each pad's mean reading must move
    sigma_floor: float = 5e-5  # smallest standard deviation of a pad's mean reading (absolute)
    sigma_relative_floor: float = 0.003  # ... and relative to the pad's free-air mean
    variability_time_constant: float = 0.3  # s, of the running variance
    agreement_frames: int = 5
    force: float = 0.5  # N
    calibration_samples: int = 20
    drift_time_constant: float = 0.05  # s (0 keeps the references fixed)
    onset_frames: int = 8  # frames averaged into the pre-contact image the held contact is judged against
    slip_fraction: float = 0.3
    stall_error: float = 0.004  # m
    force_limit: float = 15.0  # N
    sample_period: float = 0.01  # s, used for the first frame's time step

    def __post_init__(self):
        if not self.threshold > 0 or not self.sigma_floor > 0 or self.sigma_relative_floor < 0:
            raise ValueError(f"contact threshold and sigma floors must be positive, got {self.threshold}, {self.sigma_floor}")
        if self.calibration_samples < 1 or self.agreement_frames < 1 or self.onset_frames < 1:
            raise ValueError("calibration_samples, agreement_frames and onset_frames must be >= 1")
        if not (0 < self.slip_fraction < 1) or not self.force > 0 or not self.force_limit > self.force:
            raise ValueError("slip_fraction must lie in (0, 1), force > 0 and force_limit > force")
        if self.drift_time_constant < 0 or self.sample_period <= 0:
            raise ValueError("drift_time_constant must be >= 0 and sample_period > 0")


def _l1_distance(img: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Each pad's L1 distance (2,) between a (2, rows, columns) image and a reference image."""
    return np.abs(img - ref).reshape(2, -1).sum(axis=1)


@dataclass(frozen=True)
class Evidence:
    force: bool = False
    touch: bool = False
    stall: bool = False
    overload: bool = False
    slip: bool = False
    calibrated: bool = False
    pressed: bool = False  # while frozen: the pads changed since the stop frame itself (something pushes back)


_EVIDENCE: dict[tuple[bool, ...], Evidence] = {}


def _evidence(*flags: bool) -> Evidence:
    """The Evidence of these flags (in field order), one shared instance per combination: it is
    immutable, and a frame costs less without building one (~2.5 us) each time."""
    e = _EVIDENCE.get(flags)
    if e is None:
        e = _EVIDENCE[flags] = Evidence(*flags)
    return e


class ContactDetector:
    """Feed frames with :meth:`update`. ``freeze()`` stops the references following the signal
    and judges touch against the images just before it (while the descent holds still to confirm
    a contact); ``unfreeze()`` goes back to the free-air trend."""

    def __init__(self, config: ContactConfig = ContactConfig(), has_force: bool = True):
        self.config = config
        self.has_force = has_force
        self.reset()

    def reset(self) -> None:
        self._cal: list[tuple[np.ndarray, float | None, np.ndarray]] = []  # (pad means, load, image) while calibrating
        # per pad, as Python floats (left, right): the free-air mean reading, and the running mean
        # and variance of the L1 distance from the image trend; the properties give arrays
        self._ref: tuple[float, float] | None = None
        self._l1_mean: tuple[float, float] | None = None
        self._l1_var: tuple[float, float] | None = None
        self.image: np.ndarray | None = None  # the free-air image trend
        self.force_reference: float | None = None
        self._t: float | None = None
        self._frame = 0
        self._recent: deque[tuple[float, float]] = deque(maxlen=self.config.agreement_frames)  # the last frames' max(z, 0) per pad
        self._slips = 0
        self.frozen = False
        self._history: list[np.ndarray] = []  # the latest images, for the pre-contact image
        self.onset: np.ndarray | None = None  # the pre-contact image while frozen
        self.at_stop: np.ndarray | None = None  # the image of the frame that stopped the descent
        self._last_change: tuple[float, float] = (0.0, 0.0)
        self._last_z: tuple[float, float] = (0.0, 0.0)
        self.onset_z: np.ndarray | None = None  # z against the pre-contact image while frozen
        self.last_force_change: float | None = None

    @property
    def calibrated(self) -> bool:
        return self._ref is not None

    @property
    def reference(self) -> np.ndarray | None:
        """Each pad's free-air mean reading (2,); None before calibration."""
        return None if self._ref is None else np.array(self._ref)

    @property
    def l1_mean(self) -> np.ndarray | None:
        """Running mean (2,) of each pad's L1 distance from the image trend."""
        return None if self._l1_mean is None else np.array(self._l1_mean)

    @property
    def l1_var(self) -> np.ndarray | None:
        """Running variance (2,) of each pad's L1 distance from the image trend."""
        return None if self._l1_var is None else np.array(self._l1_var)

    @property
    def last_change(self) -> np.ndarray:
        """The last frame's change (2,) of each pad's mean reading against the reference."""
        return np.array(self._last_change)

    @property
    def last_z(self) -> np.ndarray:
        """The last frame's z-score (2,) of each pad against its free-air trend."""
        return np.array(self._last_z)

    def freeze(self) -> None:
        """Hold the references; from the next frame on, touch is the change since just before now."""
        self.frozen = True
        k = self.config.agreement_frames
        before = self._history[:-k] or self._history[:1]  # too few frames since calibrating: the oldest
        self.onset = np.mean(before[-self.config.onset_frames:], axis=0) if before else None
        self.at_stop = self._history[-1] if self._history else None
        self.onset_z = None
        self._recent.clear()

    def unfreeze(self) -> None:
        """Back to free air (the suspected contact vanished): touch against the trend again."""
        self.frozen, self.onset, self.at_stop, self.onset_z = False, None, None, None
        self._recent.clear()

    def describe(self) -> str:
        zs = ", ".join(f"{z:+.1f}" for z in self._last_z)
        if self.onset_z is not None:
            zs += " (since the stop " + ", ".join(f"{z:+.1f}" for z in self.onset_z) + ")"
        f = "" if self.last_force_change is None else f", wrist load {self.last_force_change:+.2f} N"
        return f"pads {zs} sigma{f}"

    def update(self, tactile: np.ndarray, t: float, load: float | None = None, tracking_error: float = 0.0) -> Evidence:
        """One frame: tactile (2, rows, columns), time (s), the wrist's carried load (N, None
        without F/T) and the descent's tracking error (m)."""
        c = self.config
        img = np.asarray(tactile, dtype=float)
        n = img[0].size
        means = img.reshape(2, -1).sum(axis=1) / n  # what .mean(axis=1) computes, without its overhead
        dt = c.sample_period if self._t is None else max(t - self._t, 0.0)
        self._t = t
        if self._ref is None:
            if (dF := self._calibrate(means, load, img)) is not None:  # a load drop while calibrating is force evidence
                return _evidence(dF < -c.force, False, False, abs(dF) > c.force_limit, False, False, False)
            return _evidence(False, False, False, False, False, False, False)
        # per pad in Python floats, written out for the two pads: the same IEEE operations as numpy's
        # on (2,) arrays (+, -, *, /, sqrt, max; squares as products) at a fraction of the per-call
        # cost; the frames are finite (the phases' StreamGuard), so no NaN reaches a max
        m0, m1 = means.tolist()
        (r0, r1), (mu0, mu1), (v0, v1) = self._ref, self._l1_mean, self._l1_var
        d0, d1 = m0 - r0, m1 - r1
        self._last_change = (d0, d1)
        x0, x1 = _l1_distance(img, self.image).tolist()
        f0, f1 = max(c.sigma_floor * n, c.sigma_relative_floor * r0 * n), max(c.sigma_floor * n, c.sigma_relative_floor * r1 * n)
        s0, s1 = math.sqrt(v0 + f0 * f0), math.sqrt(v1 + f1 * f1)
        z0, z1 = (x0 - mu0) / s0, (x1 - mu1) / s1
        self._last_z = (z0, z1)
        dF = None if (load is None or self.force_reference is None) else load - self.force_reference
        self.last_force_change = dF
        self._frame += 1
        pressed = False
        if self.frozen and self.onset is not None:
            mean, sigma = np.array(self._l1_mean), np.array((s0, s1))

            def z(ref_image):  # as last_z, against another reference image
                return (_l1_distance(img, ref_image) - mean) / sigma
            self.onset_z = z(self.onset)
            t0, t1 = self.onset_z.tolist()
            pressed = bool(np.maximum(z(self.at_stop), 0.0).sum() >= 2 * c.threshold)
        else:
            t0, t1 = z0, z1
            self._history = [*self._history[-(c.onset_frames + c.agreement_frames - 1):], img]
        self._recent.append((max(t0, 0.0), max(t1, 0.0)))
        left, right = map(max, zip(*self._recent, strict=True))
        touch = left + right >= 2 * c.threshold
        force = bool(self.has_force and dF is not None and dF < -c.force)
        falling = d0 < -c.slip_fraction * max(r0, c.sigma_floor) or d1 < -c.slip_fraction * max(r1, c.sigma_floor)
        self._slips = self._slips + 1 if (falling and not force) else 0
        if not self.frozen and c.drift_time_constant > 0 and not (z0 > c.threshold or z1 > c.threshold) and not force:
            a = float(1.0 - np.exp(-dt / c.drift_time_constant))
            self._ref = (r0 + a * d0, r1 + a * d1)
            self.image = self.image + a * (img - self.image)
            b = float(1.0 - np.exp(-dt / c.variability_time_constant))
            self._l1_var = (v0 + b * ((x0 - mu0) * (x0 - mu0) - v0), v1 + b * ((x1 - mu1) * (x1 - mu1) - v1))
            self._l1_mean = (mu0 + b * (x0 - mu0), mu1 + b * (x1 - mu1))
            if dF is not None:
                self.force_reference += a * dF
        return _evidence(force, touch, tracking_error > c.stall_error, dF is not None and abs(dF) > c.force_limit,
                         self._slips >= 2, True, pressed)

    def _calibrate(self, means: np.ndarray, load: float | None, img: np.ndarray) -> float | None:
        """Collect a free-air frame; after ``calibration_samples`` of them the references are their
        medians (the image trend per taxel) and the L1 distances' mean and variance. Until then,
        with F/T, the latest load's change against the median of those before it (N, also
        ``last_force_change``), None without two loads."""
        c = self.config
        self._cal.append((means, load, img))
        forces = [f for _, f, _ in self._cal if f is not None]
        if len(self._cal) >= c.calibration_samples:
            cal = np.array([m for m, _, _ in self._cal])
            self._ref = tuple(np.median(cal, axis=0).tolist())
            imgs = np.array([i for _, _, i in self._cal])
            self.image = np.median(imgs, axis=0)
            l1 = np.abs(imgs - self.image).reshape(len(imgs), 2, -1).sum(axis=2)
            self._l1_mean, self._l1_var = tuple(l1.mean(axis=0).tolist()), tuple(l1.var(axis=0).tolist())
            self.force_reference = float(np.median(forces)) if forces else None
        elif self.has_force and len(forces) >= 2:
            self.last_force_change = forces[-1] - float(np.median(forces[:-1]))
            return self.last_force_change
        return None
