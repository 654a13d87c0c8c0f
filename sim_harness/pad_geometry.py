"""Geometry of pad contact: rays from the pad surface to the object's primitives.

From every ray origin on a pad (``supersample``^2 per taxel) a ray travels along the pad's
inward normal. For each ray we get the signed gap to the object's first surface (negative where
the soft pybullet pad lets the object penetrate, +inf on a miss) and, where the ray hits, the
distance of the hit point from the boundary of the face it hits (m): the edge of a box face, the
rim of a cylinder's side or cap. The pad model uses that distance for the pressure concentration
at a face's edge. Rays are intersected analytically with cylinders and boxes: by the compiled
loops of ``sim_harness/_pad_rays.c`` where the install built them (a frame's ~8,000 rays cost
numpy ~50 calls per pad, each a few microseconds of overhead), else by ``_box`` / ``_cylinder``
below, the reference those loops follow operation for operation (tested bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimators.sensor_profile import PadLayout

try:
    from sim_harness import _pad_rays
except ImportError:  # built without a C compiler: the numpy reference below
    _pad_rays = None


@dataclass(frozen=True)
class Primitive:
    """A convex piece of an object: kind 'cylinder' (radius, half_height) or 'box' (half extents),
    posed in the object frame O by (R_OP, p_OP)."""

    kind: str
    dims: tuple[float, ...]
    R_OP: np.ndarray
    p_OP: np.ndarray


def pad_points(layout: PadLayout, pad: int, supersample: int) -> np.ndarray:
    """Ray origins on pad ``pad``'s surface in its pad frame (axes = G axes, surface at y = 0),
    (rows * columns * k * k, 3), ordered row-major over taxels, then over sub-samples."""
    k = supersample
    x, z = layout.taxel_xz(pad)
    sub = ((np.arange(k) + 0.5) / k - 0.5) * layout.pitch
    du, dv = np.meshgrid(sub, sub, indexing="ij")  # offsets along the two in-plane G axes
    X = x[:, :, None, None] + du[None, None]
    Z = z[:, :, None, None] + dv[None, None]
    pts = np.stack([X, np.zeros_like(X), Z], axis=-1)
    return pts.reshape(-1, 3)


def _slab(o: np.ndarray, d: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Entry/exit parameters of rays o + t d (scalar direction component d) through |x| <= h."""
    if abs(d) < 1e-12:
        inside = np.abs(o) <= h
        return np.where(inside, -np.inf, np.inf), np.where(inside, np.inf, -np.inf)
    t1 = (-h - o) / d
    t2 = (h - o) / d
    return (t1, t2) if d > 0 else (t2, t1)


def _box(o: np.ndarray, d: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(rays, entry, exit, edge distance at the entry point) for a box of half extents h, with ray
    origins ``o`` (3, N) in the box frame: ``rays`` indexes the rays that hit it, the other three
    are given for those only. The entry face is the first axis whose slab is entered last."""
    tn, tf = _slab(o[0], d[0], h[0])
    face = np.zeros(o.shape[1], dtype=np.intp)
    for k in (1, 2):
        a, b = _slab(o[k], d[k], h[k])
        face[a > tn] = k
        tn, tf = np.maximum(tn, a), np.minimum(tf, b)
    idx = np.flatnonzero((tn <= tf) & (tf > 0))
    tn, tf, face = tn[idx], tf[idx], face[idx]
    hit = np.where(np.isfinite(tn), tn, 0.0)
    edge = np.full(len(idx), np.inf)
    for k in range(3):  # the entry point x = o + hit d, one coordinate at a time
        x_k = o[k, idx] + hit * d[k]
        edge = np.where(face != k, np.minimum(edge, h[k] - np.abs(x_k)), edge)
    return idx, tn, tf, edge


def _cylinder(o: np.ndarray, d: np.ndarray, r: float, hh: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(rays, entry, exit, edge distance) for a cylinder about z of radius r and half height hh,
    ray origins ``o`` (3, N) in its frame, for the rays that can hit it (``rays`` indexes them; the
    others miss its infinite side)."""
    ox, oy, oz = o
    a = d[0] ** 2 + d[1] ** 2
    c = ox**2 + oy**2 - r * r
    if a < 1e-12:
        idx = np.flatnonzero(c <= 0)
        tn, tf = np.full(len(idx), -np.inf), np.full(len(idx), np.inf)
    else:
        b = 2 * (ox * d[0] + oy * d[1])
        disc = b * b - 4 * a * c
        idx = np.flatnonzero(disc >= 0)
        b = b[idx]
        sq = np.sqrt(disc[idx])
        tn = (-b - sq) / (2 * a)
        tf = (-b + sq) / (2 * a)
    oz = oz[idx]
    z1, z2 = _slab(oz, d[2], hh)
    side = tn >= z1
    t_in, t_out = np.maximum(tn, z1), np.minimum(tf, z2)
    hit = np.where(np.isfinite(t_in), t_in, 0.0)
    edge = np.empty(len(idx))  # the entry point x = o + hit d: on the side its height, on a cap its radius
    s = np.flatnonzero(side)
    edge[s] = hh - np.abs(oz[s] + hit[s] * d[2])
    cap = np.flatnonzero(~side)
    ci = idx[cap]
    edge[cap] = r - np.hypot(ox[ci] + hit[cap] * d[0], oy[ci] + hit[cap] * d[1])
    return idx, t_in, t_out, edge


def ray_hits(
    origins_W: np.ndarray, direction_W: np.ndarray, R_WO: np.ndarray, p_WO: np.ndarray, prims: list[Primitive],
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """(gap, edge distance) per ray, both in m: the signed distance along the ray to the object's
    first surface (+inf on a miss) and that hit point's distance from its face boundary.
    ``origins_W`` is (3, N): one row per coordinate (contiguous rows: ~20 % faster than (N, 3)).
    ``compiled=False`` casts with the numpy reference even where the compiled loops exist."""
    n = origins_W.shape[1]
    gap = np.full(n, np.inf)
    edge = np.full(n, np.inf)
    for pr in prims:
        R = R_WO @ pr.R_OP
        p = p_WO + R_WO @ pr.p_OP
        o = R.T @ (origins_W - p[:, None])
        d = R.T @ direction_W
        if _pad_rays is not None and compiled:
            o = np.ascontiguousarray(o, dtype=float)
            if pr.kind == "box":
                _pad_rays.box_hits(o, d[0], d[1], d[2], *pr.dims, gap, edge)
            else:
                _pad_rays.cylinder_hits(o, d[0], d[1], d[2], pr.dims[0], pr.dims[1], d[0] ** 2 + d[1] ** 2, gap, edge)
            continue
        if pr.kind == "box":
            idx, tn, tf, e = _box(o, d, np.asarray(pr.dims, dtype=float))
        else:
            idx, tn, tf, e = _cylinder(o, d, pr.dims[0], pr.dims[1])
        better = (tn <= tf) & (tf > 0) & (tn < gap[idx])
        sel = idx[better]
        gap[sel] = tn[better]
        edge[sel] = np.maximum(e[better], 0.0)
    return gap, edge
