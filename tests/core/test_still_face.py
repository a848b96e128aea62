"""A face that does not move gives curves near 0 (issue 14, item 6): the noise floor.

The floor (``CurveParams.noise_floor`` = 0.02 eye-corner distances) sits above the largest motion the
tracker reads on still clips made of one real frame plus pixel noise (GRID's two speakers and FGNet's
first frame, noise σ 1–4 grey levels: at most 0.0155 E, the face curve's points at σ = 4; the issue's
0.38 px jitter is σ ≈ 2 here, 0.009 E). Real motion stays above it: over FGNet's 1000 annotated frames
every channel moves by more than 0.03 E.
"""
from __future__ import annotations

import numpy as np
import pytest

from facedrive_addon.core.curves import CURVES, CurveParams, compute_curves
from facedrive_addon.core.detect import detect_points
from facedrive_addon.core.tracking import track_frames
from tests.fixtures.fgnet import fgnet_to_points

STILL_MAX = 0.05           # curve value: "near 0"


@pytest.mark.parametrize("clip", ["bbaf2n.mpg", "lwbsza.mpg"])
@pytest.mark.parametrize("sd", [0.0, 2.0, 4.0])
def test_a_still_face_with_pixel_noise_gives_curves_near_zero(shared_data, clip, sd):
    import cv2

    cap = cv2.VideoCapture(str(shared_data / "grid_corpus" / clip))
    ok, img = cap.read()
    assert ok
    grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    init = detect_points(img).points
    rng = np.random.default_rng(5)
    frames = ((i, np.clip(grey + rng.normal(0, sd, grey.shape), 0, 255).astype(np.uint8)) for i in range(75))
    pts = np.array([ft.points for _, ft in track_frames(frames, init)])
    res = compute_curves(pts)
    assert res.fitted.max() <= STILL_MAX and res.raw.max() <= STILL_MAX, (res.fitted.max(), res.raw.max())
    assert any("no motion above the noise floor" in w for w in res.warnings)
    # The paper's normalisation (no floor) stretches the same noise to 1: what the floor is for.
    paper = compute_curves(pts, params=CurveParams(noise_floor=0.0))
    assert paper.raw.max() == pytest.approx(1.0)


def test_real_motion_is_above_the_floor(fgnet):
    _, lm = fgnet
    res = compute_curves(fgnet_to_points(lm))
    assert not any("noise floor" in w for w in res.warnings)
    for k, name in enumerate(CURVES):
        assert res.raw[:, k].max() > 0.5, name          # normalised as the paper does, not zeroed
