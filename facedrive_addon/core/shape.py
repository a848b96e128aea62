"""The shape of a face: which arrangements of the fifteen points a real face can make (no bpy).

A point that slides off its feature (a brow corner onto the temple in a head turn, a lip middle onto the
lip's texture) leaves the face in a shape no face makes. :class:`FaceShape` tells such a point from an
expression: it fits each frame's points with

    image = s · R (X0 + Σ_k c_k B_k) projected + t,

where ``X0`` is the tracked person's own neutral frame lifted to 3D with a real face's depths
(:data:`.pose.FACE_DEPTH`), ``B_k`` the main modes of how ICT-FaceKit's 53 light-stage expression scans
move the fifteen points (:data:`SHAPE_FILE`, written by ``scripts/derive_face_shape.py``), ``c`` their
weights (held near the scans' own spread), and ``s R``, ``t`` a scaled orthographic view (the head's
turn, nod, tilt, size and place). The fit is robust (iteratively reweighted least squares, Cauchy
weights), so a point that slid away does not pull the others: its distance from the fitted shape is the
measure of how far it is from anything a face does.

Lengths are in the neutral frame's eye distances (P9–P10) unless named px.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import points as P
from .pose import FACE_DEPTH

__all__ = ["FaceShape", "SHAPE_FILE", "load_modes"]

SHAPE_FILE = Path(__file__).with_name("face_shape.json")
"""The expression modes (derived from ICT-FaceKit, MIT licence; see the file's ``source``)."""


MIN_POINTS = 8
"""Fewer points with a position (and weight) than this leave the fit undetermined: no shape is fitted."""


@lru_cache(maxsize=1)
def load_modes() -> tuple[np.ndarray, np.ndarray]:
    """``(modes (K, 15, 3), spread (K,))`` from :data:`SHAPE_FILE`: x toward the subject's left, y up, z
    toward a camera in front of the face, eye distances; ``spread`` each mode's standard deviation over
    the scans."""
    d = json.loads(SHAPE_FILE.read_text())
    return np.asarray(d["modes"], dtype=np.float64), np.asarray(d["spread"], dtype=np.float64)


class FaceShape:
    """The face shapes open to one person, from the points on their neutral frame.

    Parameters
    ----------
    neutral : (15, 2)
        The points on the neutral frame, image pixels (x right, y down).
    prior : float
        How strongly the modes' weights are held to the scans' spread (a weight of one spread costs as
        much as ``prior`` eye distances of miss on one point). Chosen on the scans: held harder, a full
        expression (a blink) is fitted short of itself and its points read as slid.
    scale : float
        The Cauchy weight's scale (eye distances): a point this far from the fitted shape counts half.
    iterations, follow_iterations : int
        Reweighting steps of a fresh fit, and of one that follows the last (see :meth:`fit`).
    """

    def __init__(self, neutral, prior: float = 0.003, scale: float = 0.03, iterations: int = 4,
                 follow_iterations: int = 1):
        x0 = np.asarray(neutral, dtype=np.float64)
        self.eye_px = float(np.linalg.norm(x0[P.index_of("P9")] - x0[P.index_of("P10")]))
        if not np.isfinite(self.eye_px) or self.eye_px <= 0:
            raise ValueError("the neutral points' eye corners P9 and P10 coincide or are missing")
        self.origin = x0[P.NOSE].copy()
        # The subject's left on the image's right (a camera's view) or left (mirrored footage).
        self.flip = 1.0 if x0[P.index_of("P9"), 0] > x0[P.index_of("P10"), 0] else -1.0
        y0 = self._to_face(x0)
        self.X0 = np.c_[y0, np.asarray(FACE_DEPTH)]
        modes, spread = load_modes()
        self.modes = modes * np.array([self.flip, 1.0, 1.0])   # the model's x is the image's x (flipped)
        self.scale = scale
        self.iterations = iterations
        self.follow_iterations = follow_iterations
        self._prior2 = np.diag((prior / spread) ** 2)
        self._last = None
        self._flat = self.modes.reshape(len(self.modes), -1)

    def _to_face(self, px):
        """Image pixels → eye distances, y up, origin the neutral nose tip."""
        return (np.asarray(px, dtype=np.float64) - self.origin) / self.eye_px * np.array([1.0, -1.0])

    def _to_image(self, y):
        return y * np.array([1.0, -1.0]) * self.eye_px + self.origin

    def fit(self, points, weights=None, follow: bool = False):
        """Fit the shape to one frame's points.

        Parameters
        ----------
        points : (15, 2)
            Image pixels; NaN where a point has no position.
        weights : (15,), optional
            Trust in each point (0 leaves it out), e.g. the tracker's confidence.
        follow : bool
            Start from the last fit's expression and robust weights, with ``follow_iterations`` steps
            (a clip's next frame: the fit follows the face from frame to frame at a fraction of a fresh
            fit's cost).

        Returns
        -------
        fitted : (15, 2)
            Where the fitted shape puts every point, image pixels.
        miss : (15,)
            Each point's distance from it, eye distances (NaN where the point had no position).

        With fewer than :data:`MIN_POINTS` points to fit, ``points`` themselves and NaN misses.
        """
        y = self._to_face(points)
        have = np.isfinite(y).all(axis=1)
        w0 = np.ones(P.N_POINTS) if weights is None else np.clip(np.asarray(weights, dtype=np.float64), 0.0, 1.0)
        if np.count_nonzero(w0 * have) < MIN_POINTS:
            return np.array(points, dtype=np.float64), np.full(P.N_POINTS, np.nan)
        yy = y
        if not have.all():
            w0 = np.where(have, w0, 0.0)
            yy = np.where(have[:, None], y, 0.0)
        K = len(self.modes)
        flat = self._flat
        if follow and self._last is not None:
            c, w, steps = self._last[0], w0 * self._last[1], self.follow_iterations
        else:
            c, w, steps = np.zeros(K), w0, self.iterations
        prior2 = self._prior2
        for _ in range(steps):
            X = self.X0 + (c @ flat).reshape(-1, 3)
            M, t = _camera(X, yy, w)
            miss = yy - (X @ M.T + t)
            w = w0 / (1.0 + (miss * miss).sum(axis=1) / self.scale ** 2)
            # The weights given the view: linear least squares with the prior, by normal equations.
            J = (self.modes @ M.T).reshape(K, -1)                           # (K, 30)
            Jw = J * np.repeat(w, 2)
            c = c + np.linalg.solve(Jw @ J.T + prior2, Jw @ miss.ravel() - prior2 @ c)
        fitted = (self.X0 + (c @ flat).reshape(-1, 3)) @ M.T + t
        self._last = (c, 1.0 / (1.0 + ((yy - fitted) ** 2).sum(axis=1) / self.scale ** 2))
        miss = np.where(have, np.linalg.norm(y - fitted, axis=1), np.nan)
        return self._to_image(fitted), miss


def _camera(X, y, w):
    """The weighted scaled-orthographic view ``(M (2, 3), t (2,))`` taking 3D points ``X`` to ``y``: the
    affine least-squares view, made the nearest scaled rotation (polar decomposition), both in closed
    form."""
    sw = w * (1.0 / max(float(w.sum()), 1e-12))
    cx, cy = sw @ X, sw @ y
    Xc = X - cx
    Xw = Xc.T * w
    A = (_inverse3(Xw @ Xc) @ (Xw @ (y - cy))).T                            # (2, 3)
    (a, b), (_, d) = (A @ A.T).tolist()
    r = math.sqrt(max(a * d - b * b, 0.0))
    k = 1.0 / math.sqrt(a + d + 2.0 * r)
    p, q, u = (a + r) * k, b * k, (d + r) * k                               # the square root of A Aᵀ
    f = 0.5 * (p + u) / (p * u - q * q)
    M = np.array([[u * f, -q * f], [-q * f, p * f]]) @ A
    return M, cy - M @ cx


def _inverse3(g):
    """The inverse of a 3 × 3 matrix by its adjugate, in plain floats. A LAPACK call costs far more than the
    work at this size (in the tracker, SciPy's BLAS threads woke for each one: bench/bench_tracking.py
    prints what the check costs)."""
    (a, b, c), (d, e, f), (g_, h, i) = g.tolist()
    A, B, C = e * i - f * h, f * g_ - d * i, d * h - e * g_
    det = a * A + b * B + c * C
    if abs(det) < 1e-18:
        return np.linalg.pinv(g)
    k = 1.0 / det
    return np.array([[A * k, (c * h - b * i) * k, (b * f - c * e) * k],
                     [B * k, (a * i - c * g_) * k, (c * d - a * f) * k],
                     [C * k, (b * g_ - a * h) * k, (a * e - b * d) * k]])
