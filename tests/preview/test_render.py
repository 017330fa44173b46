"""The preview on a synthetic bake (a sphere with every asset): where SSS must differ from Lambert, and
that broken assets change the image measurably."""

import numpy as np
import pytest

from skinbake.errors import InputError
from skinbake.preview.assets import load_preview_assets
from skinbake.preview.render import compose_side_by_side, render_preview
from skinbake.preview.synthetic import write_synthetic_bake
from skinbake.shading.skin_model import Light

SIZE = (96, 96)


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory):
    return write_synthetic_bake(tmp_path_factory.mktemp("synthetic"), radius_mm=6.0, texture_size=96, lut_size=48)


@pytest.fixture(scope="module")
def assets(bake_dir):
    return load_preview_assets(bake_dir)


def _geometric_ndl(render, light):
    p = render.surface.position_mm
    n = p / np.linalg.norm(p, axis=1, keepdims=True)  # sphere at the origin
    return n @ (np.asarray(light) / np.linalg.norm(light))


def test_every_asset_is_found_and_images_are_finite(assets):
    assert assets.lut is not None and assets.mapping.curvature_range_per_mm == (0.01, 1.0)
    assert assets.diffuse_blurs is not None and assets.diffuse_weights.shape == (6, 3)
    assert assets.detail_normal is not None and len(assets.blurred_normals) == 3
    assert assets.curvature_map is not None and assets.thickness_map is not None
    r = render_preview(assets, [Light((1, 0.3, 0.6)), Light((0, 0, -1))], size=SIZE)
    for img in (r.lambert, r.skin, compose_side_by_side(r)):
        assert np.isfinite(img).all()
    assert 0.5 < r.mask.mean() < 0.8  # a framed sphere covers about pi/4 of the frame


def test_light_wraps_past_the_terminator(assets):
    light = (1.0, 0.0, 0.0)
    r = render_preview(assets, [Light(light)], size=SIZE, ambient=0.0)
    ndl = _geometric_ndl(r, light)
    past = (ndl < -0.02) & (ndl > -0.25)
    lam = r.lambert[r.mask][past]
    skin = r.terms.diffuse[past]
    assert past.sum() > 30
    assert np.abs(lam).max() < 1e-9  # Lambert is black beyond the terminator
    # pre-integrated light wraps (radius 6 mm; the red profile's widest term is 2.7 mm): small but never zero
    assert skin[:, 0].min() > 1e-4 and skin[:, 0].mean() > 1e-3


def test_red_shift_in_the_penumbra(assets):
    # Around the terminator the light that reaches a point has travelled through the skin, red farthest:
    # the irradiance (shaded colour divided by the diffuse albedo) turns red, where Lambert's stays white.
    light = (1.0, 0.0, 0.0)
    r = render_preview(assets, [Light(light)], size=SIZE, ambient=0.0)
    ndl = _geometric_ndl(r, light)
    band = (ndl > -0.1) & (ndl < 0.2)
    assert band.sum() > 50
    lit_skin = r.terms.diffuse[band] / r.surface.diffuse_albedo[band]
    lit_lam = r.lambert[r.mask][band] / r.surface.albedo[band]
    np.testing.assert_allclose(lit_lam[:, 0], lit_lam[:, 1], atol=1e-12)  # white light stays white
    red, green, blue = lit_skin.sum(axis=0)
    assert red > 1.05 * green and green > blue


def test_thin_parts_are_brighter_under_a_back_light(assets):
    # The synthetic thickness map is 0.5 mm on the upper hemisphere and 30 mm below.
    r = render_preview(assets, [Light((0.0, 0.0, -1.0), (2.0, 2.0, 2.0))], size=SIZE, ambient=0.0)
    y = r.surface.position_mm[:, 1]
    upper, lower = y > 1.0, y < -1.0
    trans = r.terms.translucency
    lam = r.lambert[r.mask]
    assert np.abs(lam).max() < 1e-9  # the visible side faces away from the light
    assert trans[upper].mean() > 0.05 and trans[lower].mean() < 1e-6
    skin = r.skin[r.mask]
    assert skin[upper].mean() > 10 * (skin[lower].mean() + 1e-6)


def _diff(a, b):
    return float(np.abs(a - b).mean())


def test_transposed_lut_changes_the_render(assets):
    lights = [Light((1.0, 0.2, 0.4))]
    base = render_preview(assets, lights, size=SIZE)
    import copy

    bad = copy.copy(assets)
    bad.lut = np.ascontiguousarray(assets.lut.transpose(1, 0, 2))
    other = render_preview(bad, lights, size=SIZE)
    m = base.mask
    assert _diff(base.skin[m], other.skin[m]) > 0.02


def test_dropped_blur_weights_change_the_render(assets):
    import copy

    lights = [Light((1.0, 0.2, 0.4))]
    base = render_preview(assets, lights, size=SIZE)
    bad = copy.copy(assets)
    w = np.zeros((6, 3))
    w[0] = 1.0  # only the narrowest map: the profile's wide terms dropped
    bad.diffuse_weights = w
    other = render_preview(bad, lights, size=SIZE)
    m = base.mask
    assert _diff(base.skin[m], other.skin[m]) > 2e-3
    # and the blurred recombination is smoother: less texel-to-texel contrast across the stripes
    assert np.abs(np.diff(base.surface.diffuse_albedo[:, 0])).mean() < np.abs(
        np.diff(other.surface.diffuse_albedo[:, 0])).mean()


def test_packed_blurs_unpack_to_the_same_maps_and_render(assets, tmp_path):
    packed = load_preview_assets(write_synthetic_bake(tmp_path, radius_mm=6.0, texture_size=96, lut_size=48,
                                                      packed_blurs=True))
    assert "blurred diffuse maps unpacked from diffuse_blur_packed_1..5" in packed.notes
    assert len(packed.diffuse_blurs) == 6
    for a, b in zip(packed.diffuse_blurs, assets.diffuse_blurs):
        assert a.shape == b.shape and np.array_equal(a, b)  # (the same EXR half values, moved channels)
    assert np.array_equal(packed.diffuse_weights, assets.diffuse_weights)
    lights = [Light((1.0, 0.2, 0.4))]
    assert np.array_equal(render_preview(packed, lights, size=SIZE).skin, render_preview(assets, lights, size=SIZE).skin)
    # and the layout is what is read: swapping map 6 with map 1 (its alpha) would change the maps
    assert not np.array_equal(packed.diffuse_blurs[5], packed.diffuse_blurs[0])


def test_broken_assets_on_disk_change_the_render_and_are_reported(bake_dir, tmp_path):
    # Break the bake folder itself: LUT file transposed, blur weights removed from the manifest (and profile).
    import json
    import shutil

    from skinbake.io.images import read_image, write_image

    lights = [Light((1.0, 0.2, 0.4))]
    good = render_preview(load_preview_assets(bake_dir), lights, size=SIZE)
    broken = tmp_path / "broken"
    shutil.copytree(bake_dir, broken)
    lut_path = broken / "lut_curvature.exr"
    write_image(lut_path, read_image(lut_path).transpose(1, 0, 2).copy(), fmt="exr-float")
    # a file replaced behind the manifest's back is refused (BakeFolder.load checks the hash) ...
    with pytest.raises(InputError, match="lut_curvature.*does not match its manifest hash"):
        load_preview_assets(broken)
    # ... and one the manifest vouches for (a bake that wrote wrong values) is rendered as it is
    from skinbake.io.atomic import file_hash

    manifest = json.loads((broken / "manifest.json").read_text())
    for out in manifest["outputs"]:
        if out["name"] == "lut_curvature":
            out["hash"] = file_hash(lut_path)
        out["data"].pop("weight_rgb", None)
        if out["name"] == "profile":
            out["data"].pop("weights_rgb", None)
    # (the profile output leaves the manifest with its file: a listed file that is gone is an incomplete
    # bake, which the preview refuses, test_preview_command)
    manifest["outputs"] = [o for o in manifest["outputs"] if o["name"] != "profile"]
    (broken / "manifest.json").write_text(json.dumps(manifest))
    (broken / "profile.json").unlink()
    assets = load_preview_assets(broken)
    assert assets.diffuse_blurs is None
    assert any("no weights recorded" in n for n in assets.notes)
    bad = render_preview(assets, lights, size=SIZE)
    m = good.mask
    assert np.abs(good.skin[m] - bad.skin[m]).mean() > 0.02


def test_tonemap_is_reinhard_above_the_knee_and_finite_for_any_exposure():
    """Reinhard's x / (1 + x) rescaled to the 0.8 knee, evaluated independently; an exposure that
    overflows to +inf maps to white (it gave inf / inf = NaN, which reached the PNG writer)."""
    from skinbake.preview.render import tonemap

    x = np.array([0.0, 0.5, 0.8, 0.9, 2.0, 100.0])
    over = (x - 0.8) / 0.2
    expected = np.where(x > 0.8, 0.8 + 0.2 * over / (1.0 + over), x)
    assert tonemap(x) == pytest.approx(expected, abs=1e-12)
    huge = tonemap(np.array([0.0, 1e-300, 0.5, 3.0]), exposure=1e308)
    assert np.isfinite(huge).all() and huge[0] == 0.0 and huge[2] == 1.0 and huge[3] == 1.0


@pytest.mark.parametrize("channels, green, empty_blue", [(3, "opengl", False), (3, "directx", False),
                                                         (3, "opengl", True), (2, "opengl", False),
                                                         (4, "directx", False)])
def test_a_normal_map_decoded_at_its_taps_samples_as_the_whole_map_decoded(channels, green, empty_blue):
    # (the preview decodes only the texels its lookups gather; this is the whole-map decode it replaced)
    from skinbake.normals.codec import unpack_normals
    from skinbake.preview.assets import decoded_normal_map
    from skinbake.preview.render import sample_texture

    rng = np.random.default_rng(channels + 7 * empty_blue)
    px = rng.random((37, 53, channels)).astype(np.float32)
    if empty_blue:
        px[..., 2] = 0.0  # z rebuilt from x, y over the whole map
    px[4, 9, :3 if channels >= 3 else 2] = 0.0  # a black texel: flat
    nm = decoded_normal_map(px, green)
    assert nm.decode_taps is not None and not nm.packed and nm.green == "opengl"
    uv = np.concatenate([rng.random((500, 2)), [[0.0, 0.0], [1.0, 1.0], [9.5 / 53, 1 - 4.5 / 37]]])
    whole = unpack_normals(px, green=green)
    assert np.allclose(sample_texture(nm.pixels, uv, nm.decode_taps), sample_texture(whole, uv), atol=1e-7, rtol=0)
