"""The reference shaders: generated constants match the manifest, both languages compile with
glslangValidator, and the generated shader code maps (N.L, curvature) to the same LUT coordinates as the
preview renderer.

How the mapping check works (and why it is honest): glslangValidator preprocesses the example shaders
(``-E``: includes expanded, ``#if`` branches such as SKIN_LUT_FLIP_V resolved), so the test reads exactly the
source the compiler goes on to compile (and a separate test compiles it to SPIR-V). From that text it takes
the constant definitions and the statements of ``skinLutCoord`` / ``skinPenumbraCoord`` and executes them
statement by statement with the restricted evaluator of :mod:`skinbake.shading.expressions` (arithmetic and
``clamp`` mean the same in GLSL, HLSL and Python). The result must equal
:func:`skinbake.shading.lut_mapping.lut_coordinates`, what the preview samples with, on a grid including
out-of-range values. A tampered shader is shown to fail the check. Not covered: the GPU's float32 arithmetic
(no GPU runs here); the comparison is of the code and constants, evaluated in float64.

For a packed bake (``[diffuse_blur] pack = "rgba"``) the evaluator has no swizzles, so the packed
recombination's single call is read structurally instead: which (texture, channel) each of maps 1..6's r, g, b
comes from must equal :data:`skinbake.diffusion.packing.LAYOUT`, and unpack what
:func:`~skinbake.diffusion.packing.pack_blurs` wrote.
"""

import ast
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skinbake.diffusion.packing import LAYOUT, PACKED_NAMES, pack_blurs
from skinbake.preview.assets import load_preview_assets
from skinbake.preview.synthetic import write_synthetic_bake
from skinbake.report.bake_folder import BakeFolder
from skinbake.shaders.generate import generate_constants, write_shader_files
from skinbake.shading.expressions import evaluate
from skinbake.shading.lut_mapping import LutMapping, lut_coordinates
from skinbake.shading.preintegrated import preintegrated_diffuse

GLSLANG = shutil.which("glslangValidator")


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory):
    out = write_synthetic_bake(tmp_path_factory.mktemp("shaders"), texture_size=32, lut_size=16,
                               curvature_range_per_mm=(0.02, 0.8))
    write_shader_files(out)
    return out


@pytest.fixture(scope="module")
def packed_bake_dir(tmp_path_factory):
    out = write_synthetic_bake(tmp_path_factory.mktemp("shaders_packed"), texture_size=32, lut_size=16,
                               curvature_range_per_mm=(0.02, 0.8), packed_blurs=True)
    write_shader_files(out)
    return out


def _glslang():
    assert GLSLANG, "glslangValidator not found: install the Debian package glslang-tools (CI's .ci/run does)"
    return GLSLANG


def _compile(args, cwd):
    r = subprocess.run([_glslang(), *args], cwd=cwd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr


def test_glsl_compiles(bake_dir, tmp_path):
    _compile(["-V", "-o", str(tmp_path / "f.spv"), "skin_example.frag"], bake_dir / "shaders")


def test_glsl_compiles_with_flipped_v(bake_dir, tmp_path):
    _compile(["-V", "-DSKIN_LUT_FLIP_V=1", "-o", str(tmp_path / "f.spv"), "skin_example.frag"], bake_dir / "shaders")


def test_hlsl_compiles(bake_dir, tmp_path):
    _compile(["-V", "-D", "-e", "main", "-S", "frag", "-o", str(tmp_path / "h.spv"), "skin_example.hlsl"],
             bake_dir / "shaders")


def _constants(text: str) -> dict[str, float]:
    return {m.group(1): float(m.group(2))
            for m in re.finditer(r"(?:static\s+)?const\s+float\s+(\w+)\s*=\s*([-+0-9.eE]+)\s*;", text)}


def _preprocessed(shaders: Path, lang: str, *defines: str) -> str:
    """The example shader as the compiler sees it (glslangValidator -E)."""
    args = ["-E", *defines]
    args += ["skin_example.frag"] if lang == "glsl" else ["-D", "-e", "main", "-S", "frag", "skin_example.hlsl"]
    r = subprocess.run([_glslang(), *args], cwd=shaders, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def _run_function(text: str, name: str, params: tuple[str, str], args: dict) -> tuple:
    """Execute the body of the 2-float function ``name``: declarations, assignments, return vec2/float2."""
    m = re.search(rf"(?:vec2|float2)\s+{name}\s*\(\s*float\s+{params[0]}\s*,\s*float\s+{params[1]}\s*\)"
                  r"\s*\{(.*?)\n\}", text, re.S)
    assert m, f"{name} not found in the shader source"
    env = {**_constants(text), **args}
    for stmt in (t.strip() for t in m.group(1).split(";")):
        if not stmt:
            continue
        ret = re.fullmatch(r"return\s+(?:vec2|float2)\s*\((\w+)\s*,\s*(\w+)\s*\)", stmt)
        if ret:
            return env[ret.group(1)], env[ret.group(2)]
        asg = re.fullmatch(r"(?:float\s+)?(\w+)\s*=\s*(.*)", stmt, re.S)
        assert asg, f"unexpected statement in {name}: {stmt!r}"
        env[asg.group(1)] = evaluate(asg.group(2), env)
    raise AssertionError(f"{name} has no return")


def _shader_mapping(text: str, ndl, k):
    return _run_function(text, "skinLutCoord", ("n_dot_l", "curvature_per_mm"),
                         {"n_dot_l": ndl, "curvature_per_mm": k})


NDL, K = np.meshgrid(np.linspace(-1.5, 1.5, 61), np.concatenate([[0.0, 1e-4], np.linspace(0.01, 1.2, 60), [5.0]]))


@pytest.mark.parametrize("lang", ["glsl", "hlsl"])
def test_generated_shader_and_preview_use_the_same_lut_mapping(bake_dir, lang):
    text = _preprocessed(bake_dir / "shaders", lang)
    assets = load_preview_assets(bake_dir)  # the preview's own reading of the LUT range
    su, sv = _shader_mapping(text, NDL, K)
    pu, pv = lut_coordinates(NDL, K, assets.mapping)
    np.testing.assert_array_equal(su, pu)
    np.testing.assert_array_equal(sv, pv)
    assert assets.mapping.curvature_range_per_mm == (0.02, 0.8)


def test_flipped_v_variant_flips_only_v(bake_dir):
    text = _preprocessed(bake_dir / "shaders", "glsl", "-DSKIN_LUT_FLIP_V=1")
    su, sv = _shader_mapping(text, NDL, K)
    pu, pv = lut_coordinates(NDL, K, LutMapping((0.02, 0.8)))
    np.testing.assert_array_equal(su, pu)
    np.testing.assert_array_equal(sv, 1.0 - pv)


def test_a_tampered_shader_mapping_is_detected(bake_dir):
    text = _preprocessed(bake_dir / "shaders", "glsl")
    tampered = text.replace("n_dot_l * 0.5 + 0.5", "n_dot_l * 0.5 + 0.45")
    assert tampered != text
    su, _ = _shader_mapping(tampered, NDL, K)
    pu, _ = lut_coordinates(NDL, K, LutMapping((0.02, 0.8)))
    assert np.abs(su - pu).max() > 0.04


def test_preview_sampling_lands_on_the_shader_coordinates(bake_dir):
    # A LUT that stores, in each texel, its own texel-centre coordinates (u in R, v in G): the preview's
    # bilinear lookup must return exactly the shader's (u, v) inside the texel-centre hull.
    w, h = 16, 8
    uu, vv = np.meshgrid((np.arange(w) + 0.5) / w, 1 - (np.arange(h) + 0.5) / h)
    lut = np.stack([uu, vv, np.zeros_like(uu)], -1)
    text = _preprocessed(bake_dir / "shaders", "glsl")
    ndl = np.linspace(-1 + 2 / w, 1 - 2 / w, 25)
    k = np.linspace(0.02 + 0.78 / h, 0.8 - 0.78 / h, 25)
    su, sv = _shader_mapping(text, ndl, k)
    got = preintegrated_diffuse(lut, np.stack([ndl, np.zeros(25), np.zeros(25)], 1), k, LutMapping((0.02, 0.8)))
    got_v = preintegrated_diffuse(lut, np.stack([np.zeros(25), ndl, np.zeros(25)], 1), k, LutMapping((0.02, 0.8)))
    np.testing.assert_allclose(got[:, 0], su, atol=1e-12)
    np.testing.assert_allclose(got_v[:, 1], sv, atol=1e-12)


def test_constants_come_from_the_manifest(bake_dir):
    folder = BakeFolder.open(bake_dir)
    text = generate_constants(folder, "glsl")
    c = _constants(text)
    assert c["SKIN_LUT_CURVATURE_MIN_PER_MM"] == 0.02
    assert c["SKIN_LUT_CURVATURE_MAX_PER_MM"] == 0.8
    assert c["SKIN_LUT_CURVATURE_INV_RANGE_MM"] == pytest.approx(1 / 0.78, rel=1e-15)
    block = re.search(r"SKIN_DIFFUSE_WEIGHTS\[6\] = vec3\[6\]\((.*?)\);", text, re.S).group(1)
    rows = np.array([[float(x) for x in r.split(",")] for r in re.findall(r"vec3\(([^)]*)\)", block)])
    recorded = np.array([folder.data(f"diffuse_blur_{i}")["weight_rgb"] for i in range(1, 7)])
    np.testing.assert_allclose(rows, recorded / recorded.sum(0), rtol=1e-15)
    assert "#define SKIN_HAS_THICKNESS 1" in text


def test_changing_the_manifest_changes_the_constants(bake_dir, tmp_path):
    import json

    out = tmp_path / "copy"
    shutil.copytree(bake_dir, out)
    m = json.loads((out / "manifest.json").read_text())
    for o in m["outputs"]:
        if o["name"] == "lut_curvature":
            o["data"]["curvature_range_per_mm"] = [0.005, 0.5]
    (out / "manifest.json").write_text(json.dumps(m))
    c = _constants(generate_constants(out, "hlsl"))
    assert (c["SKIN_LUT_CURVATURE_MIN_PER_MM"], c["SKIN_LUT_CURVATURE_MAX_PER_MM"]) == (0.005, 0.5)


@pytest.mark.parametrize("lang", ["glsl", "hlsl"])
def test_penumbra_mapping_agrees_and_matches_the_recorded_axes(bake_dir, lang):
    from skinbake.shading.lut_mapping import PenumbraMapping, penumbra_coordinates

    text = _preprocessed(bake_dir / "shaders", lang)
    mapping = PenumbraMapping.from_data(BakeFolder.open(bake_dir).data("lut_penumbra"))
    s, w = np.meshgrid(np.linspace(-0.2, 1.2, 29), np.concatenate([[0.0, 1.0], np.linspace(8, 100, 40), [1e4]]))
    su, sv = _run_function(text, "skinPenumbraCoord", ("shadow", "penumbra_width_mm"),
                           {"shadow": s, "penumbra_width_mm": w})
    pu, pv = penumbra_coordinates(s, w, mapping)
    np.testing.assert_array_equal(su, pu)
    np.testing.assert_array_equal(sv, pv)
    # the recorded axes (contract rows: 1/width = lo + v (hi - lo), lo = 1/100, hi = 1/8)
    _, v = penumbra_coordinates(0.5, np.array([100.0, 8.0, 1 / (0.01 + 0.25 * (0.125 - 0.01))]), mapping)
    np.testing.assert_allclose(v, [0.0, 1.0, 0.25], atol=1e-12)


def test_a_minimal_bake_still_gives_compiling_shaders(bake_dir, tmp_path):
    # Only the curvature LUT baked (no blurs, no profile, no penumbra): flags off, defaults stated, compiles.
    import json

    out = tmp_path / "minimal"
    shutil.copytree(bake_dir, out)
    m = json.loads((out / "manifest.json").read_text())
    m["outputs"] = [o for o in m["outputs"] if o["name"] == "lut_curvature"]
    (out / "manifest.json").write_text(json.dumps(m))
    write_shader_files(out)
    text = (out / "shaders" / "shader_constants.glsl").read_text()
    assert "#define SKIN_HAS_DIFFUSE_BLURS 0" in text and "#define SKIN_HAS_PENUMBRA_LUT 0" in text
    assert "#define SKIN_DIFFUSE_BLURS_PACKED 0" in text
    assert "skinPenumbraCoord" not in text
    assert "all weight on map 1" in text and "d'Eon and Luebke 2007 default" in text
    _compile(["-V", "-o", str(tmp_path / "f.spv"), "skin_example.frag"], out / "shaders")
    _compile(["-V", "-D", "-e", "main", "-S", "frag", "-o", str(tmp_path / "h.spv"), "skin_example.hlsl"],
             out / "shaders")


# --- packed blurs ([diffuse_blur] pack = "rgba") ---------------------------------------------------------------


def test_packed_glsl_compiles(packed_bake_dir, tmp_path):
    _compile(["-V", "-o", str(tmp_path / "f.spv"), "skin_example.frag"], packed_bake_dir / "shaders")


def test_packed_hlsl_compiles(packed_bake_dir, tmp_path):
    _compile(["-V", "-D", "-e", "main", "-S", "frag", "-o", str(tmp_path / "h.spv"), "skin_example.hlsl"],
             packed_bake_dir / "shaders")


def _define(text: str, name: str) -> int:
    values = re.findall(rf"^#define {name} (\d+)$", text, re.M)
    assert len(values) == 1, f"{name}: expected one #define; got {values}"
    return int(values[0])


@pytest.mark.parametrize("lang", ["glsl", "hlsl"])
def test_packed_flag_follows_the_bake(bake_dir, packed_bake_dir, lang):
    assert all(BakeFolder.open(packed_bake_dir).has(n) for n in PACKED_NAMES)
    assert not BakeFolder.open(packed_bake_dir).has("diffuse_blur_1")
    packed = generate_constants(packed_bake_dir, lang)
    plain = generate_constants(bake_dir, lang)
    assert (_define(packed, "SKIN_DIFFUSE_BLURS_PACKED"), _define(packed, "SKIN_HAS_DIFFUSE_BLURS")) == (1, 1)
    assert (_define(plain, "SKIN_DIFFUSE_BLURS_PACKED"), _define(plain, "SKIN_HAS_DIFFUSE_BLURS")) == (0, 1)


def test_packed_bake_keeps_the_per_map_weights(bake_dir, packed_bake_dir):
    # Both synthetic bakes record the same six weights; storage must not change the constants.
    block = r"SKIN_DIFFUSE_WEIGHTS\[6\] = vec3\[6\]\((.*?)\);"
    plain = re.search(block, generate_constants(bake_dir, "glsl"), re.S).group(1)
    packed_text = generate_constants(packed_bake_dir, "glsl")
    assert "diffuse weights: diffuse_blur_packed_* data" in packed_text  # read from the packed textures' data
    assert re.search(block, packed_text, re.S).group(1) == plain


@pytest.mark.parametrize("lang", ["glsl", "hlsl"])
def test_example_samples_the_storage_the_bake_has(bake_dir, packed_bake_dir, lang):
    packed = _preprocessed(packed_bake_dir / "shaders", lang)
    plain = _preprocessed(bake_dir / "shaders", lang)
    call = re.compile(r"albedo\s*=\s*(\w+)\s*\((.*?)\)\s*;", re.S)
    (fn_p, args_p), (fn_u, args_u) = call.search(packed).groups(), call.search(plain).groups()
    assert fn_p == ("skinRecombinePackedBlurs" if lang == "glsl" else "SkinRecombinePackedBlurs")
    assert fn_u == ("skinRecombineBlurs" if lang == "glsl" else "SkinRecombineBlurs")
    tex = r"uDiffuseBlurPacked\[(\d)\]" if lang == "glsl" else r"DiffuseBlurPacked(\d)"
    first = 0 if lang == "glsl" else 1
    assert [int(k) for k in re.findall(tex, args_p)] == list(range(first, first + 5))  # texture k -> argument k
    assert "DiffuseBlur1" not in packed and "uDiffuseBlur[" not in packed
    assert "DiffuseBlurPacked" not in plain and "DiffuseBlurPacked" not in args_u


def _slots(text: str, lang: str) -> list[tuple[str, int]]:
    """Every texture / buffer slot the preprocessed example declares (GLSL binding, HLSL t/s/b register)."""
    if lang == "hlsl":
        return [(kind, int(n)) for kind, n in re.findall(r"register\s*\(\s*([tsb])(\d+)\s*\)", text)]
    slots = []
    for n, count in re.findall(r"layout\s*\(\s*binding\s*=\s*(\d+)\s*\)\s*uniform\s+\w+\s+\w+(?:\s*\[(\d+)\])?",
                               text):
        slots += [("binding", int(n) + k) for k in range(int(count or 1))]
    return slots


@pytest.mark.parametrize("lang", ["glsl", "hlsl"])
def test_example_slots_do_not_clash(bake_dir, packed_bake_dir, lang):
    plain = _slots(_preprocessed(bake_dir / "shaders", lang), lang)
    packed = _slots(_preprocessed(packed_bake_dir / "shaders", lang), lang)
    for slots in (plain, packed):
        assert len(slots) == len(set(slots)), sorted(slots)
    blur = {("t", 7)} if lang == "hlsl" else {("binding", 7)}  # map 6's slot: unused when packed
    assert set(packed) == set(plain) - blur


_SWIZZLE = {c: i for s in ("rgba", "xyzw") for i, c in enumerate(s)}


def _packed_sources(text: str, lang: str) -> dict[int, list[tuple[int, str]]]:
    """Per map 1..6, the (texture 1..5, channel) its r, g, b take in the packed recombination's call."""
    name, six = (("skinRecombinePackedBlurs", "skinRecombineBlurs") if lang == "glsl"
                 else ("SkinRecombinePackedBlurs", "SkinRecombineBlurs"))
    m = re.search(rf"(?:vec3|float3)\s+{name}\s*\(([^)]*)\)\s*\{{\s*return\s+(.*?);\s*\}}", text, re.S)
    assert m, f"{name} not found in the shader source"
    params = {}
    for k, p in enumerate(m.group(1).split(",")):
        ptype, pname = p.split()
        params[pname] = (k + 1, int(ptype[-1]))  # texture number, components
    call = ast.parse(m.group(2).strip(), mode="eval").body
    assert isinstance(call, ast.Call) and call.func.id == six and len(call.args) == 6, m.group(2)

    def components(node) -> list[tuple[int, str]]:
        if isinstance(node, ast.Name):
            tex, n = params[node.id]
            return [(tex, "rgba"[j]) for j in range(n)]
        if isinstance(node, ast.Attribute):
            tex, n = params[node.value.id]
            assert all(_SWIZZLE[c] < n for c in node.attr), f"{node.value.id}.{node.attr}"
            return [(tex, "rgba"[_SWIZZLE[c]]) for c in node.attr]
        assert isinstance(node, ast.Call) and node.func.id in ("vec3", "float3"), ast.dump(node)
        return [c for a in node.args for c in components(a)]

    out = {i + 1: components(a) for i, a in enumerate(call.args)}
    assert all(len(v) == 3 for v in out.values()), out
    return out


def _layout_sources() -> dict[int, list[tuple[int, str]]]:
    """The same table from :data:`LAYOUT`."""
    out = {m: [None] * 3 for m in range(1, 7)}
    for tex, chans in enumerate(LAYOUT, start=1):
        for j, (m, c) in enumerate(chans):
            out[m]["rgb".index(c)] = (tex, "rgba"[j])
    return out


def _unpack_with(sources, textures) -> list[np.ndarray]:
    return [np.stack([textures[t - 1][..., "rgba".index(c)] for t, c in sources[m]], -1) for m in range(1, 7)]


@pytest.mark.parametrize("lang", ["glsl", "hlsl"])
def test_packed_recombination_follows_the_layout(packed_bake_dir, lang):
    text = _preprocessed(packed_bake_dir / "shaders", lang)
    sources = _packed_sources(text, lang)
    assert sources == _layout_sources()
    assert sources[6] == [(1, "a"), (2, "a"), (3, "a")]
    maps = [np.random.default_rng(i).random((4, 5, 3)) for i in range(6)]
    for got, want in zip(_unpack_with(sources, pack_blurs(maps)), maps):
        np.testing.assert_array_equal(got, want)


def test_a_tampered_packed_recombination_is_detected(packed_bake_dir):
    text = _preprocessed(packed_bake_dir / "shaders", "glsl")
    swapped = re.sub(r"vec3\(\s*p1\s*\.\s*a\s*,\s*p2\s*\.\s*a", "vec3(p2.a, p1.a", text)
    assert swapped != text
    sources = _packed_sources(swapped, "glsl")
    assert sources[6] == [(2, "a"), (1, "a"), (3, "a")] and sources != _layout_sources()
    maps = [np.random.default_rng(i).random((4, 5, 3)) for i in range(6)]
    assert not np.array_equal(_unpack_with(sources, pack_blurs(maps))[5], maps[5])


def test_the_convex_curvature_mapping_reaches_the_shaders_preview_and_report(tmp_path):
    """[curvature] lut_mapping = "convex" (the LUT reads max(k, 0): a concave surface reads flat) was
    honoured by curvature_lut_map only: the shaders took abs(k), the preview np.abs, and the report's
    clamp fractions counted |k|. Concave texels then read up to v = 0.097 in the shader where the
    bake's own map says 0."""
    import html
    import json

    from skinbake.pipeline.runner import bake
    from skinbake.report import build_report
    from tests.conftest import REPO

    char = tmp_path / "c"
    shutil.copytree(REPO / "sample_assets" / "sample_head", char)
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace("resolution = 512", "resolution = 64")
                    + '\n[curvature]\nestimator = "rusinkiewicz2004"\nlut_mapping = "convex"\n')
    out = tmp_path / "out"
    bake(char, out, only=["curvature_map", "lut_curvature"], echo=lambda s: None)
    build_report(out)
    consts = (out / "shaders" / "shader_constants.glsl").read_text()
    assert "#define SKIN_CURVATURE_CONVEX 1" in consts
    for lang in ("glsl", "hlsl"):
        text = _preprocessed(out / "shaders", lang)
        assert "max(curvaturePerMm, 0.0)" in text and "abs(curvaturePerMm)" not in text
    assert load_preview_assets(out).curvature_mapping == "convex"
    k = np.load(out / "curvature" / "curvature_vertex.npy").astype(np.float64)
    assert (k < -0.05).any()  # the sample has concave parts
    lo = json.loads((out / "manifest.json").read_text())
    lo = next(o for o in lo["outputs"] if o["name"] == "lut_curvature")["data"]["curvature_range_per_mm"][0]
    page = html.unescape((out / "report.html").read_text())
    assert f"{100 * (np.maximum(k, 0) < lo).mean():.2f} %" in page
    assert "max(k, 0) (lut_mapping convex" in page
