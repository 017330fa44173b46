"""Resize a texture to another grid, one axis at a time.

A separable resize: along an axis that shrinks, area averaging (OpenCV
``INTER_AREA``: each output texel the mean of the input it covers, a box
filter, so no detail aliases); along one that grows, bilinear
(``INTER_LINEAR``); both with texel-centre alignment (OpenCV's convention, as
:mod:`skinbake.texture.raster`). One OpenCV call takes one interpolation for
both axes: bilinear whenever one axis grew point-sampled the other's 4x
shrink (a 1024 x 200 albedo baked at 256^2: stripes of 3.4 texels came out
at 0.20-0.60 instead of 0.30-0.50, a tester's probe, Dec 2026), and area
averaging whenever one shrank repeated texels along the other.
"""

from __future__ import annotations

import numpy as np


def resize(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """``image`` (H, W) or (H, W, C) as float32 on a ``height`` x ``width`` grid (module docstring); the
    shrinking axis first (the bilinear step then has fewer texels). The same size: ``image`` as float32."""
    import cv2

    img = np.ascontiguousarray(image, dtype=np.float32)
    squeeze = img.ndim == 3 and img.shape[2] == 1  # (OpenCV drops a single channel)
    h, w = img.shape[:2]
    steps = sorted([(width / w, (width, None)), (height / h, (None, height))], key=lambda s: s[0])
    for _, (new_w, new_h) in steps:
        cur_h, cur_w = img.shape[:2]
        target = (new_w or cur_w, new_h or cur_h)
        if target == (cur_w, cur_h):
            continue
        shrink = target[0] < cur_w or target[1] < cur_h
        img = cv2.resize(img, target, interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
        if squeeze and img.ndim == 2:
            img = img[..., None]
    return img
