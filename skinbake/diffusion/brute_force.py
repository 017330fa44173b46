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
