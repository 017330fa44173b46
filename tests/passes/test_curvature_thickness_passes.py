"""The curvature and thickness passes end to end through the runner.

A sphere of radius 20 mm (UV seam along a meridian, per-corner UVs) has
curvature 1/20 /mm everywhere and thickness R = 20 mm (see
skinbake.geometry.thickness), so every covered texel of every map is known.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from skinbake.errors import ConfigError
from skinbake.geometry.curvature.surfaces import latlong_sphere
from skinbake.io.images import read_image
from skinbake.passes import default_registry
from skinbake.pipeline.runner import bake

RADIUS_MM = 20.0
HEAD = Path(__file__).resolve().parents[3] / "shared" / "assets" / "lee_perry_smith"


def write_sphere_obj(path: Path, n_lat: int = 24, n_lon: int = 48, units_per_mm: float = 1.0) -> None:
    """Lat-long sphere with a UV seam: each face corner gets its own vt (u = lon / 2 pi, v = lat / pi + 1/2)."""
    pos, faces = latlong_sphere(RADIUS_MM, n_lat, n_lon, seam=True)
    n_ring = n_lat * (n_lon + 1)
    lat = np.arcsin(np.clip(pos[:, 2] / RADIUS_MM, -1, 1))
    col = np.arange(len(pos)) % (n_lon + 1)
    u = np.where(np.arange(len(pos)) < n_ring, col / n_lon, 0.0)
    v = lat / np.pi + 0.5
    corner_u = u[faces]
    pole = faces >= n_ring
    # a pole corner takes the mean u of the face's other two corners
    other = (corner_u.sum(axis=1, keepdims=True) - corner_u) / 2.0
    corner_u = np.where(pole, other, corner_u)
    corner_v = v[faces]
    vt = np.stack([corner_u, corner_v], -1).reshape(-1, 2)
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in pos * units_per_mm]
    lines += [f"vt {a:.17g} {b:.17g}" for a, b in vt]
    lines += [f"f {a + 1}/{3 * i + 1} {b + 1}/{3 * i + 2} {c + 1}/{3 * i + 3}" for i, (a, b, c) in enumerate(faces)]
    path.write_text("\n".join(lines) + "\n")


def make_character(root: Path, extra: str = "", mm_per_unit: float = 1.0) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    write_sphere_obj(root / "sphere.obj", units_per_mm=1.0 / mm_per_unit)
    (root / "skinbake.toml").write_text(
        f'name = "sphere"\n[mesh]\npath = "sphere.obj"\nmm_per_unit = {mm_per_unit}\n'
        '[output]\nresolution = 64\npadding_px = 4\n'
        '[scene]\neffects = ["preintegrated_skin", "translucency"]\n' + extra)
    return root


def _manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def _output(manifest: dict, name: str) -> dict:
    return next(o for o in manifest["outputs"] if o["name"] == name)


def _covered(out: Path) -> np.ndarray:
    from skinbake.io.meshes import load_mesh
    from skinbake.texture.raster import rasterize_uv

    mesh = load_mesh(out.parent / "char" / "sphere.obj", 1.0)
    return rasterize_uv(mesh.corner_uv, 64, 64).mask


@pytest.fixture(scope="module")
def baked(tmp_path_factory) -> Path:
    root = make_character(tmp_path_factory.mktemp("sphere") / "char",
                          '[lut]\ncurvature_range_per_mm = [0.0, 0.1]\n[thickness]\nquality = "draft"\n')
    out = root.parent / "out"
    bake(root, out, only=["curvature_map", "thickness"], echo=lambda line: None)
    return out


def test_curvature_outputs_per_contract(baked):
    m = _manifest(baked)
    k_vertex = np.load(baked / _output(m, "curvature_vertex")["path"])
    assert k_vertex.dtype == np.float32 and k_vertex.ndim == 1
    np.testing.assert_allclose(k_vertex, 1 / RADIUS_MM, rtol=0.01)
    cmap = read_image(baked / _output(m, "curvature_map")["path"], encoding="linear", channels=(1,))[..., 0]
    mask = _covered(baked)
    np.testing.assert_allclose(cmap[mask], 1 / RADIUS_MM, rtol=0.01)
    assert _output(m, "curvature_map")["format"] == "exr-float"
    assert _output(m, "curvature_map")["units"] == "1/mm"


def test_curvature_lut_map_uses_the_lut_range_and_records_it(baked):
    m = _manifest(baked)
    entry = _output(m, "curvature_lut_map")
    data = entry["data"]
    assert data["curvature_range_per_mm"] == [0.0, 0.1]
    assert data["range_source"] == "[lut] curvature_range_per_mm"
    assert "clamp" in data["mapping"]
    v = read_image(baked / entry["path"], encoding="linear", channels=(1,))[..., 0]
    mask = _covered(baked)
    # (0.05 - 0) / (0.1 - 0) = 0.5, stored as half float
    np.testing.assert_allclose(v[mask], 0.5, atol=0.01)


def test_padding_extends_charts_without_new_values(baked):
    m = _manifest(baked)
    cmap = read_image(baked / _output(m, "curvature_map")["path"], encoding="linear", channels=(1,))[..., 0]
    mask = _covered(baked)
    from scipy import ndimage

    ring = ndimage.binary_dilation(mask, iterations=3) & ~mask
    assert ring.any()
    np.testing.assert_allclose(cmap[ring], 1 / RADIUS_MM, rtol=0.01)
    assert np.isfinite(cmap).all()


def test_thickness_outputs_and_polarity(baked):
    m = _manifest(baked)
    t_entry, n_entry = _output(m, "thickness_mm"), _output(m, "thickness_map")
    t = read_image(baked / t_entry["path"], encoding="linear", channels=(1,))[..., 0]
    n = read_image(baked / n_entry["path"], encoding="linear", channels=(1,))[..., 0]
    mask = _covered(baked)
    np.testing.assert_allclose(t[mask], RADIUS_MM, rtol=0.02)  # sphere of radius R reads R
    assert n_entry["data"]["polarity"] == "bright_thin"
    assert n_entry["data"]["polarity_text"] == "bright = thin"
    np.testing.assert_allclose(n[mask], 1 - RADIUS_MM / 50.0, atol=0.01)
    assert t_entry["data"]["rays_per_sample"] == 16
    assert t_entry["format"] == "exr-float" and t_entry["units"] == "mm"


def test_bright_thick_polarity_and_vertex_sampling(tmp_path):
    root = make_character(tmp_path / "char", '[thickness]\npolarity = "bright_thick"\nsampling = "vertex"\n'
                                              'rays = 32\nmax_distance_mm = 40\n')
    out = tmp_path / "out"
    bake(root, out, only=["thickness"], echo=lambda line: None)
    entry = _output(_manifest(out), "thickness_map")
    assert entry["data"]["polarity_text"] == "bright = thick"
    n = read_image(out / entry["path"], encoding="linear", channels=(1,))[..., 0]
    mask = _covered(out)
    np.testing.assert_allclose(n[mask], RADIUS_MM / 40.0, atol=0.01)


def test_signed_estimator_and_smoothing_through_the_config(tmp_path):
    root = make_character(tmp_path / "char", '[curvature]\nestimator = "rusinkiewicz2004"\nsmoothing_mm = 2.0\n',
                          mm_per_unit=25.0)
    out = tmp_path / "out"
    bake(root, out, only=["curvature_map"], echo=lambda line: None)
    m = _manifest(out)
    k = np.load(out / _output(m, "curvature_vertex")["path"])
    np.testing.assert_allclose(k, 1 / RADIUS_MM, rtol=0.01)  # mm_per_unit applied
    assert _output(m, "curvature_map")["data"]["signed"] is True


def test_unknown_estimator_is_a_config_error(tmp_path):
    root = make_character(tmp_path / "char", '[curvature]\nestimator = "gauss"\n')
    with pytest.raises(ConfigError, match="faceworks"):
        bake(root, tmp_path / "out", only=["curvature"], echo=lambda line: None)


def test_wrong_scale_warns(tmp_path):
    # the sphere declared in metres per unit although stored in mm: radius 20 m
    root = make_character(tmp_path / "char", mm_per_unit=1.0)
    text = (root / "skinbake.toml").read_text().replace("mm_per_unit = 1.0", "mm_per_unit = 1000.0")
    (root / "skinbake.toml").write_text(text)
    lines: list[str] = []
    bake(root, tmp_path / "out", only=["curvature"], echo=lines.append)
    assert any("mm_per_unit" in line for line in lines), lines


def test_passes_are_registered_for_their_effects():
    reg = default_registry()
    assert "preintegrated_skin" in reg["curvature_map"].effects
    assert "curvature" in reg["curvature_map"].needs and "curvature" in reg["mesh_fix"].needs
    assert "translucency" in reg["thickness"].effects


def test_real_head_curvature_pass(tmp_path):
    if not (HEAD / "LeePerrySmith.glb").is_file():
        pytest.skip(f"real head asset absent: {HEAD}")
    import shutil

    root = tmp_path / "head"  # a temporary copy, outside the repository
    root.mkdir()
    shutil.copyfile(HEAD / "LeePerrySmith.glb", root / "head.glb")
    (root / "skinbake.toml").write_text(
        'name = "lps"\n[mesh]\npath = "head.glb"\nmm_per_unit = 50.35\n[output]\nresolution = 128\n'
        '[scene]\neffects = ["preintegrated_skin"]\n')
    out = tmp_path / "out"
    bake(root, out, only=["curvature_map"], echo=lambda line: None)
    m = _manifest(out)
    data = _output(m, "curvature_vertex")["data"]
    assert 10.0 <= data["median_radius_mm"] <= 20.0
    k = np.load(out / _output(m, "curvature_vertex")["path"])
    assert len(k) == 9279 and np.isfinite(k).all()
    lut = read_image(out / _output(m, "curvature_lut_map")["path"], encoding="linear", channels=(1,))
    assert np.isfinite(lut).all() and lut.min() >= 0 and lut.max() <= 1


def test_thickness_warns_when_most_texels_find_no_back_surface(tmp_path):
    """An open mesh (one sheet, no back) reads "thick" everywhere: every ray of a plane misses, and
    the pass says so (it was silent at fraction_saturated 1.0)."""
    char = make_character(tmp_path / "c", extra='[thickness]\nquality = "draft"\n')
    (char / "sphere.obj").write_text("v 0 0 0\nv 50 0 0\nv 50 50 0\nv 0 50 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                     "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
    res = bake(char, tmp_path / "out", echo=lambda s: None, only=["thickness"])
    msgs = [w["message"] for w in res.manifest["warnings"] if w["pass"] == "thickness"]
    assert len(msgs) == 1 and msgs[0].startswith("100 % of the texels found no surface behind them within "
                                                 "max_distance_mm = "), msgs
    sphere = bake(make_character(tmp_path / "s", extra='[thickness]\nquality = "draft"\n'), tmp_path / "out_s",
                  echo=lambda s: None, only=["thickness"])
    assert not [w for w in sphere.manifest["warnings"] if w["pass"] == "thickness"]


def test_thickness_from_a_texel_subgrid_reads_the_sphere_radius_everywhere(tmp_path):
    """texel_step = 4: rays from every 4th texel along U and V, the rest interpolated within their
    chart; the sphere still reads R at every covered texel (seam and poles included), and the
    manifest says how many texels had rays."""
    root = make_character(tmp_path / "char", '[thickness]\nquality = "draft"\ntexel_step = 4\n')
    out = tmp_path / "out"
    bake(root, out, only=["thickness"], echo=lambda line: None)
    entry = _output(_manifest(out), "thickness_mm")
    t = read_image(out / entry["path"], encoding="linear", channels=(1,))[..., 0]
    mask = _covered(out)
    np.testing.assert_allclose(t[mask], RADIUS_MM, rtol=0.02)
    data = entry["data"]
    assert data["texel_step"] == 4 and data["sampling"] == "texel"
    assert data["refined_beyond_mm"] is None and data["texels_refined"] == 0  # an explicit step is kept as set
    # one texel in 16, plus slivers and the finer grids of the chart edges' texels (11 % of them at 64^2)
    assert 0.05 * mask.sum() < data["texels_at_chart_edges"] < 0.2 * mask.sum()
    assert mask.sum() / 20 < data["samples"] < mask.sum() / 6
    assert data["texels_interpolated"] == mask.sum() - data["samples"]


def test_auto_texel_step_follows_the_sample_spacing_on_the_surface(tmp_path):
    """The sphere at 64^2 has a median texel of 1.18 mm (texel_spacing_mm): the default 1 mm spacing
    keeps every texel (step 1), 10 mm allows step 8 (9.5 mm), not 16."""
    from skinbake.io.meshes import load_mesh
    from skinbake.passes.thickness import texel_spacing_mm
    from skinbake.texture.raster import rasterize_uv

    root = make_character(tmp_path / "char", '[thickness]\nquality = "draft"\nsample_spacing_mm = 10.0\n')
    mesh = load_mesh(root / "sphere.obj", 1.0)
    assert texel_spacing_mm(mesh, rasterize_uv(mesh.corner_uv, 64, 64)) == pytest.approx(1.182, abs=1e-3)
    out = tmp_path / "out"
    bake(root, out, only=["thickness"], echo=lambda line: None)
    data = _output(_manifest(out), "thickness_mm")["data"]
    # the widest axis at the equator is 1.96 mm per texel: 8 of them, 15.7 mm, within 4 times the spacing
    assert data["texel_step"] == 8 and data["refined_beyond_mm"] == 40.0 and data["texels_refined"] == 0
    bake(make_character(tmp_path / "c1", '[thickness]\nquality = "draft"\n'), tmp_path / "o1", only=["thickness"],
         echo=lambda line: None)
    assert _output(_manifest(tmp_path / "o1"), "thickness_mm")["data"]["texel_step"] == 1


def test_texel_spacing_of_a_flat_square_is_its_side_over_the_texels():
    """A 100 x 100 mm square mapped onto the whole UV square at 64 x 32 texels: 100 / 64 mm along U,
    100 / 32 along V, so sqrt(100 / 64 * 100 / 32) mm per texel (the geometric mean)."""
    from skinbake.geometry.skinmesh import SkinMesh
    from skinbake.passes.thickness import texel_spacing_mm
    from skinbake.texture.raster import rasterize_uv

    pos = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 0]], float)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    mesh = SkinMesh(positions_mm=pos, faces=np.array([[0, 1, 2], [0, 2, 3]]), uv=uv)
    spacing = texel_spacing_mm(mesh, rasterize_uv(mesh.corner_uv, 64, 32))
    assert spacing == pytest.approx(np.sqrt(100 / 64 * 100 / 32), rel=1e-9)


@pytest.mark.parametrize("value, message", [
    ("0", "expected an integer 1..64 or 'auto', got 0"),
    ("65", "expected an integer 1..64 or 'auto', got 65"),
    ('"fast"', "expected an integer or 'auto', got 'fast'"),
])
def test_a_bad_texel_step_is_a_config_error_naming_the_key(tmp_path, value, message):
    root = make_character(tmp_path / "char", f"[thickness]\ntexel_step = {value}\n")
    with pytest.raises(ConfigError, match=f"key 'thickness.texel_step': {message}"):
        bake(root, tmp_path / "out", only=["thickness"], echo=lambda line: None)
    assert not (tmp_path / "out" / "manifest.json").exists()


def _two_chart_obj(path: Path) -> None:
    """Two flat charts in one texture: A, 20 x 15 mm on UV [0, 1] x [0, 0.75] (0.3125 mm per texel at
    64^2), and B, 80 x 40 mm on UV [0, 0.5] x [0.75, 1] (2.5 mm per texel: 8x stretched)."""
    path.write_text(
        "v 0 0 0\nv 20 0 0\nv 20 15 0\nv 0 15 0\n"
        "v 30 0 0\nv 110 0 0\nv 110 40 0\nv 30 40 0\n"
        "vt 0 0\nvt 1 0\nvt 1 0.75\nvt 0 0.75\n"
        "vt 0 0.75\nvt 0.5 0.75\nvt 0.5 1\nvt 0 1\n"
        "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 5/5 6/6 7/7\nf 5/5 7/7 8/8\n")


def test_chart_edges_take_finer_lattices_instead_of_extrapolating(tmp_path, monkeypatch):
    """The two-chart mesh at step 4 with the known field f = 10 + 3 sin((x - 20 mm) / 4 mm) +
    3 sin(y / 4 mm) as the ray result (steepest at chart A's far edges).
    Chart A (texel rows 16..63, columns 0..63, 0.3125 mm per texel) has lattice lines up to row and
    column 60: its 327 texels beyond them (rows 61..63; columns 61..63 of rows 16..60) lack corners.
    Extrapolated from the corners they have, they were off by up to 0.73 mm; now every texel of A is
    within the bilinear bound h^2 (max|f_xx| + max|f_yy|) / 8 of its 1.25 mm lattice (0.073 mm). The rays this costs,
    counted by hand: on the step-2 lattice, rows 60 and 62 (64 texels) and columns 60 and 62 of the
    even rows 16..60 (46), less the 2 shared and the 27 on the step-4 lattice: 81; then their own rays
    for the 111 still short (row 63, column 63 of rows 16..62). Chart B (rows 0..15, columns 0..31):
    44 - 11 and 47 the same way."""
    import skinbake.geometry.thickness as gt
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.geometry.thickness import raster_surface_points
    from skinbake.io.meshes import load_mesh
    from skinbake.passes.thickness import texel_charts, texel_thickness
    from skinbake.texture.raster import rasterize_uv
    from skinbake.texture.subgrid import fill_from_grid, grid_mask

    def field(points):
        return 10.0 + 3.0 * np.sin((points[:, 0] - 20.0) / 4.0) + 3.0 * np.sin(points[:, 1] / 4.0)

    monkeypatch.setattr(gt, "local_thickness_mm", lambda pos, faces, points, normals, **kw: field(points))
    _two_chart_obj(tmp_path / "two.obj")
    mesh = load_mesh(tmp_path / "two.obj", 1.0)
    welded = mesh.weld(1e-3)
    raster = rasterize_uv(mesh.corner_uv, 64, 64)
    normals = vertex_normals(welded.positions_mm, welded.faces)
    made = texel_thickness(welded, None, normals, raster, 4, rays=1, max_distance_mm=50.0, seed=0, mesh=mesh)
    mask = raster.mask
    a = mask & (raster.face < 2)
    points, _ = raster_surface_points(raster.face, raster.bary, welded.positions_mm[welded.faces],
                                      normals[welded.faces])
    truth = np.zeros(mask.shape)
    truth[mask] = field(points)
    y, x = np.mgrid[0:64, 0:64]
    assert np.array_equal(made.edge & a, a & ((y > 60) | (x > 60)))
    assert int(made.edge.sum()) == 327 + 135
    bound = 1.25 ** 2 * (3.0 / 16 + 3.0 / 16) / 8
    assert np.abs(made.values - truth)[a].max() <= bound + 1e-9
    labels = texel_charts(mesh, welded, raster)
    lattice_only, _, _ = fill_from_grid(np.where(grid_mask(labels, 4), truth, np.nan), labels, 4)
    assert np.abs(lattice_only - truth)[made.edge & a].max() > 5 * bound  # (what extrapolating cost: 0.73 mm)
    lattice_texels = int(grid_mask(labels, 4).sum())
    assert lattice_texels == 16 * 12 + 8 * 4
    assert made.samples == lattice_texels + (81 + 111) + (44 - 11 + 47)
    assert made.interpolated == mask.sum() - made.samples and made.refined == 0


def test_auto_texel_sampling_refines_a_stretched_chart(tmp_path, monkeypatch):
    """The auto step follows the median texel (chart A: step 4 at 1.3 mm); chart B's step-4 samples
    would lie 10 mm apart, over REFINE_SLACK (4) times the spacing, so B takes the step-2 lattice
    (5 mm). With a known thickness field f(x) = 10 + 3 sin(x / 4 mm) as the ray result, bilinear
    interpolation's error is at most h^2 max|f''| / 8 (h the sample spacing): 0.59 mm at 5 mm."""
    import skinbake.geometry.thickness as gt
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.io.meshes import load_mesh
    from skinbake.passes.thickness import REFINE_SLACK, texel_spacing_mm, texel_thickness
    from skinbake.texture.raster import rasterize_uv
    from skinbake.texture.subgrid import auto_step

    def field(points):
        return 10.0 + 3.0 * np.sin(points[:, 0] / 4.0)

    monkeypatch.setattr(gt, "local_thickness_mm", lambda pos, faces, points, normals, **kw: field(points))
    _two_chart_obj(tmp_path / "two.obj")
    mesh = load_mesh(tmp_path / "two.obj", 1.0)
    welded = mesh.weld(1e-3)
    raster = rasterize_uv(mesh.corner_uv, 64, 64)
    step = auto_step(texel_spacing_mm(mesh, raster), 1.3)
    assert step == 4
    normals = vertex_normals(welded.positions_mm, welded.faces)
    args = dict(rays=1, max_distance_mm=50.0, seed=0, mesh=mesh)
    plain, n_plain, _, r_plain, _ = texel_thickness(welded, None, normals, raster, step, **args)
    fine, n_fine, interp, r_fine, _ = texel_thickness(welded, None, normals, raster, step,
                                                      refine_mm=REFINE_SLACK * 1.3, **args)
    mask = raster.mask
    b = mask & (raster.face >= 2)
    a = mask & ~b
    from skinbake.geometry.thickness import raster_surface_points

    points, _ = raster_surface_points(raster.face, raster.bary, welded.positions_mm[welded.faces],
                                      normals[welded.faces])
    truth = np.zeros(mask.shape)
    truth[mask] = field(points)
    err_plain, err_fine = np.abs(plain - truth), np.abs(fine - truth)
    # between lattice lines (beyond B's last step-4 row and column its texels take finer lattices in both)
    ys, xs = np.nonzero(b & (np.arange(64)[:, None] % 4 == 0) & (np.arange(64)[None, :] % 4 == 0))
    inner = b & (np.arange(64)[:, None] <= ys.max()) & (np.arange(64)[None, :] <= xs.max())
    assert inner.sum() > 0.6 * b.sum()
    assert err_fine[inner].max() <= 5.0 ** 2 * (3.0 / 16) / 8 + 1e-9 < 1.0 < err_plain[inner].max()
    assert err_fine[b].mean() < 0.5 * err_plain[b].mean()
    assert (fine[a] == plain[a]).all()  # chart A keeps its step-4 samples and values
    assert r_plain == 0 and r_fine == b.sum()
    # B's step-2 lattice (16 x 8) less its step-4 texels (8 x 4), less the 44 - 11 of them that the
    # plain bake's completion of B's edge texels takes too (test_chart_edges_take_finer_lattices...)
    assert n_fine - n_plain == 16 * 8 - 8 * 4 - (44 - 11)
    assert interp == mask.sum() - n_fine


def test_chart_parts_narrower_than_the_step_keep_their_own_rays(monkeypatch):
    """A closed 10 mm cube whose 12 triangles are each a UV sliver one to two texels wide and 32
    rows tall (64^2 map): at step 4 and 8 no texel of a sliver has its lattice corners in it, so
    every texel takes rays of its own (at step 2, 12 of the 120 do). With the known field f = 5 + x / 10 mm as the ray result,
    every texel reads f at its own surface point. (Until Dec 25 2026 those rays were cast and then
    dropped: every texel of a sliver read max_distance_mm at steps above 1.)"""
    import skinbake.geometry.thickness as gt
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.geometry.skinmesh import SkinMesh
    from skinbake.geometry.thickness import raster_surface_points
    from skinbake.passes.thickness import texel_thickness
    from skinbake.texture.raster import rasterize_uv

    def field(points):
        return 5.0 + points[:, 0] / 10.0

    monkeypatch.setattr(gt, "local_thickness_mm", lambda pos, faces, points, normals, **kw: field(points))
    corners = np.array([[x, y, z] for z in (0, 10) for y in (0, 10) for x in (0, 10)], float)
    faces = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                      [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    k = np.arange(12)[:, None]
    uv = np.stack([np.c_[4 * k + 1.4, 0 * k + 8], np.c_[4 * k + 2.6, 0 * k + 8], np.c_[4 * k + 2, 0 * k + 40]], 1)
    mesh = SkinMesh(corners[faces].reshape(-1, 3), np.arange(36).reshape(12, 3), (uv / 64).reshape(-1, 2))
    welded = mesh.weld(1e-3)
    normals = vertex_normals(welded.positions_mm, welded.faces)
    raster = rasterize_uv(mesh.corner_uv, 64, 64)
    mask = raster.mask
    assert mask.sum() > 100 and (mask.sum(axis=1) <= 12 * 2).all()  # (at most 2 texels per sliver and row)
    points, _ = raster_surface_points(raster.face, raster.bary, welded.positions_mm[welded.faces],
                                      normals[welded.faces])
    truth = field(points)
    for step in (2, 4, 8):
        made = texel_thickness(welded, None, normals, raster, step, rays=1, max_distance_mm=50.0, seed=0, mesh=mesh)
        assert np.abs(made.values[mask] - truth).max() < 1e-9, step
        if step > 2:  # (at step 2, 12 texels lie between two lattice texels of their sliver's column)
            assert made.samples == mask.sum() and made.interpolated == 0, step
