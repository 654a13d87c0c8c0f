"""The real Myrmex recordings (``shared/real_myrmex``, README there) on our taxel layout.

Layout mapping. The recordings store each pad as the row-major 16x16 reshape of the driver's
256-vector. The authors merge them as ``rot90((L + fliplr(R)) / 2, axes=(1, 0))`` (a clockwise
turn) and read that merged image with up = +z_G, right = +x_G. Our canonical view has row 0 at the
fingertips (up = +z_G) and columns along +x_G, so ``left = rot90_cw(L)``; our right pad's columns
run along -x_G, so ``right = fliplr(rot90_cw(fliplr(R))) = rot90_ccw(R)``. A raw taxel (r, c)
lands at (c, 15 - r) on the left pad and at (15 - c, r) on the right; the right pad's stuck corner
raw (15, 15) is our (0, 15). ``tests/test_calibration.py`` checks the mapping with synthetic
images and against the recordings: in the seven recordings whose tracker angle is ~0.9 rad, the
right pad's contact line makes that angle with z_G under this mapping and its complement under
the transposed one. A 180 deg turn of both pads (x -> -x and z -> -z together) leaves every line
and axis unchanged, so the data cannot tell it, and nothing that reads axes depends on it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from estimators.sensor_profile import SensorProfile

FRAMES_BEFORE_CONTACT = 20  # the README's image of a recording: per-taxel median of these


class RealDataError(ValueError):
    """The folder or a recording is missing or not in the documented format."""


def authors_to_ours(left_raw: np.ndarray, right_raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw arrays (..., 16, 16) in the recordings' layout -> (left, right) in ours (no scaling)."""
    return np.rot90(left_raw, -1, axes=(-2, -1)), np.rot90(right_raw, 1, axes=(-2, -1))


@dataclass
class Recording:
    name: str
    left: np.ndarray  # (T, 16, 16) float32 normalised, our layout
    right: np.ndarray
    t_left: np.ndarray
    t_right: np.ndarray
    contact_time: float
    joint_names: list[str]
    joint_positions: np.ndarray
    t_joints: np.ndarray
    object_quat_xyzw: np.ndarray
    t_object: np.ndarray
    object_angle: np.ndarray

    def frames_before_contact(self, n: int = FRAMES_BEFORE_CONTACT) -> np.ndarray:
        """(n, 2, 16, 16): the last n synchronised frame pairs before table contact."""
        il = np.flatnonzero(self.t_left < self.contact_time)[-n:]
        out = []
        for i in il:
            j = int(np.argmin(np.abs(self.t_right - self.t_left[i])))
            out.append(np.stack([self.left[i], self.right[j]]))
        return np.array(out, dtype=np.float32)

    def image(self) -> np.ndarray:
        """(2, 16, 16): per-taxel median of the frames before contact (the README's definition)."""
        f = self.frames_before_contact()
        return np.stack([np.median(f[:, 0], axis=0), np.median(f[:, 1], axis=0)]).astype(np.float32)


def _check_folder(folder: Path) -> None:
    if not folder.is_dir():
        raise RealDataError(f"{folder}: no such folder (expected the real_myrmex recordings)")
    if not (folder / "index.json").is_file():
        raise RealDataError(f"{folder}: no index.json: not a real_myrmex folder")


def load_recordings(folder: str | Path, profile: SensorProfile, include_held_back: bool = True) -> list[Recording]:
    """Every recording listed in ``index.json`` (raw values normalised with ``profile``)."""
    folder = Path(folder)
    _check_folder(folder)
    index = json.loads((folder / "index.json").read_text())
    out = []
    for entry in index:
        if entry.get("held_back") and not include_held_back:
            continue
        path = folder / entry["file"]
        try:
            with np.load(path, allow_pickle=False) as d:
                left, right = authors_to_ours(d["raw_left"], d["raw_right"])
                times = {str(k): float(v) for k, v in d["bag_times"]}
                out.append(Recording(
                    entry["file"], profile.normalise(left), profile.normalise(right), d["t_left"], d["t_right"],
                    times["contactTime"], [str(n) for n in d["joint_names"]], d["joint_positions"], d["t_joints"],
                    d["object_quat_xyzw"], d["t_object"], d["object_angle"],
                ))
        except (OSError, KeyError, ValueError) as exc:
            raise RealDataError(f"{path}: not a real_myrmex recording ({type(exc).__name__}: {exc})") from None
    if not out:
        raise RealDataError(f"{folder}: index.json lists no recordings")
    return out


def load_hold(folder: str | Path) -> np.ndarray:
    """The static hold (T, 2, 16, 16), normalised, in our layout."""
    folder = Path(folder)
    _check_folder(folder)
    with np.load(folder / "object_hold.npz", allow_pickle=False) as d:
        left, right = authors_to_ours(d["left"], d["right"])
    return np.stack([left, right], axis=1).astype(np.float32)
