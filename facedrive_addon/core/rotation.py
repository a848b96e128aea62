"""Rotation of weighted vertices about an axis: the jaw (SPEC §4) and the eyelids (SPEC §5).

A vertex p with weight w rotates by w · φ about the axis through ``pivot`` along ``axis`` (right-hand
rule). The offsets are computed from the rest positions, so they depend only on φ.
"""
from __future__ import annotations

import numpy as np

from .muscles import check_rest

__all__ = ["Rotor", "RotorSet"]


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
        self._kernel = _Kernel(self.weights, self._perp, self._tangent, np.zeros(self.index.size, np.int64))

    def local_offsets(self, angle: float, out=None) -> np.ndarray:
        """Offsets of the weighted vertices only (:attr:`index` order), (K, 3) float32.

        With ``out`` ((K, 3) float32, C-contiguous) the offsets are *added* to it.
        """
        if not np.isfinite(angle):
            raise ValueError(f"rotation angle must be finite, got {angle!r}")
        return self._kernel.add((angle,), out)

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


class RotorSet:
    """Several rotors turned in one pass, each by its own angle (a face's four eyelids): one frame
    costs one pass over all their vertices instead of one short pass per rotor.

    Parameters
    ----------
    rotors : sequence of Rotor
        Built on the same mesh; :attr:`index` lists their vertices one rotor after the other (a vertex
        two rotors move appears twice).
    """

    def __init__(self, rotors):
        rotors = tuple(rotors)
        if not rotors:
            raise ValueError("a rotor set needs at least one rotor")
        self.n_rotors = len(rotors)
        self.index = np.concatenate([r.index for r in rotors])
        self._kernel = _Kernel(np.concatenate([r.weights for r in rotors]),
                               np.concatenate([r._perp for r in rotors]),
                               np.concatenate([r._tangent for r in rotors]),
                               np.concatenate([np.full(r.index.size, i, np.int64) for i, r in enumerate(rotors)]))

    def local_offsets(self, angles, out=None) -> np.ndarray:
        """Offsets of :attr:`index`'s entries, (K, 3) float32, rotor i turned by ``angles[i]``.

        With ``out`` ((K, 3) float32, C-contiguous) the offsets are *added* to it.
        """
        a = np.asarray(angles, dtype=np.float64)
        if a.shape != (self.n_rotors,) or not np.all(np.isfinite(a)):
            raise ValueError(f"need {self.n_rotors} finite rotation angles, got {angles!r}")
        return self._kernel.add(a, out)


class _Kernel:
    """The per-frame arithmetic of a rotation, on flat float32 arrays with their work space kept:
    offset = v⊥ (cos φ − 1) + (k × v) sin φ with φ = weight · angle of the vertex's rotor.

    Every array is laid out as x, y, z per vertex, so each step is one contiguous pass (multiplying
    an (K, 3) array by a (K, 1) column is several times slower in numpy). Not for concurrent use.
    """

    def __init__(self, weights, perp, tangent, group):
        k = weights.size
        self.n = k
        self._w3 = np.repeat(np.asarray(weights, np.float32), 3)
        self._perp = np.ascontiguousarray(perp, np.float32).reshape(-1)
        self._tangent = np.ascontiguousarray(tangent, np.float32).reshape(-1)
        self._group3 = np.repeat(np.asarray(group, np.int64), 3)
        self._single = bool(np.all(group == 0))
        self._phi, self._c, self._s = (np.empty(3 * k, np.float32) for _ in range(3))

    def add(self, angles, out=None) -> np.ndarray:
        if out is None:
            out = np.zeros((self.n, 3), dtype=np.float32)
        elif out.shape != (self.n, 3) or out.dtype != np.float32 or not out.flags.c_contiguous:
            raise ValueError(f"out must be a C-contiguous float32 ({self.n}, 3) array, got {out.dtype} {out.shape}")
        if self.n == 0:
            return out
        phi, c, s = self._phi, self._c, self._s
        if self._single:
            np.multiply(self._w3, np.float32(angles[0]), out=phi)
        else:
            np.take(np.asarray(angles, np.float32), self._group3, out=phi)
            phi *= self._w3
        np.cos(phi, out=c)
        c -= 1.0
        np.sin(phi, out=s)
        c *= self._perp
        s *= self._tangent
        flat = out.reshape(-1)
        flat += c
        flat += s
        return out
