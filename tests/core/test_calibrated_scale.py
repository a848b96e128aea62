"""The calibrated scale: 1 is a real face's full expression, 0 a face that only moves as a whole."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from facedrive_addon.core import points as P
from facedrive_addon.core.curves import CURVES, CurveParams, compute_curves, raw_curves
from tests.fixtures.fgnet import fgnet_to_points

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from scan_match import SCAN_OF  # noqa: E402
CAL = CurveParams(scale="CALIBRATED", noise_floor=0.0)


def test_a_face_that_leans_tilts_and_moves_moves_no_curve(fgnet):
    """A neutral face coming 30% closer to the camera, tilting by 15° and sliding across the image (the
    same points, a similarity per frame) is not an expression: every calibrated curve stays 0, where the
    paper's per-clip scale reads full expressions."""
    _, lm = fgnet
    face = fgnet_to_points(lm)[1]
    t = np.linspace(0.0, 1.0, 60)
    scale, angle, shift = 1.0 + 0.3 * t, np.radians(15.0) * np.sin(6 * t), np.c_[80 * t, -40 * t]
    c, s = np.cos(angle), np.sin(angle)
    centre = face.mean(axis=0)
    rel = face - centre
    frames = np.stack([(rel @ np.array([[c[k], s[k]], [-s[k], c[k]]])) * scale[k] + centre + shift[k]
                       for k in range(len(t))])
    assert np.abs(raw_curves(frames, CAL)).max() < 1e-9
    assert raw_curves(frames, CurveParams(noise_floor=0.0))[:, [3, 4]].max() > 0.99   # the paper's scale


@pytest.fixture(scope="module")
def ict(shared_data):
    from ict import ICT

    return ICT(shared_data / "ict_facekit")


def turned(ict, offset, yaw, pitch):
    """The points of the neutral head (plus ``offset``) turned by ``yaw`` and nodded by ``pitch`` (degrees)
    about a point 10 cm behind them, as a camera in front sees them."""
    from scipy.spatial.transform import Rotation

    p = ict.points(ict.neutral + offset)
    c = ict.points(ict.neutral).mean(axis=0) - (0.0, 0.0, 10.0)
    q = (p - c) @ Rotation.from_euler("yx", [yaw, pitch], degrees=True).as_matrix().T + c
    return np.c_[q[:, 0], -q[:, 1]] * 10.0


def other_faces(ict):
    """Ten faces other than the neutral the scale comes from, as offsets from it: faces sampled from all
    50 identity shapes (``ICT.sampled_face``, seeds 0–9; one identity shape alone above the first few
    is the neutral within a millimetre)."""
    return [ict.sampled_face(seed) - ict.neutral for seed in range(10)]


EXPRESSIONS = SCAN_OF
"""Each curve → the scan shapes whose sum is its full expression (scripts/scan_match.py)."""


def full_blink(ict, ident, offset, pair):
    """The weight of ICT's blink that shuts this face's eye: the scans' blink is one offset field for every
    face, and on eyes more open than the neutral's it leaves the lids apart (on sampled face 6, 0.036 eye
    distances, nearly a third of its opening). Shut is as the neutral's full blink leaves its lids (the
    lid middles the lids' own thickness apart): the weight that takes the lids' gap (along the open
    eye's upper-to-lower direction) there, where it is wider at 1 (1 where the lids meet or cross)."""
    def gap(face, w):
        p = turned(ict, face + w * offset, 0, 0)[list(pair)]
        rest = turned(ict, face, 0, 0)[list(pair)]
        return float((p[1] - p[0]) @ (rest[1] - rest[0]) / np.linalg.norm(rest[1] - rest[0]))

    g0, g1 = gap(ident, 0.0), gap(ident, 1.0)
    shut = gap(0.0, 1.0)                      # the neutral face's own full blink (its offset is the scan's)
    return max(1.0, (g0 - shut) / (g0 - g1))


@pytest.mark.parametrize("curve", CURVES)
def test_a_full_expression_of_other_faces_reads_near_one_and_moves_little_else(ict, curve):
    """Ten faces sampled from ICT's identities (other faces than the neutral the scale comes from) make each curve's full
    expression: that curve reads within 0.8 … 1.25, and a curve whose part of the face the expression
    leaves alone stays below 0.3. (A blink is the weight of the scan's blink that shuts the face's eye.)"""
    identities = other_faces(ict)
    k = CURVES.index(curve)
    offset = sum(ict.expressions[e] for e in EXPRESSIONS[curve])
    for ident in identities:
        w = full_blink(ict, ident, offset, (P.EYE_L_PAIR, P.EYE_R_PAIR)[k - 1]) if curve in ("eye_l", "eye_r") else 1.0
        frames = np.stack([turned(ict, ident, 0, 0), turned(ict, ident + w * offset, 0, 0)])
        r = raw_curves(frames, CAL)[1]
        assert 0.8 <= r[k] <= 1.25, (curve, r.round(3))
        others = [j for j in range(5) if j != k]
        assert r[others].max() < 0.3, (curve, r.round(3))


def test_the_papers_scale_is_still_table_1():
    from facedrive_addon.core.curves import normalise

    np.testing.assert_allclose(normalise(np.array([0, 1, 69, 93, 96, 97.0]))[:5],
                               [0, 0.0103, 0.7113, 0.9588, 0.9897], atol=5e-5)


def test_compute_curves_says_which_scale(fgnet):
    _, lm = fgnet
    res = compute_curves(fgnet_to_points(lm)[:100], params=CurveParams(scale="CALIBRATED"))
    assert res.raw.shape == (100, 5) and np.all(np.isfinite(res.raw))
    with pytest.raises(ValueError, match="scale must be one of"):
        CurveParams(scale="MAX")


OPPOSITES = {"eye_l": ("eyeWide_L", "eyeWide_R"), "eye_r": ("eyeWide_L", "eyeWide_R"),
             "brow": ("browDown_L", "browDown_R"), "face": ("mouthPucker", "mouthFrown_L", "mouthFrown_R")}
"""Each curve → scans that move its part of the face otherwise than its expression does: the lids opening
wider, the brows coming down in a frown, the mouth corners drawn in or down."""


@pytest.mark.parametrize("curve, scans", [(c, s) for c, ss in OPPOSITES.items() for s in ss])
def test_a_part_of_the_face_moving_the_other_way_is_not_its_expression(ict, curve, scans):
    """Eyes opened wide are no blink, a frown no raised brow, a pucker or a frown no smile: on the neutral
    face and ten sampled faces, each such scan in full leaves its curve below 0.1 (the goal a curve stays
    under where the face does not make its expression; measured as magnitudes, they read 0.4–0.5)."""
    k = CURVES.index(curve)
    for ident in [0.0] + other_faces(ict):
        frames = np.stack([turned(ict, ident, 0, 0), turned(ict, ident + ict.expressions[scans], 0, 0)])
        r = raw_curves(frames, CAL)[1]
        assert r[k] < 0.1, (curve, scans, r.round(3))


def test_the_mouth_curve_is_the_jaw_not_the_lips_parting(ict):
    """A broad smile that bares the teeth (both mouthSmile and both mouthUpperUp: the lips part by a fifth
    of a jaw's full opening) leaves the mouth curve near 0, and drives the face curve."""
    offset = sum(ict.expressions[e] for e in ("mouthSmile_L", "mouthSmile_R", "mouthUpperUp_L", "mouthUpperUp_R"))
    frames = np.stack([turned(ict, 0.0, 0, 0), turned(ict, offset, 0, 0)])
    gap = np.linalg.norm(frames[:, 0] - frames[:, 1], axis=1)
    e = np.linalg.norm(frames[0, P.index_of("P9")] - frames[0, P.index_of("P10")])
    assert (gap[1] - gap[0]) / e > 0.05                               # the lips do part
    r = raw_curves(frames, CAL)[1]
    assert r[0] < 0.1 and r[3] > 0.8, r.round(3)


def test_an_open_jaw_is_not_a_smile_and_a_smile_on_an_open_jaw_is(ict):
    """The jaw drags the mouth corners down by as much as a full smile lifts them (0.15 eye distances
    each): on ten sampled faces, ``jawOpen`` alone leaves the face curve below 0.1 (the goal a curve that
    the face does not move stays under), and ``jawOpen`` with both smiles reads both within 0.8 … 1.25."""
    identities = other_faces(ict)
    jaw = ict.expressions["jawOpen"]
    smile = ict.expressions["mouthSmile_L"] + ict.expressions["mouthSmile_R"]
    for ident in identities:
        rest = turned(ict, ident, 0, 0)
        open_ = raw_curves(np.stack([rest, turned(ict, ident + jaw, 0, 0)]), CAL)[1]
        both = raw_curves(np.stack([rest, turned(ict, ident + jaw + smile, 0, 0)]), CAL)[1]
        assert open_[3] < 0.1, open_.round(3)
        assert 0.8 <= both[0] <= 1.25 and 0.8 <= both[3] <= 1.25, both.round(3)


TURNS = [(25, 0), (-25, 0), (0, 15), (0, -15), (20, 10)]


@pytest.mark.parametrize("yaw, pitch", TURNS)
def test_a_head_that_only_turns_moves_no_curve(ict, yaw, pitch):
    """Issue 18's bound: the neutral face turning by ±25° or nodding by ±15° gives every curve below 0.1
    (the turn taken out from the nose tip and the eye corners, with this face's depths)."""
    r = raw_curves(np.stack([turned(ict, 0.0, 0, 0), turned(ict, 0.0, yaw, pitch)]), CAL)[1]
    assert r.max() < 0.1, r.round(3)


OPEN_TURNS = ("issue 18 open: a clip of one frame nodded by −15°: what the neutral frame's shape does not tell "
              "of the depths still reads the nod as up to 0.12 of a smile on faces sampled from ICT's identities "
              "(the corners seen to rise along a smile's way); one frame tells the depths too little to hold "
              "against the shape's (a clip of turns tells them: test_a_clip_of_turns_moves_no_curve_on_other_faces)")


@pytest.mark.parametrize("yaw, pitch", [t if t != (0, -15) else pytest.param(*t, marks=pytest.mark.xfail(strict=True, reason=OPEN_TURNS))
                                        for t in TURNS])
def test_other_faces_that_only_turn_move_no_curve(ict, yaw, pitch):
    """The same on ten faces sampled from ICT's identities, whose depths are not the neutral's."""
    for ident in other_faces(ict):
        r = raw_curves(np.stack([turned(ict, ident, 0, 0), turned(ict, ident, yaw, pitch)]), CAL)[1]
        assert r.max() < 0.1, r.round(3)


def _turning(n=50):
    """Yaw and pitch (degrees) of the rendered turn films (scripts/film_ict.py --turn): ±25° and ±15°."""
    t = np.linspace(0.0, 1.0, n)
    return 25.0 * np.sin(2 * np.pi * t), 15.0 * np.sin(4 * np.pi * t)


@pytest.mark.parametrize("near", [False, True], ids=["from afar", "near the lens"])
def test_a_clip_of_turns_moves_no_curve_on_other_faces(ict, near):
    """Issue 18's bound on a clip: ICT's neutral and ten faces sampled from its identities, keeping still
    while the head turns ±25° and nods ±15° for two seconds, from afar (orthographic) and 60 cm before
    the lens (given): every curve stays below 0.1. The depths the neutral frame's shape does not tell
    come from the clip's turns (curves.depths_from_turns; from the shape's depths alone these clips read
    up to 0.27 from afar and 0.38 near the lens)."""
    from tests.core.test_head_pose import pinhole

    yaw, pitch = _turning()
    for ident in [np.zeros_like(ict.neutral)] + other_faces(ict):
        if near:
            frames = np.stack([pinhole(ict, ident, y, p, NEAR) for y, p in zip(yaw, pitch)])
            r = raw_curves(frames, _lens())
        else:
            r = raw_curves(np.stack([turned(ict, ident, y, p) for y, p in zip(yaw, pitch)]), CAL)
        assert r.max() < 0.1, r.max(axis=0).round(3)


def test_a_performance_while_the_head_turns_reads_back_its_weights(ict):
    """The known performance (scripts/film_ict.py: jaw, blinks, a wink, a smile, raised brows) made by ten
    sampled faces while the head turns by up to 15° and nods by up to 8°, 60 cm before the lens: the
    calibrated curves from the true points against the weights, r ≥ 0.9 and RMSE ≤ 0.1 per channel (the
    depths taken from the turns do not take the expressions with them; from the shape's depths alone the
    face curve's RMSE read 0.133)."""
    from film_ict import CHANNELS, performance

    from tests.core.test_head_pose import pinhole

    n = 150
    weights = performance(n)
    shapes = [sum(ict.expressions[k] for k in keys) for keys in CHANNELS.values()]
    t = np.linspace(0.0, 1.0, n)
    yaw, pitch = 15.0 * np.sin(3 * np.pi * t), 8.0 * np.sin(4.6 * np.pi * t)
    for ident in other_faces(ict):
        frames = np.stack([pinhole(ict, ident + sum(w * s for w, s in zip(row, shapes)), y, p, NEAR)
                           for row, y, p in zip(weights, yaw, pitch)])
        got = raw_curves(frames, _lens())
        for k, curve in enumerate(CURVES):
            r = np.corrcoef(got[:, k], weights[:, k])[0, 1]
            rmse = np.sqrt(np.mean((got[:, k] - weights[:, k]) ** 2))
            assert r >= 0.9 and rmse <= 0.1, (curve, round(r, 3), round(rmse, 3))


def test_a_smile_turned_away_is_still_a_smile(ict):
    smile = ict.expressions["mouthSmile_L"] + ict.expressions["mouthSmile_R"]
    frames = np.stack([turned(ict, 0.0, 0, 0), turned(ict, smile, 20, 10)])
    r = raw_curves(frames, CAL)[1]
    assert 0.8 <= r[3] <= 1.25 and r[[0, 4]].max() < 0.1, r.round(3)


NEAR = 60.0
"""cm from the camera to the nose tip: the rendered test scenes' (an 85 mm lens on a 240 px frame, the head
filling about half of it), as near as a webcam's."""


def _lens():
    from tests.core.test_head_pose import CENTRE, FOCAL

    return CurveParams(scale="CALIBRATED", noise_floor=0.0, focal_px=FOCAL, centre=tuple(CENTRE))


@pytest.mark.parametrize("yaw, pitch", TURNS)
def test_a_head_that_only_turns_near_the_lens_moves_no_curve_given_the_lens(ict, yaw, pitch):
    """The neutral face turning near the camera, as a pinhole camera sees it: with the lens (its focal
    length and optical centre), every curve stays below 0.1; as if from afar (no lens) the same turn
    reads as expression above that (the error this guards against: the nearer parts of a turning face
    move farther across than a distant camera's view has them)."""
    from tests.core.test_head_pose import pinhole

    frames = np.stack([pinhole(ict, 0.0, 0, 0, NEAR), pinhole(ict, 0.0, yaw, pitch, NEAR)])
    with_lens = raw_curves(frames, _lens())[1]
    from_afar = raw_curves(frames, CAL)[1]
    assert with_lens.max() < 0.1, with_lens.round(3)
    if (yaw, pitch) in ((25, 0), (-25, 0), (20, 10)):
        assert from_afar.max() > 0.1, from_afar.round(3)


def test_a_smile_turned_away_near_the_lens_is_still_a_smile(ict):
    from tests.core.test_head_pose import pinhole

    smile = ict.expressions["mouthSmile_L"] + ict.expressions["mouthSmile_R"]
    r = raw_curves(np.stack([pinhole(ict, 0.0, 0, 0, NEAR), pinhole(ict, smile, 20, 10, NEAR)]), _lens())[1]
    assert 0.8 <= r[3] <= 1.25 and r[[0, 4]].max() < 0.1, r.round(3)


def test_the_lens_must_be_a_lens():
    with pytest.raises(ValueError, match="focal_px"):
        CurveParams(focal_px=0.0)
    with pytest.raises(ValueError, match="focal_px"):
        CurveParams(focal_px=float("nan"))
    with pytest.raises(ValueError, match="centre"):
        CurveParams(focal_px=500.0, centre=(1.0, float("inf")))


def test_dead_zone_and_gain_per_curve(fgnet):
    _, lm = fgnet
    pts = fgnet_to_points(lm)[:100]
    plain = raw_curves(pts, CAL)
    tuned = raw_curves(pts, CurveParams(scale="CALIBRATED", noise_floor=0.0, dead_zone=(0.2, 0, 0, 0, 0.5),
                                        gain=(1.0, 2.0, 1.0, 1.0, 1.0)))
    np.testing.assert_allclose(tuned[:, 0], np.maximum(plain[:, 0] - 0.2, 0) / 0.8)
    np.testing.assert_allclose(tuned[:, 1], 2.0 * plain[:, 1])
    np.testing.assert_allclose(tuned[:, [2, 3]], plain[:, [2, 3]])
    assert np.all(tuned[plain[:, 4] <= 0.5, 4] == 0)
    with pytest.raises(ValueError, match="dead_zone"):
        CurveParams(dead_zone=(1.0, 0, 0, 0, 0))
    with pytest.raises(ValueError, match="gain"):
        CurveParams(gain=(1, 1, 1, 1, float("nan")))


def test_a_known_performance_reads_back_from_other_faces_true_points(ict):
    """The performance the rendered check films (``scripts/film_ict.py``: jaw, blinks, a wink, a smile,
    raised brows, overlapping) made by ten sampled faces, not the neutral the scale comes from, seen
    by a pinhole camera 60 cm away: the calibrated curves from the true points against the weights that
    made them, per channel r ≥ 0.9 and RMSE ≤ 0.1 (issue 18's goal; what is left for the tracker)."""
    from film_ict import CHANNELS, performance

    from tests.core.test_head_pose import pinhole

    weights = performance(150)
    shapes = [sum(ict.expressions[k] for k in keys) for keys in CHANNELS.values()]
    identities = other_faces(ict)
    for ident in identities:
        frames = np.stack([pinhole(ict, ident + sum(w * s for w, s in zip(row, shapes)), 0, 0, 60.0)
                           for row in weights])
        got = raw_curves(frames, CAL)
        for k, curve in enumerate(CURVES):
            r = np.corrcoef(got[:, k], weights[:, k])[0, 1]
            rmse = np.sqrt(np.mean((got[:, k] - weights[:, k]) ** 2))
            assert r >= 0.9 and rmse <= 0.1, (curve, round(r, 3), round(rmse, 3))
