"""FaceWorks-style delta encoding of the curvature LUT for 8-bit targets.

NVIDIA FaceWorks (``GFSDK_FaceWorks_GenerateCurvatureLUT``, src/precomp.cpp)
stores not ``D`` but its difference from plain Lambert, which is small
(within +-0.25) and so keeps 8-bit precision::

    E = clamp(2 (D - sat(N.L)) + 0.5, 0, 1)        (encode)
    D = sat(N.L) + (E - 0.5) / 2                    (decode, in the shader)

Where ``|D - sat(N.L)| > 0.25`` the encoding clips; :func:`encode_delta`
reports the fraction of texels that clipped.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError


def _lambert(nl: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    nl = np.asarray(nl, dtype=np.float64)
    if nl.ndim != 1 or nl.size != shape[1]:
        raise ParameterError(f"nl: expected {shape[1]} N.L values (one per column), got shape {nl.shape}")
    return np.maximum(nl, 0.0)[None, :, None]


def encode_delta(lut: np.ndarray, nl: np.ndarray) -> tuple[np.ndarray, float]:
    """``(H, W, 3)`` LUT and its column N.L ``(W,)`` -> (encoded ``(H, W, 3)`` in [0, 1], clipped fraction)."""
    lut = np.asarray(lut, dtype=np.float64)
    raw = 2.0 * (lut - _lambert(nl, lut.shape)) + 0.5
    clipped = float(np.mean((raw < 0.0) | (raw > 1.0)))
    return np.clip(raw, 0.0, 1.0).astype(np.float32), clipped


def decode_delta(encoded: np.ndarray, nl: np.ndarray) -> np.ndarray:
    """Inverse of :func:`encode_delta` (exact where it did not clip)."""
    enc = np.asarray(encoded, dtype=np.float64)
    return (_lambert(nl, enc.shape) + (enc - 0.5) / 2.0).astype(np.float32)
