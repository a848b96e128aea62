"""The face's shape (core/shape.py): the scans' expressions it explains, the slid points it tells apart.

Checked on faces the modes were not made from: ICT-FaceKit identities 10–19 (the modes come from the
generic neutral's expression scans), each making every scan expression in full, turned and nodded, seen
from a camera in front, the tracked person's neutral frame being the identity's own neutral seen head-on.
The bound is the tracker's own threshold (``TrackerSettings.shape_miss``): a real face's points beyond
it would be reported where the shape has them.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facedrive_addon.core import points as P
from facedrive_addon.core.shape import SHAPE_FILE, FaceShape
from facedrive_addon.core.tracking import TrackerSettings

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

pytestmark = pytest.mark.shared_data

EXPLAINED = TrackerSettings().shape_miss
"""A point farther than this from the fitted shape (eye distances) is reported where the shape has it."""

REAL_SHARE = 1.0
"""The share of a real face's points (all expressions, all points) that must sit within ``EXPLAINED``: the
tracker moves nothing a real face does."""

SLID = 2 * EXPLAINED
"""A point moved this far off a real face (eye distances), as a tracked point that slid off its feature."""


@pytest.fixture(scope="module")
def faces(shared_data):
    """Per identity: (its neutral's points, [each expression's points, turned and nodded]), image px."""
    from derive_scan_reach import NOT_A_FACE
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    out = []
    rng = np.random.default_rng(3)
    for ident in range(10, 20):
        v = ict.face(ident)
        p0 = ict.points(v)
        e = ict.eye_distance(v)

        def image(p, rot):              # a camera in front of the face: x right = the subject's left
            q = (p - p0[P.NOSE]) @ rot.T / e * 100.0
            return np.c_[q[:, 0], -q[:, 1]] + (320.0, 240.0)

        frames = []
        for name, off in ict.expressions.items():
            if name in NOT_A_FACE:
                continue
            rot = Rotation.from_euler("yx", rng.uniform(-20, 20, 2), degrees=True).as_matrix()
            img = image(ict.points(v + off), rot)
            frames.append(img)
        out.append((image(p0, np.eye(3)), frames))
    return out


def test_shape_file_is_the_scans(shared_data):
    """The shipped modes are the script's, to their rounding (a mode's sign is the SVD's choice, which
    another LAPACK may make the other way; the fit does not depend on it)."""
    from derive_face_shape import face_shape

    ours, shipped = face_shape(shared_data / "ict_facekit"), json.loads(SHAPE_FILE.read_text())
    assert ours.keys() == shipped.keys() and ours["source"] == shipped["source"]
    step = 1.000001e-5                         # one rounding step of the file's five decimals
    np.testing.assert_allclose(ours["spread"], shipped["spread"], rtol=0, atol=step)
    a, b = np.array(ours["modes"]), np.array(shipped["modes"])
    sign = np.sign((a * b).sum(axis=(1, 2)))[:, None, None]
    np.testing.assert_allclose(a * sign, b, rtol=0, atol=step)


def test_real_expressions_are_explained(faces):
    misses = []
    for neutral, frames in faces:
        shape = FaceShape(neutral)
        misses += [shape.fit(f)[1] for f in frames]
    misses = np.array(misses)
    assert np.mean(misses <= EXPLAINED) >= REAL_SHARE, np.mean(misses <= EXPLAINED)


TOLD = {"P7": "any", "P8": "any", "P9": "any", "P10": "any", "P13": "any", "P14": "any",
        "P5": "across", "P6": "across", "P11": "across", "P12": "across"}
"""The points whose slides the shape tells, and in which directions: the lower lids, the eye corners and
the brow corners whichever way they slide; the upper lids and the brow middles when they slide across
the face (up or down is what a wide eye or a raised brow does). The lips, mouth corners and the nose tip
can move this far in a real expression with the rest of the face as it is, so a slide of theirs is
(mostly) explained as one; the tracker leaves them as tracked."""


@pytest.mark.parametrize("pid", sorted(TOLD))
def test_a_slid_point_is_told_and_put_back(faces, pid):
    i = P.index_of(pid)
    found, back = [], []
    for neutral, frames in faces:
        shape = FaceShape(neutral)
        eye_px = shape.eye_px
        for k, f in enumerate(frames[::4]):
            angle = 2 * np.pi * k / 7 if TOLD[pid] == "any" else np.pi * (k % 2) + 0.3 * np.sin(k)
            slid = f.copy()
            slid[i] += SLID * eye_px * np.array([np.cos(angle), np.sin(angle)])
            fitted, miss = shape.fit(slid)
            found.append(miss[i] > EXPLAINED)
            back.append(np.linalg.norm(fitted[i] - f[i]) / eye_px)
    assert np.mean(found) >= 0.9, np.mean(found)
    # Put back nearer its true place than it slid (median), never farther.
    assert np.median(back) <= SLID / 2 and np.max(back) < SLID, (np.median(back), np.max(back))


def test_mirrored_footage_and_missing_points(faces):
    neutral, frames = faces[0]
    mirror = lambda p: np.c_[640.0 - p[:, 0], p[:, 1]]          # noqa: E731  (selfie footage)
    a = FaceShape(neutral).fit(frames[5])
    b = FaceShape(mirror(neutral)).fit(mirror(frames[5]))
    np.testing.assert_allclose(mirror(a[0]), b[0], atol=1e-9)
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)
    gone = frames[5].copy()
    gone[P.index_of("P3")] = np.nan
    fitted, miss = FaceShape(neutral).fit(gone)
    assert np.isnan(miss[P.index_of("P3")]) and np.all(np.isfinite(fitted))


def test_neutral_without_eye_corners_is_refused():
    pts = np.zeros((P.N_POINTS, 2))
    with pytest.raises(ValueError, match="eye corners"):
        FaceShape(pts)
