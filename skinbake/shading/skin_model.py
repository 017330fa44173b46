"""The skin shading model that consumes the baked assets, per shaded point.

Per light ``l`` (direction ``L`` towards the light, colour ``E``):

    diffuse     = A_d * E * D(N_c . L, k)         Penner and Borshukov 2011
    specular    = E * rho_s(mask) f_spec N.L      Kelemen and Szirmay-Kalos 2001 (GPU Gems 3 14-1)
    translucent = A_d * E * T(d) sat(0.3 - N.L)   Jimenez et al. 2010

``A_d`` is the diffuse albedo: the six blurred maps recombined with the
profile's per-channel weights when texture-space diffusion was baked
(d'Eon and Luebke 2007, eq. 14-3), else the albedo map. ``D`` is the
pre-integrated curvature LUT at the baked curvature ``k`` (without a LUT,
``sat(N.L)``); ``N_c`` is the per-channel blurred normal where baked, else the
shading normal. The specular term uses the detail-blended normal. An ambient
term ``A_d * ambient`` is added once. :func:`shade_lambert` is the baseline:
``A * E * sat(N.L) + A * ambient``.

Every term can be switched off (``SkinModel`` fields) to show its effect.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from skinbake.errors import ParameterError
from skinbake.shading import jimenez2010, kelemen_szirmay_kalos
from skinbake.shading.lut_mapping import LutMapping
from skinbake.shading.preintegrated import preintegrated_diffuse


@dataclass(frozen=True)
class Light:
    """A directional light. direction: towards the light (normalised here); color: linear RGB times intensity."""

    direction: tuple[float, float, float]
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def unit_direction(self) -> np.ndarray:
        d = np.asarray(self.direction, dtype=np.float64)
        n = float(np.linalg.norm(d))
        if not np.isfinite(n) or n < 1e-12:
            raise ParameterError(f"light direction must be a non-zero finite vector; got {self.direction!r}")
        return d / n


@dataclass
class SkinSurface:
    """Per-point inputs, N points. Arrays are float64; optional ones may be None.

    albedo : (N, 3) linear albedo (unblurred)
    normal : (N, 3) unit shading normal (base + detail normal maps)
    position_mm : (N, 3) world position
    diffuse_albedo : (N, 3) recombined blurred albedo (texture-space diffusion)
    diffuse_normals : (N, 3, 3) unit normal per colour channel [point, channel, xyz] (blurred normals)
    curvature_per_mm : (N,) curvature magnitude in 1/mm
    thickness_mm : (N,) local thickness in mm
    specular_mask : (N,) in [0, 1], scales rho_s
    """

    albedo: np.ndarray
    normal: np.ndarray
    position_mm: np.ndarray
    diffuse_albedo: np.ndarray | None = None
    diffuse_normals: np.ndarray | None = None
    curvature_per_mm: np.ndarray | None = None
    thickness_mm: np.ndarray | None = None
    specular_mask: np.ndarray | None = None


@dataclass
class SkinModel:
    """The shading model's assets and switches.

    lut : (H, W, 3+) curvature LUT or None (then D = sat(N.L))
    mapping : its curvature range (required with ``lut``)
    variances_mm2, weights_rgb : (6, 3) profile Gaussians for translucency (None: no translucency)
    """

    lut: np.ndarray | None = None
    mapping: LutMapping | None = None
    lut_storage: str = "direct"
    variances_mm2: np.ndarray | None = None
    weights_rgb: np.ndarray | None = None
    roughness_m: float = kelemen_szirmay_kalos.SKIN_ROUGHNESS_M
    rho_s: float = kelemen_szirmay_kalos.SKIN_RHO_S
    ambient: float = 0.03
    use_lut: bool = True
    use_diffusion_maps: bool = True
    use_blurred_normals: bool = True
    use_specular: bool = True
    use_translucency: bool = True
    translucency_scale: float = 1.0
    notes: list[str] = field(default_factory=list)


@dataclass
class ShadingTerms:
    """Each term (N, 3) and their sum."""

    diffuse: np.ndarray
    specular: np.ndarray
    translucency: np.ndarray
    ambient: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.diffuse + self.specular + self.translucency + self.ambient


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...j,...j->...", a, b)


def shade_lambert(albedo: np.ndarray, normal: np.ndarray, lights: list[Light], *, ambient: float = 0.03) -> np.ndarray:
    """``A (ambient + sum_l E_l sat(N.L_l))``, (N, 3)."""
    a = np.asarray(albedo, dtype=np.float64)
    out = a * ambient
    for light in lights:
        ndl = np.clip(_dot(normal, light.unit_direction()), 0.0, None)
        out = out + a * np.asarray(light.color, dtype=np.float64) * ndl[:, None]
    return out


def shade_skin(surface: SkinSurface, lights: list[Light], model: SkinModel, eye_mm: np.ndarray) -> ShadingTerms:
    """All terms of the model (module docstring) for N points, each (N, 3) float64, finite."""
    n = np.asarray(surface.normal, dtype=np.float64)
    count = n.shape[0]
    a_d = surface.albedo
    if model.use_diffusion_maps and surface.diffuse_albedo is not None:
        a_d = surface.diffuse_albedo
    a_d = np.asarray(a_d, dtype=np.float64)
    to_eye = np.asarray(eye_mm, dtype=np.float64)[None, :] - surface.position_mm
    to_eye /= np.maximum(np.linalg.norm(to_eye, axis=1, keepdims=True), 1e-12)
    diffuse = np.zeros((count, 3))
    specular = np.zeros((count, 3))
    trans = np.zeros((count, 3))
    use_lut = model.use_lut and model.lut is not None and surface.curvature_per_mm is not None
    if use_lut and model.mapping is None:
        raise ParameterError("a curvature LUT needs its curvature range (SkinModel.mapping)")
    for light in lights:
        ldir = light.unit_direction()
        color = np.asarray(light.color, dtype=np.float64)
        if model.use_blurred_normals and surface.diffuse_normals is not None:
            ndl_c = _dot(surface.diffuse_normals, ldir)  # (N, 3): one N.L per channel
        else:
            ndl_c = np.repeat(_dot(n, ldir)[:, None], 3, axis=1)
        if use_lut:
            d = preintegrated_diffuse(model.lut, ndl_c, surface.curvature_per_mm, model.mapping,
                                      storage=model.lut_storage)
        else:
            d = np.clip(ndl_c, 0.0, 1.0)
        diffuse += a_d * color * d
        if model.use_specular:
            mask = 1.0 if surface.specular_mask is None else surface.specular_mask
            spec = kelemen_szirmay_kalos.ks_specular(n, ldir, to_eye, m=model.roughness_m, rho_s=model.rho_s * mask)
            specular += spec[:, None] * color
        if (model.use_translucency and surface.thickness_mm is not None
                and model.variances_mm2 is not None and model.weights_rgb is not None):
            t = jimenez2010.translucency(n, ldir, surface.thickness_mm, model.variances_mm2, model.weights_rgb)
            trans += a_d * color * t * model.translucency_scale
    terms = ShadingTerms(diffuse=diffuse, specular=specular, translucency=trans, ambient=a_d * model.ambient)
    for name in ("diffuse", "specular", "translucency", "ambient"):
        arr = getattr(terms, name)
        setattr(terms, name, np.where(np.isfinite(arr), arr, 0.0))
    return terms
