"""The extra channels (issue 19, item 2): the motions FaceDrive's points measure beyond the paper's five
curves, each as the weight of the ARKit shape it stands for.

==============  ====================  ===================================================
channel         property              ARKit shape (the scan it is measured against)
==============  ====================  ===================================================
smile_l, _r     fd_smile_l, _r        mouthSmileLeft, mouthSmileRight
stretch_l, _r   fd_stretch_l, _r      mouthStretchLeft, mouthStretchRight
pucker          fd_pucker             mouthPucker
jaw_left, _r    fd_jaw_left, _right   jawLeft, jawRight (the lower lip across the nose frame)
mouth_left, _r  fd_mouth_left, _right mouthLeft, mouthRight (both lips across)
brow_inner      fd_brow_inner         browInnerUp
brow_outer_l,_r fd_brow_outer_l, _r   browOuterUpLeft, browOuterUpRight
==============  ====================  ===================================================

Each frame's motion of the mouth points (P1 … P4) and of the brow points (P11 … P14) from the neutral
frame, seen from the front in the eye-corner frame (as the calibrated curves see it:
:func:`.curves.compute_curves`), is unmixed into the shapes' own motions of those points in ICT-FaceKit's
scans (``channels.json``, ``scripts/derive_channels.py``): the non-negative weights that explain it best,
held toward 0 by :data:`RIDGE` (a motion two shapes explain alike is shared between them rather than
given to either at any size). The jaw's opening is one of the mouth's shapes, so an open jaw does not
read as a stretch or a pucker; its weight is the mouth curve's business and is not a channel here.

A weight of 1 is the scan's shape at 1, so a channel maps to its ARKit key with gain 1. "Left" is the
subject's left, as everywhere in FaceDrive.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

from . import points as P

__all__ = ["EXTRA_CHANNELS", "EXTRA_PROPS", "ARKIT_OF", "RIDGE", "unmix", "extra_channels", "explained"]

_TABLE = json.loads(Path(__file__).with_name("channels.json").read_text())

ARKIT_OF = {
    "smile_l": "mouthSmileLeft", "smile_r": "mouthSmileRight",
    "stretch_l": "mouthStretchLeft", "stretch_r": "mouthStretchRight",
    "pucker": "mouthPucker",
    "jaw_left": "jawLeft", "jaw_right": "jawRight",
    "mouth_left": "mouthLeft", "mouth_right": "mouthRight",
    "brow_inner": "browInnerUp", "brow_outer_l": "browOuterUpLeft", "brow_outer_r": "browOuterUpRight",
}
"""Each extra channel → the ARKit shape it is the weight of."""

EXTRA_CHANNELS = tuple(ARKIT_OF)
"""The extra channels, in column order."""
EXTRA_PROPS = tuple(f"fd_{c}" for c in EXTRA_CHANNELS)
"""Their custom properties on the face object, beside the five curves'."""

RIDGE = 0.2
"""How firmly the motion given to each shape is held toward 0 (:func:`unmix`), beside the misfit of the
points' motion. Chosen by ``bench/bench_channels.py`` on ICT faces sampled from the identities (seeds
0–9) making known performances, their points exact and off as FaceDrive's tracker's are on the real
recording's frames 0–999 (the least RMSE over both: held harder, the tracked points' errors weigh less
but every weight reads low); it prints the choice and the figures on the 50 scanned identities. A
shape alone at 1 reads 1 / (1 + RIDGE²)."""


def _group(name):
    ids = [P.index_of(i) for i in _TABLE[f"{name}_points"]]
    shapes = list(_TABLE[name])
    return ids, shapes, np.array([_TABLE[name][s] for s in shapes], dtype=np.float64).T


_MOUTH = _group("mouth")
_BROW = _group("brow")


def unmix(motion, basis, ridge: float | None = None) -> np.ndarray:
    """Non-negative weights w (F, K) with ``basis @ w ≈ motion`` (motion (F, D), basis (D, K)), each frame
    min |basis w − m|² + ridge² Σ_k (w_k |basis_k|)²: the motion each shape is given, not its weight, is
    held toward 0 (a shape that moves the points little is not held harder than one that moves them far)."""
    ridge = RIDGE if ridge is None else ridge
    m = np.asarray(motion, dtype=np.float64)
    D, K = basis.shape
    reach = np.linalg.norm(basis, axis=0)
    A = np.vstack([basis / reach, ridge * np.eye(K)])
    out = np.empty((len(m), K))
    pad = np.zeros(K)
    for f in range(len(m)):
        out[f] = nnls(A, np.concatenate([m[f], pad]))[0]
    return out / reach


def extra_channels(front, neutral: int, ridge: float | None = None) -> np.ndarray:
    """The extra channels' weights (F, 12), in :data:`EXTRA_CHANNELS`' order, of points seen from the front
    in the eye-corner frame (``front`` (F, 15, 2): :func:`.curves.eye_frame` of :func:`.curves.frontal`),
    measured from frame ``neutral``. Not clipped (a weight above 1 is a motion beyond the scan's)."""
    q = np.asarray(front, dtype=np.float64)
    if q.ndim != 3 or q.shape[1:] != (P.N_POINTS, 2) or not np.all(np.isfinite(q)):
        raise ValueError(f"front must be finite points of shape (F, {P.N_POINTS}, 2), got {q.shape}")
    got = {}
    for ids, shapes, basis in (_MOUTH, _BROW):
        motion = (q[:, ids] - q[neutral, ids]).reshape(len(q), -1)
        w = unmix(motion, basis, ridge)
        got.update({s: w[:, k] for k, s in enumerate(shapes)})
    return np.column_stack([got[ARKIT_OF[c]] for c in EXTRA_CHANNELS])


def _reach():
    norms = {}
    for _, shapes, basis in (_MOUTH, _BROW):
        norms.update({s: float(np.linalg.norm(basis[:, k])) for k, s in enumerate(shapes)})
    return np.array([norms[ARKIT_OF[c]] for c in EXTRA_CHANNELS])


_REACH = _reach()


def explained(weights) -> np.ndarray:
    """How far (eye distances, all the channel's points together) the motion each channel's weight explains
    reaches (F, 12): the weight times its shape's motion at 1 (the noise floor's measure)."""
    return np.asarray(weights, dtype=np.float64) * _REACH
