"""Rotation helpers and the paper's corrective rotation (Sec. III-C).

All rotation matrices are 3x3 proper rotations; ``R_AB`` maps vectors in B to A.
"""

from __future__ import annotations

import numpy as np

Z = np.array([0.0, 0.0, 1.0])


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(3)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < 1e-9:
        raise ValueError(f"{name} must be a finite non-zero 3-vector, got {v}")
    return v / n


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` (rad) about ``axis`` (Rodrigues)."""
    a = _unit(axis, "axis")
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def rotation_angle(R: np.ndarray) -> float:
    """The angle (rad, in [0, pi]) of :func:`rotation_to_axis_angle`, without its axis (a few us
    instead of ~25: the trace and clip on floats, the same IEEE operations as numpy's)."""
    c = (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0
    angle = float(np.arccos(min(max(c, -1.0), 1.0)))
    return 0.0 if angle < 1e-9 else angle


def rotation_to_axis_angle(R: np.ndarray) -> tuple[np.ndarray, float]:
    """Inverse of :func:`axis_angle`; angle in [0, pi]. Identity gives axis +z, angle 0."""
    R = np.asarray(R, dtype=float)
    angle = rotation_angle(R)
    if angle == 0.0:
        return Z.copy(), 0.0
    if np.pi - angle < 1e-6:
        # axis from the symmetric part: R = 2 a a^T - I
        M = (R + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(M)))
        a = M[:, i] / np.sqrt(max(M[i, i], 1e-12))
        return a / np.linalg.norm(a), angle
    a = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * np.sin(angle))
    return a / np.linalg.norm(a), angle


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors: bit for bit ``np.cross`` (the same products and differences), at a
    fifth of its cost on single vectors."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def slerp(R0: np.ndarray, R1: np.ndarray, s: float) -> np.ndarray:
    """Geodesic interpolation between rotations, s in [0, 1]."""
    axis, angle = rotation_to_axis_angle(R0.T @ R1)
    return R0 @ axis_angle(axis, s * angle)


def is_rotation(R: np.ndarray, tol: float = 1e-6) -> bool:
    """True for a finite 3x3 proper rotation matrix."""
    R = np.asarray(R)
    return (
        R.shape == (3, 3)
        and bool(np.all(np.isfinite(R)))
        and np.allclose(R.T @ R, np.eye(3), atol=tol)
        and abs(np.linalg.det(R) - 1.0) < tol
    )


def corrective_rotation(z_p_G: np.ndarray, R_WG: np.ndarray) -> np.ndarray:
    """R^G_G': the rotation of the gripper that makes the placing normal meet the table normal.

    z_p_G: the object's placing normal in G (R^G_O' z). R_WG: the gripper orientation in W.
    Following the paper, z_s^G = R^G_W z, axis a = z_p^G x z_s^G, angle = arccos(z_p^G . z_s^G),
    and the new gripper orientation is R^W_G' = R^W_G R^G_G', for which R^W_G' z_p^G = +z_W.
    Parallel vectors give the identity. Antiparallel vectors (object upside down) have no unique
    axis: we turn about the gripper axis most orthogonal to z_p^G (documented choice, stable).
    """
    zp = _unit(z_p_G, "z_p_G")
    R_WG = np.asarray(R_WG, dtype=float)
    zs = R_WG.T @ Z
    c = float(np.clip(zp @ zs, -1.0, 1.0))
    axis = np.cross(zp, zs)
    s = float(np.linalg.norm(axis))
    if s < 1e-9:
        if c > 0.0:
            return np.eye(3)
        e = np.eye(3)[int(np.argmin(np.abs(zp)))]
        axis = np.cross(zp, e)
        return axis_angle(axis, np.pi)
    return axis_angle(axis, float(np.arctan2(s, c)))


def angular_error(R_WG: np.ndarray, R_GO: np.ndarray, z_gt_W: np.ndarray) -> float:
    """The paper's metric: arccos(clip((R^W_G R^G_O' z) . z_gt, -1, 1)) in rad."""
    return normal_error(R_WG, np.asarray(R_GO) @ Z, z_gt_W)


def normal_error(R_WG: np.ndarray, z_p_G: np.ndarray, z_gt_W: np.ndarray) -> float:
    """The same metric from an estimated placing normal ``z_p_G`` in G: the angle (rad) between
    R^W_G z_p_G and the true normal ``z_gt_W`` in W (normalised here)."""
    z_est = np.asarray(R_WG) @ np.asarray(z_p_G)
    return float(np.arccos(np.clip(z_est @ _unit(z_gt_W, "z_gt_W"), -1.0, 1.0)))
