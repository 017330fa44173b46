"""Per-texel steps every blend method shares (numba, inlined into :mod:`._kernel`).

The blend kernel runs, for every texel ``i``:

1. base ``n1`` normalised (zero length -> ``(0, 0, 1)``);
2. detail ``n2`` normalised, its z clamped to the horizon (``z >= 0``: a tangent-space
   detail normal cannot point into the surface), then scaled by the detail strength
   ``s`` as a *slope* scale, see :func:`detail_with_strength`;
3. the method's formula ``r = f(n1, n2)`` (its module's ``texel``);
4. ``r`` normalised (zero length -> ``n1``);
5. the mask ``m`` in [0, 1]: ``normalize((1 - m) n1 + m r)`` (normalised linear
   interpolation on the sphere; ``m = 0`` gives ``n1`` exactly for every method;
   zero length -> ``n1``).

Arithmetic is float64 per texel; arrays are float32.
"""

from __future__ import annotations

import math

from numba import njit

ZERO_LENGTH = 1e-12  # squared length below which a vector is "no direction"


@njit(inline="always", cache=True)
def normalize3(x: float, y: float, z: float, fx: float, fy: float, fz: float):
    """``(x, y, z) / |(x, y, z)|``, or ``(fx, fy, fz)`` when the length is (near) zero or not finite."""
    l2 = x * x + y * y + z * z
    if not (l2 > ZERO_LENGTH) or not (l2 < 1e300):
        return fx, fy, fz
    inv = 1.0 / math.sqrt(l2)
    return x * inv, y * inv, z * inv


@njit(inline="always", cache=True)
def detail_with_strength(x: float, y: float, z: float, s: float):
    """Detail normal at strength ``s`` (step 2 above).

    Strength scales the tangent-plane slope: a detail normal ``(x, y, z)`` is the normal
    of a height field with gradient ``-(x, y) / z``; at strength ``s`` the gradient is
    ``s`` times that, whose normal is ``normalize(s x, s y, z)``. So strength 0 is flat,
    1 is as authored, and every result lies on the unit sphere (never a raw scale of
    the packed value). Consistent with the height-field ground truth: scaling the
    detail heights by ``s`` is exactly this. Above 1 the same direction is taken as
    ``normalize(x, y, z / s)``, which cannot overflow (``(s x)^2`` did from s ~ 1e151 on,
    and the detail came out flat).
    """
    x, y, z = normalize3(x, y, z, 0.0, 0.0, 1.0)
    if z < 0.0:
        z = 0.0
    if s > 1.0:
        z /= s
    elif s != 1.0:
        x *= s
        y *= s
    return normalize3(x, y, z, 0.0, 0.0, 1.0)


@njit(inline="always", cache=True)
def finish(rx: float, ry: float, rz: float, x1: float, y1: float, z1: float, m: float):
    """Steps 4 and 5: normalise the blend and apply the mask weight ``m``."""
    rx, ry, rz = normalize3(rx, ry, rz, x1, y1, z1)
    if m >= 1.0:
        return rx, ry, rz
    if not (m > 0.0):
        return x1, y1, z1
    return normalize3((1.0 - m) * x1 + m * rx, (1.0 - m) * y1 + m * ry, (1.0 - m) * z1 + m * rz, x1, y1, z1)
