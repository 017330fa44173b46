"""Chart-safe, stretch-corrected Gaussian blur in millimetres: the texture-space diffusion entry points.

d'Eon and Luebke 2007, "Advanced techniques for realistic real-time skin
rendering", GPU Gems 3 ch. 14, section 14.4: irradiance (here the linear
albedo or a supplied lighting map) is blurred in UV space with each Gaussian
of the profile's sum-of-Gaussians fit, the Gaussian's width given in
millimetres on the surface and converted to texels by a stretch map. A 2D
Gaussian is separable, so each blur is a pass along U (texel rows) with the
local ``stretch[..., 0]`` followed by a pass along V (columns) with
``stretch[..., 1]``.

| entry | input | output |
| --- | --- | --- |
| :func:`blur_mm` | image (H, W, C) float, sigma_mm float or (C,), stretch (H, W, 2) mm/texel, mask (H, W) bool | (H, W, C) float32 |
| :func:`blur_stack` | image, variances_mm2 (M,) or (M, C), stretch, mask | list of M (H, W, C) float32 |

Methods (registry :data:`METHODS`), chosen by quality level (:data:`QUALITY_LEVELS`).
Time and RMS error of the six-map RGB stack at 4096^2 (white noise in [0, 1],
the six skin Gaussians at 10 texels/mm, against the brute-force 2D
convolution, maps 2-6), from ``skinbake bench blur`` on the 2-core machine
(Dec 17 2026, the command line's memory settings: :mod:`skinbake.runtime`);
OpenCV's ``GaussianBlur`` took 3.46 s in the same run:

| level | method | how | time | RMS error |
| --- | --- | --- | --- | --- |
| draft | ``fir_pyramid_draft`` | :mod:`.fir_fused` 3 sigma; pyramid where the coarse sigma stays >= 1.6 | 0.56 s | 2.8e-4 |
| default | ``fir_pyramid`` | :mod:`.fir_fused` 4 sigma; pyramid where the coarse sigma stays >= 2 | 0.72 s | 3.8e-5 |
| high | ``fir_pyramid_high`` | :mod:`.fir_fused` 5 sigma; pyramid where the coarse sigma stays >= 3.5 | 0.94 s | 3.8e-6 |
| reference | ``fir_wide`` | :mod:`.fir_truncated`, 6 sigma, every blur at full resolution | ~ sigma | 2e-8 (1024^2) |
| (method) | ``fir`` | :mod:`.fir_truncated`, 4 sigma, full resolution | ~ sigma | 1e-6 (1024^2) |
| (method) | ``iir_vyv5_pyramid`` | :mod:`.iir_young_van_vliet` order 5 + pyramid (coarse sigma >= 2.5) | 1.77 s | 5.1e-5 |
| (method) | ``iir_vyv5``, ``iir_vyv3`` | recursive Gaussian, every blur at full resolution | 2.6, 2.2 s | 5.0e-5, 4.9e-4 |
| (method) | ``fft`` | :mod:`.fft_gaussian`, uniform stretch per chart | 18.7 s | 5.4e-4 * |

(*) the FFT applies the discrete Gaussian exactly, which differs from the
sampled Gaussian of the reference by that much at sigma 2-4 texels.

The pyramid levels compute each Gaussian whose narrowest local sigma on a
chart is wide enough (:func:`~skinbake.diffusion.pyramid.level_for`; at 10
texels/mm and the default level the skin Gaussians 3-6 at D = 2, 2, 4, 8) on a
binomial pyramid of that chart with exact variance bookkeeping, and the
narrower ones at full resolution; the pyramid's own error (bilinear
upsampling, aliasing of the binomial low-pass) is what the coarse-sigma
floor trades against time. Charts there are the 4-connected components of
the mask, blurred one at a time.

Where the stretch varies, a chart keeps one level when that level also fits
its widest local sigma within the FIR's tap radius
(:func:`~skinbake.diffusion.fir_fused.fits`) and few of its texels could go
coarser; otherwise (a real UV layout's sliver triangles: the scanned head at
4096^2 spans 0.012 to 27 mm per texel in one chart) the level is chosen per
texel (:func:`~skinbake.diffusion.pyramid.texel_levels`), the full-resolution
FIR runs on the level-0 texels only and each coarser level is upsampled to
its own texels. A texel whose stretch is so anisotropic that its narrow axis
wants a finer level than its wide axis fits is "promoted": its narrow axis
gets a coarse sigma below the level's minimum (less accurate, and variance
``max(s^2, K(D))`` instead of ``s^2``; counted in ``blur_stack``'s ``stats``
and the pass's manifest). Charts with zero stretch
take the order-5 recursive filter.

On the scanned head's own stretch map this stack takes 2.2-2.8x the time of a
uniform one on the same mask (README.md, Dec 24 and 25 2026 runs; the smooth stretch field of
``skinbake bench blur`` 1.8-2.1x, run to run): a fifth of its texels have axes
more than 2x apart, so Gaussians 3-6 keep 13.5, 5.3, 1.1 and 0.2 M texels at
full resolution, the level their narrow axis fits. That is not much more
full-resolution work: counted in texels times maps at level 0, 3.28 N against
the uniform stack's 3.0 N (N the mask's texels); each costs 2.1x as much
(1.63 against 0.71 s for the full-resolution FIR, Dec 24; the smooth field
3.0 N against 2.0 N, 0.675 against 0.213 s, Dec 25: 2.1x again). What differs:
per-texel kernels, a chunk's radius set by its widest texel, and wider kernels
(the texels just below a level's threshold) where the uniform kernel
broadcasts one set of weights; how much each costs is not measured, except
that the weight arithmetic is not it: dropping the per-texel truncation test
from the on-the-fly recurrence took the smooth field's Gaussian 3 from 0.203
to 0.200 s. Three or four taps per sweep there were slower (0.20 -> 0.54 s,
and 0.29 -> 0.70 s in a run whose two-tap baseline was 0.29 s; register
pressure, presumably) (Dec 25 2026). Per-axis grids (halved
along the wide axis only) do not pay for such texels: emulated on the head
at 4096^2 (Dec 17 2026, the FIR alone, two runs), splitting each level-0 call
into the isotropic texels at full resolution and the anisotropic ones on a
grid halved along U or along V took 1.09 / 1.19 s against 0.90 / 0.88 s for
the one call, because an active-texel FIR costs the rows and chunks within
reach of its active texels (:func:`~skinbake.diffusion.fir_fused.fir_fused`:
36 ms at 4096^2 with none active, 23 ms since each chunk's passes run over the
span of the texels they need, Dec 24 2026), not their taps.
Nor does a looser level rule for anisotropic texels: choosing a texel's level
by the geometric mean of its two axes' sigmas (its narrow axis then below the
coarse floor) took the head's stack at 4096^2 to 2.14-2.23x its uniform one
(2.37x with the narrow-axis rule in the same session; best of 4 alternating,
the command line's memory settings), and its default level's RMS against the reference at
1024^2 from 2.9e-4 to 4.3e-4; the geometric mean but at least 0.75x the narrow
axis' sigma, 2.22x and 3.9e-4 (Dec 25 2026). Not kept: still over 2x, and less
accurate. With those memory settings the stack's parts (cProfile, one stack,
head / uniform): fused FIR 1.34 / 0.56 s (Gaussians 1-3 at full resolution
0.17 / 0.23 / 0.25 s against 0.13 / 0.15 / 0.18 s; Gaussians 4-6 0.27 / 0.19 /
0.08 s against 0.03 / 0.01 / 0 s), per-texel level codes 0.13 s, coarse
spacings 0.08 s, upsampling 0.10 / 0.05 s, coarse needs 0.04 s. Also tried and
not kept (Dec 24 2026): the pyramid's coarse
minimum lowered from 2.0 to 1.6 for the head (its stack 4.11 -> 4.00 s), map 4's
full-resolution texels made isotropic (that call 0.20 -> 0.18 s), per-texel
levels for the smooth field's Gaussian 3 (its stack 1.19 against 1.00 s),
512-texel FIR chunks (ratio unchanged). The head's ratio in ``skinbake bench
blur`` runs of Dec 24-25 2026: 2.19-2.82x at 4096^2 (1.87-2.14x at 1024^2).

Accuracy on a real layout (``skinbake bench blur``'s head rows,
:func:`skinbake.bench.blur.surface_accuracy`; white noise in [0, 1], maps 2-6,
Dec 25 2026). Against the full-resolution reference level at every texel of the
scanned head's charts at 1024^2: draft 9.2e-4, default 2.9e-4, high 1.3e-4 RMS,
several times their uniform-stretch figures above, because the pyramid's levels
interpolate across the steps of a per-face stretch map (a texel's sigma jumps at
each triangle edge in the reference) and blend each coarse texel's spacings: a
uniform field with piecewise-constant stretch noise on 32-texel blocks put the
default level 1.7e-4 to 2.3e-4 from the reference at +-10 % and 4e-4 to 5e-4 at
+-30 % (4.6e-5 without noise). Against the surface Gaussian itself (3D distance
over the chart, :func:`~skinbake.diffusion.brute_force.surface_brute_force_at`,
192 texels whose kernel spans >= 3 texels), every level is 5.1e-3 to 5.2e-3 off
(1.5e-2 at 512^2): that is the texture-space model's own error, a per-axis
stretch with no shear, on a layout whose U and V meet at a median 70 degrees on
the surface (41 at p5, 31 % of the texels below 60: the stretch pass records
these, validate warns, SB-MSH-021); on the bundled sample head (U and V at 90
degrees) the same comparison gives 1.8e-4 for the reference level and 1.7e-4
for the default one. The shear-aware reference
(:mod:`skinbake.diffusion.fir_sheared`: the pass along U unchanged, then one
along the slanted line ``(x - F / E t, y + t)`` at spacing ``area /
stretch_u``; Geusebroek, Smeulders and van de Weijer 2003) is the surface
Gaussian on sheared planes and smooth sheared layouts (0.4 % of the signal's
spread where this blur is 20-58 % off) and on the scanned head at 2048^2 comes
to 2.5e-3 against this module's 4.5e-3 (maps 2-6); it runs at full resolution only (the bake's
``quality = "sheared"``, which :func:`blur_stack` takes at
:data:`~skinbake.diffusion.SHEARED_QUALITY`) and is not a method of this module: the fused FIR, the
pyramid and the exact chart borders would each need the slanted pass.

Every method is chart-safe (no texel outside ``mask``, nor of another chart
across a gap, contributes: normalised convolution over each chart run) and
uses Lindeberg's discrete Gaussian wherever the local sigma is below
:data:`~skinbake.diffusion.discrete_gaussian.SIGMA_SWITCH_TEXELS` (exact
variance for sub-texel sigmas such as the first skin Gaussian).

Chart borders: normalising each 1D pass over its own run is the 2D normalised
convolution over the chart (Knutsson and Westin 1993;
:mod:`~skinbake.diffusion.brute_force`) only where the chart is a rectangle
within the kernel's window. The full-resolution FIR's texels near a chart's
border are therefore computed again, per chart, as the ratio of two plain
convolutions (:mod:`~skinbake.diffusion.chart_borders`; the pyramid's levels
do the same on their grids), except at the draft level, which keeps the
per-run normalisation for speed. On the scanned head's chart mask at 256^2
(white noise, sigmas of 1.7 to 5.6 texels, Dec 17 2026) the RMS error within 2
texels of a border went from 1.1e-2 to 1.3e-2 (max 0.18) to 6e-8 to 1.4e-7 at
the default, high and reference levels (1.0e-3 where the default level takes
the pyramid); it costs time on masked images: the head's charts at 4096^2,
uniform stretch, 1.12 -> 2.00 s per stack, its own stretch map 3.10 ->
5.26 s (best of 3 in one process, Dec 18 2026); with its per-chart steps as
numba kernels (:mod:`.chart_borders`) 1.68 and 4.38 s (``skinbake bench
blur``, the same day). Carrying the mask as a channel through the run-limited passes instead
(the ratio form without the per-chart boxes) only brought the error to 0.8e-2
to 1.1e-2: most of it is the chart texels a run leaves out.

Texels outside ``mask`` are returned unchanged (the bake pass pads them).
Local sigmas are capped at twice the image size (a wider blur of a finite
chart is its mean); a stretch of +inf gives no blur there, 0 the widest blur,
and NaN or negative stretch is replaced by the median valid stretch.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from skinbake.diffusion.discrete_gaussian import COARSE_SWITCH_TEXELS, SIGMA_SWITCH_TEXELS
from skinbake.errors import ParameterError, check_choice


@dataclass
class Spacing:
    """Sanitised mm per texel along U and V, (H, W) or (1, 1) float32, and what a stack computes once
    from them (logs, charts, pyramid levels)."""

    u: np.ndarray
    v: np.ndarray
    _logs: tuple[np.ndarray, np.ndarray] | None = None
    _charts: tuple | None = None
    _levels: dict = field(default_factory=dict)
    _planar: tuple | None = None
    _extents: tuple | None = None
    _submasks: dict = field(default_factory=dict)
    _level_parts: dict = field(default_factory=dict)
    _buffers: dict = field(default_factory=dict)
    _extremes: tuple | None = None
    _distance: tuple | None = None
    _border_charts: tuple | None = None
    _band: tuple | None = None
    _chart_inputs: dict = field(default_factory=dict)
    _sampled: tuple | None = None
    mask_full: bool = False
    #: (sigma_mm, texels per pyramid level (LEVELS,), promoted, capped) per blur group of the varying
    #: pyramid (:func:`skinbake.diffusion.pyramid.texel_levels`), for reports
    level_stats: list = field(default_factory=list)

    def planar(self, img: np.ndarray, chans: np.ndarray | None = None) -> np.ndarray:
        """:func:`~skinbake.diffusion.fir_fused.planar` of ``img`` (channels ``chans``), made once per stack."""
        from skinbake.diffusion.fir_fused import planar

        key = tuple(range(img.shape[2])) if chans is None else tuple(int(c) for c in chans)
        hit = self._planar
        if hit is None or hit[0] is not img or hit[1] != key:
            hit = self._planar = (img, key, planar(img, chans))
        return hit[2]

    def extents(self, mask: np.ndarray) -> tuple:
        """:func:`~skinbake.diffusion.fir_fused.vertical_extents` of ``mask``, once per mask."""
        from skinbake.diffusion.fir_fused import MAX_RADIUS, vertical_extents

        if self._extents is None or self._extents[0] is not mask:
            self._extents = (mask, vertical_extents(mask, MAX_RADIUS + 1))
        return self._extents[1]

    def extremes(self, mask: np.ndarray) -> tuple:
        """((min, max) of the U spacing, (min, max) of V) inside ``mask``, whether ``mask`` is all
        True; once per mask."""
        hit = self._extremes
        if hit is None or hit[0] is not mask:
            from skinbake.diffusion.checks import masked_range

            full = bool(mask.all())
            ext = []
            for sp in (self.u, self.v):
                if sp.shape == (1, 1):
                    ext.append((float(sp[0, 0]), float(sp[0, 0])))
                else:
                    lo, hi, _ = masked_range(sp, mask)  # (sanitised: every value inside is usable)
                    ext.append((lo, hi) if lo <= hi else (np.inf, np.inf))  # (inf, inf): an empty mask
            hit = self._extremes = (mask, tuple(ext), full)
        return hit[1], hit[2]

    def narrowest(self, mask: np.ndarray) -> tuple[float, bool]:
        """(smallest spacing along U or V inside ``mask``, whether ``mask`` is all True)."""
        ext, full = self.extremes(mask)
        return min(ext[0][0], ext[1][0]), full

    def submask(self, mask: np.ndarray, labels: np.ndarray, keep: np.ndarray) -> np.ndarray:
        """``mask`` restricted to the charts ``keep`` (1-based labels), the same array for the same charts."""
        key = (id(mask), keep.tobytes())
        hit = self._submasks.get(key)
        if hit is None or hit[0] is not mask:
            hit = (mask, mask & np.isin(labels, keep))
            self._submasks = {key: hit}
        return hit[1]

    def _parent(self, mask: np.ndarray) -> np.ndarray | None:
        """The mask of :meth:`charts` when ``mask`` is it or one of its :meth:`submask` s, else None."""
        if self._charts is None:
            return None
        parent = self._charts[0]
        if mask is parent or any(h[0] is parent and h[1] is mask for h in self._submasks.values()):
            return parent
        return None

    def distance(self, mask: np.ndarray) -> np.ndarray:
        """:func:`~skinbake.diffusion.chart_borders.chessboard_distance` of ``mask`` capped at 255, uint8,
        once per mask (a border target's distance is at most the FIR's tap radius, MAX_RADIUS = 64, so
        the cap changes no target of the fused FIR; the reference levels' wide redo, radius up to the
        image, may take texels deeper than 255 as targets too: computed exactly, only more of them; a quarter of the int32 array's memory, which a stack keeps to its
        end); a submask's is its parent's (other charts lie beyond a texel outside the mask already)."""
        parent = self._parent(mask)
        key = mask if parent is None else parent
        if self._distance is None or self._distance[0] is not key:
            from skinbake.diffusion.chart_borders import chessboard_distance

            self._distance = (key, np.minimum(chessboard_distance(key), 255).astype(np.uint8))
        return self._distance[1]

    def border_band(self, mask: np.ndarray, depth: int) -> tuple[np.ndarray, np.ndarray]:
        """:func:`~skinbake.diffusion.chart_borders.band_lists` of ``mask`` (its :meth:`distance` and
        :meth:`border_charts`): the texels within ``depth`` of a texel outside, per chart, once per
        mask and depth."""
        if self._band is None or self._band[0] is not mask or self._band[1] != depth:
            from skinbake.diffusion.chart_borders import band_lists

            labels, boxes = self.border_charts(mask)
            self._band = (mask, depth, band_lists(self.distance(mask), np.ascontiguousarray(mask, dtype=np.bool_),
                                                  labels, len(boxes), depth))
        return self._band[2]

    def border_charts(self, mask: np.ndarray) -> tuple:
        """(labels, boxes) of ``mask``'s 4-connected charts for :mod:`.chart_borders`, once per mask:
        :meth:`charts`' own where ``mask`` is its mask or a submask of it (the charts kept, their
        numbers and boxes unchanged)."""
        if self._border_charts is None or self._border_charts[0] is not mask:
            parent = self._parent(mask)
            if parent is not None:
                labels, boxes = self._charts[1], self._charts[2]
                if mask is not parent:
                    labels = np.where(mask, labels, 0).astype(np.int32, copy=False)
            else:
                from scipy import ndimage

                labels, _ = ndimage.label(mask)
                labels = labels.astype(np.int32, copy=False)
                boxes = ndimage.find_objects(labels)
            self._border_charts = (mask, labels, boxes)
        return self._border_charts[1], self._border_charts[2]

    def chart_input(self, img: np.ndarray, mask: np.ndarray, lab: int) -> tuple:
        """:func:`~skinbake.diffusion.chart_borders.chart_input` of chart ``lab`` of ``mask``
        (:meth:`border_charts`) and its box, once per image: every map of a stack reads the same.
        Returns (box, planar, su, sv, extremes): ``extremes`` the (min, max) of each box spacing, as
        :func:`~skinbake.diffusion.fir_fused.fir_fused` would find them (four passes over the
        box: 12 ms per call for the scanned head's main chart at 4096^2, six calls a stack)."""
        labels, boxes = self.border_charts(mask)
        parent = self._parent(mask)
        key = (id(img), id(mask if parent is None else parent), lab)  # (a submask's charts are its parent's)
        hit = self._chart_inputs.get(key)
        if hit is None or hit[0] is not img:
            from skinbake.diffusion.chart_borders import chart_input

            if any(v[0] is not img for v in self._chart_inputs.values()):
                self._chart_inputs = {}
            box = boxes[lab - 1]
            planar, su, sv = chart_input(img, labels, lab, box, self.u, self.v)
            extremes = tuple((float(sp.min()), float(sp.max())) for sp in (su, sv))
            hit = (img, (box, planar, su, sv, extremes))
            self._chart_inputs[key] = hit
        return hit[1]

    def sampled(self, mask: np.ndarray, labels: np.ndarray, step: int = 4) -> tuple:
        """(u, v, mask, labels) on every ``step``-th row and column, C-contiguous copies, once per
        mask: the per-texel pyramid plans every map on them (strided views of the full arrays
        read every cache line of them: 9.2 against 2.8 ms per plan on a 4096^2 smooth stretch
        field, Dec 25 2026)."""
        hit = self._sampled
        if hit is None or hit[0] is not mask or hit[1] is not labels or hit[2] != step:
            sub = np.s_[::step, ::step]
            parts = tuple(a if a.shape == (1, 1) else np.ascontiguousarray(a[sub])
                          for a in (self.u, self.v, mask, labels))
            hit = self._sampled = (mask, labels, step, parts)
        return hit[3]

    def buffer(self, name: str, shape: tuple, dtype) -> np.ndarray:
        """An array of ``shape`` for one use at a time (its contents are whatever the last use left),
        from a buffer the stack keeps: the per-texel pyramid's codes, coarse spacings and needs
        would otherwise be new arrays per map, chart and level, each paying its first touch."""
        n = int(np.prod(shape))
        buf = self._buffers.get(name)
        if buf is None or buf.size < n or buf.dtype != np.dtype(dtype):
            buf = self._buffers[name] = np.empty(max(n, 1), dtype=dtype)
        return buf[:n].reshape(shape)

    def scratch(self, shape: tuple) -> np.ndarray:
        """A float32 buffer of ``shape``, reused by every blur of a stack (no new pages to fault in)."""
        return self.buffer("scratch", shape, np.float32)

    def logs(self) -> tuple[np.ndarray, np.ndarray]:
        if self._logs is None:
            with np.errstate(divide="ignore"):
                self._logs = (np.log(self.u).astype(np.float32, copy=False),
                              np.log(self.v).astype(np.float32, copy=False))
        return self._logs

    def charts(self, mask: np.ndarray) -> tuple:
        """(labels (H, W) int32, boxes, largest and smallest spacing per chart) of ``mask``'s
        4-connected components."""
        if self._charts is None or self._charts[0] is not mask:
            from scipy import ndimage

            self.mask_full = bool(mask.all())
            if self.mask_full:
                labels, count = np.ones(mask.shape, np.int32), 1
            else:
                labels, count = ndimage.label(mask)
                labels = labels.astype(np.int32, copy=False)
            boxes = [(slice(0, mask.shape[0]), slice(0, mask.shape[1]))] if self.mask_full else \
                ndimage.find_objects(labels)
            if self.u.shape == (1, 1) and self.v.shape == (1, 1):
                hi = np.full(count, max(float(self.u[0, 0]), float(self.v[0, 0])))
                lo = np.full(count, min(float(self.u[0, 0]), float(self.v[0, 0])))
            elif self.mask_full:
                (lo_u, hi_u), (lo_v, hi_v) = self.extremes(mask)[0]  # (known from the split, usually)
                hi = np.array([max(hi_u, hi_v)])
                lo = np.array([min(lo_u, lo_v)])
            else:
                from skinbake.diffusion.checks import label_ranges

                lo, hi = label_ranges(self.u, self.v, labels, count)
            self._charts = (mask, labels, boxes, np.asarray(hi, float), np.asarray(lo, float))
            self._levels = {}
        return self._charts[1:]

    def level_parts(self, lev: np.ndarray, chans: np.ndarray) -> tuple:
        """(an all-True mask of the level's shape, :func:`~skinbake.diffusion.fir_fused.planar` of
        channels ``chans``) of a pyramid level ``lev``, once per level and channels: every map
        blurred on the level shares them."""
        from skinbake.diffusion.fir_fused import planar

        key = (id(lev), tuple(int(c) for c in chans))
        hit = self._level_parts.get(key)
        if hit is None or hit[0] is not lev:
            hit = (lev, (np.ones(lev.shape[:2], dtype=np.bool_), planar(lev, chans)))
            self._level_parts[key] = hit
        return hit[1]

    def level(self, img: np.ndarray, lab: int, box: tuple, depth: int) -> np.ndarray:
        """Pyramid level ``depth`` (>= 1) of chart ``lab`` of ``img`` (see :mod:`.pyramid`), cached."""
        from skinbake.diffusion import pyramid as pyr

        key = (id(img), lab, depth)
        hit = self._levels.get(key)
        if hit is not None and hit[0] is img:
            return hit[1]
        if any(v[0] is not img for v in self._levels.values()):  # a new image (incremental stack)
            self._levels = {k: v for k, v in self._levels.items() if v[0] is img}
            self._level_parts = {}
        if depth == 1:
            labels = self._charts[1]
            vary = int(self.u.shape != (1, 1) or self.v.shape != (1, 1))
            if vary:
                su, sv = (np.ascontiguousarray(np.broadcast_to(a, labels.shape)) for a in (self.u, self.v))
            else:
                su = sv = np.zeros((1, 1), np.float32)
            lev = pyr.down_first(img, labels, lab, box[0].start, box[0].stop, box[1].start, box[1].stop,
                                 su, sv, vary)
        else:
            lev = pyr.down_next(self.level(img, lab, box, depth - 1))
        self._levels[key] = (img, lev)
        return lev


@dataclass(frozen=True)
class Method:
    """A blur method: ``run(image, sigma_mm (C,), spacing: Spacing, mask, chans=None, *, active=None,
    out=None, clamp=False, out_chans=None) -> image``.

    ``chans`` (C,) picks the channels of ``image`` to blur (default all of them); the result has C.
    ``active`` (a subset of ``mask``) and ``out``: only the active texels' results are needed, and
    are written to ``out[..., out_chans]`` (``out_chans`` default ``chans``; returned). ``clamp``: local sigmas
    beyond what the method represents may be capped at texels whose result is not used (the FIR
    otherwise falls back to the recursive filter).
    """

    name: str
    description: str
    run: Callable[..., np.ndarray]
    cost_grows_with_sigma: bool = False  # every blur at full resolution with a kernel ~ sigma wide


def _pick(img: np.ndarray, chans: np.ndarray | None) -> np.ndarray:
    """``img[..., chans]`` C-contiguous (``img`` itself when ``chans`` is None)."""
    return img if chans is None else np.ascontiguousarray(np.take(img, chans, axis=2))


def _put(res: np.ndarray, chans: np.ndarray | None, active: np.ndarray | None, out: np.ndarray | None) -> np.ndarray:
    """``res`` (H, W, C), or its ``active`` texels written to ``out[..., chans]`` when ``active`` is given."""
    if active is None:
        return res
    for i, c in enumerate(range(res.shape[2]) if chans is None else chans):
        out[..., int(c)][active] = res[..., i][active]
    return out


def _separable(mode: int, order: int = 5, truncate: float = 4.0, exact_borders: bool = True) -> Callable[..., np.ndarray]:
    """A method running one pass along U (rows) then one along V (columns); always the normalised
    convolution (``plain`` is accepted and ignored: the recursive filter's run ends are normalised;
    so is ``coarse``: the only pyramid over this method keeps coarse sigmas >= 2.5, above every switch).
    The FIR's texels near a chart's border are computed again as the 2D normalised convolution
    (:mod:`.chart_borders`: with the fused FIR where their sigma fits its tap radius, with this
    separable FIR over the chart's box where it is wider) unless ``exact_borders`` is False; the
    recursive filter's are not (normalised per run)."""

    def run(img: np.ndarray, sigma_mm: np.ndarray, spacing: Spacing, mask: np.ndarray,
            chans: np.ndarray | None = None, *, active: np.ndarray | None = None, out: np.ndarray | None = None,
            clamp: bool = False, out_chans: np.ndarray | None = None, plain: bool = False,
            coarse: bool = False) -> np.ndarray:
        from skinbake.diffusion import discrete_gaussian as dg
        from skinbake.diffusion import iir_young_van_vliet as iir
        from skinbake.diffusion import separable as sep

        dst_all, img = out, _pick(img, chans)
        coef = iir.coefficient_table(order)
        mult = iir.section_multiplicity(order)
        table = dg.table()
        with np.errstate(divide="ignore"):
            lsig = np.log(sigma_mm)
        tmp = spacing.scratch(img.shape)  # one intermediate buffer for the whole stack
        out = np.empty_like(img)
        lsu, lsv = spacing.logs()
        for sp, lsp, driver, dst, src in ((spacing.u, lsu, sep.pass_rows, tmp, img),
                                          (spacing.v, lsv, sep.pass_cols, out, tmp)):
            vary = int(sp.shape != (1, 1))
            pass_mode = mode
            if mode == sep.MODE_IIR and not vary:
                # every channel narrower than the switch: the exact small-sigma FIR alone
                sig_t = sigma_mm / sp[0, 0] if sp[0, 0] > 0 else np.full_like(sigma_mm, np.inf)
                if np.all(sig_t < SIGMA_SWITCH_TEXELS):
                    pass_mode = sep.MODE_FIR
            driver(pass_mode, src, mask, lsp, vary, lsig, coef, mult, float(truncate), table, dst)
        if exact_borders and mode == sep.MODE_FIR and not spacing.extremes(mask)[1]:  # near chart borders
            from skinbake.diffusion.chart_borders import redo_borders, redo_wide_borders

            redo_borders(img, sigma_mm, spacing, mask, None, active, out, np.arange(img.shape[2]), truncate)
            redo_wide_borders(img, sigma_mm, spacing, mask, active, out, truncate)
        return _put(out, chans if out_chans is None else out_chans, active, dst_all)

    return run


MODE_IIR_ = 0  # separable.MODE_IIR (kept here so that importing blur loads no numba module)
_FIR_MAX_RADIUS = 64  # fir_fused.MAX_RADIUS, likewise (a test checks that they agree)


def _fused(truncate: float = 4.0, exact_borders: bool = True) -> Callable[..., np.ndarray]:
    """The fused two-pass FIR (:mod:`.fir_fused`); the recursive filter where a local sigma is wider
    than its tap radius (zero stretch, a chart much wider than its narrowest part). ``plain``: the
    plain convolution (:func:`skinbake.diffusion.fir_fused.fir_fused`), for the pyramid's coarse blur.
    ``exact_borders``: the texels near a chart's border again as the 2D normalised convolution
    (:mod:`.chart_borders`); without it, each pass normalised over its run (the draft level).
    ``coarse``: a pyramid level's blur, where the sampled Gaussian starts at
    :data:`~skinbake.diffusion.discrete_gaussian.COARSE_SWITCH_TEXELS` (its docstring)."""
    fallback = _separable(MODE_IIR_, order=5)

    def run(img: np.ndarray, sigma_mm: np.ndarray, spacing: Spacing, mask: np.ndarray,
            chans: np.ndarray | None = None, *, active: np.ndarray | None = None, out: np.ndarray | None = None,
            clamp: bool = False, out_chans: np.ndarray | None = None, plain: bool = False,
            coarse: bool = False) -> np.ndarray:
        from skinbake.diffusion import fir_fused as ff

        extremes, full = spacing.extremes(mask)
        lo = min(extremes[0][0], extremes[1][0])
        with np.errstate(divide="ignore"):
            widest = float(sigma_mm.max()) / lo if lo > 0 else np.inf
        if not (clamp or active is not None) and not ff.fits(widest, truncate):
            return fallback(img, sigma_mm, spacing, mask, chans)
        res = ff.fir_fused(img, sigma_mm, spacing.u, spacing.v, mask, truncate, src=spacing.planar(img, chans),
                           extents=None if full else spacing.extents(mask), full=full, extremes=extremes,
                           chans=chans, active=active, out=out, clamp=clamp, out_chans=out_chans, plain=plain,
                           switch=COARSE_SWITCH_TEXELS if coarse else SIGMA_SWITCH_TEXELS)
        if exact_borders and not (full or plain):  # near a chart's border, the 2D normalised convolution
            from skinbake.diffusion.chart_borders import redo_borders

            if out_chans is not None:
                dest_chans = np.asarray(out_chans, dtype=np.int64)
            elif active is not None and chans is not None:
                dest_chans = np.asarray(chans, dtype=np.int64)
            else:  # (the returned array: the picked channels in order)
                dest_chans = np.arange(len(sigma_mm))
            redo_borders(img, sigma_mm, spacing, mask, chans, active, res, dest_chans, truncate)
        return res

    run.max_sigma_texels = (_FIR_MAX_RADIUS - 1) / truncate  # what the kernel represents (fir_fused)
    return run


def _pyramid(full_res: Callable[..., np.ndarray], coarse_min_sigma: float | None = None) -> Callable[..., np.ndarray]:
    """``full_res`` (a method's run), with each wide blur computed at reduced resolution (:mod:`.pyramid`).

    Uniform stretch: per chart and channel group of equal sigma, the decimation
    ``D`` is :func:`~skinbake.diffusion.pyramid.level_for` the chart's sigma;
    charts at ``D = 1`` take ``full_res`` at full resolution, and the coarse
    blurs take ``full_res`` too.

    Varying stretch: the level is chosen per texel
    (:func:`~skinbake.diffusion.pyramid.texel_levels`): the texels at ``D = 1``
    take ``full_res`` restricted to them, and for each coarser level a chart
    holds, its coarse blur is upsampled to that level's texels only. A few
    outlier texels (a sliver triangle's extreme stretch) so no longer hold the
    whole chart at full resolution or send it to the recursive filter.
    Charts with zero stretch take ``full_res`` at full resolution.
    """
    cmin = COARSE_MIN_SIGMA_ if coarse_min_sigma is None else coarse_min_sigma
    smax = getattr(full_res, "max_sigma_texels", np.inf)

    def run(img: np.ndarray, sigma_mm: np.ndarray, spacing: Spacing, mask: np.ndarray,
            chans: np.ndarray | None = None, *, active: np.ndarray | None = None, out: np.ndarray | None = None,
            clamp: bool = False, out_chans: np.ndarray | None = None) -> np.ndarray:
        img = _pick(img, chans)
        if spacing.u.shape != (1, 1) or spacing.v.shape != (1, 1):
            res = _per_texel_levels(full_res, cmin, smax, img, sigma_mm, spacing, mask)
        else:
            res = _per_chart_levels(full_res, cmin, img, sigma_mm, spacing, mask)
        return _put(res, chans if out_chans is None else out_chans, active, out)

    return run


COARSE_MIN_SIGMA_ = 2.5  # pyramid.COARSE_MIN_SIGMA (kept here so that importing blur loads no numba module)


def _groups(sigma_mm: np.ndarray) -> dict[float, list[int]]:
    """Channel indices per distinct sigma."""
    groups: dict[float, list[int]] = {}
    for c, s in enumerate(sigma_mm):
        groups.setdefault(float(s), []).append(c)
    return groups


def _coarse_blur(full_res, img, spacing: Spacing, k: int, box: tuple, d: int, s: float, chans: list[int],
                 code: np.ndarray, lab: int, out: np.ndarray, clamp: bool, need: np.ndarray | None = None) -> None:
    """Chart ``k`` (0-based) blurred by ``s`` mm on pyramid level ``D = d``, upsampled into ``out[..., chans]``
    at the texels whose ``code`` is ``lab``; ``need``: only those coarse texels are read (the others
    are not computed)."""
    from skinbake.diffusion import pyramid as pyr

    cc = img.shape[2]
    coarse = spacing.level(img, k + 1, box, int(np.log2(d)))
    picked = np.asarray(chans + [cc], dtype=np.int64)
    box_mask, cplanar = spacing.level_parts(coarse, picked)
    # the coarse blur adds sqrt((s / spacing)^2 - K) / D coarse texels (pyramid module docstring)
    if spacing.u.shape != (1, 1) or spacing.v.shape != (1, 1):
        n = coarse.shape[0] * coarse.shape[1]
        cu, cv, ranges = pyr.coarse_spacing(coarse, cc, s, d, (spacing.buffer("coarse_u", (n,), np.float32),
                                                                spacing.buffer("coarse_v", (n,), np.float32)))
        sub = Spacing(cu, cv, _extremes=(box_mask, ranges, True))
    else:
        csp = []
        for sp in (spacing.u[0, 0], spacing.v[0, 0]):
            sig_c = np.sqrt(max((s / float(sp)) ** 2 - pyr.extra_variance(d), 1e-6)) / d
            csp.append(np.array([[s / sig_c]], dtype=np.float32))
        sub = Spacing(*csp)
    sub._planar = (coarse, tuple(int(c) for c in picked), cplanar)
    # the plain convolution of the planes f m and m over the whole box (zero off the chart), not
    # over each texel's run of the chart: their ratio is then the 2D normalised convolution with
    # the pyramid's kernel, also beside a concave border (a column pass reads the row pass at the
    # texels off the chart; restricted to runs, a ring chart 6 texels wide at sigma 6 texels was
    # off by up to 3.2e-2 of white noise in [0, 1], Dec 25 2026)
    if need is None:
        res = full_res(coarse, np.full(len(chans) + 1, s), sub, box_mask, chans=picked, clamp=clamp, plain=True,
                       coarse=True)
    else:
        res = spacing.buffer("coarse_res", coarse.shape[:2] + (len(chans) + 1,), np.float32)
        full_res(coarse, np.full(len(chans) + 1, s), sub, box_mask, chans=picked, clamp=clamp,
                 active=need, out=res, out_chans=np.arange(len(chans) + 1), plain=True, coarse=True)
    pyr.upsample(res, d, code, lab, box[0].start, box[0].stop, box[1].start, box[1].stop,
                 np.asarray(chans, dtype=np.int64), img, out)


def _full_res_charts(full_res, img, sigma_mm, spacing: Spacing, mask, labels, sp_lo, keep,
                     chans: np.ndarray | None = None) -> np.ndarray:
    """``full_res`` on the charts ``keep`` (1-based labels) of ``mask`` (channels ``chans`` of
    ``img``, default all: the result has those channels); the charts with zero stretch somewhere
    (the widest blur: the FIR falls back to the recursive filter for a whole call) in a call of
    their own, so that the others keep the FIR and its exact chart borders."""
    zero = keep[sp_lo[keep - 1] <= 0]
    whole = len(keep) == len(sp_lo)
    if not len(zero) or len(zero) == len(keep):
        return full_res(img, sigma_mm, spacing, mask if whole else spacing.submask(mask, labels, keep), chans)
    rest = np.setdiff1d(keep, zero)
    out = full_res(img, sigma_mm, spacing, spacing.submask(mask, labels, rest), chans)
    bad = mask & np.isin(labels, zero)
    out[bad] = full_res(img, sigma_mm, spacing, bad, chans)[bad]
    return out


def _per_chart_levels(full_res, cmin: float, img, sigma_mm, spacing: Spacing, mask) -> np.ndarray:
    """The uniform-stretch pyramid: one level per chart and group of channels of equal sigma (see
    :func:`_pyramid`). (The level of every group was the narrowest group's until Dec 25 2026: a call
    with per-channel sigmas ran its wide channels at that finer level, at full resolution where the
    narrowest needed it, and its results differed from per-sigma calls by up to 4e-4.)"""
    from skinbake.diffusion import pyramid as pyr

    labels, boxes, sp_hi, sp_lo = spacing.charts(mask)
    usable = np.isfinite(sp_hi) & (sp_lo > 0)
    groups = _groups(sigma_mm)

    def factors_for(sig: float) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            sig_min = np.where(usable, sig / np.where(usable, sp_hi, 1.0), 0.0)
        return np.array([pyr.level_for(x, coarse_min=cmin) for x in sig_min], dtype=np.int64)

    # groups that take the same level on every chart share their calls (the six published Gaussians
    # have one sigma per map: one group, one class)
    classes: dict[bytes, tuple[np.ndarray, list[float]]] = {}
    for g in groups:
        f = factors_for(g)
        classes.setdefault(f.tobytes(), (f, []))[1].append(g)
    out = None
    for factors, members in classes.values():
        chans = [c for g in members for c in groups[g]]
        fine = np.flatnonzero(factors == 1) + 1
        if len(fine):
            ch = None if len(classes) == 1 else np.asarray(chans, dtype=np.int64)
            res = _full_res_charts(full_res, img, sigma_mm if ch is None else sigma_mm[ch], spacing, mask, labels,
                                   sp_lo, fine, ch)
            if ch is None:  # (the only class: its result is the output, with the other charts written below)
                out = res
            else:
                out = _outside_kept(img, spacing, mask) if out is None else out
                sel = mask if len(fine) == len(boxes) else spacing.submask(mask, labels, fine)
                for i, c in enumerate(chans):
                    out[..., c][sel] = res[..., i][sel]
        out = _outside_kept(img, spacing, mask) if out is None else out
        for k in np.flatnonzero(factors > 1):
            for g in members:
                _coarse_blur(full_res, img, spacing, int(k), boxes[k], int(factors[k]), g, groups[g], labels,
                             int(k) + 1, out, False)
    return out


def _outside_kept(img: np.ndarray, spacing: Spacing, mask: np.ndarray) -> np.ndarray:
    """The output array of a pyramid blur whose every texel in ``mask`` is written later: ``img``'s
    values outside the mask (returned unchanged), anything inside."""
    if spacing.mask_full:
        return np.empty_like(img)
    from skinbake.diffusion.checks import outside_copied

    return outside_copied(img, mask)


def _per_texel_levels(full_res, cmin: float, smax: float, img, sigma_mm, spacing: Spacing, mask) -> np.ndarray:
    """The varying-stretch pyramid (see :func:`_pyramid`).

    A chart whose narrowest sigma's level (:func:`_per_chart_levels`) also fits its widest sigma,
    and where at most half of the texels (counted on every 4th row and column) could go coarser,
    keeps that one level: the per-chart pyramid, without per-texel bookkeeping. The other charts
    take one level per texel.
    """
    from skinbake.diffusion import pyramid as pyr

    labels, boxes, sp_hi, sp_lo = spacing.charts(mask)
    nlab = len(boxes)
    usable = sp_lo > 0  # zero stretch: the whole chart at full resolution (the recursive filter)
    groups = _groups(sigma_mm)
    plans = []
    su, sv, msub, lsub = spacing.sampled(mask, labels)
    for s, chans in groups.items():
        thr_n, thr_w = pyr.level_thresholds(s, cmin, smax)
        lc = (sp_hi[:, None] <= thr_n[None, 1:]).sum(axis=1)  # level_for(s / sp_hi), per chart
        fits = sp_lo >= thr_w[lc]
        few, _, _ = pyr.texel_levels(su, sv, msub, lsub, nlab, s, cmin, smax)
        coarser = np.array([few[k + 1, lc[k] + 1:].sum() for k in range(nlab)])
        keep = (fits & (2 * coarser <= few[1:].sum(axis=1))) | ~usable
        plans.append((s, chans, np.concatenate([[-1], np.where(keep, lc, -1)])))
    if all((force[1:] >= 0).all() for _, _, force in plans):
        return _per_chart_levels(full_res, cmin, img, sigma_mm, spacing, mask)
    out = _outside_kept(img, spacing, mask)  # (every texel in the mask: level 0's FIR or a level's upsampling)
    if not usable.all():  # (the FIR takes zero spacing for no blur: full_res's own fallback decides)
        bad = spacing.submask(mask, labels, np.flatnonzero(~usable) + 1)
        out[bad] = full_res(img, sigma_mm, spacing, bad)[bad]
        mask = mask & ~bad
    for s, chans, force in plans:
        code, zero, counts, promoted, capped = pyr.texel_codes(
            spacing.u, spacing.v, mask, labels, nlab, s, cmin, smax, force,
            (spacing.buffer("code", mask.shape, np.int32), spacing.buffer("zero", mask.shape, np.bool_)))
        spacing.level_stats.append((s, counts.sum(axis=0), promoted, capped))
        if counts[:, 0].any():
            full_res(img, np.full(len(chans), s), spacing, mask, chans=np.asarray(chans, dtype=np.int64),
                     active=zero, out=out)
        for k in range(nlab):
            levels = np.flatnonzero(counts[k + 1, 1:]) + 1
            if not len(levels):
                continue
            box = boxes[k]
            need = None
            if force[k + 1] < 0:  # per texel: the coarse texels each level's texels read
                h2, w2 = pyr.coarse_size(box[0].stop - box[0].start), pyr.coarse_size(box[1].stop - box[1].start)
                need = pyr.coarse_needs(code, k + 1, box[0].start, box[0].stop, box[1].start, box[1].stop, h2, w2,
                                        spacing.buffer("needs", (pyr.LEVELS * h2 * w2,), np.bool_))
            for lev in levels:
                nd = None
                if need is not None:
                    hl, wl = spacing.level(img, k + 1, box, int(lev)).shape[:2]
                    nd = np.ascontiguousarray(need[lev, :hl, :wl])
                _coarse_blur(full_res, img, spacing, k, box, 2 ** int(lev), s, chans, code,
                             (k + 1) * 8 + int(lev), out, True, nd)
    return out


def _fft(img, sigma_mm, spacing: Spacing, mask, chans=None, *, active=None, out=None, clamp=False, out_chans=None,
         plain=False):
    from skinbake.diffusion.fft_gaussian import fft_blur

    res = fft_blur(_pick(img, chans), sigma_mm, spacing.u, spacing.v, mask)
    return _put(res, chans if out_chans is None else out_chans, active, out)


METHODS: dict[str, Method] = {}


def _register() -> None:
    from skinbake.diffusion.separable import MODE_FIR, MODE_IIR

    METHODS["iir_vyv3"] = Method("iir_vyv3", "recursive Gaussian, order 3 (Young and van Vliet 1995)",
                                 _separable(MODE_IIR, order=3))
    METHODS["iir_vyv5"] = Method("iir_vyv5", "recursive Gaussian, order 5 (van Vliet, Young and Verbeek 1998)",
                                 _separable(MODE_IIR, order=5))
    METHODS["iir_vyv5_pyramid"] = Method(
        "iir_vyv5_pyramid", "recursive Gaussian, order 5; wide blurs at reduced resolution (binomial pyramid)",
        _pyramid(_separable(MODE_IIR, order=5)))
    METHODS["fir_pyramid_draft"] = Method(
        "fir_pyramid_draft", "fused separable FIR, 3 sigma, normalised per run at chart borders; wide blurs on a "
        "coarse pyramid (coarse sigma >= 1.6)", _pyramid(_fused(3.0, exact_borders=False), coarse_min_sigma=1.6))
    METHODS["fir_pyramid"] = Method(
        "fir_pyramid", "fused separable FIR, 4 sigma; wide blurs on the pyramid (coarse sigma >= 2)",
        _pyramid(_fused(4.0), coarse_min_sigma=2.0))
    METHODS["fir_pyramid_high"] = Method(
        "fir_pyramid_high", "fused separable FIR, 5 sigma; wide blurs on the pyramid (coarse sigma >= 3.5)",
        _pyramid(_fused(5.0), coarse_min_sigma=3.5))
    METHODS["fir"] = Method("fir", "truncated separable FIR, 4 sigma", _separable(MODE_FIR, truncate=4.0), True)
    METHODS["fir_wide"] = Method("fir_wide", "truncated separable FIR, 6 sigma", _separable(MODE_FIR, truncate=6.0),
                                 True)
    METHODS["fft"] = Method("fft", "FFT per chart, uniform stretch per chart (its median)", _fft)


_register()

#: Quality level -> method. ``default`` is the level the speed targets are stated at.
QUALITY_LEVELS: dict[str, str] = {
    "draft": "fir_pyramid_draft",
    "default": "fir_pyramid",
    "high": "fir_pyramid_high",
    "reference": "fir_wide",
}


def method_for(quality: str) -> str:
    """The method name of a quality level, or the method itself when ``quality`` names one."""
    if isinstance(quality, str) and quality in METHODS:
        return quality
    check_choice("blur quality", quality, sorted(QUALITY_LEVELS) + sorted(METHODS))
    return QUALITY_LEVELS[quality]


def _sanitize_spacing(sp: np.ndarray, lo: float, hi: float, mask: np.ndarray, axis_name: str) -> np.ndarray:
    """float32 (H, W) spacing, or (1, 1) when uniform over the mask.

    ``sp`` C-contiguous float32 (H, W), ``lo`` and ``hi`` its min and max (NaN if it holds a NaN);
    ``mask`` not empty. NaN and negative spacings inside the mask take the median of the finite
    positive ones there (and so do the texels outside the mask that hold one)."""
    if lo == hi and np.isfinite(lo) and lo >= 0:  # uniform everywhere
        return np.array([[lo]], dtype=np.float32)
    if lo >= 0 and np.isfinite(hi) and mask.all():  # every value usable and inside: varying
        return sp
    from skinbake.diffusion.checks import masked_range

    mlo, mhi, bad = masked_range(sp, mask)  # (one parallel pass; +inf is usable: no blur)
    if bad:
        usable = mask & (sp >= 0)
        good = sp[usable & np.isfinite(sp) & (sp > 0)]
        if good.size == 0:
            raise ParameterError(f"stretch along {axis_name} has no finite positive value inside the mask")
        sp = np.where(usable, sp, np.float32(np.median(good)))
        mlo, mhi, _ = masked_range(sp, mask)
    return np.array([[mlo]], dtype=np.float32) if mlo == mhi else np.ascontiguousarray(sp)


def _all_finite(a: np.ndarray) -> bool:
    """No NaN or inf in ``a`` (:func:`skinbake.diffusion.checks.all_finite`: a parallel scan)."""
    from skinbake.diffusion.checks import all_finite

    return all_finite(a)


#: Images with a value of magnitude 2^(this - 127) or more (about 1e30) are blurred scaled down by a
#: power of two (exact) and scaled back: the filters' sums of pairs of taps stay below float32's max.
_SCALE_ABOVE_EXPONENT = 127 + 100


def _check_inputs(image: np.ndarray, stretch_mm_per_texel: np.ndarray, mask: np.ndarray) -> tuple:
    """(image float32 (H, W, C) C-contiguous, stretch, mask bool, scale): ``scale`` a power of two
    (1.0 unless some value is about 1e30 or more) that the image was divided by, for :func:`_unscaled`."""
    from skinbake.diffusion.checks import top_exponent

    img = np.asarray(image)
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3 or img.shape[0] < 1 or img.shape[1] < 1 or img.shape[2] < 1:
        raise ParameterError(f"image must be (H, W, C); got shape {np.shape(image)}")
    if not np.issubdtype(img.dtype, np.number) or np.issubdtype(img.dtype, np.complexfloating):
        raise ParameterError(f"image must be real numbers; got dtype {img.dtype}")
    if np.issubdtype(img.dtype, np.integer):
        raise ParameterError(
            f"image dtype {img.dtype} is integer: decode it to linear float first "
            "(skinbake.io.images.read_image does)")
    img = np.ascontiguousarray(img, dtype=np.float32)
    top = top_exponent(img)
    if top == 255:
        bad = np.argwhere(~np.isfinite(img))[0]
        raise ParameterError(f"image has a non-finite value at texel (x={bad[1]}, y={bad[0]}) channel {bad[2]}")
    scale = 1.0
    if top >= _SCALE_ABOVE_EXPONENT:
        scale = float(2.0 ** (top - _SCALE_ABOVE_EXPONENT + 1))
        img = img / np.float32(scale)
    h, w = img.shape[:2]
    st = np.asarray(stretch_mm_per_texel)
    if st.shape != (h, w, 2):
        raise ParameterError(f"stretch_mm_per_texel must be (H, W, 2) = ({h}, {w}, 2); got {st.shape}")
    if not np.issubdtype(st.dtype, np.number) or np.issubdtype(st.dtype, np.complexfloating):
        raise ParameterError(f"stretch_mm_per_texel must be real numbers (mm per texel); got dtype {st.dtype}")
    if st.dtype not in (np.float32, np.float64):  # (the split kernel reads float32 or float64)
        st = st.astype(np.float32)
    m = np.asarray(mask)
    if m.shape != (h, w):
        raise ParameterError(f"mask must be (H, W) = ({h}, {w}); got {m.shape}")
    return img, st, _bool_mask(m), scale


def _bool_mask(m: np.ndarray) -> np.ndarray:
    """``m`` as a C-contiguous bool array: bool as it is, numbers only where every value is 0 or 1
    (a coverage or a soft mask, say 0.5 at a border, would otherwise turn into True silently)."""
    if m.dtype == np.bool_:
        return np.ascontiguousarray(m)
    if not np.issubdtype(m.dtype, np.number) or np.issubdtype(m.dtype, np.complexfloating):
        raise ParameterError(f"mask must be bool (True inside charts); got dtype {m.dtype}")
    bad = (m != 0) & (m != 1)  # (NaN compares unequal to both)
    if bad.any():
        y, x = (int(i) for i in np.argwhere(bad)[0])
        raise ParameterError(f"mask must be bool or 0 / 1 (True inside charts); got {m[y, x]!r} at texel "
                             f"(x={x}, y={y}) of dtype {m.dtype}")
    return np.ascontiguousarray(m != 0)


def _unscaled(out: np.ndarray, scale: float) -> np.ndarray:
    """A blur of the image divided by ``scale`` (:func:`_check_inputs`), scaled back in place: each
    value a weighted mean of the inputs, so within their finite range (clipped at float32's max
    against rounding)."""
    if scale != 1.0:
        big = np.finfo(np.float32).max
        np.clip(np.multiply(out, np.float32(scale), out=out), -big, big, out=out)
    return out


def _numbers(name: str, value) -> np.ndarray:
    """``value`` as a float64 array, or a ParameterError naming ``name`` where it holds no numbers."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numbers (mm or mm^2); got {value!r}") from None


def _sigmas(sigma_mm: float | Sequence[float] | np.ndarray, channels: int) -> np.ndarray:
    s = _numbers("sigma_mm", sigma_mm).reshape(-1)
    if s.size == 1:
        s = np.repeat(s, channels)
    if s.size != channels:
        raise ParameterError(f"sigma_mm must be one value or one per channel ({channels}); got {s.size}")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ParameterError(f"sigma_mm must be finite and >= 0; got {s.tolist()}")
    return s


def blur_mm(
    image: np.ndarray,
    sigma_mm: float | Sequence[float] | np.ndarray,
    stretch_mm_per_texel: np.ndarray,
    mask: np.ndarray,
    *,
    quality: str = "default",
) -> np.ndarray:
    """Gaussian blur of standard deviation ``sigma_mm`` millimetres on the surface.

    image : (H, W, C) or (H, W) linear float (any float dtype; HDR allowed)
    sigma_mm : one sigma or one per channel, mm, >= 0 (0 = unchanged)
    stretch_mm_per_texel : (H, W, 2) mm per texel along U (x) and V (y)
    mask : (H, W) bool, True inside charts
    quality : a level of :data:`QUALITY_LEVELS` or a method of :data:`METHODS`
    Returns (H, W, C) float32 (or (H, W) for a 2D image), finite.
    """
    squeeze = np.ndim(image) == 2
    img, st, m, scale = _check_inputs(image, stretch_mm_per_texel, mask)
    method = METHODS[method_for(quality)]
    sig = _sigmas(sigma_mm, img.shape[2])
    out = _unscaled(_blur_checked(img, sig, _spacings(st, m), m, method), scale)
    return out[..., 0] if squeeze else out


def _spacings(st: np.ndarray, m: np.ndarray) -> Spacing | None:
    """Sanitised U and V spacings (see :func:`_sanitize_spacing`), None for an empty mask."""
    from skinbake.diffusion.checks import split_pair

    if not m.any():
        return None
    u, v, ext_u, ext_v = split_pair(st)  # one pass: both channels and their ranges
    sp = Spacing(_sanitize_spacing(u, *ext_u, m, "U"), _sanitize_spacing(v, *ext_v, m, "V"))
    if (sp.u is u or sp.u.shape == (1, 1)) and (sp.v is v or sp.v.shape == (1, 1)) and m.all():
        # unchanged and the mask is everything: the ranges are the ones Spacing.extremes would find
        sp._extremes = (m, (ext_u, ext_v), True)
    return sp


def _blur_checked(img: np.ndarray, sig: np.ndarray, spacings, m: np.ndarray, method: Method) -> np.ndarray:
    """:func:`blur_mm` on validated inputs (``spacings`` from :func:`_spacings`)."""
    if spacings is None or np.all(sig == 0):
        return img.copy()
    if sig.max() > _SIGMA_CHECKED_MM:
        sig = _capped(sig, spacings, m)
    out = method.run(img, sig, spacings, m)
    if not _all_finite(out):  # pragma: no cover - guarded by construction
        raise ParameterError("blur produced non-finite values; check the stretch map")
    return out


#: Sigmas above this (1 km) are capped where they would be wider than the image everywhere (:func:`_capped`).
_SIGMA_CHECKED_MM = 1e6


def _capped(sig: np.ndarray, spacings: Spacing, m: np.ndarray) -> np.ndarray:
    """``sig`` (mm) capped at ``2 max(H, W) + 1`` texels of the mask's widest finite spacing: at
    least the local sigma cap (module docstring) at every texel, so the blur is the same, and
    small enough that no method's arithmetic (squares of sigma in texels) overflows."""
    widest = 0.0
    for sp in (spacings.u, spacings.v):
        vals = sp if sp.shape == (1, 1) else sp[m]
        fin = vals[np.isfinite(vals)]
        widest = max(widest, float(fin.max()) if fin.size else 0.0)
    if widest <= 0:  # (no finite positive spacing: zero stretch everywhere, the widest blur anyway)
        widest = 1.0
    return np.minimum(sig, (2.0 * max(m.shape) + 1.0) * widest)


def blur_stack(
    image: np.ndarray,
    variances_mm2: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
    stretch_mm_per_texel: np.ndarray,
    mask: np.ndarray,
    *,
    quality: str = "default",
    incremental: bool = False,
    stats: list | None = None,
    shear: tuple | None = None,
) -> list[np.ndarray]:
    """The M blurred maps of a sum-of-Gaussians profile (GPU Gems 3 sec. 14.4.2).

    variances_mm2 : (M,) or (M, C) Gaussian variances in mm^2, ascending per channel.
    incremental : compose each map from the previous one with the variance
        difference ``v_i - v_(i-1)`` (Gaussians compose by adding variances,
        d'Eon and Luebke 2007 sec. 14.4.2); exact for the discrete Gaussian
        away from borders, it makes the FIR levels cheaper (narrower kernels)
        but compounds the recursive filters' error and renormalises at borders
        once per step. Default: every map from the input.
    stats : a list that receives, per map, a list of (sigma_mm, texels per pyramid level,
        promoted, capped) per group of the per-texel pyramid (empty where a map took one level per
        chart; :func:`skinbake.diffusion.pyramid.texel_levels` says what promoted and capped mean)
    shear : ``(mu, spacing_t, labels)``, (H, W) each
        (:func:`skinbake.diffusion.fir_sheared.mesh_shear`): needed by, and only read at, ``quality =``
        :data:`~skinbake.diffusion.SHEARED_QUALITY`, the shear-aware blur of :mod:`.fir_sheared` (not a
        method of this module: it needs the mesh's slope per texel) in place of a method here.
    Returns M arrays (H, W, C) float32.
    """
    if stats is not None and not isinstance(stats, list):
        raise ParameterError(f"stats must be a list (it receives one entry per map) or None; got {type(stats).__name__}")
    img, st, m, scale = _check_inputs(image, stretch_mm_per_texel, mask)
    v = _numbers("variances_mm2", variances_mm2)
    if v.ndim == 1:
        v = np.repeat(v[:, None], img.shape[2], axis=1)
    if v.ndim != 2 or v.shape[1] != img.shape[2] or v.shape[0] < 1:
        raise ParameterError(f"variances_mm2 must be (M,) or (M, {img.shape[2]}); got {np.shape(variances_mm2)}")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ParameterError(f"variances_mm2 must be finite and >= 0; got {v.tolist()}")
    if incremental and np.any(np.diff(v, axis=0) < 0):
        raise ParameterError("incremental composition needs variances ascending per channel")
    from skinbake.diffusion import SHEARED_QUALITY

    if quality == SHEARED_QUALITY:
        out = _sheared_stack(img, v, st, m, shear, incremental)
        if stats is not None:
            stats.extend([] for _ in out)  # (no pyramid)
        return [_unscaled(res, scale) for res in out]
    method = METHODS[method_for(quality)]
    spacings = _spacings(st, m)  # validated once for the whole stack
    out: list[np.ndarray] = []
    prev = img
    prev_v = np.zeros(img.shape[2])
    for row in v:
        if incremental:
            res = _blur_checked(prev, np.sqrt(np.maximum(row - prev_v, 0.0)), spacings, m, method)
            prev, prev_v = res, row
        else:
            res = _blur_checked(img, np.sqrt(row), spacings, m, method)
        out.append(_unscaled(res.copy() if incremental and scale != 1.0 else res, scale))
        if stats is not None:
            stats.append(list(spacings.level_stats) if spacings is not None else [])
            if spacings is not None:
                spacings.level_stats.clear()
    return out


def _sheared_stack(img: np.ndarray, v: np.ndarray, st: np.ndarray, m: np.ndarray, shear, incremental: bool):
    """:func:`blur_stack` at the shear-aware level (:func:`skinbake.diffusion.fir_sheared.blur_sheared_stack`
    on validated inputs; the charts are ``shear``'s labels within ``m``): one call for the M maps, each
    chart's box, spacings and planes made once, or, ``incremental``, each map from the previous one."""
    from skinbake.diffusion import SHEARED_QUALITY
    from skinbake.diffusion.fir_sheared import blur_sheared_stack

    h, w = m.shape
    if shear is None or len(shear) != 3 or any(np.shape(a) != (h, w) for a in shear):
        raise ParameterError(f"quality {SHEARED_QUALITY!r} needs shear = (mu, spacing_t, labels), each {(h, w)}")
    mu, spt, labels = shear
    labels = np.where(m, labels, 0)
    if not incremental:
        return blur_sheared_stack(img, np.sqrt(v), st[..., 0], mu, spt, labels)
    out = []
    prev, prev_v = img, np.zeros(v.shape[1])
    for row in v:  # (Gaussians compose by adding variances: sec. 14.4.2)
        prev = blur_sheared_stack(prev, [np.sqrt(np.maximum(row - prev_v, 0.0))], st[..., 0], mu, spt, labels)[0]
        prev_v = row
        out.append(prev)
    return out
