"""The skin shading model as numpy functions: what a real-time shader computes
from the baked assets. The preview renderer uses it; the GLSL/HLSL shaders in
:mod:`skinbake.shaders` implement the same equations.

| module | method |
| --- | --- |
| :mod:`.lut_mapping` | curvature and N.L -> LUT coordinates (the one definition, shared with the shaders) |
| :mod:`.preintegrated` | pre-integrated diffuse LUT lookup (Penner and Borshukov 2011) |
| :mod:`.texture_space` | recombination of the six blurred maps (d'Eon and Luebke 2007) |
| :mod:`.normals` | normal-map decoding and tangent frames (Lengyel 2001) |
| :mod:`.kelemen_szirmay_kalos` | skin specular (Kelemen and Szirmay-Kalos 2001, GPU Gems 3 ch. 14) |
| :mod:`.jimenez2010` | translucency from thickness (Jimenez et al. 2010; Barré-Brisebois and Bouchard 2011) |
| :mod:`.skin_model` | all terms together, and the Lambert baseline |
"""

from skinbake.shading.lut_mapping import LUT_U_EXPRESSION, LUT_V_EXPRESSION, LutMapping, lut_coordinates
from skinbake.shading.skin_model import Light, ShadingTerms, SkinModel, SkinSurface, shade_lambert, shade_skin
from skinbake.shading.texture_space import normalized_weights, recombine_blurs

__all__ = [
    "LUT_U_EXPRESSION",
    "LUT_V_EXPRESSION",
    "Light",
    "LutMapping",
    "ShadingTerms",
    "SkinModel",
    "SkinSurface",
    "lut_coordinates",
    "normalized_weights",
    "recombine_blurs",
    "shade_lambert",
    "shade_skin",
]
