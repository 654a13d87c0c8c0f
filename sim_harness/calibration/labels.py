"""What the recordings' tracker and joint states say about the object's axis in the hand.

For every tracker sample: R^G_obj = (R^base_G)^T R^base_obj, with R^base_G from forward kinematics
of the robot profile's model (TIAGo: base_link -> our G, whose axes follow wrist_ft_tool_link as on
our gripper) at the nearest joint state, and R^base_obj the tracker's ``base_link -> object``.

Two checks decide whether those are labels. (1) Within a recording the object does not move in the
hand, so each tracker axis must stay fixed in G (``spread_deg``). (2) Across recordings one axis of a
rigidly squeezed box lies along the closing direction: ``grasp_misfit_deg`` is, for the best fixed
closing direction c (searched over the sphere), the worst recording's angle between c and its
nearest tracker axis. A misfit of tens of degrees means that the tracker's object frame is not
attached consistently to the object (AprilTag pose ambiguity, a recalibrated reference) or that
G is not where we assume: then the tracker cannot label the recordings.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from motion.kinematics import RobotModel
from sim_harness.calibration.real_data import Recording

TRUSTED_SPREAD_DEG = 2.0
TRUSTED_MISFIT_DEG = 10.0


def _quat_R(q) -> np.ndarray:
    x, y, z, w = (float(v) for v in q)
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


def object_in_G(rec: Recording, model: RobotModel, base_frame: str = "base_link") -> np.ndarray:
    """(K, 3, 3) tracker object frames expressed in G, one per tracker sample."""
    fid = model.model.getFrameId(base_frame)
    if fid >= model.model.nframes:
        raise ValueError(f"frame {base_frame!r} not in the robot model")
    idx = [rec.joint_names.index(n) for n in model.joint_names]
    out = []
    for k, t in enumerate(rec.t_object):
        j = int(np.argmin(np.abs(rec.t_joints - t)))
        q = np.asarray(rec.joint_positions[j, idx], dtype=float)
        pin.framesForwardKinematics(model.model, model.data, q)
        R_WB = model.data.oMf[fid].rotation
        R_WG = model.data.oMf[model.tcp_id].rotation
        out.append((R_WB.T @ R_WG).T @ _quat_R(rec.object_quat_xyzw[k]))
    return np.array(out)


def _fibonacci(n: int = 20000) -> np.ndarray:
    k = np.arange(n) + 0.5
    phi, th = np.arccos(1 - 2 * k / n), np.pi * (1 + 5**0.5) * k
    return np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)


def label_report(recs: Sequence[Recording], model: RobotModel) -> dict:
    frames = [object_in_G(r, model) for r in recs]
    spread = [
        [float(np.degrees(np.arccos(np.clip((F[:, :, a] * F[0, :, a]).sum(1), -1, 1))).max()) for a in range(3)] for F in frames
    ]
    mid = np.array([F[len(F) // 2] for F in frames])  # (N, 3, 3)
    C = _fibonacci()
    dots = np.abs(np.einsum("nc,ica->nia", C, mid))  # direction, recording, axis
    worst = np.degrees(np.arccos(np.clip(dots.max(axis=2), 0, 1))).max(axis=1)
    j = int(np.argmin(worst))
    per_rec = np.degrees(np.arccos(np.clip(dots[j].max(axis=1), 0, 1)))
    tilt = [float(np.degrees(np.arccos(np.clip(_quat_R(r.object_quat_xyzw[0])[2, 2], -1, 1)))) for r in recs]
    max_spread = float(np.max(spread))
    trusted = max_spread <= TRUSTED_SPREAD_DEG and worst[j] <= TRUSTED_MISFIT_DEG
    return {
        "recordings": [r.name for r in recs],
        "spread_deg": spread,
        "median_spread_deg": float(np.median(spread)),
        "max_spread_deg": max_spread,
        "closing_direction_G": C[j].round(3).tolist(),
        "grasp_misfit_deg": float(worst[j]),
        "grasp_misfit_per_recording_deg": per_rec.round(1).tolist(),
        "object_z_from_vertical_deg": tilt,
        "object_angle_rad": [float(r.object_angle[0]) for r in recs],
        "trusted": bool(trusted),
        "verdict": (
            "labels derivable" if trusted else
            f"not derivable: no fixed closing direction puts an object axis along the grasp in every recording "
            f"(best fit {worst[j]:.0f} deg off, trusted at <= {TRUSTED_MISFIT_DEG:.0f}); within recordings the axes "
            f"stay within {np.median(spread):.1f} deg (median), {max_spread:.1f} deg (max)"
        ),
    }
