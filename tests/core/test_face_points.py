"""Where a face's points lie (core/face_points.py), checked on faces the model was not made from.

The model is learnt from faces sampled from ICT-FaceKit's identity shapes with seeds 1000–1399
(``scripts/derive_face_points.py``); these tests use seeds 0–9, with expressions and turns drawn anew.
The automatic start's goal (issue 15) is every point within 0.05 eye distances; the points the
detector never finds on the image (the outer eye corners and the nose tip) are placed by this model
from the others, so that is the bound on them.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from facedrive_addon.core import points as P
from facedrive_addon.core.face_points import MODEL_FILE, FacePoints

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

pytestmark = pytest.mark.shared_data

GOAL = 0.05
"""Issue 15's automatic start: within 0.05 eye distances of where the points are."""
UNSEEN = ("P9", "P10", "N")
"""The points the detector places without image evidence of their own."""


@pytest.fixture(scope="module")
def faces(shared_data):
    """(40, 15, 2) image points of held-out faces (seeds 0–9, four expressions and turns each), pixels:
    eye distance about 100 px, somewhere in a 640 px frame."""
    from derive_face_points import examples
    from ict import ICT

    pts = examples(ICT(shared_data / "ict_facekit"), seeds=range(10), per_face=4, rng_seed=123)
    rng = np.random.default_rng(5)
    out = []
    for p in pts:
        a = rng.uniform(-0.2, 0.2)
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        out.append(p @ rot.T * 100.0 / np.linalg.norm(p[P.index_of("P9")] - p[P.index_of("P10")])
                   + rng.uniform(150, 450, 2))
    return np.array(out)


def test_model_file_is_the_script_s(shared_data):
    """The shipped model is the script's, to its rounding (a mode's sign is the SVD's choice)."""
    from derive_face_points import face_points

    ours, shipped = face_points(shared_data / "ict_facekit"), json.loads(MODEL_FILE.read_text())
    assert ours.keys() == shipped.keys() and ours["source"] == shipped["source"]
    step = 1.000001e-5
    np.testing.assert_allclose(ours["mean"], shipped["mean"], rtol=0, atol=step)
    np.testing.assert_allclose(ours["spread"], shipped["spread"], rtol=0, atol=step)
    a, b = np.array(ours["modes"]), np.array(shipped["modes"])
    sign = np.sign((a * b).sum(axis=(1, 2)))[:, None, None]
    np.testing.assert_allclose(a * sign, b, rtol=0, atol=step)


def _error(fitted, truth):
    e = np.linalg.norm(truth[P.index_of("P9")] - truth[P.index_of("P10")])
    return np.linalg.norm(fitted - truth, axis=1) / e


@pytest.mark.parametrize("mirrored", [False, True], ids=["camera", "selfie"])
def test_the_points_no_evidence_found_are_placed_from_the_others(faces, mirrored):
    """The eye corners and the nose tip left out (weight 0) and the others found with 0.01 eye distances
    of error: the eye corners land within the goal on every face; the nose tip on the median face (a
    face turned by 20° puts its nose tip where the other points barely tell). Selfie footage is the same
    faces mirrored."""
    rng = np.random.default_rng(7)
    model = FacePoints()
    unseen = [P.index_of(p) for p in UNSEEN]
    w = np.ones(P.N_POINTS)
    w[unseen] = 0.0
    errors = []
    for truth in faces:
        if mirrored:
            truth = np.c_[640.0 - truth[:, 0], truth[:, 1]]
        seen = truth + rng.normal(0.0, 1.0, truth.shape)             # 0.01 eye distances
        fitted, _ = model.fit(np.where(w[:, None] > 0, seen, np.nan), w, mirrored=mirrored)
        errors.append(_error(fitted, truth)[unseen])
    errors = np.array(errors)
    assert errors[:, :2].max() <= GOAL, errors[:, :2].max()
    assert np.median(errors[:, 2]) <= GOAL, np.median(errors[:, 2])


def test_a_point_found_on_the_wrong_feature_does_not_move_the_others(faces):
    """A brow end found 0.3 eye distances off (on the hairline, say) is told by its miss, and the eye
    corners placed from the rest stay within the goal."""
    model = FacePoints()
    w = np.ones(P.N_POINTS)
    corners = [P.index_of("P9"), P.index_of("P10")]
    w[corners] = 0.0
    brow = P.index_of("P13")
    for truth in faces[:10]:
        seen = truth.copy()
        seen[brow, 1] -= 30.0
        fitted, miss = model.fit(seen, w)
        assert miss[brow] > 0.2 and np.argmax(miss) == brow, miss.round(3)
        assert _error(fitted, truth)[corners].max() <= GOAL


def test_no_points_or_nan_give_a_clear_answer_not_a_crash(faces):
    """Points without a position (NaN) and zero weights leave the fit to the rest; weights are clipped."""
    model = FacePoints()
    truth = faces[0]
    pts = truth.copy()
    pts[[0, 1]] = np.nan
    fitted, miss = model.fit(pts, np.full(P.N_POINTS, 3.0))
    assert np.isfinite(fitted).all()
    assert np.isnan(miss[[0, 1]]).all() and np.isfinite(miss[2:]).all()
    assert _error(fitted, truth)[[0, 1]].max() <= GOAL
