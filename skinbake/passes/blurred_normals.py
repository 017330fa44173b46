"""Pass ``blurred_normals``: normal maps blurred in mm by the diffusion profile, one per colour
channel (effect ``blurred_normals``, for the diffuse ambient/environment term).

base normal map -> unpack -> resample to the output resolution -> blurred per
channel by the ``profile`` output's sum of Gaussians (``[normals] blur_profile``)
with :func:`skinbake.diffusion.blur.blur_mm`, corrected by the ``stretch``
output and kept inside the ``chart_mask`` -> renormalised -> packed in the output
green convention. Outputs ``blurred_normals_r``, ``_g``, ``_b``; each records in
its manifest data the channel it is for and the widths used. ``[normals]
blur_quality = "sheared"`` takes the shear-aware reference blur instead
(:mod:`skinbake.diffusion.fir_sheared`, full resolution; the pass then also
reads the mesh, for each texel's slope).
"""

from __future__ import annotations

import numpy as np

from skinbake.diffusion import SHEARED_QUALITY
from skinbake.passes.detail_normals import NormalsSettings, read_normal_map, settings_of
from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output

CHANNEL_NAMES = {"r": "red", "g": "green", "b": "blue"}


def _params(config) -> dict:
    s = settings_of(config)
    return {"output_green": s.output_green, "blur_profile": s.blur_profile, "blur_quality": s.blur_quality}


def _run(ctx) -> None:
    from skinbake.errors import PipelineError
    from skinbake.normals.blurred import blur_normals_by_profile, variance_matched_sigma_mm
    from skinbake.normals.codec import pack_normals
    from skinbake.normals.tiling import resample_normals
    from skinbake.texture.sampling import enlargement_warning

    s: NormalsSettings = ctx.settings or NormalsSettings()
    w, h = ctx.resolution()
    profile = ctx.load("profile")
    variances = np.asarray(profile["variances_mm2"], dtype=np.float64)
    weights = np.asarray(profile["weights_rgb"], dtype=np.float64)
    stretch = np.asarray(ctx.load("stretch"), dtype=np.float32)[..., :2]
    mask = np.asarray(ctx.load("chart_mask"), dtype=np.float32)[..., 0] > 0.5
    if stretch.shape[:2] != (h, w) or mask.shape != (h, w):
        raise PipelineError(
            f"blurred_normals: stretch {stretch.shape[:2]} / chart_mask {mask.shape} do not match the output "
            f"resolution {(h, w)}")
    normals_raw, _ = read_normal_map(ctx, "normal")
    note = enlargement_warning("normal", (normals_raw.shape[1], normals_raw.shape[0]), (w, h))
    if note:
        ctx.warn(note)
    normals = resample_normals(normals_raw, (w, h))
    shear = None
    if s.blur_quality == SHEARED_QUALITY:
        from skinbake.diffusion.fir_sheared import mesh_shear

        shear = mesh_shear(ctx.mesh(), mask)
    blurred = blur_normals_by_profile(normals, variances, weights, stretch, mask, mode=s.blur_profile,
                                      quality=s.blur_quality, shear=shear)
    sigma = variance_matched_sigma_mm(variances, weights)
    for c, name in enumerate(("r", "g", "b")):
        data = {
            "channel": name,
            "channel_name": CHANNEL_NAMES[name],
            "use": f"diffuse term of the {CHANNEL_NAMES[name]} channel",
            "profile_model": profile.get("model"),
            "blur_profile": s.blur_profile,
            "variances_mm2": variances[:, c].tolist(),
            "weights": weights[:, c].tolist(),
            "variance_matched_sigma_mm": float(sigma[c]),
            "green": s.output_green,
            "packing": "n * 0.5 + 0.5, unit length before encoding",
        }
        ctx.write_image(f"blurred_normals_{name}", pack_normals(blurred[name], green=s.output_green), data=data)


#: Peak bytes per output texel at blur_quality "reference" (skinbake.pipeline.memory), above the other levels' 240.
REFERENCE_BYTES_PER_TEXEL = 270


def _memory_for(config) -> float:
    """The pass's peak bytes per output texel at the config's blur quality level."""
    return REFERENCE_BYTES_PER_TEXEL if settings_of(config).blur_quality == "reference" else PASS.memory_bytes_per_texel


PASS = BakePass(
    memory_bytes_per_texel=240,  # its 4096^2 peak with a margin (skinbake.pipeline.memory)
    memory_for=_memory_for,
    output_keys=frozenset({"resolution"}),
    name="blurred_normals",
    version=6,  # 2: the blur quality levels are the fused FIR (new values); 3: the pyramid's chart
    # borders keep their full weight (new values near borders); 4: full-resolution texels near a
    # chart's border are the 2D normalised convolution (diffusion.chart_borders); 5: the base map is
    # prefiltered along each axis by its own ratio (normals.tiling); 6: the pyramid's coarse blurs
    # convolve the chart's whole box (new values beside concave borders)
    description="normal maps blurred in mm by the diffusion profile, one per colour channel",
    run=_run,
    outputs=tuple(
        Output(f"blurred_normals_{c}", f"normals/blurred_normals_{c}", "image", encoding="linear",
               units="packed tangent-space normal (n/2 + 1/2)",
               description=f"normals blurred by the {CHANNEL_NAMES[c]} channel's diffusion profile")
        for c in ("r", "g", "b")
    ),
    effects=frozenset({fx.BLURRED_NORMALS}),
    reads=("normal",),
    # (the mesh only for the shear-aware blur: its slope per texel)
    reads_for=lambda config: ("normal",) + (("mesh",) if settings_of(config).blur_quality == SHEARED_QUALITY else ()),
    needs=("stretch", "profile"),
    params=_params,
    settings=NormalsSettings,
    section="normals",
)
