"""Waters' physical muscle model (SPEC §3; paper §1.1, eqs. 1–3).

Three kinds of muscle, each a frozen dataclass that knows its *unit field*: the displacement of every
rest vertex for a contraction Δl = 1 (in object units). Eq. (1) is linear in Δl, so a frame's muscle
deformation is a weighted sum of unit fields, precomputed once per mesh by :class:`MuscleField`
(a sparse matrix) and applied per frame with one sparse multiply.

All positions are object-space coordinates of the mesh (any unit; radii use the same unit), angles
are radians.

Linear (vector) muscle, eqs. 1–3: a vertex p inside the cone of half-angle θ around v_o→v_m, with
d = |p − v_o| ≤ R_f, moves toward v_o by k · a_g · r · Δl, where a_g = cos(α/θ · π/2) and
r = cos((1 − d/R_s) · π/2) for d ≤ R_s, r = cos((d − R_s)/(R_f − R_s) · π/2) for R_s < d ≤ R_f.

Sphincter (Waters), with our 3D completion: an ellipse of semi-axes l_x, l_y around c in the plane
spanned by ``x_axis`` and ``y_axis``; a vertex with in-plane offset (x, y) and out-of-plane offset z
moves toward c, within the plane, by k · f · Δl · cos(π/2 · |z| / depth), f = 1 − √(x²/l_x² + y²/l_y²),
for f > 0 and |z| < depth.

Sheet (broad linear) muscle, our definition: parallel fibres from an origin line toward the insertion
(direction u); a vertex at distance a ≥ 0 along u, offset b across (along ``width_axis``) and z out of
the sheet moves along −u by k · r(a) · cos(π/2 · |b| / half_width) · cos(π/2 · |z| / depth) · Δl, with r
from eq. (3).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence, Union

import numpy as np

__all__ = [
    "LinearMuscle", "SphincterMuscle", "SheetMuscle", "Muscle", "MuscleField",
    "angular_factor", "radial_factor", "check_rest",
]

_HALF_PI = 0.5 * math.pi


def check_rest(rest) -> np.ndarray:
    """Validate rest positions: (N, 3), finite. Returns float64 (N, 3)."""
    a = np.asarray(rest, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"rest positions must have shape (N, 3), got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = int(np.count_nonzero(~np.isfinite(a).all(axis=1)))
        raise ValueError(f"rest positions contain NaN or infinite coordinates ({bad} vertices)")
    return a


def _vec3(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be a finite 3-vector, got {v!r}")
    return a


def _unit(v, what: str) -> np.ndarray:
    a = _vec3(v, what)
    n = np.linalg.norm(a)
    if n < 1e-12:
        raise ValueError(f"{what} has zero length")
    return a / n


def _positive(x, what: str) -> float:
    if not (isinstance(x, (int, float, np.floating, np.integer)) and math.isfinite(x) and x > 0):
        raise ValueError(f"{what} must be a finite number > 0, got {x!r}")
    return float(x)


def _finite(x, what: str) -> float:
    if not (isinstance(x, (int, float, np.floating, np.integer)) and math.isfinite(x)):
        raise ValueError(f"{what} must be a finite number, got {x!r}")
    return float(x)


def _cos_falloff(t):
    """cos(t · π/2) for t in [0, 1], computed as sin((1 − t) · π/2) so that t = 1 gives exactly 0."""
    return np.sin((1.0 - np.asarray(t, dtype=np.float64)) * _HALF_PI)


def angular_factor(alpha, theta: float):
    """Eq. (2): a_g = cos(α/θ · π/2); 1 on the muscle axis, 0 on the zone boundary α = θ."""
    return _cos_falloff(np.asarray(alpha, dtype=np.float64) / theta)


def radial_factor(d, r_start: float, r_finish: float):
    """Eq. (3): 0 at the origin, 1 at d = R_s, 0 at d = R_f (0 beyond)."""
    d = np.asarray(d, dtype=np.float64)
    inner = _cos_falloff(1.0 - d / r_start)
    outer = _cos_falloff(np.clip((d - r_start) / (r_finish - r_start), 0.0, 1.0))
    return np.where(d <= r_start, inner, np.where(d <= r_finish, outer, 0.0))


@dataclass(frozen=True)
class LinearMuscle:
    """A Waters linear (vector) muscle.

    Attributes
    ----------
    name : str
    origin : (3,) float
        v_o, fixed on bone.
    insertion : (3,) float
        v_m, in the skin; with ``origin`` it sets the muscle axis.
    zone_angle : float
        θ, half-angle of the zone of influence, radians, in (0, π).
    r_start, r_finish : float
        R_s and R_f, distances from the origin, 0 < R_s < R_f.
    k : float
        Elasticity: a vertex moves at most k · Δl.
    """

    name: str
    origin: tuple
    insertion: tuple
    zone_angle: float
    r_start: float
    r_finish: float
    k: float = 1.0

    def __post_init__(self):
        o = _vec3(self.origin, f"muscle {self.name!r}: origin")
        m = _vec3(self.insertion, f"muscle {self.name!r}: insertion")
        if np.linalg.norm(m - o) < 1e-12:
            raise ValueError(f"muscle {self.name!r} has zero length: origin and insertion coincide")
        th = _finite(self.zone_angle, f"muscle {self.name!r}: zone_angle")
        if not (0.0 < th < math.pi):
            raise ValueError(f"muscle {self.name!r}: zone_angle θ must lie in (0, π) radians, got {th}")
        rs = _positive(self.r_start, f"muscle {self.name!r}: r_start (R_s)")
        rf = _positive(self.r_finish, f"muscle {self.name!r}: r_finish (R_f)")
        if rf <= rs:
            raise ValueError(f"muscle {self.name!r}: R_f ({rf}) must be greater than R_s ({rs})")
        _finite(self.k, f"muscle {self.name!r}: k")

    def unit_field(self, rest) -> np.ndarray:
        """Displacements (N, 3) of the rest vertices for Δl = 1 (eq. 1)."""
        p = check_rest(rest)
        o = np.asarray(self.origin, float)
        axis = np.asarray(self.insertion, float) - o
        axis /= np.linalg.norm(axis)
        v = p - o
        d = np.linalg.norm(v, axis=1)
        out = np.zeros_like(p)
        near = (d > 0) & (d <= self.r_finish)
        if not near.any():
            return out
        vn, dn = v[near], d[near]
        alpha = np.arccos(np.clip(vn @ axis / dn, -1.0, 1.0))
        inside = alpha <= self.zone_angle
        factor = self.k * angular_factor(alpha, self.zone_angle) * radial_factor(dn, self.r_start, self.r_finish)
        factor = np.where(inside, factor, 0.0)
        out[near] = -vn / dn[:, None] * factor[:, None]
        return out


@dataclass(frozen=True)
class SphincterMuscle:
    """A Waters sphincter (the orbicularis oris).

    Attributes
    ----------
    name : str
    centre : (3,) float
    x_axis, y_axis : (3,) float
        Directions of the ellipse's semi-axes in the mouth plane (``y_axis`` is made orthogonal to
        ``x_axis``).
    semi_x, semi_y : float
        l_x and l_y, > 0.
    depth : float
        Half-thickness of the zone out of the plane, > 0.
    k : float
    """

    name: str
    centre: tuple
    x_axis: tuple
    y_axis: tuple
    semi_x: float
    semi_y: float
    depth: float
    k: float = 1.0

    def __post_init__(self):
        _vec3(self.centre, f"muscle {self.name!r}: centre")
        ex = _unit(self.x_axis, f"muscle {self.name!r}: x_axis")
        ey = _vec3(self.y_axis, f"muscle {self.name!r}: y_axis")
        if np.linalg.norm(ey - (ey @ ex) * ex) < 1e-9:
            raise ValueError(f"muscle {self.name!r}: y_axis is parallel to x_axis")
        _positive(self.semi_x, f"muscle {self.name!r}: semi_x")
        _positive(self.semi_y, f"muscle {self.name!r}: semi_y")
        _positive(self.depth, f"muscle {self.name!r}: depth")
        _finite(self.k, f"muscle {self.name!r}: k")

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ex = _unit(self.x_axis, "x_axis")
        ey = np.asarray(self.y_axis, float)
        ey = ey - (ey @ ex) * ex
        ey /= np.linalg.norm(ey)
        return ex, ey, np.cross(ex, ey)

    def unit_field(self, rest) -> np.ndarray:
        p = check_rest(rest)
        ex, ey, ez = self.frame()
        v = p - np.asarray(self.centre, float)
        x, y, z = v @ ex, v @ ey, v @ ez
        rho = np.sqrt((x / self.semi_x) ** 2 + (y / self.semi_y) ** 2)
        planar = np.hypot(x, y)
        inside = (rho < 1.0) & (np.abs(z) < self.depth) & (planar > 0)
        out = np.zeros_like(p)
        if not inside.any():
            return out
        f = (1.0 - rho[inside]) * _cos_falloff(np.abs(z[inside]) / self.depth) * self.k
        direction = -(x[inside, None] * ex + y[inside, None] * ey) / planar[inside, None]
        out[inside] = direction * f[:, None]
        return out


@dataclass(frozen=True)
class SheetMuscle:
    """A broad (sheet) linear muscle: parallel fibres (SPEC §3, our definition).

    Attributes
    ----------
    name : str
    origin : (3,) float
        Centre of the origin line.
    insertion : (3,) float
        Where the fibres insert; u = unit(insertion − origin) is the fibre direction.
    width_axis : (3,) float
        Direction across the fibres (made orthogonal to u).
    half_width : float
        Half the sheet's width, > 0.
    r_start, r_finish : float
        Along-fibre falloff of eq. (3), 0 < R_s < R_f.
    depth : float
        Half-thickness out of the sheet, > 0.
    k : float
    """

    name: str
    origin: tuple
    insertion: tuple
    width_axis: tuple
    half_width: float
    r_start: float
    r_finish: float
    depth: float
    k: float = 1.0

    def __post_init__(self):
        o = _vec3(self.origin, f"muscle {self.name!r}: origin")
        m = _vec3(self.insertion, f"muscle {self.name!r}: insertion")
        if np.linalg.norm(m - o) < 1e-12:
            raise ValueError(f"muscle {self.name!r} has zero length: origin and insertion coincide")
        u = (m - o) / np.linalg.norm(m - o)
        w = _vec3(self.width_axis, f"muscle {self.name!r}: width_axis")
        if np.linalg.norm(w - (w @ u) * u) < 1e-9:
            raise ValueError(f"muscle {self.name!r}: width_axis is parallel to the fibres")
        _positive(self.half_width, f"muscle {self.name!r}: half_width")
        rs = _positive(self.r_start, f"muscle {self.name!r}: r_start (R_s)")
        rf = _positive(self.r_finish, f"muscle {self.name!r}: r_finish (R_f)")
        if rf <= rs:
            raise ValueError(f"muscle {self.name!r}: R_f ({rf}) must be greater than R_s ({rs})")
        _positive(self.depth, f"muscle {self.name!r}: depth")
        _finite(self.k, f"muscle {self.name!r}: k")

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        o = np.asarray(self.origin, float)
        u = np.asarray(self.insertion, float) - o
        u /= np.linalg.norm(u)
        w = np.asarray(self.width_axis, float)
        w = w - (w @ u) * u
        w /= np.linalg.norm(w)
        return u, w, np.cross(u, w)

    def unit_field(self, rest) -> np.ndarray:
        p = check_rest(rest)
        u, w, n = self.frame()
        v = p - np.asarray(self.origin, float)
        a, b, z = v @ u, v @ w, v @ n
        inside = (a >= 0) & (a <= self.r_finish) & (np.abs(b) < self.half_width) & (np.abs(z) < self.depth)
        out = np.zeros_like(p)
        if not inside.any():
            return out
        f = (self.k * radial_factor(a[inside], self.r_start, self.r_finish)
             * _cos_falloff(np.abs(b[inside]) / self.half_width)
             * _cos_falloff(np.abs(z[inside]) / self.depth))
        out[inside] = -u * f[:, None]
        return out


Muscle = Union[LinearMuscle, SphincterMuscle, SheetMuscle]


class MuscleField:
    """The precomputed muscle operator of one mesh: contractions (M,) → vertex offsets (N, 3).

    Parameters
    ----------
    rest : (N, 3) float
        Rest positions, object space.
    muscles : sequence of Muscle, length M
    exclude : sequence of (array of int or None), length M, optional
        Vertex indices each muscle must not move (e.g. upper-lip vertices for a lower-lip muscle).

    Notes
    -----
    Offsets are computed from the rest pose and summed over muscles, so they do not depend on the
    order of the muscles or on earlier frames. The operator is a CSC matrix of shape (3·A, M) over the
    A vertices any muscle touches; a frame costs one sparse multiply and one scatter.
    """

    def __init__(self, rest, muscles: Sequence[Muscle], exclude=None):
        p = check_rest(rest)
        self.n_vertices = p.shape[0]
        self.names = tuple(m.name for m in muscles)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"muscle names must be unique, got {self.names}")
        if exclude is not None and len(exclude) != len(muscles):
            raise ValueError(f"exclude must give one entry per muscle ({len(muscles)}), got {len(exclude)}")
        fields = []
        for j, m in enumerate(muscles):
            f = m.unit_field(p)
            if exclude is not None and exclude[j] is not None:
                idx = np.asarray(exclude[j], dtype=np.int64)
                if idx.size and (idx.min() < 0 or idx.max() >= p.shape[0]):
                    raise ValueError(f"muscle {m.name!r}: excluded vertex index out of range 0…{p.shape[0] - 1}")
                f[idx] = 0.0
            fields.append(f)
        touched = np.zeros(p.shape[0], dtype=bool)
        for f in fields:
            touched |= np.any(f != 0.0, axis=1)
        self.active = np.flatnonzero(touched)
        self._build_matrix(fields)

    def _build_matrix(self, fields):
        pos = np.full(self.n_vertices, -1, dtype=np.int64)
        pos[self.active] = np.arange(self.active.size)
        rows, cols, vals = [], [], []
        for j, f in enumerate(fields):
            idx = np.flatnonzero(np.any(f != 0.0, axis=1))
            r = (3 * pos[idx])[:, None] + np.arange(3)[None, :]
            rows.append(r.ravel())
            cols.append(np.full(r.size, j, dtype=np.int64))
            vals.append(f[idx].ravel())
        self._coo = (np.concatenate(rows) if rows else np.zeros(0, np.int64),
                     np.concatenate(cols) if cols else np.zeros(0, np.int64),
                     np.concatenate(vals).astype(np.float32) if vals else np.zeros(0, np.float32))
        self.matrix = self.matrix_for(self.active)

    def matrix_for(self, order) -> "scipy.sparse.csr_matrix":
        """The operator with its rows in a given vertex order: (3·len(order), M), rows 3k…3k+2 for
        vertex ``order[k]``. ``order`` must contain every vertex a muscle touches (:attr:`active`)."""
        from scipy.sparse import csr_matrix

        order = np.asarray(order, dtype=np.int64)
        where = np.full(self.n_vertices, -1, dtype=np.int64)
        where[order] = np.arange(order.size)
        new_pos = where[self.active]
        if np.any(new_pos < 0):
            raise ValueError("the vertex order leaves out vertices that muscles move")
        rows, cols, vals = self._coo
        remapped = 3 * new_pos[rows // 3] + rows % 3
        m = csr_matrix((vals, (remapped, cols)), shape=(3 * order.size, len(self.names)))
        m.sum_duplicates()
        m.eliminate_zeros()
        return m

    @property
    def n_muscles(self) -> int:
        return len(self.names)

    def unit_field(self, j: int) -> np.ndarray:
        """Muscle ``j``'s unit field on all vertices (N, 3), float32 (for display and tests)."""
        e = np.zeros(self.n_muscles, dtype=np.float32)
        e[j] = 1.0
        return self.apply(e)

    def apply(self, contractions, out=None) -> np.ndarray:
        """Vertex offsets for the given contractions.

        Parameters
        ----------
        contractions : (M,) float
            Δl per muscle, object units.
        out : (N, 3) float32, optional
            Accumulate into this array (it is *added to*, not overwritten).

        Returns
        -------
        (N, 3) float32
        """
        c = np.asarray(contractions, dtype=np.float32)
        if c.shape != (self.n_muscles,):
            raise ValueError(f"contractions must have shape ({self.n_muscles},), got {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("contractions contain NaN or infinite values")
        if out is None:
            out = np.zeros((self.n_vertices, 3), dtype=np.float32)
        if self.active.size:
            out[self.active] += (self.matrix @ c).reshape(-1, 3)
        return out
