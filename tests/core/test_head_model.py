"""The tracker's turning head model (``TrackerSettings.head_model = "turning"``): a rigid face seen turning
in front of the camera, each patch moved by its depth. Checked on exact geometry: ICT-FaceKit's generic
face surface (the shipped template, not a tracked clip), turned, with patches on skin that an expression
moves among those it is fitted to."""
from __future__ import annotations

import numpy as np
import pytest

from facedrive_addon.core import points as P
from facedrive_addon.core.mesh_landmarks import TEMPLATE_FILE
from facedrive_addon.core.pose import axis_angle
from facedrive_addon.core.tracking import _depth_field, _fit_motion, _Head

E_PX = 90.0


@pytest.fixture(scope="module")
def face():
    """Template surface points and landmarks seen from the front: image pixels (y down) and depths toward
    the camera (pixels), eye distance about 90 px, the nose tip at (200, 200)."""
    with np.load(TEMPLATE_FILE) as z:
        surf, marks = z["points"].astype(np.float64), z["landmarks"][:P.N_POINTS].astype(np.float64)
    k = E_PX / np.linalg.norm(marks[P.index_of("P9")] - marks[P.index_of("P10")])
    img = lambda q: np.c_[q[:, 0], -q[:, 1]] * k + 200.0                       # noqa: E731
    return img(surf), surf[:, 2] * k, img(marks), marks[:, 2] * k


def _seen(head_R, pts, z, centre, s=1.0, t=(0.0, 0.0)):
    X = np.c_[pts - centre, z] @ head_R.T
    return s * X[:, :2] + centre + np.asarray(t)


def test_the_depth_field_gives_the_surface_its_depths(face):
    """Laid onto the template's own points, the field returns the surface's depths."""
    surf, zs, marks, zm = face
    field = _depth_field(marks, zm)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(surf), 200, replace=False)
    inside = np.abs(surf[pick] - marks[P.NOSE]).max(axis=1) < 0.5 * E_PX
    assert np.abs(field(surf[pick][inside]) - zs[pick][inside]).max() < 0.02 * E_PX


@pytest.mark.parametrize("yaw, pitch", [(3.0, 0.0), (0.0, -3.0), (2.0, 2.0)])
def test_a_small_turn_is_recovered_from_the_patches_motion(face, yaw, pitch):
    """One frame's turn of 2–3°, a 1% scale change and a shift, with a fifth of the patches moved by an
    expression instead: the fitted map puts every rigid patch within a tenth of a pixel, and leaves out the
    moved ones; the image plane's affine map (as the default head model fits it) cannot (the nose tip moves
    farther than the cheeks)."""
    import cv2

    surf, zs, marks, _ = face
    rng = np.random.default_rng(1)
    pick = rng.choice(len(surf), 120, replace=False)
    pts, z = surf[pick], zs[pick]
    centre = marks[P.NOSE]
    R = axis_angle(np.radians([pitch, yaw, 0.5]))
    now = _seen(R, pts, z, centre, 1.01, (1.5, -0.7))
    flow = now - pts
    moved = rng.random(len(pts)) < 0.2
    flow[moved] += rng.normal(0.0, 3.0, (moved.sum(), 2))
    head = _Head(centre)
    new, inliers = _fit_motion(head, pts, z, flow, 0.5)
    miss = np.linalg.norm(new.apply(pts, z) - now, axis=1)
    assert miss[~moved].max() < 0.1, miss[~moved].max()
    assert np.mean(inliers[moved]) < 0.2 and np.mean(inliers[~moved]) > 0.95
    D, _ = cv2.estimateAffine2D(pts.astype(np.float32), (pts + flow).astype(np.float32), method=cv2.RANSAC,
                                ransacReprojThreshold=0.5)
    flat = head.composed(D)
    assert np.linalg.norm(flat.apply(pts, z) - now, axis=1)[~moved].max() > 0.5


def test_the_map_carries_points_by_their_depth_and_back(face):
    """A turned head's map takes a point at its depth to where it is seen, and back."""
    surf, zs, marks, _ = face
    centre = marks[P.NOSE]
    head = _Head(centre)
    for _ in range(20):                                         # a 20° turn in one-degree steps
        head = head.turned(np.radians([0.0, 1.0, 0.0]), 0.0, np.zeros(2))
    R = axis_angle(np.radians([0.0, 20.0, 0.0]))
    seen = _seen(R, surf, zs, centre)
    assert np.abs(head.apply(surf, zs) - seen).max() < 1e-6
    assert np.abs(head.unapply(seen, zs) - surf).max() < 1e-6
