"""Rotation of weighted vertices about an axis: the jaw (SPEC §4) and the eyelids (SPEC §5).

A vertex p with weight w rotates by w · φ about the axis through ``pivot`` along ``axis`` (right-hand
rule). The offsets are computed from the rest positions, so they depend only on φ.
"""
from __future__ import annotations

import numpy as np

from .muscles import check_rest

__all__ = ["Rotor"]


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

    def local_offsets(self, angle: float, out=None) -> np.ndarray:
        """Offsets of the weighted vertices only (:attr:`index` order), (K, 3) float32.

        With ``out`` ((K, 3) float32) the offsets are *added* to it.
        """
        if not np.isfinite(angle):
            raise ValueError(f"rotation angle must be finite, got {angle!r}")
        phi = self.weights * np.float32(angle)
        c = np.cos(phi)
        c -= 1.0
        s = np.sin(phi)
        if out is None:
            return self._perp * c[:, None] + self._tangent * s[:, None]
        out += self._perp * c[:, None]
        out += self._tangent * s[:, None]
        return out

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
