"""Batched ray casting against the terrain's boxes, compiled with numba.

Measured on 2 cores for one 87 x 58 frame of 32 robots (161k rays), see the sensors note in the
README: MuJoCo's ``Batch.ray`` (mj_multiRay) and its EGL renderer are both far slower than this
kernel, which culls each robot's boxes to those within reach and intersects the rest exactly
(slab test in each box's frame, so inclined stones are exact too). Only terrain is cast against,
so the camera can never see the robot's own body.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, fastmath=True)
def _cull(origin, forward, box_center, box_extent, max_dist, out):
    """Boxes whose world AABB is within max_dist of the camera and not wholly behind it; returns how many."""
    k = 0
    for b in range(box_center.shape[0]):
        d2 = 0.0
        ahead = 0.0  # farthest reach of the box along the optical axis
        for a in range(3):
            gap = abs(box_center[b, a] - origin[a]) - box_extent[b, a]
            if gap > 0.0:
                d2 += gap * gap
            ahead += (box_center[b, a] - origin[a]) * forward[a] + box_extent[b, a] * abs(forward[a])
        if d2 < max_dist * max_dist and ahead > 0.0:
            out[k] = b
            k += 1
    return k


@numba.njit(parallel=True, cache=True, fastmath=True)
def cast_rays(origins, rotations, directions, box_center, box_half, box_cos, box_sin, box_extent, floor_z, max_dist):
    """Cast ``directions`` (R, 3, camera frame) from each camera (origins (N, 3), rotations (N, 3, 3) camera->world).

    Returns ray lengths (N, R) (``max_dist`` for a miss), world surface normals (N, R, 3) and the
    world points where the rays end (N, R, 3).
    """
    n, r = origins.shape[0], directions.shape[0]
    dist = np.full((n, r), max_dist, dtype=np.float32)
    normal = np.zeros((n, r, 3), dtype=np.float32)
    point = np.zeros((n, r, 3), dtype=np.float32)
    for e in numba.prange(n):
        cand = np.empty(box_center.shape[0], dtype=np.int64)
        rot = rotations[e]
        k = _cull(origins[e], rot[:, 0].copy(), box_center, box_extent, max_dist, cand)
        ox, oy, oz = origins[e, 0], origins[e, 1], origins[e, 2]
        for i in range(r):
            cx, cy, cz = directions[i, 0], directions[i, 1], directions[i, 2]
            dx = rot[0, 0] * cx + rot[0, 1] * cy + rot[0, 2] * cz
            dy = rot[1, 0] * cx + rot[1, 1] * cy + rot[1, 2] * cz
            dz = rot[2, 0] * cx + rot[2, 1] * cy + rot[2, 2] * cz
            best = max_dist
            nx, ny, nz = 0.0, 0.0, 0.0
            if dz < -1e-9:  # the floor plane under everything
                t = (floor_z - oz) / dz
                if 0.0 < t < best:
                    best, nx, ny, nz = t, 0.0, 0.0, 1.0
            for j in range(k):
                b = cand[j]
                c, s = box_cos[b], box_sin[b]
                # ray in the box frame (boxes are rolled about x only)
                px = ox - box_center[b, 0]
                qy = oy - box_center[b, 1]
                qz = oz - box_center[b, 2]
                py = c * qy + s * qz
                pz = -s * qy + c * qz
                vx = dx
                vy = c * dy + s * dz
                vz = -s * dy + c * dz
                tmin, tmax = -1e30, 1e30
                axis, sign = -1, 0.0
                hit = True
                for a in range(3):
                    p = px if a == 0 else (py if a == 1 else pz)
                    v = vx if a == 0 else (vy if a == 1 else vz)
                    h = box_half[b, a]
                    if abs(v) < 1e-12:
                        if abs(p) > h:
                            hit = False
                            break
                        continue
                    t1 = (-h - p) / v
                    t2 = (h - p) / v
                    if t1 > t2:
                        t1, t2 = t2, t1
                    if t1 > tmin:
                        tmin, axis, sign = t1, a, (-1.0 if v > 0 else 1.0)
                    if t2 < tmax:
                        tmax = t2
                    if tmin > tmax:
                        hit = False
                        break
                if not hit or tmax <= 0.0 or tmin >= best or axis < 0:
                    continue
                if tmin <= 0.0:  # camera inside a box: it sees nothing
                    best, nx, ny, nz = 0.0, 0.0, 0.0, 1.0
                    continue
                best = tmin
                mx = sign if axis == 0 else 0.0
                my = sign if axis == 1 else 0.0
                mz = sign if axis == 2 else 0.0
                nx, ny, nz = mx, c * my - s * mz, s * my + c * mz
            dist[e, i] = best
            normal[e, i, 0] = nx
            normal[e, i, 1] = ny
            normal[e, i, 2] = nz
            point[e, i, 0] = ox + best * dx
            point[e, i, 1] = oy + best * dy
            point[e, i, 2] = oz + best * dz
    return dist, normal, point


def box_arrays(center: np.ndarray, half: np.ndarray, roll: np.ndarray) -> dict[str, np.ndarray]:
    """Contiguous float64 arrays the kernel wants, plus each box's world-AABB half extents for culling."""
    c, s = np.abs(np.cos(roll)), np.abs(np.sin(roll))
    extent = np.stack([half[:, 0], half[:, 1] * c + half[:, 2] * s, half[:, 1] * s + half[:, 2] * c], axis=1)
    return {
        "box_center": np.ascontiguousarray(center, dtype=np.float64),
        "box_half": np.ascontiguousarray(half, dtype=np.float64),
        "box_cos": np.cos(roll).astype(np.float64),
        "box_sin": np.sin(roll).astype(np.float64),
        "box_extent": np.ascontiguousarray(extent, dtype=np.float64),
    }
