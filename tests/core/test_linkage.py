import math

import numpy as np
import pytest

from facedrive_addon.core.linkage import (crank_amplitude, crank_at_widest, crank_continuous, crank_of_mouth, crank_opening,
                                          crank_from_curve, jaw_angle)

ALPHA = math.radians(12.0)


@pytest.mark.parametrize("theta2_deg, beta_deg, tol", [
    (0.0, 0.0, 1e-9), (30.0, 1.5, 0.05), (90.0, 9.9, 0.05), (180.0, 23.0, 0.5), (360.0, 0.0, 1e-9)])
def test_spec_check_values(theta2_deg, beta_deg, tol):
    """SPEC §4's check values (α = 12°: β ≈ 1.5°, 9.9°, 23°), to the half of their last printed digit."""
    assert math.degrees(jaw_angle(math.radians(theta2_deg), ALPHA)) == pytest.approx(beta_deg, abs=tol)


def test_equations_4_to_6_literally():
    """θ1 from the law of cosines (eqs. 4-5) equals the signed angle of B' seen from O."""
    t2 = np.linspace(0, 2 * np.pi, 721)
    oc, bc = 1.0, math.sin(ALPHA)
    phi = math.pi / 2 - ALPHA + t2
    theta1 = np.arctan2(bc * np.sin(phi), oc - bc * np.cos(phi))
    np.testing.assert_allclose(jaw_angle(t2, ALPHA), ALPHA - theta1, atol=1e-12)


def test_beta_stays_in_zero_to_two_alpha_and_peaks_at_widest():
    t2 = np.linspace(-4 * np.pi, 4 * np.pi, 20001)
    beta = jaw_angle(t2, ALPHA)
    assert beta.min() >= 0.0 and beta.max() <= 2 * ALPHA + 1e-12
    assert jaw_angle(crank_at_widest(ALPHA), ALPHA) == pytest.approx(2 * ALPHA, abs=1e-9)
    assert beta.max() == pytest.approx(2 * ALPHA, abs=1e-6)


def test_speed_is_non_uniform():
    """The point of the linkage: the jaw opens slowly at first, then fast."""
    t2 = np.radians([0, 30, 60, 90])
    steps = np.diff(jaw_angle(t2, ALPHA))
    assert steps[0] < steps[1] < steps[2]


def test_modes():
    assert crank_amplitude(1.0, ALPHA) == pytest.approx(crank_at_widest(ALPHA))
    assert crank_amplitude(0.0, ALPHA) == 0.0
    assert crank_continuous(1.5) == pytest.approx(math.pi)          # ω = 2π/3 rad/s
    l1 = np.concatenate([np.linspace(0, 1, 26), np.linspace(1, 0, 26)[1:], np.zeros(10)])
    th = crank_from_curve(l1, 1 / 25, ALPHA)
    assert th[0] == 0 and th.min() >= 0 and th.max() <= crank_at_widest(ALPHA)
    assert np.all(np.diff(th[:26]) > 0)           # opening while l1 rises
    assert np.all(np.diff(th[26:51]) < 0)         # closing while it falls
    assert np.all(np.diff(th[51:]) == 0)          # holding where it is flat


@pytest.mark.parametrize("alpha", [0.0, -0.1, math.pi / 2, float("nan")])
def test_bad_alpha(alpha):
    with pytest.raises(ValueError, match="α"):
        jaw_angle(0.3, alpha)


def test_bad_crank_inputs():
    with pytest.raises(ValueError, match="θ2"):
        jaw_angle(float("nan"), ALPHA)
    with pytest.raises(ValueError, match="dt_s"):
        crank_from_curve([0, 1], 0.0, ALPHA)
    with pytest.raises(ValueError, match="mouth curve"):
        crank_from_curve([0, float("nan")], 0.04, ALPHA)


def test_opening_mode_opens_the_jaw_in_proportion_to_the_mouth_curve():
    l1 = np.linspace(0.0, 1.0, 101)
    theta = crank_opening(l1, ALPHA)
    np.testing.assert_allclose(jaw_angle(theta, ALPHA), 2 * ALPHA * l1, atol=1e-5)
    assert np.all(np.diff(theta) > 0) and theta[0] == 0.0
    assert theta[-1] == pytest.approx(crank_at_widest(ALPHA))
    assert crank_opening(-0.5, ALPHA) == 0.0 and crank_opening(2.0, ALPHA) == pytest.approx(crank_at_widest(ALPHA))
    # The default mode damps small openings (the linkage's S-shape); this one does not.
    assert jaw_angle(crank_amplitude(0.1, ALPHA), ALPHA) < 0.05 * 2 * ALPHA
    assert crank_of_mouth("OPENING", 0.1, ALPHA) == pytest.approx(crank_opening(0.1, ALPHA))
    with pytest.raises(ValueError, match="not a function of the mouth curve"):
        crank_of_mouth("CURVE", 0.1, ALPHA)


def test_one_crank_angle_gives_what_an_array_of_them_gives():
    """The per-frame handler's plain-float path against the array path (eqs. 4–6 both)."""
    t2 = np.linspace(-3 * np.pi, 5 * np.pi, 2001)
    one_by_one = np.array([jaw_angle(float(t), ALPHA) for t in t2])
    np.testing.assert_allclose(one_by_one, jaw_angle(t2, ALPHA), rtol=0, atol=1e-12)
    assert isinstance(jaw_angle(1.0, ALPHA), float) and isinstance(jaw_angle(1, ALPHA), float)
    with pytest.raises(ValueError, match="θ2"):
        jaw_angle(float("inf"), ALPHA)
