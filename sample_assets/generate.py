"""Generate the bundled sample characters (deterministic, seeded).

    python sample_assets/generate.py            # writes sample_head/ and sample_head_b/

Each character is a closed, head-like mesh (a deformed ellipsoid: nose, brow,
eye sockets, cheeks, lips, chin, and on ``sample_head`` two thin ear-like fins
for translucency) in centimetres (``mm_per_unit = 10``), UV-unwrapped with
xatlas (several charts; vertices split at the seams as the OBJ stores them),
plus textures painted in 3D and baked into the UV layout:

- albedo (8-bit sRGB PNG): skin tone, redness on cheeks/nose/ears/lips, pores;
- base tangent-space normal map (8-bit linear PNG, OpenGL: green = +v), the
  exact slope of the displacement height field in each texel's tangent frame;
- tiling detail normal map (256 x 256, periodic pores);
- displacement (16-bit linear PNG, ``scale_mm`` per unit above ``midlevel``);
- specular mask (8-bit linear, 1 channel): oilier T-zone, dull pores.

Everything is a function of the seed, so the output is reproducible; the
files are committed so the main command runs out of the box.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # run from a checkout without installing

from skinbake.io.images import write_image  # noqa: E402
from skinbake.texture.padding import pad_charts  # noqa: E402
from skinbake.texture.raster import rasterize_uv  # noqa: E402

MM_PER_UNIT = 10.0  # the mesh is stored in centimetres
PADDING_PX = 16  # chart padding of the painted textures
DISPLACEMENT_SCALE_MM = 2.0  # displacement map: mm per unit above the 0.5 midlevel


@dataclass(frozen=True)
class Bump:
    """A Gaussian bump of the head radius around a view direction.

    centre : direction (x right, y up, z towards the face), need not be unit
    sigma : (sx, sy, sz) widths in direction-vector components
    amplitude_mm : radial push (negative: a dent)
    """

    centre: tuple[float, float, float]
    sigma: tuple[float, float, float]
    amplitude_mm: float


@dataclass(frozen=True)
class HeadShape:
    name: str
    seed: int
    semi_axes_mm: tuple[float, float, float]  # half width, half height, half depth
    subdivisions: int
    bumps: tuple[Bump, ...]
    texture_size: int = 512
    textures: tuple[str, ...] = ("albedo", "normal", "detail_normal", "displacement", "specular")
    skin_srgb: tuple[float, float, float] = (0.87, 0.68, 0.58)
    red_srgb: tuple[float, float, float] = (0.80, 0.42, 0.38)
    toml: str = ""  # the [scene] part of skinbake.toml


def _face_bumps(nose_mm: float, ears_mm: float) -> tuple[Bump, ...]:
    bumps = [
        Bump((0.0, -0.02, 1.0), (0.07, 0.16, 1.0), nose_mm),  # nose bridge and body
        Bump((0.0, -0.14, 1.0), (0.06, 0.05, 1.0), 0.35 * nose_mm),  # nose tip
        Bump((0.0, 0.30, 0.95), (0.38, 0.06, 1.0), 5.0),  # brow ridge
        Bump((0.30, 0.17, 0.94), (0.09, 0.07, 1.0), -9.0),  # eye sockets
        Bump((-0.30, 0.17, 0.94), (0.09, 0.07, 1.0), -9.0),
        Bump((0.45, -0.15, 0.88), (0.15, 0.13, 1.0), 5.0),  # cheeks
        Bump((-0.45, -0.15, 0.88), (0.15, 0.13, 1.0), 5.0),
        Bump((0.0, -0.40, 0.92), (0.16, 0.04, 1.0), 4.0),  # lips
        Bump((0.0, -0.66, 0.75), (0.17, 0.10, 1.0), 9.0),  # chin
        Bump((0.0, -0.85, 0.3), (1.0, 0.15, 0.5), -10.0),  # under the jaw
    ]
    if ears_mm > 0:
        # Thin fins: narrow front-to-back (sz), tall (sy): light passes through them.
        bumps += [
            Bump((1.0, 0.02, -0.08), (1.0, 0.17, 0.045), ears_mm),
            Bump((-1.0, 0.02, -0.08), (1.0, 0.17, 0.045), ears_mm),
        ]
    return tuple(bumps)


def head_radius_mm(dirs: np.ndarray, shape: HeadShape) -> np.ndarray:
    """Radius of the head surface along unit directions ``dirs`` (N, 3), mm."""
    a = np.asarray(shape.semi_axes_mm)
    r = 1.0 / np.sqrt(((dirs / a) ** 2).sum(axis=1))  # ellipsoid
    for b in shape.bumps:
        c = np.asarray(b.centre) / np.linalg.norm(b.centre)
        s = np.asarray(b.sigma)
        r = r + b.amplitude_mm * np.exp(-0.5 * (((dirs - c) / s) ** 2).sum(axis=1))
    return r


def build_mesh(shape: HeadShape):
    """(positions_mm (V,3), faces (F,3), uv (V,2), normals (V,3)), split at UV seams."""
    import trimesh
    import xatlas

    sphere = trimesh.creation.icosphere(subdivisions=shape.subdivisions)
    dirs = np.asarray(sphere.vertices, dtype=np.float64)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    positions = dirs * head_radius_mm(dirs, shape)[:, None]
    faces = np.asarray(sphere.faces, dtype=np.int64)
    welded = trimesh.Trimesh(positions, faces, process=False)
    normals = np.asarray(welded.vertex_normals, dtype=np.float64)

    atlas = xatlas.Atlas()
    atlas.add_mesh(positions.astype(np.float32), faces.astype(np.uint32), normals.astype(np.float32))
    pack = xatlas.PackOptions()
    pack.resolution = shape.texture_size
    pack.padding = 4
    pack.bilinear = True
    atlas.generate(xatlas.ChartOptions(), pack)
    vmapping, new_faces, uv = atlas[0]
    vmapping = vmapping.astype(np.int64)
    new_faces = new_faces.astype(np.int64)
    uv = orient_charts(new_faces, uv.astype(np.float64), padding=6.0 / shape.texture_size)
    return positions[vmapping], new_faces, uv, normals[vmapping]


def chart_labels(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """(V,) chart label of each vertex: connected components of the split mesh."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rows = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2]])
    cols = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, n_vertices))
    return connected_components(graph, directed=False)[1]


def orient_charts(faces: np.ndarray, uv: np.ndarray, padding: float) -> np.ndarray:
    """Make every chart counter-clockwise, then repack the charts on shelves.

    xatlas may lay a chart out mirrored; tangent-space maps want counter-
    clockwise UVs for outward (counter-clockwise) faces, so such charts are
    mirrored (u -> -u). Mirroring changes a chart's footprint, so the charts
    are repacked: each turned so that it is wider than tall (a rotation keeps
    the winding), sorted by height and placed on shelves with ``padding`` (UV
    units) around each, at the largest common scale that fits the unit square.
    """
    label = chart_labels(faces, len(uv))
    t = uv[faces]
    area = (t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) - (t[:, 2, 0] - t[:, 0, 0]) * (t[:, 1, 1] - t[:, 0, 1])
    out = uv.copy()
    charts = []
    for chart in np.unique(label):
        verts = np.flatnonzero(label == chart)
        c = out[verts].copy()
        if area[label[faces[:, 0]] == chart].sum() < 0:
            c[:, 0] = -c[:, 0]
        c -= c.min(axis=0)
        if c[:, 1].max() > c[:, 0].max():
            c = np.stack([c[:, 1], c[:, 0].max() - c[:, 0]], axis=1)  # rotate by +90 degrees
        charts.append((verts, c))
    charts.sort(key=lambda vc: -vc[1][:, 1].max())

    def place(scale: float):
        x = y = shelf_h = 0.0
        spots = []
        for _, c in charts:
            w, h = c.max(axis=0) * scale
            if x + w + padding > 1.0:
                x, y, shelf_h = 0.0, y + shelf_h + padding, 0.0
            spots.append((x + padding, y + padding))
            x += w + padding
            shelf_h = max(shelf_h, h)
        return spots if y + shelf_h + 2 * padding <= 1.0 and all(
            sx + c.max(axis=0)[0] * scale + padding <= 1.0 for (sx, _), (_, c) in zip(spots, charts)) else None

    lo, hi = 0.0, 1.0 / max(max(c.max() for _, c in charts), 1e-12)
    for _ in range(40):  # bisection on the common scale
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if place(mid) is not None else (lo, mid)
    for (verts, c), (sx, sy) in zip(charts, place(lo)):
        out[verts] = c * lo + np.array([sx, sy])
    return out


# ---------------------------------------------------------------- procedural 3D fields


class Field3D:
    """Seeded procedural fields of 3D position (mm), evaluated at texels."""

    def __init__(self, rng: np.random.Generator, positions_mm: np.ndarray, faces: np.ndarray):
        import trimesh
        from scipy.spatial import cKDTree

        mesh = trimesh.Trimesh(positions_mm, faces, process=False)
        n_pores = int(mesh.area / 2.2)  # one pore per ~2.2 mm^2 (coarse: ~0.6 mm texels)
        pts, _ = trimesh.sample.sample_surface(mesh, n_pores, seed=int(rng.integers(1 << 31)))
        self.pores = cKDTree(pts)
        self.pore_depth = rng.uniform(0.4, 1.0, n_pores)
        self.pore_radius_mm = 0.55
        # Sum of random plane waves: smooth band-limited noise (octaves of ~40, 12, 4 mm).
        self.waves = []
        for wavelength_mm, count in ((40.0, 12), (12.0, 16), (4.0, 24)):
            k = rng.normal(size=(count, 3))
            k *= (2 * np.pi / wavelength_mm) / np.linalg.norm(k, axis=1, keepdims=True)
            self.waves.append((k, rng.uniform(0, 2 * np.pi, count), 1.0 / np.sqrt(count)))

    def noise(self, p: np.ndarray, octave: int) -> np.ndarray:
        k, phase, norm = self.waves[octave]
        return norm * np.sin(p @ k.T + phase).sum(axis=1)

    def pore(self, p: np.ndarray) -> np.ndarray:
        """Pore occupancy in [0, 1] (1 at a pore centre)."""
        d, i = self.pores.query(p, k=1)
        return self.pore_depth[i] * np.exp(-0.5 * (d / self.pore_radius_mm) ** 2)

    def height_mm(self, p: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Medium-scale relief: bumps, forehead wrinkles, pores (mm, about +-0.3)."""
        forehead = np.exp(-0.5 * ((dirs[:, 1] - 0.45) / 0.08) ** 2) * np.clip(dirs[:, 2], 0, 1) ** 2
        wrinkles = 0.12 * forehead * np.sin(2 * np.pi * p[:, 1] / 6.0 + 0.8 * self.noise(p, 0))
        return 0.10 * self.noise(p, 1) + 0.04 * self.noise(p, 2) + wrinkles - 0.10 * self.pore(p)


def _gauss(dirs: np.ndarray, centre, sigma) -> np.ndarray:
    c = np.asarray(centre) / np.linalg.norm(centre)
    return np.exp(-0.5 * (((dirs - c) / np.asarray(sigma)) ** 2).sum(axis=1))


def _srgb_to_linear(c) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def tangent_frames(positions_mm: np.ndarray, faces: np.ndarray, uv: np.ndarray):
    """Per-face orthonormal (T, B, N): T along +u, B along +v (OpenGL), N outward.

    From the UV Jacobian of each triangle (Lengyel 2001, "Computing tangent
    space basis vectors"), Gram-Schmidt-orthogonalised against the face normal;
    B = sign * N x T with the handedness of dP/dv.
    """
    p = positions_mm[faces]
    t = uv[faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    det = np.where(np.abs(det) > 1e-20, det, 1e-20)
    dpdu = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) / det[:, None]
    dpdv = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) / det[:, None]
    n = np.cross(e1, e2)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    tt = dpdu - (dpdu * n).sum(axis=1, keepdims=True) * n
    tt /= np.maximum(np.linalg.norm(tt, axis=1, keepdims=True), 1e-30)
    bb = np.cross(n, tt)
    sign = np.where((bb * dpdv).sum(axis=1) < 0, -1.0, 1.0)
    return tt, bb * sign[:, None], n


# ---------------------------------------------------------------- textures


def detail_normal_map(rng: np.random.Generator, size: int = 256) -> np.ndarray:
    """Periodic pore normal map (size, size, 3), linear [0, 1] encoding, green up.

    Height: Gaussian pits at random points on the torus plus periodic
    band-limited noise (white noise filtered in the Fourier domain, hence
    tileable); slopes by periodic central differences.
    """
    n_pits = size * size // 90
    # Pits: depth impulses splatted bilinearly at random torus points, convolved
    # periodically (FFT) with a Gaussian of 1.7 px.
    impulses = np.zeros((size, size))
    px, py = rng.uniform(0, size, n_pits), rng.uniform(0, size, n_pits)
    depth = rng.uniform(0.5, 1.0, n_pits)
    x0, y0 = np.floor(px).astype(int), np.floor(py).astype(int)
    fx, fy = px - x0, py - y0
    for dx, dy, w in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
        np.add.at(impulses, ((y0 + dy) % size, (x0 + dx) % size), depth * w)
    freq = np.fft.fftfreq(size)
    fr = np.sqrt(freq[None, :] ** 2 + freq[:, None] ** 2)
    pit_radius_px = 1.7
    # Fourier transform of exp(-r^2 / (2 sigma^2)), up to scale: exp(-2 pi^2 sigma^2 f^2)
    pit_kernel = np.exp(-2.0 * (np.pi * fr * pit_radius_px) ** 2)
    pits = np.real(np.fft.ifft2(np.fft.fft2(impulses) * pit_kernel))
    h = -pits / max(pits.max(), 1e-9)
    spectrum = np.fft.fft2(rng.normal(size=(size, size))) * np.exp(-0.5 * (fr / 0.08) ** 2)
    bumps = np.real(np.fft.ifft2(spectrum))
    h += 0.18 * bumps / max(bumps.std(), 1e-9)
    slope = 0.9
    dhdx = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) * 0.5 * slope
    dhdy_down = (np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) * 0.5 * slope
    n = np.stack([-dhdx, dhdy_down, np.ones_like(h)], axis=-1)  # +v is up = -y
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return (0.5 * n + 0.5).astype(np.float32)


def paint_textures(shape: HeadShape, positions_mm: np.ndarray, faces: np.ndarray, uv: np.ndarray,
                   rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Every texture of ``shape``, painted from 3D fields at each texel's surface point, padded."""
    size = shape.texture_size
    raster = rasterize_uv(uv[faces], size, size)
    mask = raster.mask
    fields = Field3D(rng, positions_mm, faces)
    p = raster.interpolate(positions_mm[faces])[mask].astype(np.float64)
    dirs = p / np.linalg.norm(p, axis=1, keepdims=True)
    fidx = raster.face[mask]
    tt, bb, _ = tangent_frames(positions_mm, faces, uv)

    # Displacement height and the normal map that is its exact slope.
    h = fields.height_mm(p, dirs)
    eps_mm = 0.15

    def h_at(q: np.ndarray) -> np.ndarray:
        return fields.height_mm(q, q / np.linalg.norm(q, axis=1, keepdims=True))

    dh_dt = (h_at(p + eps_mm * tt[fidx]) - h_at(p - eps_mm * tt[fidx])) / (2 * eps_mm)
    dh_db = (h_at(p + eps_mm * bb[fidx]) - h_at(p - eps_mm * bb[fidx])) / (2 * eps_mm)
    n_ts = np.stack([-dh_dt, -dh_db, np.ones_like(h)], axis=1)
    n_ts /= np.linalg.norm(n_ts, axis=1, keepdims=True)

    out: dict[str, np.ndarray] = {}

    from scipy import ndimage

    far = ndimage.distance_transform_edt(~mask) > PADDING_PX

    def to_image(values: np.ndarray, background) -> np.ndarray:
        """Texel values -> padded (size, size, C) image; ``background`` beyond the padding."""
        values = np.asarray(values, dtype=np.float32)
        chans = 1 if values.ndim == 1 else values.shape[1]
        img = np.zeros((size, size, chans), dtype=np.float32)
        img[mask] = values.reshape(len(values), chans)
        padded = pad_charts(img, mask, PADDING_PX)
        padded[far] = np.asarray(background, dtype=np.float32)
        return padded

    out["displacement"] = to_image(np.clip(0.5 + h / DISPLACEMENT_SCALE_MM, 0, 1), [0.5])
    out["normal"] = to_image(0.5 * n_ts + 0.5, [0.5, 0.5, 1.0])

    # Albedo: base tone, low-frequency variation, redness, pores, a few freckles.
    skin = _srgb_to_linear(shape.skin_srgb)
    red = _srgb_to_linear(shape.red_srgb)
    redness = (
        0.55 * _gauss(dirs, (0.45, -0.12, 0.88), (0.16, 0.12, 1.0))
        + 0.55 * _gauss(dirs, (-0.45, -0.12, 0.88), (0.16, 0.12, 1.0))
        + 0.65 * _gauss(dirs, (0.0, -0.08, 1.0), (0.07, 0.12, 1.0))
        + 0.85 * _gauss(dirs, (0.0, -0.40, 0.92), (0.15, 0.035, 1.0))
        + 0.60 * _gauss(dirs, (1.0, 0.02, -0.08), (1.0, 0.2, 0.12))
        + 0.60 * _gauss(dirs, (-1.0, 0.02, -0.08), (1.0, 0.2, 0.12))
    )
    redness = np.clip(redness + 0.08 * fields.noise(p, 0), 0, 1)
    tone = 1.0 + 0.06 * fields.noise(p, 0) + 0.03 * fields.noise(p, 1)
    pore = fields.pore(p)
    albedo = (skin[None] * (1 - redness[:, None]) + red[None] * redness[:, None]) * tone[:, None]
    albedo *= (1.0 - 0.22 * pore)[:, None]
    freckle = np.clip(fields.noise(p, 2) - 1.6, 0, None)
    tint = np.where(freckle[:, None] > 0, np.array([1.0, 0.93, 0.9])[None], 1.0)  # freckles are browner
    albedo *= (1.0 - 0.5 * freckle)[:, None] * tint
    out["albedo"] = to_image(np.clip(albedo, 0, 1), skin)

    forehead = _gauss(dirs, (0.0, 0.45, 0.9), (0.3, 0.12, 1.0))
    tzone = np.maximum(forehead, _gauss(dirs, (0.0, -0.05, 1.0), (0.08, 0.2, 1.0)))  # forehead and nose
    spec = 0.35 + 0.35 * tzone + 0.05 * fields.noise(p, 1) - 0.25 * pore
    out["specular"] = to_image(np.clip(spec, 0, 1), [0.35])
    if "detail_normal" in shape.textures:
        out["detail_normal"] = detail_normal_map(rng, 256)
    return out


# ---------------------------------------------------------------- characters

FULL_SCENE = """\
# Every effect: texture-space diffusion, shadows (soft_shadows), a back light
# (translucency), a close camera (detail normals < 1500 mm, displacement < 600 mm),
# environment light (blurred normals); pre-integrated skin listed explicitly.
[scene]
effects = ["preintegrated_skin"]
camera_distance_mm = 400
environment = true
diffusion = "texture_space"

[[scene.lights]]
role = "key"
direction = [0.5, 0.4, 0.75]
intensity = 3.0
shadows = true

[[scene.lights]]
role = "back"
direction = [-0.2, 0.3, -0.93]
intensity = 1.5
"""

SMALL_SCENE = """\
# Far camera, one unshadowed key light, no back light, no environment: pre-integrated
# skin (listed) and texture-space diffusion of the albedo; no shadows, translucency,
# detail normals, displacement or blurred normals.
[scene]
effects = ["preintegrated_skin"]
camera_distance_mm = 2500
diffusion = "texture_space"

[[scene.lights]]
role = "key"
direction = [0.3, 0.5, 0.8]
intensity = 2.0
"""

TEXTURE_TOML = {
    "albedo": '[textures.albedo]\npath = "albedo.png"\nencoding = "srgb"\n',
    "normal": '[textures.normal]\npath = "normal.png"\ngreen = "opengl"\n',
    "detail_normal": (
        '[textures.detail_normal]\npath = "detail_normal.png"\ngreen = "opengl"\ntiling = 24.0\nstrength = 0.6\n'
    ),
    "displacement": f'[textures.displacement]\npath = "displacement.png"\nscale_mm = {DISPLACEMENT_SCALE_MM}\n'
                    'midlevel = 0.5\n',
    "specular": '[textures.specular]\npath = "specular.png"\n',
}

TEXTURE_FILES = {
    "albedo": ("albedo.png", "png8", "srgb"),
    "normal": ("normal.png", "png8", "linear"),
    "detail_normal": ("detail_normal.png", "png8", "linear"),
    "displacement": ("displacement.png", "png16", "linear"),
    "specular": ("specular.png", "png8", "linear"),
}

CHARACTERS = (
    HeadShape(
        name="sample_head",
        seed=20261215,
        semi_axes_mm=(76.0, 114.0, 96.0),
        subdivisions=5,
        bumps=_face_bumps(nose_mm=20.0, ears_mm=24.0),
        toml=FULL_SCENE,
    ),
    HeadShape(
        name="sample_head_b",
        seed=7,
        semi_axes_mm=(80.0, 104.0, 92.0),
        subdivisions=4,
        bumps=_face_bumps(nose_mm=15.0, ears_mm=0.0),
        textures=("albedo", "normal"),
        skin_srgb=(0.72, 0.52, 0.40),
        red_srgb=(0.66, 0.33, 0.28),
        toml=SMALL_SCENE,
    ),
)


def write_obj(path: Path, positions_cm, faces, uv, normals) -> None:
    import trimesh

    mesh = trimesh.Trimesh(
        vertices=positions_cm,
        faces=faces,
        vertex_normals=normals,
        visual=trimesh.visual.TextureVisuals(uv=uv),
        process=False,
    )
    text = trimesh.exchange.obj.export_obj(
        mesh, include_normals=True, include_texture=True, write_texture=False, mtl_name=None, digits=5
    )
    if isinstance(text, tuple):  # (obj text, {mtl name: bytes}) when a material is present
        text = text[0]
    lines = [ln for ln in text.splitlines() if not ln.startswith(("mtllib", "usemtl"))]
    header = f"# skinbake sample character {path.parent.name}: units = cm (mm_per_unit = 10)\n"
    path.write_text(header + "\n".join(lines) + "\n", encoding="utf-8")


def generate(shape: HeadShape, root: Path = HERE) -> Path:
    folder = root / shape.name
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(shape.seed)
    positions_mm, faces, uv, normals = build_mesh(shape)
    write_obj(folder / "head.obj", positions_mm / MM_PER_UNIT, faces, uv, normals)
    textures = paint_textures(shape, positions_mm, faces, uv, rng)
    for key in shape.textures:
        name, fmt, enc = TEXTURE_FILES[key]
        write_image(folder / name, textures[key], fmt=fmt, encoding=enc,
                    metadata={"generator": "sample_assets/generate.py", "seed": shape.seed})
    parts = [
        f'name = "{shape.name}"\n',
        f'[mesh]\npath = "head.obj"\nmm_per_unit = {MM_PER_UNIT}\n',
        *[TEXTURE_TOML[k] for k in shape.textures],
        "[output]\nresolution = 512\n",
        shape.toml,
    ]
    (folder / "skinbake.toml").write_text(
        "# Generated by sample_assets/generate.py (seed %d); edit the generator, not this file.\n" % shape.seed
        + "\n".join(parts),
        encoding="utf-8",
    )
    return folder


def main() -> int:
    for shape in CHARACTERS:
        folder = generate(shape)
        print(f"wrote {folder}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
