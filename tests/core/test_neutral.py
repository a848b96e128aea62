"""The neutral frame picked from the clip: where the face is most at rest."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from facedrive_addon.core.curves import CurveParams, compute_curves, raw_curves
from facedrive_addon.core.neutral import pick_neutral
from tests.core.test_calibrated_scale import EXPRESSIONS, turned
from tests.fixtures.fgnet import fgnet_to_points

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))


@pytest.fixture(scope="module")
def ict(shared_data):
    from ict import ICT

    return ICT(shared_data / "ict_facekit")


def performance(ict, identity, rng, n=80):
    """An ICT face (one identity) through a performance that starts mid-expression, as a clip cut
    mid-word does: all five expressions at once over the first 8 frames, then bursts of one expression
    (12 frames long, at 0.4–0.9) starting every 10 frames with a chance of 0.5, the head turning a few
    degrees as it speaks; the points jitter by 0.3 px. Pixels at an eye distance of about 100 px.

    Returns the points (F, 15, 2) and the frames at rest (F,) bool: no expression above 0.03, the head
    turned by less than half a degree."""
    t = np.arange(n)
    names = list(EXPRESSIONS)
    weights = {name: np.zeros(n) for name in names}

    def bump(c):
        return np.where(np.abs(t - c) < 6, np.cos(np.pi * (t - c) / 12.0) ** 2, 0.0)

    for name in names:
        weights[name] += rng.uniform(0.5, 0.9) * bump(2) * (t < 8)
    for c in range(16, n, 10):
        if rng.random() < 0.5:
            weights[rng.choice(names)] += rng.uniform(0.4, 0.9) * bump(c)
    total = sum(weights.values())
    from scipy.ndimage import uniform_filter1d

    yaw = 4.0 * uniform_filter1d(total, 5, mode="nearest")
    ident = ict.identities[identity]
    frames = []
    for k in t:
        offset = ident + sum(weights[c][k] * ict.expressions[e] for c in EXPRESSIONS for e in EXPRESSIONS[c])
        frames.append(turned(ict, offset, yaw[k], 0.0))
    at_rest = (np.max([weights[c] for c in names], axis=0) < 0.03) & (np.abs(yaw) < 0.5)
    return np.array(frames) + rng.normal(0.0, 0.3, (n, 15, 2)), at_rest


@pytest.mark.parametrize("identity", [7, 21, 38])
def test_the_pick_is_a_frame_at_rest(ict, identity):
    """A performance cut mid-expression: the first frame (the paper's neutral) is an expression, the
    picked one is at rest."""
    pts, at_rest = performance(ict, identity, np.random.default_rng(identity))
    assert not at_rest[0] and at_rest.any()
    pick = pick_neutral(pts)
    assert at_rest[pick.index], (pick.index, np.flatnonzero(at_rest), {k: v[pick.index].round(3) for k, v in pick.parts.items()})


def test_a_head_turning_to_both_sides_is_picked_facing_the_camera(ict):
    """Two seconds of a still face turning 25° to each side and nodding 15° twice (the rendered turn
    films' motion, 60 cm from their 85 mm lens, the points jittered by 0.3 px), for ICT's neutral face and
    three sampled from its identities: the neutral frame is picked facing the camera, within 7° of it.
    Before, the calm frames at both ends of the turn set the nose's rest place, and the pick was turned
    by 14–19°; near the front the head turns up to 5° from one frame to the next."""
    from scipy.spatial.transform import Rotation

    from tests.core.test_calibrated_scale import other_faces
    from tests.core.test_head_pose import pinhole

    t = np.linspace(0.0, 1.0, 50)
    yaw, pitch = 25.0 * np.sin(2 * np.pi * t), 15.0 * np.sin(4 * np.pi * t)
    rng = np.random.default_rng(0)
    for ident in [0.0] + other_faces(ict)[:3]:
        frames = np.stack([pinhole(ict, ident, y, p, 60.0) for y, p in zip(yaw, pitch)])
        k = pick_neutral(frames + rng.normal(0.0, 0.3, frames.shape)).index
        turn = np.degrees(Rotation.from_euler("yx", [yaw[k], pitch[k]], degrees=True).magnitude())
        assert turn <= 7.0, (k, round(yaw[k], 1), round(pitch[k], 1))


def test_a_bridged_frame_is_not_picked(ict):
    pts, at_rest = performance(ict, 3, np.random.default_rng(3))
    first = pick_neutral(pts).index
    bridged = np.zeros(pts.shape[:2], bool)
    bridged[first, 5] = True                       # that frame had a lid point lost
    pick = pick_neutral(pts, bridged=bridged)
    assert pick.index != first and at_rest[pick.index]


def test_compute_curves_picks_it_and_says_so(ict):
    pts, at_rest = performance(ict, 5, np.random.default_rng(5))
    frames = np.arange(100, 180, dtype=float)
    res = compute_curves(pts, frames=frames, params=CurveParams(scale="CALIBRATED", neutral=None))
    assert at_rest[res.neutral]
    assert res.neutral_note.startswith(f"neutral frame {frames[res.neutral]:g} picked")
    # The frames at rest then read as a face that barely moves (each curve's median there below 0.3,
    # issue 18's goal for such channels), where from the first frame they read as the opposite of its
    # expressions, above it.
    auto = np.median(res.raw[at_rest], axis=0)
    first = compute_curves(pts, params=CurveParams(scale="CALIBRATED", neutral=0))
    assert first.neutral == 0 and first.neutral_note == "neutral frame 0 (set)"
    paper = np.median(first.raw[at_rest], axis=0)
    assert auto.max() < 0.3 < paper.max(), (auto.round(3), paper.round(3))


def test_raw_curves_take_it_too(ict):
    pts, _ = performance(ict, 9, np.random.default_rng(9))
    auto = raw_curves(pts, CurveParams(scale="CALIBRATED", neutral=None, noise_floor=0.0))
    at = raw_curves(pts, CurveParams(scale="CALIBRATED", neutral=pick_neutral(pts).index, noise_floor=0.0))
    np.testing.assert_array_equal(auto, at)


def test_one_frame_and_short_clips(ict):
    pts, _ = performance(ict, 1, np.random.default_rng(1), n=3)
    assert pick_neutral(pts[:1]).index == 0
    assert pick_neutral(pts[:2]).index in (0, 1)
    with pytest.raises(ValueError, match="NaN"):
        pick_neutral(np.where(np.arange(15)[None, :, None] == 2, np.nan, pts))


def test_on_held_out_footage_less_of_the_clip_reads_as_expression(shared_data):
    """The constants were chosen on the development frames 0–999; on the other recording (frames
    2000–3999, four stretches of 500 frames) the face moves less away from the picked neutral than from
    the first frame (the paper's neutral): the median over the stretch of the points' mean displacement
    in the eye-corner frame. (Not the calibrated curves: each reads only its expression's way, so a
    neutral with a little smile or half-shut eyes reads the frames without as no expression at all.)"""
    from facedrive_addon.core.curves import displacements, eye_frame, to_local

    lm = np.load(shared_data / "fgnet_talking_face_dev2" / "fgnet_2000_3999_landmarks68_360x288.npy")
    pts = fgnet_to_points(lm)
    for lo in range(0, 2000, 500):
        p = pts[lo:lo + 500]
        q = eye_frame(to_local(p))

        def typical(neutral):
            k = pick_neutral(p).index if neutral is None else neutral
            return np.median(displacements(q, k).mean(axis=1))

        assert typical(None) < typical(0), lo
