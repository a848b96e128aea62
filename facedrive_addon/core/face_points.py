"""Where the fifteen points of a face lie on the image, for any face (no bpy).

A point distribution model: the points of faces sampled from ICT-FaceKit's scanned identities, with
expressions and turned a little (:data:`MODEL_FILE`, written by ``scripts/derive_face_points.py``), as
their mean arrangement plus the main ways they differ,

    image = a · (mean + Σ_k b_k mode_k) + t      (a: a similarity's scale and turn in the image plane),

with the weights ``b`` held near the examples' own spread. :meth:`FacePoints.fit` fits it to some points
(robustly: iteratively reweighted least squares, Cauchy weights) and says where the fitted face has
every point. The automatic start uses it to place the points it found no image evidence for from the
ones it did (:func:`.detect.detect_points`).

Lengths are in eye distances (P9–P10) of the fitted face.
"""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import points as P

__all__ = ["FacePoints", "MODEL_FILE", "to_model_frame"]

MODEL_FILE = Path(__file__).with_name("face_points.json")
"""The model (derived from ICT-FaceKit, MIT licence; see the file's ``source``)."""

NOISE = 0.02
"""The points' own error in the fit (eye distances): how far the modes' weights may go from 0 against
how well they fit. Chosen with :data:`ROBUST` on FGNet frames 0–999 (every 20th frame's automatic start:
0.02 and 0.03 tie, 0.04 is worse at the eye corners)."""
ROBUST = 0.05
"""The Cauchy scale of the robust fit (eye distances): a point this far from the fitted face counts half."""
ITERATIONS = 10


def to_model_frame(points) -> np.ndarray:
    """``points`` (15, 2) moved, scaled and turned so that their centroid is 0 and the outer eye corners
    lie 1 apart along +x (P10 → P9)."""
    p = np.asarray(points, dtype=np.float64)
    a = p[P.index_of("P9")] - p[P.index_of("P10")]
    e = float(np.hypot(*a))
    c, s = a / e
    return (p - p.mean(axis=0)) @ np.array([[c, -s], [s, c]]) / e


@lru_cache(maxsize=1)
def _load(path: str):
    d = json.loads(Path(path).read_text())
    return np.array(d["mean"]), np.array(d["modes"]), np.array(d["spread"])


def _z(p):
    return p[:, 0] + 1j * p[:, 1]


class FacePoints:
    """The model, ready to fit. ``noise`` and ``robust``: :data:`NOISE` and :data:`ROBUST`."""

    def __init__(self, path: Path = MODEL_FILE, noise: float = NOISE, robust: float = ROBUST):
        self.mean, self.modes, spread = _load(str(path))
        self.A = self.modes.reshape(len(self.modes), -1).T                # (30, K)
        self.prior = np.diag((noise / spread) ** 2)
        self.robust = robust

    def fit(self, points, weights, mirrored: bool = False):
        """Fit the model to ``points`` (15, 2) image pixels, each with its weight in [0, 1] (0: not used).

        ``mirrored``: selfie footage (the subject's left on the image's left). Returns ``(fitted, miss)``:
        where the fitted face has every point (image pixels) and each point's distance from it (eye
        distances of the fitted face; NaN where the point had no position).
        """
        y = np.array(points, dtype=np.float64)
        have = np.isfinite(y).all(axis=1)
        w0 = np.clip(np.nan_to_num(np.asarray(weights, dtype=np.float64)), 0.0, 1.0)
        w0[~have] = 0.0
        y = np.nan_to_num(y)
        if mirrored:
            y[:, 0] = -y[:, 0]
        b = np.zeros(len(self.modes))
        w = w0.copy()
        for _ in range(ITERATIONS):
            m = self.mean + (self.A @ b).reshape(-1, 2)
            a, mc, yc = self._similarity(m, y, w)
            zi = (_z(y) - yc) / a + mc                                        # the points in the model's frame
            inside = np.c_[zi.real, zi.imag]
            W = np.repeat(w, 2)
            b = np.linalg.solve(self.A.T @ (W[:, None] * self.A) + self.prior,
                                self.A.T @ (W * (inside - self.mean).ravel()))
            m = self.mean + (self.A @ b).reshape(-1, 2)
            w = w0 / (1.0 + (np.linalg.norm(inside - m, axis=1) / self.robust) ** 2)
        a, mc, yc = self._similarity(m, y, w)
        zf = a * (_z(m) - mc) + yc
        fitted = np.c_[zf.real, zf.imag]
        miss = np.where(have, np.abs(_z(y) - zf) / abs(a), np.nan)
        if mirrored:
            fitted[:, 0] = -fitted[:, 0]
        return fitted, miss

    @staticmethod
    def _similarity(m, y, w):
        """The similarity from the model's points ``m`` to ``y`` (weighted least squares, complex numbers):
        ``y ≈ a (m − mc) + yc``."""
        W = w / max(w.sum(), 1e-12)
        mc, yc = W @ _z(m), W @ _z(y)
        dm = _z(m) - mc
        a = (W * np.conj(dm) * (_z(y) - yc)).sum() / max((W * np.abs(dm) ** 2).sum(), 1e-12)
        return a, mc, yc
