"""Generate tests/validate/corpus/: one small character folder per defect.

    python tests/validate/make_corpus.py

Every folder starts from the same clean character (a head-sized UV sphere in
cm, two UV charts, 32 x 32 textures) and breaks one thing. Its ``EXPECT``
file names the finding code that defect must produce (the folder ``clean``
expects no errors and no warnings). Deterministic: rerunning rewrites the
same bytes.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CORPUS = HERE / "corpus"
sys.path.insert(0, str(HERE.parents[1]))

from skinbake.io.images import write_image  # noqa: E402

SIZE = 32  # texels a side
N_LON, N_LAT = 12, 8
SEMI_AXES_CM = (7.5, 11.5, 9.5)

BASE_TOML = """\
name = "{name}"

[mesh]
path = "mesh.obj"
mm_per_unit = {mm_per_unit}
{mesh_extra}
[textures.albedo]
path = "albedo.png"
encoding = "{albedo_encoding}"

[textures.normal]
path = "normal.png"
green = "opengl"
{normal_extra}
[textures.detail_normal]
path = "detail_normal.png"
tiling = 8.0

[textures.displacement]
path = "displacement.png"
scale_mm = {scale_mm}

[textures.specular]
path = "specular.png"

[output]
resolution = {resolution}
{output_extra}
[scene]
effects = [{effects}]
camera_distance_mm = 400
environment = true
diffusion = "texture_space"

[[scene.lights]]
role = "key"
direction = {light}
shadows = true
{extra}"""


# ---------------------------------------------------------------- the clean character


def sphere_mesh(n_lon: int = N_LON, n_lat: int = N_LAT):
    """(positions_cm, faces, uv, face_uv_index): a UV sphere in two charts (front, back).

    Each chart is a half of the longitude range, laid into its own rectangle;
    vertices are split along the chart borders and at the poles (one pole
    copy per triangle), as an OBJ stores them. Faces are counter-clockwise
    seen from outside, and so are their UVs.
    """
    a, b, c = SEMI_AXES_CM
    positions, uvs, faces = [], [], []
    half = n_lon // 2
    for chart in range(2):
        j0 = chart * half
        base = len(positions)
        index = {}
        for i in range(1, n_lat):
            theta = np.pi * i / n_lat
            for jj in range(half + 1):
                phi = 2 * np.pi * (j0 + jj) / n_lon
                index[(i, jj)] = len(positions)
                positions.append((a * np.sin(theta) * np.sin(phi), b * np.cos(theta), c * np.sin(theta) * np.cos(phi)))
                uvs.append((0.03 + 0.44 * jj / half + 0.5 * chart, 0.97 - 0.94 * i / n_lat))
        for jj in range(half):
            for i in range(1, n_lat - 1):
                q00, q01 = index[(i, jj)], index[(i, jj + 1)]
                q10, q11 = index[(i + 1, jj)], index[(i + 1, jj + 1)]
                faces += [(q00, q10, q11), (q00, q11, q01)]
            # poles: one copy per triangle, at the middle of its longitude span
            top = len(positions)
            positions.append((0.0, b, 0.0))
            uvs.append((0.03 + 0.44 * (jj + 0.5) / half + 0.5 * chart, 0.97))
            faces.append((top, index[(1, jj)], index[(1, jj + 1)]))
            bottom = len(positions)
            positions.append((0.0, -b, 0.0))
            uvs.append((0.03 + 0.44 * (jj + 0.5) / half + 0.5 * chart, 0.03))
            faces.append((bottom, index[(n_lat - 1, jj + 1)], index[(n_lat - 1, jj)]))
        del base
    positions, uvs, faces = np.array(positions), np.array(uvs), np.array(faces)
    # orient: outward 3D winding, and the UV winding counter-clockwise
    p = positions[faces]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    outward = (normal * p.mean(axis=1)).sum(axis=1) > 0
    faces[~outward] = faces[~outward][:, ::-1]
    t = uvs[faces]
    area = (t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) - (t[:, 2, 0] - t[:, 0, 0]) * (t[:, 1, 1] - t[:, 0, 1])
    if area.sum() < 0:  # mirror each chart in place
        for chart in range(2):
            sel = (uvs[:, 0] >= 0.5 * chart) & (uvs[:, 0] < 0.5 * chart + 0.5)
            lo, hi = uvs[sel, 0].min(), uvs[sel, 0].max()
            uvs[sel, 0] = lo + hi - uvs[sel, 0]
    return positions, faces, uvs


def obj_text(positions, faces, uv, *, extra_faces: list[str] = (), extra_vertices: list[str] = (),
             extra_texcoords: list[str] = ()) -> str:
    lines = ["# skinbake validate corpus mesh (cm)"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in positions]
    lines += list(extra_vertices)
    if uv is not None:
        lines += [f"vt {u:.6f} {v:.6f}" for u, v in uv]
        lines += list(extra_texcoords)
        lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in faces]
    else:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    lines += list(extra_faces)
    return "\n".join(lines) + "\n"


def height_field(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """h, h_x, h_y (y down) in texel units: a product of sines (non-zero h_xy)."""
    y, x = np.mgrid[0:size, 0:size].astype(np.float64) + 0.5
    k = 2 * np.pi / 16.0
    amp = 1.2
    h = amp * np.sin(k * x) * np.sin(k * y)
    return h, amp * k * np.cos(k * x) * np.sin(k * y), amp * k * np.sin(k * x) * np.cos(k * y)


def normal_map(size: int, *, green: str = "opengl") -> np.ndarray:
    _, hx, hy = height_field(size)
    n = np.stack([-hx, hy if green == "opengl" else -hy, np.ones_like(hx)], axis=-1)  # OpenGL: green = up = -y
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return (0.5 * n + 0.5).astype(np.float32)


def albedo_linear(size: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    skin = np.array([0.55, 0.33, 0.25])  # linear
    return np.clip(skin * (1 + 0.08 * rng.standard_normal((size, size, 1))), 0, 1).astype(np.float32)


def write_clean(folder: Path, **toml) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    positions, faces, uv = sphere_mesh()
    (folder / "mesh.obj").write_text(obj_text(positions, faces, uv))
    write_image(folder / "albedo.png", albedo_linear(SIZE), fmt="png8", encoding="srgb")
    write_image(folder / "normal.png", normal_map(SIZE), fmt="png8")
    write_image(folder / "detail_normal.png", normal_map(SIZE), fmt="png8")  # period 16 divides 32: tiles
    h, _, _ = height_field(SIZE)
    write_image(folder / "displacement.png", 0.5 + 0.2 * h[..., None] / 1.2, fmt="png16")
    spec = 0.4 + 0.1 * np.random.default_rng(2).random((SIZE, SIZE, 1))
    write_image(folder / "specular.png", spec.astype(np.float32), fmt="png8")
    fields = dict(name=folder.name, mm_per_unit="10.0", mesh_extra="", albedo_encoding="srgb", normal_extra="",
                  scale_mm="2.0", resolution=str(SIZE), output_extra="", effects="", light="[0.5, 0.4, 0.75]",
                  extra="")
    fields.update(toml)
    (folder / "skinbake.toml").write_text(BASE_TOML.format(**fields))


# ---------------------------------------------------------------- defects


def _mesh_edit(folder: Path, edit: Callable, **sphere) -> None:
    positions, faces, uv = sphere_mesh(**sphere)
    text = edit(positions.copy(), faces.copy(), uv.copy())
    (folder / "mesh.obj").write_text(text)


def _drag_uv(p, f, uv, amount):
    """Drag one interior vertex's UV across its neighbourhood by ``amount`` (UV units)."""
    v = int(f[len(f) // 3, 0])
    uv[v, 0] += amount
    return obj_text(p, f, uv)


def _remove_one_rings(p, f, uv, count):
    """Remove the faces around ``count`` separated positions (hexagonal holes of 6 edges)."""
    keep = np.ones(len(f), bool)
    pos_key = np.round(p, 5)
    _, pid = np.unique(pos_key, axis=0, return_inverse=True)
    pid = pid.reshape(-1)
    used_positions: set[int] = set()
    removed = 0
    for v in range(len(p)):
        if removed == count:
            break
        ring = np.flatnonzero((pid[f] == pid[v]).any(axis=1))
        if len(ring) != 6:
            continue
        ring_positions = set(pid[f[ring]].reshape(-1).tolist())
        if ring_positions & used_positions:
            continue
        used_positions |= ring_positions
        # also keep the holes apart: reserve the neighbours' neighbours
        keep[ring] = False
        removed += 1
    return obj_text(*_compact(p, f[keep], uv))


def _compact(p, f, uv):
    """Drop vertices no face uses (the corpus tests unreferenced vertices separately)."""
    used = np.unique(f.reshape(-1))
    remap = np.full(len(p), -1)
    remap[used] = np.arange(len(used))
    return p[used], remap[f], uv[used]


def _png_bytes(arr: np.ndarray, tmp: Path) -> bytes:
    write_image(tmp, arr, fmt="png8")
    data = tmp.read_bytes()
    tmp.unlink()
    return data


def _write_raw_exr(path: Path, arr: np.ndarray) -> None:
    """An EXR with whatever values (NaN included): written with OpenImageIO directly."""
    import OpenImageIO as oiio

    arr = np.ascontiguousarray(arr, dtype=np.float32)
    spec = oiio.ImageSpec(arr.shape[1], arr.shape[0], arr.shape[2], "float")
    spec.attribute("DateTime", "2026:01:01 00:00:00")  # OpenImageIO stamps the time otherwise: keep bytes stable
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), spec)
    out.write_image(arr)
    out.close()


def _write_cv2_png(path: Path, arr01: np.ndarray) -> None:
    """A PNG without colour metadata (as most paint tools write them)."""
    import cv2

    bgr = np.clip(arr01[..., ::-1] * 255 + 0.5, 0, 255).astype(np.uint8)
    cv2.imwrite(str(path), bgr)


def _srgb_encode(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


DEFECTS: dict[str, tuple[str, Callable[[Path], None] | dict]] = {}


def defect(name: str, code: str, **toml):
    def register(fn: Callable[[Path], None] | None = None):
        DEFECTS[name] = (code, fn, toml)
        return fn

    return register


# config
defect("cfg_unknown_key", "SB-CFG-003", extra="\n[scene_extra]\nfoo = 1\n")()
defect("cfg_missing_mm_per_unit", "SB-CFG-004", mm_per_unit="10.0\n# (removed below)")(
    lambda d: (d / "skinbake.toml").write_text(
        (d / "skinbake.toml").read_text().replace("mm_per_unit = 10.0\n# (removed below)\n", "")))
defect("cfg_wrong_type", "SB-CFG-005", mm_per_unit='"ten"')()
defect("cfg_negative_scale", "SB-CFG-005", mm_per_unit="-1.0")()
defect("cfg_bad_literal", "SB-CFG-005", normal_extra='encoding = "gamma22"\n')()
defect("cfg_path_escapes", "SB-CFG-006")(
    lambda d: (d / "skinbake.toml").write_text(
        (d / "skinbake.toml").read_text().replace('path = "mesh.obj"', 'path = "../clean/mesh.obj"')))
defect("cfg_absolute_path", "SB-CFG-006")(
    lambda d: (d / "skinbake.toml").write_text(
        (d / "skinbake.toml").read_text().replace('path = "specular.png"', 'path = "/tmp/specular.png"')))
defect("cfg_missing_file", "SB-CFG-007")(lambda d: (d / "specular.png").unlink())
defect("cfg_bad_profile", "SB-CFG-008", extra='\n[profile]\nmodel = "no_such_profile"\n')()
defect("cfg_resolution_not_pow2", "SB-CFG-009", resolution="48", output_extra="power_of_two = true\n")()
defect("cfg_explicit_effect_unbakeable", "SB-CFG-010", effects='"detail_normals"')(
    lambda d: (d / "skinbake.toml").write_text(
        (d / "skinbake.toml").read_text().replace('[textures.detail_normal]\npath = "detail_normal.png"\n'
                                                  'tiling = 8.0\n', "")))
defect("cfg_zero_light", "SB-CFG-013", light="[0.0, 0.0, 0.0]")()
defect("cfg_zero_displacement", "SB-CFG-014", scale_mm="0.0")()
defect("cfg_detail_tiling_too_high", "SB-CFG-016")(
    lambda d: (d / "skinbake.toml").write_text(
        (d / "skinbake.toml").read_text().replace("tiling = 8.0", "tiling = 1e9")))
defect("cfg_bad_toml", "SB-CFG-002")(
    lambda d: (d / "skinbake.toml").write_text((d / "skinbake.toml").read_text() + "\n[output\nbroken = \n"))
defect("cfg_missing_config", "SB-CFG-001")(lambda d: (d / "skinbake.toml").unlink())


@defect("cfg_no_effects", "SB-CFG-012")
def _no_effects(d: Path) -> None:
    text = (d / "skinbake.toml").read_text()
    text = text[: text.index("[scene]")] + "[scene]\n"
    (d / "skinbake.toml").write_text(text)


# textures
defect("tex_corrupt", "SB-TEX-001")(lambda d: (d / "albedo.png").write_bytes(
    np.random.default_rng(3).integers(0, 256, 600, dtype=np.uint8).tobytes()))
defect("tex_truncated", "SB-TEX-001")(lambda d: (d / "normal.png").write_bytes((d / "normal.png").read_bytes()[:200]))
defect("tex_empty", "SB-TEX-001")(lambda d: (d / "specular.png").write_bytes(b""))
defect("tex_wrong_channels", "SB-TEX-002")(
    lambda d: write_image(d / "normal.png", np.full((SIZE, SIZE, 1), 0.5, np.float32), fmt="png8"))
defect("tex_too_large", "SB-TEX-003")(
    lambda d: write_image(d / "specular.png", np.full((1, 16385, 1), 0.5, np.float32), fmt="png8"))
defect("tex_tiny", "SB-TEX-004")(
    lambda d: write_image(d / "albedo.png", albedo_linear(8), fmt="png8", encoding="srgb"))
defect("tex_not_pow2", "SB-TEX-005", output_extra="power_of_two = true\n")(
    lambda d: write_image(d / "albedo.png", albedo_linear(48), fmt="png8", encoding="srgb"))


@defect("tex_nan", "SB-TEX-006")
def _nan(d: Path) -> None:
    spec = np.full((SIZE, SIZE, 1), 0.4, np.float32)
    spec[5, 7, 0] = np.nan
    spec[9, 2, 0] = np.inf
    (d / "specular.png").unlink()
    _write_raw_exr(d / "specular.exr", spec)
    (d / "skinbake.toml").write_text((d / "skinbake.toml").read_text().replace("specular.png", "specular.exr"))


@defect("tex_albedo_above_one", "SB-TEX-007", albedo_encoding="linear")
def _bright(d: Path) -> None:
    a = albedo_linear(SIZE)
    a[4:8, 4:8] = 1.5
    (d / "albedo.png").unlink()
    _write_raw_exr(d / "albedo.exr", a)
    (d / "skinbake.toml").write_text((d / "skinbake.toml").read_text().replace("albedo.png", "albedo.exr"))


@defect("tex_linear_declared_srgb", "SB-TEX-008")
def _lin_as_srgb(d: Path) -> None:
    (d / "albedo.png").unlink()
    _write_raw_exr(d / "albedo.exr", albedo_linear(SIZE))
    (d / "skinbake.toml").write_text((d / "skinbake.toml").read_text().replace("albedo.png", "albedo.exr"))


defect("tex_srgb_declared_linear", "SB-TEX-009", albedo_encoding="linear")(
    lambda d: _write_cv2_png(d / "albedo.png", _srgb_encode(albedo_linear(SIZE))))
defect("tex_normal_not_normals", "SB-TEX-010")(
    lambda d: _write_cv2_png(d / "normal.png", _srgb_encode(np.repeat(albedo_linear(SIZE)[..., :1], 3, 2))))


@defect("tex_normal_unnormalised", "SB-TEX-011")
def _unnormalised(d: Path) -> None:
    n = normal_map(SIZE) * 2 - 1
    n[8:12, 4:12] *= 0.6  # 32 of 1024 texels: 3 %
    write_image(d / "normal.png", 0.5 * n + 0.5, fmt="png8")


@defect("tex_normal_inward", "SB-TEX-012")
def _inward(d: Path) -> None:
    n = normal_map(SIZE) * 2 - 1
    n[4:10, 4:10, 2] *= -1
    write_image(d / "normal.png", 0.5 * n + 0.5, fmt="png8")


defect("tex_normal_directx", "SB-TEX-013")(
    lambda d: write_image(d / "normal.png", normal_map(SIZE, green="directx"), fmt="png8"))
defect("tex_normal_declared_srgb", "SB-TEX-014", normal_extra='encoding = "srgb"\n')()


@defect("tex_detail_not_tiling", "SB-TEX-015")
def _not_tiling(d: Path) -> None:
    y, x = np.mgrid[0:SIZE, 0:SIZE] / (SIZE - 1)
    n = np.stack([0.6 * (x - 0.5), np.zeros_like(x), np.ones_like(x)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    write_image(d / "detail_normal.png", (0.5 * n + 0.5).astype(np.float32), fmt="png8")


defect("tex_constant", "SB-TEX-016")(
    lambda d: write_image(d / "specular.png", np.full((SIZE, SIZE, 1), 0.5, np.float32), fmt="png8"))


@defect("tex_displacement_8bit", "SB-TEX-017")
def _disp8(d: Path) -> None:
    h, _, _ = height_field(SIZE)
    write_image(d / "displacement.png", (0.5 + 0.2 * h[..., None] / 1.2).astype(np.float32), fmt="png8")


@defect("tex_displacement_clipped", "SB-TEX-018")
def _clipped(d: Path) -> None:
    h, _, _ = height_field(SIZE)
    write_image(d / "displacement.png", np.clip(0.5 + 2.0 * h[..., None], 0, 1).astype(np.float32), fmt="png16")


defect("tex_displacement_midlevel", "SB-TEX-022")(
    lambda d: (d / "skinbake.toml").write_text(
        (d / "skinbake.toml").read_text().replace("scale_mm = 2.0\n", "scale_mm = 2.0\nmidlevel = 7.0\n")))


# 16 x 16 albedo to a 64 x 64 output: enlarged 4x (the 32 x 32 normal map, 2x, is not reported)
defect("tex_enlarged", "SB-TEX-019", resolution="64")(
    lambda d: write_image(d / "albedo.png", albedo_linear(16), fmt="png8", encoding="srgb"))


# mesh
defect("msh_unparseable", "SB-MSH-001")(lambda d: (d / "mesh.obj").write_text("this is not\nan OBJ file\n"))
defect("msh_no_uv", "SB-MSH-002")(lambda d: _mesh_edit(d, lambda p, f, uv: obj_text(p, f, None)))
defect("msh_no_uv_no_unwrap", "SB-MSH-003", mesh_extra="unwrap_if_missing = false\n")(
    lambda d: _mesh_edit(d, lambda p, f, uv: obj_text(p, f, None)))


def _udim(p, f, uv):
    uv[uv[:, 0] > 0.5, 0] += 1.0  # second chart in tile 1002
    return obj_text(p, f, uv)


defect("msh_uv_outside_tile", "SB-MSH-004")(lambda d: _mesh_edit(d, _udim))
defect("msh_flipped_uv", "SB-MSH-005")(lambda d: _mesh_edit(d, lambda p, f, uv: _drag_uv(p, f, uv, 0.12)))


def _mirror_back(p, f, uv):
    back = uv[:, 0] > 0.5
    uv[back, 0] = 1.5 - uv[back, 0]  # mirrored inside its own rectangle [0.5, 1]
    return obj_text(p, f, uv)


defect("msh_mirrored_chart", "SB-MSH-006")(lambda d: _mesh_edit(d, _mirror_back))


def _zero_uv(p, f, uv):
    a, b, c = f[len(f) // 2]
    uv[b] = uv[a]  # two corners on one UV point: zero area
    return obj_text(p, f, uv)


defect("msh_zero_area_uv", "SB-MSH-007")(lambda d: _mesh_edit(d, _zero_uv))


def _overlap(p, f, uv):
    uv[uv[:, 0] > 0.5, 0] -= 0.3  # back chart slides onto the front chart
    return obj_text(p, f, uv)


defect("msh_overlapping_charts", "SB-MSH-008")(lambda d: _mesh_edit(d, _overlap))
defect("msh_uv_foldover", "SB-MSH-009")(lambda d: _mesh_edit(d, lambda p, f, uv: _drag_uv(p, f, uv, 0.2)))


def _degenerate(p, f, uv):
    return obj_text(p, f, uv, extra_faces=["f 1/1 1/1 2/2"])


defect("msh_degenerate_face", "SB-MSH-010")(lambda d: _mesh_edit(d, _degenerate))


def _nonmanifold(p, f, uv):
    a, b, _ = f[len(f) // 2]
    n = len(p)
    tip = (p[a] + p[b]) / 2 * 1.3
    return obj_text(p, f, uv, extra_vertices=[f"v {tip[0]:.6f} {tip[1]:.6f} {tip[2]:.6f}"],
                    extra_faces=[f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {n + 1}/{a + 1}"])


defect("msh_nonmanifold_edge", "SB-MSH-011")(lambda d: _mesh_edit(d, _nonmanifold))
defect("msh_small_hole", "SB-MSH-012")(
    lambda d: _mesh_edit(d, lambda p, f, uv: obj_text(p, np.delete(f, len(f) // 2, axis=0), uv)))
defect("msh_many_openings", "SB-MSH-013")(
    lambda d: _mesh_edit(d, lambda p, f, uv: _remove_one_rings(p, f, uv, 10), n_lon=24, n_lat=16))


def _reverse_one(p, f, uv):
    f[len(f) // 2] = f[len(f) // 2][::-1]
    return obj_text(p, f, uv)


defect("msh_inconsistent_winding", "SB-MSH-014")(lambda d: _mesh_edit(d, _reverse_one))
defect("msh_scale_wrong", "SB-MSH-015", mm_per_unit="1.0")()
defect("msh_scale_metres", "SB-MSH-015", mm_per_unit="1000.0")()


def _duplicate(p, f, uv):
    a, b, c = f[3]
    return obj_text(p, f, uv, extra_faces=[f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}"])


defect("msh_duplicate_face", "SB-MSH-016")(lambda d: _mesh_edit(d, _duplicate))
defect("msh_unreferenced_vertex", "SB-MSH-017")(
    lambda d: _mesh_edit(d, lambda p, f, uv: obj_text(p, f, uv, extra_vertices=["v 0.1 0.2 0.3"],
                                                        extra_texcoords=["vt 0.5 0.5"])))


def _sheared_uv(p, f, uv):
    """The clean layout through the affine map u' = (u + v) / 2 (one to one: no overlap, no flip, in the
    tile): U and V no longer meet at right angles on the surface."""
    uv[:, 0] = 0.5 * (uv[:, 0] + uv[:, 1])
    return obj_text(p, f, uv)


defect("msh_uv_sheared", "SB-MSH-021")(lambda d: _mesh_edit(d, _sheared_uv))


def _inward_mesh(p, f, uv):
    return obj_text(p, f[:, ::-1], uv)


defect("msh_faces_inward", "SB-MSH-018")(lambda d: _mesh_edit(d, _inward_mesh))


def generate(root: Path = CORPUS) -> list[Path]:
    if root.exists():
        shutil.rmtree(root)
    folders = []
    clean = root / "clean"
    write_clean(clean)
    (clean / "EXPECT").write_text("")
    folders.append(clean)
    for name, (code, edit, toml) in DEFECTS.items():
        folder = root / name
        write_clean(folder, **toml)
        if edit is not None:
            edit(folder)
        (folder / "EXPECT").write_text(code + "\n")
        folders.append(folder)
    return folders


if __name__ == "__main__":
    made = generate()
    print(f"wrote {len(made)} folders under {CORPUS}")
