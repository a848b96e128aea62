"""A face that leaves the frame and comes back (issue 14, item 7): muted while away, found again.

The thresholds (``TrackerSettings.away_lost``, ``refind_share``) were chosen on FGNet frames 0–999;
these tests run on the held-out frames 2000–3999 (360×288, another compression): the whole clip
(the face always in view: never taken as away) and its first 300 frames panned out of the image to
the right over 60 frames, 40 frames away over a textured background, and back over 60 frames.
"""
from __future__ import annotations

import numpy as np
import pytest

from facedrive_addon.core.tracking import track_clip, track_frames
from facedrive_addon.core.video import open_source
from tests.fixtures.fgnet import fgnet_to_points, nme

NME_BACK_MAX = 0.05        # after the return: the goal of the automatic start (issue 15), not the tracker's
FOUND_WITHIN = 20          # frames after the face is whole in view again


@pytest.fixture(scope="module")
def dev2(shared_data):
    root = shared_data / "fgnet_talking_face_dev2"
    lm = np.load(root / "fgnet_2000_3999_landmarks68_360x288.npy")
    return open_source(root / "fgnet_2000_3999.avi"), lm


def _shift(i, width):
    if i < 100:
        return 0
    if i < 160:
        return int((i - 100) / 60 * width)
    if i < 200:
        return width
    if i < 260:
        return int((260 - i) / 60 * width)
    return 0


def test_a_face_always_in_view_is_never_taken_as_away(dev2):
    src, lm = dev2
    res = track_clip(src, fgnet_to_points(lm)[0])
    assert not res.face_away.any(), np.flatnonzero(res.face_away)[:10]
    assert res.lost_share <= 0.02


def test_a_face_that_pans_out_and_back_is_muted_while_away_and_found_again(dev2):
    import cv2

    src, lm = dev2
    gt = fgnet_to_points(lm)
    w = src.info.width
    rng = np.random.default_rng(1)
    noise = rng.integers(0, 255, (src.info.height, w)).astype(np.uint8)
    background = cv2.normalize(cv2.GaussianBlur(noise, (0, 0), 2), None, 60, 200, cv2.NORM_MINMAX)

    def frames():
        for i, g in src.frames(0, 300):
            s = _shift(i, w)
            if s:
                canvas = background.copy()
                if s < w:
                    canvas[:, s:] = g[:, :w - s]
                g = canvas
            yield i, g

    away, pts = [], []
    for i, ft in track_frames(frames(), gt[0]):
        away.append(ft.face_away)
        pts.append(ft.points)
        if ft.face_away:
            assert ft.lost.all()                         # every marker muted while the face is away
    away = np.array(away)
    out_of_view = [i for i in range(300) if _shift(i, w) >= w]
    assert away[out_of_view].all()
    assert not away[:100].any()
    back = np.flatnonzero(~away[200:]) + 200
    assert back.size and back[0] <= 260 + FOUND_WITHIN, back[:5]
    assert not away[260 + FOUND_WITHIN:].any()
    e = nme(np.array(pts)[270:], lm[270:300])          # the face is back where the markup has it
    assert np.median(e) <= NME_BACK_MAX, np.median(e)
