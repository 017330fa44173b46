"""Image I/O: formats, bit depths, channel counts, sRGB decoding, metadata, errors, atomicity."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import InputError, OutputError
from skinbake.io.images import read_image, read_info, read_metadata, write_image


def srgb_to_linear(c):
    """IEC 61966-2-1:1999 sRGB electro-optical transfer function (the independent reference)."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


@pytest.mark.parametrize("fmt, tol", [("exr-float", 0.0), ("exr-half", 1e-3), ("png16", 1 / 65535), ("png8", 1 / 255)])
@pytest.mark.parametrize("channels", [1, 2, 3, 4])
def test_roundtrip_formats_and_channels(tmp_path, fmt, tol, channels):
    rng = np.random.default_rng(channels)
    a = rng.random((5, 7, channels)).astype(np.float32)
    path = tmp_path / ("x" + (".exr" if fmt.startswith("exr") else ".png"))
    write_image(path, a, fmt=fmt)
    b = read_image(path)
    assert b.shape == (5, 7, channels) and b.dtype == np.float32
    assert np.abs(a - b).max() <= tol + 1e-7


def test_srgb_decode_matches_iec_formula(tmp_path):
    levels = np.arange(256, dtype=np.float32) / 255.0
    img = np.repeat(levels[None, :, None], 3, axis=2)
    path = tmp_path / "ramp.png"
    write_image(path, img, fmt="png8")  # stored values = the levels
    lin = read_image(path, encoding="srgb")
    assert np.abs(lin[0, :, 0] - srgb_to_linear(levels)).max() < 1e-4
    assert np.allclose(read_image(path, encoding="linear")[0, :, 0], levels, atol=1e-6)


def test_srgb_alpha_is_not_decoded(tmp_path):
    img = np.full((2, 2, 4), 0.5, np.float32)
    write_image(tmp_path / "a.png", img, fmt="png16")
    out = read_image(tmp_path / "a.png", encoding="srgb")
    assert abs(out[0, 0, 3] - 0.5) < 1e-4 and abs(out[0, 0, 0] - srgb_to_linear(0.5)) < 1e-4


def test_tiff_and_jpeg_read(tmp_path):
    import OpenImageIO as oiio

    yy, xx = np.mgrid[0:6, 0:6]
    a = np.stack([xx * 40, yy * 40, xx * 20 + yy * 20], axis=-1).astype(np.uint8)  # smooth: JPEG-friendly
    for ext in (".tif", ".jpg"):
        p = tmp_path / f"x{ext}"
        out = oiio.ImageOutput.create(str(p))
        out.open(str(p), oiio.ImageSpec(6, 6, 3, oiio.UINT8))
        out.write_image(a)
        out.close()
        b = read_image(p)
        assert b.shape == (6, 6, 3)
        assert np.abs(b - a / 255.0).mean() < (0.002 if ext == ".tif" else 0.03)


def test_metadata_and_encoding_recorded(tmp_path):
    p = tmp_path / "m.exr"
    write_image(p, np.zeros((2, 2, 3)), fmt="exr-half", metadata={"pass": "x", "weights": [0.1, 0.2]})
    assert read_metadata(p) == {"encoding": "linear", "pass": "x", "weights": [0.1, 0.2]}
    p2 = tmp_path / "c.png"
    write_image(p2, np.full((2, 2, 3), 0.2), fmt="png8", encoding="srgb")
    assert read_info(p2).colorspace.startswith("srgb")
    assert abs(read_image(p2, encoding="srgb")[0, 0, 0] - 0.2) < 0.005


@pytest.mark.parametrize("content, pattern", [
    (b"", "empty"),
    (b"\x89PNG\r\n\x1a\n" + b"\x00" * 30, "cannot"),
    (b"not an image at all", "cannot"),
])
def test_corrupt_inputs_are_clear_errors(tmp_path, content, pattern):
    p = tmp_path / "bad.png"
    p.write_bytes(content)
    with pytest.raises(InputError, match=pattern) as info:
        read_image(p, what="albedo")
    assert "bad.png" in str(info.value)


def test_truncated_file_is_an_error(tmp_path, capfd):
    """One line: libpng's own "libpng error: ..." line no longer reaches stderr beside it."""
    p = tmp_path / "t.png"
    write_image(p, np.random.default_rng(0).random((64, 64, 3)), fmt="png16")
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"t.png: cannot decode albedo: .*end of file"):
        read_image(p, what="albedo")
    p.write_bytes(data[:40])  # a cut header: libpng printed its line twice
    with pytest.raises(InputError, match="t.png"):
        read_info(p)
    assert "libpng" not in capfd.readouterr().err


def test_truncated_jpeg_is_an_error(tmp_path):
    """libjpeg reports a cut JPEG as a warning ("Premature end of JPEG file") and fills the rest
    grey; OpenImageIO's ImageBuf read it as ok, so half an albedo baked flat grey, silently."""
    import OpenImageIO as oiio

    p = tmp_path / "a.jpg"
    noise = np.random.default_rng(0).integers(0, 256, (256, 256, 3), dtype=np.uint8)
    out = oiio.ImageOutput.create(str(p))
    out.open(str(p), oiio.ImageSpec(256, 256, 3, oiio.UINT8))
    out.write_image(noise)
    out.close()
    assert read_image(p, encoding="srgb").shape == (256, 256, 3)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"a.jpg: cannot decode albedo: .*Premature end of JPEG file"):
        read_image(p, encoding="srgb", what="albedo")


def test_an_exr_data_window_is_placed_in_its_display_window(tmp_path):
    """A 256^2 data window at (128, 128) of a 512^2 display window (as compositing tools crop to the
    non-zero pixels) covers the centre of the texture; it was stretched over the whole UV square."""
    import OpenImageIO as oiio

    p = tmp_path / "dw.exr"
    spec = oiio.ImageSpec(256, 256, 3, "float")
    spec.x, spec.y, spec.full_x, spec.full_y, spec.full_width, spec.full_height = 128, 96, 0, 0, 512, 400
    data = np.random.default_rng(1).random((256, 256, 3)).astype(np.float32)
    out = oiio.ImageOutput.create(str(p))
    out.open(str(p), spec)
    out.write_image(data)
    out.close()
    img = read_image(p)
    assert img.shape == (400, 512, 3)
    assert np.array_equal(img[96:352, 128:384], data)
    assert not img[:96].any() and not img[352:].any() and not img[:, :128].any() and not img[:, 384:].any()
    info = read_info(p)
    assert (info.width, info.height) == (512, 400)


def test_srgb_grey_alpha_keeps_its_alpha(tmp_path):
    """Grey + alpha: the grey is decoded, the alpha kept (both were decoded: alpha 64/255 read 0.051)."""
    img = np.stack([np.full((2, 2), 0.5), np.full((2, 2), 64 / 255)], axis=-1).astype(np.float32)
    write_image(tmp_path / "ga.png", img, fmt="png8")
    out = read_image(tmp_path / "ga.png", encoding="srgb")
    assert abs(out[0, 0, 1] - 64 / 255) < 1e-6 and abs(out[0, 0, 0] - srgb_to_linear(0.5)) < 2e-3


def test_wrong_channel_count(tmp_path):
    p = tmp_path / "g.png"
    write_image(p, np.zeros((2, 2, 1)), fmt="png8")
    with pytest.raises(InputError, match="1 channel.*expected 3 or 4"):
        read_image(p, channels=(3, 4), what="normal map")


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_image(tmp_path / "nope.png")


def test_write_refuses_non_finite_and_leaves_nothing(tmp_path):
    a = np.zeros((3, 3, 3), np.float32)
    a[1, 2, 0] = np.nan
    with pytest.raises(OutputError, match=r"x=2, y=1"):
        write_image(tmp_path / "n.exr", a, fmt="exr-float")
    assert list(tmp_path.iterdir()) == []


def test_half_clamps_instead_of_overflowing_to_inf(tmp_path):
    p = tmp_path / "h.exr"
    write_image(p, np.full((1, 1, 1), 1e6), fmt="exr-half")
    assert np.isfinite(read_image(p)).all()


def test_failed_write_keeps_previous_file(tmp_path):
    p = tmp_path / "keep.exr"
    write_image(p, np.ones((2, 2, 1)), fmt="exr-float")
    good = p.read_bytes()
    with pytest.raises(OutputError):
        write_image(p, np.full((2, 2, 1), np.inf), fmt="exr-float")
    assert p.read_bytes() == good
    assert [x.name for x in tmp_path.iterdir()] == ["keep.exr"]


def test_clamped_names_what_each_format_cannot_store():
    from skinbake.io.images import clamped

    img = np.zeros((3, 4, 2), np.float32)
    assert clamped(img, "png8") is None and clamped(img + 1.00001, "png16") is None
    img[2, 1, 1] = 7e4
    assert clamped(img, "exr-float") is None and clamped(img, "png8") is not None
    assert clamped(img, "exr-half") == ("1 texel(s) outside [-65504, 65504], which format exr-half stores clamped "
                                        "(first: pixel (x=1, y=2) channel 1 = 70000)")
    assert clamped(img[..., 0] - 0.5, "png16").startswith("12 texel(s) outside [0, 1]")


def test_zip_fast_is_lossless_and_trades_size(tmp_path):
    # a smooth field with noise: zlib level 1 keeps every value and writes a larger file than the default level
    from skinbake.errors import ParameterError

    rng = np.random.default_rng(5)
    y, x = np.mgrid[0:256, 0:256] / 256.0
    img = (np.stack([x, y, x * y], axis=-1) + 0.02 * rng.random((256, 256, 3))).astype(np.float32)
    sizes = {}
    for comp in ("zip", "zip-fast"):
        p = tmp_path / f"{comp}.exr"
        write_image(p, img, fmt="exr-float", compression=comp)
        assert np.array_equal(read_image(p), img)
        assert read_info(p).attributes.get("compression") == "zip"
        sizes[comp] = p.stat().st_size
    assert sizes["zip-fast"] > sizes["zip"]
    with pytest.raises(ParameterError, match="unknown EXR compression 'lz4'; valid: zip, zip-fast"):
        write_image(tmp_path / "x.exr", img, fmt="exr-half", compression="lz4")
    assert not (tmp_path / "x.exr").exists()
