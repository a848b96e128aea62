"""Which frame is the neutral one: the stretch of the clip where the face is most at rest (issue 18).

Every curve is measured from the neutral frame, and the head's pose is taken relative to it: a neutral
frame caught mid-blink reads every open eye as closing, one with the mouth open reads the closed mouth
as nothing, one with the head turned reads the frontal face as turned. The paper takes the first frame;
a clip that starts mid-word or mid-turn needs another.

Each frame gets a cost, in the units of a full expression (the calibrated scale's :data:`.curves.FULL_RANGE`)
measured in its own eye-corner frame (so the head's tilt, scale and position cost nothing), with the head's
turn and nod taken out (:func:`.curves.frontal`, from a first pick made without that: a turn seen on the
image moves the points as an expression and as talking do):

- **lips apart**: how far the lip middles are beyond lips together (:data:`LIPS_CLOSED`), over a jaw's
  full opening;
- **eyes not open**: how far the lids are from open (:data:`EYES_OPEN`; closing or opened wide), over a
  blink;
- **moving**: how fast the points move (over ±2 frames), over :data:`MOVING_SCALE`;
- **expression**: how far the mouth corners and brows are from their place at rest (the median shape
  of the calmest frames by the three costs above, :data:`CALM_SHARE`: a face is at rest most of the
  time), over a full smile and a full brow raise;
- **turned**: how far the head is turned from the way it faces over the clip (its mean pose), beyond
  :data:`TURN_FREE`, over :data:`TURN_DEGREES`;
- **bridged**: 1 where a point was lost (its place is a guess).

The costs are averaged over :data:`WINDOW` frames (a stretch at rest, not one lucky frame) and the
cheapest frame of the cheapest stretch is the neutral.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import points as P

__all__ = ["NeutralPick", "pick_neutral", "WINDOW", "LIPS_CLOSED", "EYES_OPEN", "MOVING_SCALE", "TURN_SCALE", "TURN_DEGREES",
           "TURN_FREE", "CALM_SHARE"]

WINDOW = 9
"""Frames over which the costs are averaged (a third of a second at 25 fps)."""

LIPS_CLOSED = 10.0
"""Percentile of the lip middles' distance over the clip taken as lips together (the closest would be lips
pressed, an expression of its own)."""

EYES_OPEN = 60.0
"""Percentile of the lid openings over the clip taken as open eyes (a clip's eyes are open most of the time;
the widest would be eyes opened wide)."""

MOVING_SCALE = 0.02
"""Eye distances per frame that cost as much as a full expression (a point moving that fast is talking)."""

TURN_SCALE = 0.2
"""Eye distances the nose tip moves against the eye corners that cost as much as a full expression (about
a 20° turn or nod), for the first pick that the poses are fitted from."""

TURN_DEGREES = 20.0
"""Degrees from the clip's mean pose that cost as much as a full expression, beyond :data:`TURN_FREE`
(the neutral is taken as seen from the front)."""

TURN_FREE = 3.0
"""Degrees from the clip's mean pose that cost nothing: a talking face's turns of a few degrees, which the
pose of three points reads no better than that (chosen on frames 0–999 of dev with TURN_DEGREES: free
turns of 3°–8° tie there; 40° for TURN_DEGREES reads more of the clip as expression; bench/bench_neutral.py)."""

CALM_SHARE = 25.0
"""Percentile: the calmest frames (lips, eyes and motion) whose median shape is the face at rest."""


@dataclass(frozen=True)
class NeutralPick:
    """The picked neutral frame.

    Attributes
    ----------
    index : int
        Into the analysed frames (0 … F−1).
    cost : (F,) float
        Each frame's cost (lower is more at rest), before the window's averaging.
    parts : dict name → (F,) float
        The cost's parts: ``lips``, ``eyes``, ``expression``, ``turned``, ``moving``, ``bridged``.
    """

    index: int
    cost: np.ndarray
    parts: dict

    def describe(self) -> str:
        """What the picked frame is like, in words for the status line."""
        p = {k: float(v[self.index]) for k, v in self.parts.items()}
        worst = max(p, key=p.get)
        return (f"lips {'together' if p['lips'] < 0.1 else 'a little apart'}, eyes "
                f"{'open' if p['eyes'] < 0.25 else 'half open'}; least at rest in it: {worst}")


def pick_neutral(points_px, window: int = WINDOW, bridged=None) -> NeutralPick:
    """The neutral frame of tracked points.

    Parameters
    ----------
    points_px : (F, 15, 2) float, finite (bridge gaps first)
        Image pixels, x right, y down.
    window : int
        Frames the costs are averaged over (fewer for a shorter clip).
    bridged : (F, 15) bool, optional
        Points that were lost and bridged from other frames: a frame with any costs as much as a full
        expression more (its points are a guess).

    Raises
    ------
    ValueError
        No frames, non-finite points, the eye corners coinciding.
    """
    from .curves import eye_frame, front_pose, to_local

    a = np.asarray(points_px, dtype=np.float64)
    if a.ndim != 3 or a.shape[1:] != (P.N_POINTS, 2) or len(a) == 0:
        raise ValueError(f"points must have shape (F, {P.N_POINTS}, 2) with F ≥ 1, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("points contain NaN or infinite values: bridge gaps first (bridge_gaps)")
    n = len(a)
    w = max(1, min(int(window), n))
    local = to_local(a)
    # First as the frames show the face; then with the head's pose taken out from that first pick
    # (a turn seen in the eye-corner frame moves the points as an expression and as talking would).
    first = _parts(eye_frame(local), bridged)
    first["turned"] = first.pop("nose") / TURN_SCALE
    ref = _cheapest(sum(first.values()), w)
    if n > 1:
        pose = front_pose(local, ref)
        parts = _parts(eye_frame(pose.view()), bridged)
        parts.pop("nose")
        parts["turned"] = _turned(pose)
    else:
        parts = first
        parts["turned"] = np.zeros(n)
    cost = sum(parts.values())
    index = _cheapest(cost, w)
    return NeutralPick(index=index, cost=cost, parts=parts)


def _cheapest(cost, w) -> int:
    """The cheapest frame of the cheapest stretch of ``w`` frames (within a hair of it, the earliest)."""
    from scipy.ndimage import uniform_filter1d

    stretch = uniform_filter1d(cost, size=w, mode="nearest")
    centre = int(np.flatnonzero(stretch <= float(stretch.min()) + 1e-9)[0])
    lo, hi = max(0, centre - w // 2), min(len(cost), centre + w // 2 + 1)
    return lo + int(np.argmin(cost[lo:hi]))


def _parts(q, bridged) -> dict:
    """The costs of each frame but the turn's, from its points in the eye-corner frame ``q`` (F, 15, 2),
    with ``nose``: how far the nose tip is from its place at rest against the eye corners."""
    from .curves import FULL_RANGE, SCAN_EYE_OPEN

    n = len(q)
    (i1, i2), eye_pairs = P.MOUTH_PAIR, (P.EYE_L_PAIR, P.EYE_R_PAIR)
    lips = np.linalg.norm(q[:, i1] - q[:, i2], axis=1)
    lids = np.column_stack([np.linalg.norm(q[:, u] - q[:, d], axis=1) for u, d in eye_pairs])
    moving = np.zeros(n)
    if n > 1:                                       # over ±2 frames: a step's jitter is not motion
        k = min(2, n - 1)
        ahead, behind = np.r_[np.arange(k, n), np.full(k, n - 1)], np.r_[np.zeros(k, int), np.arange(n - k)]
        moving = np.linalg.norm(q[ahead] - q[behind], axis=-1).mean(axis=1) / (ahead - behind) / MOVING_SCALE
    open_lids = np.percentile(lids, EYES_OPEN, axis=0)
    parts = {
        "lips": np.maximum(lips - np.percentile(lips, LIPS_CLOSED), 0.0) / FULL_RANGE["mouth"][0],
        # In a full blink's change on the scans' face (the unit the other parts were weighed against on
        # frames 0–999), not in each clip's own lids as the eye curves are.
        "eyes": (np.abs(lids - open_lids) / (SCAN_EYE_OPEN * FULL_RANGE["eye_l"][0])).mean(axis=1),
        "moving": moving,
    }
    # The face at rest: the median shape of the calmest frames (lips together, eyes open, still), which
    # the mouth corners, brows and nose are measured from.
    calm = sum(parts.values())
    rest = np.median(q[calm <= np.percentile(calm, CALM_SHARE)], axis=0)
    off = np.linalg.norm(q - rest, axis=-1)                          # (F, 15)
    corners, brows = list(P.FACE_POINTS[:2]), list(P.BROW_POINTS)
    parts["expression"] = 0.5 * (off[:, corners].mean(axis=1) / FULL_RANGE["face"][0]
                                 + (off[:, brows] / np.asarray(FULL_RANGE["brow"])).mean(axis=1))
    parts["bridged"] = np.zeros(n) if bridged is None else np.asarray(bridged, bool).any(axis=1).astype(float)
    parts["nose"] = off[:, P.NOSE]
    return parts


def _turned(pose) -> np.ndarray:
    """Each frame's cost for the head's turn: how far its pose (:func:`.curves.front_pose`, from a first
    pick) is from the clip's mean pose (the front), beyond :data:`TURN_FREE`, over :data:`TURN_DEGREES`.
    The calm frames alone do not tell the front: a head that turns as far to each side rests at both
    ends of the turn, and the median of those is no pose at all (on rendered heads turning ±25°, the pick
    was a frame turned by 15°)."""
    from scipy.spatial.transform import Rotation

    R, ok = pose.R, pose.ok
    front = Rotation.from_matrix(R[ok]).mean().as_matrix()              # ok holds at least the reference
    angle = np.degrees(np.arccos(np.clip((np.einsum("fij,ij->f", R, front) - 1.0) / 2.0, -1.0, 1.0)))
    return np.where(ok, np.maximum(angle - TURN_FREE, 0.0) / TURN_DEGREES, 1.0)
