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
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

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
    assert "skinPenumbraCoord" not in text
    assert "all weight on map 1" in text and "d'Eon and Luebke 2007 default" in text
    _compile(["-V", "-o", str(tmp_path / "f.spv"), "skin_example.frag"], out / "shaders")
    _compile(["-V", "-D", "-e", "main", "-S", "frag", "-o", str(tmp_path / "h.spv"), "skin_example.hlsl"],
             out / "shaders")
