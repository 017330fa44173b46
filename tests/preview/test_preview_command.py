"""`skinbake preview OUT`: writes the side-by-side PNG; errors are one-line user errors."""

import numpy as np
import pytest

from skinbake.cli import main
from skinbake.io.images import read_image
from skinbake.preview.synthetic import write_synthetic_bake


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory):
    return write_synthetic_bake(tmp_path_factory.mktemp("synthetic_cmd"), texture_size=64, lut_size=32)


def test_preview_writes_lambert_and_skin_side_by_side(bake_dir, tmp_path):
    png = tmp_path / "p.png"
    rc = main(["preview", str(bake_dir), "-o", str(png), "--size", "64", "--light", "1", "0.5", "1",
               "--back-light", "0", "0", "-1", "--camera", "0.2", "0.1", "1"])
    assert rc == 0
    img = read_image(png, encoding="srgb")
    assert img.shape[0] == 64 and img.shape[1] > 128
    left, right = img[:, :64], img[:, 66:130]  # Lambert | skin | difference, 2 px gaps
    assert np.isfinite(img).all()
    assert np.abs(left - right).mean() > 0.01  # the skin view differs from Lambert


def test_missing_manifest_is_a_user_error(tmp_path, capsys):
    rc = main(["preview", str(tmp_path), "-o", str(tmp_path / "x.png")])
    assert rc == 1
    assert "manifest" in capsys.readouterr().err


def test_an_output_file_missing_from_the_bake_is_an_error_not_a_render_without_it(bake_dir, tmp_path, capsys):
    """A bake folder whose manifest lists a file that is gone (deleted, an interrupted copy): the preview
    rendered without that asset and exited 0 (no note); now it fails naming the file, and writes no PNG."""
    import json
    import shutil

    out = tmp_path / "incomplete"
    shutil.copytree(bake_dir, out)
    manifest = json.loads((out / "manifest.json").read_text())
    gone = next(o["path"] for o in manifest["outputs"] if o["name"] == "detail_normals")
    (out / gone).unlink()
    png = tmp_path / "p.png"
    assert main(["preview", str(out), "-o", str(png), "--size", "32"]) == 1
    err = capsys.readouterr().err
    assert f"{gone}: output listed in" in err and "is missing" in err and "bake again" in err
    assert not png.exists()


def test_non_png_output_is_refused(bake_dir, tmp_path, capsys):
    assert main(["preview", str(bake_dir), "-o", str(tmp_path / "x.jpg")]) == 2


@pytest.mark.parametrize("args, message", [
    (["--exposure", "nan"], "--exposure: expected a finite number > 0, got nan"),  # failed at the PNG writer
    (["--exposure", "-1"], "--exposure: expected a finite number > 0, got -1.0"),  # was accepted
    (["--ambient", "inf"], "--ambient: expected a finite number >= 0, got inf"),   # numpy warnings, then the writer
    (["--ambient", "-0.5"], "--ambient: expected a finite number >= 0, got -0.5"),
    (["--fov", "0"], "--fov: expected a finite number in (0, 180) degrees, got 0.0"),  # a RuntimeWarning first
    (["--fov", "180"], "--fov: expected a finite number in (0, 180) degrees, got 180.0"),
    (["--light-intensity", "-1"], "--light-intensity: expected a finite number >= 0, got -1.0"),  # was accepted
    (["--back-intensity", "nan"], "--back-intensity: expected a finite number >= 0, got nan"),
    (["--zoom", "inf"], "--zoom: expected a finite number > 0, got inf"),
    (["--size", "4"], "--size: expected an integer 8..8192 pixels, got 4"),
    (["--light", "0", "0", "0"], "--light: expected a finite, non-zero direction X Y Z, got 0 0 0"),
    (["--back-light", "nan", "0", "1"], "--back-light: expected a finite, non-zero direction X Y Z, got nan 0 1"),
    (["--camera", "0", "0", "0"], "--camera: expected a finite, non-zero direction X Y Z, got 0 0 0"),
    (["--target", "nan", "0", "0"], "--target: expected a finite point X Y Z, got nan 0 0"),
    (["--no-back-light", "--back-light", "0", "0", "-1"],  # was accepted silently
     "--no-back-light: cannot be combined with --back-light (which adds a back light)"),
    (["--no-back-light", "--back-intensity", "5"],  # was ignored silently (a byte-identical render)
     "--no-back-light: cannot be combined with --back-intensity (there is no back light to set it for)"),
])
def test_bad_options_are_one_line_errors_before_rendering(bake_dir, tmp_path, capfd, args, message):
    """Checked up front, each naming its option: no numpy warning, no render, no PNG."""
    png = tmp_path / "p.png"
    assert main(["preview", str(bake_dir), "-o", str(png), "--size", "32", *args]) == 2
    captured = capfd.readouterr()
    assert captured.err.strip() == f"skinbake: error: {message}"
    assert captured.out == "" and not png.exists()


def test_zero_light_and_ambient_are_valid(bake_dir, tmp_path):
    png = tmp_path / "p.png"
    assert main(["preview", str(bake_dir), "-o", str(png), "--size", "32", "--light-intensity", "0",
                 "--ambient", "0", "--no-back-light"]) == 0
    assert np.isfinite(read_image(png, encoding="srgb")).all()


def test_config_light_intensity_and_color_light_the_preview(tmp_path):
    """The config's key light intensity x color is the preview's (it always used 1); an option wins."""
    root = write_synthetic_bake(tmp_path / "b", texture_size=32, lut_size=16)
    toml = root.parent / "character" / "skinbake.toml"
    base = toml.read_text()
    assert 'role = "key"' in base

    def render(name, *args):
        png = tmp_path / f"{name}.png"
        assert main(["preview", str(root), "-o", str(png), "--size", "32", "--no-difference", *args]) == 0
        return read_image(png, encoding="linear")

    plain = render("plain")
    explicit = render("explicit", "--light-intensity", "0.25")
    toml.write_text(base.replace('role = "key"\n', 'role = "key"\nintensity = 0.5\ncolor = [0.5, 0.5, 0.5]\n'))
    from_config = render("config")
    assert np.array_equal(from_config, explicit)
    assert not np.array_equal(from_config, plain)
    assert np.array_equal(render("option_wins", "--light-intensity", "1"), plain)


def test_a_bc5_style_map_with_an_empty_blue_is_decoded_as_the_bake_decodes_it():
    """The preview took an empty blue channel as z = -1 (lit from behind); the bake rebuilds z."""
    from skinbake.normals.codec import unpack_normals
    from skinbake.preview.assets import decoded_normal_map

    rng = np.random.default_rng(3)
    xy = 0.5 + 0.2 * (rng.random((8, 8, 2)) - 0.5)
    px = np.concatenate([xy, np.zeros((8, 8, 1))], axis=2).astype(np.float32)
    def decoded(nm):  # every texel through the map's tap decoder
        h, w, c = nm.pixels.shape
        return nm.decode_taps(nm.pixels.reshape(-1, c)).reshape(h, w, 3)

    nm = decoded_normal_map(px, "opengl")
    assert not nm.packed and (decoded(nm)[..., 2] > 0.9).all()
    np.testing.assert_allclose(decoded(nm), unpack_normals(px[..., :2]), atol=1e-6)
    black = decoded_normal_map(np.zeros((4, 4, 3), np.float32), "opengl")  # empty texels are flat
    np.testing.assert_allclose(decoded(black), np.broadcast_to([0, 0, 1], (4, 4, 3)), atol=1e-6)


def test_a_normal_map_with_a_channel_count_no_normal_map_has_is_an_input_error():
    """A one-channel normal map reached the renderer and crashed it (a numpy broadcast error, exit 3)."""
    from skinbake.errors import InputError
    from skinbake.preview.assets import decoded_normal_map

    for px in (np.full((4, 4), 0.5, np.float32), np.full((4, 4, 1), 0.5, np.float32), np.zeros((4, 4, 5))):
        with pytest.raises(InputError, match=r"normal\.png: textures\.normal: a normal map needs 2-4 channels"):
            decoded_normal_map(px, "opengl", what="normal.png: textures.normal")
