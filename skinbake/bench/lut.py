"""Pre-integrated LUTs: every quality level's time and error against a converged reference.

For each LUT (curvature, shadow penumbra) and each quality level: wall time
(best of ``--repeat`` round-robin runs) and the max and RMS error against a reference
computed a different way (adaptive Gauss-Kronrod on the integral as written,
:mod:`skinbake.lut.reference`) on ``--reference-rows`` evenly spaced rows
(all columns; first and last rows included; 0 = every row). In the same run,
the straightforward vectorised numpy implementation (midpoint rule over arc
length, FaceWorks' 200 samples and 10x that) is timed and its error measured;
the ratios are printed. A plot of error versus time is written to ``--plot``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

TARGET_ERROR = 1e-4
#: ``--size`` bounds per dimension (texels), those of the ``[lut]`` and ``[penumbra]`` sizes.
MIN_SIZE, MAX_SIZE = 1, 16384


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="small sizes (a few seconds): 16x16, 3 reference rows, 1 run (options given explicitly win)")
    p.add_argument("--size", nargs=2, type=int, default=None, metavar=("W", "H"),
                   help=f"LUT size, {MIN_SIZE}..{MAX_SIZE} each (default 256 256)")
    p.add_argument("--profile", default="sum_of_gaussians", help="MODEL or MODEL:PRESET (default sum_of_gaussians)")
    p.add_argument("--kind", choices=("both", "curvature", "penumbra"), default="both")
    p.add_argument("--reference-rows", type=int, default=None,
                   help="rows checked against the reference, 0 = every row (default 32)")
    p.add_argument("--repeat", type=int, default=None,
                   help="timing runs per level (>= 1), round-robin, best is kept (default 7)")
    p.add_argument("--plot", type=Path, default=Path("bench_lut.png"), help="plot file (default bench_lut.png)")
    p.add_argument("--no-plot", action="store_true", help="do not write the plot")


def _best_time(fn, repeat: int) -> tuple[float, float, np.ndarray]:
    """Best wall time and best CPU time (this process) of ``repeat`` runs, and the last result.

    CPU time is printed too: on a loaded machine it moves far less than wall time."""
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, out


def _rows(h: int, n: int) -> np.ndarray:
    if n <= 0 or n >= h:
        return np.arange(h)
    return np.unique(np.round(np.linspace(0, h - 1, n)).astype(int))


def _bench_kind(kind: str, profile, size: tuple[int, int], ref_rows: int, repeat: int) -> list[dict]:
    from skinbake.lut import QUALITY_LEVELS, curvature_lut_axes, penumbra_lut_axes
    from skinbake.lut import preintegrate_penumbra, preintegrate_ring
    from skinbake.lut import reference as ref

    if kind == "curvature":
        u_ax, v_ax = curvature_lut_axes(size)
        fast = lambda q: preintegrate_ring(profile, u_ax, v_ax, quality=q)                  # noqa: E731
        naive = lambda n: ref.ring_midpoint_numpy(profile, u_ax, v_ax, samples=n)          # noqa: E731
        rows = _rows(v_ax.size, ref_rows)
        t0 = time.perf_counter()
        truth = ref.ring_reference(profile, u_ax, v_ax[rows])
    else:
        u_ax, v_ax = penumbra_lut_axes(size)
        fast = lambda q: preintegrate_penumbra(profile, u_ax, v_ax, quality=q)              # noqa: E731
        naive = lambda n: ref.penumbra_midpoint_numpy(profile, u_ax, v_ax, samples=n, sharpening=10.0)  # noqa: E731
        rows = _rows(v_ax.size, ref_rows)
        t0 = time.perf_counter()
        truth = ref.penumbra_reference(profile, u_ax, v_ax[rows], sharpening=10.0)
    t_ref = time.perf_counter() - t0
    out = []
    # round-robin over the levels so that load from other processes hits them alike; best time kept
    best = {name: np.inf for name in QUALITY_LEVELS}
    best_cpu = dict(best)
    luts = {}
    for _ in range(repeat):
        for name in QUALITY_LEVELS:
            t, c, luts[name] = _best_time(lambda: fast(name), 1)
            best[name], best_cpu[name] = min(best[name], t), min(best_cpu[name], c)
    for name in QUALITY_LEVELS:
        err = np.abs(luts[name][rows] - truth)
        out.append({"kind": kind, "method": name, "seconds": best[name], "cpu": best_cpu[name],
                    "max": float(err.max()), "rms": float(np.sqrt(np.mean(err**2)))})
    for n in (200, 2000):
        t, c, lut = _best_time(lambda: naive(n), max(1, repeat // 2) if n == 200 else 1)
        err = np.abs(lut[rows] - truth)
        out.append({"kind": kind, "method": f"numpy midpoint {n}", "seconds": t, "cpu": c, "max": float(err.max()),
                    "rms": float(np.sqrt(np.mean(err**2)))})
    out.append({"kind": kind, "method": f"reference (adaptive GK21, {rows.size} rows)", "seconds": t_ref,
                "cpu": float("nan"), "max": 0.0, "rms": 0.0})
    return out


def run(args: argparse.Namespace) -> int:
    from skinbake.errors import ParameterError, UsageError, check_number
    from skinbake.io.atomic import make_folder
    from skinbake.lut import DEFAULT_QUALITY, QUALITY_LEVELS
    from skinbake.profiles import make_profile, parse_profile_name

    # options given explicitly win over --quick's, and are checked before any work
    if args.size is not None:
        for value in args.size:
            check_number("--size", value, minimum=MIN_SIZE, maximum=MAX_SIZE, integer=True, unit="texels")
    if args.reference_rows is not None:
        check_number("--reference-rows", args.reference_rows, minimum=0, integer=True)
    if args.repeat is not None:
        check_number("--repeat", args.repeat, minimum=1, integer=True)
    try:
        profile = make_profile(parse_profile_name(args.profile))
    except ParameterError as exc:
        raise UsageError(f"--profile: {exc}") from None
    if not args.no_plot:  # a plot path that cannot be written fails now, not after the runs
        make_folder(args.plot.parent, f"the folder of the plot {args.plot.name}")
    size = tuple(args.size) if args.size else ((16, 16) if args.quick else (256, 256))
    ref_rows = args.reference_rows if args.reference_rows is not None else (3 if args.quick else 32)
    repeat = args.repeat if args.repeat is not None else (1 if args.quick else 7)
    kinds = ("curvature", "penumbra") if args.kind == "both" else (args.kind,)
    print(f"skinbake bench lut: profile {args.profile}, size {size[0]}x{size[1]}, error on {ref_rows or 'all'} rows "
          f"x {size[0]} columns vs adaptive quadrature; time = best of {repeat}")
    results: list[dict] = []
    for kind in kinds:
        rows = _bench_kind(kind, profile, size, ref_rows, repeat)
        results += rows
        print(f"\n{kind} LUT")
        print(f"{'method':<40} {'wall s':>9} {'cpu s':>9} {'max error':>10} {'rms error':>10}")
        for r in rows:
            cpu = "" if np.isnan(r["cpu"]) else f"{r['cpu']:.4f}"
            print(f"{r['method']:<40} {r['seconds']:>9.4f} {cpu:>9} {r['max']:>10.2e} {r['rms']:>10.2e}")
        levels = [r for r in rows if r["method"] in QUALITY_LEVELS]
        passing = [r for r in levels if r["max"] < TARGET_ERROR]
        # levels are declared from cheapest to dearest: the first that passes is the cheapest
        cheapest = passing[0]["method"] if passing else None
        dflt = next(r for r in rows if r["method"] == DEFAULT_QUALITY)
        naive = next(r for r in rows if r["method"] == "numpy midpoint 200")
        fine = next(r for r in rows if r["method"] == "numpy midpoint 2000")
        print(f"cheapest level with max error < {TARGET_ERROR:g}: {cheapest} (default is {DEFAULT_QUALITY!r})")
        for other in (naive, fine):
            print(f"default vs {other['method']}: wall time ratio {dflt['seconds'] / other['seconds']:.3f} "
                  f"({other['seconds'] / dflt['seconds']:.1f}x faster; cpu {other['cpu'] / dflt['cpu']:.1f}x), "
                  f"max error ratio {dflt['max'] / max(other['max'], 1e-300):.2e}")
        print(f"default {size[0]}x{size[1]}: {dflt['seconds']:.4f} s wall, {dflt['cpu']:.4f} s cpu "
              f"(target < 0.1 s at 256x256)")
    if not args.no_plot:
        _plot(results, args.plot, size, args.profile)
        print(f"\nplot: {args.plot}")
    return 0


def _plot(results: list[dict], path: Path, size, profile_name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = sorted({r["kind"] for r in results})
    fig, axes = plt.subplots(1, len(kinds), figsize=(6 * len(kinds), 4.5), squeeze=False)
    for ax, kind in zip(axes[0], kinds):
        for r in results:
            if r["kind"] != kind or r["method"].startswith("reference ("):
                continue
            style = "o" if "numpy" not in r["method"] else "s"
            ax.loglog(r["seconds"], max(r["max"], 1e-17), style, label=f"{r['method']} (max)")
            ax.loglog(r["seconds"], max(r["rms"], 1e-17), "x", color=ax.lines[-1].get_color())
        ax.axhline(TARGET_ERROR, color="grey", ls="--", lw=1)
        ax.set_title(f"{kind} LUT {size[0]}x{size[1]}, {profile_name}")
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("error vs adaptive reference (o/s max, x rms)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    from skinbake.io.atomic import write_atomic

    write_atomic(Path(path), lambda tmp: fig.savefig(tmp, dpi=110))  # (makes its folder: make_folder)
    plt.close(fig)
