import warnings

import numpy as np
import pytest

from facedrive_addon.core.fitting import CurveFit, FitSettings, fit_curves

PAPER_FRAMES = 156           # 6.24 s at 25 fps


def smooth_curve(x, n):
    """A smooth 'laugh' in [0, 1] over n frames (representable by a low-degree polynomial closely)."""
    t = (x - x[0]) / (n - 1)
    return 0.5 - 0.4 * np.cos(2 * np.pi * 1.5 * t) * np.exp(-t)


def band_limited(n, seed, max_hz=2.0, fps=25.0):
    """A random curve in [0.05, 0.95] with all content below max_hz."""
    rng = np.random.default_rng(seed)
    x = np.arange(n, dtype=float)
    fr = rng.uniform(0.05, max_hz, 40) / fps
    ph = rng.uniform(0, 2 * np.pi, 40)
    am = rng.uniform(0.2, 1, 40) / np.sqrt(fr)
    y = (am * np.sin(2 * np.pi * fr * x[:, None] + ph)).sum(axis=1)
    return x, (y - y.min()) / np.ptp(y) * 0.9 + 0.05


def test_degree_15_on_the_papers_156_frames_is_exact_and_well_conditioned():
    x = np.arange(1, PAPER_FRAMES + 1, dtype=float)
    y = smooth_curve(x, PAPER_FRAMES)
    with warnings.catch_warnings():
        warnings.simplefilter("error")                   # any conditioning warning fails the test
        fit = fit_curves(x, np.stack([y] * 5, axis=1), FitSettings(mode="POLYNOMIAL"))
    assert fit.mode == "POLYNOMIAL" and fit.degree == 15 and not fit.warnings
    assert fit.coefficients.shape == (16, 5)
    np.testing.assert_allclose(fit.evaluate(x), np.stack([y] * 5, axis=1), atol=1e-3)


def test_auto_uses_the_paper_polynomial_for_short_clips_and_says_so():
    x = np.arange(PAPER_FRAMES, dtype=float)
    fit = fit_curves(x, smooth_curve(x, PAPER_FRAMES))
    assert fit.mode == "POLYNOMIAL" and "paper" in fit.reason and "degree 15" in fit.reason


def test_coefficient_table_reproduces_the_curves():
    x = np.arange(PAPER_FRAMES, dtype=float)
    y = np.stack([smooth_curve(x, PAPER_FRAMES) ** k for k in range(1, 6)], axis=1)
    fit = fit_curves(x, y)
    again = CurveFit.from_dict(fit.to_dict())
    np.testing.assert_array_equal(again.evaluate(x), fit.evaluate(x))
    # The table alone (Legendre basis over the fitted frame range) gives the curves.
    from numpy.polynomial import legendre
    u = (2 * x - (x[0] + x[-1])) / (x[-1] - x[0])
    np.testing.assert_allclose(np.clip(legendre.legval(u, fit.coefficients).T, 0, 1), fit.evaluate(x), atol=1e-12)


def test_clamped_to_unit_interval():
    x = np.arange(50, dtype=float)
    y = np.where(x < 25, -0.2, 1.3)
    out = fit_curves(x, y).evaluate(x)
    assert out.min() == 0.0 and out.max() == 1.0


def test_short_clip_lowers_the_degree_and_says_so():
    x = np.arange(7, dtype=float)
    fit = fit_curves(x, x / 6)
    assert fit.degree == 6
    assert any("lowered from 15 to 6" in w for w in fit.warnings)
    np.testing.assert_allclose(fit.evaluate(x)[:, 0], x / 6, atol=1e-9)


def test_two_frames_fit_a_line():
    fit = fit_curves([0, 1], [0.0, 1.0])
    assert fit.degree == 1
    np.testing.assert_allclose(fit.evaluate([0, 0.5, 1])[:, 0], [0, 0.5, 1])


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("sigma", [0.0, 0.01, 0.02, 0.05])
def test_long_clip_error_bound(seed, sigma):
    """The bound stated in fitting.py's docstring, on an 18,000-frame (12-minute) clip."""
    x, y = band_limited(18_000, seed)
    noisy = y + np.random.default_rng(100 + seed).normal(0, sigma, y.size)
    fit = fit_curves(x, noisy)
    assert fit.mode == "WINDOWED" and "cannot follow" in fit.reason
    err = fit.evaluate(x)[:, 0] - y
    assert np.sqrt(np.mean(err ** 2)) <= 0.5 * sigma + 0.005
    assert np.abs(err).max() <= 2.5 * sigma + 0.015


def test_windowed_blend_is_continuous_and_covers_the_ends():
    x, y = band_limited(1000, 7)
    fit = fit_curves(x, y, FitSettings(mode="WINDOWED"))
    fine = np.linspace(0, 999, 20_000)
    v = fit.evaluate(fine)[:, 0]
    assert np.abs(np.diff(v)).max() < 0.01                     # no jumps between windows
    np.testing.assert_allclose(fit.evaluate([0, 999])[:, 0], y[[0, 999]], atol=0.01)


def test_spline_mode():
    x, y = band_limited(800, 3)
    noisy = y + np.random.default_rng(5).normal(0, 0.02, y.size)
    fit = fit_curves(x, np.stack([noisy, np.full_like(noisy, 0.3)], axis=1), FitSettings(mode="SPLINE"))
    out = fit.evaluate(x)
    assert np.sqrt(np.mean((out[:, 0] - y) ** 2)) < 0.012
    np.testing.assert_allclose(out[:, 1], 0.3, atol=1e-9)        # a constant curve stays constant
    np.testing.assert_allclose(CurveFit.from_dict(fit.to_dict()).evaluate(x), out)


def test_bad_input():
    with pytest.raises(ValueError, match="at least 2 frames"):
        fit_curves([3.0], [0.5])
    with pytest.raises(ValueError, match="NaN"):
        fit_curves([0, 1, 2], [0, np.nan, 1])
    with pytest.raises(ValueError, match="increasing"):
        fit_curves([0, 2, 1], [0, 1, 0])
    with pytest.raises(ValueError, match=r"\(F,\)"):
        fit_curves([0, 1, 2], [0, 1])
    with pytest.raises(ValueError, match="fit mode"):
        FitSettings(mode="CUBIC")
    with pytest.raises(ValueError, match="weights"):
        fit_curves([0, 1, 2], [0, 1, 0], weights=[0, 0, 0])


def test_auto_keeps_a_short_clips_blink():
    """75 frames (3 s) with a blink five frames wide: the paper's degree-15 polynomial flattens it, so
    AUTO fits the cross-validated smoothing spline instead, keeps the blink and says why; the paper's
    mode stays as it was when chosen."""
    x = np.arange(75.0)
    blink = np.where(np.abs(x - 52) <= 2.5, 0.5 + 0.5 * np.cos(np.pi * (x - 52) / 3.0), 0.0)
    y = np.clip(blink + np.random.default_rng(0).normal(0.0, 0.02, 75), 0, None)
    auto = fit_curves(x, y)
    paper = fit_curves(x, y, FitSettings(mode="POLYNOMIAL"))
    assert paper.evaluate(x)[50:55].max() < 0.8                    # what the paper's polynomial does to it
    assert auto.mode == "SPLINE" and "keeps the peaks" in auto.reason
    assert auto.evaluate(x)[50:55].max() >= 0.8
    assert np.abs(auto.evaluate(x)[:40]).max() < 0.1                 # and adds nothing where the eye is open


def test_auto_keeps_the_polynomial_for_noise():
    """Noise has no peak to keep: the spline smooths it away too, and AUTO stays the paper's."""
    x = np.arange(120.0)
    y = np.abs(np.random.default_rng(1).normal(0.0, 0.3, (120, 2)))
    assert fit_curves(x, y).mode == "POLYNOMIAL"
