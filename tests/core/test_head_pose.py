"""The head's own pose from the tracked points: turns and nods of other faces than the depths' source."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facedrive_addon.core import points as P
from facedrive_addon.core.pose import head_pose, pose_in_object
from tests.core.test_calibrated_scale import ict, turned  # noqa: F401  (the fixture and the turned head)

TURNS = [(yaw, pitch) for yaw in (-25, 0, 25) for pitch in (-15, 0, 15)]


@pytest.fixture(scope="module")
def identities(ict):  # noqa: F811
    with np.load(ict.folder / "identities_000_049.npz") as z:
        return [z[k].astype(np.float64) for k in sorted(z.files)[::5]]


def test_turns_and_nods_of_ten_other_faces_are_recovered_within_two_degrees(ict, identities):  # noqa: F811
    """Ten ICT identities (not the neutral whose depths the fit uses) turned by ±25° and nodded by ±15°,
    as a camera in front sees them: the recovered rotation is within 2° of the truth (the issue's goal)."""
    worst = 0.0
    for ident in identities:
        frames = np.stack([turned(ict, ident, 0, 0)] + [turned(ict, ident, y, p) for y, p in TURNS])
        pose = head_pose(frames)
        assert pose.ok.all() and not pose.mirrored
        truth = [Rotation.identity()] + [Rotation.from_euler("yx", [y, p], degrees=True) for y, p in TURNS]
        for est, want in zip(Rotation.from_rotvec(pose.rotvec), truth):
            worst = max(worst, np.degrees((want.inv() * est).magnitude()))
    assert worst <= 2.0, worst


def test_a_head_that_moves_across_the_image_and_toward_the_camera(ict):  # noqa: F811
    """Shifted across by 40 px and up by 20 px: the nose tip moved 40/e and 20/e eye distances. Nearer the
    camera by 25% in a pinhole view (focal 1000 px): toward it by the distance it stood × 0.2."""
    face = turned(ict, 0.0, 0, 0)
    e = float(np.linalg.norm(face[P.index_of("P9")] - face[P.index_of("P10")]))
    frames = np.stack([face, face + (40.0, -20.0)])
    pose = head_pose(frames, centre=(320, 240))
    np.testing.assert_allclose(pose.translation[1, :2], [40 / e, 20 / e], atol=1e-6)
    assert pose.translation[1, 2] == 0.0 and not pose.depth
    centre = np.array([320.0, 240.0])
    nearer = centre + (face - centre) * 1.25            # the same head at 0.8 of the distance (weak perspective)
    pose = head_pose(np.stack([face, nearer]), centre=(320, 240), focal_px=1000.0)
    distance = 1000.0 / e                               # eye distances from the camera at the neutral frame
    assert pose.translation[1, 2] == pytest.approx(0.2 * distance, rel=1e-6)
    np.testing.assert_allclose(pose.translation[1, :2], 0.0, atol=1e-6)
    assert pose.degrees[1] < 1e-6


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
