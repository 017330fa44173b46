"""Normal maps blurred in millimetres by the diffusion profile, one per colour channel.

For the diffuse term under ambient/environment light, light scatters under the
skin before it leaves, so each colour channel sees the surface orientation
averaged over its own scattering footprint: red (long mean free path) sees a
smoother surface than blue. The blurred normal of channel ``c`` is the diffusion
profile ``R_c`` applied to the normal field and renormalised:

    n_c = normalize( sum_i w_ic G(v_i) * n ) / sum_i w_ic          (mode "sum_of_gaussians")

with the profile's sum-of-Gaussians fit, weights ``w_ic`` and variances ``v_i``
(mm^2), ``R_c(r) = sum_i w_ic G(v_i, r)`` (d'Eon and Luebke 2007, GPU Gems 3
ch. 14; REFERENCE.md section 1.1). Per-channel normals for the diffuse term are
the "pre-integrated normal maps" of Penner and Borshukov 2011 (GPU Pro 2,
"Pre-Integrated Skin Shading", section on bumps), here blurred by the profile. The
cheaper mode ``"variance_matched"`` uses one Gaussian per channel with the
profile's per-axis variance ``sum_i w_ic v_ic / sum_i w_ic`` (the second moment
of a mixture of 2D Gaussians is the weighted mean of their variances).

The blur itself is :func:`skinbake.diffusion.blur.blur_stack` (stretch-corrected,
no texel outside the chart mask contributes), applied to the unpacked vectors, or
at quality ``"sheared"`` :func:`skinbake.diffusion.fir_sheared.blur_sheared_stack` (the
shear-aware reference: U and V need not be perpendicular on the surface).
Texels outside the mask keep their unblurred normal.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from skinbake.errors import ParameterError, check_choice
from skinbake.normals.codec import normalize
from skinbake.normals.profile_mix import mix_normalised

BlurMode = Literal["sum_of_gaussians", "variance_matched"]
BLUR_MODES: tuple[str, ...] = ("sum_of_gaussians", "variance_matched")
CHANNELS: tuple[str, ...] = ("r", "g", "b")


def _check_profile(variances_mm2: np.ndarray, weights_rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(variances_mm2, dtype=np.float64)
    w = np.asarray(weights_rgb, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or w.shape != v.shape or v.shape[0] == 0:
        raise ParameterError(
            f"profile variances_mm2 and weights_rgb must both be (K, 3) with K >= 1; got {v.shape} and {w.shape}")
    if not (np.isfinite(v).all() and np.isfinite(w).all()) or (v < 0).any() or (w < 0).any():
        raise ParameterError("profile variances_mm2 and weights_rgb must be finite and >= 0")
    if (w.sum(axis=0) <= 0).any():
        raise ParameterError(f"profile weights_rgb sum to zero in some channel: {w.sum(axis=0).tolist()}")
    return v, w


def variance_matched_sigma_mm(variances_mm2: np.ndarray, weights_rgb: np.ndarray) -> np.ndarray:
    """(3,) per-channel sigma in mm of the single Gaussian with the profile's per-axis variance:
    ``sqrt(sum_i w_ic v_ic / sum_i w_ic)``."""
    v, w = _check_profile(variances_mm2, weights_rgb)
    return np.sqrt((w * v).sum(axis=0) / w.sum(axis=0))


def _widths_blurred(n: np.ndarray, sigmas: np.ndarray, stretch: np.ndarray, m: np.ndarray,
                    quality: str, shear: tuple | None = None) -> list[np.ndarray]:
    """``n`` (H, W, 3) blurred at each of ``sigmas`` (mm): one (H, W, 3) per width, from one
    :func:`skinbake.diffusion.blur.blur_stack` of the three components (the stack shares the planar
    copy, the charts and the pyramid levels between widths: the head's six widths at 2048^2
    0.80-0.90 s against 1.27-1.36 s for :func:`~skinbake.diffusion.blur.blur_mm` of the 18 channels
    stacked, within 6.6e-7 of it, Dec 25 2026)."""
    from skinbake.diffusion.blur import blur_stack

    return blur_stack(n, np.asarray(sigmas, dtype=np.float64) ** 2, stretch, m, quality=quality, shear=shear)


def blur_normals_by_profile(
    normals: np.ndarray,
    variances_mm2: np.ndarray,
    weights_rgb: np.ndarray,
    stretch_mm_per_texel: np.ndarray,
    mask: np.ndarray,
    *,
    mode: BlurMode = "sum_of_gaussians",
    quality: str = "default",
    shear: tuple | None = None,
) -> dict[str, np.ndarray]:
    """Per-channel blurred normals.

    Parameters
    ----------
    normals : ``(H, W, 3)`` unit normals (unpacked, any convention: blurring is linear).
    variances_mm2, weights_rgb : ``(K, 3)`` the profile's sum-of-Gaussians fit (the
        ``"profile"`` output's keys of the same names).
    stretch_mm_per_texel : ``(H, W, 2)`` mm per texel along U and V.
    mask : ``(H, W)`` bool, texels inside charts.
    mode : ``"sum_of_gaussians"`` (the profile itself) or ``"variance_matched"`` (one
        Gaussian per channel).
    quality : passed to the blur; ``"sheared"``: the shear-aware reference
        (:func:`skinbake.diffusion.fir_sheared.blur_sheared_stack`), which needs ``shear``.
    shear : ``(mu, spacing_t, labels)`` (H, W) each, :func:`skinbake.diffusion.fir_sheared.mesh_shear`.

    Returns
    -------
    ``{"r": (H, W, 3), "g": ..., "b": ...}`` float32 unit normals.
    """
    check_choice("normal blur mode", mode, BLUR_MODES)
    n = normalize(np.asarray(normals, dtype=np.float32))
    if n.ndim != 3 or n.shape[2] != 3:
        raise ParameterError(f"normals must have shape (H, W, 3); got {n.shape}")
    h, w = n.shape[:2]
    stretch = np.asarray(stretch_mm_per_texel, dtype=np.float32)
    m = np.asarray(mask, dtype=bool)
    if stretch.shape != (h, w, 2):
        raise ParameterError(f"stretch must have shape {(h, w, 2)}; got {stretch.shape}")
    if m.shape != (h, w):
        raise ParameterError(f"mask must have shape {(h, w)}; got {m.shape}")
    v, wts = _check_profile(variances_mm2, weights_rgb)
    if mode == "variance_matched":
        sigma = variance_matched_sigma_mm(v, wts)
        fields = _widths_blurred(n, sigma, stretch, m, quality, shear)  # field c is channel c's
        per_width = np.eye(3)
    else:
        sigmas = np.unique(np.sqrt(v))  # distinct widths across terms and channels
        fields = _widths_blurred(n, sigmas, stretch, m, quality, shear)
        # R_c = sum_i w_ic G(v_i) / sum_i w_ic: per channel, the weight of each distinct width
        index = {float(s): k for k, s in enumerate(sigmas)}
        per_width = np.zeros((3, len(sigmas)))
        for c in range(3):
            for i in range(v.shape[0]):
                per_width[c, index[float(np.sqrt(v[i, c]))]] += wts[i, c]
            per_width[c] /= wts[:, c].sum()
    # the mix and the renormalisation in one pass (float32: a few terms of unit vectors); zero-length
    # sums (opposite normals cancelling) and texels outside charts keep the input
    mixed = mix_normalised(fields, per_width, n, m)
    out = {name: mixed[c] for c, name in enumerate(CHANNELS)}
    return out
