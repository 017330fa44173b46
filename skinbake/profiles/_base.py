"""What every diffusion profile provides, and the argument checks they share.

A diffusion profile ``R(r)`` (1/mm^2) is the radially symmetric reflectance
of a point of light entering a flat, semi-infinite slab, per RGB channel.
Besides ``R`` itself every profile gives, in closed form where one exists:

- ``total_reflectance_rgb``: the 2D integral ``int 2 pi r R(r) dr`` (the
  profile's total diffuse reflectance, its "albedo");
- ``line_spread(t)``: the profile integrated across a line,
  ``P(t) = int R(sqrt(t^2 + y^2)) dy`` (1/mm). This is the response to a
  straight edge of light and the weight the pre-integrated LUTs use: light
  that varies in one direction only (a ring around a cylinder, a shadow edge)
  is blurred by ``P``, not by ``R``. ``int P(t) dt`` equals the 2D integral;
- ``delta_rgb``: the part of the total reflectance concentrated at ``r = 0``
  (a profile of zero width). ``reflectance`` and ``line_spread`` cover only
  the rest;
- ``normalized()``: the same shape divided by its total reflectance per
  channel (each channel then integrates to exactly 1), defined even when the
  total is 0 where the model's shape does not depend on its amplitude (Burley
  with albedo 0 keeps its shape); a sum of Gaussians or a table whose channel
  holds only zeros has no shape there: ParameterError naming the channel;
- ``scales_mm()``: the radii between which the profile has structure
  (quadrature breakpoints are spread geometrically over this range).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from skinbake.errors import ParameterError

#: Smallest radius (mm) at which profiles with a 1/r singularity at 0 are evaluated.
RADIUS_FLOOR_MM = 1e-12


class DiffusionProfile(ABC):
    """A radial diffusion profile per RGB channel (lengths in mm)."""

    model: ClassVar[str] = ""

    @abstractmethod
    def reflectance(self, radius_mm: np.ndarray | float) -> np.ndarray:
        """``R(r)`` in 1/mm^2 for radii ``(...)`` >= 0; returns ``(..., 3)`` float64, finite."""

    @abstractmethod
    def line_spread(self, offset_mm: np.ndarray | float) -> np.ndarray:
        """``P(t) = int R(sqrt(t^2 + y^2)) dy`` in 1/mm for offsets ``(...)``; returns ``(..., 3)``."""

    @property
    @abstractmethod
    def total_reflectance_rgb(self) -> np.ndarray:
        """``(3,)`` the 2D integral of the profile including ``delta_rgb``."""

    @property
    def delta_rgb(self) -> np.ndarray:
        """``(3,)`` reflectance concentrated at r = 0 (zero-width part)."""
        return np.zeros(3)

    @abstractmethod
    def normalized(self) -> "DiffusionProfile":
        """The same shape with ``total_reflectance_rgb == 1`` in every channel."""

    @abstractmethod
    def scales_mm(self) -> tuple[float, float]:
        """``(lo, hi)``: the radii between which the profile has structure; beyond
        ``hi`` the line-spread mass left is negligible (< 1e-9 of the total)."""

    def kinks_mm(self) -> np.ndarray:
        """Offsets (mm) where the line spread is not smooth (a tabulated profile's radii), for the
        LUTs' quadrature to break its panels at; none for an analytic profile."""
        return np.empty(0)

    @abstractmethod
    def parameters(self) -> dict[str, Any]:
        """The JSON-able parameters that define the profile."""

    def describe(self) -> dict[str, Any]:
        return {"model": self.model, **self.parameters()}


def numbers(name: str, value: Any, expected: str) -> np.ndarray:
    """``value`` (a number, or nested lists of numbers) as float64, else ParameterError naming ``name``
    and saying what was ``expected``: booleans and strings are not numbers (numpy takes ``true`` as 1
    and ``"2"`` as 2), and a ragged list is not an array."""

    def has_non_number(x: Any) -> bool:
        if isinstance(x, (list, tuple)):
            return any(has_non_number(y) for y in x)
        if isinstance(x, np.ndarray):
            return x.dtype.kind not in "iuf"
        return isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating))

    if has_non_number(value):
        raise ParameterError(f"{name}: expected {expected}, got {value!r}")
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):  # ragged
        raise ParameterError(f"{name}: expected {expected}, got {value!r}") from None


def number(name: str, value: Any, expected: str = "a number") -> float:
    """``value`` as a float, refusing booleans and strings (:func:`numbers`)."""
    arr = numbers(name, value, expected)
    if arr.ndim != 0:
        raise ParameterError(f"{name}: expected {expected}, got {value!r}")
    return float(arr)


def as_rgb(name: str, value: Any, *, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False) -> np.ndarray:
    """``value`` as a finite ``(3,)`` float64 array within ``[lo, hi]``, else ParameterError naming ``name``."""
    arr = numbers(name, value, "3 numbers [r, g, b]")
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ParameterError(f"{name}: expected 3 numbers [r, g, b], got {value!r}")
    check_range(name, arr, lo=lo, hi=hi, lo_open=lo_open)
    return arr


def check_range(name: str, arr: np.ndarray, *, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False) -> None:
    """Raise ParameterError naming ``name`` if ``arr`` has non-finite values or leaves ``[lo, hi]``."""
    arr = np.asarray(arr, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise ParameterError(f"{name}: values must be finite, got {arr.tolist()}")
    if lo is not None:
        bad = arr <= lo if lo_open else arr < lo
        if bad.any():
            op = ">" if lo_open else ">="
            raise ParameterError(f"{name}: values must be {op} {lo:g}, got {arr.tolist()}")
    if hi is not None and (arr > hi).any():
        raise ParameterError(f"{name}: values must be <= {hi:g}, got {arr.tolist()}")


def radii(name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
    """Radii as float64, refusing negative or non-finite ones."""
    arr = numbers(name, value, "radii in mm")
    check_range(name, arr, lo=0.0)
    return arr


def safe_ratio(num: np.ndarray, den: np.ndarray, fallback: float = 0.0) -> np.ndarray:
    """``num / den`` where ``den > 0``, ``fallback`` elsewhere (no division by zero)."""
    num = np.asarray(num, dtype=np.float64)
    den = np.asarray(den, dtype=np.float64)
    out = np.full(np.broadcast(num, den).shape, fallback, dtype=np.float64)
    np.divide(num, den, out=out, where=den > 0)
    return out
