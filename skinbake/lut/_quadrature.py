"""Quality levels and the cumulative quadrature both pre-integrated LUTs use.

Both LUT integrals have kinks (``saturate(cos)`` at the terminator, the ends
of a penumbra ramp) whose positions depend on the texel, and a weight that can
be far narrower than the domain (a 0.08 mm Gaussian on a 300 mm ring). A
fixed grid is slow to converge on both. Instead every LUT row is split into
panels at

- every kink position the row's texels need (so no panel contains a kink),
- ``panels_per_octave`` geometric breakpoints over the profile's scales
  (so every panel is small relative to the weight's local structure),
- ``uniform_panels`` evenly spaced breakpoints over the whole domain (so no
  panel is large, however few texels a row has),

each panel is integrated with ``order``-point Gauss-Legendre, and the running
sums give the integrals from the row start to *every* breakpoint at once.
A texel's value is then a combination of these cumulative integrals at its
own kink positions: O(1) per texel after O(panels x order) per row.

| level | Gauss-Legendre order | panels per octave | uniform panels |
| --- | --- | --- | --- |
| draft | 1 (midpoint) | 1 | 16 |
| default | 2 | 2 | 32 |
| high | 3 | 4 | 64 |
| reference | 6 | 8 | 128 |

``skinbake bench lut`` measures the error of each level against an adaptive
Gauss-Kronrod reference; "default" is the cheapest level measured under
1e-4 max error for a 256 x 256 table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from skinbake.errors import check_choice


@dataclass(frozen=True)
class QuadratureLevel:
    name: str
    order: int
    panels_per_octave: int
    uniform_panels: int


QUALITY_LEVELS: dict[str, QuadratureLevel] = {
    "draft": QuadratureLevel("draft", 1, 1, 16),
    "default": QuadratureLevel("default", 2, 2, 32),
    "high": QuadratureLevel("high", 3, 4, 64),
    "reference": QuadratureLevel("reference", 6, 8, 128),
}
DEFAULT_QUALITY = "default"


def quality_level(name: str) -> QuadratureLevel:
    return QUALITY_LEVELS[check_choice("LUT quality", name, QUALITY_LEVELS)]


@lru_cache(maxsize=16)
def gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes on [-1, 1] and weights of the ``order``-point Gauss-Legendre rule."""
    return np.polynomial.legendre.leggauss(order)


def profile_breakpoints(lo_mm: float, hi_mm: float, panels_per_octave: int,
                        kinks_mm: np.ndarray | None = None) -> np.ndarray:
    """Geometric breakpoints from ``lo`` to ``hi`` (mm), ``panels_per_octave`` per doubling, and the
    profile's ``kinks_mm`` between them (:meth:`~skinbake.profiles._base.DiffusionProfile.kinks_mm`:
    a Gauss-Legendre panel across a square-root kink of a tabulated profile's line spread lost
    6e-4 at the default level, a tester's brute force, Dec 2026)."""
    n = max(1, int(np.ceil(np.log2(max(hi_mm / lo_mm, 2.0)) * panels_per_octave)))
    geo = np.geomspace(lo_mm, hi_mm, n + 1)
    if kinks_mm is None or not np.size(kinks_mm):
        return geo
    k = np.asarray(kinks_mm, dtype=np.float64)
    return np.union1d(geo, k[(k > lo_mm) & (k < hi_mm)])


def cumulative_integrals(
    breaks: np.ndarray,
    integrand: Callable[[np.ndarray, np.ndarray], np.ndarray],
    level: QuadratureLevel,
    *,
    support: np.ndarray | None = None,
    columns: int | None = None,
) -> np.ndarray:
    """Integrals from each row's smallest breakpoint to every breakpoint.

    breaks : (H, B) breakpoints per row, any order, finite.
    integrand : ``f(x, row)`` for nodes ``x`` (M,) of rows ``row`` (M,) -> ``(M, F)``,
        smooth between breakpoints.
    support : optional (H,): the integrand of row h is 0 (negligible) beyond
        ``support[h]``; panels starting there are not evaluated.
    columns : return only the first ``columns`` breakpoints (default: all).
    Returns ``(H, B', F)``: ``out[h, b] = int_{min(breaks[h])}^{breaks[h, b]} f dx``.
    """
    h, nb = breaks.shape
    b = np.sort(breaks, axis=1)
    xi, wi = gauss_legendre(level.order)
    half = 0.5 * (b[:, 1:] - b[:, :-1])                              # (H, B-1)
    live = half > 0
    if support is not None:
        live &= b[:, :-1] < np.asarray(support, dtype=np.float64)[:, None]
    rows, cols = np.nonzero(live)
    hl = half[rows, cols]
    x = (b[rows, cols] + hl)[:, None] + hl[:, None] * xi              # (M, m) Gauss-Legendre nodes
    f = integrand(x.ravel(), np.repeat(rows, level.order))
    nf = f.shape[-1]
    sums = np.einsum("pmf,m->pf", f.reshape(-1, level.order, nf), wi) * hl[:, None]
    panel = np.zeros((h, nb - 1, nf))
    panel[rows, cols] = sums
    cum_sorted = np.zeros((h, nb, nf))
    np.cumsum(panel, axis=1, out=cum_sorted[:, 1:])
    # where each requested breakpoint landed: one searchsorted over all rows, each row shifted
    # past the previous one (equal breakpoints share a cumulative value, so any match will do)
    want = breaks[:, : (nb if columns is None else columns)]
    span = float(b[:, -1].max() - b[:, 0].min()) + 1.0
    shift = (np.arange(h) * span)[:, None] - b[:, :1]
    flat = (b + shift).ravel()
    pos = np.searchsorted(flat, (want + shift).ravel()).reshape(want.shape) - (np.arange(h) * nb)[:, None]
    pos = np.clip(pos, 0, nb - 1)
    return cum_sorted[np.arange(h)[:, None], pos]
