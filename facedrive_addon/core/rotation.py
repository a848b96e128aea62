"""Rotation of weighted vertices about an axis: the jaw (SPEC §4) and the eyelids (SPEC §5).

A vertex p with weight w rotates by w · φ about the axis through ``pivot`` along ``axis`` (right-hand
rule). The offsets are computed from the rest positions, so they depend only on φ.
"""
from __future__ import annotations

import numpy as np

from .muscles import check_rest

__all__ = ["Rotor", "series_terms", "frame_terms"]


class Rotor:
    """Precomputed rotation of the weighted vertices of a mesh about one axis.

    Parameters
    ----------
    rest : (N, 3) float
        Rest positions.
    pivot : (3,) float
        A point on the axis.
    axis : (3,) float
        Axis direction (normalised here).
    weights : (N,) float
        Per-vertex weights, finite; 0 means the vertex does not move. Typically in [0, 1].

    Notes
    -----
    For a vertex at v = p − pivot, split v = v∥ + v⊥ along the axis k; rotating by φ gives the
    offset v⊥ (cos φ − 1) + (k × v) sin φ (Rodrigues). v⊥ and k × v are stored for the weighted
    vertices only, so a frame costs two trigonometric functions and two multiply-adds per vertex.
    """

    def __init__(self, rest, pivot, axis, weights):
        p = check_rest(rest)
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (p.shape[0],):
            raise ValueError(f"weights must have shape ({p.shape[0]},), got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ValueError("weights contain NaN or infinite values")
        pivot = np.asarray(pivot, dtype=np.float64)
        k = np.asarray(axis, dtype=np.float64)
        if pivot.shape != (3,) or k.shape != (3,) or not (np.all(np.isfinite(pivot)) and np.all(np.isfinite(k))):
            raise ValueError("pivot and axis must be finite 3-vectors")
        n = np.linalg.norm(k)
        if n < 1e-12:
            raise ValueError("rotation axis has zero length")
        k = k / n
        self.n_vertices = p.shape[0]
        self.index = np.flatnonzero(w != 0.0)
        v = p[self.index] - pivot
        self.weights = w[self.index].astype(np.float32)
        self._perp = (v - np.outer(v @ k, k)).astype(np.float32)
        self._tangent = np.cross(k, v).astype(np.float32)
        self._kernel = _Kernel(self.weights, self._perp, self._tangent)

    def local_offsets(self, angle: float, out=None) -> np.ndarray:
        """Offsets of the weighted vertices only (:attr:`index` order), (K, 3) float32.

        With ``out`` ((K, 3) float32, C-contiguous) the offsets are *added* to it.
        """
        if not np.isfinite(angle):
            raise ValueError(f"rotation angle must be finite, got {angle!r}")
        return self._kernel.add(angle, out)

    def series(self, max_angle: float) -> np.ndarray:
        """The offsets as a polynomial in the angle for angles from 0 to ``max_angle`` (either sign):
        ``local_offsets(φ) ≈ series_terms(φ / max_angle, n) @ B``, so that a frame is one
        matrix–vector product instead of a sine and a cosine per vertex.

        Each vertex's cos(wφ) − 1 and sin(wφ) are fitted by least squares on Chebyshev nodes of
        [0, max_angle], in the terms of :func:`series_terms` (Chebyshev polynomials less their value
        at 0: no turn, no offset; well conditioned, so float32 rows keep the fit's accuracy). n is the
        smallest degree whose error, checked on a fine grid of angles for weights across the rotor's
        range, is below float32's machine epsilon (2⁻²³) times each vertex's distance from the axis:
        within the rounding of the sine and cosine the exact turn computes in float32.

        Returns
        -------
        (n, 3K) float32: one row per term, columns the weighted vertices' x, y, z (:attr:`index` order).
        """
        if not (np.isfinite(max_angle) and max_angle != 0):
            raise ValueError(f"largest angle must be finite and not 0, got {max_angle!r}")
        w = self.weights.astype(np.float64)
        top = float(np.abs(w).max()) if w.size else 0.0
        check_w = np.linspace(-top, top, 129)
        t = np.linspace(0.0, 1.0, 1025)
        for n in range(1, 40):
            nodes = 0.5 * (1.0 - np.cos(np.pi * (np.arange(4 * n) + 0.5) / (4 * n)))
            fit = np.linalg.pinv(series_terms(nodes, n))                               # (n, nodes)
            turns = max_angle * np.outer(nodes, check_w)
            on_grid = series_terms(t, n)
            exact = max_angle * np.outer(t, check_w)
            err = max(np.abs(on_grid @ (fit @ (np.cos(turns) - 1.0)) - (np.cos(exact) - 1.0)).max(),
                      np.abs(on_grid @ (fit @ np.sin(turns)) - np.sin(exact)).max())
            if err <= 2.0 ** -23:
                break
        turns = max_angle * np.outer(nodes, w)
        cos_k, sin_k = fit @ (np.cos(turns) - 1.0), fit @ np.sin(turns)                  # (n, K) each
        perp, tangent = self._perp.astype(np.float64), self._tangent.astype(np.float64)
        rows = cos_k[:, :, None] * perp[None] + sin_k[:, :, None] * tangent[None]
        return rows.reshape(n, -1).astype(np.float32)

    def offsets(self, angle: float, out=None) -> np.ndarray:
        """Offsets for a rotation by ``angle`` (radians, times each vertex's weight).

        Parameters
        ----------
        angle : float
        out : (N, 3) float32, optional
            Accumulate into this array (added to, not overwritten).

        Returns
        -------
        (N, 3) float32
        """
        if not np.isfinite(angle):
            raise ValueError(f"rotation angle must be finite, got {angle!r}")
        if out is None:
            out = np.zeros((self.n_vertices, 3), dtype=np.float32)
        if angle == 0.0 or self.index.size == 0:
            return out
        out[self.index] += self.local_offsets(angle)
        return out


def series_terms(t, n: int) -> np.ndarray:
    """The terms of :meth:`Rotor.series` at t = angle / largest angle ∈ [0, 1]: T_k(2t − 1) − T_k(−1)
    for k = 1 … n (Chebyshev polynomials of the first kind, 0 at t = 0). (n,) for a scalar t,
    (len(t), n) for an array."""
    if np.ndim(t) == 0:
        return np.array(frame_terms(float(t), n))
    from numpy.polynomial.chebyshev import chebvander

    terms = chebvander(2.0 * np.asarray(t, dtype=np.float64) - 1.0, n)[..., 1:]
    return terms - np.where(np.arange(1, n + 1) % 2, -1.0, 1.0)


def frame_terms(t: float, n: int) -> list:
    """:func:`series_terms` of one t, as a list of floats: by the recurrence T_k+1 = 2x T_k − T_k−1,
    for the per-frame path, where numpy's cost per call would be most of the work."""
    x = 2.0 * t - 1.0
    out, prev, cur = [], 1.0, x
    for k in range(n):
        out.append(cur + (1.0 if k % 2 == 0 else -1.0))      # T_k(−1) = (−1)^k, k = 1 … n
        prev, cur = cur, 2.0 * x * cur - prev
    return out


class _Kernel:
    """The arithmetic of one exact turn, on flat float32 arrays with their work space kept:
    offset = v⊥ (cos φ − 1) + (k × v) sin φ with φ = weight · angle.

    Every array is laid out as x, y, z per vertex, so each step is one contiguous pass (multiplying
    an (K, 3) array by a (K, 1) column is several times slower in numpy). Not for concurrent use.
    """

    def __init__(self, weights, perp, tangent):
        k = weights.size
        self.n = k
        self._w3 = np.repeat(np.asarray(weights, np.float32), 3)
        self._perp = np.ascontiguousarray(perp, np.float32).reshape(-1)
        self._tangent = np.ascontiguousarray(tangent, np.float32).reshape(-1)
        self._phi, self._c, self._s = (np.empty(3 * k, np.float32) for _ in range(3))

    def add(self, angle: float, out=None) -> np.ndarray:
        if out is None:
            out = np.zeros((self.n, 3), dtype=np.float32)
        elif out.shape != (self.n, 3) or out.dtype != np.float32 or not out.flags.c_contiguous:
            raise ValueError(f"out must be a C-contiguous float32 ({self.n}, 3) array, got {out.dtype} {out.shape}")
        if self.n == 0:
            return out
        phi, c, s = self._phi, self._c, self._s
        np.multiply(self._w3, np.float32(angle), out=phi)
        np.cos(phi, out=c)
        c -= 1.0
        np.sin(phi, out=s)
        c *= self._perp
        s *= self._tangent
        flat = out.reshape(-1)
        flat += c
        flat += s
        return out
