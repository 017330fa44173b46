"""The discrete analogue of the Gaussian, for blurs narrower than a few texels.

Lindeberg 1990, "Scale-space for discrete signals", IEEE PAMI 12(3), eq. (19):
the kernel ``T(n; t) = exp(-t) I_n(t)`` (``I_n`` the modified Bessel function
of integer order) is the unique discrete kernel with the semigroup property
``T(.; s) * T(.; t) = T(.; s + t)``; it sums to 1 and its variance is exactly
``t`` texels^2, for every ``t >= 0``, including ``t < 1`` where a sampled
continuous Gaussian has the wrong variance (sigma = 0.3 texel sampled is a
near-identity kernel with variance ~1e-5, not 0.09). For ``t`` above a few
texels^2 it converges to the sampled Gaussian.

skinbake uses it for every blur whose local sigma is below
:data:`SIGMA_SWITCH_TEXELS` (the first published skin Gaussian, 0.08 mm, is
0.8 texel at 10 texels/mm). Kernels for spatially varying ``t`` come from a
table in ``t``: linear interpolation between two rows of the table is a
mixture of two kernels, so it still sums to 1 and its variance is still
exactly the interpolated ``t``.
"""

from __future__ import annotations

import numpy as np

#: Local sigmas (texels) below this use the discrete Gaussian FIR instead of a recursive filter.
SIGMA_SWITCH_TEXELS: float = 2.0

#: The switch of the pyramid's coarse blurs (texels): there the sampled Gaussian from this sigma up.
#: What a coarse blur stands for is the continuous Gaussian at the fine level (bilinearly
#: upsampled), and the discrete Gaussian's shape differs from it beyond the variance: its
#: cumulant-generating function is ``t (cosh s - 1)``, so every even cumulant is ``t`` (fourth
#: cumulant ``t``, a continuous Gaussian's 0). The coarse texels a level keeps have sigma >= the
#: level's coarse minimum (1.6 at the draft level, 2 at default), so the sampled Gaussian replaces
#: the discrete one wherever a coarse sigma is in [1.5, 2) (its variance, untruncated, is sigma^2
#: to 9e-18 relative at sigma 1.5, Poisson summation; the 4-sigma truncation takes 2.2e-4 off, the
#: same as at every wider sigma: 3.5e-4 at sigma 2; computed with mpmath, 50 digits): measured on white noise (1024^2, against the reference level), the draft stack's
#: Gaussians 4 and 5 (coarse sigma 1.77 and 1.64) went from RMS 4.9e-4 / 3.0e-4 to 1.3e-4 / 9.2e-5,
#: the six-map stack from 2.4e-4 to 8.0e-5 (Dec 24 2026); the default and high levels (coarse
#: sigma >= 2 and 3.5) are unchanged.
COARSE_SWITCH_TEXELS: float = 1.5

#: Table step in t = sigma^2 (texels^2).
TABLE_DT: float = 1.0 / 64.0

#: Largest t in the table (texels^2): covers sigma up to the switch.
TABLE_T_MAX: float = SIGMA_SWITCH_TEXELS**2 + 2 * TABLE_DT

#: Half-width of the table's kernels (texels); T(12; 4.03) < 1e-7.
TABLE_RADIUS: int = 14


def discrete_gaussian_kernel(t: float, radius: int) -> np.ndarray:
    """``T(n; t)`` for ``n = -radius..radius`` (Lindeberg 1990 eq. 19), float64 (2 radius + 1,).

    t : variance in texels^2, >= 0 (t = 0 gives the identity kernel).
    The kernel is renormalised over the window (the tail beyond it is below
    1e-7 for radius >= 4 sqrt(t) + 4).
    """
    from scipy.special import ive

    n = np.arange(-radius, radius + 1)
    if t <= 0.0:
        return (n == 0).astype(np.float64)
    k = ive(np.abs(n), t)  # ive(n, t) = exp(-t) I_n(t) for t > 0
    return k / k.sum()


def discrete_gaussian_table() -> np.ndarray:
    """Rows of ``T(n; t)`` for ``t = 0, dt, 2 dt, ...`` up to :data:`TABLE_T_MAX`.

    Returns float64 (rows, TABLE_RADIUS + 1): the half kernel ``n = 0..radius``
    (the kernel is symmetric).
    """
    rows = int(np.ceil(TABLE_T_MAX / TABLE_DT)) + 1
    table = np.zeros((rows, TABLE_RADIUS + 1), dtype=np.float64)
    for i in range(rows):
        table[i] = discrete_gaussian_kernel(i * TABLE_DT, TABLE_RADIUS)[TABLE_RADIUS:]
    return table


_TABLE: np.ndarray | None = None


def table() -> np.ndarray:
    """The cached table of :func:`discrete_gaussian_table`."""
    global _TABLE
    if _TABLE is None:
        _TABLE = discrete_gaussian_table()
    return _TABLE
