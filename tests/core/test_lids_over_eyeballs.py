"""Lids over eyeballs (issue 16): a closing lid slides over the eyeball, it does not pass through it.

On ICT-FaceKit faces (the neutral and two identities outside the rig's calibration), whose eyeballs are
meshes of their own: each lid vertex's signed distance to the eyeball's surface (along the normal of the
nearest eyeball vertex), at the eye curve from 0 to 1. The scan's lid margin already rests a little
inside the eyeball mesh (its skin and eyeball touch); the driven lid may not go deeper than that by more
than ``DEEPER``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

pytestmark = pytest.mark.shared_data

DEEPER = 0.005
"""Eye distances: how much deeper than at rest a lid vertex may sit in the eyeball. The same lid moved
straight down the face by the same amounts, instead of turned about the eyeball, goes in deeper than
this."""


def _eyeball(ict, v, ball_range):
    """``depth(points)``: how far each point lies inside the eyeball mesh (> 0 inside), from the nearest
    eyeball vertex along its outward normal (the normals and the search tree built once)."""
    ball = v[ball_range]
    tris = np.array([(f[0], f[k], f[k + 1]) for f in ict.polygons
                     if ball_range.start <= f[0] < ball_range.stop for k in range(1, len(f) - 1)])
    n = np.zeros_like(v)
    fn = np.cross(v[tris[:, 1]] - v[tris[:, 0]], v[tris[:, 2]] - v[tris[:, 0]])
    for k in range(3):
        np.add.at(n, tris[:, k], fn)
    n = n[ball_range]
    n /= np.linalg.norm(n, axis=1)[:, None]
    n *= np.sign(((ball - ball.mean(axis=0)) * n).sum(axis=1))[:, None]       # outward
    tree = cKDTree(ball)

    def depth(points):
        _, j = tree.query(points)
        return -((points - ball[j]) * n[j]).sum(axis=1)
    return depth


@pytest.mark.parametrize("identity", [None, 12, 27])
def test_a_closing_lid_stays_on_the_eyeball(shared_data, identity):
    import scan_match as S
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    v = ict.face(identity)
    e = ict.eye_distance(v)
    fields = S.channel_fields(ict, v)
    for side, curve in (("EYE_L", "eye_l"), ("EYE_R", "eye_r")):
        off = fields[curve]
        lid = np.flatnonzero(np.linalg.norm(off, axis=1) > 1e-4 * e)
        lid = lid[lid < S.SKIN.stop]
        assert len(lid) > 100, (side, len(lid))
        depth_in = _eyeball(ict, v, S.EYEBALLS[side])
        rest = depth_in(v[lid])
        for w in (0.25, 0.5, 0.75, 1.0):
            depth = depth_in(v[lid] + w * off[lid])
            assert (depth.max() - max(rest.max(), 0.0)) / e <= DEEPER, (side, w, depth.max() / e, rest.max() / e)


LASHES = slice(25351, 26719)
"""ICT's eyelashes: twelve strips of their own, on the lid margins (../shared/data/ict_facekit/README)."""


@pytest.mark.parametrize("version", [2, 3, 4])
def test_lashes_ride_the_closing_lid_and_the_eyeballs_stay(shared_data, version):
    """From rig version 3 the loose parts on a lid (lashes) turn with it, as the scan's eyeBlink_L
    moves them; version 2 left them where they were and the lid closed through them (kept as shipped).
    The eyeballs never move."""
    import scan_match as S
    from ict import ICT

    from facedrive_addon.core.rig_versions import definition_of

    ict = ICT(shared_data / "ict_facekit")
    v = ict.neutral
    ours = S.channel_fields(ict, v, definition_of(version))["eye_l"]
    scan = ict.expressions["eyeBlink_L"]
    a, b = ours[LASHES].ravel(), scan[LASHES].ravel()
    moved = np.linalg.norm(ours[LASHES], axis=1).max() / np.linalg.norm(scan[LASHES], axis=1).max()
    cosine = a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-30)
    if version == 2:
        assert moved == 0.0
    else:                       # the error guarded against: lashes that stay (cosine 0, no motion)
        assert cosine > 0.5 and moved > 0.5, (cosine, moved)
    assert np.abs(ours[S.EYEBALLS["EYE_L"]]).max() == 0.0 and np.abs(ours[S.EYEBALLS["EYE_R"]]).max() == 0.0
