"""Local thickness for translucency: cosine-distributed rays cast into the mesh.

Method: ambient occlusion with inverted normals (REFERENCE.md Sec. 5;
Barre-Brisebois and Bouchard 2011, "Approximating Translucency for a Fast,
Cheap and Convincing Subsurface Scattering Look", GDC, where the local
thickness map is baked as inverted-normal AO), with the ray distances kept in
millimetres instead of being reduced to an occlusion fraction.

From a surface point ``p`` with outward unit normal ``n``, ``rays`` directions
``w`` are drawn from the cosine-weighted hemisphere around ``-n`` (Malley's
method: uniform points on the disc lifted to the hemisphere, Pharr, Jakob and
Humphreys, PBRT 3rd ed., Sec. 13.6.3), stratified with a Hammersley set and
rotated about ``n`` by a random angle per point. Each ray finds its first exit
``t`` through the surface (Embree, via ``embreex``). The thickness is the
cosine-weighted mean *depth* of the exit points below the tangent plane::

    thickness(p) = (1/N) sum_i min(t_i cos(theta_i), D)         (misses count D)

with ``cos(theta_i) = w_i . (-n)`` and ``D = max_distance_mm``. For a slab of
thickness ``T < D`` every ray gives exactly ``T`` (the exit point is at depth
``T`` whatever the direction). For a sphere of radius ``R`` a ray at angle
``theta`` exits after the chord ``2 R cos(theta)``, i.e. at depth
``2 R cos^2(theta)``; under the cosine density ``E[cos^2] = 1/2``, so the
thickness is ``R`` (a solid thinner than a slab in every direction reads
thinner than its diameter). Grazing rays, which the plain mean distance would
weight by ``1/cos``, contribute little: the estimate has low variance.

Embree works in float32: the scene is centred on its bounding box before it is
built, and rays start ``offset_mm`` below the surface (added back to the depth)
so that they do not hit their own triangle. Rays are generated and hits
reduced by numba kernels writing float32 directly, so the bake runs at about
the speed of Embree itself (``skinbake bench thickness``: ours / raw 0.97 on
the same rays).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from skinbake.errors import ParameterError, check_choice

#: Rays per point for each quality level (Substance's thickness baker uses 64 by default).
QUALITY_RAYS: dict[str, int] = {"draft": 16, "default": 64, "high": 256, "reference": 1024}

#: Rays handed to Embree per call (bounds memory: 28 bytes per ray).
CHUNK_RAYS = 1 << 20

#: Default ray start below the surface, as a fraction of the bounding-box diagonal.
OFFSET_FRACTION = 2e-5


def rays_for_quality(quality: str) -> int:
    """Rays per point of a named quality level."""
    check_choice("thickness quality", quality, QUALITY_RAYS)
    return QUALITY_RAYS[quality]


def _radical_inverse_base2(i: np.ndarray) -> np.ndarray:
    """Van der Corput sequence in base 2 of integers ``i`` (bit reversal of 32 bits)."""
    x = i.astype(np.uint64) & np.uint64(0xFFFFFFFF)
    out = np.zeros_like(x)
    for _ in range(32):
        out = (out << np.uint64(1)) | (x & np.uint64(1))
        x >>= np.uint64(1)
    return out.astype(np.float64) / 2.0**32


def cosine_hemisphere(n_rays: int) -> np.ndarray:
    """(n_rays, 3) cosine-distributed unit directions around +z, stratified.

    Hammersley points ``((i + 0.5) / N, radical_inverse(i))`` mapped by
    Malley's method: ``r = sqrt(u1)``, ``phi = 2 pi u2``, ``z = sqrt(1 - u1)``
    (PBRT 3rd ed. Sec. 13.6.3), so the density is ``cos(theta) / pi``.
    """
    if n_rays < 1:
        raise ParameterError(f"rays must be >= 1; got {n_rays}")
    i = np.arange(n_rays)
    u1 = (i + 0.5) / n_rays
    u2 = _radical_inverse_base2(i)
    r = np.sqrt(u1)
    phi = 2.0 * np.pi * u2
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(1.0 - u1, 0.0))], axis=1)


def orthonormal_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangents ``(t, b)`` with ``(t, b, n)`` right-handed orthonormal, for (N, 3) unit ``n``.

    Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin 2017,
    "Building an Orthonormal Basis, Revisited", JCGT 6(1), Listing 3.
    """
    sign = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1.0 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    bb = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return t, bb


class RayScene:
    """An Embree scene of a triangle mesh in mm, centred for float32 precision."""

    def __init__(self, positions_mm: np.ndarray, faces: np.ndarray):
        from embreex import mesh_construction, rtcore_scene

        from skinbake.geometry.curvature._mesh import check_mesh

        pos, fac = check_mesh(positions_mm, faces)  # (shapes, finite positions, face indices)
        if len(fac) == 0:
            raise ParameterError(f"faces must have shape (F, 3) with F >= 1; got {fac.shape}")
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        self.centre_mm = 0.5 * (lo + hi)
        self.diagonal_mm = float(np.linalg.norm(hi - lo))
        triangles = (pos[fac] - self.centre_mm).astype(np.float32)
        self._scene = rtcore_scene.EmbreeScene()
        self._mesh = mesh_construction.TriangleMesh(self._scene, triangles)

    def run_centred(self, origins: np.ndarray, directions: np.ndarray, far: np.ndarray) -> np.ndarray:
        """First-hit distances for float32 rays already in centred coordinates; ``far`` is
        overwritten with the result (a miss keeps its ``far``)."""
        return self._scene.run(origins, directions, dists=far, query="DISTANCE")

    def first_hit_mm(self, origins_mm: np.ndarray, directions: np.ndarray, max_mm: np.ndarray) -> np.ndarray:
        """(N,) distance to the first hit along each unit direction, ``max_mm`` where none closer."""
        o = np.ascontiguousarray(origins_mm - self.centre_mm, dtype=np.float32)
        d = np.ascontiguousarray(directions, dtype=np.float32)
        far = np.ascontiguousarray(max_mm, dtype=np.float32)
        t = self._scene.run(o, d, dists=far, query="DISTANCE")
        return np.minimum(np.asarray(t, dtype=np.float64), np.asarray(max_mm, dtype=np.float64))


_KERNELS: dict[str, object] = {}


def _kernels() -> dict[str, object]:
    if _KERNELS:
        return _KERNELS
    import numba

    @numba.njit(cache=True, nogil=True)
    def make_rays(points, normals, tangents, bitangents, pattern, angle, offset, t_len, centre):
        # float32 rays in scene-centred coordinates, written once (no float64 temporaries)
        n_pts = points.shape[0]
        n_rays = pattern.shape[0]
        o = np.empty((n_pts * n_rays, 3), dtype=np.float32)
        d = np.empty((n_pts * n_rays, 3), dtype=np.float32)
        far = np.empty(n_pts * n_rays, dtype=np.float32)
        for i in range(n_pts):
            ca = np.cos(angle[i])
            sa = np.sin(angle[i])
            ox = points[i, 0] - offset * normals[i, 0] - centre[0]
            oy = points[i, 1] - offset * normals[i, 1] - centre[1]
            oz = points[i, 2] - offset * normals[i, 2] - centre[2]
            for r in range(n_rays):
                k = i * n_rays + r
                px = ca * pattern[r, 0] - sa * pattern[r, 1]  # pattern rotated about the normal
                py = sa * pattern[r, 0] + ca * pattern[r, 1]
                cz = pattern[r, 2]
                for a in range(3):
                    d[k, a] = px * tangents[i, a] + py * bitangents[i, a] - cz * normals[i, a]
                o[k, 0] = ox
                o[k, 1] = oy
                o[k, 2] = oz
                far[k] = t_len[r]
        return o, d, far

    @numba.njit(cache=True, nogil=True)
    def mean_depth(hit, cos_theta, offset, d_max, n_pts):
        # thickness = mean over rays of min(t cos(theta) + offset, D)
        n_rays = cos_theta.shape[0]
        out = np.empty(n_pts)
        for i in range(n_pts):
            acc = 0.0
            for r in range(n_rays):
                depth = hit[i * n_rays + r] * cos_theta[r] + offset
                acc += min(depth, d_max)
            out[i] = acc / n_rays
        return out

    _KERNELS["make_rays"] = make_rays
    _KERNELS["mean_depth"] = mean_depth
    return _KERNELS


def inward_rays(
    points_mm: np.ndarray,
    unit_normals: np.ndarray,
    pattern: np.ndarray,
    rng: np.random.Generator,
    offset_mm: float,
    max_distance_mm: float,
    centre_mm: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rays of :func:`local_thickness_mm` for N points: ``pattern`` (R, 3) around +z
    rotated about each normal by a random angle and mapped onto the hemisphere around ``-n``.

    Returns float32 origins (N R, 3) (``offset_mm`` below the surface, minus
    ``centre_mm`` when given, as :class:`RayScene` wants them), unit directions
    (N R, 3), per-ray length ``(D - offset) / cos(theta)`` (N R,) so that every
    ray reaches the depth D, and ``cos(theta)`` of the pattern (R,) float64.
    """
    cos_theta = np.ascontiguousarray(pattern[:, 2], dtype=np.float64)
    n = np.ascontiguousarray(unit_normals, dtype=np.float64)
    t, b = orthonormal_basis(-n)  # frame around the inward normal
    angle = rng.uniform(0.0, 2.0 * np.pi, len(n))
    t_len = max(max_distance_mm - offset_mm, 0.0) / cos_theta
    centre = np.zeros(3) if centre_mm is None else np.asarray(centre_mm, dtype=np.float64)
    o, d, far = _kernels()["make_rays"](np.ascontiguousarray(points_mm, dtype=np.float64), n,
                                        np.ascontiguousarray(t), np.ascontiguousarray(b),
                                        np.ascontiguousarray(pattern, dtype=np.float64), angle,
                                        float(offset_mm), t_len, centre)
    return o, d, far, cos_theta


def local_thickness_mm(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    points_mm: np.ndarray,
    normals: np.ndarray,
    *,
    rays: int = QUALITY_RAYS["default"],
    max_distance_mm: float = 50.0,
    offset_mm: float | None = None,
    seed: int = 0,
    scene: RayScene | None = None,
    progress: Callable[[int], None] | None = None,
) -> np.ndarray:
    """Local thickness (mm) at surface points of a closed mesh.

    positions_mm, faces : the mesh (any seams; rays do not care)
    points_mm : (N, 3) points on the surface; normals : (N, 3) outward normals
        (need not be unit; a zero normal gives ``max_distance_mm``)
    rays : rays per point (see :data:`QUALITY_RAYS`)
    max_distance_mm : D, the depth at which thickness saturates
    offset_mm : ray start below the surface; default 2e-5 x bounding diagonal
    seed : per-point rotation of the ray pattern (deterministic)
    scene : a prebuilt :class:`RayScene` of the same mesh (reuse across calls)
    progress : called with the number of points finished after each chunk

    Returns (N,) float64 in ``[0, max_distance_mm]``, finite.
    """
    if not np.isfinite(max_distance_mm) or max_distance_mm <= 0:
        raise ParameterError(f"max_distance_mm must be a finite number > 0; got {max_distance_mm}")
    if int(rays) < 1:
        raise ParameterError(f"rays must be >= 1; got {rays}")
    pts = np.asarray(points_mm, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or nrm.shape != pts.shape:
        raise ParameterError(f"points_mm and normals must both have shape (N, 3); got {pts.shape} and {nrm.shape}")
    out = np.full(len(pts), float(max_distance_mm))
    if len(pts) == 0:
        return out
    scene = scene or RayScene(positions_mm, faces)
    offset = OFFSET_FRACTION * scene.diagonal_mm if offset_mm is None else float(offset_mm)
    if not np.isfinite(offset) or offset < 0:
        raise ParameterError(f"offset_mm must be a finite number >= 0; got {offset_mm}")
    length = np.linalg.norm(nrm, axis=1)
    good = np.isfinite(length) & (length > 1e-12) & np.isfinite(pts).all(axis=1)
    idx = np.flatnonzero(good)
    n = nrm[idx] / length[idx, None]
    pattern = cosine_hemisphere(int(rays))  # (R, 3) around +z
    rng = np.random.default_rng(seed)
    per_chunk = max(1, CHUNK_RAYS // int(rays))
    for start in range(0, len(idx), per_chunk):
        sl = slice(start, start + per_chunk)
        o32, d32, far32, cos_theta = inward_rays(pts[idx[sl]], n[sl], pattern, rng, offset, max_distance_mm,
                                                 centre_mm=scene.centre_mm)
        hit = scene.run_centred(o32, d32, far32)
        # exit depth below the tangent plane, t cos(theta) + offset, saturating at D
        out[idx[sl]] = _kernels()["mean_depth"](hit, cos_theta, offset, float(max_distance_mm), len(n[sl]))
        if progress is not None:
            progress(len(n[sl]))
    return np.where(np.isfinite(out), np.clip(out, 0.0, max_distance_mm), max_distance_mm)


def raster_surface_points(
    face: np.ndarray,
    bary: np.ndarray,
    corner_positions_mm: np.ndarray,
    corner_normals: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Surface point and interpolated normal under each covered texel of a UV raster.

    face : (H, W) int, covering face or -1; bary : (H, W, 3) barycentric weights
    (as :class:`skinbake.texture.raster.UVRaster`); corner_positions_mm and
    corner_normals : (F, 3, 3). Returns ``points (N, 3)`` and unit-or-zero
    ``normals (N, 3)`` for the N covered texels in row-major order.
    """
    covered = face >= 0
    f = face[covered]
    b = bary[covered].astype(np.float64)
    points = np.einsum("nk,nkc->nc", b, corner_positions_mm[f])
    normals = np.einsum("nk,nkc->nc", b, corner_normals[f])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 1e-12)
    return points, normals
