"""From tracked feature points to the five curves (SPEC §2).

The chain: image pixels ``(F, 15, 2)`` → local frame (nose-tip origin, Y up, optional similarity
stabilisation) → displacements from the neutral frame and the three openings → normalised raw samples
``(F, 5)`` → fitted curves ``(F, 5)`` in [0, 1].

The five curves, in column order (and the custom properties that carry them in Blender, SPEC §7):

====  ==========  ===========  =================================================
col   curve       property     made of
====  ==========  ===========  =================================================
0     l1 mouth    fd_mouth     B'_1: change of the P1–P2 distance, normalised
1     l2 eye L    fd_eye_l     B'_2: change of the P5–P7 distance, normalised
2     l3 eye R    fd_eye_r     B'_3: change of the P6–P8 distance, normalised
3     l4 face     fd_face      F = (d'_3 + α d'_4 + β d'_9 + γ d'_10) / 4
4     l5 brow     fd_brow      weighted mean of d'_11, d'_12, d'_13, d'_14
====  ==========  ===========  =================================================

Lost points (NaN samples) are bridged by linear interpolation in time before anything else and
reported in :class:`GapReport`; they never reach the curves as NaN.

Beside the five, :func:`compute_curves` measures the extra channels of :mod:`.channels` (each side's
smile and stretch, the pucker, the jaw's and the lips' sideways motion, the inner and each outer brow)
from the same front view, as the weights of the ARKit shapes they stand for; the five stay as they are.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import points as P
from .fitting import CurveFit, FitSettings, fit_curves
from .pose import FACE_DEPTH, face_depth, fit_pinhole, fit_pose, rotations  # noqa: F401  (FACE_DEPTH: the curves' model of the face too)

__all__ = [
    "CURVES", "CURVE_PROPS", "N_CURVES", "SCALES", "FULL_RANGE", "CurveParams", "GapReport", "CurveResult",
    "to_local", "bridge_gaps", "normalise", "frontal", "FrontPose", "front_pose", "frontal_pinhole", "pinhole_view",
    "depths_from_turns", "TURN_DEPTH_PRIOR", "eye_frame", "openings", "FACE_DEPTH", "JAW_CORNERS", "SMILE_CORNERS", "SCAN_EYE_OPEN", "EYE_OPEN_MIN", "displacements", "raw_curves", "still_curves", "extra_curves",
    "compute_curves",
]

CURVES = ("mouth", "eye_l", "eye_r", "face", "brow")
"""Curve names in column order (l1 … l5)."""
CURVE_PROPS = tuple(f"fd_{c}" for c in CURVES)
"""The custom-property names of the curves on the face object (SPEC §7)."""
N_CURVES = len(CURVES)

SCALES = ("CALIBRATED", "CLIP_MAX")
"""How the measurements become curves in [0, 1]: ``CALIBRATED``, each measured with the head's turn,
nod, tilt, scale and position taken out (:func:`frontal`, then :func:`eye_frame`), in eye distances from
the neutral frame, over its value in a real face's full expression (:data:`FULL_RANGE`), so that 1 is
the full expression and a part of the face that hardly moves gives a curve near 0; ``CLIP_MAX``, the
paper's B / max B over the clip (SPEC §2), which takes every curve of every clip to 1."""

FULL_RANGE = {"mouth": (0.393,), "eye_l": (0.876,), "eye_r": (0.876,), "face": (0.14, 0.14, 0.0, 0.0),
              "brow": (0.107, 0.107, 0.071, 0.071)}
"""Each curve's measurement in a real face's full expression, in the eye-corner frame
(:func:`eye_frame`): how far the lower lip comes down in ``jawOpen`` (the mouth curve is the jaw's), the
share of each lid opening that ``eyeBlink_L/R`` closes (a share of the neutral frame's own opening: a
blink shuts a small eye as it shuts a large one), the displacements of
the face curve's points (P3, P4, P9, P10) in both ``mouthSmile``s, and how far the brow curve's (P11 … P14)
rise in the four brow raisers, on the image plane of a camera in front of the face. From ICT-FaceKit's light-stage scans (MIT): ``scripts/derive_full_range.py``
computes it; tests/core/test_full_range.py checks this table against it."""

JAW_CORNERS = ((-0.032, -0.147), (0.032, -0.147))
"""How the jaw alone moves the mouth corners P3 and P4 (x, y in the eye-corner frame) per unit of the
mouth curve: ``jawOpen``'s, from the same scans (``scripts/derive_full_range.py``). An open jaw pulls the
corners down as far as a full smile lifts them; the calibrated face curve measures the corners' motion
that the jaw does not explain."""

SMILE_CORNERS = ((0.079, 0.115), (-0.079, 0.115))
"""How a full smile (both ``mouthSmile``s) moves the mouth corners P3 and P4 (x, y in the eye-corner frame),
from the same scans (``scripts/derive_full_range.py``): the calibrated face curve measures the corners'
motion along this way (a pucker or a stretch moves them otherwise)."""

SCAN_EYE_OPEN = 0.093
"""The open lids' distance (P5–P7, P6–P8) of the scans' neutral face, in eye distances
(``scripts/derive_full_range.py``): with :data:`FULL_RANGE`'s share, a full blink's change in eye
distances (the unit the neutral frame's pick measures the eyes in)."""

EYE_OPEN_MIN = 0.04
"""The least neutral lid opening (eye distances) the eye curves are measured against, under half the
scans' (:data:`SCAN_EYE_OPEN`): a neutral frame with the eyes nearly shut would turn any lid motion into
full blinks."""


@dataclass(frozen=True)
class CurveParams:
    """Parameters of the curves (SPEC §2).

    Attributes
    ----------
    alpha, beta, gamma : float
        Weights of d'_4 (right mouth corner), d'_9 and d'_10 (eye outer corners) in the face curve
        F_j = (d'_3 + α d'_4 + β d'_9 + γ d'_10) / 4. The paper used α = 1, β = γ.
    brow_weights : (4,) float
        Weights of d'_11, d'_12, d'_13, d'_14 in the brow curve, a weighted mean (divided by the sum
        of the weights). Must be non-negative with a positive sum.
    neutral : int or None
        Index (0-based, into the analysed frames) of the neutral frame; the paper uses the first. None:
        picked from the clip, where the face is most at rest (:func:`.neutral.pick_neutral`).
    stabilise : bool
        Remove in-plane rotation and scale per frame, using the eye outer corners (SPEC §1, our
        addition): head tilts and moves toward the camera then do not read as expression. The
        ``"CALIBRATED"`` scale always takes the head's whole pose out, so this applies to
        ``"CLIP_MAX"`` only.
    dead_zone, gain : (5,) float
        Per curve (our addition, for the animator): a raw sample below its dead zone is 0, and above it
        the rest of the range is stretched back to 1 and multiplied by the gain, before the fit:
        ``max(raw − dead_zone, 0) / (1 − dead_zone) × gain``. The defaults (0, 1) leave the curves as
        they are.
    scale : str
        One of :data:`SCALES`: ``"CLIP_MAX"`` (the paper's, the core's default) or ``"CALIBRATED"``
        (the Blender side's default for new fits).
    focal_px, centre : float, (x, y), optional
        The camera's focal length and optical centre (x right, y down), in the points' pixels: the
        ``"CALIBRATED"`` scale then takes the head's pose out as a pinhole camera sees it
        (:func:`frontal_pinhole`; a head near the lens turning ±25° reads as up to 0.05 eye distances
        of expression in a scaled orthographic view). Without them the view is scaled orthographic.
        The centre defaults to the neutral frame's nose tip.
    noise_floor : float
        In units of the neutral frame's eye-corner distance E: a curve none of whose parts (its
        opening's change; for l4 and l5 each of its points' displacement) moves beyond this over the
        clip is no motion, and is 0 instead of being stretched to 1 (our addition: the paper's
        B / max B turns a still face's tracking noise into a full expression). Where any part moves
        more, the curve is the paper's. 0 is the paper's normalisation.
    """

    alpha: float = 1.0
    beta: float = 1.0
    gamma: float = 1.0
    brow_weights: tuple[float, float, float, float] = (0.25, 0.25, 0.25, 0.25)
    neutral: int | None = 0
    stabilise: bool = False
    noise_floor: float = 0.02
    scale: str = "CLIP_MAX"
    dead_zone: tuple[float, float, float, float, float] = (0.0,) * 5
    gain: tuple[float, float, float, float, float] = (1.0,) * 5
    focal_px: float | None = None
    centre: tuple[float, float] | None = None

    def __post_init__(self):
        for name in ("alpha", "beta", "gamma"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"face-curve weight {name} must be finite, got {v!r}")
        w = np.asarray(self.brow_weights, dtype=float)
        if w.shape != (4,) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(f"brow_weights must be 4 finite non-negative numbers with a positive sum, got {self.brow_weights!r}")
        if self.neutral is not None and (int(self.neutral) != self.neutral or self.neutral < 0):
            raise ValueError(f"neutral frame index must be a non-negative integer, got {self.neutral!r}")
        dz, g = np.asarray(self.dead_zone, dtype=float), np.asarray(self.gain, dtype=float)
        if dz.shape != (N_CURVES,) or not np.all((dz >= 0) & (dz < 1)):
            raise ValueError(f"dead_zone must be {N_CURVES} numbers in [0, 1), one per curve, got {self.dead_zone!r}")
        if g.shape != (N_CURVES,) or not np.all(np.isfinite(g) & (g >= 0)):
            raise ValueError(f"gain must be {N_CURVES} finite non-negative numbers, one per curve, got {self.gain!r}")
        if self.scale not in SCALES:
            raise ValueError(f"scale must be one of {', '.join(SCALES)}, got {self.scale!r}")
        if self.focal_px is not None and not (np.isfinite(self.focal_px) and self.focal_px > 0):
            raise ValueError(f"focal_px must be a positive number of pixels, got {self.focal_px!r}")
        if self.centre is not None and not (np.shape(self.centre) == (2,) and np.all(np.isfinite(self.centre))):
            raise ValueError(f"centre must be two finite numbers (x, y) in pixels, got {self.centre!r}")
        if not (np.isfinite(self.noise_floor) and 0 <= self.noise_floor < 1):
            raise ValueError(f"noise_floor must be a number in [0, 1) eye distances, got {self.noise_floor!r}")


@dataclass
class GapReport:
    """Which samples were missing and bridged.

    Attributes
    ----------
    bridged : (F, 15) bool
        True where a point's position was interpolated (it was NaN or flagged invalid).
    """

    bridged: np.ndarray

    @property
    def any(self) -> bool:
        return bool(self.bridged.any())

    def per_point(self) -> dict[str, tuple[int, int]]:
        """``{point id: (bridged frames, longest gap)}`` for every point with a gap."""
        out = {}
        for p in P.POINTS:
            col = self.bridged[:, p.index]
            if col.any():
                out[p.id] = (int(col.sum()), _longest_run(col))
        return out

    def summary(self) -> str:
        """One line for the user, e.g. ``"bridged: P5 12 frames (longest gap 7), N 1 frame"``."""
        items = self.per_point()
        if not items:
            return "no gaps"
        return "bridged: " + ", ".join(
            f"{pid} {n} frame{'s' if n != 1 else ''} (longest gap {g})" for pid, (n, g) in items.items())


@dataclass
class CurveResult:
    """The five curves of a clip.

    Attributes
    ----------
    frames : (F,) float64
        Frame numbers.
    raw : (F, 5) float64
        Normalised raw samples (B'_1, B'_2, B'_3, F, brow mean), in [0, 1] up to the face-curve
        weights (weights above 1 can give F > 1).
    fitted : (F, 5) float64
        Fitted curves l1 … l5 at ``frames``, clamped to [0, 1].
    fit : CurveFit
        The fit itself (mode, reason, coefficient table; evaluable at any frame).
    gaps : GapReport
    warnings : list of str
    neutral : int
        The neutral frame the curves were measured from (index into ``frames``): the parameters', or the
        one picked (:func:`.neutral.pick_neutral`) where they leave it to the clip.
    neutral_note : str
        Where the neutral frame came from, in words.
    extra_raw, extra_fitted : (F, 12) float64
        The extra channels (:mod:`.channels`): raw weights (:func:`extra_curves`) and fitted with the same
        settings as the five, clamped to [0, 1].
    """

    frames: np.ndarray
    raw: np.ndarray
    fitted: np.ndarray
    fit: CurveFit
    gaps: GapReport
    warnings: list[str] = field(default_factory=list)
    neutral: int = 0
    neutral_note: str = ""
    extra_raw: np.ndarray | None = None
    extra_fitted: np.ndarray | None = None


def _longest_run(mask: np.ndarray) -> int:
    if not mask.any():
        return 0
    padded = np.concatenate([[0], mask.astype(np.int8), [0]])
    edges = np.flatnonzero(np.diff(padded))
    return int((edges[1::2] - edges[::2]).max())


def _check_points(points_px) -> np.ndarray:
    a = np.asarray(points_px, dtype=np.float64)
    if a.ndim != 3 or a.shape[1:] != (P.N_POINTS, 2):
        raise ValueError(f"points must have shape (F, {P.N_POINTS}, 2) (frames, points, xy), got {a.shape}")
    if np.isinf(a).any():
        raise ValueError("points contain infinite coordinates")
    return a


def bridge_gaps(points_px, valid=None) -> tuple[np.ndarray, GapReport]:
    """Fill missing samples by linear interpolation in time.

    Parameters
    ----------
    points_px : (F, 15, 2) float
        Point positions; NaN where a point was lost.
    valid : (F, 15) bool, optional
        False marks samples not to trust even if they are finite (a tracker's "lost" flag). The eye
        corners of a frame where they sit on one spot are not trusted either.

    Returns
    -------
    bridged_points : (F, 15, 2) float64
        No NaN. Gaps at the start or end hold the nearest trusted sample.
    report : GapReport

    Raises
    ------
    ValueError
        A point with no trusted sample in any frame (named), or wrong shapes.
    """
    a = _check_points(points_px).copy()
    missing = np.isnan(a).any(axis=2)
    if valid is not None:
        v = np.asarray(valid, dtype=bool)
        if v.shape != missing.shape:
            raise ValueError(f"valid must have shape {missing.shape}, got {v.shape}")
        missing |= ~v
    # Eye corners on one spot (a marker dragged onto the other, a slip) give no eye-corner frame there:
    # neither is trusted in that frame.
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    both = ~(missing[:, i9] | missing[:, i10])
    if both.any():
        e = np.linalg.norm(a[:, i9] - a[:, i10], axis=1)
        on_one_spot = both & (e <= 1e-6 * np.median(e[both]))
        missing[on_one_spot, i9] = missing[on_one_spot, i10] = True
    t = np.arange(a.shape[0], dtype=np.float64)
    never = [P.POINTS[i] for i in range(P.N_POINTS) if missing[:, i].all()]
    if never:
        names = ", ".join(f"{p.id} ({p.name})" for p in never)
        raise ValueError(f"no trusted position in any frame for {names}: place or correct these points")
    for i in np.flatnonzero(missing.any(axis=0)):
        good = ~missing[:, i]
        for c in range(2):
            a[missing[:, i], i, c] = np.interp(t[missing[:, i]], t[good], a[good, i, c])
    return a, GapReport(bridged=missing)


def to_local(points_px, stabilise: bool = False, neutral: int = 0) -> np.ndarray:
    """Image pixels → the paper's local frame: origin at the nose tip, X right, Y up.

    Parameters
    ----------
    points_px : (F, 15, 2) float, finite
    stabilise : bool
        Also remove each frame's in-plane rotation and scale relative to the neutral frame, measured
        on the eye outer corners P9–P10 (a similarity about the nose tip).
    neutral : int
        Neutral frame index (the reference of the stabilisation).

    Returns
    -------
    (F, 15, 2) float64, pixels.
    """
    a = _check_points(points_px)
    if np.isnan(a).any():
        raise ValueError("points contain NaN: bridge gaps first (bridge_gaps)")
    local = a - a[:, P.NOSE:P.NOSE + 1, :]
    local[..., 1] *= -1.0
    if stabilise:
        i9, i10 = P.index_of("P9"), P.index_of("P10")
        e = local[:, i10] - local[:, i9]                       # (F, 2)
        ref = e[neutral]
        norm = np.hypot(e[:, 0], e[:, 1])
        if np.any(norm == 0) or np.hypot(*ref) == 0:
            raise ValueError("cannot stabilise: the eye outer corners P9 and P10 coincide in some frame")
        ang = np.arctan2(ref[1], ref[0]) - np.arctan2(e[:, 1], e[:, 0])
        scale = np.hypot(*ref) / norm
        c, s = np.cos(ang) * scale, np.sin(ang) * scale
        x, y = local[..., 0].copy(), local[..., 1].copy()
        local[..., 0] = c[:, None] * x - s[:, None] * y
        local[..., 1] = s[:, None] * x + c[:, None] * y
    return local


def normalise(series) -> np.ndarray:
    """Divide each column by its maximum over the frames (the paper's B' = B / max B).

    A column whose maximum is 0 (no motion at all) normalises to zeros, not NaN (a still face's noise
    is the noise floor's, applied per curve in :func:`raw_curves`).

    Parameters
    ----------
    series : (F,) or (F, K) float, non-negative

    Returns
    -------
    Same shape, float64.
    """
    s = np.asarray(series, dtype=np.float64)
    m = s.max(axis=0)
    safe = np.where(m > 0, m, 1.0)
    return np.where(m > 0, s / safe, 0.0)


def eye_frame(local) -> np.ndarray:
    """Each frame's points in its eye-corner frame: origin midway between the outer eye corners P9 and
    P10, x from P10 to P9, y at right angles (up where ``local`` has y up), unit their distance; (F, 15, 2).
    The calibrated scale measures in it (see :data:`SCALES`)."""
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    ax = local[:, i9] - local[:, i10]
    e = np.hypot(ax[:, 0], ax[:, 1])
    if np.any(e == 0):
        raise ValueError("the eye outer corners P9 and P10 coincide in some frame: no eye-corner frame")
    u = ax / e[:, None]
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    rel = local - 0.5 * (local[:, i9] + local[:, i10])[:, None, :]
    return np.stack([np.einsum("fpk,fk->fp", rel, u), np.einsum("fpk,fk->fp", rel, v)], axis=-1) / e[:, None, None]


@dataclass(frozen=True)
class FrontPose:
    """The head's scaled-orthographic pose in every frame (:func:`front_pose`), for :meth:`view`.

    ``y``: the points in the neutral frame's eye distances (nose tip of each frame at 0, y up); ``X``: the
    neutral head in 3D; ``R`` (F, 3, 3), ``log_scale`` (F,), ``shift`` (F, 2): the pose; ``ok`` (F,): where
    a pose explains the rigid points (:func:`.pose.fit_pose`)."""

    y: np.ndarray
    X: np.ndarray
    R: np.ndarray
    log_scale: np.ndarray
    shift: np.ndarray
    ok: np.ndarray

    def view(self, depth=None) -> np.ndarray:
        """The points seen from the front (:func:`frontal`), the points away from the nose tip and the
        eye corners at ``depth`` (default the pose's own); the pose rests on those three alone."""
        X = self.X if depth is None else np.c_[self.X[:, :2], depth]
        seen = (self.y - self.shift[:, None, :]) / np.exp(self.log_scale)[:, None, None] \
            - (X @ self.R.transpose(0, 2, 1))[:, :, :2]
        motion = np.linalg.solve(self.R[:, None, :2, :2], seen[..., None])[..., 0]
        return X[:, :2] + motion


def front_pose(local, neutral: int = 0, depth=None) -> FrontPose:
    """The head's pose (turn, nod, tilt, scale, position) fitted per frame (:func:`.pose.fit_pose`) to
    ``local`` points (:func:`to_local`), the neutral frame taken as seen from the front. ``depth``: the
    points' depths (eye distances toward the camera, nose tip 0; default as the neutral frame's shape
    tells them)."""
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    e0 = float(np.linalg.norm(local[neutral, i9] - local[neutral, i10]))
    if not e0 > 0:
        raise ValueError("the eye outer corners P9 and P10 coincide in the neutral frame")
    y = local / e0
    X, rotvec, log_s, shift, ok = fit_pose(y, neutral, depth)
    return FrontPose(y=y, X=X, R=rotations(rotvec), log_scale=log_s, shift=shift, ok=ok)


def frontal(local, neutral: int = 0, depth=None) -> np.ndarray:
    """The points of every frame as a camera straight in front of the head would see them: (F, 15, 2), in
    the neutral frame's eye distances, the nose tip at 0, y up.

    The head's pose is fitted per frame (:func:`front_pose`); each point's motion beyond that pose, taken
    as lying in the face's plane, is turned back to the front. ``depth`` as for :func:`front_pose`.
    """
    return front_pose(local, neutral, depth).view()


def frontal_pinhole(points_px, neutral: int, focal_px: float, centre, depth=None) -> np.ndarray:
    """:func:`frontal` for a camera whose focal length is known (:func:`pinhole_view`)."""
    return pinhole_view(points_px, neutral, focal_px, centre, depth)()


def pinhole_view(points_px, neutral: int, focal_px: float, centre, depth=None):
    """The head's pose as a pinhole camera sees it (:func:`.pose.fit_pinhole`, fitted once), as a function
    of the points' depths (default ``depth``) giving them seen from the front: for a face near the lens,
    whose parts nearer the camera move farther across as it turns than a scaled orthographic view has
    them (a webcam's, a phone's). Each point's motion beyond the pose is where the ray through it meets
    the face's plane, turned back with the head, and seen from the neutral frame's distance. Same units
    as :func:`frontal`; the pose rests on the nose tip and the eye corners alone.

    Parameters
    ----------
    points_px : (F, 15, 2) float, finite; image pixels, x right, y down
    neutral : int
    focal_px : float
        The focal length in the same pixels.
    centre : (x, y)
        The optical centre in the same pixels (y down).
    depth : (15,) float, optional
        As for :func:`frontal`.
    """
    a = np.asarray(points_px, dtype=np.float64)
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    e0 = float(np.linalg.norm(a[neutral, i9] - a[neutral, i10]))
    if not e0 > 0:
        raise ValueError("the eye outer corners P9 and P10 coincide in the neutral frame")
    y = (a - np.asarray(centre, dtype=np.float64)) * (1.0, -1.0) / e0     # y up, about the optical centre
    F = focal_px / e0
    fitted = face_depth(y[neutral] - y[neutral, P.NOSE]) if depth is None else np.asarray(depth, dtype=np.float64)
    rotvec, T, _ = fit_pinhole(y, neutral, F, fitted)
    R = rotations(rotvec)
    normal = R[:, :, 2]                                                  # the face's plane, turned
    ray = np.concatenate([y, np.full(y.shape[:2] + (1,), -F)], axis=-1)

    def view(depth=None):
        d = fitted if depth is None else np.asarray(depth, dtype=np.float64)
        dist = F + 0.5 * (d[i9] + d[i10]) - d                           # each neutral point's distance
        X = np.c_[y[neutral] * (dist / F)[:, None], -dist]               # the neutral head (camera frame)
        posed = (X - X[P.NOSE]) @ R.transpose(0, 2, 1) + X[P.NOSE] + T[:, None, :]
        along = np.einsum("fk,fpk->fp", normal, posed) / np.einsum("fk,fpk->fp", normal, ray)
        moved = np.einsum("fkj,fpk->fpj", R, along[..., None] * ray - posed)   # Rᵀ (seen − posed)
        return y[neutral] - y[neutral, P.NOSE] + moved[..., :2] * (F / dist)[None, :, None]
    return view


TURN_DEPTH_PRIOR = 1.0
"""How firmly the depths the neutral frame's shape tells (:func:`.pose.face_depth`) hold against what the
clip's turns tell (:func:`depths_from_turns`): the squared ratio of the points' motion that is not the
turn's (talking, tracking) to the shape's error in the depths, both in eye distances. Chosen on the
rendered turn film of a face sampled from ICT's identities (seed 3, bench/bench_turn.py: from its true
points every curve stays below 0.1 at 0.1–1.0; the firmest of those)."""

_DEPTH_GROUPS = [[P.index_of(a), P.index_of(b)] for a, b in (("P3", "P4"), ("P5", "P6"), ("P7", "P8"),
                                                          ("P11", "P12"), ("P13", "P14"))] + \
    [[P.index_of("P1")], [P.index_of("P2")]]
"""The points whose depths the turns tell, each pair as one (a face is as deep on both sides)."""


def depths_from_turns(view, depth) -> np.ndarray:
    """The points' depths (15,) as the clip's own turns tell them, from ``depth`` (the shape's).

    ``view(depth)`` gives every frame's points seen from the front given those depths (:func:`frontal`
    or :func:`frontal_pinhole`), the neutral frame first among equals. A point whose depth is off moves
    across the front view as the head turns, by the depth's error times the turn's sine, where an
    expression moves it as much whatever the turn: each pair of points (the mouth corners, the lids,
    the brows; the lip middles alone) gets the depth that takes out the part of its motion across the
    face that goes with the turn, held toward the shape's by :data:`TURN_DEPTH_PRIOR`. Only the motion
    across counts, and a pair's together: a smile or a raised brow moves a pair apart or up, a wrong
    depth moves it sideways as one. A clip that barely turns keeps the shape's depths."""
    depth = np.asarray(depth, dtype=np.float64)
    step = 1e-3
    rigid = list(P.index_of(k) for k in ("N", "P9", "P10"))
    base = view(depth)
    nudged = depth + step
    nudged[rigid] = depth[rigid]
    slope = (view(nudged) - base) / step                              # (F, 15, 2) per unit of depth
    out = depth.copy()
    for g in _DEPTH_GROUPS:
        r = base[:, g, 0].mean(axis=1)
        r = r - np.median(r)                                          # the pair's place at rest
        k = slope[:, g, 0].mean(axis=1)
        out[g] = depth[g] - float(k @ r) / (float(k @ k) + TURN_DEPTH_PRIOR)
    return out


def openings(local) -> np.ndarray:
    """The openings A_1 (mouth, P1–P2), A_2 (left eye, P5–P7), A_3 (right eye, P6–P8); (F, 3)."""
    pairs = (P.MOUTH_PAIR, P.EYE_L_PAIR, P.EYE_R_PAIR)
    return np.stack([np.linalg.norm(local[:, a] - local[:, b], axis=-1) for a, b in pairs], axis=1)


def displacements(local, neutral: int = 0) -> np.ndarray:
    """|d_ij| = |p_ij − p_i,neutral|, the displacement magnitudes; (F, 15)."""
    return np.linalg.norm(local - local[neutral:neutral + 1], axis=-1)


def raw_curves(points_px, params: CurveParams = CurveParams()) -> np.ndarray:
    """The five normalised raw samples per frame.

    Parameters
    ----------
    points_px : (F, 15, 2) float, finite (bridge gaps first)
    params : CurveParams

    Returns
    -------
    (F, 5) float64: B'_1, B'_2, B'_3, F, brow mean.
    """
    return _raw_curves(points_px, params)[0]


def still_curves(points_px, params: CurveParams = CurveParams()) -> list[str]:
    """The curves (names of :data:`CURVES`) with no motion above ``params.noise_floor``: all 0."""
    return _raw_curves(points_px, params)[1]


def _front(a, local, params) -> np.ndarray:
    """The points seen from the front in each frame's eye-corner frame (F, 15, 2): the head's pose fitted
    once (to the nose tip and the eye corners), the other points' depths from the clip's turns."""
    shape = face_depth(local[params.neutral] - local[params.neutral, P.NOSE])
    if params.focal_px is None:
        view = front_pose(local, params.neutral, shape).view
    else:
        centre = a[params.neutral, P.NOSE] if params.centre is None else params.centre
        view = pinhole_view(a, params.neutral, params.focal_px, centre, shape)
    return eye_frame(view(depths_from_turns(view, shape)))


def extra_curves(points_px, params: CurveParams = CurveParams()) -> np.ndarray:
    """The extra channels' raw samples (F, 12) in :data:`.channels.EXTRA_CHANNELS`' order: the weights of
    the ARKit shapes they stand for (:func:`.channels.extra_channels`), always on the calibrated scale (a
    weight over its clip's maximum would make every clip's jaw sideways a full one), 0 where the motion
    a channel explains stays below ``params.noise_floor``. ``points_px`` as :func:`raw_curves`'."""
    return _raw_curves(points_px, params, extras=True)[2]


def _raw_curves(points_px, params, extras: bool = False):
    a = _check_points(points_px)
    if params.neutral is None:
        from .neutral import pick_neutral

        params = replace(params, neutral=pick_neutral(a).index)
    if not (0 <= params.neutral < a.shape[0]):
        raise ValueError(f"neutral frame index {params.neutral} is outside the {a.shape[0]} analysed frames")
    local = to_local(a, params.stabilise, params.neutral)
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    eye = float(np.linalg.norm(local[params.neutral, i9] - local[params.neutral, i10]))
    floor = params.noise_floor * eye
    A = openings(local)
    B_abs = np.abs(A - A[params.neutral])
    d_abs = displacements(local, params.neutral)
    i3, i4, i9, i10 = P.FACE_POINTS
    face_w = np.array([1.0, params.alpha, params.beta, params.gamma])
    w = np.asarray(params.brow_weights, dtype=np.float64)
    if params.scale == "CLIP_MAX":
        B = normalise(B_abs)
        d = normalise(d_abs)                                      # d'_ij, per point (the paper's)
        face = d[:, list(P.FACE_POINTS)] @ face_w / 4.0
        brow = d[:, list(P.BROW_POINTS)] @ w / w.sum()
    else:
        # Seen from the front (the head's turn and nod taken out), in the eye-corner frame of each frame
        # (origin between the outer eye corners, x along them, unit their distance): a head that turns,
        # leans toward the camera, tilts or moves then changes no measurement, as it would in pixels
        # from the nose tip. Over the full expression's value: the
        # openings one by one, the face and brow curves as their weighted sums of displacements over
        # the same sums in the scans (a point that hardly moves in a smile does not turn its noise
        # into a smile).
        # The pose is fitted once (to the nose tip and the eye corners); the other points' depths come
        # from the clip's turns.
        q = _front(a, local, params)
        # The mouth is the jaw: how far the lower lip has come down, not how far the lips part (a smile
        # that bares the teeth parts them with the jaw closed).
        i2 = P.index_of("P2")
        jaw = np.maximum(q[params.neutral, i2, 1] - q[:, i2, 1], 0.0) / FULL_RANGE["mouth"][0]
        # Each curve measures its own expression's motion, in its direction: the lids closing (eyes
        # opened wider than at rest are no blink), the mouth corners going the way a smile takes them,
        # the brows rising (a frown is no raise).
        A_e = openings(q)[:, 1:]
        full = np.maximum(A_e[params.neutral], EYE_OPEN_MIN) * np.array([FULL_RANGE["eye_l"][0], FULL_RANGE["eye_r"][0]])
        # A shut eye shuts no further: a full blink is the most (on the scans' face it leaves the lid
        # middles the lids' own thickness apart, which the blink of a face with smaller eyes may cross).
        lids = np.minimum(np.maximum(A_e[params.neutral] - A_e, 0.0) / full, 1.0)
        B = np.column_stack([jaw, lids])
        d_e = displacements(q, params.neutral)
        # The face curve is the smile: the mouth corners' motion less the share the jaw's opening
        # explains (an open jaw drags the corners down by as much as a full smile lifts them), along
        # the way a smile moves them (a pucker draws them in, a stretch out and down: no smile).
        corners = [P.index_of("P3"), P.index_of("P4")]
        moved = q[:, corners] - q[params.neutral, corners] - jaw[:, None, None] * np.asarray(JAW_CORNERS)
        way = np.asarray(SMILE_CORNERS) / np.linalg.norm(SMILE_CORNERS, axis=1, keepdims=True)
        d_e[:, corners] = np.maximum(np.einsum("fcx,cx->fc", moved, way), 0.0)
        brows = list(P.BROW_POINTS)
        d_e[:, brows] = np.maximum(q[:, brows, 1] - q[params.neutral, brows, 1], 0.0)
        full_face = float(np.array(FULL_RANGE["face"]) @ face_w)
        if not full_face > 0:
            raise ValueError("the face-curve weights leave out both mouth corners (alpha ≤ −1 or the like): "
                             "the calibrated scale has no full smile to measure the face curve by")
        face = d_e[:, list(P.FACE_POINTS)] @ face_w / full_face
        brow = d_e[:, list(P.BROW_POINTS)] @ w / (np.array(FULL_RANGE["brow"]) @ w)
    raw = np.column_stack([B, face, brow])
    # A curve is still when none of what it is made of moves beyond the floor: its points are then
    # noise, which the per-point normalisation would stretch to a full expression. Where any of them
    # moves, each is normalised as the paper does (an eye corner's small share of a smile stays).
    motion = np.r_[B_abs.max(axis=0), d_abs[:, list(P.FACE_POINTS)].max(), d_abs[:, list(P.BROW_POINTS)].max()]
    still_mask = motion <= floor
    raw[:, still_mask] = 0.0
    dz = np.asarray(params.dead_zone, dtype=np.float64)
    raw = np.maximum(raw - dz, 0.0) / (1.0 - dz) * np.asarray(params.gain, dtype=np.float64)
    still = [CURVES[k] for k in range(N_CURVES) if still_mask[k] or not np.any(raw[:, k] > 0)]
    if not extras:
        return raw, still, None
    from .channels import explained, extra_channels

    w = extra_channels(q if params.scale != "CLIP_MAX" else _front(a, local, params), params.neutral)
    w[:, explained(w).max(axis=0) <= params.noise_floor] = 0.0
    return raw, still, w


def compute_curves(points_px, frames=None, valid=None, params: CurveParams = CurveParams(),
                   fit: FitSettings = FitSettings()) -> CurveResult:
    """Tracked points → the five fitted curves.

    Parameters
    ----------
    points_px : (F, 15, 2) float
        Image positions in pixels (x right, y down), NaN where lost.
    frames : (F,) float, optional
        Frame numbers (default 0 … F−1); the fit's x axis.
    valid : (F, 15) bool, optional
        Per-sample trust flags (False → bridged like NaN).
    params : CurveParams
    fit : FitSettings

    Returns
    -------
    CurveResult

    Raises
    ------
    ValueError
        Fewer than 2 frames, wrong shapes, a point never found, a neutral frame outside the range.
    """
    a = _check_points(points_px)
    n = a.shape[0]
    if n < 2:
        raise ValueError(f"the curves need at least 2 frames (the neutral frame and one more), got {n}")
    if params.neutral is not None and not (0 <= params.neutral < n):
        raise ValueError(f"the neutral frame {params.neutral} is outside the {n} analysed frames "
                         f"(0 … {n - 1})")
    f = np.arange(n, dtype=np.float64) if frames is None else np.asarray(frames, dtype=np.float64)
    if f.shape != (n,):
        raise ValueError(f"frames must have shape ({n},), got {f.shape}")
    bridged, gaps = bridge_gaps(a, valid)
    if params.neutral is None:
        from .neutral import pick_neutral

        pick = pick_neutral(bridged, bridged=gaps.bridged)
        params = replace(params, neutral=pick.index)
        note = f"neutral frame {f[pick.index]:g} picked ({pick.describe()})"
    else:
        note = f"neutral frame {f[params.neutral]:g} (set)"
    warnings = []
    if gaps.any:
        warnings.append(gaps.summary())
        lost_at_neutral = [P.POINTS[i].id for i in np.flatnonzero(gaps.bridged[params.neutral])]
        if lost_at_neutral:
            warnings.append(f"neutral frame: {', '.join(lost_at_neutral)} bridged from other frames")
    raw, still, extra = _raw_curves(bridged, params, extras=True)
    if still:
        warnings.append(f"no motion above the noise floor ({params.noise_floor:g} eye distances) on "
                        f"{', '.join(still)}: {'that curve is' if len(still) == 1 else 'those curves are'} 0")
    result = fit_curves(f, raw, fit)
    warnings.extend(result.warnings)
    extra_fit = fit_curves(f, extra, fit)                  # the same fit; its warnings are the five's
    return CurveResult(frames=f, raw=raw, fitted=result.evaluate(f), fit=result, gaps=gaps, warnings=warnings,
                       neutral=int(params.neutral), neutral_note=note, extra_raw=extra,
                       extra_fitted=np.clip(extra_fit.evaluate(f), 0.0, 1.0))
