"""Report figures drawn with matplotlib (Agg backend): LUTs with labelled axes,
profile curves with their fit, the curvature histogram against the LUT range,
accuracy-versus-time plots, pass timings. Each function writes one PNG and
returns nothing; inputs are plain arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

CHANNEL_COLORS = ("#d62728", "#2ca02c", "#1f77b4")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _layout(fig, left: float | None = None) -> None:
    """Fixed margins (``tight_layout`` measures every tick label and costs ~0.5 s a figure)."""
    n = len(fig.axes)
    fig.subplots_adjust(left=left or (0.08 if n > 1 else 0.13), right=0.97, bottom=0.16, top=0.9, wspace=0.3)


def _nonempty(rng: tuple[float, float]) -> tuple[float, float]:
    """``rng``, or ``(v - 0.5, v + 0.5)`` when both ends are ``v``."""
    lo, hi = float(rng[0]), float(rng[1])
    return (lo, hi) if hi != lo else (lo - 0.5, hi + 0.5)


def lut_figure(path: Path, lut: np.ndarray, *, x_label: str, y_label: str, x_range: tuple[float, float],
               y_range: tuple[float, float], title: str) -> None:
    """The LUT as an image (row 0 = top = high v, as stored) with axes in physical units, plus row slices.

    A range of zero width (a single-row or hand-made LUT) is drawn one unit wide around its value:
    matplotlib warns on identical limits."""
    x_range, y_range = _nonempty(x_range), _nonempty(y_range)
    plt = _plt()
    img = np.clip(np.asarray(lut, dtype=np.float64)[..., :3], 0.0, 1.0)
    if img.shape[2] == 1:
        img = np.repeat(img, 3, axis=2)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9.5, 3.8))
    ax0.imshow(img ** (1 / 2.2), extent=(x_range[0], x_range[1], y_range[0], y_range[1]), aspect="auto",
               interpolation="nearest")
    ax0.set_xlabel(x_label)
    ax0.set_ylabel(y_label)
    ax0.set_title(f"{title} (display gamma 2.2)")
    h = img.shape[0]
    xs = np.linspace(x_range[0], x_range[1], img.shape[1])
    for frac, style in ((0.05, "-"), (0.5, "--"), (0.95, ":")):
        row = int(round((1.0 - frac) * (h - 1)))
        yval = y_range[0] + frac * (y_range[1] - y_range[0])
        for c in range(3):
            ax1.plot(xs, np.asarray(lut)[row, :, min(c, lut.shape[2] - 1)], style, color=CHANNEL_COLORS[c],
                     lw=1.2, label=f"{y_label} = {yval:.3g}" if c == 0 else None)
    ax1.set_xlabel(x_label)
    ax1.set_ylabel("stored value (linear)")
    ax1.set_title("rows (R, G, B)")
    ax1.legend(fontsize=7)
    ax1.grid(alpha=0.3)
    _layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def profile_figure(path: Path, radial_mm: Sequence[float], profile_rgb: np.ndarray, fit_rgb: np.ndarray | None,
                   title: str) -> None:
    """R(r) per channel (solid) and its sum-of-Gaussians fit (dashed), linear and r R(r) views."""
    plt = _plt()
    r = np.asarray(radial_mm, dtype=np.float64)
    prof = np.asarray(profile_rgb, dtype=np.float64)
    fit = None if fit_rgb is None else np.asarray(fit_rgb, dtype=np.float64)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9.5, 3.6))
    for c, name in enumerate("RGB"):
        ax0.semilogy(r, np.maximum(prof[:, c], 1e-12), color=CHANNEL_COLORS[c], lw=1.5, label=f"{name} profile")
        ax1.semilogx(r[r > 0], (r * prof[:, c])[r > 0], color=CHANNEL_COLORS[c], lw=1.5, label=f"{name} profile")
        if fit is not None:
            ax0.semilogy(r, np.maximum(fit[:, c], 1e-12), "--", color="k", lw=0.8,
                         label="sum-of-Gaussians fit" if c == 0 else None)
            ax1.semilogx(r[r > 0], (r * fit[:, c])[r > 0], "--", color="k", lw=0.8, label="fit" if c == 0 else None)
    ax0.set_xlabel("radius r (mm)")
    ax0.set_ylabel("R(r) (1/mm^2)")
    ax0.set_title(title)
    ax0.set_ylim(bottom=max(1e-6, float(np.nanmax(prof)) * 1e-7))
    ax1.set_xlabel("radius r (mm)")
    ax1.set_ylabel("r R(r) (energy per ring, 1/mm)")
    ax1.set_title("weighted by r (what the fit minimises)")
    for ax in (ax0, ax1):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    _layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def curvature_histogram(path: Path, curvature_per_mm: np.ndarray, lut_range: tuple[float, float], title: str) -> None:
    """Histogram of |curvature| on a log axis with the LUT's range shaded."""
    plt = _plt()
    k = np.abs(np.asarray(curvature_per_mm, dtype=np.float64))
    k = k[np.isfinite(k)]
    lo, hi = lut_range
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    pos = k[k > 0]
    if pos.size:
        edges = np.logspace(np.log10(max(pos.min(), 1e-6)), np.log10(max(pos.max(), pos.min() * 10)), 60)
        ax.hist(pos, bins=edges, color="#555", alpha=0.85)
        ax.set_xscale("log")
    ax.axvspan(max(lo, 1e-6), hi, color="#2ca02c", alpha=0.15, label=f"LUT range {lo:g}..{hi:g} 1/mm")
    ax.axvline(max(lo, 1e-6), color="#2ca02c")
    ax.axvline(hi, color="#2ca02c")
    ax.set_xlabel("|curvature| (1/mm)   (radius = 1 / curvature)")
    ax.set_ylabel("count")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def accuracy_time_figure(path: Path, rows: list[dict], time_key: str, error_keys: list[str], label_key: str | None,
                         title: str) -> None:
    """Error against time, log-log, one series per error column, points labelled."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    t = np.array([float(r[time_key]) for r in rows])
    order = np.argsort(t)
    for j, key in enumerate(error_keys):
        e = np.array([float(r[key]) for r in rows])
        ok = (t > 0) & (e > 0)
        sel = order[ok[order]]
        # quality levels of one method form a trade-off curve; different methods are separate points
        ax.plot(t[sel], e[sel], "o-" if label_key in ("level", "quality") else "o", label=key)
        if label_key and j == 0:  # label the points of the first series only
            for i in sel:
                ax.annotate(str(rows[i][label_key]), (t[i], e[i]), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
    positive = t[t > 0]
    if positive.size and positive.max() > 10 * positive.min():
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(time_key)
    ax.set_ylabel("error")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    _layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def timings_figure(path: Path, names: list[str], seconds: list[float], cached: list[bool]) -> None:
    """Horizontal bars of seconds per pass (grey = cache hit)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.0, 0.3 * len(names) + 1.2))
    y = np.arange(len(names))
    ax.barh(y, seconds, color=["#aaa" if c else "#1f77b4" for c in cached])
    ax.set_yticks(y, names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("seconds (grey: cached, not rerun)")
    ax.grid(alpha=0.3, axis="x")
    _layout(fig, left=0.22)
    fig.savefig(path, dpi=90)
    plt.close(fig)
