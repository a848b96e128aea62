import numpy as np
import pytest

from facedrive_addon.core import points as P
from facedrive_addon.core.curves import (CURVE_PROPS, CurveParams, bridge_gaps, compute_curves, normalise,
                                         raw_curves, to_local)
from facedrive_addon.core.fitting import FitSettings

TABLE1_B = [0, 1, 69, 93, 96]
TABLE1_B_NORM = [0, 0.0103, 0.7113, 0.9588, 0.9897]


def neutral_face(n_frames=1):
    """A plausible frontal face, image pixels (y down), subject's left on the image right."""
    base = {
        "P1": (200, 262), "P2": (200, 278), "P3": (228, 270), "P4": (172, 270),
        "P5": (240, 176), "P6": (160, 176), "P7": (240, 188), "P8": (160, 188),
        "P9": (258, 182), "P10": (142, 182), "P11": (238, 158), "P12": (162, 158),
        "P13": (262, 164), "P14": (138, 164), "N": (200, 228),
    }
    pts = np.array([base[p.id] for p in P.POINTS], dtype=float)
    return np.repeat(pts[None], n_frames, axis=0)


def test_paper_table_1():
    b_prime = normalise(np.array(TABLE1_B + [97], dtype=float))
    np.testing.assert_allclose(b_prime[:5], TABLE1_B_NORM, atol=5e-5)


def test_paper_table_1_through_the_points():
    """Mouth openings A_1j = A_11 + B_j (lower lip moving down) give the paper's B'."""
    pts = neutral_face(6)
    pts[:, P.index_of("P2"), 1] += np.array(TABLE1_B + [97], dtype=float)
    raw = raw_curves(pts)
    np.testing.assert_allclose(raw[:5, 0], TABLE1_B_NORM, atol=5e-5)


def test_no_motion_normalises_to_zero_not_nan():
    raw = raw_curves(neutral_face(20))
    assert np.all(raw == 0.0)
    res = compute_curves(neutral_face(20))
    assert np.all(res.fitted == 0.0) and not np.isnan(res.fitted).any()


def test_local_frame_is_nose_origin_y_up():
    loc = to_local(neutral_face(1))
    assert np.all(loc[0, P.NOSE] == 0)
    assert loc[0, P.index_of("P11"), 1] > 0 > loc[0, P.index_of("P2"), 1]     # brows up, lips down
    assert loc[0, P.index_of("P9"), 0] > 0                                       # subject's left: image right


def test_stabilisation_removes_head_roll_and_scale():
    rng = np.random.default_rng(1)
    pts = neutral_face(30)
    nose = pts[0, P.NOSE]
    for j in range(30):
        a, s = rng.uniform(-0.3, 0.3), rng.uniform(0.8, 1.2)
        R = s * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        pts[j] = (pts[j] - nose) @ R.T + nose + rng.uniform(-20, 20, 2)
    moving = raw_curves(pts)
    assert moving[:, 3].max() > 0.5                       # unstabilised, the roll reads as expression
    stable = to_local(pts, stabilise=True)
    np.testing.assert_allclose(stable, stable[:1].repeat(30, 0), atol=1e-9)


def test_face_and_brow_weights():
    pts = neutral_face(3)
    pts[1, P.index_of("P3"), 0] += 10            # only the left mouth corner moves
    pts[2, P.index_of("P13"), 1] -= 10           # only the left brow corner
    raw = raw_curves(pts, CurveParams(alpha=1, beta=1, gamma=1))
    assert raw[1, 3] == pytest.approx(0.25) and raw[2, 3] == 0
    raw = raw_curves(pts, CurveParams(brow_weights=(0, 0, 1, 0)))
    assert raw[2, 4] == pytest.approx(1.0)
    raw = raw_curves(pts, CurveParams(brow_weights=(1, 1, 1, 1)))
    assert raw[2, 4] == pytest.approx(0.25)


def test_neutral_frame_can_be_chosen():
    pts = neutral_face(5)
    pts[:, P.index_of("P2"), 1] += [4, 0, 2, 4, 6]
    raw = raw_curves(pts, CurveParams(neutral=1))
    np.testing.assert_allclose(raw[:, 0], [4 / 6, 0, 2 / 6, 4 / 6, 1])


def test_gaps_are_bridged_and_reported():
    pts = neutral_face(40)
    pts[:, P.index_of("P2"), 1] += np.linspace(0, 20, 40)
    truth = pts.copy()
    pts[10:15, P.index_of("P2")] = np.nan
    pts[0, P.index_of("N")] = np.nan                       # lost at the neutral frame
    valid = np.ones((40, 15), bool)
    valid[30, P.index_of("P5")] = False
    bridged, rep = bridge_gaps(pts, valid)
    assert not np.isnan(bridged).any()
    np.testing.assert_allclose(bridged[:, P.index_of("P2")], truth[:, P.index_of("P2")])
    assert rep.per_point() == {"P2": (5, 5), "P5": (1, 1), "N": (1, 1)}
    res = compute_curves(pts, valid=valid)
    assert not np.isnan(res.fitted).any()
    assert any("P2 5 frames" in w for w in res.warnings)
    assert any("neutral frame" in w and "N" in w for w in res.warnings)


def test_eye_corners_on_one_spot_are_bridged_not_the_fit_refused():
    """A frame whose eye corners sit on one spot (a marker dragged onto the other in the Clip Editor, a
    slip) has no eye-corner frame: its corners are bridged from the frames beside it and reported, and
    the curves are made (before, the whole fit was refused)."""
    pts = neutral_face(40)
    pts[:, P.index_of("P2"), 1] += np.linspace(0, 20, 40)
    pts[25, P.index_of("P9")] = pts[25, P.index_of("P10")]
    res = compute_curves(pts, params=CurveParams(scale="CALIBRATED"))
    assert np.isfinite(res.fitted).all()
    assert res.gaps.per_point() == {"P9": (1, 1), "P10": (1, 1)}
    assert any("P9" in w for w in res.warnings)
    pts[:, P.index_of("P9")] = pts[:, P.index_of("P10")]
    with pytest.raises(ValueError, match=r"P9 \(eye corner L\)"):
        compute_curves(pts)


def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match=r"\(F, 15, 2\)"):
        compute_curves(np.zeros((10, 14, 2)))
    with pytest.raises(ValueError, match="at least 2 frames"):
        compute_curves(neutral_face(1))
    pts = neutral_face(10)
    pts[:, P.index_of("P7")] = np.nan
    with pytest.raises(ValueError, match=r"P7 \(lower eyelid L\)"):
        compute_curves(pts)
    pts = neutral_face(10)
    pts[3, 2, 0] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        compute_curves(pts)
    with pytest.raises(ValueError, match="neutral frame 12 is outside"):
        compute_curves(neutral_face(10), params=CurveParams(neutral=12))
    with pytest.raises(ValueError, match="brow_weights"):
        CurveParams(brow_weights=(0, 0, 0, 0))


def test_result_shapes_and_range():
    rng = np.random.default_rng(3)
    pts = neutral_face(120) + rng.normal(0, 2, (120, 15, 2))
    res = compute_curves(pts, frames=np.arange(1, 121), fit=FitSettings())
    assert res.raw.shape == res.fitted.shape == (120, 5)
    assert res.fitted.min() >= 0 and res.fitted.max() <= 1
    assert res.fit.mode == "POLYNOMIAL" and res.fit.coefficients.shape == (16, 5)
    assert CURVE_PROPS == ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")
