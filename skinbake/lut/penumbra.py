"""Pre-integrated shadow penumbrae (Penner and Borshukov 2011).

Penner, E. and Borshukov, G., "Pre-Integrated Skin Shading", GPU Pro 2,
2011 (the chapter's pre-integrated scattering into shadow penumbrae); the
parameterisation follows NVIDIA FaceWorks' ``GFSDK_FaceWorks_GenerateShadowLUT``
(penumbra width axis, ``shadow_sharpening``).

Model. A filtered shadow map gives a shadow value ``p`` in [0, 1] across a
penumbra of world-space width ``w`` (mm). The filter's transfer function is
taken to be ``smoothstep``, so ``p`` is read as the position
``q = smoothstep^-1(p)`` across the penumbra (exact inverse:
``q = 1/2 - sin(asin(1 - 2p) / 3)``). The true shadow is ``sharpening``
times narrower (``L = w / sharpening``, centred on the filter's penumbra):
at an offset ``t`` (mm) across the edge it is
``shadow(t) = smoothstep(clamp((t - t_lo) / L, 0, 1))`` with
``t_lo = w (1/2 - q) - L/2``. Light scattered under the skin blurs that
edge with the profile's line spread (the edge is straight)::

    LUT(p, w) = int shadow(t) P(t) dt

with the profile normalised to a total reflectance of 1 per channel. A
zero-width profile gives ``smoothstep(clamp(sharpening (q - 1/2) + 1/2))``
(= ``p`` with no sharpening); values lie in [0, 1] and are non-decreasing
in ``p``.

Evaluation (derived here): with ``u = t - t_lo`` and the moments
``M_j = int t^j P dt`` over ``[t_lo, t_lo + L]``,
``int (3u^2/L^2 - 2u^3/L^3) P dt =
3/L^2 (M2 - 2 a M1 + a^2 M0) - 2/L^3 (M3 - 3 a M2 + 3 a^2 M1 - a^3 M0)``
(``a = t_lo``), plus ``int_{t_lo+L} P dt`` for the lit side. The moments of
all texels of a row come from one set of cumulative integrals
``F_j(a) = int_0^a t^j P dt`` on ``[0, T]`` (T = the profile's extent;
``P`` is even, so ``int_0^{-a} = (-1)^(j+1) F_j(a)``; starting at 0 keeps
the moments small near the edge); the mass beyond ``+-T`` (exactly
``1/2 - F_0(T)`` on each side) is given the shadow value at ``+-T``.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from skinbake.errors import ParameterError, check_choice
from skinbake.lut._axes import check_range, check_size, u_centres, v_centres
from skinbake.lut._quadrature import DEFAULT_QUALITY, cumulative_integrals, profile_breakpoints, quality_level
from skinbake.profiles._base import DiffusionProfile

#: FaceWorks' shadow LUT defaults: penumbra width 8 to 100 mm, sharpening 10.
DEFAULT_WIDTH_RANGE_MM = (8.0, 100.0)
DEFAULT_SHARPENING = 10.0

#: Largest sharpening taken. The ramp's moment form below loses about eps (sharpening / 2)^3 to
#: cancellation (the moments about 0 are ~ (w / L)^3 times the ramp's integral; an estimate: ~3e-8
#: at 1000). Measured against the step-edge limit at 64 x 16 (a tester's comparison, Dec 2026): max
#: error 5.8e-5 at 2e4, 0.27 at 3e5, 1.0 at 1e6 (a shadowed texel read fully lit). Against the adaptive reference
#: (:func:`skinbake.lut.reference.penumbra_reference`, 32 x 32, Dec 2026) the default level's
#: error at 1000 is that at 10 (3.0e-5 / 3.6e-5 for the d'Eon sum of Gaussians). A true penumbra
#: 1000 times narrower than the filter's is a hard shadow edge for any skin profile.
MAX_SHARPENING = 1000.0
V_AXES = ("inverse_width", "width")
_CHUNK_ELEMENTS = 3_000_000


def smoothstep_inverse(p: np.ndarray) -> np.ndarray:
    """``q`` with ``3q^2 - 2q^3 = p`` on [0, 1]: ``q = 1/2 - sin(asin(1 - 2p) / 3)``."""
    p = np.clip(np.asarray(p, dtype=np.float64), 0.0, 1.0)
    return 0.5 - np.sin(np.arcsin(1.0 - 2.0 * p) / 3.0)


def sharpened_shadow(sigma: np.ndarray) -> np.ndarray:
    """``smoothstep(clamp(sigma, 0, 1))``."""
    s = np.clip(sigma, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def _check_sharpening(sharpening: float) -> float:
    try:
        k = float(sharpening)
    except (TypeError, ValueError):
        raise ParameterError(f"sharpening: expected a number in [1, {MAX_SHARPENING:g}], got {sharpening!r}") from None
    if isinstance(sharpening, bool) or not np.isfinite(k) or not 1.0 <= k <= MAX_SHARPENING:
        raise ParameterError(f"sharpening: expected a number in [1, {MAX_SHARPENING:g}], got {sharpening!r}")
    return k


def preintegrate_penumbra(
    profile: DiffusionProfile,
    shadow: Any,
    width_mm: Any,
    *,
    sharpening: float = DEFAULT_SHARPENING,
    quality: str = DEFAULT_QUALITY,
) -> np.ndarray:
    """Scattered shadow for every (width, shadow value): ``(K,) x (W,) -> (K, W, 3)`` float64 in [0, 1].

    shadow : (W,) unscattered shadow values in [0, 1].
    width_mm : (K,) penumbra widths in mm, > 0.
    sharpening : >= 1, how much narrower the true penumbra is than the filter's.
    """
    level = quality_level(quality)
    k_sharp = _check_sharpening(sharpening)
    p = np.atleast_1d(np.asarray(shadow, dtype=np.float64))
    if p.ndim != 1 or not np.isfinite(p).all() or (p < 0).any() or (p > 1).any():
        raise ParameterError(f"shadow: expected values in [0, 1], got {np.asarray(shadow).tolist()}")
    width = np.atleast_1d(np.asarray(width_mm, dtype=np.float64))
    if width.ndim != 1 or not np.isfinite(width).all() or (width <= 0).any():
        raise ParameterError(f"width_mm: expected penumbra widths > 0 mm, got {width.tolist()}")
    prof = profile.normalized()
    delta = prof.delta_rgb
    q = smoothstep_inverse(p)
    lo, hi = prof.scales_mm()
    s_breaks = profile_breakpoints(lo, hi, level.panels_per_octave, prof.kinks_mm())
    big_t = float(s_breaks[-1])
    uniform = np.linspace(0.0, big_t, level.uniform_panels + 1)[1:-1]
    w = p.size
    nb = 2 + 2 * w + s_breaks.size + uniform.size
    out = np.empty((width.size, w, 3))
    rows = max(1, _CHUNK_ELEMENTS // (12 * (nb - 1) * level.order))
    for start in range(0, width.size, rows):
        wmm = width[start:start + rows][:, None]                         # (h, 1)
        length = wmm / k_sharp
        t_lo = np.clip(wmm * (0.5 - q[None, :]) - 0.5 * length, -big_t, big_t)   # (h, W)
        t_hi = np.clip(wmm * (0.5 - q[None, :]) + 0.5 * length, -big_t, big_t)
        h = wmm.shape[0]
        # P is even: integrate on [0, T] from 0 (keeps the moments small near the edge)
        breaks = np.concatenate([
            np.zeros((h, 1)), np.full((h, 1), big_t), np.abs(t_lo), np.abs(t_hi),
            np.broadcast_to(s_breaks, (h, s_breaks.size)), np.broadcast_to(uniform, (h, uniform.size)),
        ], axis=1)

        def integrand(t: np.ndarray, row: np.ndarray) -> np.ndarray:
            f = np.empty(t.shape + (12,))
            f[:, 0:3] = prof.line_spread(t)
            tt = t[:, None]
            for j in range(1, 4):
                np.multiply(f[:, 3 * (j - 1):3 * j], tt, out=f[:, 3 * j:3 * j + 3])
            return f

        cum = cumulative_integrals(breaks, integrand, level, columns=2 + 2 * w)   # (h, 2 + 2W, 12), from 0

        def signed(block: np.ndarray, t: np.ndarray) -> list[np.ndarray]:
            # G_j(t) = int_0^t x^j P dx = sign(t)^(j+1) F_j(|t|)
            sg = np.sign(t)[..., None]
            return [block[..., 3 * j:3 * j + 3] * (sg if j % 2 == 0 else 1.0) for j in range(4)]

        g_lo = signed(cum[:, 2:2 + w, :], t_lo)
        g_hi = signed(cum[:, 2 + w:2 + 2 * w, :], t_hi)
        mom = [g_hi[j] - g_lo[j] for j in range(4)]                      # M_j over [t_lo, t_hi]
        a = (wmm * (0.5 - q[None, :]) - 0.5 * length)[..., None]         # unclipped ramp start
        ln = length[..., None]
        ramp = (3.0 / ln**2 * (mom[2] - 2 * a * mom[1] + a**2 * mom[0])
                - 2.0 / ln**3 * (mom[3] - 3 * a * mom[2] + 3 * a**2 * mom[1] - a**3 * mom[0]))
        half_mass = cum[:, 1, 0:3][:, None, :]                           # int_0^T P
        lit = half_mass - g_hi[0]                                        # int_{t_hi}^{T} P
        tail = np.maximum(0.5 * (1.0 - delta) - half_mass, 0.0)          # mass beyond T on each side
        a2 = a[..., 0]
        sh_pos = sharpened_shadow((big_t - a2) / length)[..., None]
        sh_neg = sharpened_shadow((-big_t - a2) / length)[..., None]
        sh_0 = sharpened_shadow((0.0 - a2) / length)[..., None]
        out[start:start + rows] = ramp + lit + tail * (sh_pos + sh_neg) + delta * sh_0
    return np.clip(out, 0.0, 1.0)


def penumbra_lut_axes(size: Any, width_range_mm: Any = DEFAULT_WIDTH_RANGE_MM,
                      v_axis: Literal["inverse_width", "width"] = "inverse_width") -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre axes: shadow ``p (W,) = u``; width ``(H,)`` mm per row (row 0 = top).

    ``v_axis = "inverse_width"``: ``1/w = 1/hi + v (1/lo - 1/hi)`` (as FaceWorks; the narrow
    penumbrae, where scattering shows, get most rows). ``"width"``: ``w = lo + v (hi - lo)``.
    """
    wdt, hgt = check_size(size)
    lo, hi = check_range("width_range_mm", width_range_mm, lo_min=0.0)
    if lo <= 0:
        raise ParameterError(f"width_range_mm: lower bound must be > 0 mm, got {lo:g}")
    check_choice("v_axis", v_axis, V_AXES)
    v = v_centres(hgt)
    if v_axis == "inverse_width":
        width = 1.0 / (1.0 / hi + v * (1.0 / lo - 1.0 / hi))
    else:
        width = lo + v * (hi - lo)
    return u_centres(wdt), width


def penumbra_lut(
    profile: DiffusionProfile,
    size: Any = (256, 256),
    width_range_mm: Any = DEFAULT_WIDTH_RANGE_MM,
    *,
    v_axis: Literal["inverse_width", "width"] = "inverse_width",
    sharpening: float = DEFAULT_SHARPENING,
    quality: str = DEFAULT_QUALITY,
    exact_ends: bool = True,
) -> np.ndarray:
    """The penumbra LUT image ``(H, W, 3)`` float32, linear, in [0, 1] (axes: :func:`penumbra_lut_axes`).

    ``exact_ends`` (default): each row and channel mapped affinely so that the shadow values 0 and 1
    give exactly 0 and 1 (:func:`exact_ends_map`), and the first and last columns (the texel centres
    a shadow value of 0 or 1 reads under clamp addressing, 0.5 / W from the ends) set to 0 and 1; a
    reviewer measured 0.0055 / 0.9945 there at 256 columns, 0.012 / 0.988 at 64, for Burley. False:
    the integral :func:`preintegrate_penumbra` as it is.
    """
    p, width = penumbra_lut_axes(size, width_range_mm, v_axis)
    if not exact_ends:
        return preintegrate_penumbra(profile, p, width, sharpening=sharpening, quality=quality).astype(np.float32)
    # the ends in the same call (a second call's per-row set-up cost 0.04-0.07 s of 0.19 s at 256^2)
    full = preintegrate_penumbra(profile, np.concatenate([[0.0], p, [1.0]]), width, sharpening=sharpening,
                                 quality=quality)
    lut = exact_ends_map(full[:, 1:-1], full[:, :1], full[:, -1:])
    if lut.shape[1] >= 2:  # the end columns hold texel centres 0.5 / W from the ends; a shader's u = 0
        lut[:, 0], lut[:, -1] = 0.0, 1.0  # or 1 reads them (clamp addressing): pinned (0.0055 at 256)
    return lut.astype(np.float32)


def exact_ends_map(lut: np.ndarray, at_0: np.ndarray, at_1: np.ndarray) -> np.ndarray:
    """``(lut - at_0) / (at_1 - at_0)`` clipped to [0, 1], per row and channel (``at_0``, ``at_1``
    (K, 1, 3): the integral at the shadow values 0 and 1); rows whose ends are less than 1e-9
    apart are left as they are.

    Why (derived here): the shader reads this LUT at every texel, and a texel outside any penumbra
    has the shadow value 0 or 1, the same as one at the penumbra's end, where the integral leaks
    the profile's tail across the modelled width: 0.057 / 0.943 in red at 8 mm for Burley's skin1
    (0.063 / 0.937 for the dipole, 0.006 / 0.994 for d'Eon's six Gaussians, a tester's brute force,
    Dec 2026), so every lit texel lost up to 6 % of its red. NVIDIA FaceWorks'
    ``GFSDK_FaceWorks_GenerateShadowLUT`` forces its shadowed end to 0 with a linear fade over the
    first 4 % of the columns, and leaves its lit end below 1; the affine map fixes both ends,
    keeps the LUT non-decreasing in the shadow value and is the identity for a zero-width profile.
    """
    den = at_1 - at_0
    ok = den > 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        mapped = np.clip((lut - at_0) / np.where(ok, den, 1.0), 0.0, 1.0)
    return np.where(ok, mapped, lut)
