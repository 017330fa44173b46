"""Detail normal blending: every method on a SIZE x SIZE pair (default 4096), time and accuracy.

Times :func:`skinbake.normals.blend.blend_normals` (numba, fused per texel:
normalise inputs, strength, blend, normalise, mask) for each of the seven
methods, best of ``--repeats``, against the alternative a user would write: the
same formula in plain numpy on float32 arrays (``BlendMethod.reference``, which
also skips input normalisation and the guards). Target: each method under 1 s at
4096 x 4096 on 2 cores; the table reports wall and CPU seconds, since the CPU time
(summed over threads) is what contention on a shared machine does not inflate.
Accuracy columns come from the synthetic comparison
(:func:`skinbake.normals.compare.compare_synthetic`) at 512 x 512.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

#: ``--size`` / ``--numpy-size`` bounds (texels per side), those of ``skinbake compare-normals --size``.
MIN_SIZE, MAX_SIZE = 8, 8192


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--size", type=int, default=None,
                   help=f"texels per side of the timed pair, {MIN_SIZE}..{MAX_SIZE} (default 4096)")
    p.add_argument("--numpy-size", type=int, default=None,
                   help=f"texels per side for the numpy baseline, {MIN_SIZE}..{MAX_SIZE} (default 2048; at most "
                        "--size; memory-hungry; timed per megapixel)")
    p.add_argument("--repeats", type=int, default=None, help="best of this many runs, >= 1 (default 3)")
    p.add_argument("--quick", action="store_true",
                   help="small sizes (256), best of 5 (milliseconds each): a smoke run (options given explicitly win)")


def _pair(size: int) -> tuple[np.ndarray, np.ndarray]:
    """A size x size float32 pair: the 512-texel synthetic fields, tiled."""
    from skinbake.normals.compare import synthetic_pair

    tile = min(size, 512)
    pair = synthetic_pair(tile)
    reps = -(-size // tile)
    base = np.tile(pair.base.astype(np.float32), (reps, reps, 1))[:size, :size]
    detail = np.tile(pair.detail.astype(np.float32), (reps, reps, 1))[:size, :size]
    return np.ascontiguousarray(base), np.ascontiguousarray(detail)


def _best(fn, repeats: int) -> tuple[float, float]:
    """(best wall seconds, best CPU seconds summed over threads) over ``repeats`` calls."""
    best = np.inf
    best_cpu = np.inf
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return float(best), float(best_cpu)


def run(args: argparse.Namespace) -> int:
    import numba

    from skinbake.normals.blend import BLEND_METHODS, blend_normals
    from skinbake.normals.compare import compare_synthetic
    from skinbake.normals.tiling import tile_detail

    from skinbake.errors import check_number

    for option, value in (("--size", args.size), ("--numpy-size", args.numpy_size)):
        if value is not None:
            check_number(option, value, minimum=MIN_SIZE, maximum=MAX_SIZE, integer=True, unit="texels")
    if args.repeats is not None:
        check_number("--repeats", args.repeats, minimum=1, integer=True)
    # options given explicitly win over --quick's
    size = args.size if args.size is not None else (256 if args.quick else 4096)
    np_size = min(size, args.numpy_size if args.numpy_size is not None else (256 if args.quick else 2048))
    # (--quick: a 256^2 call takes milliseconds, and one timing extrapolated 256x to 4096^2 flipped the
    # '< 1 s' verdict under load from run to run: best of 5 of them)
    repeats = args.repeats if args.repeats is not None else (5 if args.quick else 3)
    base, detail = _pair(size)
    nb, nd = base[:np_size, :np_size], detail[:np_size, :np_size]
    mp = size * size / 1e6
    np_mp = np_size * np_size / 1e6
    accuracy = {m.name: m.errors for m in compare_synthetic(128 if args.quick else 512).methods}
    print(f"detail normal blending, {size}x{size} pair ({mp:.1f} MP), numba threads {numba.get_num_threads()}, "
          f"best of {repeats}; numpy baseline on {np_size}x{np_size}")
    print("wall timings on a shared machine are noisy and pessimistic; 'cpu s' is CPU time summed over")
    print("threads, which contention does not inflate: '< 1 s' holds when even the CPU time, i.e. the")
    print("wall time on ONE idle core, is under 1 s at 4096 x 4096 (on 2 idle cores wall is about cpu / 2)")
    print(f"{'method':<19} {'wall s':>8} {'cpu s':>6} {'ms/MP':>7} {'numpy ms/MP':>12} {'speed-up':>9} {'< 1 s':>6}"
          f" {'mean err vs height':>19} {'mean err vs rotation':>21}")
    for name, method in BLEND_METHODS.items():
        blend_normals(base[:2, :2], detail[:2, :2], name)  # compile / load from cache
        t, cpu = _best(lambda: blend_normals(base, detail, name), repeats)
        t_np, _ = _best(lambda: method.reference(nb, nd), repeats)
        e = accuracy[name]
        print(f"{name:<19} {t:>8.3f} {cpu:>6.2f} {1000 * t / mp:>7.1f} {1000 * t_np / np_mp:>12.1f}"
              f" {(t_np / np_mp) / (t / mp):>8.1f}x {'yes' if cpu * (4096 * 4096 / 1e6) / mp < 1.0 else 'NO':>6}"
              f" {e['height']['mean_deg']:>17.3g} deg {e['rotation']['mean_deg']:>17.3g} deg")
    tile_detail(detail[:8, :8], 8.0, (16, 16))
    src = detail[: max(1, size // 8), : max(1, size // 8)]
    t, cpu = _best(lambda: tile_detail(src, 8.0, (size, size)), repeats)
    print(f"{'(tile_detail x8)':<19} {t:>8.3f} {cpu:>6.2f} {1000 * t / mp:>7.1f}")
    print("'< 1 s' extrapolates the measured CPU time to 4096 x 4096 when --size is smaller; ms/MP and the")
    print("speed-up over numpy are wall-time figures")
    return 0
