"""Tangent-space normal maps: decoding and the tangent frame.

Packed maps store ``n * 0.5 + 0.5``; OpenGL maps have green up (+Y = +V),
DirectX maps flip green (REFERENCE.md 4). Tangent frames follow Lengyel 2001
("Computing tangent space basis vectors for an arbitrary mesh"): per-triangle
``T`` and ``B`` from the UV gradients, accumulated per vertex, Gram-Schmidt
orthogonalised against ``N``, with the handedness from ``(N x T) . B``.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import check_choice


def _normalize(v: np.ndarray, fallback: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = (n > 1e-12) & np.isfinite(n)
    return np.where(ok, v / np.where(ok, n, 1.0), np.asarray(fallback, dtype=np.float64))


def unpack_normal(packed: np.ndarray, *, green: str = "opengl") -> np.ndarray:
    """Unit tangent-space normals (..., 3) from packed [0, 1] values (..., >=2).

    Two-channel maps get ``z = sqrt(max(0, 1 - x^2 - y^2))``. Zero-length
    vectors become +Z.
    """
    check_choice("normal map green convention", green, ("opengl", "directx"))
    p = np.asarray(packed, dtype=np.float64)
    xy = p[..., :2] * 2.0 - 1.0
    if p.shape[-1] >= 3:
        z = p[..., 2] * 2.0 - 1.0
    else:
        z = np.sqrt(np.maximum(0.0, 1.0 - (xy * xy).sum(axis=-1)))
    n = np.concatenate([xy, z[..., None]], axis=-1)
    if green == "directx":
        n[..., 1] = -n[..., 1]
    return _normalize(n)


def vertex_tangents(positions: np.ndarray, faces: np.ndarray, uv: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(V, 4) unit tangents with handedness sign in ``w`` (Lengyel 2001).

    Degenerate UV triangles contribute nothing; a vertex with no usable tangent
    gets one perpendicular to its normal.
    """
    p = np.asarray(positions, dtype=np.float64)
    t = np.asarray(uv, dtype=np.float64)
    n = _normalize(np.asarray(normals, dtype=np.float64))
    f = np.asarray(faces, dtype=np.int64)
    e1 = p[f[:, 1]] - p[f[:, 0]]
    e2 = p[f[:, 2]] - p[f[:, 0]]
    d1 = t[f[:, 1]] - t[f[:, 0]]
    d2 = t[f[:, 2]] - t[f[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > 1e-14
    r = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    sdir = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
    tdir = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
    tan1 = np.zeros_like(p)
    tan2 = np.zeros_like(p)
    for k in range(3):
        np.add.at(tan1, f[:, k], sdir)
        np.add.at(tan2, f[:, k], tdir)
    tang = tan1 - n * np.einsum("ij,ij->i", n, tan1)[:, None]
    # fallback: any vector perpendicular to n
    helper = np.where(np.abs(n[:, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    perp = np.cross(n, helper)
    bad = np.linalg.norm(tang, axis=1) < 1e-12
    tang[bad] = perp[bad]
    tang = _normalize(tang)
    sign = np.where(np.einsum("ij,ij->i", np.cross(n, tang), tan2) < 0.0, -1.0, 1.0)
    return np.concatenate([tang, sign[:, None]], axis=1)


def tangent_to_world(n_ts: np.ndarray, normal: np.ndarray, tangent: np.ndarray) -> np.ndarray:
    """World normals (N, 3) from tangent-space ``n_ts`` (N, 3), ``normal`` (N, 3), ``tangent`` (N, 4)."""
    n = _normalize(normal)
    t = tangent[:, :3] - n * np.einsum("ij,ij->i", n, tangent[:, :3])[:, None]
    t = _normalize(t, fallback=(1.0, 0.0, 0.0))
    b = np.cross(n, t) * tangent[:, 3:4]
    return _normalize(n_ts[:, 0:1] * t + n_ts[:, 1:2] * b + n_ts[:, 2:3] * n)
