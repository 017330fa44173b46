"""Texture-space diffusion: chart-safe, stretch-corrected Gaussian blurs in millimetres.

Public entry points (import them from their modules; importing this package
loads nothing heavy):

- :func:`skinbake.diffusion.blur.blur_mm`, :func:`skinbake.diffusion.blur.blur_stack`
  (quality levels :data:`skinbake.diffusion.blur.QUALITY_LEVELS`);
- :func:`skinbake.diffusion.stretch.stretch_map`, :func:`skinbake.diffusion.stretch.chart_areas`;
- :func:`skinbake.diffusion.brute_force.brute_force_at` (the reference of tests and bench).

One module per method: :mod:`.fir_fused` (the default levels' fused two-pass
FIR), :mod:`.iir_young_van_vliet` (recursive Gaussian),
:mod:`.fir_truncated` (truncated separable FIR), :mod:`.fft_gaussian` (FFT per
chart), :mod:`.discrete_gaussian` (Lindeberg's kernel for sub-texel sigmas),
:mod:`.pyramid` (wide blurs at reduced resolution), :mod:`.checks` (finiteness scan);
:mod:`.separable` drives the 1D kernels over images, :mod:`.full_lines` is
their fast path for blocks inside the mask at uniform stretch;
:mod:`.fir_sheared` is the shear-aware full-resolution reference that
:func:`.blur.blur_stack` takes at :data:`SHEARED_QUALITY`.
"""

#: The quality level (``[diffuse_blur] quality``, ``[normals] blur_quality``, ``blur_stack``'s ``quality``)
#: at which :func:`skinbake.diffusion.blur.blur_stack` takes
#: :func:`skinbake.diffusion.fir_sheared.blur_sheared_stack` instead of a method of its own (here: the
#: passes read it at plan time, and the blur modules load numba).
SHEARED_QUALITY: str = "sheared"
