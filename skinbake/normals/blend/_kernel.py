"""The one compiled blend kernel: shared per-texel steps around each method's formula.

Every method module defines its formula as an inlined numba ``texel`` function;
this kernel runs the steps of :mod:`._texel` around the formula picked by an
integer code. One kernel, not seven: numba compiles it once (a few seconds on a
cold cache instead of seven times that), and the branch on a loop-invariant code
costs nothing measurable (``skinbake bench normals``). A new method adds its
name to :data:`KERNEL_ORDER` and one branch below.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from skinbake.normals.blend import linear, overlay, partial_derivative, rnm, udn, unity_basis, whiteout
from skinbake.normals.blend._texel import detail_with_strength, finish, normalize3

#: Method name -> the code the kernel branches on.
KERNEL_ORDER: tuple[str, ...] = ("linear", "overlay", "partial_derivative", "whiteout", "udn", "unity_basis", "rnm")

_linear = linear.texel
_overlay = overlay.texel
_partial_derivative = partial_derivative.texel
_whiteout = whiteout.texel
_udn = udn.texel
_unity_basis = unity_basis.texel
_rnm = rnm.texel


@njit(parallel=True, cache=True)
def blend_kernel(code, base, detail, strength, mask, out):
    """Blend ``(N, 3)`` float32 ``base`` and ``detail`` into ``out`` with method ``code``.

    strength : float, detail slope scale; mask : (N,) or (1,) float32 weights in [0, 1].
    Returns the number of texels with a non-finite input value (their output is still
    finite: a non-finite vector counts as zero length); the caller reports them.
    """
    per_texel = mask.shape[0] == base.shape[0]
    bad = 0
    for i in prange(base.shape[0]):
        b0, b1, b2 = np.float64(base[i, 0]), np.float64(base[i, 1]), np.float64(base[i, 2])
        d0, d1, d2 = np.float64(detail[i, 0]), np.float64(detail[i, 1]), np.float64(detail[i, 2])
        m = np.float64(mask[i] if per_texel else mask[0])
        if not math.isfinite(b0 + b1 + b2 + d0 + d1 + d2 + m):  # float64 sum of float32s: no overflow
            bad += 1
        x1, y1, z1 = normalize3(b0, b1, b2, 0.0, 0.0, 1.0)
        x2, y2, z2 = detail_with_strength(d0, d1, d2, strength)
        if not (m == m):
            m = 0.0
        if code == 0:
            rx, ry, rz = _linear(x1, y1, z1, x2, y2, z2)
        elif code == 1:
            rx, ry, rz = _overlay(x1, y1, z1, x2, y2, z2)
        elif code == 2:
            rx, ry, rz = _partial_derivative(x1, y1, z1, x2, y2, z2)
        elif code == 3:
            rx, ry, rz = _whiteout(x1, y1, z1, x2, y2, z2)
        elif code == 4:
            rx, ry, rz = _udn(x1, y1, z1, x2, y2, z2)
        elif code == 5:
            rx, ry, rz = _unity_basis(x1, y1, z1, x2, y2, z2)
        else:
            rx, ry, rz = _rnm(x1, y1, z1, x2, y2, z2)
        rx, ry, rz = finish(rx, ry, rz, x1, y1, z1, m)
        out[i, 0], out[i, 1], out[i, 2] = rx, ry, rz
    return bad
