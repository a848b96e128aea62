"""The per-frame function: five curve values → vertex offsets (SPEC §3–6).

    offsets = Σ_m Δl_m · U_m            muscles (U_m: unit field of muscle m, Δl_m = gain · max · curve)
            + jaw rotation by β          β = linkage(θ2), θ2 from the mouth curve (or time);
                                         "OPENING": β that parts the lips by l1 × widest
            + lid rotations              upper and lower lid of each eye, by the eye's curve
                                         (and, version 4 on, the lids' slide toward the nose)

Every term is computed from the rest pose, so the result is a pure function of (rest, rig, curve
values, gains, crank angle): deterministic, and independent of the order in which frames are visited.

:class:`FaceDriver` precomputes everything that does not change per frame; :func:`frame_offsets` is
the same computation as one call, for one-off use.
"""
from __future__ import annotations

import numpy as np

from .curves import N_CURVES
from .linkage import FRAME_LOCAL_MODES, crank_continuous, crank_from_curve, crank_of_mouth, jaw_angle
from .muscles import MuscleField, check_rest
from .rig import Rig
from .rotation import Rotor, frame_terms

__all__ = ["FaceDriver", "frame_offsets"]


class FaceDriver:
    """A rig bound to the rest positions of one mesh.

    Parameters
    ----------
    rest : (N, 3) float
        Rest positions, object space.
    rig : Rig

    Raises
    ------
    ValueError
        Bad rest positions, or rig arrays that do not match the mesh.
    """

    def __init__(self, rest, rig: Rig):
        p = check_rest(rest)
        rig.check_vertices(p.shape[0])
        self.rig = rig
        self.n_vertices = p.shape[0]
        self.muscles = MuscleField(p, [m.muscle for m in rig.muscles], [m.exclude for m in rig.muscles])
        self._curve_of = np.array([m.curve for m in rig.muscles], dtype=np.int64)
        self._scale = np.array([m.max_contraction for m in rig.muscles], dtype=np.float64)
        self.jaw = None if rig.jaw is None else Rotor(p, rig.jaw.pivot, rig.jaw.axis, rig.jaw.weights)
        self.lids = tuple(
            (lid, Rotor(p, lid.centre, lid.axis, lid.upper_weights), Rotor(p, lid.centre, lid.axis, lid.lower_weights))
            for lid in rig.eyelids)
        self.slides = tuple((lid, Rotor(p, lid.centre, lid.slide_axis, lid.slide_weights))
                            for lid in rig.eyelids if lid.slide_angle)
        """Each lid pair that slides toward the nose (rig version 4 on): (its Eyelid, the slide's Rotor)."""
        self._rest = p
        self._layout()
        self._jaw_model()
        self._opening = self._opening_model(p)

    def set_jaw(self, alpha: float, mode: str, omega: float) -> None:
        """Change the jaw's α, mode and ω: the one place they change, so that everything made from
        them (the ``"OPENING"`` table of openings over β ∈ [0, 2α]) follows."""
        import dataclasses

        jaw = self.rig.jaw
        if jaw is None or (jaw.alpha, jaw.mode, jaw.omega) == (alpha, mode, omega):
            return
        self.rig = dataclasses.replace(self.rig, jaw=dataclasses.replace(jaw, alpha=alpha, mode=mode, omega=omega))
        if alpha != jaw.alpha:
            self._jaw_model()
            self._opening = self._opening_model(self._rest)

    def _opening_model(self, p):
        """For ``"OPENING"``: how the muscles and the jaw open the mouth between the lip middles.

        Returns None without lip vertices; else (per-muscle opening per unit Δl (M,), the jaw's
        opening at sampled β (increasing), those β).
        """
        jaw = self.rig.jaw
        if jaw is None or jaw.lips is None:
            return None
        up = jaw.up
        per_muscle = np.zeros(len(self.rig.muscles))
        for vertex, sign in zip(jaw.lips, (1.0, -1.0)):
            k = vertex - self._first
            if 0 <= k < self._matrix.shape[0] // 3 and self._matrix.shape[1]:
                per_muscle += sign * (up @ self._matrix[3 * k:3 * k + 3].toarray())
        lips = Rotor(p[list(jaw.lips)], jaw.pivot, jaw.axis, jaw.weights[list(jaw.lips)])
        betas = np.linspace(0.0, 2.0 * jaw.alpha, 257)
        opening = np.array([(lips.offsets(b) @ up) @ (1.0, -1.0) for b in betas])
        opening = np.maximum.accumulate(opening)
        if not opening[-1] > 0:
            return None                      # the jaw does not part these lips: nothing to match
        return per_muscle, opening, betas

    def _layout(self):
        """Everything a frame writes lies in one span of the vertex order, from the first vertex that
        anything moves to the last (:attr:`touched`, sorted). A frame writes that span whole, at the
        speed of reading its terms once, instead of scattering into it vertex by vertex; only the
        four lids (a few hundred vertices) go by index. See :meth:`_pieces`."""
        jaw_idx = self.jaw.index if self.jaw is not None else np.zeros(0, np.int64)
        parts = ([self.muscles.active, jaw_idx] + [r.index for _, u, l in self.lids for r in (u, l)]
                 + [r.index for _, r in self.slides])
        self.touched = np.unique(np.concatenate(parts)).astype(np.int64)
        first = int(self.touched[0]) if self.touched.size else 0
        last = int(self.touched[-1]) + 1 if self.touched.size else 0
        self._first = first
        self._span = slice(3 * first, 3 * last)
        self._matrix = self.muscles.matrix_for(np.arange(first, last))   # rows 3k … 3k+2: vertex first + k
        self._rest_span = np.ascontiguousarray(self._rest.astype(np.float32).reshape(-1)[self._span])
        self._pieces_of = None                    # (gains, pieces) for the last gains a frame had
        m = self._matrix.tocsc()
        self._per_curve = []                      # each curve that moves muscles: its muscles over their rows
        for j in range(N_CURVES):
            cols = np.flatnonzero(self._curve_of == j)
            sub = m[:, cols]
            sub.eliminate_zeros()
            if sub.nnz:
                r0, r1 = int(sub.indices.min()), int(sub.indices.max()) + 1
                sub = sub[r0:r1]
                self._per_curve.append((j, slice(r0, r1), cols, sub, np.unique(sub.indices)))
        self._muscle_curves = np.array([j for j, *_ in self._per_curve], np.int64)
        if self.jaw is not None and jaw_idx.size:
            j0, j1 = int(jaw_idx.min()), int(jaw_idx.max()) + 1
            self._jaw_span = slice(3 * (j0 - first), 3 * (j1 - first))
            self._jaw_cols = (3 * (jaw_idx - j0)[:, None] + np.arange(3)).ravel()
        # The lids: each one's turn as a series in its curve's value (Rotor.series; the lower lids turn
        # the other way), all of them one product over their vertices (each vertex once, so a vertex
        # two lids move sums both), added into the span by index.
        self._lid_terms, blocks = [], []             # per lid that turns: (its curve, terms of its series)
        turns = [(lid, rotor, angle) for lid, upper, lower in self.lids
                 for rotor, angle in ((upper, lid.upper_angle), (lower, -lid.lower_angle))]
        turns += [(lid, rotor, lid.slide_angle) for lid, rotor in self.slides]
        for lid, rotor, angle in turns:
            if angle and rotor.index.size:
                blocks.append((rotor.index, rotor.series(angle)))
                self._lid_terms.append((lid.curve, blocks[-1][1].shape[0]))
        self._lid_rows = None
        if blocks:
            idx = np.unique(np.concatenate([i for i, _ in blocks]))
            self._lid_rows = np.zeros((sum(r.shape[0] for _, r in blocks), 3 * idx.size), np.float32)
            k = 0
            for i, rows in blocks:
                self._lid_rows[k:k + rows.shape[0], (3 * np.searchsorted(idx, i)[:, None] + np.arange(3)).ravel()] = rows
                k += rows.shape[0]
            self._lid_flat = (3 * (idx - first)[:, None] + np.arange(3)).ravel()

    def _jaw_model(self):
        """The jaw's rotation over its span as a series in t = β / 2α (:meth:`.Rotor.series`), good up
        to 2α, the widest the linkage opens (every β the driver computes is in [0, 2α])."""
        self._jaw_series = None
        self._pieces_of = None
        if self.jaw is None or not self.jaw.index.size:
            self._n_jaw = 0
            return
        self._jaw_max = 2.0 * self.rig.jaw.alpha
        rows = self.jaw.series(self._jaw_max)
        self._jaw_series = np.zeros((rows.shape[0], self._jaw_span.stop - self._jaw_span.start), np.float32)
        self._jaw_series[:, self._jaw_cols] = rows
        self._n_jaw = rows.shape[0]                # terms of the series

    def _pieces(self, gains) -> list:
        """The span cut wherever a term starts or stops, each piece with the rows of the terms over it.

        The terms are the rest pose (over the whole span), the jaw's series (over the jaw's span) and,
        for each curve that moves muscles, the sum of its muscles' fields times gain × largest
        contraction (over that curve's rows). A frame writes each piece by one product of its rows
        with their coefficients (:meth:`_coefficients`): every number of every term is read once and
        the span written once. Returns [(slice of the span, coefficient indices, rows (k, length))];
        made again when the gains change.
        """
        cached = self._pieces_of
        if cached is not None and np.array_equal(cached[0], gains):
            return cached[1]
        weight = gains * self._scale
        n_jaw = self._n_jaw
        terms = []
        if self._jaw_series is not None:
            terms += _without_gaps(self._jaw_span, list(range(1, 1 + n_jaw)), self._jaw_series, self._jaw_cols)
        for q, (j, rows, cols, m, moving) in enumerate(self._per_curve):
            field = np.asarray(m @ weight[cols], dtype=np.float32)[None]
            terms += _without_gaps(rows, [1 + n_jaw + q], field, moving)
        terms.insert(0, (slice(0, self._rest_span.size), [0], self._rest_span[None]))
        cuts = sorted({t[0].start for t in terms} | {t[0].stop for t in terms})
        lids = self._lid_flat if self._lid_rows is not None else np.zeros(0, np.int64)
        pieces = []
        for a, b in zip(cuts[:-1], cuts[1:]):
            over = [t for t in terms if t[0].start <= a and b <= t[0].stop]
            if len(over) == 1 and np.searchsorted(lids, a) == np.searchsorted(lids, b):
                continue                         # the rest alone and no lid: the span already holds it (or 0)
            rows = np.concatenate([t[2][:, a - t[0].start:b - t[0].start] for t in over])
            pieces.append((slice(a, b), np.array([i for t in over for i in t[1]], np.int64),
                           np.ascontiguousarray(rows)))
        self._pieces_of = (np.array(gains, copy=True), pieces)
        return pieces

    def _coefficients(self, c, rest: bool, t) -> np.ndarray:
        """The terms' coefficients of one frame (float32): rest (1 or 0), the n terms of the jaw's series
        (:func:`.frame_terms` of t = β / 2α; all 0 when the jaw is shut), then each muscle curve's value."""
        n = self._n_jaw
        x = np.empty(1 + n + self._muscle_curves.size, np.float32)
        x[0] = 1.0 if rest else 0.0
        x[1:1 + n] = frame_terms(t, n) if t else 0.0
        x[1 + n:] = c[self._muscle_curves]
        return x

    # --- the pieces ---------------------------------------------------------------------------

    @staticmethod
    def check_curves(curves) -> np.ndarray:
        """Validate five curve values; returns them clamped to [0, 1] as float64 (5,)."""
        c = np.asarray(curves, dtype=np.float64)
        if c.shape != (N_CURVES,):
            raise ValueError(f"curve values must have shape ({N_CURVES},) (mouth, eye_l, eye_r, face, brow), got {c.shape}")
        if not np.isfinite(c).all():
            raise ValueError(f"curve values contain NaN or infinite values: {c.tolist()}")
        return np.minimum(np.maximum(c, 0.0), 1.0)

    def contractions(self, curves, gains=None) -> np.ndarray:
        """Δl per muscle (M,), object units: gain × max_contraction × value of the muscle's curve."""
        return self._contractions(self.check_curves(curves), gains)

    def _contractions(self, c, gains):
        return self._checked_gains(gains) * self._scale * c[self._curve_of]

    def _checked_gains(self, gains) -> np.ndarray:
        g = self.rig.default_gains() if gains is None else np.asarray(gains, dtype=np.float64)
        if g.shape != self._scale.shape:
            raise ValueError(f"gains must have shape ({self._scale.size},), one per muscle, got {g.shape}")
        if not np.isfinite(g).all():
            raise ValueError("gains contain NaN or infinite values")
        return g

    def jaw_angle(self, curves, gains=None, crank=None) -> float:
        """β, the jaw's opening angle (radians) for one frame's curve values.

        ``"OPENING"`` (with the rig's lip vertices) opens the jaw so that the mouth, muscles and jaw
        together, opens by l1 × the jaw's widest opening: a smile that already parts the lips takes
        its share off the jaw's. The other modes go through the crank (``crank`` or, for
        ``"AMPLITUDE"``, from l1).
        """
        if self.rig.jaw is None:
            return 0.0
        c = self.check_curves(curves)
        return self._beta(c, self.contractions(c, gains), crank)

    def _beta(self, c, dl, crank):
        jaw = self.rig.jaw
        if crank is None and jaw.mode == "OPENING" and self._opening is not None:
            per_muscle, opening, betas = self._opening
            lips = float(per_muscle @ dl) if per_muscle.size else 0.0
            return float(np.interp(c[0] * opening[-1] - lips, opening, betas))
        theta2 = self.crank_angle(c[0]) if crank is None else float(crank)
        return float(jaw_angle(theta2, jaw.alpha))

    def crank_angle(self, mouth: float) -> float:
        """θ2 from the frame's mouth value: the rig's mode where it is frame-local, else ``"AMPLITUDE"``."""
        jaw = self.rig.jaw
        return float(crank_of_mouth(jaw.mode if jaw.mode in FRAME_LOCAL_MODES else "AMPLITUDE", mouth, jaw.alpha))

    def crank_series(self, frames, mouth, fps: float) -> np.ndarray:
        """θ2 at each frame for the rig's jaw mode.

        Parameters
        ----------
        frames : (F,) float
            Consecutive frame numbers from the start of the clip.
        mouth : (F,) float
            l1 at those frames.
        fps : float
            Frames per second (> 0).

        Returns
        -------
        (F,) float, radians. For ``"OPENING"``: the crank of the jaw alone (β = 2α · l1); the opening
        the driver applies also takes the lips' share off (:meth:`jaw_angle`), which needs all curves.
        """
        jaw = self.rig.jaw
        if jaw is None:
            raise ValueError("this rig has no jaw")
        f = np.asarray(frames, dtype=np.float64)
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps!r}")
        if jaw.mode in FRAME_LOCAL_MODES:
            return crank_of_mouth(jaw.mode, mouth, jaw.alpha)
        if jaw.mode == "CONTINUOUS":
            return crank_continuous((f - f[0]) / fps, jaw.omega)
        return crank_from_curve(mouth, 1.0 / fps, jaw.alpha, jaw.omega)

    # --- the frame ----------------------------------------------------------------------------

    def offsets(self, curves, gains=None, crank=None, out=None) -> np.ndarray:
        """Vertex offsets of one frame.

        Parameters
        ----------
        curves : (5,) float
            l1 … l5 at the frame (clamped to [0, 1]).
        gains : (M,) float, optional
            Per-muscle gains (default: the rig's).
        crank : float, optional
            Crank angle θ2 (radians) of the frame; default: from l1 by the rig's jaw mode where that is
            frame-local (``"AMPLITUDE"``, ``"OPENING"``). Pass it for the others (:meth:`crank_series`).
        out : (N, 3) float32, optional
            Written into (overwritten) and returned.

        Returns
        -------
        (N, 3) float32, object space: deformed = rest + offsets.
        """
        if out is None:
            out = np.zeros((self.n_vertices, 3), dtype=np.float32)
        else:
            if out.shape != (self.n_vertices, 3) or out.dtype != np.float32 or not out.flags.c_contiguous:
                raise ValueError(f"out must be a C-contiguous float32 ({self.n_vertices}, 3) array, got {out.dtype} {out.shape}")
            out.fill(0.0)
        self._frame(out.reshape(-1)[self._span], curves, gains, crank, rest=False)
        return out

    def positions(self, co: np.ndarray, curves, gains=None, crank=None) -> np.ndarray:
        """Deformed positions written into ``co`` (N, 3) float32, which must hold the rest pose
        everywhere but at :attr:`touched` (fill it with the rest pose once): only the stretches of
        the vertex order where something can move are written, so a frame costs the rig's size, not
        the mesh's.
        """
        self._frame(co.reshape(-1)[self._span], curves, gains, crank, rest=True)
        return co

    def _frame(self, span, curves, gains, crank, rest: bool) -> None:
        """Write one frame's offsets (or rest + offsets) into ``span``, the flat x, y, z of the
        vertices from the first touched one to the last."""
        c = self.check_curves(curves)
        g = self._checked_gains(gains)
        if not span.size:
            return
        from scipy.linalg.blas import sgemv      # writes into the span: numpy's would make a temporary

        pieces = self._pieces(g)
        t = 0.0
        if self._jaw_series is not None:             # β is in [0, 2α]: the linkage's range (jaw_angle)
            t = min(max(self._beta(c, g * self._scale * c[self._curve_of], crank) / self._jaw_max, 0.0), 1.0)
        x = self._coefficients(c, rest, t)
        for part, which, rows in pieces:
            y = span[part]
            _in_place(sgemv(1.0, rows.T, x[which], beta=0.0, y=y, overwrite_y=1), y)
        if self._lid_rows is not None and any(c[j] for j, _ in self._lid_terms):
            x = np.array([v for j, n in self._lid_terms for v in frame_terms(float(c[j]), n)], np.float32)
            span[self._lid_flat] += sgemv(1.0, self._lid_rows.T, x)


GAP = 2048
"""A run of at least this many numbers (flat x, y, z) that a term can never move is cut out of its
span: one more BLAS call costs a few µs, about what reading a few rows of that many numbers does."""


def _without_gaps(part: slice, which, rows, moving):
    """A term (slice of the span, coefficient indices, rows (k, length)) cut where none of the columns
    its structure can move (``moving``, sorted; whatever the gains) is for :data:`GAP` numbers or
    more: the parts that carry something. The cuts never depend on the gains, so a part left out is
    one that no frame, with any gains, ever moves."""
    if not len(moving):
        return []
    moving = np.asarray(moving)
    breaks = np.flatnonzero(np.diff(moving) > GAP)
    starts = np.concatenate([[moving[0]], moving[breaks + 1]])
    stops = np.concatenate([moving[breaks], [moving[-1]]]) + 1
    return [(slice(part.start + a, part.start + b), which, rows[:, a:b]) for a, b in zip(starts, stops)]


def _in_place(result, target) -> None:
    """BLAS through scipy writes into a contiguous float32 ``target``; should a version ever hand back
    a copy instead, the copy is put in its place."""
    if result is not target and not np.shares_memory(result, target):
        target[...] = result


def frame_offsets(rest, rig: Rig, curves, gains=None, crank=None) -> np.ndarray:
    """One frame's vertex offsets (N, 3) float32; see :meth:`FaceDriver.offsets`.

    Builds the driver every call: for many frames of one mesh, make a :class:`FaceDriver` once.
    """
    return FaceDriver(rest, rig).offsets(curves, gains, crank)
