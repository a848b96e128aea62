"""A face rig as plain data, in the object space of one mesh: muscles, jaw, eyelids.

A :class:`Rig` is what the per-frame function consumes (:mod:`facedrive_addon.core.drive`). It is
mesh-specific (per-vertex weights and exclusions); :mod:`facedrive_addon.core.rigdef` builds one for
any face mesh from a mesh-independent definition and the face's landmarks.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .curves import CURVES, N_CURVES
from .linkage import DEFAULT_OMEGA, JAW_MODES
from .muscles import Muscle, _unit

__all__ = ["RigMuscle", "Jaw", "Eyelid", "Rig"]


def _weights(w, n: int | None, what: str) -> np.ndarray:
    a = np.asarray(w, dtype=np.float32)
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        raise ValueError(f"{what} must have shape ({n if n is not None else 'N'},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} contain NaN or infinite values")
    return a


@dataclass(frozen=True, eq=False)
class RigMuscle:
    """A muscle placed in the rig, with what drives it.

    Attributes
    ----------
    muscle : LinearMuscle, SphincterMuscle or SheetMuscle
    curve : int
        Index of the curve (0 … 4, :data:`facedrive_addon.core.curves.CURVES`) whose value drives it.
    max_contraction : float
        Δl at curve value 1 and gain 1, object units.
    gain : float
        Default per-muscle gain (the animator's multiplier), ≥ 0.
    exclude : (K,) int or None
        Vertex indices this muscle must not move.
    group : str
        What the muscle belongs to, for display: ``"mouth"``, ``"cheek"``, ``"brow"`` …
    """

    muscle: Muscle
    curve: int
    max_contraction: float
    gain: float = 1.0
    exclude: np.ndarray | None = None
    group: str = ""

    def __post_init__(self):
        if not (0 <= int(self.curve) < N_CURVES) or int(self.curve) != self.curve:
            raise ValueError(f"muscle {self.muscle.name!r}: curve must be 0…{N_CURVES - 1} ({', '.join(CURVES)}), got {self.curve!r}")
        if not (math.isfinite(self.max_contraction) and self.max_contraction >= 0):
            raise ValueError(f"muscle {self.muscle.name!r}: max_contraction must be finite and ≥ 0, got {self.max_contraction!r}")
        if not (math.isfinite(self.gain) and self.gain >= 0):
            raise ValueError(f"muscle {self.muscle.name!r}: gain must be finite and ≥ 0, got {self.gain!r}")

    @property
    def name(self) -> str:
        return self.muscle.name


@dataclass(frozen=True, eq=False)
class Jaw:
    """The lower jaw, opened by the crank-rocker linkage.

    Attributes
    ----------
    pivot : (3,) float
        O, a point on the jaw axis (object space).
    axis : (3,) float
        Jaw axis; a positive rotation opens the mouth.
    alpha : float
        Half the largest opening, radians (the widest opening is 2α).
    weights : (N,) float32
        How much each vertex follows the jaw (0 … 1).
    mode : {"AMPLITUDE", "OPENING", "CONTINUOUS", "CURVE"}
        How the crank follows the mouth curve (:mod:`facedrive_addon.core.linkage`).
    omega : float
        Crank speed for ``"CONTINUOUS"`` and ``"CURVE"``, rad/s.
    lips : (int, int), optional
        Vertices of the upper and the lower lip's middle (P1, P2): where ``"OPENING"`` measures the
        mouth's opening, as the mouth curve does in the video.
    up : (3,) float, optional
        The face's up direction (object space), along which that opening is measured.
    """

    pivot: np.ndarray
    axis: np.ndarray
    alpha: float
    weights: np.ndarray
    mode: str = "AMPLITUDE"
    omega: float = DEFAULT_OMEGA
    lips: tuple | None = None
    up: np.ndarray | None = None

    def __post_init__(self):
        if self.mode not in JAW_MODES:
            raise ValueError(f"jaw mode must be one of {JAW_MODES}, got {self.mode!r}")
        if not (math.isfinite(self.alpha) and 0 < self.alpha < math.pi / 2):
            raise ValueError(f"jaw half-opening α must lie in (0, π/2) radians, got {self.alpha!r}")
        if not (math.isfinite(self.omega) and self.omega > 0):
            raise ValueError(f"jaw crank speed ω must be > 0 rad/s, got {self.omega!r}")
        object.__setattr__(self, "weights", _weights(self.weights, None, "jaw weights"))
        if (self.lips is None) != (self.up is None):
            raise ValueError("jaw lips and up go together: give both or neither")
        if self.lips is not None:
            lips = tuple(int(i) for i in self.lips)
            n = self.weights.shape[0]
            if len(lips) != 2 or not all(0 <= i < n for i in lips) or lips[0] == lips[1]:
                raise ValueError(f"jaw lips must be two different vertex indices in 0…{n - 1}, got {self.lips!r}")
            up = np.asarray(self.up, dtype=np.float64)
            if up.shape != (3,) or not np.all(np.isfinite(up)) or np.linalg.norm(up) < 1e-12:
                raise ValueError(f"jaw up must be a finite non-zero 3-vector, got {self.up!r}")
            object.__setattr__(self, "lips", lips)
            object.__setattr__(self, "up", up / np.linalg.norm(up))


@dataclass(frozen=True, eq=False)
class Eyelid:
    """The lids of one eye (SPEC §5): both rotate about a horizontal axis through the eyeball centre.

    Attributes
    ----------
    side : {"L", "R"}
        The subject's side.
    curve : int
        The curve that closes it (1 for l2, the left eye; 2 for l3, the right eye).
    centre : (3,) float
        Eyeball centre.
    axis : (3,) float
        Horizontal axis; a positive rotation moves the upper lid down (closes it).
    upper_angle, lower_angle : float
        Rotation of the upper lid, and (opposite sense) of the lower lid, at curve value 1, radians.
    upper_weights, lower_weights : (N,) float32
        Per-vertex weights, 1 at the lid margin falling off toward the brow / cheek.
    slide_axis : (3,) float, optional
        The eye's vertical axis through the same centre, oriented so that a positive turn moves the
        front of the eye toward the nose: the lids' medial slide (rig version 4 on).
    slide_angle : float
        The slide's turn at curve value 1, radians (0: no slide).
    slide_weights : (N,) float32, optional
        Per-vertex weights of the slide (both lids' bands); required when ``slide_angle`` is not 0.
    """

    side: str
    curve: int
    centre: np.ndarray
    axis: np.ndarray
    upper_angle: float
    lower_angle: float
    upper_weights: np.ndarray
    lower_weights: np.ndarray
    slide_axis: np.ndarray | None = None
    slide_angle: float = 0.0
    slide_weights: np.ndarray | None = None

    def __post_init__(self):
        if self.side not in ("L", "R"):
            raise ValueError(f"eyelid side must be 'L' or 'R', got {self.side!r}")
        if not (0 <= int(self.curve) < N_CURVES):
            raise ValueError(f"eyelid curve must be 0…{N_CURVES - 1}, got {self.curve!r}")
        for name in ("upper_angle", "lower_angle", "slide_angle"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 <= v < math.pi):
                raise ValueError(f"eyelid {name} must lie in [0, π) radians, got {v!r}")
        object.__setattr__(self, "upper_weights", _weights(self.upper_weights, None, "upper lid weights"))
        object.__setattr__(self, "lower_weights", _weights(self.lower_weights, None, "lower lid weights"))
        if self.slide_angle:
            if self.slide_axis is None or self.slide_weights is None:
                raise ValueError("an eyelid that slides needs its slide axis and slide weights")
            object.__setattr__(self, "slide_axis", _unit(self.slide_axis, "eyelid slide axis"))
            object.__setattr__(self, "slide_weights", _weights(self.slide_weights, self.upper_weights.shape[0],
                                                               "lid slide weights"))


@dataclass(frozen=True, eq=False)
class Rig:
    """Everything that deforms one face mesh.

    Attributes
    ----------
    muscles : tuple of RigMuscle
    jaw : Jaw or None
    eyelids : tuple of Eyelid
    """

    muscles: tuple[RigMuscle, ...] = ()
    jaw: Jaw | None = None
    eyelids: tuple[Eyelid, ...] = field(default_factory=tuple)

    def __post_init__(self):
        names = [m.name for m in self.muscles]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"muscle names must be unique; repeated: {', '.join(dup)}")

    @cached_property
    def muscle_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.muscles)

    def default_gains(self) -> np.ndarray:
        """(M,) float64, each muscle's default gain."""
        return np.array([m.gain for m in self.muscles], dtype=np.float64)

    def check_vertices(self, n: int) -> None:
        """Raise ValueError if any per-vertex array does not match a mesh of ``n`` vertices."""
        if self.jaw is not None and self.jaw.weights.shape[0] != n:
            raise ValueError(f"jaw weights are for {self.jaw.weights.shape[0]} vertices, the mesh has {n}")
        for lid in self.eyelids:
            for name in ("upper_weights", "lower_weights"):
                if getattr(lid, name).shape[0] != n:
                    raise ValueError(f"{lid.side} eyelid {name} are for {getattr(lid, name).shape[0]} vertices, the mesh has {n}")
        for m in self.muscles:
            if m.exclude is not None and np.size(m.exclude) and (np.max(m.exclude) >= n or np.min(m.exclude) < 0):
                raise ValueError(f"muscle {m.name!r} excludes vertex indices outside 0…{n - 1}")
