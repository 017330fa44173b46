"""Skin specular: Kelemen and Szirmay-Kalos 2001 with a Beckmann distribution.

Kelemen and Szirmay-Kalos 2001, "A microfacet based coupled specular-matte
BRDF model with importance sampling" (Eurographics short paper), as used for
skin by d'Eon and Luebke 2007 (GPU Gems 3, ch. 14, section 14.3, listings
14-1 and 14-2):

    f_spec(L, V) * N.L = rho_s * N.L * P_H(N.H) * F(H.V) / |L + V|^2

with ``P_H(c) = exp(-tan^2(a) / m^2) / (m^2 cos^4(a))``, ``c = cos a = N.H``
(the Beckmann distribution as written in listing 14-1, without the 1/pi of
its normalised form, so ``int P_H cos(a) dw = pi`` over the hemisphere), and
Schlick's Fresnel with ``F0 = 0.028`` for skin (listing 14-2). GPU Gems'
suggested values: roughness ``m = 0.3``, ``rho_s = 0.18``; the baked
specular mask scales ``rho_s`` per texel.
"""

from __future__ import annotations

import numpy as np

#: Skin's normal-incidence reflectance (GPU Gems 3 listing 14-2; n = 1.4).
SKIN_F0 = 0.028
#: Beckmann roughness and specular scale suggested in GPU Gems 3 section 14.3.
SKIN_ROUGHNESS_M = 0.3
SKIN_RHO_S = 0.18


def beckmann_ph(n_dot_h: np.ndarray, m: float) -> np.ndarray:
    """``P_H`` of GPU Gems 3 listing 14-1 (Beckmann, no 1/pi), zero for N.H <= 0."""
    c = np.clip(np.asarray(n_dot_h, dtype=np.float64), 0.0, 1.0)
    c2 = c * c
    with np.errstate(divide="ignore", invalid="ignore"):
        tan2 = np.where(c2 > 0, (1.0 - c2) / np.maximum(c2, 1e-30), np.inf)  # tan^2 a = (1 - cos^2) / cos^2
        ph = np.exp(-tan2 / (m * m)) / (m * m * np.maximum(c2 * c2, 1e-30))
    return np.where(c > 0, ph, 0.0)


def fresnel_schlick(h_dot_v: np.ndarray, f0: float = SKIN_F0) -> np.ndarray:
    """Schlick's approximation, GPU Gems 3 listing 14-2: ``x^5 + F0 (1 - x^5)``, x = 1 - H.V."""
    base = 1.0 - np.clip(np.asarray(h_dot_v, dtype=np.float64), 0.0, 1.0)
    e = base**5
    return e + f0 * (1.0 - e)


def ks_specular(
    normal: np.ndarray,
    to_light: np.ndarray,
    to_eye: np.ndarray,
    *,
    m: float = SKIN_ROUGHNESS_M,
    rho_s: np.ndarray | float = SKIN_RHO_S,
    f0: float = SKIN_F0,
) -> np.ndarray:
    """Reflected specular ``f_spec N.L`` (N,), listing 14-1; 0 where N.L <= 0.

    normal, to_light, to_eye : (N, 3) or (3,) unit vectors (to_light and to_eye
        point away from the surface). rho_s : scalar or (N,) (specular mask times scale).
    """
    n = np.atleast_2d(np.asarray(normal, dtype=np.float64))
    lt = np.broadcast_to(np.asarray(to_light, dtype=np.float64), n.shape)
    e = np.broadcast_to(np.asarray(to_eye, dtype=np.float64), n.shape)
    ndl = np.einsum("ij,ij->i", n, lt)
    h = lt + e  # unnormalised half vector, |h|^2 = 2 + 2 L.V
    hh = np.einsum("ij,ij->i", h, h)
    inv_len = 1.0 / np.sqrt(np.maximum(hh, 1e-30))
    hn = h * inv_len[:, None]
    ph = beckmann_ph(np.einsum("ij,ij->i", n, hn), m)
    fr = fresnel_schlick(np.einsum("ij,ij->i", hn, e), f0)
    spec = np.where((ndl > 0) & (hh > 1e-12), ph * fr / np.maximum(hh, 1e-12), 0.0)  # P_H F / dot(h, h)
    return np.maximum(spec, 0.0) * np.maximum(ndl, 0.0) * np.asarray(rho_s, dtype=np.float64)
