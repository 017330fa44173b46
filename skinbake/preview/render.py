"""Render a bake: the skin model with the baked assets beside plain Lambert.

Deferred shading on the CPU: rasterise once (:mod:`.raster`) into a G-buffer,
interpolate UV, normal, tangent and position per pixel (perspective-correct),
sample every map at the pixel's UV with bilinear filtering (as a GPU sampler
would), and shade with :func:`skinbake.shading.shade_skin` and
:func:`skinbake.shading.shade_lambert`. Both views use the same geometry,
albedo, base normal map, lights and ambient, so their difference is the
effect of the baked assets.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from skinbake.errors import ParameterError
from skinbake.preview.assets import NormalMap, PreviewAssets
from skinbake.preview.camera import Camera, frame_mesh
from skinbake.preview.raster import GBuffer, rasterize
from skinbake.shading.lut_mapping import curvature_for_lut
from skinbake.shading.normals import tangent_to_world, unpack_normal, vertex_tangents
from skinbake.shading.skin_model import Light, ShadingTerms, SkinModel, SkinSurface, shade_lambert, shade_skin
from skinbake.shading.texture_space import recombine_blurs

#: A neutral skin tone (linear) for characters without an albedo map.
DEFAULT_ALBEDO = (0.60, 0.36, 0.28)
#: d'Eon and Luebke 2007 six-Gaussian skin profile (REFERENCE.md 1.1), used for
#: translucency when the bake recorded no profile.
DEON_VARIANCES_MM2 = np.array([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
DEON_WEIGHTS_RGB = np.array([
    [0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.000],
    [0.113, 0.007, 0.007], [0.358, 0.004, 0.000], [0.078, 0.000, 0.000],
])
BACKGROUND = (0.02, 0.02, 0.025)


@dataclass
class PreviewRender:
    """Images (H, W, 3) linear float64 and the pixel mask; ``terms`` per covered pixel."""

    lambert: np.ndarray
    skin: np.ndarray
    mask: np.ndarray
    terms: ShadingTerms
    surface: SkinSurface
    notes: list[str] = field(default_factory=list)


def vertex_normals(mesh) -> np.ndarray:
    """Area-weighted normals computed on the position-welded mesh (smooth across UV seams), per source vertex."""
    welded = mesh.weld(1e-6)
    p = welded.positions_mm
    f = welded.faces
    fn = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])  # |fn| = 2 x area
    acc = np.zeros_like(p)
    for k in range(3):
        np.add.at(acc, f[:, k], fn)
    n = np.linalg.norm(acc, axis=1, keepdims=True)
    acc = np.where(n > 1e-20, acc / np.where(n > 1e-20, n, 1.0), [[0.0, 0.0, 1.0]])
    return acc[welded.vertex_to_position]


def sample_texture(image: np.ndarray, uv: np.ndarray, decode_taps=None) -> np.ndarray:
    """Bilinear, clamp-to-edge lookup of ``image`` (H, W) or (H, W, C) at ``uv`` (N, 2): (N, C) float64.

    The same texel-centre convention and result as :func:`skinbake.texture.sampling.sample_bilinear`
    (``x = u W - 0.5``, ``y = (1 - v) H - 0.5``), but it gathers the four taps from the image in its own
    dtype instead of converting the whole image to float64 first (a 4096^2 RGB map would be 400 MB).
    ``decode_taps`` ((N, C) -> (N, C')): applied to each gathered tap before the blend, which is the
    lookup of the map with every texel so decoded (a per-texel decoding).
    """
    img = image if image.ndim == 3 else image[..., None]
    h, w = img.shape[:2]
    x = uv[:, 0] * w - 0.5
    y = (1.0 - uv[:, 1]) * h - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[:, None]
    fy = (y - y0)[:, None]
    xi = np.clip(x0.astype(np.int64), 0, w - 1)
    yi = np.clip(y0.astype(np.int64), 0, h - 1)
    xj = np.clip(x0.astype(np.int64) + 1, 0, w - 1)
    yj = np.clip(y0.astype(np.int64) + 1, 0, h - 1)
    if decode_taps is None:
        tap = lambda yy, xx: img[yy, xx].astype(np.float64)  # noqa: E731 - four gathers
    else:
        tap = lambda yy, xx: np.asarray(decode_taps(img[yy, xx]), dtype=np.float64)  # noqa: E731
    return (tap(yi, xi) * (1 - fx) * (1 - fy) + tap(yi, xj) * fx * (1 - fy)
            + tap(yj, xi) * (1 - fx) * fy + tap(yj, xj) * fx * fy)


def _sample(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    return sample_texture(image, uv)


def _world_normals(nm: NormalMap, uv, normal, tangent) -> np.ndarray:
    px = sample_texture(nm.pixels, uv, nm.decode_taps)
    if nm.packed:
        n_ts = unpack_normal(px, green=nm.green)
    else:
        n_ts = px[:, :3].copy()
        if px.shape[1] < 3:
            xy = px[:, :2]
            n_ts = np.concatenate([xy, np.sqrt(np.maximum(0.0, 1.0 - (xy**2).sum(1)))[:, None]], axis=1)
        if nm.green == "directx":
            n_ts[:, 1] = -n_ts[:, 1]
        norm = np.linalg.norm(n_ts, axis=1, keepdims=True)
        n_ts = np.where(norm > 1e-12, n_ts / np.where(norm > 1e-12, norm, 1.0), [[0.0, 0.0, 1.0]])
    return tangent_to_world(n_ts, normal, tangent)


def build_surface(assets: PreviewAssets, gbuf: GBuffer, normals: np.ndarray, tangents: np.ndarray
                  ) -> tuple[SkinSurface, np.ndarray]:
    """Per-pixel SkinSurface and the Lambert normal, for the covered pixels of ``gbuf``."""
    mesh = assets.mesh
    faces = mesh.faces
    uv = gbuf.interpolate(faces, mesh.uv)
    pos = gbuf.interpolate(faces, mesh.positions_mm)
    nrm = gbuf.interpolate(faces, normals)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    tan = gbuf.interpolate(faces, tangents)
    tan[:, 3] = np.where(tan[:, 3] < 0, -1.0, 1.0)
    count = len(uv)
    albedo = (np.tile(DEFAULT_ALBEDO, (count, 1)) if assets.albedo is None
              else _sample(assets.albedo, uv)[:, :3] if assets.albedo.shape[2] >= 3
              else np.repeat(_sample(assets.albedo, uv)[:, :1], 3, axis=1))
    base = nrm if assets.base_normal is None else _world_normals(assets.base_normal, uv, nrm, tan)
    shading = base if assets.detail_normal is None else _world_normals(assets.detail_normal, uv, nrm, tan)
    surface = SkinSurface(albedo=albedo, normal=shading, position_mm=pos)
    if assets.blurred_normals is not None:
        surface.diffuse_normals = np.stack(
            [_world_normals(nm, uv, nrm, tan) for nm in assets.blurred_normals], axis=1)  # (P, channel, xyz)
    if assets.diffuse_blurs is not None and assets.diffuse_weights is not None:
        surface.diffuse_albedo = recombine_blurs([_sample(b, uv)[:, :3] for b in assets.diffuse_blurs],
                                                 assets.diffuse_weights)
    if assets.curvature_map is not None:
        surface.curvature_per_mm = curvature_for_lut(_sample(assets.curvature_map, uv)[:, 0], assets.curvature_mapping)
    elif assets.curvature_vertex is not None:
        surface.curvature_per_mm = curvature_for_lut(gbuf.interpolate(faces, assets.curvature_vertex[:, None])[:, 0],
                                                     assets.curvature_mapping)
    if assets.thickness_map is not None:
        surface.thickness_mm = _sample(assets.thickness_map, uv)[:, 0]
    elif assets.thickness_vertex is not None:
        surface.thickness_mm = gbuf.interpolate(faces, assets.thickness_vertex[:, None])[:, 0]
    if assets.specular_mask is not None:
        surface.specular_mask = np.clip(_sample(assets.specular_mask, uv)[:, 0], 0.0, 1.0)
    return surface, base


def skin_model_for(assets: PreviewAssets, **switches) -> SkinModel:
    """The SkinModel of the baked assets; ``switches`` override fields (e.g. ``use_specular=False``)."""
    variances = assets.variances_mm2 if assets.variances_mm2 is not None else DEON_VARIANCES_MM2
    weights = assets.profile_weights if assets.profile_weights is not None else DEON_WEIGHTS_RGB
    v = np.asarray(variances, dtype=np.float64)
    if v.ndim == 1:
        v = np.repeat(v[:, None], 3, axis=1)
    model = SkinModel(lut=assets.lut, mapping=assets.mapping, lut_storage=assets.lut_storage,
                      variances_mm2=v, weights_rgb=np.asarray(weights, dtype=np.float64))
    return replace(model, **switches)


def render_preview(
    assets: PreviewAssets,
    lights: list[Light],
    *,
    size: tuple[int, int] = (512, 512),
    camera: Camera | None = None,
    model: SkinModel | None = None,
    ambient: float = 0.03,
) -> PreviewRender:
    """Render the Lambert and skin views (linear HDR, not tone-mapped)."""
    if not lights:
        raise ParameterError("the preview needs at least one light")
    mesh = assets.mesh
    if mesh.uv is None:
        raise ParameterError(f"{mesh.source}: the preview needs a mesh with UVs")
    width, height = size
    cam = camera or frame_mesh(mesh.positions_mm)
    normals = mesh.normals if mesh.normals is not None else vertex_normals(mesh)
    tangents = vertex_tangents(mesh.positions_mm, mesh.faces, mesh.uv, normals)
    xy, depth = cam.project(mesh.positions_mm, width, height)
    gbuf = rasterize(xy, depth, mesh.faces, width, height)
    mask = gbuf.mask
    surface, base_normal = build_surface(assets, gbuf, normals, tangents)
    model = model or skin_model_for(assets)
    model = replace(model, ambient=ambient)
    terms = shade_skin(surface, lights, model, np.asarray(cam.eye_mm))
    lam = shade_lambert(surface.albedo, base_normal, lights, ambient=ambient)
    skin_img = np.empty((height, width, 3))
    lam_img = np.empty((height, width, 3))
    skin_img[:] = BACKGROUND
    lam_img[:] = BACKGROUND
    skin_img[mask] = terms.total
    lam_img[mask] = lam
    return PreviewRender(lambert=lam_img, skin=skin_img, mask=mask, terms=terms, surface=surface,
                         notes=list(assets.notes))


def tonemap(image: np.ndarray, exposure: float = 1.0) -> np.ndarray:
    """Linear -> display-referred linear in [0, 1]: exposure then a soft shoulder (Reinhard 2002, eq. 3 on each channel)
    applied only above 0.8 so mid-tones stay as shaded."""
    with np.errstate(over="ignore"):  # a huge exposure may overflow to +inf, which maps to 1
        x = np.maximum(np.asarray(image, dtype=np.float64) * exposure, 0.0)
    knee = 0.8
    over = np.maximum(x - knee, 0.0)
    # x/(1+x) rescaled to the knee, knee + (1 - knee) over / (over + 1 - knee), written as
    # 1 - (1 - knee)^2 / (over + 1 - knee) so that over = +inf gives 1 (not inf / inf = NaN)
    soft = 1.0 - (1.0 - knee) ** 2 / (over + (1.0 - knee))
    return np.where(x > knee, soft, x)


def compose_side_by_side(render: PreviewRender, *, exposure: float = 1.0, labels: bool = True,
                         difference: bool = True) -> np.ndarray:
    """Display-linear image, (H, 2W + gap, 3) or with ``difference`` (H, 3W + 2 gap, 3): Lambert, skin,
    and ``4 |skin - Lambert|`` (after tone mapping) so the effect of the baked assets is visible, labelled."""
    h, w = render.mask.shape
    gap = max(2, w // 128)
    lam = tonemap(render.lambert, exposure)
    skin = tonemap(render.skin, exposure)
    panels = [("Lambert", lam), ("skin (baked assets)", skin)]
    if difference:
        panels.append(("|skin - Lambert| x4", np.clip(4.0 * np.abs(skin - lam), 0.0, 1.0)))
    canvas = np.ones((h, len(panels) * w + (len(panels) - 1) * gap, 3)) * 0.2
    for i, (_, img) in enumerate(panels):
        canvas[:, i * (w + gap): i * (w + gap) + w] = img
    if labels:
        import cv2

        scale = max(0.4, h / 700.0)
        thick = max(1, int(round(scale * 1.5)))
        ink = np.zeros(canvas.shape[:2], dtype=np.uint8)  # OpenCV draws text on 8-bit images only
        for i, (text, _) in enumerate(panels):
            cv2.putText(ink, text, (i * (w + gap) + 8, int(24 * scale) + 4), cv2.FONT_HERSHEY_SIMPLEX,
                        scale * 0.7, 255, thick, cv2.LINE_AA)
        alpha = (ink.astype(np.float64) / 255.0)[..., None]
        canvas = canvas * (1.0 - alpha) + 0.85 * alpha
    return np.clip(canvas, 0.0, 1.0)
