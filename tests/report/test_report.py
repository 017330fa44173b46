"""The HTML report: every manifest output appears, every image and link resolves, every section is there."""

import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from skinbake.cli import main
from skinbake.errors import InputError
from skinbake.preview.synthetic import write_synthetic_bake
from skinbake.report import build_report


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.imgs, self.links, self.text = set(), [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag == "a" and "href" in a:
            self.links.append(a["href"])

    def handle_data(self, data):
        self.text.append(data)


def _parse(path: Path) -> _Collector:
    c = _Collector()
    c.feed(path.read_text(encoding="utf-8"))
    c.close()
    return c


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory):
    return write_synthetic_bake(tmp_path_factory.mktemp("report"), texture_size=48, lut_size=24)


@pytest.fixture(scope="module")
def report(bake_dir):
    return build_report(bake_dir, render_preview=True)


def test_every_output_appears_and_every_reference_resolves(bake_dir, report):
    assert report == bake_dir / "report.html"
    page = _parse(report)
    manifest = json.loads((bake_dir / "manifest.json").read_text())
    for out in manifest["outputs"]:
        assert f"out-{out['name']}" in page.ids, out["name"]
    assert page.imgs, "no images"
    for src in page.imgs:
        assert not src.startswith(("http:", "https:", "/")), src  # self-contained
        assert (bake_dir / src).is_file(), src
    for href in page.links:
        if href.startswith("#"):
            assert href[1:] in page.ids, href
        else:
            assert (bake_dir / href).is_file(), href
    images = [o for o in manifest["outputs"] if o["kind"] == "image"]
    assert all(f"report_files/thumb_{o['name']}.png" in page.imgs for o in images)


def test_sections_and_their_content(bake_dir, report):
    page = _parse(report)
    text = " ".join(page.text)
    for section in ("timings", "warnings", "outputs", "luts", "profile", "curvature", "normals", "seams",
                    "accuracy", "shaders", "preview"):
        assert section in page.ids, section
    for figure in ("lut_curvature.png", "lut_penumbra.png", "profile.png", "curvature_hist.png", "timings.png",
                   "preview.png"):
        assert f"report_files/{figure}" in page.imgs, figure
    assert "each as long as it took when it was last baked" in text and "cache hit" not in text
    assert "sharper than the LUT range" in text  # the manifest warning
    assert "seam gap 0 mm" in text
    assert "clamped above" in text
    assert any(s.startswith("report_files/accuracy_") for s in page.imgs)  # the quality-level table, plotted
    assert (bake_dir / "shaders" / "shader_constants.glsl").is_file()
    assert "could not be drawn" not in text and "failed" not in text


def test_missing_output_file_is_reported_not_fatal(bake_dir, tmp_path):
    out = tmp_path / "broken"
    shutil.copytree(bake_dir, out)
    (out / "stretch.exr").unlink()
    path = build_report(out, render_preview=False)
    text = " ".join(_parse(path).text)
    assert "stretch.exr listed in the manifest is missing" in text


def test_report_command_on_an_incomplete_bake_fails_and_keeps_the_shader_constants(bake_dir, tmp_path, capsys):
    """`skinbake report` where an output file is gone: it regenerated shaders/shader_constants.* with that
    asset's SKIN_HAS_* flag at 0 and exited 0, saying nothing on the terminal. Now the report (a
    diagnostic) still marks it MISSING, the shader constants are left as the bake wrote them, each note
    is a warning on stderr, and the command exits 1 naming the file."""
    out = tmp_path / "broken"
    shutil.copytree(bake_dir, out)
    build_report(out, render_preview=False)  # the complete bake's constants
    constants = out / "shaders" / "shader_constants.glsl"
    before = constants.read_text()
    assert "#define SKIN_HAS_DETAIL_NORMALS 1" in before
    manifest = json.loads((out / "manifest.json").read_text())
    gone = next(o["path"] for o in manifest["outputs"] if o["name"] == "detail_normals")
    (out / gone).unlink()
    assert main(["report", str(out), "--no-preview"]) == 1
    err = capsys.readouterr().err
    assert f"skinbake: error: {out / gone}: output listed in" in err and "bake again" in err
    assert f"warning: report: output detail_normals: file {gone} listed in the manifest is missing" in err
    assert constants.read_text() == before
    assert "listed in the manifest is missing" in (out / "report.html").read_text()


def test_no_manifest_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="manifest"):
        build_report(tmp_path)
    (tmp_path / "afile").write_text("x")  # said "bake output folder not found"
    with pytest.raises(InputError, match="afile: a file, not a bake output folder"):
        build_report(tmp_path / "afile")


def test_report_command(bake_dir, tmp_path, capsys):
    out = tmp_path / "cmd"
    shutil.copytree(bake_dir, out)
    assert main(["report", str(out), "--no-preview"]) == 0
    assert (out / "report.html").is_file()
    assert "report.html" in capsys.readouterr().out


def test_packed_blurs_report_their_maps_and_storage(tmp_path):
    out = write_synthetic_bake(tmp_path, texture_size=48, lut_size=24, packed_blurs=True)
    page = _parse(build_report(out, render_preview=False))
    text = " ".join(page.text)
    for k in range(1, 6):
        assert f"out-diffuse_blur_packed_{k}" in page.ids
    assert "map 6 (packed)" in text and "diffuse_blur_6" not in text  # weights per map, not per (absent) file
    assert "SKIN_DIFFUSE_BLURS_PACKED" in text


def test_a_bake_rebuilds_a_report_not_built_from_its_manifest(tmp_path):
    """The report records the hash of the manifest it was built from: a bake that bakes nothing still
    rebuilds a report skipped with --no-report, deleted, or older than a change that only rewrote the
    manifest (an effect dropped); a no-op bake rewrites none of it."""
    from skinbake.report import build_report_if_stale
    from skinbake.pipeline.runner import bake
    from skinbake.report import report_is_current
    from tests.pipeline.fake_passes import make_character, registry

    root = make_character(tmp_path / "c", scene="effects = ['texture_space_diffusion', 'translucency']\n")
    out = tmp_path / "out"
    rebuilt = []

    def run():
        bake(root, out, registry=registry(), echo=lambda s: None,
             after=lambda res: rebuilt.append(build_report_if_stale(res.out_dir)))

    bake(root, out, registry=registry(), echo=lambda s: None)  # (--no-report)
    assert not report_is_current(out)
    run()
    assert rebuilt == [True] and report_is_current(out)
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    run()
    assert rebuilt[-1] is False
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == before
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace(", 'translucency'", ""))  # no pass bakes; the manifest changes
    run()
    assert rebuilt[-1] is True and "boom_a" not in (out / "report.html").read_text()
    (out / "report.html").unlink()
    run()
    assert rebuilt[-1] is True and report_is_current(out)
    (out / "manifest.json").write_text((out / "manifest.json").read_text() + " ")
    assert not report_is_current(out)


def test_a_failed_report_section_is_a_warning_of_the_bake(tmp_path, capsys):
    """A broken specular map (only the report's preview reads it) failed the preview inside
    report.html while the bake said nothing; the bake command now prints the report's notes."""
    import shutil

    from skinbake.cli import main

    corpus = Path(__file__).resolve().parents[1] / "validate" / "corpus" / "tex_empty"
    char = tmp_path / "c"
    shutil.copytree(corpus, char)
    text = (char / "skinbake.toml").read_text()
    (char / "skinbake.toml").write_text(text + '\n[output]\nresolution = 32\n' if "[output]" not in text else text)
    assert main(["bake", str(char), "-o", str(tmp_path / "out"), "-q"]) == 0
    err = capsys.readouterr().err
    assert "skinbake: warning: report: preview render failed" in err and "specular.png" in err


def test_a_broken_or_escaping_manifest_or_a_replaced_output_is_refused_naming_it(bake_dir, tmp_path):
    """The report and preview read a folder through BakeFolder: a manifest with "outputs": {"a": 1}
    gave the report 8 AttributeError notes (exit 0) and the preview exit 3; a path "../../etc/passwd"
    was opened; a file copied over another output, or damaged, was shown as the bake's own. Each is
    refused now, naming the manifest key or the file (validate: SB-OUT-002, SB-OUT-005)."""
    import json
    import shutil

    from skinbake.errors import InputError
    from skinbake.report.bake_folder import BakeFolder

    def copy(name):
        d = tmp_path / name
        shutil.copytree(bake_dir, d)
        return d, json.loads((d / "manifest.json").read_text())

    d, m = copy("structure")
    m["outputs"] = {"a": 1}
    (d / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(InputError, match=r"manifest.json: key 'outputs': "):
        BakeFolder.open(d)
    d, m = copy("escape")
    m["outputs"][0]["path"] = "../../../../etc/passwd"
    (d / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(InputError, match=r"key 'outputs\[0\].path': '\.\./\.\./\.\./\.\./etc/passwd' is not a file"):
        BakeFolder.open(d)
    d, m = copy("replaced")
    shutil.copy(d / "lut_penumbra.exr", d / "lut_curvature.exr")
    folder = BakeFolder.open(d)
    with pytest.raises(InputError, match="lut_curvature.exr: output 'lut_curvature' does not match its manifest hash"):
        folder.load("lut_curvature")
    assert folder.load("lut_penumbra").ndim == 3  # the others still load
    (d / "profile.json").write_text("{not json")
    m = json.loads((d / "manifest.json").read_text())
    from skinbake.io.atomic import file_hash

    for o in m["outputs"]:
        if o["name"] == "profile":
            o["hash"] = file_hash(d / "profile.json")
    (d / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(InputError, match="profile.json: output 'profile' cannot be read as json"):
        BakeFolder.open(d).load("profile")


def test_skipped_effects_are_listed_and_a_null_reads_as_a_dash(bake_dir, tmp_path):
    """The manifest records the effects a bake skipped and why; the report never showed them (a
    missing detail map only read 'No normal_comparison output'). JSON nulls (the comparison's
    exact_for of methods exact for no truth) were printed as the word None."""
    import json
    import shutil

    d = tmp_path / "b"
    shutil.copytree(bake_dir, d)
    m = json.loads((d / "manifest.json").read_text())
    m["skipped"] = [{"effect": "detail_normals", "reason": "needs textures.detail_normal (not declared)"}]
    m["passes"]["lut_curvature"]["version"] = None
    (d / "manifest.json").write_text(json.dumps(m))
    text = " ".join(_parse(build_report(d, render_preview=False)).text)
    assert "1 effect(s) skipped" in text and "needs textures.detail_normal (not declared)" in text
    assert "None" not in text and "—" in text


def test_a_curvature_lut_map_made_for_another_lut_range_is_flagged(bake_dir, tmp_path):
    """After `--only lut_curvature` with a new [lut] range, curvature_lut_map kept the old range:
    its rows point at the wrong curvatures, and the report said nothing (validate: SB-OUT-006)."""
    import json
    import shutil

    same = tmp_path / "same"
    shutil.copytree(bake_dir, same)
    assert "curvature_lut_map was made for" not in " ".join(_parse(build_report(same, render_preview=False)).text)
    d = tmp_path / "b"
    shutil.copytree(bake_dir, d)
    m = json.loads((d / "manifest.json").read_text())
    cmap = next(o for o in m["outputs"] if o["name"] == "curvature_lut_map")
    lut = next(o for o in m["outputs"] if o["name"] == "lut_curvature")
    cmap["data"]["curvature_range_per_mm"] = [0.5 * x for x in lut["data"]["curvature_range_per_mm"]]
    (d / "manifest.json").write_text(json.dumps(m))
    text = " ".join(_parse(build_report(d, render_preview=False)).text)
    assert "curvature_lut_map was made for the LUT range" in text


def test_the_penumbra_figure_names_its_axes_in_words_and_units(bake_dir, tmp_path, monkeypatch):
    """Its axis labels were the manifest's key names ("inverse width range per mm")."""
    from skinbake.report import figures

    seen = {}
    real = figures.lut_figure

    def spy(path, lut, **kw):
        seen[Path(path).name] = (kw["x_label"], kw["y_label"])
        return real(path, lut, **kw)

    monkeypatch.setattr(figures, "lut_figure", spy)
    d = tmp_path / "b"
    shutil.copytree(bake_dir, d)
    build_report(d)
    assert seen["lut_penumbra.png"] == ("unscattered shadow value u", "1 / penumbra width (1/mm)")
    assert seen["lut_curvature.png"] == ("N.L", "curvature (1/mm)")


def test_a_lut_figure_with_a_zero_width_range_draws_without_a_warning(tmp_path):
    import warnings

    import numpy as np

    from skinbake.report import figures

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's "identical low and high ylims" was printed
        figures.lut_figure(tmp_path / "f.png", np.full((1, 4, 3), 0.5, np.float32), x_label="x", y_label="y",
                           x_range=(-1.0, 1.0), y_range=(0.2, 0.2), title="t")
    assert (tmp_path / "f.png").stat().st_size > 1000


def _display_float64(arr, colour):
    """The report's thumbnail as first written (float64, whole-image normalisation, then a box filter
    over both axes at once), kept here as the reference for the float32 version."""
    import numpy as np

    a = np.asarray(arr, dtype=np.float64)
    a = np.where(np.isfinite(a), a, 0.0)[..., :3]
    lo, hi = float(a.min()), float(a.max())
    if lo >= -1e-6 and hi <= 1.0 + 1e-6:
        a = np.clip(a, 0, 1)
    else:
        plo, phi = (float(x) for x in np.percentile(a, [0.5, 99.5]))
        if not phi > plo:
            plo, phi = lo, (hi if hi > lo else lo + 1.0)
        a = np.clip((a - plo) / (phi - plo), 0, 1)
    h, w = a.shape[:2]
    step = max(1, int(np.ceil(max(h, w) / 192)))
    hh, ww = (h // step) * step, (w // step) * step
    a = a[:hh, :ww].reshape(hh // step, step, ww // step, step, -1).mean(axis=(1, 3))
    if a.shape[2] == 1:
        a = np.repeat(a, 3, axis=2)
    elif a.shape[2] == 2:
        a = np.concatenate([a, np.zeros(a.shape[:2] + (1,))], axis=2)
    return a


@pytest.mark.parametrize("shape, scale, offset", [((500, 700, 3), 1.0, 0.0), ((401, 399, 1), 30.0, -2.0),
                                                  ((64, 96, 2), 5.0, 0.0), ((1000, 300, 4), 1.0, 0.0),
                                                  ((150, 150, 3), 1.0, 0.0)])
def test_output_thumbnails_match_the_float64_box_filter(shape, scale, offset):
    import numpy as np

    from skinbake.report.build import THUMB_PX, _display_thumbnail

    rng = np.random.default_rng(sum(shape))
    arr = (rng.random(shape) * scale + offset).astype(np.float32)
    arr[3, 5, 0] = np.nan  # shown as 0, not spreading NaN over its block
    arr[7, 2, -1] = np.inf
    thumb, how = _display_thumbnail(arr, colour=False)
    ref = _display_float64(arr, False)
    assert thumb.dtype == np.float32 and thumb.shape == ref.shape and thumb.shape[2] == 3
    assert max(thumb.shape[:2]) <= THUMB_PX
    assert np.isfinite(thumb).all() and thumb.min() >= 0.0 and thumb.max() <= 1.0
    assert np.abs(thumb - ref).max() < 1e-5
    assert ("normalised" in how) == (scale != 1.0)


def test_kept_loads_are_shared_read_only_and_follow_the_file(bake_dir, tmp_path):
    import numpy as np

    from skinbake.report.bake_folder import BakeFolder

    work = tmp_path / "bake"
    shutil.copytree(bake_dir, work)
    folder = BakeFolder.open(work)
    folder.keep_loaded(["lut_curvature"])
    a = folder.load("lut_curvature")
    assert folder.load("lut_curvature") is a and not a.flags.writeable
    with pytest.raises(ValueError):
        a[0, 0, 0] = 1.0  # (shared by the report's readers: nobody may change it)
    other = folder.load("diffuse_blur_1")  # not kept: a new array each time
    assert folder.load("diffuse_blur_1") is not other and other.flags.writeable
    path = folder.path("lut_curvature")  # the file changes (another stamp): read again, and checked again
    path.write_bytes(path.read_bytes() + b"\0")
    with pytest.raises(InputError, match="does not match its manifest hash"):
        folder.load("lut_curvature")
    assert np.isfinite(a).all()


@pytest.mark.parametrize("shape", [(1, 16384, 1), (16384, 3, 3), (2, 5000, 2)])
def test_thumbnails_of_extreme_aspect_ratios_keep_their_short_side(shape):
    """A side shorter than the box step kept no texel: a 16384 x 1 output's thumbnail had shape
    (0, 190, 3) and the report called the output unreadable."""
    import numpy as np

    from skinbake.report.build import THUMB_PX, _display_thumbnail

    arr = np.random.default_rng(0).random(shape).astype(np.float32)
    thumb, _ = _display_thumbnail(arr, colour=False)
    short = min(shape[:2])
    assert min(thumb.shape[:2]) == short and 0 < max(thumb.shape[:2]) <= THUMB_PX
    assert np.isfinite(thumb).all()
