"""The effects a scene can call for. Passes declare which effects they serve.

| effect | what the shader does with it |
| --- | --- |
| preintegrated_skin | pre-integrated diffuse: curvature LUT sampled with baked curvature |
| soft_shadows | pre-integrated shadow penumbra LUT |
| texture_space_diffusion | six blurred diffuse maps recombined with per-channel weights |
| blurred_normals | per-channel blurred normals for the diffuse term (ambient/environment) |
| detail_normals | tiling detail normal blended onto the base normal map |
| translucency | thickness map for light passing through thin parts |
| displacement | crack-free subdivided, displaced mesh for close-up silhouettes |
"""

from __future__ import annotations

PREINTEGRATED_SKIN = "preintegrated_skin"
SOFT_SHADOWS = "soft_shadows"
TEXTURE_SPACE_DIFFUSION = "texture_space_diffusion"
BLURRED_NORMALS = "blurred_normals"
DETAIL_NORMALS = "detail_normals"
TRANSLUCENCY = "translucency"
DISPLACEMENT = "displacement"

ALL_EFFECTS: tuple[str, ...] = (
    PREINTEGRATED_SKIN,
    SOFT_SHADOWS,
    TEXTURE_SPACE_DIFFUSION,
    BLURRED_NORMALS,
    DETAIL_NORMALS,
    TRANSLUCENCY,
    DISPLACEMENT,
)
