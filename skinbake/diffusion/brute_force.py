"""Brute-force reference: direct 2D normalised Gaussian convolution at chosen texels.

The reference the tests and ``skinbake bench blur`` measure every method
against: for each requested texel, the sum over every texel of the same
chart within ``truncate`` sigmas of the 2D kernel, divided by the sum of the
kernel weights used (normalised convolution, Knutsson and Westin 1993). The
kernel is the product of two 1D kernels at the texel's local sigma along U and
V: the sampled Gaussian ``exp(-k^2 / 2 s^2)`` (the "direct 2D convolution with
the same Gaussian"), or for sigmas below
:data:`~skinbake.diffusion.discrete_gaussian.SIGMA_SWITCH_TEXELS` Lindeberg's
discrete Gaussian, the sub-texel treatment skinbake adopts (exact variance).

Cost is O(sigma^2) per texel: use it on samples, never on whole large images.

:func:`surface_brute_force_at` is a second, independent reference: the Gaussian
on the surface itself, weighted by 3D distance, which is what texture-space
diffusion approximates (d'Eon and Luebke 2007, GPU Gems 3 ch. 14, sec. 14.4:
irradiance "convolved over the surface" by blurring it in UV space). It
measures the texture-space model, not an implementation: a per-axis stretch
cannot represent a UV layout whose U and V directions are not perpendicular on
the surface (shear), where the surface kernel is a tilted ellipse in texel
space (covariance ``sigma^2 (J^T J)^-1``, ``J`` the texel's mm-per-texel
Jacobian; an axis-aligned separable pair of passes has zero covariance).
"""

from __future__ import annotations

import numpy as np

from skinbake.diffusion.discrete_gaussian import SIGMA_SWITCH_TEXELS, discrete_gaussian_kernel


def kernel_1d(sigma_texels: float, truncate: float = 6.0) -> np.ndarray:
    """Normalised 1D kernel (2R+1,) for ``sigma_texels`` (see the module docstring for which kernel)."""
    if sigma_texels < SIGMA_SWITCH_TEXELS:
        k = discrete_gaussian_kernel(sigma_texels**2, 16)
    else:
        r = int(np.ceil(truncate * sigma_texels))
        n = np.arange(-r, r + 1)
        k = np.exp(-(n**2) / (2.0 * sigma_texels**2))
    return k / k.sum()


def brute_force_at(
    image: np.ndarray,
    sigma_mm: float | np.ndarray,
    stretch_mm_per_texel: np.ndarray,
    mask: np.ndarray,
    points_yx: np.ndarray,
    *,
    labels: np.ndarray | None = None,
    truncate: float = 6.0,
) -> np.ndarray:
    """Reference blur values at ``points_yx`` (P, 2) integer texels: (P, C) float64.

    image : (H, W, C); sigma_mm : scalar or (C,); stretch : (H, W, 2) mm per texel;
    mask : (H, W) bool; labels : optional (H, W) chart labels (default: 4-connected
    components of the mask) so that other charts do not contribute.
    """
    from scipy import ndimage

    img = np.asarray(image, dtype=np.float64)
    if img.ndim == 2:
        img = img[..., None]
    h, w, cc = img.shape
    sig = np.broadcast_to(np.asarray(sigma_mm, dtype=np.float64), (cc,))
    if labels is None:
        labels, _ = ndimage.label(mask)
    out = np.zeros((len(points_yx), cc), dtype=np.float64)
    for p, (y, x) in enumerate(np.asarray(points_yx, dtype=np.int64)):
        if not mask[y, x]:
            out[p] = img[y, x]
            continue
        su, sv = (float(s) for s in stretch_mm_per_texel[y, x])
        for c in range(cc):
            st_u = sig[c] / su if su > 0 else np.inf
            st_v = sig[c] / sv if sv > 0 else np.inf
            ku = kernel_1d(min(st_u, 2.0 * max(h, w) + 1.0), truncate)
            kv = kernel_1d(min(st_v, 2.0 * max(h, w) + 1.0), truncate)
            ru, rv = len(ku) // 2, len(kv) // 2
            y0, y1 = max(0, y - rv), min(h, y + rv + 1)
            x0, x1 = max(0, x - ru), min(w, x + ru + 1)
            k2 = np.outer(kv[y0 - y + rv : y1 - y + rv], ku[x0 - x + ru : x1 - x + ru])
            same = labels[y0:y1, x0:x1] == labels[y, x]
            wts = k2 * same
            out[p, c] = float((wts * img[y0:y1, x0:x1, c]).sum() / wts.sum())
    return out


def surface_brute_force_at(
    image: np.ndarray,
    sigma_mm: float,
    positions_mm: np.ndarray,
    area_mm2: np.ndarray,
    labels: np.ndarray,
    points_yx: np.ndarray,
    *,
    radius_texels: int,
    truncate: float = 4.0,
) -> np.ndarray:
    """The surface Gaussian of ``sigma_mm`` at ``points_yx`` (P, 2): (P, C) float64, NaN where the
    window was too small.

    Per point ``p`` (module docstring): ``sum_q f(q) w(q) / sum_q w(q)`` over the texels ``q`` of
    ``p``'s chart (``labels``, 0 outside every chart) within ``radius_texels`` along U and V, with
    ``w(q) = A(q) exp(-|X(q) - X(p)|^2 / (2 sigma^2))`` where ``|X(q) - X(p)| <= truncate sigma``
    (0 beyond): ``X`` the texel's surface position (``positions_mm`` (H, W, 3), e.g. the
    rasterised mesh positions) and ``A`` the surface area it stands for (``area_mm2`` (H, W),
    :class:`~skinbake.diffusion.stretch.StretchMap`'s ``area_mm2_per_texel``): the Riemann sum of
    the normalised convolution over the chart's surface (Knutsson and Westin 1993). 3D distance
    stands in for geodesic distance (they agree to second order over a kernel much narrower than
    the surface's radii of curvature). A point whose chart reaches the window's edge within
    ``truncate sigma`` (the kernel does not fit) gets NaN.
    """
    img = np.asarray(image, dtype=np.float64)
    if img.ndim == 2:
        img = img[..., None]
    h, w, cc = img.shape
    pos = np.asarray(positions_mm, dtype=np.float64)
    area = np.asarray(area_mm2, dtype=np.float64)
    r = int(radius_texels)
    reach2 = (truncate * float(sigma_mm)) ** 2
    out = np.full((len(points_yx), cc), np.nan)
    for k, (y, x) in enumerate(np.asarray(points_yx, dtype=np.int64)):
        lab = labels[y, x]
        if lab == 0:
            out[k] = img[y, x]
            continue
        y0, y1, x0, x1 = max(0, y - r), min(h, y + r + 1), max(0, x - r), min(w, x + r + 1)
        d2 = ((pos[y0:y1, x0:x1] - pos[y, x]) ** 2).sum(axis=-1)
        near = (labels[y0:y1, x0:x1] == lab) & (d2 <= reach2)
        rim = np.zeros(near.shape, dtype=bool)
        rim[0, :] |= y0 > 0
        rim[-1, :] |= y1 < h
        rim[:, 0] |= x0 > 0
        rim[:, -1] |= x1 < w
        if (near & rim).any():  # the kernel goes on past the window
            continue
        wts = np.where(near, area[y0:y1, x0:x1] * np.exp(-d2 / (2.0 * float(sigma_mm) ** 2)), 0.0)
        out[k] = (wts[..., None] * img[y0:y1, x0:x1]).sum(axis=(0, 1)) / wts.sum()
    return out
