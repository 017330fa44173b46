"""FFT Gaussian per chart: exact discrete Gaussian for charts of uniform stretch.

Each chart (4-connected component of the mask) is cropped with a zero margin
wide enough that circular convolution does not wrap, and blurred by
normalised convolution (Knutsson and Westin 1993):
``out = F^-1(F(f m) H) / F^-1(F(m) H)`` with ``m`` that chart's own mask, so no
other chart and no background contributes. ``H`` is the Fourier transform of
Lindeberg's discrete Gaussian, ``exp(-t (1 - cos w))`` per axis (Lindeberg
1990, "Scale-space for discrete signals", eq. (23)), exact for any variance
``t`` in texels^2, sub-texel included.

The stretch is taken as uniform per chart (the chart's median along U and V):
exact on undistorted charts, an approximation on distorted ones. Unlike the
separable methods, the normalisation is the 2D one (the same as the brute
force reference near borders).
"""

from __future__ import annotations

import numpy as np


def fft_blur(img: np.ndarray, sigma_mm: np.ndarray, spu: np.ndarray, spv: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Blur (H, W, C) float32 ``img`` chart by chart; spacing arrays are (H, W) or (1, 1)."""
    from scipy import fft, ndimage

    h, w, cc = img.shape
    out = img.copy()
    labels, count = ndimage.label(mask)
    boxes = ndimage.find_objects(labels)
    cap = 2.0 * max(h, w) + 1.0
    for lab, box in enumerate(boxes, start=1):
        if box is None:
            continue
        cm = labels[box] == lab
        su = float(np.median(spu[box][cm])) if spu.shape != (1, 1) else float(spu[0, 0])
        sv = float(np.median(spv[box][cm])) if spv.shape != (1, 1) else float(spv[0, 0])
        sig_u = np.minimum(np.where(su > 0, sigma_mm / max(su, 1e-300), np.inf), cap)
        sig_v = np.minimum(np.where(sv > 0, sigma_mm / max(sv, 1e-300), np.inf), cap)
        ph = int(np.ceil(6.0 * sig_v.max())) + 2
        pw = int(np.ceil(6.0 * sig_u.max())) + 2
        bh, bw = cm.shape
        nh = fft.next_fast_len(bh + 2 * ph, real=True)
        nw = fft.next_fast_len(bw + 2 * pw, real=True)
        m_pad = np.zeros((nh, nw))
        m_pad[ph : ph + bh, pw : pw + bw] = cm
        fm = fft.rfft2(m_pad, workers=-1)
        wy = np.fft.fftfreq(nh)[:, None]
        wx = np.fft.rfftfreq(nw)[None, :]
        crop = img[box]
        for c in range(cc):
            tu = float(sig_u[c]) ** 2
            tv = float(sig_v[c]) ** 2
            hxy = np.exp(-tv * (1.0 - np.cos(2 * np.pi * wy)) - tu * (1.0 - np.cos(2 * np.pi * wx)))
            f_pad = np.zeros((nh, nw))
            f_pad[ph : ph + bh, pw : pw + bw] = np.where(cm, crop[..., c], 0.0)
            num = fft.irfft2(fft.rfft2(f_pad, workers=-1) * hxy, s=(nh, nw), workers=-1)
            den = fft.irfft2(fm * hxy, s=(nh, nw), workers=-1)
            num = num[ph : ph + bh, pw : pw + bw]
            den = den[ph : ph + bh, pw : pw + bw]
            ok = cm & (den > 1e-12)
            res = out[box][..., c]
            res[ok] = (num[ok] / den[ok]).astype(np.float32)
            out[box][..., c] = res
    return out
