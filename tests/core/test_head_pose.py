"""The head's own pose from the tracked points: turns and nods of other faces than the depths' source."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facedrive_addon.core import points as P
from facedrive_addon.core.pose import FACE_DEPTH, face_depth, head_pose, pose_in_object
from tests.core.test_calibrated_scale import ict, other_faces, turned  # noqa: F401  (the fixture, faces, the turned head)

TURNS = [(yaw, pitch) for yaw in (-25, 0, 25) for pitch in (-15, 0, 15)]


OTHER_DEPTHS = ("issue 18 open: each face's depths are predicted from its neutral frame's shape (face_depth); on "
                "faces sampled from ICT's identities a turn of 25° and a nod of 15° still come back up to 2.4° off "
                "(median 1.1–1.6°, bench/bench_pose.py): the eye corners' depth, which the pose rests on, the clip's "
                "turns do not tell apart from how far the head turned (the other points' depths they do tell: "
                "curves.depths_from_turns)")


@pytest.fixture(scope="module", params=["neutral", pytest.param("sampled", marks=pytest.mark.xfail(strict=True, reason=OTHER_DEPTHS))])
def identities(request, ict):  # noqa: F811
    """The neutral face (whose depths the fit uses: the fit's own error), then ten faces sampled from
    ICT's identity shapes (other depths)."""
    return [np.zeros_like(ict.neutral)] if request.param == "neutral" else other_faces(ict)


def test_turns_and_nods_are_recovered_within_two_degrees(ict, identities):  # noqa: F811
    """Faces turned by ±25° and nodded by ±15°, as a camera in front sees them: the recovered rotation is
    within 2° of the truth (the issue's goal)."""
    worst = 0.0
    for ident in identities:
        frames = np.stack([turned(ict, ident, 0, 0)] + [turned(ict, ident, y, p) for y, p in TURNS])
        pose = head_pose(frames)
        assert pose.ok.all() and not pose.mirrored
        truth = [Rotation.identity()] + [Rotation.from_euler("yx", [y, p], degrees=True) for y, p in TURNS]
        for est, want in zip(Rotation.from_rotvec(pose.rotvec), truth):
            worst = max(worst, np.degrees((want.inv() * est).magnitude()))
    assert worst <= 2.0, worst


FOCAL, CENTRE = 567.0, np.array([120.0, 120.0])
"""The rendered test scene's camera (85 mm on a 36 mm sensor, 240 px): a head close to the lens."""


def pinhole(ict, offset, yaw, pitch, distance, move=(0.0, 0.0, 0.0)):
    """The points of the neutral head (plus ``offset``) turned and nodded (degrees) about a point 10 cm
    behind them, moved by ``move`` (cm; x right, y up, z toward the camera), as a pinhole camera of
    :data:`FOCAL` px sees them with the nose tip ``distance`` cm in front of it: pixels, y down."""
    p = ict.points(ict.neutral + offset)
    nose = ict.points(ict.neutral)[P.NOSE]
    c = nose - (0.0, 0.0, 10.0)
    q = (p - c) @ Rotation.from_euler("yx", [yaw, pitch], degrees=True).as_matrix().T + c
    q = q - nose + (0.0, 0.0, -distance) + np.asarray(move)          # camera at the origin, looking down −z
    return CENTRE + FOCAL * np.c_[q[:, 0], -q[:, 1]] / -q[:, 2:3]


def test_a_head_that_moves_across_the_image_and_toward_the_camera(ict):  # noqa: F811
    """Shifted across by 40 px and up by 20 px (scaled orthographic, no focal length): the nose tip moved
    40/e and 20/e eye distances. Moved 2 cm right, 1 cm up and 20 cm toward a pinhole camera it stood
    80 cm from: the same, in its eye distances."""
    face = turned(ict, 0.0, 0, 0)
    e = float(np.linalg.norm(face[P.index_of("P9")] - face[P.index_of("P10")]))
    frames = np.stack([face, face + (40.0, -20.0)])
    pose = head_pose(frames, centre=(320, 240))
    np.testing.assert_allclose(pose.translation[1, :2], [40 / e, 20 / e], atol=1e-6)
    assert pose.translation[1, 2] == 0.0 and not pose.depth
    eye = ict.eye_distance(ict.neutral)
    frames = np.stack([pinhole(ict, 0.0, 0, 0, 80.0), pinhole(ict, 0.0, 0, 0, 80.0, move=(2.0, 1.0, 20.0))])
    pose = head_pose(frames, centre=CENTRE, focal_px=FOCAL, depth=FACE_DEPTH)
    assert pose.depth and pose.ok.all()
    # Given the neutral's own depths (FACE_DEPTH): the motion comes back to the fit's precision, in its eye
    # distances (a slip of the units or of the depth model is a percent or more).
    np.testing.assert_allclose(pose.translation[1], np.array([2.0, 1.0, 20.0]) / eye, rtol=1e-3)
    assert pose.degrees[1] < 0.01


def test_turns_near_the_camera_need_the_pinhole(ict, identities):  # noqa: F811
    """The same faces turned and nodded 40 cm from the rendered scene's 85 mm lens (the head
    fills a third of the frame): with the focal length the rotation is within 2° of the truth; the
    scaled orthographic fit, without it, misses by more (the error this guards against)."""
    worst, worst_ortho = 0.0, 0.0
    for ident in identities:
        frames = np.stack([pinhole(ict, ident, 0, 0, 40.0)] + [pinhole(ict, ident, y, p, 40.0) for y, p in TURNS])
        truth = [Rotation.identity()] + [Rotation.from_euler("yx", [y, p], degrees=True) for y, p in TURNS]
        for pose, key in ((head_pose(frames, centre=CENTRE, focal_px=FOCAL), "pin"), (head_pose(frames, centre=CENTRE), "ortho")):
            err = max(np.degrees((want.inv() * Rotation.from_rotvec(r)).magnitude())
                      for r, want in zip(pose.rotvec, truth))
            if key == "pin":
                worst = max(worst, err)
            else:
                worst_ortho = max(worst_ortho, err)
    assert worst <= 2.0 < worst_ortho, (worst, worst_ortho)


def test_mirrored_footage_moves_the_head_the_same_way(ict):  # noqa: F811
    """The same turn filmed mirrored (selfie), points still named by the subject's sides: the face object
    turns the same way."""
    frames = np.stack([turned(ict, 0.0, 0, 0), turned(ict, 0.0, 20, 10)])
    mirror = frames * (-1.0, 1.0)
    axes = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])    # a head facing −Y, Z up: left +X
    direct, mirrored = head_pose(frames), head_pose(mirror)
    assert mirrored.mirrored and not direct.mirrored
    np.testing.assert_allclose(pose_in_object(mirrored, axes, 1.0)[0], pose_in_object(direct, axes, 1.0)[0],
                               atol=1e-6)
    # A turn to the subject's left (about the head's up axis, counter-clockwise seen from above).
    r = Rotation.from_matrix(pose_in_object(direct, axes, 1.0)[0][1]).as_rotvec()
    assert r[2] > np.radians(15)


def test_bad_input():
    pts = np.zeros((3, P.N_POINTS, 2))
    with pytest.raises(ValueError, match="coincide"):
        head_pose(pts)
    pts[1, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        head_pose(pts)
    with pytest.raises(ValueError, match="neutral"):
        head_pose(np.ones((3, P.N_POINTS, 2)), neutral=5)
    with pytest.raises(ValueError, match="focal"):
        head_pose(np.ones((3, P.N_POINTS, 2)), focal_px=-1.0)


@pytest.mark.filterwarnings("error")
def test_frames_no_head_makes_get_no_pose_and_the_others_theirs(ict):  # noqa: F811
    """A track that slipped wildly (the nose tip and eye corners all but on one spot, a frame blown up a
    million times, an eye corner thrown across the image: what plain LK leaves after a while) gets no
    pose in those frames, with or without the lens, and no error or warning; the curves are made."""
    from facedrive_addon.core.curves import CurveParams, compute_curves

    pts = np.stack([turned(ict, 0.0, yaw, 0.0) + 300.0 for yaw in (0, 10, 0, 0, 0, 20)])
    wild = pts.copy()
    wild[2, [P.NOSE, P.index_of("P9")]] = wild[2, P.index_of("P10")] + (1e-3, 0.0)
    wild[3] *= 1e6
    wild[4, P.index_of("P9")] += (5000.0, -4000.0)
    for focal in (None, 2000.0):
        kw = {} if focal is None else {"focal_px": focal, "centre": (300.0, 300.0)}
        clean, got = head_pose(pts, **kw), head_pose(wild, **kw)
        assert clean.ok.all() and list(got.ok) == [True, True, False, False, False, True]
        np.testing.assert_allclose(got.degrees[[1, 5]], clean.degrees[[1, 5]], atol=1e-6)
    res = compute_curves(wild, params=CurveParams(scale="CALIBRATED"))
    assert np.isfinite(res.fitted).all()


def test_the_depth_model_is_what_the_script_fits(shared_data):
    import json
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
    from derive_face_depth import OUT, derive

    model = derive(Path(shared_data) / "ict_facekit", report=lambda *_: None)
    stored = json.loads(OUT.read_text())
    assert stored.keys() == model.keys() and stored["ridge"] == model["ridge"]
    for k in ("weights", "bias", "lowest", "highest", "mean", "inverse_covariance", "typical"):
        np.testing.assert_allclose(stored[k], model[k], rtol=0, atol=1e-4 if k == "inverse_covariance" else 1e-6,
                                   err_msg=k)


def _frontal(ict, seed):
    """A sampled face's points as a camera straight in front sees them (y up), and their true depths
    (nose tip 0), in eye distances."""
    p = ict.points(ict.sampled_face(seed))
    e = np.linalg.norm(p[P.index_of("P9")] - p[P.index_of("P10")])
    q = (p - p[P.NOSE]) / e
    return q[:, :2], q[:, 2]


def test_each_faces_depths_come_from_its_own_shape(ict):  # noqa: F811
    """Faces the model was not fitted on (seeds 0–9; it was fitted on 1000–2999): the eye corners' depth
    within 0.037 eye distances (RMSE), the error at which a 25° turn comes back 2° off (the pose's
    goal); the one table of ICT's neutral depths misses them by more (the error this guards against)."""
    corners = [P.index_of("P9"), P.index_of("P10")]
    err, table_err = [], []
    for seed in range(10):
        y, z = _frontal(ict, seed)
        err.append(face_depth(y)[corners] - z[corners])
        table_err.append(np.asarray(FACE_DEPTH)[corners] - z[corners])
    rmse, table = (float(np.sqrt(np.mean(np.square(a)))) for a in (err, table_err))
    assert rmse <= 0.037 < table, (rmse, table)


def test_the_depths_do_not_depend_on_where_the_face_is_its_size_tilt_or_a_mirror(ict):  # noqa: F811
    y, _ = _frontal(ict, 3)
    d = face_depth(y)
    a = np.radians(12.0)
    tilt = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    np.testing.assert_allclose(face_depth(3.5 * y @ tilt.T + (120.0, -40.0)), d, rtol=0, atol=1e-9)
    np.testing.assert_allclose(face_depth(y * (-1.0, 1.0)), d, rtol=0, atol=1e-9)     # a mirrored view
    assert d[P.NOSE] == 0.0 and np.all(d[:P.NOSE] < 0)


def test_a_face_unlike_those_the_model_was_fitted_on_keeps_the_one_table(fgnet):
    """The FGNet talking face as annotated (other marking conventions than ICT's): the model would
    extrapolate, so its depths are the one table's."""
    from tests.fixtures.fgnet import fgnet_to_points

    y = fgnet_to_points(fgnet[1])[0] * (1.0, -1.0)
    np.testing.assert_array_equal(face_depth(y), np.asarray(FACE_DEPTH))
