"""A perspective pinhole camera (OpenGL conventions: camera looks down -Z, +Y up).

View matrix from eye/target/up (``gluLookAt``); projection of a camera-space
point ``(x, y, z)``, ``z < 0`` in front: ``x_ndc = f x / (a (-z))``,
``y_ndc = f y / (-z)``, ``f = 1 / tan(fov_y / 2)``, ``a`` = width / height.
Pixel ``(px, py)`` has its centre at ``((px + 0.5) / W * 2 - 1, 1 - (py + 0.5) / H * 2)``
in NDC (row 0 at the top).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError


@dataclass(frozen=True)
class Camera:
    """eye_mm, target_mm : (3,) world positions; up : (3,); fov_y_deg in (0, 180)."""

    eye_mm: tuple[float, float, float]
    target_mm: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y_deg: float = 30.0

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) unit vectors of the camera frame in world space."""
        eye = np.asarray(self.eye_mm, dtype=np.float64)
        fwd = np.asarray(self.target_mm, dtype=np.float64) - eye
        if not np.linalg.norm(fwd) > 1e-9:
            raise ParameterError(f"camera eye {self.eye_mm} and target {self.target_mm} coincide")
        back = -fwd / np.linalg.norm(fwd)
        up = np.asarray(self.up, dtype=np.float64)
        right = np.cross(up, back)
        if np.linalg.norm(right) < 1e-9:  # looking along the up vector: pick another up
            right = np.cross(np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.9 else np.array([1.0, 0.0, 0.0]), back)
        right /= np.linalg.norm(right)
        true_up = np.cross(back, right)
        return right, true_up, back

    def to_camera(self, points_mm: np.ndarray) -> np.ndarray:
        """(N, 3) world points -> camera space (x right, y up, z towards the viewer)."""
        r, u, b = self.basis()
        d = np.asarray(points_mm, dtype=np.float64) - np.asarray(self.eye_mm, dtype=np.float64)
        return np.stack([d @ r, d @ u, d @ b], axis=1)

    def project(self, points_mm: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) (x right, y down, continuous) and depth ``-z`` (N,) in mm."""
        if not 0.0 < self.fov_y_deg < 180.0:
            raise ParameterError(f"camera field of view must be in (0, 180) degrees; got {self.fov_y_deg}")
        c = self.to_camera(points_mm)
        depth = -c[:, 2]
        f = 1.0 / np.tan(np.radians(self.fov_y_deg) / 2.0)
        aspect = width / height
        safe = np.where(depth > 1e-9, depth, 1e-9)
        x_ndc = f * c[:, 0] / (aspect * safe)
        y_ndc = f * c[:, 1] / safe
        px = (x_ndc + 1.0) * 0.5 * width
        py = (1.0 - y_ndc) * 0.5 * height
        return np.stack([px, py], axis=1), depth


def frame_mesh(
    positions_mm: np.ndarray,
    *,
    view_direction: tuple[float, float, float] = (0.0, 0.0, 1.0),
    up: tuple[float, float, float] = (0.0, 1.0, 0.0),
    fov_y_deg: float = 30.0,
    margin: float = 1.08,
    zoom: float = 1.0,
    target_mm: tuple[float, float, float] | None = None,
) -> Camera:
    """A camera on ``view_direction`` (from the mesh centre towards the eye) that fits the bounding sphere.

    The sphere is centred on the bounding box and reaches the farthest vertex;
    the distance makes it fill the vertical field of view (times ``margin``,
    divided by ``zoom``). ``target_mm`` aims at another point (same distance).
    """
    p = np.asarray(positions_mm, dtype=np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(p - centre, axis=1).max()), 1e-6)  # sphere about the box centre
    d = np.asarray(view_direction, dtype=np.float64)
    if not np.isfinite(d).all() or np.linalg.norm(d) < 1e-12:
        raise ParameterError(f"camera direction must be a non-zero vector; got {view_direction!r}")
    if zoom <= 0:
        raise ParameterError(f"camera zoom must be > 0; got {zoom}")
    d = d / np.linalg.norm(d)
    distance = margin * radius / np.sin(np.radians(fov_y_deg) / 2.0) / zoom
    if target_mm is not None:
        centre = np.asarray(target_mm, dtype=np.float64)
    eye = centre + d * distance
    return Camera(tuple(eye), tuple(centre), tuple(up), fov_y_deg)
