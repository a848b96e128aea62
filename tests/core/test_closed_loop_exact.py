"""The closed loop without a camera or a tracker: drive the sample head with known curves, take the
fifteen points straight from the driven mesh (seen from the front), compute the curves from them, and
get the driving curves back. This is what the rendered closed loop (tests/blender/test_closed_loop.py)
can at best reach; what it loses beyond this is the tracker's.

With the sample's "OPENING" jaw the curves come back nearly as they went in (the front view sees the
lips part a little less than the face's own up direction, along which the jaw matches them); with the
default "AMPLITUDE" jaw the mouth curve comes back S-shaped, by design (SPEC §4). The assertion messages
carry the measured figures.
"""
import dataclasses

import numpy as np
import pytest

from facedrive_addon.core import points as P
from facedrive_addon.core.curves import compute_curves
from facedrive_addon.core.drive import FaceDriver
from facedrive_addon.samples.performance import laugh


def _measured(sample_head, mode, n=250):
    """The sample head driven by its own rig, version 1 (the bundled clip's; scripts/make_sample.py)."""
    from facedrive_addon.core.rig_versions import definition_of
    from facedrive_addon.core.rigdef import build_rig

    head, _ = sample_head
    exclude = np.zeros(len(head.vertices), bool)
    exclude[head.groups["exclude"]] = True
    rig = build_rig(head.vertices, head.landmarks, definition_of(1), exclude=exclude, edges=head.edges())
    rig = dataclasses.replace(rig, jaw=dataclasses.replace(rig.jaw, mode=mode))
    drv = FaceDriver(head.vertices, rig)
    V = head.vertices
    free = np.ones(len(V), bool)
    free[head.groups["exclude"]] = False
    idx = np.array([np.flatnonzero(free)[np.argmin(np.linalg.norm(V[free] - head.landmarks[p.id], axis=1))]
                    for p in P.POINTS])
    lm = np.array([head.landmarks[p.id] for p in P.POINTS])
    truth = laugh(n)
    px = 1.0 / np.linalg.norm(head.landmarks["P9"] - head.landmarks["P10"]) * 150.0     # E = 150 px
    pts = np.empty((n, P.N_POINTS, 2))
    for f, c in enumerate(truth):
        x = lm + drv.offsets(c)[idx]                     # the landmarks carried by their vertices
        pts[f] = np.stack([x[:, 0], -x[:, 2]], axis=1) * px          # front view: image x, y down
    return compute_curves(pts).fitted, truth


def test_the_driving_curves_come_back_from_the_driven_mesh(sample_head):
    fitted, truth = _measured(sample_head, "OPENING")
    rmse = np.sqrt(np.mean((fitted - truth) ** 2, axis=0))
    r = [np.corrcoef(fitted[:, k], truth[:, k])[0, 1] for k in range(5)]
    assert np.all(rmse <= 0.02), rmse
    assert min(r) >= 0.998, r


def test_the_default_jaw_shapes_the_mouth_curve(sample_head):
    fitted, truth = _measured(sample_head, "AMPLITUDE")
    rmse = np.sqrt(np.mean((fitted - truth) ** 2, axis=0))
    # The linkage's S-curve damps small openings (and the smile parts the lips): the mouth curve comes
    # back shaped, not as it went in (cf. "OPENING" above), but no further off than this.
    assert 0.02 < rmse[0] <= 0.06, rmse
    assert np.all(rmse[1:] <= 0.02), rmse
