"""The per-frame function: five curve values → vertex offsets (SPEC §3–6).

    offsets = Σ_m Δl_m · U_m            muscles (U_m: unit field of muscle m, Δl_m = gain · max · curve)
            + jaw rotation by β          β = linkage(θ2), θ2 from the mouth curve (or time);
                                         "OPENING": β that parts the lips by l1 × widest
            + lid rotations              upper and lower lid of each eye, by the eye's curve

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
from .rotation import Rotor, RotorSet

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
        self._layout()
        self._rest = p
        self._rest_touched = p.astype(np.float32).reshape(-1)[self._flat]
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
            k = self._where[vertex]
            if k >= 0 and self._matrix.shape[1]:
                per_muscle += sign * (up @ self._matrix[3 * k:3 * k + 3].toarray())
        lips = Rotor(p[list(jaw.lips)], jaw.pivot, jaw.axis, jaw.weights[list(jaw.lips)])
        betas = np.linspace(0.0, 2.0 * jaw.alpha, 257)
        opening = np.array([(lips.offsets(b) @ up) @ (1.0, -1.0) for b in betas])
        opening = np.maximum.accumulate(opening)
        if not opening[-1] > 0:
            return None                      # the jaw does not part these lips: nothing to match
        return per_muscle, opening, betas

    def _layout(self):
        """One compact buffer over every vertex anything moves: the jaw's vertices first (a slice),
        then the rest; the muscle operator writes straight into it, one flat scatter places it."""
        jaw_idx = self.jaw.index if self.jaw is not None else np.zeros(0, np.int64)
        others = [self.muscles.active] + [r.index for _, u, l in self.lids for r in (u, l)]
        rest_idx = np.setdiff1d(np.unique(np.concatenate(others)), jaw_idx)
        self.touched = np.concatenate([jaw_idx, rest_idx]).astype(np.int64)
        self._flat = (3 * self.touched[:, None] + np.arange(3)).ravel()
        self._matrix = self.muscles.matrix_for(self.touched)
        where = np.full(self.n_vertices, -1, dtype=np.int64)
        where[self.touched] = np.arange(self.touched.size)
        self._where = where                       # vertex → its place in the compact buffer (−1: none)
        # The four lids turn in one pass; their offsets land in the buffer by one scatter (np.add.at
        # only where two lids share a vertex, where a plain += would keep one of the two).
        self._lid_set = RotorSet([r for _, u, l in self.lids for r in (u, l)]) if self.lids else None
        if self._lid_set is not None:
            self._lid_flat = (3 * where[self._lid_set.index][:, None] + np.arange(3)).ravel()
            self._lid_shared = np.unique(self._lid_set.index).size < self._lid_set.index.size
        self._n_jaw = jaw_idx.size

    # --- the pieces ---------------------------------------------------------------------------

    @staticmethod
    def check_curves(curves) -> np.ndarray:
        """Validate five curve values; returns them clamped to [0, 1] as float64 (5,)."""
        c = np.asarray(curves, dtype=np.float64)
        if c.shape != (N_CURVES,):
            raise ValueError(f"curve values must have shape ({N_CURVES},) (mouth, eye_l, eye_r, face, brow), got {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError(f"curve values contain NaN or infinite values: {c.tolist()}")
        return np.clip(c, 0.0, 1.0)

    def contractions(self, curves, gains=None) -> np.ndarray:
        """Δl per muscle (M,), object units: gain × max_contraction × value of the muscle's curve."""
        return self._contractions(self.check_curves(curves), gains)

    def _contractions(self, c, gains):
        g = self.rig.default_gains() if gains is None else np.asarray(gains, dtype=np.float64)
        if g.shape != self._scale.shape:
            raise ValueError(f"gains must have shape ({self._scale.size},), one per muscle, got {g.shape}")
        if not np.all(np.isfinite(g)):
            raise ValueError("gains contain NaN or infinite values")
        return g * self._scale * c[self._curve_of]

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
        if self.touched.size:
            out.reshape(-1)[self._flat] = self.touched_offsets(curves, gains, crank)
        return out

    def touched_offsets(self, curves, gains=None, crank=None) -> np.ndarray:
        """The offsets of :attr:`touched` only: (3·T,) float32, vertex ``touched[k]`` at 3k … 3k+2
        (every other vertex does not move). The per-frame handler writes these over the rest pose.
        """
        c = self.check_curves(curves)
        dl = self._contractions(c, gains).astype(np.float32)
        buf = self._matrix @ dl                                  # (3·T,) muscles, compact
        if self.jaw is not None and self._n_jaw:
            beta = self._beta(c, dl, crank)
            if beta != 0.0:
                self.jaw.local_offsets(beta, out=buf[:3 * self._n_jaw].reshape(-1, 3))
        if self._lid_set is not None:
            angles = [a for lid, _, _ in self.lids for a in (c[lid.curve] * lid.upper_angle, -c[lid.curve] * lid.lower_angle)]
            if any(angles):
                lid_offsets = self._lid_set.local_offsets(angles).reshape(-1)
                if self._lid_shared:
                    np.add.at(buf, self._lid_flat, lid_offsets)
                else:
                    buf[self._lid_flat] += lid_offsets
        return buf

    def positions(self, co: np.ndarray, curves, gains=None, crank=None) -> np.ndarray:
        """Deformed positions written into ``co`` (N, 3) float32, which must hold the rest pose
        everywhere but at :attr:`touched` (fill it with the rest pose once): only the touched
        vertices are written, so a frame costs the muscles' size, not the mesh's.
        """
        if self.touched.size:
            buf = self.touched_offsets(curves, gains, crank)
            buf += self._rest_touched
            co.reshape(-1)[self._flat] = buf
        return co


def frame_offsets(rest, rig: Rig, curves, gains=None, crank=None) -> np.ndarray:
    """One frame's vertex offsets (N, 3) float32; see :meth:`FaceDriver.offsets`.

    Builds the driver every call: for many frames of one mesh, make a :class:`FaceDriver` once.
    """
    return FaceDriver(rest, rig).offsets(curves, gains, crank)
