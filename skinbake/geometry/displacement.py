"""Crack-free displacement of a welded mesh by a displacement map.

Displacing a vertex moves it by ``d = (h - midlevel) * scale_mm`` along its
normal, ``h`` the map value at its UV (the usual vector-free height map
convention; Blender's Displace and Cycles' displacement node use the same
``midlevel`` and ``scale``). On a seam one position has two or more UVs and the
map generally disagrees across the seam (each chart is painted or baked
separately, bilinear filtering reads different texels, 8-bit quantisation),
so a per-wedge displacement tears the surface apart. Two conditions make the
result crack-free (REFERENCE.md section 6):

1. one normal per position: :func:`position_normals` on the welded mesh;
2. one displacement per position: the map is sampled at every *wedge* (distinct
   (position, UV) pair) and the samples are averaged per position
   (:func:`reconcile_per_position`).

Both sides of a seam then refer to the same position index, so they receive
the same float64 offset and stay bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError


def position_normals(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P, 3) unit normal per position: the area-weighted mean of incident face normals.

    The sum of unnormalised face normals ``(b - a) x (c - a)`` weights each
    face by twice its area (Gouraud 1971 averaging with the area weights
    discussed by Max, "Weights for computing vertex normals from facet
    normals", J. Graphics Tools 4(2), 1999). A position no face touches, or whose
    faces cancel, gets (0, 0, 1) rather than NaN.
    """
    pos = np.asarray(positions_mm, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    scale = float(np.abs(pos).max()) if pos.size else 1.0
    if np.isfinite(scale) and (scale > 1e100 or 0.0 < scale < 1e-100):
        # (coordinates near 1e200 overflow the products, near 1e-200 underflow them to zero; the
        # directions do not depend on the scale)
        pos = pos / scale
    a, b, c = pos[f[:, 0]], pos[f[:, 1]], pos[f[:, 2]]
    fn = np.cross(b - a, c - a)
    n = np.zeros((len(pos), 3), dtype=np.float64)
    for k in range(3):
        idx = f[:, k]
        for axis in range(3):
            n[:, axis] += np.bincount(idx, weights=fn[:, axis], minlength=len(pos))
    length = np.linalg.norm(n, axis=1)
    good = length > 1e-300
    n[good] /= length[good, None]
    n[~good] = (0.0, 0.0, 1.0)
    return n


def wedges(faces: np.ndarray, corner_uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct (position, UV) pairs of a welded mesh.

    faces : (F, 3) int positions; corner_uv : (F, 3, 2)
    Returns (wedge_position (W,), wedge_uv (W, 2), corner_wedge (F, 3)): the
    position and UV of every wedge and the wedge of every face corner.
    Corners are the same wedge when their position and UV are bit-identical.
    Numbering: first one wedge per used position, in position order (the UV
    of its first corner), then the extra wedges of seam positions.
    """
    f = np.asarray(faces, dtype=np.int64).reshape(-1)
    uv = np.ascontiguousarray(np.asarray(corner_uv, dtype=np.float64).reshape(-1, 2))
    n = len(f)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros((0, 3), np.int64)
    bits = uv.view(np.int64)  # exact comparison of the float64 values
    n_pos = int(f.max()) + 1
    first = np.full(n_pos, n, dtype=np.int64)
    np.minimum.at(first, f, np.arange(n))
    used = first < n
    ref = bits[first[f]]
    same = (bits[:, 0] == ref[:, 0]) & (bits[:, 1] == ref[:, 1])
    primary = np.cumsum(used) - 1  # wedge id of each used position's first-corner UV
    n_primary = int(used.sum())
    corner_wedge = primary[f]
    odd = np.nonzero(~same)[0]  # corners of seam positions whose UV differs from the first corner's
    extra_first = np.zeros(0, dtype=np.int64)
    if len(odd):
        fo, uo, vo = f[odd], bits[odd, 0], bits[odd, 1]
        order = np.lexsort((vo, uo, fo))
        fs, us, vs = fo[order], uo[order], vo[order]
        start = np.ones(len(order), dtype=bool)
        start[1:] = (fs[1:] != fs[:-1]) | (us[1:] != us[:-1]) | (vs[1:] != vs[:-1])
        corner_wedge[odd[order]] = n_primary + np.cumsum(start) - 1
        extra_first = odd[order][start]
    firsts = np.concatenate([first[used], extra_first])
    return f[firsts], uv[firsts], corner_wedge.reshape(-1, 3)


def reconcile_per_position(wedge_position: np.ndarray, wedge_values: np.ndarray, n_positions: int) -> np.ndarray:
    """(P,) mean of the wedge samples of each position (one value per position).

    Every wedge counts once, however many corners share it, so an interior
    position (one wedge) keeps its own sample exactly and a seam position gets
    the mean of its charts' samples. Positions without a wedge get 0.
    """
    wp = np.asarray(wedge_position, dtype=np.int64)
    total = np.bincount(wp, weights=np.asarray(wedge_values, dtype=np.float64), minlength=n_positions)
    count = np.bincount(wp, minlength=n_positions)
    return np.divide(total, count, out=np.zeros(n_positions), where=count > 0)


def one_sided_note(h_min: float, h_max: float, midlevel: float, scale_mm: float) -> str | None:
    """A warning (naming ``textures.displacement.midlevel``) when ``midlevel`` lies outside the map's
    values ``h_min .. h_max`` where the mesh reads it and outside 0..1 too, so that every point moves
    the same way by at least the distance to the nearest value (a midlevel meant for another map);
    None otherwise, and for scale_mm = 0 (nothing moves). A midlevel of 0 or 1 with a map on one side
    of it is a common convention (outward-only or inward-only relief) and gives no warning."""
    if scale_mm == 0 or min(h_min, 0.0) <= midlevel <= max(h_max, 1.0):
        return None
    lo, hi = sorted(((h_min - midlevel) * scale_mm, (h_max - midlevel) * scale_mm))
    way = "outward" if lo > 0 else "inward"
    return (f"textures.displacement.midlevel = {midlevel:g} is outside the map's values on the mesh "
            f"({h_min:.4g} .. {h_max:.4g}) and outside 0..1: every point moves {way}, by "
            f"{min(abs(lo), abs(hi)):.4g} to {max(abs(lo), abs(hi)):.4g} mm; midlevel is the map value meaning "
            "no displacement (0.5 for relief stored around mid-grey, 0 for signed float heights)")


def height_to_offset_mm(height: np.ndarray, *, scale_mm: float, midlevel: float) -> np.ndarray:
    """``(h - midlevel) * scale_mm``: map value to signed offset along the normal (mm)."""
    if not np.isfinite(scale_mm) or not np.isfinite(midlevel):
        raise ParameterError(f"displacement scale_mm and midlevel must be finite; got {scale_mm}, {midlevel}")
    return (np.asarray(height, dtype=np.float64) - float(midlevel)) * float(scale_mm)


@dataclass(frozen=True)
class Displaced:
    """positions_mm (P, 3) displaced; offset_mm (P,) signed offset applied;
    normals (P, 3) the normals displaced along; seam_spread_mm: largest
    difference between the offsets two wedges of one position asked for (the
    crack a per-wedge displacement would have opened, before reconciling);
    height_range: the smallest and largest map value the wedges read."""

    positions_mm: np.ndarray
    offset_mm: np.ndarray
    normals: np.ndarray
    seam_spread_mm: float
    height_range: tuple[float, float] = (0.0, 0.0)


def displace(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    corner_uv: np.ndarray,
    height_map: np.ndarray,
    *,
    scale_mm: float,
    midlevel: float = 0.5,
    normals: np.ndarray | None = None,
) -> Displaced:
    """Displace a welded mesh along one normal per position by a height map.

    positions_mm : (P, 3) welded positions; faces : (F, 3); corner_uv : (F, 3, 2)
    height_map : (H, W) or (H, W, C) float, linear values (channel 0 is used);
        sampled bilinearly, clamped at the edges, texel centres at
        ``u = (x + 0.5) / W``, ``v = 1 - (y + 0.5) / H``
    scale_mm : offset in mm for a map value one above ``midlevel``
    normals : (P, 3) unit normals to displace along; default :func:`position_normals`
    """
    from skinbake.texture.sampling import sample_bilinear

    img = np.asarray(height_map)
    if img.ndim == 3:
        img = img[..., 0]
    if img.ndim != 2 or img.size == 0:
        raise ParameterError(f"height_map must be (H, W) or (H, W, C) with pixels; got shape {np.shape(height_map)}")
    if not np.isfinite(img).all():
        y, x = np.argwhere(~np.isfinite(img))[0]
        raise ParameterError(f"height_map has a non-finite value at pixel (x={x}, y={y})")
    pos = np.asarray(positions_mm, dtype=np.float64)
    nrm = position_normals(pos, faces) if normals is None else np.asarray(normals, dtype=np.float64)
    w_pos, w_uv, _ = wedges(faces, corner_uv)
    w_height = sample_bilinear(img, w_uv)
    w_offset = height_to_offset_mm(w_height, scale_mm=scale_mm, midlevel=midlevel)
    offset = reconcile_per_position(w_pos, w_offset, len(pos))
    lo = np.full(len(pos), np.inf)
    hi = np.full(len(pos), -np.inf)
    np.minimum.at(lo, w_pos, w_offset)
    np.maximum.at(hi, w_pos, w_offset)
    has = np.isfinite(lo)
    spread = float((hi[has] - lo[has]).max()) if has.any() else 0.0
    h_range = (float(w_height.min()), float(w_height.max())) if w_height.size else (0.0, 0.0)
    return Displaced(pos + nrm * offset[:, None], offset, nrm, spread, h_range)
