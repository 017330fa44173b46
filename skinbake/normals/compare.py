"""How the detail-blending methods compare: two ground truths, angular errors, timings, a sheet.

Ground truths (REFERENCE.md section 4; Barre-Brisebois and Hill 2012, "Blending
in Detail"); each is exact for one method, and a comparison always says which:

``height``
    *Composed height fields.* A normal ``n`` is the normal of a height field with
    gradient ``g = -n.xy / n.z``; stacking the detail heights on the base heights
    adds the gradients, so the truth is ``normalize(-(g1 + g2), 1)``. Partial
    derivative blending is exact for it. For synthetic fields the gradients are
    analytic; for a character's own maps they are read back from the normals
    (texels with ``n.z <= HEIGHT_MIN_Z`` have no finite gradient and are left out).
``rotation``
    *Rotated detail.* The detail normal turned by the shortest rotation taking
    +Z to the base normal (axis ``Z x n1``, angle ``acos(n1.z)``), applied with
    Rodrigues' formula ``v cos a + (k x v) sin a + k (k . v)(1 - cos a)``, an
    independent route from RNM's half-turns. RNM is exact for it. Texels with the
    base within ``ROTATION_MIN_SIN`` of -Z (rotation undefined) are left out.

Angular error between unit vectors: ``atan2(|a x b|, a . b)`` (accurate for tiny
angles, where ``acos`` of a dot product is not), in float64.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from skinbake.errors import ParameterError
from skinbake.normals.blend import BLEND_METHODS, blend_normals

TRUTHS: dict[str, str] = {
    "height": "composed height fields (gradients add); exact for partial_derivative",
    "rotation": "detail rotated by the rotation taking +Z to the base normal; exact for rnm",
}
HEIGHT_MIN_Z = 1e-3  #: base or detail z at or below this: no finite slope, left out of the height truth
ROTATION_MIN_SIN = 1e-6  #: base within this (sin of angle) of -Z: rotation undefined, left out
SHEET_MIN_DEG = 1e-3  #: bottom of the sheet's log error scale; smaller errors show as black


# --- ground truths ---------------------------------------------------------------------------


def _unit64(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(length > 0.0, length, 1.0)


def normals_from_gradient(grad: np.ndarray) -> np.ndarray:
    """Unit normals ``(..., 3)`` float64 of a height field with gradient ``grad (..., 2)``:
    ``normalize(-dh/du, -dh/dv, 1)``."""
    g = np.asarray(grad, dtype=np.float64)
    return _unit64(np.concatenate([-g, np.ones(g.shape[:-1] + (1,))], axis=-1))


def height_truth(base: np.ndarray, detail: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Height-field truth from two normal maps ``(..., 3)``: (truth float64 unit, valid bool)."""
    n1 = _unit64(base)
    n2 = _unit64(detail)
    valid = (n1[..., 2] > HEIGHT_MIN_Z) & (n2[..., 2] > HEIGHT_MIN_Z)
    z1 = np.where(valid, n1[..., 2], 1.0)[..., None]
    z2 = np.where(valid, n2[..., 2], 1.0)[..., None]
    grad = -n1[..., :2] / z1 - n2[..., :2] / z2  # g1 + g2, g = -n.xy / n.z
    truth = normals_from_gradient(grad)
    truth[~valid] = (0.0, 0.0, 1.0)
    return truth, valid


def rotation_truth(base: np.ndarray, detail: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation truth: ``detail`` turned by the shortest rotation taking +Z to ``base``
    (Rodrigues' formula). Returns (truth float64 unit ``(..., 3)``, valid bool)."""
    n1 = _unit64(base)
    v = _unit64(detail)
    sin_a = np.hypot(n1[..., 0], n1[..., 1])
    cos_a = n1[..., 2]
    valid = ~((sin_a < ROTATION_MIN_SIN) & (cos_a < 0.0))
    safe = sin_a > 0.0
    # rotation axis k = (Z x n1) / |Z x n1| = (-y1, x1, 0) / sin a; any axis when n1 = +Z (angle 0)
    kx = np.where(safe, -n1[..., 1] / np.where(safe, sin_a, 1.0), 1.0)
    ky = np.where(safe, n1[..., 0] / np.where(safe, sin_a, 1.0), 0.0)
    k = np.stack([kx, ky, np.zeros_like(kx)], axis=-1)
    k_dot_v = np.sum(k * v, axis=-1, keepdims=True)
    out = v * cos_a[..., None] + np.cross(k, v) * sin_a[..., None] + k * k_dot_v * (1.0 - cos_a[..., None])
    out = _unit64(out)
    out[~valid] = (0.0, 0.0, 1.0)
    return out, valid


def angular_error_rad(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in radians between ``a`` and ``b`` ``(..., 3)``: ``atan2(|a x b|, a . b)``, float64
    (the well-conditioned form at small and large angles; both terms scale by ``|a| |b|``, so the
    vectors need not be unit; a zero vector gives 0).

    One pass per texel in float64 (:func:`_angles`): numpy's ``cross`` / ``norm`` / ``arctan2``
    with their temporaries took 40 ms per 512^2 pair (float32 input, best of 5), and the sample's
    ``detail_normals`` pass makes 23 calls; this one 6 ms with the float64 copies (Dec 25 2026)."""
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape or a.shape[-1:] != (3,):
        raise ParameterError(f"angular_error_rad needs two (..., 3) arrays of one shape; got {a.shape}, {b.shape}")
    a2 = np.ascontiguousarray(a.reshape(-1, 3), dtype=np.float64)
    b2 = np.ascontiguousarray(b.reshape(-1, 3), dtype=np.float64)
    out = np.empty(a2.shape[0], dtype=np.float64)
    _angles(a2, b2, out)
    return out.reshape(a.shape[:-1])


@numba.njit(cache=True, nogil=True, parallel=True)
def _angles(a, b, out) -> None:
    for i in numba.prange(a.shape[0]):
        ax, ay, az = a[i, 0], a[i, 1], a[i, 2]
        bx, by, bz = b[i, 0], b[i, 1], b[i, 2]
        cx = ay * bz - az * by
        cy = az * bx - ax * bz
        cz = ax * by - ay * bx
        out[i] = math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


def error_stats_deg(err_rad: np.ndarray, valid: np.ndarray | None = None) -> dict[str, float]:
    """Mean, 99th percentile and max of an angular error map, in degrees, over ``valid`` texels;
    ``None`` for each when no texel is valid (nothing was measured: not a perfect score)."""
    e = np.degrees(err_rad if valid is None else err_rad[valid])
    if e.size == 0:
        return {"mean_deg": None, "p99_deg": None, "max_deg": None, "texels": 0}
    return {
        "mean_deg": float(e.mean()),
        "p99_deg": float(np.percentile(e, 99.0)),
        "max_deg": float(e.max()),
        "texels": int(e.size),
    }


# --- synthetic height fields -------------------------------------------------------------------


@dataclass(frozen=True)
class SyntheticPair:
    """Analytic base and detail height fields on a ``size x size`` grid over the UV square.

    base_grad, detail_grad : ``(size, size, 2)`` float64, dh/du and dh/dv (u right, v up)
    base, detail : their unit normals, float64
    base_height, detail_height : ``(size, size)`` the heights themselves (UV units)
    """

    base_grad: np.ndarray
    detail_grad: np.ndarray
    base: np.ndarray
    detail: np.ndarray
    base_height: np.ndarray
    detail_height: np.ndarray

    def height_truth(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact height truth from the analytic gradients (every texel valid)."""
        truth = normals_from_gradient(self.base_grad + self.detail_grad)
        return truth, np.ones(truth.shape[:-1], dtype=bool)


def synthetic_pair(size: int = 512, *, base_max_slope: float = 2.0, detail_max_slope: float = 0.8) -> SyntheticPair:
    """A base of broad waves (slopes up to ``base_max_slope``, about 63 deg at 2) and a detail of
    fine pores (slopes up to ``detail_max_slope``). Heights are sums of sinusoids, so the
    gradients are exact:

    base   h = a sin(2 pi 2u) cos(2 pi 1.5 v) + a/2 sin(2 pi (u + 3v))
    detail h = b sin(2 pi 24 u) sin(2 pi 24 v) + b/2 cos(2 pi (37u - 19v))
    """
    if size < 2:
        raise ParameterError(f"synthetic size must be >= 2 texels; got {size}")
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, 1.0 - c)  # row 0 = top (v near 1)
    tau = 2.0 * np.pi

    def waves(terms):
        """(height, gradient (.., 2)) of a sum of sinusoid terms (amp, fu, fv, kind)."""
        hgt = np.zeros_like(u)
        gu = np.zeros_like(u)
        gv = np.zeros_like(u)
        for amp, fu, fv, kind in terms:
            su, cu = np.sin(tau * fu * u), np.cos(tau * fu * u)
            sv, cv = np.sin(tau * fv * v), np.cos(tau * fv * v)
            if kind == "sincos":  # amp sin(tau fu u) cos(tau fv v)
                hgt += amp * su * cv
                gu += amp * tau * fu * cu * cv
                gv += -amp * tau * fv * su * sv
            elif kind == "sinsin":  # amp sin(tau fu u) sin(tau fv v)
                hgt += amp * su * sv
                gu += amp * tau * fu * cu * sv
                gv += amp * tau * fv * su * cv
            elif kind == "sin":  # amp sin(tau (fu u + fv v))
                hgt += amp * np.sin(tau * (fu * u + fv * v))
                ph = np.cos(tau * (fu * u + fv * v))
                gu += amp * tau * fu * ph
                gv += amp * tau * fv * ph
            else:  # "cos": amp cos(tau (fu u + fv v))
                hgt += amp * np.cos(tau * (fu * u + fv * v))
                ph = -np.sin(tau * (fu * u + fv * v))
                gu += amp * tau * fu * ph
                gv += amp * tau * fv * ph
        return hgt, np.stack([gu, gv], axis=-1)

    # amplitudes: slope amplitude of the leading term = amp * tau * f
    a = base_max_slope / (tau * 2.0) / 1.6
    b = detail_max_slope / (tau * 24.0) / 1.6
    base_height, base_grad = waves([(a, 2.0, 1.5, "sincos"), (a / 2.0, 1.0, 3.0, "sin")])
    detail_height, detail_grad = waves([(b, 24.0, 24.0, "sinsin"), (b / 2.0, 37.0, -19.0, "cos")])
    return SyntheticPair(base_grad, detail_grad, normals_from_gradient(base_grad), normals_from_gradient(detail_grad),
                         base_height, detail_height)


# --- the comparison ----------------------------------------------------------------------------


@dataclass
class MethodResult:
    name: str
    title: str
    seconds: float
    result: np.ndarray  # (H, W, 3) float32
    errors: dict[str, dict[str, float]]  # truth -> stats
    error_maps: dict[str, np.ndarray]  # truth -> (H, W) radians (0 where invalid)
    flat_detail_shift: dict[str, float]  # mean_deg, max_deg: how far a flat detail moves the base

    @property
    def ms_per_megapixel(self) -> float:
        texels = self.result.shape[0] * self.result.shape[1]
        return 1000.0 * self.seconds / max(texels / 1e6, 1e-12)


@dataclass
class Comparison:
    """Every method measured against both truths on one base/detail pair."""

    source: str  # "synthetic height fields" or the character's name
    base: np.ndarray
    detail: np.ndarray
    truths: dict[str, tuple[np.ndarray, np.ndarray]]
    methods: list[MethodResult] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        h, w = self.base.shape[:2]
        return {
            "format": "skinbake-normal-comparison",
            "source": self.source,
            "width": w,
            "height": h,
            "truths": {
                name: {"definition": TRUTHS[name], "valid_texels": int(valid.sum())}
                for name, (_, valid) in self.truths.items()
            },
            "methods": [
                {
                    "method": m.name,
                    "title": m.title,
                    "keeps_flat_detail_in_theory": BLEND_METHODS[m.name].keeps_flat_detail,
                    "exact_for": BLEND_METHODS[m.name].exact_for,
                    "errors": m.errors,
                    "flat_detail_shift_deg": m.flat_detail_shift,
                    "seconds": m.seconds,
                    "ms_per_megapixel": m.ms_per_megapixel,
                }
                for m in self.methods
            ],
            "notes": list(self.notes),
        }

    def table(self) -> str:
        """The comparison as a fixed-width text table (degrees; ms per megapixel)."""
        h, w = self.base.shape[:2]
        lines = [
            f"normal blending comparison on {self.source} ({w}x{h})",
            "truth 'height' = " + TRUTHS["height"],
            "truth 'rotation' = " + TRUTHS["rotation"],
            "",
            f"{'method':<19} {'height mean/p99/max deg':>32} {'rotation mean/p99/max deg':>32}"
            f" {'flat-detail shift mean/max':>27} {'ms/MP':>8}",
        ]
        for m in self.methods:
            cells = []
            for truth in ("height", "rotation"):
                s = m.errors.get(truth)
                if s is None:
                    cells.append("-")
                elif not s["texels"]:
                    cells.append("n/a (no valid texel)")
                else:
                    cells.append(f"{s['mean_deg']:.3g} / {s['p99_deg']:.3g} / {s['max_deg']:.3g}")
            shift = f"{m.flat_detail_shift['mean_deg']:.3g} / {m.flat_detail_shift['max_deg']:.3g}"
            lines.append(f"{m.name:<19} {cells[0]:>32} {cells[1]:>32} {shift:>27} {m.ms_per_megapixel:>8.1f}")
        lines.extend(self.notes)
        return "\n".join(lines)


def _time_blend(base32: np.ndarray, detail32: np.ndarray, method: str, repeats: int) -> tuple[np.ndarray, float]:
    blend_normals(base32[:2, :2], detail32[:2, :2], method)  # compile / load the kernel outside the timing
    best = np.inf
    result = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        result = blend_normals(base32, detail32, method)
        best = min(best, time.perf_counter() - t0)
    return result, float(best)


def compare_methods(
    base: np.ndarray,
    detail: np.ndarray,
    *,
    source: str,
    truths: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    methods: list[str] | None = None,
    repeats: int = 1,
) -> Comparison:
    """Blend ``detail`` onto ``base`` (both ``(H, W, 3)`` unit normals, detail already tiled and at
    its strength) with every method, and measure each against the ground truths.

    ``truths`` defaults to both truths computed from the maps themselves
    (:func:`height_truth`, :func:`rotation_truth`). Timing: best of ``repeats`` calls
    of :func:`blend_normals`, kernel compilation excluded.
    """
    base32 = np.ascontiguousarray(base, dtype=np.float32)
    detail32 = np.ascontiguousarray(detail, dtype=np.float32)
    if base32.ndim != 3 or base32.shape[2] != 3 or detail32.shape != base32.shape:
        raise ParameterError(f"base and detail must both be (H, W, 3); got {base32.shape} and {detail32.shape}")
    if truths is None:
        truths = {"height": height_truth(base32, detail32), "rotation": rotation_truth(base32, detail32)}
    names = list(BLEND_METHODS) if methods is None else methods
    flat = np.zeros_like(base32)
    flat[..., 2] = 1.0
    cmp = Comparison(source=source, base=base32, detail=detail32, truths=truths)
    for name in names:
        result, seconds = _time_blend(base32, detail32, name, repeats)
        errors: dict[str, dict[str, float]] = {}
        maps: dict[str, np.ndarray] = {}
        for truth_name, (truth, valid) in truths.items():
            err = angular_error_rad(result, truth)
            err[~valid] = 0.0
            errors[truth_name] = error_stats_deg(err, valid)
            maps[truth_name] = err
        shift = angular_error_rad(blend_normals(base32, flat, name), base32)
        shift_stats = error_stats_deg(shift)
        cmp.methods.append(
            MethodResult(
                name=name,
                title=BLEND_METHODS[name].title,
                seconds=seconds,
                result=result,
                errors=errors,
                error_maps=maps,
                flat_detail_shift={"mean_deg": shift_stats["mean_deg"], "max_deg": shift_stats["max_deg"]},
            )
        )
    if base32.shape[0] * base32.shape[1] < 1_000_000:
        cmp.notes.append("timings under 1 megapixel are dominated by per-call overhead; "
                         "`skinbake bench normals` times 4096 x 4096")
    for truth_name, (_, valid) in truths.items():
        left_out = int(valid.size - valid.sum())
        if left_out:
            cmp.notes.append(f"{left_out} texel(s) left out of the {truth_name} truth (undefined there)")
    return cmp


def compare_synthetic(size: int = 512, *, repeats: int = 1) -> Comparison:
    """:func:`compare_methods` on :func:`synthetic_pair` with the analytic height truth."""
    pair = synthetic_pair(size)
    truths = {"height": pair.height_truth(), "rotation": rotation_truth(pair.base, pair.detail)}
    return compare_methods(pair.base, pair.detail, source="synthetic height fields", truths=truths, repeats=repeats)


# --- the comparison sheet ------------------------------------------------------------------------


def _srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB decoding (display values in [0, 1] -> linear)."""
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def _crop_window(cmp: Comparison, crop_px: int) -> tuple[slice, slice]:
    """A ``crop_px`` window centred where the two truths disagree most (box-smoothed):
    where the methods differ, not a flat patch."""
    from scipy.ndimage import uniform_filter

    h, w = cmp.base.shape[:2]
    ch, cw = min(crop_px, h), min(crop_px, w)
    disagreement = np.zeros((h, w))
    if {"height", "rotation"} <= cmp.truths.keys():
        (th, vh), (tr, vr) = cmp.truths["height"], cmp.truths["rotation"]
        disagreement = np.where(vh & vr, angular_error_rad(th, tr), 0.0)
    smooth = uniform_filter(disagreement, size=(max(1, ch // 4), max(1, cw // 4)), mode="nearest")
    cy, cx = np.unravel_index(int(np.argmax(smooth)), smooth.shape)
    y0 = int(np.clip(cy - ch // 2, 0, h - ch))
    x0 = int(np.clip(cx - cw // 2, 0, w - cw))
    return slice(y0, y0 + ch), slice(x0, x0 + cw)


def render_comparison_sheet(cmp: Comparison, *, crop_px: int = 128, dpi: int = 100) -> np.ndarray:
    """The comparison sheet as a linear float32 ``(H, W, 3)`` image, to be written as
    sRGB png8 (``write_image(..., fmt="png8", encoding="srgb")``).

    Rows: the inputs (base, tiled detail) and where the two truths disagree, then one
    row per method with its result (packed
    colours, OpenGL green), its angular error against the height truth and against
    the rotation truth (heat maps on a log scale shared per truth, from
    :data:`SHEET_MIN_DEG` to the largest p99 over methods), and its numbers.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    rows, cols = _crop_window(cmp, crop_px)

    def shown(n: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(n[rows, cols], dtype=np.float64) * 0.5 + 0.5, 0.0, 1.0)

    truth_names = [t for t in ("height", "rotation") if t in cmp.truths]
    vmax = {
        t: max([10.0 * SHEET_MIN_DEG] + [m.errors[t]["p99_deg"] for m in cmp.methods
                                         if t in m.errors and m.errors[t]["texels"]])
        for t in truth_names
    }
    n_rows = 1 + len(cmp.methods)
    n_cols = 1 + len(truth_names)
    # A fixed grid (inches): every panel is an image without ticks, so its place is known. The sheet of
    # 8 x 3 panels at 512^2 took 0.84-0.93 s with matplotlib's constrained layout and set_title, 0.67 s
    # with this grid, 0.46-0.48 s with the text labels below too (in-process, best of 3, Dec 25 2026).
    cell_w, cell_h, img, title_h, top, bottom, right = 2.4, 2.3, 2.0, 0.3, 0.45, 0.75, 0.55
    fig_w, fig_h = cell_w * n_cols + right, top + cell_h * n_rows + bottom
    fig = Figure(figsize=(fig_w, fig_h), dpi=dpi)
    FigureCanvasAgg(fig)

    def rect(x_in: float, y_top_in: float, w_in: float, h_in: float) -> list[float]:
        return [x_in / fig_w, 1.0 - (y_top_in + h_in) / fig_h, w_in / fig_w, h_in / fig_h]

    def panel(r: int, c: int) -> list[float]:
        return rect(c * cell_w + (cell_w - img) / 2, top + r * cell_h + title_h, img, img)

    axes = np.array([[fig.add_axes(panel(r, c)) for c in range(n_cols)] for r in range(n_rows)], dtype=object)

    def title(ax, text: str, fontsize: float) -> None:
        # (text above the panel: Axes.set_title measures the hidden axis' ticks to place itself; the
        # labels took the sheet from 0.67 to 0.47 s)
        ax.text(0.5, 1.0 + 0.04 / img, text, transform=ax.transAxes, ha="center", va="bottom", fontsize=fontsize)
    for ax in axes[0]:
        ax.set_axis_off()
    axes[0, 0].imshow(shown(cmp.base), interpolation="nearest")
    title(axes[0, 0], "base", fontsize=8)
    if n_cols > 1:
        axes[0, 1].imshow(shown(cmp.detail), interpolation="nearest")
        title(axes[0, 1], "detail (tiled, at strength)", fontsize=8)
    if n_cols > 2:
        (th, vh), (tr, vr) = cmp.truths["height"], cmp.truths["rotation"]
        gap = np.degrees(np.where(vh & vr, angular_error_rad(th, tr), 0.0))[rows, cols]
        im = axes[0, 2].imshow(gap, cmap="viridis", vmin=0.0, vmax=max(1e-3, float(gap.max())),
                               interpolation="nearest")
        title(axes[0, 2], f"height vs rotation truth: max {gap.max():.2g} deg", fontsize=7)
        x = 2 * cell_w + (cell_w + img) / 2 + 0.08
        fig.colorbar(im, cax=fig.add_axes(rect(x, top + title_h + 0.15 * img, 0.1, 0.7 * img)))
    images = {}
    for r, m in enumerate(cmp.methods, start=1):
        ax = axes[r, 0]
        ax.imshow(shown(m.result), interpolation="nearest")
        ax.set_axis_off()
        title(ax, f"{m.title}  {m.ms_per_megapixel:.0f} ms/MP", fontsize=8)
        for c, t in enumerate(truth_names, start=1):
            ax = axes[r, c]
            deg = np.degrees(m.error_maps[t][rows, cols])
            images[t] = ax.imshow(np.maximum(deg, SHEET_MIN_DEG), cmap="magma", norm=LogNorm(SHEET_MIN_DEG, vmax[t]),
                                  interpolation="nearest")
            ax.set_axis_off()
            s = m.errors[t]
            title(ax, f"vs {t}: mean {s['mean_deg']:.2g} p99 {s['p99_deg']:.2g} deg" if s["texels"]
                         else f"vs {t}: no valid texel", fontsize=7)
    for c, t in enumerate(truth_names, start=1):
        if t in images:
            cax = fig.add_axes(rect(c * cell_w + (cell_w - 0.9 * img) / 2, top + n_rows * cell_h + 0.1, 0.9 * img, 0.12))
            fig.colorbar(images[t], cax=cax, orientation="horizontal", label=f"error vs {t} truth (deg)")
    y0, x0 = rows.start, cols.start
    fig.suptitle(f"{cmp.source}: crop x {x0}..{cols.stop - 1}, y {y0}..{rows.stop - 1}", fontsize=9,
                 y=1.0 - 0.12 / fig_h, va="top")
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba(), dtype=np.float32) / 255.0
    return _srgb_to_linear(rgba[..., :3])
