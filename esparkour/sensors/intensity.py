"""Synthetic brightness where only geometry exists: sun shading x procedural albedo x illumination.

The terrain has no textures, but an event camera sees brightness changes, so we give every
surface a deterministic albedo (two octaves of value noise, 0.25 m and 0.06 m cells, projected on
the face's own plane) and Lambertian shading under a directional sun plus ambient sky light:

    I = E * albedo(p) * (ambient + (1 - ambient) * max(0, n . s))       (hit surfaces)
    I = E * sky                                                          (rays that hit nothing)

E is the lighting condition's illumination (1 = normal daylight), p the hit point, n its normal,
s the unit vector towards the sun. Faces of one box get different shading, so obstacle edges
stand out; the albedo texture makes flat ground fire events when the robot moves over it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from esparkour.sensors.config import ShadingConfig


def sun_direction(cfg: ShadingConfig) -> np.ndarray:
    """The unit vector towards the sun (world frame)."""
    el, az = math.radians(cfg.sun_elevation_deg), math.radians(cfg.sun_azimuth_deg)
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


@numba.njit(cache=True, inline="always")
def _hash(i: int, j: int, seed: int) -> float:
    h = (i * 374761393 + j * 668265263 + seed * 2246822519) & 0xFFFFFFFF
    h = ((h ^ (h >> 13)) * 1274126177) & 0xFFFFFFFF
    h = h ^ (h >> 16)
    return h / 4294967295.0


@numba.njit(cache=True, inline="always")
def _value_noise(u: float, v: float, seed: int) -> float:
    i, j = math.floor(u), math.floor(v)
    fu, fv = u - i, v - j
    fu, fv = fu * fu * (3 - 2 * fu), fv * fv * (3 - 2 * fv)  # smoothstep: no creases at cell borders
    a, b = _hash(i, j, seed), _hash(i + 1, j, seed)
    c, d = _hash(i, j + 1, seed), _hash(i + 1, j + 1, seed)
    return (a + (b - a) * fu) * (1 - fv) + (c + (d - c) * fu) * fv


@numba.njit(parallel=True, cache=True, fastmath=True)
def shade(points, normals, hit, sun, ambient, sky, albedo_min, albedo_max, coarse, fine, seed, illumination):
    """Brightness (N, R) of hit points (N, R, 3) with normals (N, R, 3); ``hit`` (N, R) False for sky."""
    n, r = hit.shape
    out = np.empty((n, r), dtype=np.float32)
    for e in numba.prange(n):
        for i in range(r):
            if not hit[e, i]:
                out[e, i] = illumination[e] * sky
                continue
            nx, ny, nz = normals[e, i, 0], normals[e, i, 1], normals[e, i, 2]
            px, py, pz = points[e, i, 0], points[e, i, 1], points[e, i, 2]
            # texture coordinates on the face's own plane, so walls are textured like floors
            if abs(nz) >= abs(nx) and abs(nz) >= abs(ny):
                u, v = px, py
            elif abs(nx) >= abs(ny):
                u, v = py, pz
            else:
                u, v = px, pz
            tex = 0.65 * _value_noise(u / coarse, v / coarse, seed) + 0.35 * _value_noise(u / fine, v / fine, seed + 1)
            albedo = albedo_min + (albedo_max - albedo_min) * tex
            lambert = max(0.0, nx * sun[0] + ny * sun[1] + nz * sun[2])
            out[e, i] = illumination[e] * albedo * (ambient + (1.0 - ambient) * lambert)
    return out


def render_intensity(
    cfg: ShadingConfig, points: np.ndarray, normals: np.ndarray, hit: np.ndarray, illumination: np.ndarray
) -> np.ndarray:
    """Brightness (N, R) under each robot's ``illumination`` (N,)."""
    return shade(
        points,
        normals,
        hit,
        sun_direction(cfg),
        cfg.ambient,
        cfg.sky,
        cfg.albedo_min,
        cfg.albedo_max,
        cfg.coarse_cell,
        cfg.fine_cell,
        cfg.seed,
        np.ascontiguousarray(illumination, dtype=np.float64),
    )
