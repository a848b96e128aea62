"""Known performances of the extra channels (:mod:`facedrive_addon.core.channels`) on ICT-FaceKit faces
(MIT), as a camera sees the fifteen points: what ``bench/bench_channels.py`` and
``tests/core/test_channels.py`` measure the channels against.

A performance is a run of expressions, each a smooth rise and fall of 0.4–0.7 s, made of two or three
of the twelve channels' scans (never both sides of the jaw's or the lips' sideways motion at once),
often over an opening jaw; the first half second is at rest.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

from derive_channels import BROW_SHAPES, MOUTH_SHAPES  # noqa: E402
from facedrive_addon.core.channels import ARKIT_OF, EXTRA_CHANNELS  # noqa: E402

SCANS = {c: (MOUTH_SHAPES | BROW_SHAPES)[ARKIT_OF[c]] for c in EXTRA_CHANNELS}
"""Each extra channel → ICT's scans whose sum is its shape at 1."""
_APART = [(EXTRA_CHANNELS.index(a), EXTRA_CHANNELS.index(b)) for a, b in (("jaw_left", "jaw_right"),
                                                                         ("mouth_left", "mouth_right"))]


def performance(n: int, seed: int, fps: float = 25.0) -> tuple[np.ndarray, np.ndarray]:
    """(n, 12) weights of the extra channels and (n,) of ``jawOpen``, from ``seed``. The channels take
    their turns in a shuffled order, two per expression, with now and then a third at random, so that
    150 frames (6 s at 25 fps) hold every channel at least once."""
    rng = np.random.default_rng(seed)
    K = len(EXTRA_CHANNELS)
    W, jaw = np.zeros((n, K)), np.zeros(n)
    order = list(rng.permutation(K))
    start = int(0.5 * fps)
    while start < n:
        length = int(rng.uniform(0.4, 0.7) * fps)
        window = np.sin(np.pi * np.arange(length) / length) ** 2
        end = min(start + length, n)
        if len(order) < 2:
            order += list(rng.permutation(K))
        on = [order.pop(0), order.pop(0)] + ([int(rng.integers(K))] if rng.random() < 0.3 else [])
        for a, b in _APART:
            if a in on and b in on:
                order.append(on.pop(on.index(b)))               # one side at a time; the other later
        on = np.unique(on)
        W[start:end, on] = np.maximum(W[start:end, on], window[:end - start, None] * rng.uniform(0.3, 1.0, len(on)))
        if rng.random() < 0.4:
            jaw[start:end] = np.maximum(jaw[start:end], window[:end - start] * rng.uniform(0.2, 0.7))
        start = end + int(rng.uniform(0.0, 0.2) * fps)
    return W, jaw


def points(ict, face, W, jaw, yaw=None, pitch=None, px: float = 10.0) -> np.ndarray:
    """The fifteen points (n, 15, 2) of ``face`` (vertices) making the performance, turned by ``yaw`` and
    nodded by ``pitch`` (degrees per frame; default still) about a point 10 cm behind the face, as a
    distant camera in front sees them: ``px`` pixels per cm, y down."""
    n = len(W)
    yaw = np.zeros(n) if yaw is None else np.asarray(yaw)
    pitch = np.zeros(n) if pitch is None else np.asarray(pitch)
    shapes = [sum(ict.expressions[s] for s in SCANS[c]) for c in EXTRA_CHANNELS]
    centre = ict.points(face).mean(axis=0) - (0.0, 0.0, 10.0)
    out = []
    for f in range(n):
        v = face + jaw[f] * ict.expressions["jawOpen"] + sum(w * s for w, s in zip(W[f], shapes) if w)
        q = (ict.points(v) - centre) @ Rotation.from_euler("yx", [yaw[f], pitch[f]], degrees=True).as_matrix().T
        out.append(np.c_[q[:, 0], -q[:, 1]] * px)
    return np.array(out)
