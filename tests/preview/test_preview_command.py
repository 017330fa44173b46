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


def test_non_png_output_is_refused(bake_dir, tmp_path, capsys):
    assert main(["preview", str(bake_dir), "-o", str(tmp_path / "x.jpg")]) == 1
