"""``skinbake bench blur``: the six-map texture-space diffusion stack, time and error per quality level.

Input: an RGB float32 image of uniform white noise in [0, 1] (the worst case
for blur error: every frequency present) at each ``--sizes`` N x N, blurred by
the six published skin Gaussians (d'Eon and Luebke 2007, variances 0.0064 ..
7.41 mm^2; REFERENCE 1.1) at ``--texels-per-mm`` (default 10: sigmas 0.8 to
27 texels), i.e. 18 single-channel blurs.

Tables:

1. each skinbake method / quality level: time of the whole stack, and error
   against the brute-force 2D convolution (:mod:`skinbake.diffusion.brute_force`)
   at sample texels away from the borders: RMS and max over maps 2-6 (sigma >= 2
   texels, sampled Gaussian) and over map 1 (sigma 0.8 texel, against the
   discrete Gaussian, skinbake's sub-texel treatment);
2. the alternatives a user would call, in the same run: OpenCV ``GaussianBlur``
   (``cv2``), ``scipy.ndimage.gaussian_filter``, ``skimage.filters.gaussian``
   (each 4 sigma truncation), with the same errors;
3. ratios: default level / OpenCV (target <= 0.3), stretch-corrected / uniform
   (target <= 2: a smoothly varying stretch map; its error against the brute
   force at the texels' local sigma is printed too), masked (real head chart mask
   when the shared asset is present, else synthetic charts) / uniform, and, when
   the head is present, the head's own stretch map (sliver triangles: 0.01 to
   tens of mm per texel in one chart) against a uniform one on its mask (both
   stretch ratios timed alternately with their uniform stack, best of at least 3
   runs each: on a shared machine a slow spell then falls on both), with
   the share of texels per pyramid level and the anisotropic texels, and at
   sizes up to ``--surface-max-size`` the head's accuracy per level
   (:func:`surface_accuracy`: against the full-resolution reference at every
   chart texel, and against the surface Gaussian, per map, with the
   shear-aware reference of :mod:`skinbake.diffusion.fir_sheared` beside them
   and the angles at which the head's U and V meet); cost
   against sigma (one blur at several sigmas); time per texel against size
   (linearity); peak memory (the process's peak RSS during the default stack,
   input included).

Before each size a child process touches and frees memory for 16 images, so
that no method pays a virtual machine's first-touch cost for the others
(``--no-warm-memory`` to skip). The full-resolution FIR methods (``fir``, ``fir_wide``: the reference
level) cost ~sigma per texel: at sizes above ``--fir-max-size`` they are
skipped (printed as such). ``--quick`` runs 64 and 128 px in a few seconds.
Timings on the shared 2-core development machine are noisy and pessimistic.
"""

from __future__ import annotations

import argparse
import math
import resource
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

PUBLISHED_VARIANCES_MM2 = (0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41)
TARGET_VS_OPENCV = 0.3
TARGET_STRETCH_VS_UNIFORM = 2.0
TARGET_PEAK_GIB = 3.0
HEAD = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "lee_perry_smith" / "LeePerrySmith.glb"
#: ``--sizes`` bounds (texels per side): room for the brute-force sample margins; a 16384^2 stack is 18 GiB.
MIN_SIZE, MAX_SIZE = 16, 16384


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=int, nargs="+", default=None,
                        help=f"image sizes N (N x N), {MIN_SIZE}..{MAX_SIZE} (default 1024 2048 4096)")
    parser.add_argument("--quick", action="store_true",
                        help="sizes 64 and 128, 8 samples, no head (smoke test; options given explicitly win)")
    parser.add_argument("--texels-per-mm", type=float, default=10.0, help="uniform texel density, > 0 (default 10)")
    parser.add_argument("--samples", type=int, default=None,
                        help="brute-force sample texels per map, >= 1 (default 64)")
    parser.add_argument("--repeat", type=int, default=2,
                        help="runs per timing (>= 1), the best reported (default 2: the first run of a configuration "
                             "pays this VM's first-touch cost for its fresh output pages; at least 5 below 2048)")
    parser.add_argument("--fir-max-size", type=int, default=2048,
                        help="largest size for the full-resolution FIR methods (fir, fir_wide), >= 1")
    parser.add_argument("--no-baselines", action="store_true", help="skip OpenCV, scipy and skimage")
    parser.add_argument("--slow-baselines-max-size", type=int, default=4096,
                        help="largest size for scipy.ndimage and skimage (slow), >= 1")
    parser.add_argument("--surface-max-size", type=int, default=1024,
                        help="largest size at which the head's stack is measured against the full-resolution "
                             "reference and the surface Gaussian, >= 1 (the reference costs ~sigma)")
    parser.add_argument("--no-warm-memory", action="store_true",
                        help="skip pre-touching memory in a child process (see _warm_memory)")
    parser.add_argument("--plot", type=Path, default=None, help="write a time-vs-size plot (PNG) here")


def _paired(fa: Callable[[], object], fb: Callable[[], object], rounds: int) -> tuple[float, float, object]:
    """(best time of ``fa``, best of ``fb``, ``fb``'s last result) over ``rounds`` alternating runs:
    a ratio of two timings taken side by side, so that a slow spell of a shared machine falls on
    both (timed apart, the same pair of stacks gave ratios from 1.7 to 2.1)."""
    ta = tb = np.inf
    out = None
    for _ in range(max(1, rounds)):
        out = None
        t0 = time.perf_counter()
        fa()
        ta = min(ta, time.perf_counter() - t0)
        t0 = time.perf_counter()
        out = fb()
        tb = min(tb, time.perf_counter() - t0)
    return ta, tb, out


def _best(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(max(1, repeat)):
        out = None  # the previous run's maps are freed first (peak memory: one stack at a time)
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _warm_memory(nbytes: int) -> None:
    """Have a child process touch ``nbytes`` of memory and exit.

    On a virtual machine the first touch of guest memory never used before
    traps to the host (measured here: ~0.5 s per 200 MB, 15x an ordinary page
    fault), so whichever method runs first on fresh memory pays for it. Pages
    touched and freed by the child are fast for every method timed after it;
    the child's memory does not count in this process's peak RSS.
    """
    import subprocess
    import sys

    code = f"import numpy as np; a = np.ones({int(nbytes)}, np.uint8); print(int(a[::4096].sum() > 0))"
    subprocess.run([sys.executable, "-c", code], check=False, capture_output=True)


def _reset_peak_rss() -> bool:
    """Reset the process's peak resident set size (Linux >= 4.0: ``5`` to /proc/self/clear_refs), so
    that the next :func:`_peak_rss_gib` measures one stack, not what earlier sizes left behind."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def _status_gib(field: str) -> float:
    """A memory field of /proc/self/status (``VmHWM``, ``VmRSS``) in GiB; NaN where /proc cannot tell."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) / 2**20  # KiB
    except OSError:
        pass
    return float("nan")


def _peak_rss_gib() -> float:
    """Peak resident memory since the last reset (VmHWM), else since the process started."""
    peak = _status_gib("VmHWM")
    if not math.isnan(peak):
        return peak
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # ru_maxrss is KiB on Linux


def _rss_gib() -> float:
    """Resident memory now (VmRSS; NaN where /proc cannot tell)."""
    return _status_gib("VmRSS")


def _sample_points(n: int, margin: int, count: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = margin, max(margin + 1, n - margin)
    return rng.integers(lo, hi, size=(count, 2))


def _edge_points(n: int, count: int, seed: int) -> np.ndarray:
    """``count`` texels on the image's four edges (row or column 0 or n - 1): a chart border where
    the normalised convolution has only half its window."""
    rng = np.random.default_rng(seed)
    along = rng.integers(0, n, size=count)
    side = rng.integers(0, 4, size=count)
    edge = np.where(side % 2 == 0, 0, n - 1)
    return np.where((side < 2)[:, None], np.stack([edge, along], 1), np.stack([along, edge], 1))


def _edge_rms(maps, img, sigmas_mm, stretch, mask, pts_by_map) -> float:
    """RMS error over maps 2..6 at the texels ``pts_by_map`` (:func:`_edge_points`) against the brute force."""
    from skinbake.diffusion.brute_force import brute_force_at

    errs = []
    for i, (m, s) in enumerate(zip(maps, sigmas_mm)):
        if i == 0:
            continue
        pts = pts_by_map[i]
        ref = brute_force_at(img, s, stretch, mask, pts, labels=np.ones(mask.shape, np.int32))
        errs.append((np.asarray(m, dtype=np.float64)[pts[:, 0], pts[:, 1]] - ref).reshape(-1))
    return float(np.sqrt(np.mean(np.concatenate(errs) ** 2)))


def _errors(maps, img, sigmas_mm, stretch, mask, pts_by_map) -> tuple[float, float, float, float]:
    """(rms, max) over maps 2..6 and (rms, max) of map 1 against the brute force."""
    from skinbake.diffusion.brute_force import brute_force_at

    errs_hi, errs_1 = [], []
    for i, (m, s) in enumerate(zip(maps, sigmas_mm)):
        pts = pts_by_map[i]
        ref = brute_force_at(img, s, stretch, mask, pts, labels=np.ones(mask.shape, np.int32))
        got = np.asarray(m, dtype=np.float64)[pts[:, 0], pts[:, 1]]
        (errs_1 if i == 0 else errs_hi).append((got - ref).reshape(-1))
    hi = np.concatenate(errs_hi)
    one = np.concatenate(errs_1)
    return (float(np.sqrt(np.mean(hi**2))), float(np.abs(hi).max()),
            float(np.sqrt(np.mean(one**2))), float(np.abs(one).max()))


def _varying_stretch(n: int, base: float) -> np.ndarray:
    """A smooth stretch field: U spacing 0.6x..1.4x and V 0.7x..1.3x of ``base`` across the image."""
    y, x = np.mgrid[0:n, 0:n] / max(n - 1, 1)
    su = base * (1.0 + 0.4 * np.sin(2 * np.pi * x) * np.cos(np.pi * y))
    sv = base * (1.0 + 0.3 * np.cos(2 * np.pi * y + 1.0))
    return np.stack([su, sv], axis=-1).astype(np.float32)


def _head_stretch(n: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The Lee Perry-Smith head's stretch map (mm per texel) and chart mask at n x n, if the asset is there."""
    if not HEAD.is_file():
        return None
    try:
        from skinbake.diffusion.stretch import stretch_map
        from skinbake.io.meshes import load_mesh

        sm = stretch_map(load_mesh(HEAD, 50.35), n, n)
        return sm.stretch_mm_per_texel, sm.mask
    except Exception:  # noqa: BLE001 - the row is left out
        return None


#: :func:`surface_accuracy`'s name for the shear-aware reference (:mod:`skinbake.diffusion.fir_sheared`).
SHEARED = "shear-aware reference"

#: Narrowest local sigma (texels) of a texel measured against the surface Gaussian (:func:`surface_accuracy`).
MIN_SURFACE_SIGMA = 3.0


def surface_accuracy(mesh, n: int, samples: int, seed: int = 0) -> dict:
    """The six-map stack on ``mesh``'s own stretch map at ``n`` x ``n`` (white noise in [0, 1]): per
    quality level, the RMS over maps 2-6 against the full-resolution reference level (every texel
    of the mask) and against the surface Gaussian
    (:func:`~skinbake.diffusion.brute_force.surface_brute_force_at`, at ``samples`` texels per map
    whose local sigma is at least :data:`MIN_SURFACE_SIGMA` texels along both axes), and the angle
    between the U and V directions on the surface (percentiles over the mask's texels: 90 degrees
    where the layout has no shear). The reference level's error against the
    surface is the texture-space model's own (per-axis stretch, no shear); a level's error
    against the reference is its implementation's. The shear-aware reference
    (``blur_stack`` at :data:`~skinbake.diffusion.SHEARED_QUALITY`, :data:`SHEARED`) is measured the same way:
    against the reference, how much the shear changes the maps."""
    from skinbake.diffusion.blur import QUALITY_LEVELS, blur_stack
    from skinbake.diffusion.brute_force import surface_brute_force_at
    from skinbake.diffusion import SHEARED_QUALITY
    from skinbake.diffusion.fir_sheared import mesh_shear
    from skinbake.diffusion.stretch import stretch_map
    from skinbake.texture.raster import rasterize_uv

    sm = stretch_map(mesh, n, n)
    st, m, area = sm.stretch_mm_per_texel, sm.mask, sm.area_mm2_per_texel
    pos = rasterize_uv(mesh.corner_uv, n, n).interpolate(mesh.corner_positions_mm)
    mu, spt, labels = mesh_shear(mesh, m, sm.face)
    su, sv = st[..., 0][m].astype(np.float64), st[..., 1][m].astype(np.float64)
    angle = sm.uv_angles_deg()
    img = np.random.default_rng(seed).random((n, n, 3), dtype=np.float32)
    levels = ("reference", "draft", "default", "high", SHEARED)
    stacks = {q: blur_stack(img, PUBLISHED_VARIANCES_MM2, st, m, quality=QUALITY_LEVELS[q]) for q in levels[:-1]}
    stacks[SHEARED] = [img] + blur_stack(img, PUBLISHED_VARIANCES_MM2[1:], st, m, quality=SHEARED_QUALITY,
                                         shear=(mu, spt, labels))  # (map 1 is not measured)
    ys, xs = np.nonzero(m)
    rng = np.random.default_rng(seed + 1)
    maps = range(1, len(PUBLISHED_VARIANCES_MM2))
    vs_ref = {q: [] for q in levels}
    vs_surf = {q: [[] for _ in maps] for q in levels}  # per map, the errors at its sample texels
    used = 0
    for i in maps:
        s = float(np.sqrt(PUBLISHED_VARIANCES_MM2[i]))
        for q in levels:
            vs_ref[q].append((stacks[q][i][m] - stacks["reference"][i][m]).astype(np.float64).reshape(-1))
        # texels whose kernel spans >= MIN_SURFACE_SIGMA texels along both axes (a sum over texel centres
        # is the surface integral there; a sub-texel kernel is the discrete Gaussian's business)
        wide = np.flatnonzero(s / np.maximum(su, sv) >= MIN_SURFACE_SIGMA)
        pick = rng.choice(wide, size=min(samples, len(wide)), replace=False)
        for y, x in zip(ys[pick], xs[pick]):
            a, b = float(st[y, x, 0]), float(st[y, x, 1])
            # offsets within 4 sigma on the surface: |J d| >= |d| area / |J|_F (the smallest singular value)
            r = int(np.ceil(4.0 * s * np.hypot(a, b) / max(float(area[y, x]), 1e-30)))
            val = np.full((1, 3), np.nan)
            while r <= 256 and np.isnan(val).any():
                val = surface_brute_force_at(img, s, pos, area, labels, np.array([[y, x]]), radius_texels=r)
                r *= 2
            if np.isnan(val).any():  # (a kernel wider than 256 texels: left out)
                continue
            used += 1
            for q in levels:
                vs_surf[q][i - 1].append(stacks[q][i][y, x].astype(np.float64) - val[0])

    def rms(errors: list) -> float:
        return float(np.sqrt(np.mean(np.square(errors)))) if len(errors) else float("nan")

    return {"rms_vs_reference": {q: rms(np.concatenate(vs_ref[q])) for q in levels},
            "rms_vs_surface": {q: rms([e for per in vs_surf[q] for e in per]) for q in levels},
            "rms_vs_surface_maps_2_6": {q: [rms(per) for per in vs_surf[q]] for q in levels},
            "surface_texels": used,
            "angle_p5_p25_p50_deg": [float(v) for v in np.percentile(angle, [5, 25, 50])] if angle.size
            else [float("nan")] * 3,
            "texels_below_60_deg": float((angle < 60.0).mean()) if angle.size else 0.0}


def _print_surface_accuracy(n: int, samples: int, res: dict) -> None:
    """:func:`surface_accuracy` of the head at ``n``, printed and kept in ``res``."""
    from skinbake.io.meshes import load_mesh

    acc = surface_accuracy(load_mesh(HEAD, 50.35), n, samples)
    p5, p25, p50 = acc["angle_p5_p25_p50_deg"]
    print(f"{'':<34}   head accuracy, maps 2-6 RMS (white noise in [0, 1]): each level against the reference "
          f"level at every texel | against the surface Gaussian (3D distance) at {acc['surface_texels']} texels")
    for q, e in acc["rms_vs_reference"].items():
        maps = " ".join(f"{x:.1e}" for x in acc["rms_vs_surface_maps_2_6"][q])
        print(f"{'':<34}     {q:<22}{e:>10.1e} |{acc['rms_vs_surface'][q]:>10.1e}   (maps 2-6: {maps})")
    print(f"{'':<34}   (U and V meet at p5 / p25 / median {p5:.0f} / {p25:.0f} / {p50:.0f} degrees on the surface, "
          f"{100 * acc['texels_below_60_deg']:.0f} % of texels below 60: the per-axis stretch model does not "
          "represent that shear, which the surface column measures)")
    res["head_rms_vs_reference"] = acc["rms_vs_reference"]["default"]
    res["head_rms_vs_surface"] = acc["rms_vs_surface"]["default"]
    res["head_sheared_rms_vs_surface"] = acc["rms_vs_surface"][SHEARED]


def _chart_mask(n: int, head: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, str]:
    """The head's chart mask (``head``: :func:`_head_stretch`), else synthetic charts."""
    if head is not None:
        return head[1], "Lee Perry-Smith head charts"
    yy, xx = np.mgrid[0:n, 0:n] / n
    m = ((xx - 0.3) ** 2 + (yy - 0.35) ** 2 < 0.25**2) | ((xx > 0.6) & (xx < 0.95) & (yy > 0.1) & (yy < 0.9))
    return m, "synthetic charts (disc + rectangle)"


def _check_options(args: argparse.Namespace) -> None:
    """Raise :class:`~skinbake.errors.ParameterError` naming the first numeric option out of range."""
    from skinbake.errors import check_number

    for n in args.sizes or ():
        check_number("--sizes", n, minimum=MIN_SIZE, maximum=MAX_SIZE, integer=True, unit="texels")
    check_number("--texels-per-mm", args.texels_per_mm, above=0.0)
    if args.samples is not None:
        check_number("--samples", args.samples, minimum=1, integer=True)
    check_number("--repeat", args.repeat, minimum=1, integer=True)
    check_number("--fir-max-size", args.fir_max_size, minimum=1, integer=True, unit="texels")
    check_number("--slow-baselines-max-size", args.slow_baselines_max_size, minimum=1, integer=True, unit="texels")
    check_number("--surface-max-size", args.surface_max_size, minimum=1, integer=True, unit="texels")


def run(args: argparse.Namespace) -> int:
    import cv2

    from skinbake.diffusion.blur import METHODS, QUALITY_LEVELS, blur_mm, blur_stack
    from skinbake.io.atomic import make_folder, write_atomic
    from skinbake.runtime import memory_state, memory_summary, release_free_memory

    _check_options(args)
    if args.plot is not None:  # a plot path that cannot be written fails now, not after the runs
        make_folder(args.plot.parent, f"the folder of the plot {args.plot.name}")
    # options given explicitly win over --quick's
    sizes = sorted(args.sizes) if args.sizes is not None else ([64, 128] if args.quick else [1024, 2048, 4096])
    samples = args.samples if args.samples is not None else (8 if args.quick else 64)
    tpm = args.texels_per_mm
    spacing = 1.0 / tpm
    sigmas_mm = np.sqrt(PUBLISHED_VARIANCES_MM2)
    level_of = {m: q for q, m in QUALITY_LEVELS.items()}
    methods = [QUALITY_LEVELS[q] for q in ("draft", "default", "high", "reference")]
    methods += [m for m in METHODS if m not in methods]

    t0 = time.perf_counter()
    for size in (32, 512):  # serial and parallel drivers
        tiny = np.random.default_rng(0).random((size, size, 3)).astype(np.float32)
        tst = np.full((size, size, 2), spacing, np.float32)
        for m in methods:
            if m == "fft":
                continue
            for s in (0.05, 0.5, 2.0):  # sub-texel FIR, recursive, pyramid (20 texels)
                blur_mm(tiny, s, tst, np.ones((size, size), bool), quality=m)
                blur_mm(tiny, s, _varying_stretch(size, spacing), np.ones((size, size), bool), quality=m)
                blur_mm(tiny, s, tst, np.tri(size, dtype=bool), quality=m)
    warm = time.perf_counter() - t0
    print(f"skinbake bench blur: RGB float32 white noise, six published Gaussians at {tpm:g} texels/mm "
          f"(sigma {sigmas_mm[0] * tpm:.2f} .. {sigmas_mm[-1] * tpm:.1f} texels), 18 single-channel blurs per stack")
    print(f"(numba compile / cache load on 32x32 and 512x512 first: {warm:.2f} s, not counted)")
    print(f"({memory_summary(memory_state())}; skinbake bench memory times a fresh process)")
    print("errors vs brute-force 2D convolution at sample texels >= 4 sigma from borders, signal range 1;")
    print("  maps 2-6: sampled Gaussian; map 1 (sub-texel): discrete Gaussian (Lindeberg 1990), skinbake's treatment;")
    print("  rms edge: maps 2-6 at texels on the image's edges (a chart border: the normalised convolution's half window)")
    print()
    results: dict[int, dict[str, float]] = {}
    summary_rows = []
    for n in sizes:
        # small stacks take tens of ms, where one slow spell of the shared machine is a large part
        rep = args.repeat if n >= 2048 else max(args.repeat, 5)
        if not args.no_warm_memory:
            _warm_memory(16 * n * n * 3 * 4)  # 16 RGB float32 images' worth
        rng = np.random.default_rng(n)
        img = rng.random((n, n, 3), dtype=np.float32)
        st = np.full((n, n, 2), spacing, np.float32)
        full = np.ones((n, n), bool)
        margin = int(np.ceil(4 * sigmas_mm * tpm).max()) + 1
        pts = [_sample_points(n, min(int(np.ceil(4 * s * tpm)) + 1, n // 2 - 1), samples, seed=i)
               for i, s in enumerate(sigmas_mm)]
        edge_pts = [_edge_points(n, samples, seed=20 + i) for i in range(len(sigmas_mm))]
        res: dict[str, float] = {}
        rows = []
        print(f"== {n} x {n} ({n * n / 1e6:.1f} Mtexel), border margin up to {margin} texels")
        print(f"{'method':<34}{'seconds':>9}{'rms 2-6':>10}{'max 2-6':>10}{'rms 1':>10}{'max 1':>10}"
              f"{'rms edge':>10}")
        for m in methods:
            label = f"{m} ({level_of[m]})" if m in level_of else m
            if METHODS[m].cost_grows_with_sigma and n > args.fir_max_size:
                print(f"{label:<34}{'skipped (cost ~ sigma; --fir-max-size)':>49}")
                continue
            if m == QUALITY_LEVELS["default"]:
                release_free_memory()  # what the process kept of earlier runs (skinbake.runtime) is not the stack's
                _reset_peak_rss()
                res["rss_before_gib"] = _rss_gib()
            sec, maps = _best(lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, st, full, quality=m), rep)
            if m == QUALITY_LEVELS["default"]:
                res["peak_rss_gib"] = _peak_rss_gib()
            e = _errors(maps, img, sigmas_mm, st, full, pts)
            edge = _edge_rms(maps, img, sigmas_mm, st, full, edge_pts)
            del maps
            res[m] = sec
            res[f"{m}_edge_rms"] = edge
            rows.append((label, sec, *e))
            print(f"{label:<34}{sec:>9.3f}{e[0]:>10.1e}{e[1]:>10.1e}{e[2]:>10.1e}{e[3]:>10.1e}{edge:>10.1e}",
                  flush=True)
        default = QUALITY_LEVELS["default"]
        sec_inc, maps = _best(lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, st, full, quality=default,
                                                 incremental=True), rep)
        e = _errors(maps, img, sigmas_mm, st, full, pts)
        del maps
        res["incremental"] = sec_inc
        print(f"{default + ' incremental':<34}{sec_inc:>9.3f}{e[0]:>10.1e}{e[1]:>10.1e}{e[2]:>10.1e}{e[3]:>10.1e}")
        # stretch-corrected and masked versions of the default level
        vst = _varying_stretch(n, spacing)
        sec_vu, sec_v, maps = _paired(lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, st, full, quality=default),
                                      lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, vst, full, quality=default),
                                      max(3, rep))
        # margins for the densest texels of the field (0.6x the base spacing)
        pts_v = [_sample_points(n, min(int(np.ceil(4 * s * tpm / 0.6)) + 1, n // 2 - 1), samples, seed=10 + i)
                 for i, s in enumerate(sigmas_mm)]
        e_v = _errors(maps, img, sigmas_mm, vst, full, pts_v)
        del maps
        res["stretch"], res["stretch_uniform"] = sec_v, sec_vu
        head = None if args.quick else _head_stretch(n)  # loaded and rasterised once per size
        mask, mask_name = _chart_mask(n, head)
        sec_m, maps = _best(lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, st, mask, quality=default), rep)
        res["masked"] = sec_m
        maps = None
        print(f"{default + ' stretch-corrected':<34}{sec_v:>9.3f}{e_v[0]:>10.1e}{e_v[1]:>10.1e}{e_v[2]:>10.1e}"
              f"{e_v[3]:>10.1e}   (smooth stretch field 0.6x..1.4x; uniform, timed alternately: {sec_vu:.3f} s)")
        print(f"{default + ' masked':<34}{sec_m:>9.3f}   ({mask_name}, {mask.mean() * 100:.0f} % of texels)")
        if head is not None:
            hst, hmask = head
            inside = hst[hmask]
            med = float(np.median(inside))
            uni = np.full_like(hst, med)
            stats: list = []
            sec_hu, sec_hr, maps = _paired(
                lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, uni, hmask, quality=default),
                lambda: blur_stack(img, PUBLISHED_VARIANCES_MM2, hst, hmask, quality=default, stats=stats),
                max(3, rep))
            res["head_uniform"], res["head_stretch"] = sec_hu, sec_hr
            maps = hst = hmask = uni = head = None  # nothing of this size outlives it
            last = stats[-len(PUBLISHED_VARIANCES_MM2):]
            prom = sum(g[2] for m in last for g in m)
            cap = sum(g[3] for m in last for g in m)
            per_map = ["/".join(str(int(c)) for c in (g[1] * 100 // max(1, g[1].sum()))) for m in last for g in m]
            print(f"{default + ' head, uniform stretch':<34}{sec_hu:>9.3f}   (head mask, median {med:.3f} mm/texel)")
            print(f"{default + ' head, its stretch map':<34}{sec_hr:>9.3f}   (mm/texel p1 {np.percentile(inside, 1):.3f}"
                  f", p99 {np.percentile(inside, 99):.3f}, range {inside.min():.3g}..{inside.max():.3g})")
            print(f"{'':<34}   % of texels per pyramid level D=1/2/4/8/16, maps with per-texel levels: "
                  f"{' '.join(per_map) or 'none'}; anisotropic texels promoted {prom}, capped {cap}")
            if n <= args.surface_max_size:
                _print_surface_accuracy(n, samples, res)
        if not args.no_baselines:
            def cv2_stack():
                return [cv2.GaussianBlur(img, (0, 0), float(s * tpm), borderType=cv2.BORDER_REFLECT)
                        for s in sigmas_mm]

            base = [("opencv GaussianBlur", cv2_stack)]
            if n <= args.slow_baselines_max_size:
                from scipy import ndimage
                from skimage.filters import gaussian

                base.append(("scipy.ndimage.gaussian_filter", lambda: [
                    ndimage.gaussian_filter(img, (s * tpm, s * tpm, 0), truncate=4.0, mode="reflect")
                    for s in sigmas_mm]))
                base.append(("skimage.filters.gaussian", lambda: [
                    gaussian(img, sigma=s * tpm, channel_axis=-1, truncate=4.0, mode="reflect",
                             preserve_range=True) for s in sigmas_mm]))
            for label, fn in base:
                sec, maps = _best(fn, rep)
                e = _errors(maps, img, sigmas_mm, st, full, pts)
                del maps
                res[label] = sec
                print(f"{label:<34}{sec:>9.3f}{e[0]:>10.1e}{e[1]:>10.1e}{e[2]:>10.1e}{e[3]:>10.1e}", flush=True)
        results[n] = res
        summary_rows.append(n)
        print()
    # sigma independence at the smallest size
    n0 = sizes[0]
    img0 = np.random.default_rng(0).random((n0, n0, 3), dtype=np.float32)
    st0 = np.full((n0, n0, 2), spacing, np.float32)
    print(f"cost vs sigma ({QUALITY_LEVELS['default']}, one RGB blur, {n0} x {n0}):")
    for s_tex in (2.0, 4.0, 8.0, 16.0, 32.0, 64.0):
        sec, _ = _best(lambda: blur_mm(img0, s_tex * spacing, st0, np.ones((n0, n0), bool)), max(2, args.repeat))
        print(f"  sigma {s_tex:>5.1f} texels: {sec:.4f} s")
    print()
    default = QUALITY_LEVELS["default"]
    print("ratios (same run):")
    for n in sizes:
        r = results[n]
        parts = []
        if "opencv GaussianBlur" in r:
            ratio = r[default] / r["opencv GaussianBlur"]
            ok = "met" if ratio <= TARGET_VS_OPENCV else "NOT met"
            parts.append(f"default/opencv {ratio:.2f} (target <= {TARGET_VS_OPENCV}: {ok})")
            for label in ("scipy.ndimage.gaussian_filter", "skimage.filters.gaussian"):
                if label in r:
                    parts.append(f"{label.split('.')[0]}/default {r[label] / r[default]:.1f}x")
        ratio_s = r["stretch"] / r["stretch_uniform"]  # timed side by side (_paired)
        parts.append(f"stretch/uniform {ratio_s:.2f} (target <= {TARGET_STRETCH_VS_UNIFORM}: "
                     f"{'met' if ratio_s <= TARGET_STRETCH_VS_UNIFORM else 'NOT met'})")
        parts.append(f"masked/uniform {r['masked'] / r[default]:.2f}")
        if "head_stretch" in r:
            parts.append(f"head: its stretch map / uniform {r['head_stretch'] / r['head_uniform']:.2f}")
        parts.append(f"incremental/direct {r['incremental'] / r[default]:.2f}")
        print(f"  {n}: " + "; ".join(parts))
    print("time per texel of the default stack (linear in texel count if constant):")
    for n in sizes:
        print(f"  {n}: {results[n][default] / (n * n) * 1e9:.1f} ns/texel")
    big = sizes[-1]
    peak = results[big].get("peak_rss_gib", float("nan"))
    before = results[big].get("rss_before_gib", float("nan"))
    print(f"peak memory (process peak RSS during the default stack at {big}, input included): {peak:.2f} GiB "
          f"(target < {TARGET_PEAK_GIB:g} GiB at 4096: {'met' if peak < TARGET_PEAK_GIB else 'NOT met'}; "
          f"{before:.2f} GiB resident when it started: the input, this benchmark's own arrays and the "
          "runtime; `skinbake bench memory` measures a fresh process)")
    print("(timings on a shared machine are noisy; the targets are stated for an idle 2-core machine)")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for key in [*methods, "opencv GaussianBlur", "scipy.ndimage.gaussian_filter", "skimage.filters.gaussian"]:
            xs = [n for n in sizes if key in results[n]]
            if xs:
                ax.loglog([n * n for n in xs], [results[n][key] for n in xs], "o-", label=key)
        ax.set_xlabel("texels")
        ax.set_ylabel("seconds (six-map RGB stack)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        write_atomic(args.plot, lambda tmp: fig.savefig(tmp, dpi=120))
        print(f"plot: {args.plot}")
    return 0
