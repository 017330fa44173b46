// skinbake reference skin shading, GLSL 4.50 include.
//
// Consumes the assets of a skinbake bake. Include the generated
// "shader_constants.glsl" (written by `skinbake report` / `skinbake bake`
// into <out>/shaders/) BEFORE this file: it defines the LUT axis mapping
// skinLutCoord(), the blur weights per map and channel, the profile used for
// translucency and the specular constants, all from manifest.json.
//
// The same equations, term by term, are implemented in numpy in
// skinbake/shading/ (the preview renderer); see skinbake/shading/skin_model.py.
//
//   diffuse     = A_d * E * D(N_c.L, k)        Penner & Borshukov 2011 (pre-integrated LUT)
//   A_d         = sum_i w_i blur_i             d'Eon & Luebke 2007, GPU Gems 3 eq. 14-3
//   specular    = E * rho_s * KS(N, L, V)      Kelemen & Szirmay-Kalos 2001 (GPU Gems 3 listing 14-1)
//   translucent = A_d * E * T(d) sat(0.3-N.L)  Jimenez et al. 2010, T(d) = sum_i w_i exp(-d^2 / (2 v_i))
//
// Texture conventions: all skinbake maps are linear (sample them without
// sRGB decoding, except the albedo), v = 0 is the bottom row of every image
// (as for mesh UVs). Use clamp-to-edge, bilinear filtering for the LUT.

#ifndef SKINBAKE_SKIN_GLSL
#define SKINBAKE_SKIN_GLSL

// Unpacked, unit tangent-space normal from a [0, 1] packed texel (OpenGL green up).
vec3 skinUnpackNormal(vec3 packedNormal)
{
    vec3 n = packedNormal * 2.0 - 1.0;
    float len2 = dot(n, n);
    return len2 > 1e-12 ? n * inversesqrt(len2) : vec3(0.0, 0.0, 1.0);
}

// Pre-integrated diffuse D per channel; nDotL holds one N.L per colour channel
// (from the per-channel blurred normals, or the same value three times).
vec3 skinPreintegratedDiffuse(sampler2D curvatureLut, vec3 nDotL, float curvaturePerMm)
{
#if SKIN_CURVATURE_CONVEX
    float k = max(curvaturePerMm, 0.0);  // [curvature] lut_mapping = "convex": a concave surface reads flat
#else
    float k = abs(curvaturePerMm);  // lut_mapping = "magnitude"
#endif
    vec3 stored;
    stored.r = texture(curvatureLut, skinLutCoord(nDotL.r, k)).r;
    stored.g = texture(curvatureLut, skinLutCoord(nDotL.g, k)).g;
    stored.b = texture(curvatureLut, skinLutCoord(nDotL.b, k)).b;
#if SKIN_LUT_STORAGE_DELTA
    // FaceWorks delta encoding: stored = 2 (D - sat(N.L)) + 0.5
    return clamp(nDotL, 0.0, 1.0) + (stored - 0.5) * 0.5;
#else
    return stored;
#endif
}

#if SKIN_HAS_PENUMBRA_LUT
// Pre-integrated soft shadow (Penner and Borshukov 2011): the unscattered shadow value (0 = shadowed,
// 1 = lit, e.g. a filtered shadow-map lookup) and the penumbra width projected on the skin, in mm.
vec3 skinPenumbraShadow(sampler2D penumbraLut, float shadow, float penumbraWidthMm)
{
    return texture(penumbraLut, skinPenumbraCoord(shadow, penumbraWidthMm)).rgb;
}
#endif

// sum_i w_i blur_i per channel (GPU Gems 3 eq. 14-3), weights from the manifest.
vec3 skinRecombineBlurs(vec3 b1, vec3 b2, vec3 b3, vec3 b4, vec3 b5, vec3 b6)
{
    return SKIN_DIFFUSE_WEIGHTS[0] * b1 + SKIN_DIFFUSE_WEIGHTS[1] * b2 + SKIN_DIFFUSE_WEIGHTS[2] * b3
         + SKIN_DIFFUSE_WEIGHTS[3] * b4 + SKIN_DIFFUSE_WEIGHTS[4] * b5 + SKIN_DIFFUSE_WEIGHTS[5] * b6;
}

// sum_i w_i blur_i (GPU Gems 3 eq. 14-3) as skinRecombineBlurs, from the five packed textures
// ([diffuse_blur] pack = "rgba"):
//   p1 = diffuse_blur_packed_1: rgb map 1, a map 6 red
//   p2 = diffuse_blur_packed_2: rgb map 2, a map 6 green
//   p3 = diffuse_blur_packed_3: rgb map 3, a map 6 blue
//   p4 = diffuse_blur_packed_4: rgb map 4
//   p5 = diffuse_blur_packed_5: rgb map 5
vec3 skinRecombinePackedBlurs(vec4 p1, vec4 p2, vec4 p3, vec3 p4, vec3 p5)
{
    return skinRecombineBlurs(p1.rgb, p2.rgb, p3.rgb, p4, p5, vec3(p1.a, p2.a, p3.a));
}

// Beckmann P_H as in GPU Gems 3 listing 14-1 (no 1/pi).
float skinBeckmannPH(float nDotH, float m)
{
    float c = clamp(nDotH, 0.0, 1.0);
    if (c <= 0.0) return 0.0;
    float c2 = c * c;
    float tan2 = (1.0 - c2) / c2;
    return exp(-tan2 / (m * m)) / (m * m * c2 * c2);
}

// Schlick Fresnel, GPU Gems 3 listing 14-2.
float skinFresnelSchlick(float hDotV, float f0)
{
    float base = 1.0 - clamp(hDotV, 0.0, 1.0);
    float e = pow(base, 5.0);
    return e + f0 * (1.0 - e);
}

// Kelemen/Szirmay-Kalos specular times N.L (GPU Gems 3 listing 14-1).
float skinKSSpecular(vec3 N, vec3 L, vec3 V, float m, float rhoS)
{
    float nDotL = dot(N, L);
    vec3 h = L + V;
    float hh = dot(h, h);
    if (nDotL <= 0.0 || hh <= 1e-12) return 0.0;
    vec3 H = h * inversesqrt(hh);
    float ph = skinBeckmannPH(dot(N, H), m);
    float f = skinFresnelSchlick(dot(H, V), SKIN_SPEC_F0);
    return max(ph * f / max(hh, 1e-12), 0.0) * nDotL * rhoS;
}

// Jimenez et al. 2010 transmittance through thickness d (mm): sum_i w_i exp(-d^2 / (2 v_i)).
vec3 skinTransmittance(float thicknessMm)
{
    float d2 = max(thicknessMm, 0.0) * max(thicknessMm, 0.0);
    vec3 t = vec3(0.0);
    for (int i = 0; i < SKIN_PROFILE_TERMS; ++i)
        t += SKIN_PROFILE_WEIGHTS[i] * exp(-d2 / (2.0 * SKIN_PROFILE_VARIANCES_MM2[i]));
    return t;
}

vec3 skinTranslucency(vec3 N, vec3 L, float thicknessMm)
{
    return skinTransmittance(thicknessMm) * clamp(SKIN_BACK_WRAP - dot(N, L), 0.0, 1.0);
}

// One directional light. N: shading normal (detail normals), Nr/Ng/Nb: diffuse
// normal per channel (blurred normals; pass N three times without them),
// V: towards the eye, L: towards the light, E: light colour.
vec3 skinShadeLight(sampler2D curvatureLut, vec3 diffuseAlbedo, vec3 N, vec3 Nr, vec3 Ng, vec3 Nb,
                    float curvaturePerMm, float thicknessMm, float specularMask, vec3 V, vec3 L, vec3 E)
{
    vec3 nDotL = vec3(dot(Nr, L), dot(Ng, L), dot(Nb, L));
    vec3 diffuse = diffuseAlbedo * skinPreintegratedDiffuse(curvatureLut, nDotL, curvaturePerMm);
    float spec = skinKSSpecular(N, L, V, SKIN_SPEC_ROUGHNESS, SKIN_SPEC_RHO_S * specularMask);
    vec3 trans = diffuseAlbedo * skinTranslucency(N, L, thicknessMm);
    return E * (diffuse + vec3(spec) + trans);
}

#endif
