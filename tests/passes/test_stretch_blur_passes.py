"""The stretch and diffuse_blur passes, end to end through the runner."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from skinbake.io.images import read_image, read_metadata, write_image
from skinbake.pipeline.runner import bake

from tests.conftest import parallelogram_obj

HEAD_DIR = Path(__file__).resolve().parents[3] / "shared" / "assets" / "lee_perry_smith"

# A 40 x 40 mm flat square whose UVs cover [0.125, 0.875]^2: one chart with a background ring.
QUAD_OBJ = """v 0 0 0
v 40 0 0
v 40 40 0
v 0 40 0
vt 0.125 0.125
vt 0.875 0.125
vt 0.875 0.875
vt 0.125 0.875
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""


def _character(root: Path, *, albedo: np.ndarray | None = None, irradiance: np.ndarray | None = None,
               output: str = "", section: str = "") -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "quad.obj").write_text(QUAD_OBJ)
    if albedo is None:
        albedo = np.random.default_rng(0).random((64, 64, 3)).astype(np.float32)
    write_image(root / "albedo.png", albedo, fmt="png16", encoding="srgb")
    irr = ""
    if irradiance is not None:
        write_image(root / "irr.exr", irradiance, fmt="exr-float")
        irr = '[textures.irradiance]\npath = "irr.exr"\n'
    (root / "skinbake.toml").write_text(f"""
[mesh]
path = "quad.obj"
mm_per_unit = 1.0

[textures.albedo]
path = "albedo.png"
{irr}
[scene]
effects = ["texture_space_diffusion"]

[output]
resolution = 64
padding_px = 4
{output}

{section}
""")
    return root


@pytest.fixture
def quiet():
    lines: list[str] = []
    return lines.append


def _entries(res):
    return {o["name"]: o for o in res.manifest["outputs"]}


def test_bake_writes_stretch_and_six_maps_with_shader_data(tmp_path, quiet):
    char = _character(tmp_path / "c")
    res = bake(char, tmp_path / "out", echo=quiet)
    assert res.baked == ["profile", "stretch", "diffuse_blur"]
    e = _entries(res)
    assert {f"diffuse_blur_{i}" for i in range(1, 7)} <= set(e)
    # stretch: 40 mm over 0.75 of 64 texels = 0.8333 mm per texel along U and V
    st = read_image(tmp_path / "out" / e["stretch"]["path"])
    mask = read_image(tmp_path / "out" / e["chart_mask"]["path"])[..., 0] > 0.5
    assert st.shape == (64, 64, 2) and mask.sum() == 48 * 48
    assert np.allclose(st[mask], 40.0 / 48, rtol=1e-6)
    assert e["stretch"]["units"] == "mm/texel" and e["stretch"]["data"]["chart_area_ok"] == [True]
    assert e["stretch"]["data"]["chart_area_mesh_mm2"][0] == pytest.approx(1600.0)
    assert e["stretch"]["data"]["chart_area_raster_mm2"][0] == pytest.approx(1600.0, rel=1e-5)
    profile = json.loads((tmp_path / "out" / e["profile"]["path"]).read_text())
    fit = np.asarray(profile["weights_rgb"])
    shader = fit / fit.sum(axis=0)  # the weights the shader uses: a uniform map stays uniform
    assert e["diffuse_blur_1"]["data"]["fit_weights_rgb_all"] == profile["weights_rgb"]
    assert np.asarray(e["diffuse_blur_1"]["data"]["weights_rgb_all"]).sum(axis=0) == pytest.approx([1, 1, 1])
    for i in range(1, 7):
        d = e[f"diffuse_blur_{i}"]
        assert d["format"] == "exr-half" and d["encoding"] == "linear"
        assert d["data"]["variance_mm2_rgb"] == profile["variances_mm2"][i - 1]
        assert d["data"]["weights_rgb"] == pytest.approx(shader[i - 1].tolist(), rel=1e-12)
        assert d["data"]["sigma_mm_rgb"] == pytest.approx(np.sqrt(profile["variances_mm2"][i - 1]).tolist())
        # uniform stretch: one pyramid level per chart, no per-texel levels, no anisotropic texel
        assert d["data"]["pyramid_texels_per_level"] == []
        assert d["data"]["anisotropic_texels_promoted"] == d["data"]["anisotropic_texels_capped"] == 0
        meta = read_metadata(tmp_path / "out" / d["path"])
        assert meta["data"]["weights_rgb"] == d["data"]["weights_rgb"]
        img = read_image(tmp_path / "out" / d["path"])
        assert img.shape == (64, 64, 3) and np.isfinite(img).all()
    assert bake(char, tmp_path / "out", echo=quiet).cached == ["profile", "stretch", "diffuse_blur"]


def test_constant_albedo_stays_constant_and_is_padded(tmp_path, quiet):
    albedo = np.full((64, 64, 3), 0.5, np.float32)
    albedo[:8] = 1.0  # background rows (outside the chart) that must not leak in
    char = _character(tmp_path / "c", albedo=albedo, output='color_format = "exr-float"')
    res = bake(char, tmp_path / "out", echo=quiet)
    e = _entries(res)
    mask = read_image(tmp_path / "out" / e["chart_mask"]["path"])[..., 0] > 0.5
    linear_half = read_image(char / "albedo.png", encoding="srgb")[32, 32]
    from scipy import ndimage

    dist = ndimage.distance_transform_edt(~mask)
    ring = (dist > 0) & (dist <= 4)
    far = dist > 4
    total = np.zeros(3)
    weights = np.asarray(json.loads((tmp_path / "out" / e["profile"]["path"]).read_text())["weights_rgb"])
    for i in range(1, 7):
        img = read_image(tmp_path / "out" / e[f"diffuse_blur_{i}"]["path"])
        assert np.abs(img[mask] - linear_half).max() < 1e-5  # no energy from the bright rows
        assert np.abs(img[ring] - linear_half).max() < 1e-5  # padding repeats chart values
        assert np.all(img[far] == 0.0)
        total = total + weights[i - 1] * img[32, 32]
    # the shader's sum_i w_i blur_i reproduces the (normalised) profile's integral times the albedo
    assert np.allclose(total, weights.sum(axis=0) * linear_half, rtol=1e-5)


def test_resampled_input_irradiance_and_png16(tmp_path, quiet):
    irr = np.full((32, 48, 3), 0.8, np.float32)  # a lighting map of another size than the output (LDR: an
    # HDR one is refused for png16, test_an_hdr_input_with_png_color_format_is_refused)
    char = _character(tmp_path / "c", irradiance=irr, output='color_format = "png16"',
                      section='[diffuse_blur]\nquality = "high"\nincremental = true')
    res = bake(char, tmp_path / "out", echo=quiet)
    d = _entries(res)["diffuse_blur_3"]
    assert d["format"] == "png16" and d["path"].endswith(".png")
    assert d["data"]["source"] == "textures.irradiance" and d["data"]["source_size"] == [48, 32]
    assert d["data"]["quality"] == "high" and d["data"]["incremental"] is True
    img = read_image(tmp_path / "out" / d["path"])
    assert img.shape == (64, 64, 3)
    assert np.allclose(img[32, 32], 0.8, atol=1e-4)


@pytest.mark.parametrize("pack, names", [("none", [f"diffuse_blur_{i}" for i in range(1, 7)]),
                                         ("rgba", [f"diffuse_blur_packed_{i}" for i in range(1, 6)])])
def test_maps_blurred_from_irradiance_are_labelled_irradiance(tmp_path, quiet, pack, names):
    """The units in the manifest and in each file say what was blurred: an albedo's maps are a
    reflectance, an irradiance map's are light in the input's (linear, maybe HDR) units."""
    section = f'[diffuse_blur]\npack = "{pack}"'
    for source, irradiance, units in [("albedo", None, "reflectance"),
                                      ("irradiance", np.full((64, 64, 3), 2.5, np.float32),
                                       "irradiance (linear, as the input)")]:
        char = _character(tmp_path / source, irradiance=irradiance, section=section)
        res = bake(char, tmp_path / source / "out", echo=quiet)
        e = _entries(res)
        for name in names:
            assert e[name]["data"]["source"] == f"textures.{source}"
            assert e[name]["units"] == units
            assert read_metadata(tmp_path / source / "out" / e[name]["path"])["units"] == units


@pytest.mark.parametrize("size, warned", [(32, False), (16, True)])
def test_enlarging_the_source_more_than_twofold_warns(tmp_path, quiet, size, warned):
    """The 64^2 output from a 32^2 albedo (2x) bakes quietly; from 16^2 (4x) with a warning naming
    the texture, both sizes and the factor, kept in the manifest."""
    albedo = np.random.default_rng(1).random((size, size, 3)).astype(np.float32)
    res = bake(_character(tmp_path / "c", albedo=albedo), tmp_path / "out", echo=quiet)
    got = [w["message"] for w in res.manifest["warnings"] if w["pass"] == "diffuse_blur"]
    if warned:
        assert got == [f"textures.albedo is {size}x{size} texels, enlarged 4x to the output's 64x64: the baked "
                       "maps hold no detail finer than the source's texels"]
    else:
        assert got == []


def test_packed_textures_hold_the_six_maps_exactly(tmp_path, quiet):
    from skinbake.diffusion.packing import LAYOUT, PACKED_NAMES

    plain = bake(_character(tmp_path / "a", output='color_format = "exr-float"'), tmp_path / "plain", echo=quiet)
    char = _character(tmp_path / "b", output='color_format = "exr-float"', section='[diffuse_blur]\npack = "rgba"')
    res = bake(char, tmp_path / "packed", echo=quiet)
    e, p = _entries(res), _entries(plain)
    assert not any(n.startswith("diffuse_blur_") and n not in PACKED_NAMES for n in e)  # no unpacked maps
    maps = [read_image(tmp_path / "plain" / p[f"diffuse_blur_{i}"]["path"]) for i in range(1, 7)]
    seen = set()
    for name, chans in zip(PACKED_NAMES, LAYOUT):
        d = e[name]
        tex = read_image(tmp_path / "packed" / d["path"])
        assert tex.shape == (64, 64, len(chans)) and d["encoding"] == "linear"
        assert d["data"]["channels"] == [f"{m}.{c}" for m, c in chans]
        for k, (m, c) in enumerate(chans):  # the same values as the unpacked bake's map, channel by channel
            assert np.array_equal(tex[..., k], maps[m - 1][..., "rgb".index(c)]), (name, k)
            seen.add((m, c))
        held = {m for m, _ in chans}
        assert [md["index"] for md in d["data"]["held_maps"]] == sorted(held)
        for md in d["data"]["held_maps"]:  # each held map's weights and variances, as the unpacked bake records them
            ref = p[f"diffuse_blur_{md['index']}"]["data"]
            assert md["weights_rgb"] == ref["weights_rgb"] and md["variance_mm2_rgb"] == ref["variance_mm2_rgb"]
        assert read_metadata(tmp_path / "packed" / d["path"])["data"]["packing"]["layout"] == d["data"]["packing"]["layout"]
    assert seen == {(m, c) for m in range(1, 7) for c in "rgb"}  # every channel of every map, once
    # packing is a parameter of the pass: switching it rebakes, baking again is a no-op
    assert bake(char, tmp_path / "packed", echo=quiet).cached == ["profile", "stretch", "diffuse_blur"]
    assert plain.manifest["passes"]["diffuse_blur"]["params"].get("pack") is None  # unpacked keys unchanged


def test_pack_setting_rejects_unknown_layouts(tmp_path, quiet, capsys):
    from skinbake.cli import main

    char = _character(tmp_path / "c", section='[diffuse_blur]\npack = "rg"')
    assert main(["bake", str(char), "-o", str(tmp_path / "out")]) != 0
    err = capsys.readouterr().err
    assert "diffuse_blur" in err and "pack" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "manifest.json").exists()


@pytest.mark.parametrize("angle", [90.0, 50.0])
def test_the_manifest_records_the_angle_of_the_uv_axes_on_the_surface(tmp_path, quiet, angle):
    """A flat parallelogram whose UVs are a square: U and V meet at the parallelogram's angle at
    every texel (the shear the blur's per-axis stretch does not model)."""
    char = _character(tmp_path / "c")
    (char / "quad.obj").write_text(parallelogram_obj(angle, 0.125))
    data = _entries(bake(char, tmp_path / "out", echo=quiet))["stretch"]["data"]
    assert data["uv_angle_deg_p5_p25_p50"] == pytest.approx([angle] * 3, abs=0.01)
    assert data["uv_angle_texels_below_60_deg"] == (1.0 if angle < 60 else 0.0)


@pytest.mark.parametrize("angle", [90.0, 50.0])
def test_the_sheared_quality_follows_the_surface_where_the_uvs_shear(tmp_path, quiet, angle):
    """quality = "sheared" (the shear-aware reference): on a flat chart whose U and V meet at 90
    degrees it is the reference level's blur, at 50 degrees it is not (the slanted second pass);
    it reads the mesh, so the mesh is in its inputs."""
    from skinbake.io.images import read_image as read

    maps = {}
    for quality in ("reference", "sheared"):
        char = _character(tmp_path / quality, section=f'[diffuse_blur]\nquality = "{quality}"\n')
        (char / "quad.obj").write_text(parallelogram_obj(angle, 0.125))
        res = bake(char, tmp_path / f"out_{quality}", echo=quiet)
        e = _entries(res)
        assert e["diffuse_blur_6"]["data"]["method"] == ("fir_sheared" if quality == "sheared" else "fir_wide")
        maps[quality] = [read(tmp_path / f"out_{quality}" / e[f"diffuse_blur_{i}"]["path"]) for i in (5, 6)]
        mask = read(tmp_path / f"out_{quality}" / e["chart_mask"]["path"])[..., 0] > 0.5
        assert all(np.isfinite(m).all() for m in maps[quality])
    inner = np.zeros_like(mask)
    inner[20:44, 20:44] = True  # (away from the chart's border, where the two normalise the same way)
    diff = max(float(np.sqrt(np.mean((a - b)[inner] ** 2))) for a, b in zip(maps["reference"], maps["sheared"]))
    if angle == 90.0:
        assert diff < 2e-4
    else:
        assert diff > 2e-3


def test_head_bake(tmp_path, quiet):
    if not (HEAD_DIR / "LeePerrySmith.glb").is_file():
        pytest.skip(f"shared asset {HEAD_DIR} absent")
    root = tmp_path / "head"
    root.mkdir()
    shutil.copy(HEAD_DIR / "LeePerrySmith.glb", root)
    shutil.copy(HEAD_DIR / "Map-COL.jpg", root)
    (root / "skinbake.toml").write_text("""
[mesh]
path = "LeePerrySmith.glb"
mm_per_unit = 50.35
flip_v = true  # the scan's textures are painted for the other V origin (tests/io/test_meshes.py)

[textures.albedo]
path = "Map-COL.jpg"

[scene]
effects = ["texture_space_diffusion"]

[output]
resolution = 256
""")
    res = bake(root, tmp_path / "out", echo=quiet)
    e = _entries(res)
    data = e["stretch"]["data"]
    assert data["total_area_raster_mm2"] == pytest.approx(data["total_area_mesh_mm2"], rel=0.02)
    assert sum(data["chart_area_ok"]) >= data["charts"] - 2  # the eyeballs' overlapping UVs may warn
    # the scan's layout shears: U and V meet well away from 90 degrees on much of the head
    p5, p25, p50 = data["uv_angle_deg_p5_p25_p50"]
    assert 30 < p5 < p25 < p50 < 80 and 0.2 < data["uv_angle_texels_below_60_deg"] < 0.4
    albedo = read_image(root / "Map-COL.jpg", encoding="srgb")
    for i in (1, 6):
        img = read_image(tmp_path / "out" / e[f"diffuse_blur_{i}"]["path"])
        assert np.isfinite(img).all() and img.min() >= 0.0 and img.max() <= albedo.max() + 1e-3
    # the widest blur is smoother than the narrowest
    b1 = read_image(tmp_path / "out" / e["diffuse_blur_1"]["path"])
    b6 = read_image(tmp_path / "out" / e["diffuse_blur_6"]["path"])
    assert np.abs(np.diff(b6, axis=1)).mean() < np.abs(np.diff(b1, axis=1)).mean()


def test_non_finite_irradiance_names_the_file_the_key_and_the_texel(tmp_path, quiet):
    import OpenImageIO as oiio

    from skinbake.errors import InputError

    char = _character(tmp_path / "c", irradiance=np.full((64, 64, 3), 0.5, np.float32))
    irr = np.full((64, 64, 3), 0.5, np.float32)
    irr[9, 4, 2] = np.inf  # written past skinbake's writer, which refuses non-finite values
    out = oiio.ImageOutput.create(str(char / "irr.exr"))
    assert out.open(str(char / "irr.exr"), oiio.ImageSpec(64, 64, 3, "float")) and out.write_image(irr)
    out.close()
    with pytest.raises(InputError) as info:
        bake(char, tmp_path / "out", echo=quiet)
    assert str(info.value) == (f"{(char / 'irr.exr').resolve()}: textures.irradiance has a non-finite value at "
                               "texel (x=4, y=9) channel 2")


def test_albedo_above_one_warns_and_an_hdr_irradiance_does_not_but_a_negative_one_does(tmp_path, quiet):
    import OpenImageIO as oiio

    char = _character(tmp_path / "c")
    alb = np.full((64, 64, 3), 0.5, np.float32)
    alb[3, 7, 1] = 1.5
    alb[20, 2, 0] = -0.25
    out = oiio.ImageOutput.create(str(char / "alb.exr"))  # written past skinbake's writer: a user's file
    assert out.open(str(char / "alb.exr"), oiio.ImageSpec(64, 64, 3, "float")) and out.write_image(alb)
    out.close()
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace('path = "albedo.png"', 'path = "alb.exr"\nencoding = "linear"'))
    res = bake(char, tmp_path / "out", echo=quiet)
    got = [w["message"] for w in res.manifest["warnings"] if "outside [0, 1]" in w["message"]]
    assert got == [f"{(char / 'alb.exr').resolve()}: textures.albedo, decoded to linear, has 2 texel(s) outside "
                   "[0, 1] (first: 1.5 at texel (x=7, y=3) channel 1): an albedo reflects at most the light it "
                   "receives; blurred as given (validate: SB-TEX-007)"]
    hdr = _character(tmp_path / "h", irradiance=np.full((64, 64, 3), 2.5, np.float32))
    res = bake(hdr, tmp_path / "out_h", echo=quiet)
    assert not [w for w in res.manifest["warnings"] if "outside [0, 1]" in w["message"] or "below 0" in w["message"]]
    # light received is never negative: warned (it was blurred into negative maps silently)
    irr = np.full((64, 64, 3), 2.5, np.float32)
    irr[10:12, :, 2] = -5.0
    neg = _character(tmp_path / "n", irradiance=irr)
    res = bake(neg, tmp_path / "out_n", echo=quiet)
    got = [w["message"] for w in res.manifest["warnings"] if "below 0" in w["message"]]
    assert got == [f"{(neg / 'irr.exr').resolve()}: textures.irradiance has 128 texel(s) below 0 (first: -5 at "
                   "texel (x=0, y=10) channel 2): light received is not negative; blurred as given, so the "
                   "blurred maps hold negative values too (validate: SB-TEX-007)"]


def test_uvs_off_the_tile_warn_and_name_the_cause_of_the_area_mismatch(tmp_path, quiet):
    char = _character(tmp_path / "c")
    (char / "quad.obj").write_text(QUAD_OBJ.replace("vt 0.875 0.875", "vt 1.375 0.875"))
    res = bake(char, tmp_path / "out", echo=quiet)
    msgs = [w["message"] for w in res.manifest["warnings"] if w["pass"] == "stretch"]
    assert msgs[0].endswith("1 of 4 vertices have UVs outside the 0..1 tile (first: vertex 2 at (1.375, 0.875)); "
                            "skinbake bakes the 0..1 tile only: the texels of those triangles beyond it are not "
                            "covered (validate: SB-MSH-004)"), msgs
    assert len(msgs) == 2 and msgs[1].endswith("UVs outside the 0..1 tile, overlapping or flipped?"), msgs
    res = bake(_character(tmp_path / "ok"), tmp_path / "out_ok", echo=quiet)
    assert not [w for w in res.manifest["warnings"] if w["pass"] == "stretch"]


def test_a_fit_of_other_than_six_gaussians_stops_the_bake_before_it_starts(tmp_path, quiet):
    """Texture-space diffusion bakes six maps: n_gaussians = 4 (free variances) is a config error at
    'profile.n_gaussians' from bake (nothing written), plan and validate (SB-CFG-008); a bake that does
    not plan the blur (``--only lut_curvature``) runs."""
    from skinbake.errors import ConfigError
    from skinbake.validate import validate_character

    char = _character(tmp_path / "c", section='[profile]\nmodel = "dipole"\npreset = "skin1"\n'
                                              'fit_variances = "free"\nn_gaussians = 4')
    with pytest.raises(ConfigError, match=r"key 'profile\.n_gaussians': texture-space diffusion bakes 6 blurred "
                                          r"maps, one per Gaussian of the fit; got n_gaussians = 4"):
        bake(char, tmp_path / "out", echo=quiet)
    assert not (tmp_path / "out").exists()
    found = validate_character(char).by_code("SB-CFG-008")
    assert [(f.location.value, f.message.split(";")[0]) for f in found] == [
        ("profile.n_gaussians", "texture-space diffusion bakes 6 blurred maps, one per Gaussian of the fit")]
    res = bake(char, tmp_path / "lut", only=["lut_curvature"], echo=quiet)
    assert res.baked == ["profile", "lut_curvature"]


def test_a_profile_wider_than_the_fit_reaches_warns_or_stops_the_blur(tmp_path, quiet):
    """With the six fixed d'Eon variances (up to 7.41 mm^2) a 100 mm^2 Gaussian keeps 19 % of its
    energy (a warning naming the fix), and a 1e6 mm^2 one none: the shader's weights then put the
    channel on map 0, an unblurred diffuse presented as diffusion. That is now an error."""
    from skinbake.errors import PipelineError

    wide = '[profile]\nmodel = "sum_of_gaussians"\nvariances_mm2 = [{v}]\nweights_rgb = [[1, 1, 1]]\n'
    lines: list[str] = []
    char = _character(tmp_path / "w", section=wide.format(v=100.0))
    res = bake(char, tmp_path / "w_out", echo=lines.append)
    warned = [w["message"] for w in res.manifest["warnings"] if w["pass"] == "profile"]
    assert len(warned) == 1 and "keeps only r 18.8 %, g 18.8 %, b 18.8 %" in warned[0]
    assert 'fit_variances = "free"' in warned[0]
    char = _character(tmp_path / "x", section=wide.format(v=1e6))
    with pytest.raises(PipelineError, match=r"keeps 0.0021 % of channel r.s energy"):
        bake(char, tmp_path / "x_out", echo=quiet)
    char = _character(tmp_path / "f", section=wide.format(v=1e6) + 'fit_variances = "free"\n')
    res = bake(char, tmp_path / "f_out", echo=quiet)
    assert not [w for w in res.manifest["warnings"] if w["pass"] == "profile"]


def test_an_hdr_input_with_png_color_format_is_refused(tmp_path, quiet):
    """A PNG stores [0, 1]: an irradiance map up to 2.5 baked to png16 came out clipped at 1.0, its
    red 14 % darker on the real head, with no word. EXR keeps it."""
    from skinbake.errors import InputError
    from skinbake.io.images import read_image

    irr = np.full((64, 64, 3), 0.5, np.float32)
    irr[:, 32:] = 2.5
    char = _character(tmp_path / "h", irradiance=irr, output='color_format = "png16"')
    with pytest.raises(InputError, match=r"irr.exr: textures.irradiance has values up to 2.5, but "
                                         r"output.color_format = 'png16' stores \[0, 1\]"):
        bake(char, tmp_path / "out", echo=quiet)
    assert not list((tmp_path / "out").rglob("diffuse_blur*"))  # (the stretch pass before it baked)
    ok = _character(tmp_path / "e", irradiance=irr)  # exr-half
    res = bake(ok, tmp_path / "out_e", echo=quiet)
    blurred = read_image(tmp_path / "out_e" / _entries(res)["diffuse_blur_1"]["path"])
    assert blurred.max() > 2.0


def test_an_albedo_beside_an_irradiance_map_is_not_an_input_of_the_blur(tmp_path, quiet):
    """The blur reads the irradiance map when one is declared: editing the albedo rebaked it (same
    bytes out), and the depfile listed the albedo."""
    from skinbake.io.images import write_image

    char = _character(tmp_path / "c", irradiance=np.full((64, 64, 3), 0.4, np.float32))
    first = bake(char, tmp_path / "out", echo=quiet)
    assert "diffuse_blur" in first.baked
    assert "albedo" not in first.manifest["passes"]["diffuse_blur"]["inputs"]  # (no pass reads it: the
    assert "albedo" in first.manifest["other_inputs"]  # manifest and the depfile list it for the report, validate)
    write_image(char / "albedo.png", np.full((64, 64, 3), 0.9, np.float32), fmt="png16", encoding="srgb")
    again = bake(char, tmp_path / "out", echo=quiet)
    assert "diffuse_blur" not in again.baked


def test_a_chart_whose_raster_area_is_half_its_mesh_area_warns_naming_texel_charts(tmp_path, quiet):
    """Two 40 mm squares on one UV square (overlapping UVs): 3200 mm^2 of mesh on 1600 mm^2 of texels."""
    char = _character(tmp_path / "c")
    second = "v 0 0 10\nv 40 0 10\nv 40 40 10\nv 0 40 10\nf 5/1 6/2 7/3\nf 5/1 7/3 8/4\n"
    (char / "quad.obj").write_text(QUAD_OBJ + second)
    res = bake(char, tmp_path / "out", echo=quiet)
    got = [w["message"] for w in res.manifest["warnings"] if w["pass"] == "stretch"]
    assert len(got) == 1 and got[0].startswith("1 of 1 texel charts (4-connected covered texels"), got
    assert "3200.0 mm^2" in got[0] and "1600.0 mm^2 against" in got[0], got
    assert _entries(res)["stretch"]["data"]["chart_area_ok"] == [False]


def test_uvs_that_cover_no_texel_stop_the_blur_naming_the_mask_and_the_size(tmp_path):
    # every UV off the 0..1 tile: the stretch pass warns naming the mesh, the blur stops (no outputs)
    from skinbake.errors import InputError

    char = _character(tmp_path / "c")
    (char / "quad.obj").write_text(QUAD_OBJ.replace("vt 0.", "vt 3."))
    lines: list[str] = []
    with pytest.raises(InputError, match=r"the chart mask \(output chart_mask of the stretch pass\) is empty at "
                                         r"64x64: no triangle's UVs cover a texel centre"):
        bake(char, tmp_path / "out", echo=lines.append)
    assert any("quad.obj covers a texel centre at 64x64" in w for w in lines), lines
    assert not list((tmp_path / "out").rglob("diffuse_blur*"))
