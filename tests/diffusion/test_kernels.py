"""1D kernels of the diffusion blur: discrete Gaussian, recursive filter design and boundaries."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion import discrete_gaussian as dg
from skinbake.diffusion import iir_young_van_vliet as iir
from skinbake.diffusion.fir_truncated import fir_block


@pytest.mark.parametrize("t", [0.0, 0.01, 0.09, 0.64, 2.0, 3.9])
def test_discrete_gaussian_sums_to_one_with_variance_t(t):
    # Lindeberg 1990: T(n; t) has unit sum and variance exactly t, for every t >= 0.
    k = dg.discrete_gaussian_kernel(t, 20)
    n = np.arange(-20, 21)
    assert k.sum() == pytest.approx(1.0, abs=1e-12)
    assert (k * n**2).sum() == pytest.approx(t, abs=1e-9)
    assert np.all(k >= 0)


def test_discrete_gaussian_semigroup():
    # T(s) * T(t) = T(s + t): the composition a stack of incremental blurs relies on.
    a = dg.discrete_gaussian_kernel(0.3, 20)
    b = dg.discrete_gaussian_kernel(1.1, 20)
    ab = np.convolve(a, b)[20:-20]
    assert np.abs(ab - dg.discrete_gaussian_kernel(1.4, 20)).max() < 1e-12


def _line(x1d, mask1d, sigma_texels, method, order=5):
    """Run one 1D pass on a single line (spacing 1 mm per texel, sigma in mm = texels)."""
    x = np.ascontiguousarray(x1d, dtype=np.float32)[:, None]
    m = np.ascontiguousarray(mask1d, dtype=bool)[:, None]
    out = np.empty_like(x)
    lsp = np.zeros((1, 1), np.float32)
    lsig = np.log(np.array([sigma_texels], dtype=np.float64))
    full = bool(m.all())
    if method == "iir":
        iir.iir_block(x, m, 1, full, 0, lsp, lsig, iir.coefficient_table(order), iir.section_multiplicity(order),
                      dg.table(), out)
    else:
        fir_block(x, m, 1, full, 0, lsp, lsig, 6.0, dg.table(), out)
    return out[:, 0].astype(np.float64)


@pytest.mark.parametrize("order", [3, 5])
def test_vyv_design_has_unit_gain_and_variance_sigma2(order):
    sig = np.array([2.0, 5.0, 27.0, 300.0])
    sec = iir.vyv_sections(sig, order)
    mult = iir.section_multiplicity(order)
    # unit DC gain of the causal filter: sum_k r_k / (1 - p_k) = 1 (conjugates included)
    p = sec[..., 0] + 1j * sec[..., 1]
    r = sec[..., 2] + 1j * sec[..., 3]
    gain = np.real((mult[None, :] * (r / (1 - p))).sum(axis=1))
    assert np.allclose(gain, 1.0, atol=1e-9)
    assert np.all(np.abs(p) < 1)
    # measured variance of the impulse response equals sigma^2 (Getreuer 2013 sec. 5.2 design)
    n = 4001
    for s in sig[:3]:
        x = np.zeros(n)
        x[n // 2] = 1.0
        y = _line(x, np.ones(n, bool), s, "iir", order)
        rr = np.arange(n) - n // 2
        assert (y * rr**2).sum() / y.sum() == pytest.approx(s**2, rel=2e-3)


@pytest.mark.parametrize("order,tol", [(3, 0.015), (5, 0.002)])
def test_recursive_impulse_response_is_gaussian(order, tol):
    # Relative L2 distance of the impulse response to the sampled Gaussian: about
    # 1.3e-2 (order 3) and 1.3e-3 (order 5), independent of sigma.
    n = 1001
    x = np.zeros(n)
    x[n // 2] = 1.0
    r = np.arange(n) - n // 2
    for s in (3.0, 10.0, 40.0):
        y = _line(x, np.ones(n, bool), s, "iir", order)
        g = np.exp(-(r**2) / (2 * s * s))
        g /= g.sum()
        assert np.linalg.norm(y - g) / np.linalg.norm(g) < tol


@pytest.mark.parametrize("order", [3, 5])
def test_right_boundary_equals_zero_extension(order):
    # A run ending at texel 199: the Triggs-Sdika style start of the backward pass
    # must give exactly what filtering the zero-extended signal on a longer line gives.
    rng = np.random.default_rng(0)
    n = 600
    x = rng.random(n)
    seg = np.zeros(n, bool)
    seg[:200] = True
    got = _line(x, seg, 12.0, "iir", order)[:200]
    xz = np.where(seg, x, 0.0)
    num = _line(xz, np.ones(n, bool), 12.0, "iir", order)
    den = _line(seg.astype(float), np.ones(n, bool), 12.0, "iir", order)
    # on an all-inside line the kernel normalises by the (near-1) response to ones;
    # undo it to compare normalised convolutions
    ones = _line(np.ones(n), np.ones(n, bool), 12.0, "iir", order)
    ref = (num * ones)[:200] / (den * ones)[:200]
    assert np.abs(got - ref).max() < 1e-5


def test_runs_are_independent_across_a_gap():
    # Texels beyond a one-texel gap (another chart) never contribute.
    n = 300
    x = np.zeros(n)
    x[151:] = 1000.0
    mask = np.ones(n, bool)
    mask[150] = False
    for method in ("iir", "fir"):
        y = _line(x, mask, 20.0, method)
        assert np.all(y[:150] == 0.0)
        assert np.allclose(y[151:], 1000.0, rtol=1e-5)


def test_small_sigma_uses_exact_discrete_gaussian():
    # sigma 0.8 texel (the first skin Gaussian at 10 texels/mm): variance 0.64 exactly.
    n = 101
    x = np.zeros(n)
    x[50] = 1.0
    for method in ("iir", "fir"):
        y = _line(x, np.ones(n, bool), 0.8, method)
        r = np.arange(n) - 50
        assert y.sum() == pytest.approx(1.0, abs=1e-6)
        assert (y * r**2).sum() == pytest.approx(0.64, abs=1e-5)


@pytest.mark.parametrize("order", [3, 5])
def test_fast_path_equals_general_kernels(order):
    # full_lines.full_uniform_block (blocks inside the mask, uniform stretch) computes the
    # same filters as iir_block / fir_block: same coefficients, run ends and normalisation.
    from skinbake.diffusion.full_lines import full_uniform_block

    rng = np.random.default_rng(order)
    coef = iir.coefficient_table(order)
    mult = iir.section_multiplicity(order)
    lsp = np.full((1, 1), np.log(0.5), np.float32)
    for nn, ll in ((300, 7), (40, 64), (3, 5)):
        x = rng.random((nn, 3 * ll)).astype(np.float32)
        m = np.ones((nn, ll), bool)
        for sig in ([0.3, 0.3, 0.3], [1.5, 3.0, 30.0], [100.0, 5.0, 0.01]):
            lsig = np.log(np.array(sig))
            for mode, trunc in ((0, 4.0), (1, 4.0), (1, 6.0)):
                fast = np.empty_like(x)
                ref = np.empty_like(x)
                full_uniform_block(mode, x, 3, float(lsp[0, 0]), lsig, coef, mult, trunc, dg.table(), fast)
                if mode == 0:
                    iir.iir_block(x, m, 3, True, 0, lsp, lsig, coef, mult, dg.table(), ref)
                else:
                    fir_block(x, m, 3, True, 0, lsp, lsig, trunc, dg.table(), ref)
                assert np.abs(fast - ref).max() < 1e-5, (nn, sig, mode)
