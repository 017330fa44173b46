"""Analytic surfaces with known curvature and thickness, for tests and benchmarks.

Every generator returns ``(positions_mm (P, 3) float64, faces (F, 3) int64)``
with counter-clockwise faces seen from outside (outward normals).
"""

from __future__ import annotations

import numpy as np


def grid_faces(n_rows: int, n_cols: int, *, wrap_cols: bool = False, wrap_rows: bool = False) -> np.ndarray:
    """Two triangles per cell of an ``n_rows x n_cols`` vertex grid (row-major ids)."""
    rows = n_rows if wrap_rows else n_rows - 1
    cols = n_cols if wrap_cols else n_cols - 1
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = i * n_cols + j
    b = i * n_cols + (j + 1) % n_cols
    c = ((i + 1) % n_rows) * n_cols + j
    d = ((i + 1) % n_rows) * n_cols + (j + 1) % n_cols
    return np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])


def latlong_sphere(radius_mm: float, n_lat: int, n_lon: int, *, jitter: float = 0.0, seed: int = 0,
                   seam: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """A latitude-longitude sphere with poles; every vertex exactly on the sphere.

    jitter : random tangential displacement as a fraction of the grid step
        (irregular triangles; vertices are re-projected onto the sphere)
    seam : duplicate the meridian at longitude 0 / 2 pi, as a UV seam splits it
    """
    rng = np.random.default_rng(seed)
    n_cols = n_lon + 1 if seam else n_lon
    lon = np.linspace(0, 2 * np.pi, n_cols, endpoint=seam)
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 2)[1:-1]
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    if jitter:
        step = np.pi / (n_lat + 1)
        dla = jitter * step * rng.uniform(-0.5, 0.5, la.shape)
        dlo = jitter * step * rng.uniform(-0.5, 0.5, lo.shape)
        if seam:  # both copies of the seam meridian stay at the same point
            dla[:, -1] = dla[:, 0]
            dlo[:, -1] = dlo[:, 0]
        la = la + dla
        lo = lo + dlo
    ring = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], -1).reshape(-1, 3)
    pos = np.concatenate([ring, [[0, 0, -1.0], [0, 0, 1.0]]]) * radius_mm
    faces = grid_faces(n_lat, n_cols, wrap_cols=not seam)
    south, north = len(ring), len(ring) + 1
    j = np.arange(n_cols if not seam else n_cols - 1)
    jn = (j + 1) % n_cols if not seam else j + 1
    top = (n_lat - 1) * n_cols
    caps = np.concatenate([np.stack([np.full_like(j, south), jn, j], -1),
                           np.stack([top + j, top + jn, np.full_like(j, north)], -1)])
    return pos, np.concatenate([faces, caps]).astype(np.int64)


def tube(radius_mm: float, length_mm: float, n_around: int, n_along: int) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder around z (two boundary loops)."""
    th = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    z = np.linspace(-length_mm / 2, length_mm / 2, n_along)
    zz, tt = np.meshgrid(z, th, indexing="ij")
    pos = np.stack([radius_mm * np.cos(tt), radius_mm * np.sin(tt), zz], -1).reshape(-1, 3)
    return pos, grid_faces(n_along, n_around, wrap_cols=True)


def torus(major_mm: float, minor_mm: float, n_major: int, n_minor: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed torus; also returns the tube angle ``v`` (P,) of each vertex (0 = outer equator)."""
    u = np.linspace(0, 2 * np.pi, n_major, endpoint=False)
    v = np.linspace(0, 2 * np.pi, n_minor, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = major_mm + minor_mm * np.cos(vv)
    pos = np.stack([ring * np.cos(uu), ring * np.sin(uu), minor_mm * np.sin(vv)], -1).reshape(-1, 3)
    faces = grid_faces(n_major, n_minor, wrap_cols=True, wrap_rows=True)[:, ::-1]  # outward winding
    return pos, np.ascontiguousarray(faces), vv.reshape(-1)


def torus_curvatures(major_mm: float, minor_mm: float, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal curvatures (1/mm) of a torus at tube angle v, outward normals
    (do Carmo 1976, Sec. 3-3 Example 4): k1 = 1/r, k2 = cos v / (R + r cos v)."""
    return np.full_like(v, 1.0 / minor_mm), np.cos(v) / (major_mm + minor_mm * np.cos(v))


def height_field(fn, half_mm: float, n: int, *, jitter: float = 0.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """z = fn(x, y) over [-half, half]^2 on an n x n grid (normals towards +z)."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(-half_mm, half_mm, n), np.linspace(-half_mm, half_mm, n), indexing="ij")
    if jitter:
        step = 2 * half_mm / (n - 1)
        inner = np.zeros_like(x, dtype=bool)
        inner[1:-1, 1:-1] = True
        x = x + inner * jitter * step * rng.uniform(-0.5, 0.5, x.shape)
        y = y + inner * jitter * step * rng.uniform(-0.5, 0.5, y.shape)
    pos = np.stack([x, y, fn(x, y)], -1).reshape(-1, 3)
    return pos, np.ascontiguousarray(grid_faces(n, n)[:, ::-1])  # counter-clockwise seen from +z
