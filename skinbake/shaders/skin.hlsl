// skinbake reference skin shading, HLSL include (Unity-style: #include it
// from a shader/ShaderGraph custom function after the generated constants).
//
// Include the generated "shader_constants.hlsl" (written by `skinbake report`
// / `skinbake bake` into <out>/shaders/) BEFORE this file. Term by term the
// same model as skin.glsl and skinbake/shading/skin_model.py:
//
//   diffuse     = A_d * E * D(N_c.L, k)        Penner & Borshukov 2011 (pre-integrated LUT)
//   A_d         = sum_i w_i blur_i             d'Eon & Luebke 2007, GPU Gems 3 eq. 14-3
//   specular    = E * rho_s * KS(N, L, V)      Kelemen & Szirmay-Kalos 2001 (GPU Gems 3 listing 14-1)
//   translucent = A_d * E * T(d) sat(0.3-N.L)  Jimenez et al. 2010, T(d) = sum_i w_i exp(-d^2 / (2 v_i))
//
// Texture conventions: skinbake maps are linear (import them with sRGB off,
// except the albedo); v = 0 is the bottom row of every image, as Unity's UVs.
// Use clamp addressing and bilinear filtering for the LUT.

#ifndef SKINBAKE_SKIN_HLSL_INCLUDED
#define SKINBAKE_SKIN_HLSL_INCLUDED

float3 SkinUnpackNormal(float3 packedNormal)
{
    float3 n = packedNormal * 2.0 - 1.0;
    float len2 = dot(n, n);
    return len2 > 1e-12 ? n * rsqrt(len2) : float3(0.0, 0.0, 1.0);
}

float3 SkinPreintegratedDiffuse(Texture2D curvatureLut, SamplerState lutSampler, float3 nDotL, float curvaturePerMm)
{
#if SKIN_CURVATURE_CONVEX
    float k = max(curvaturePerMm, 0.0);  // [curvature] lut_mapping = "convex": a concave surface reads flat
#else
    float k = abs(curvaturePerMm);  // lut_mapping = "magnitude"
#endif
    float3 stored;
    stored.r = curvatureLut.SampleLevel(lutSampler, skinLutCoord(nDotL.r, k), 0).r;
    stored.g = curvatureLut.SampleLevel(lutSampler, skinLutCoord(nDotL.g, k), 0).g;
    stored.b = curvatureLut.SampleLevel(lutSampler, skinLutCoord(nDotL.b, k), 0).b;
#if SKIN_LUT_STORAGE_DELTA
    return saturate(nDotL) + (stored - 0.5) * 0.5;  // FaceWorks delta encoding
#else
    return stored;
#endif
}

#if SKIN_HAS_PENUMBRA_LUT
// Pre-integrated soft shadow (Penner and Borshukov 2011): unscattered shadow value and penumbra width in mm.
float3 SkinPenumbraShadow(Texture2D penumbraLut, SamplerState lutSampler, float shadow, float penumbraWidthMm)
{
    return penumbraLut.SampleLevel(lutSampler, skinPenumbraCoord(shadow, penumbraWidthMm), 0).rgb;
}
#endif

float3 SkinRecombineBlurs(float3 b1, float3 b2, float3 b3, float3 b4, float3 b5, float3 b6)
{
    return SKIN_DIFFUSE_WEIGHTS[0] * b1 + SKIN_DIFFUSE_WEIGHTS[1] * b2 + SKIN_DIFFUSE_WEIGHTS[2] * b3
         + SKIN_DIFFUSE_WEIGHTS[3] * b4 + SKIN_DIFFUSE_WEIGHTS[4] * b5 + SKIN_DIFFUSE_WEIGHTS[5] * b6;
}

// sum_i w_i blur_i (GPU Gems 3 eq. 14-3) as SkinRecombineBlurs, from the five packed textures
// ([diffuse_blur] pack = "rgba"):
//   p1 = diffuse_blur_packed_1: rgb map 1, a map 6 red
//   p2 = diffuse_blur_packed_2: rgb map 2, a map 6 green
//   p3 = diffuse_blur_packed_3: rgb map 3, a map 6 blue
//   p4 = diffuse_blur_packed_4: rgb map 4
//   p5 = diffuse_blur_packed_5: rgb map 5
float3 SkinRecombinePackedBlurs(float4 p1, float4 p2, float4 p3, float3 p4, float3 p5)
{
    return SkinRecombineBlurs(p1.rgb, p2.rgb, p3.rgb, p4, p5, float3(p1.a, p2.a, p3.a));
}

float SkinBeckmannPH(float nDotH, float m)
{
    float c = saturate(nDotH);
    if (c <= 0.0) return 0.0;
    float c2 = c * c;
    float tan2 = (1.0 - c2) / c2;
    return exp(-tan2 / (m * m)) / (m * m * c2 * c2);
}

float SkinFresnelSchlick(float hDotV, float f0)
{
    float base = 1.0 - saturate(hDotV);
    float e = pow(base, 5.0);
    return e + f0 * (1.0 - e);
}

float SkinKSSpecular(float3 N, float3 L, float3 V, float m, float rhoS)
{
    float nDotL = dot(N, L);
    float3 h = L + V;
    float hh = dot(h, h);
    if (nDotL <= 0.0 || hh <= 1e-12) return 0.0;
    float3 H = h * rsqrt(hh);
    float ph = SkinBeckmannPH(dot(N, H), m);
    float f = SkinFresnelSchlick(dot(H, V), SKIN_SPEC_F0);
    return max(ph * f / max(hh, 1e-12), 0.0) * nDotL * rhoS;
}

float3 SkinTransmittance(float thicknessMm)
{
    float d2 = max(thicknessMm, 0.0) * max(thicknessMm, 0.0);
    float3 t = 0.0;
    [unroll] for (int i = 0; i < SKIN_PROFILE_TERMS; ++i)
        t += SKIN_PROFILE_WEIGHTS[i] * exp(-d2 / (2.0 * SKIN_PROFILE_VARIANCES_MM2[i]));
    return t;
}

float3 SkinTranslucency(float3 N, float3 L, float thicknessMm)
{
    return SkinTransmittance(thicknessMm) * saturate(SKIN_BACK_WRAP - dot(N, L));
}

float3 SkinShadeLight(Texture2D curvatureLut, SamplerState lutSampler, float3 diffuseAlbedo, float3 N,
                      float3 Nr, float3 Ng, float3 Nb, float curvaturePerMm, float thicknessMm,
                      float specularMask, float3 V, float3 L, float3 E)
{
    float3 nDotL = float3(dot(Nr, L), dot(Ng, L), dot(Nb, L));
    float3 diffuse = diffuseAlbedo * SkinPreintegratedDiffuse(curvatureLut, lutSampler, nDotL, curvaturePerMm);
    float spec = SkinKSSpecular(N, L, V, SKIN_SPEC_ROUGHNESS, SKIN_SPEC_RHO_S * specularMask);
    float3 trans = diffuseAlbedo * SkinTranslucency(N, L, thicknessMm);
    return E * (diffuse + spec + trans);
}

#endif
