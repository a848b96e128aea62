"""Tracking the fifteen feature points through a clip (OpenCV, no bpy).

Plain pyramidal Lucas–Kanade on one window per point drifts on real faces: the mouth opens under
the window, the eye's iris slides under the lid point, a head turn changes everything. This tracker
keeps points honest with four mechanisms, each cheap:

1. **A flock of patches per point.** Each point is followed by a 3 × 3 grid of small patches,
   shifted away from the part of the face that changes most (above the upper lip, below the lower
   lip and the lower lid, outward from the mouth and eye corners), so that most patches see skin
   whose appearance holds. Each patch votes for the point through its fixed offset, carried by the
   head's current map (point 4); the point is the median of the votes of the patches that pass.
2. **Forward–backward checks.** A patch whose frame-to-frame flow does not come back to where it
   started is out of this frame's vote.
3. **Re-anchoring to the neutral appearance.** Every patch is also matched against the first (the
   initialisation) frame, starting from its frame-to-frame estimate; where that match is good and
   close it replaces the estimate, which removes the slow drift that chained flow accumulates. The
   lids and mouth corners, whose look changes with the expression, take a far correction only where
   the match looks as much like the first frame as the rigid face's matches do.
4. **The face's own geometry.** The head's motion is followed as a rigid face turning in front of the
   camera (RANSAC on each frame's motion of helper features on the rigid parts of the face, each at its
   depth on a real face's surface laid onto the points, composed over the clip): a turn moves the nose
   tip farther across the image than the eye corners and the cheeks, as a map of the image plane cannot.
   It carries the patch offsets, re-seeds failed patches, and carries each point's rest place and its
   prediction where it is lost by the point's own depth. The lids keep their neutral place across the face (they move up and down it), and the lips'
   middles are held about the mouth's midline between the corners, which a head turn shifts by the
   face's depths (the lower lip on it, the upper within the scans' reach of it).
5. **Edges measured again.** Flow does not follow what changes fastest: an opening mouth leaves the
   lower lip's patches behind, a blink drags the lower lid's onto the upper lid, where they stay, and
   the upper lip's patches on the skin above it slide up the philtrum over a long clip. So every frame
   the lips' middles and the four lid points are looked for again on the image: a strip of the neutral
   frame across each one's edge (the lid margin; the upper lip's border with the skin above it; the
   chin below the lower lip, which moves with it) is matched up and down the face, aligned by the head, from its rest place carried
   by a nearby rigid point, as far as the expression scans of real faces move that point
   (:data:`SCAN_REACH`). The search runs at one canonical scale whatever the frame size. A lid found
   there comes back after every blink. A closing upper lid covers the eye its strip holds below the
   margin, so its rows above the margin are matched too; of the peaks of either strip that score near
   the best, the one nearest flow's estimate is taken; where both are poor flow carries the point, kept
   within its reach.
6. **The shape of a real face.** Each frame the points are fitted (robustly) with the ways ICT-FaceKit's
   expression scans move them, seen turned and scaled (:mod:`.shape`); a lid, eye corner or brow that sits
   away from that shape has slid off its feature and is reported where the shape puts it. The flow
   goes on from the tracked place (a correction of a point that was right would otherwise be carried
   on), so the report follows the image again as soon as the point agrees with the face. The lips,
   mouth corners and nose tip are left as tracked: a real expression can move them as far with the rest
   of the face still, so the shape cannot tell their slides.

Every point in every frame has a confidence (the share of its patches that voted); a point whose
confidence is too low, that leaves the image, or whose frame failed to decode or carries no image
(a grey or black frame) is flagged *lost*: its position is then where the face's shape has it given the
other points (mechanism 6; the head-motion prediction where too few are left or the frame is bad), and the
curves bridge it. Hand-placed positions (``hints``) are truth on their frames and re-seed the flock.

Coordinates are image pixels of the full-size frame (x right, y down), in :mod:`.points` order.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, Iterable, Iterator

import numpy as np

from . import points as P
from .pose import axis_angle, face_depth
from .shape import FaceShape
from .video import read_ahead

__all__ = ["TrackerSettings", "FaceTracker", "FrameTrack", "TrackResult", "track_clip", "track_frames",
           "work_reduction", "TrackingCancelled", "StartSearch"]


class TrackingCancelled(Exception):
    """Raised by :func:`track_clip` when its ``should_stop`` callback returns True."""


@dataclass(frozen=True)
class TrackerSettings:
    """Tuning of the tracker. Lengths are in units of the eye distance E (outer corners) unless named px.

    Attributes
    ----------
    work_eye_px : float
        Frames are decoded/reduced (by 1, 2, 4 or 8) so that E stays at least 0.75 × this (frames 0–999
        of FGNet track as well reduced to E ≈ 80 px as at their full 160 px, at twice the speed; a
        blurred, upscaled frame tracks better reduced).
    window_px : int
        LK window at E = 160 px; scaled with E (odd, 9 … 31).
    levels : int
        Pyramid levels for frame-to-frame flow.
    patch_spacing : float
        Spacing of each point's 3 × 3 patch grid.
    patch_shift : float
        Shift of the grid away from the changing part of the face, in grid spacings.
    fb_max_px, anchor_fb_px, anchor_max_px : float
        Forward–backward limit of frame-to-frame flow; of the neutral-frame match; and the largest
        correction the neutral-frame match may make (in working pixels at E = 160, scaled with E).
        A wide reach undoes the drift that chained flow gathers on real footage (chosen on FGNet
        frames 0–999; ``bench/bench_tracking.py`` measures it).
    near_anchor_max_px, anchor_residual : float
        The eye corners' reach stays small (3 px): they move least (a few px in a smile), and a reach
        as wide as their motion lets the first frame's appearance pull them back toward rest (the
        sample's closed loop then misses its goal on the face curve; FGNet gains nothing from a wider
        one). The lids and the mouth corners, whose look changes with the
        expression, take a correction beyond this reach only where the match looks as much like the
        first frame as the rigid face does: its residual (LK's mean absolute grey difference) below
        ``anchor_residual`` times the helpers' median in the same frame. In a blink the lid margin
        leaves its patches, and the neutral appearance is found again, wrongly, on the skin above
        it at rest, with a residual many times the rigid face's (ungated, the sample's eye curves
        held at rest through its blinks). On FGNet the gate lets the wide corrections through; on
        the sample, whose noise stays put on the screen, the rigid face's residual is small and no
        far correction passes.
    lost_below : float
        A point whose confidence (share of its patches that voted) is below this is flagged lost.
    n_helpers : int
        Helper features on the rigid parts of the face, for the head's map (a rigid face turning).
    flat_frame_std : float
        A frame whose grey-level standard deviation is below this carries no image (grey/black).
    rest_share : float
        Share of a point's patches that must find the neutral appearance at the point's rest place
        for the point to be put back there.
    brow_shift, eye_corner_shift : float
        The brows' grid shift (up, away from the eyes, whose blinks would disturb them) and the eye
        corners' (outward).
    lid_shift : float
        The lids' grid shift (small: the lid margin's edge is what moves in a blink; skin above or
        below it follows only partly).
    lower_lip_shift : float
        The lower lip's grid shift (it sits farther down, on the lip–chin edge, so that an opening
        mouth does not pass under its patches).
    away_lost : float
        The face is taken as out of view from the first frame in which this share of the points is
        lost (left the image, or no patch agrees), and every point is lost (muted) until it is found
        again. Chosen on FGNet frames 0–999, where the face is always in view (tests/core/
        test_face_away.py checks it on the held-out frames 2000–3999).
    refind_share : float
        While away, the face is looked for afresh (the detector of :mod:`.detect`) every
        ``redetect_every`` frames; a face found there is taken back where at least this share of the
        neutral frame's patches match into the frame around it (the tracked face, not another).
    edge_min_score : float
        A strip's match (normalised cross-correlation) below this is not taken: the point stays where
        flow put it (in a blink the open lid's strip matches poorly everywhere, and its best score
        may sit on the lid crease).
    edge_peak_margin : float
        Of the strip's peaks that score within this of the best, the one nearest the point's estimate
        from flow is taken (a lid's margin and its crease can look alike).
    lip_jump_max : float
        A lip's strip match may move the lip at most this far from where flow put it in one frame
        (eye distances); a match farther off is not taken: where flow follows the lips their matches
        correct it by little (``CHOSEN_ON`` says how little), and a match far off is another feature
        that looks like the strip (the chin's lower edge under a pressed lower lip, the upper teeth's
        edge under a smiling upper lip), not a lip that flow lost in one frame. The lids have no such
        limit: flow slips off them in a blink, and the match brings them back.
    reach_margin : float
        Added to the scans' reach (:data:`SCAN_REACH`) up and down: room for the rest place's own error.
    shape_miss : float
        A point of ``shape_points`` farther than this from the fitted face shape (mechanism 6) is reported
        where the shape puts it; 0 turns the check off.
    shape_follow : bool
        Each frame's shape fit starts from the last frame's (one reweighting step instead of a fresh fit's
        four: the same answer on a clip, at a quarter of the cost).
    shape_points : tuple of str
        The points the shape check may move (those whose slides it tells, tests/core/test_shape.py).
    affine_gain : float
        With ``head_model`` "image", the head's frame-to-frame motion is taken as an affine map (a face
        turned out of the image plane, foreshortened) instead of a similarity where the affine map's RANSAC
        fit holds more of the rigid face's patches by at least this share of them.
    head_model : str
        ``"image"``: the head's motion is a map of the image plane (``affine_gain``). ``"turning"``: it is
        fitted as a rigid face turning in 3D (scaled orthographic, each patch at its depth: the points' from
        their shape, the helpers' on a real face's surface laid onto them), so that a turn moves the nose
        tip farther than the eye corners, and each point's rest place and prediction are carried by its own
        depth. Not the default yet: ``CHOSEN_ON`` says what each reads where.
    head_pull : float
        With ``head_model`` "turning", each frame's motion is measured from where the last frame's patches
        were drawn by this share toward where the head's map puts them (composed over a five-minute clip,
        the turn otherwise walks off: its last 498 frames 1.66× the first's error at 0, 1.00× at 0.3).
    open_eye_min : float
        With ``head_model`` "turning", an upper lid is kept above the middle of the open eye below it (the
        neutral frame's eye between the margins, ``OPEN_BAND``, looked for within ``OPEN_SEARCH`` of where
        the head puts it) wherever that eye is seen there with at least this normalised correlation: at a
        wide turn the far eye's lower margin, foreshortened, matches the upper lid's own rows as well as
        its closing does, and the lid was put there. A closing lid covers the band, which then matches
        nothing. 1 turns the check off.
    """

    work_eye_px: float = 100.0
    window_px: int = 15
    levels: int = 3
    patch_spacing: float = 0.06
    patch_shift: float = 1.5
    fb_max_px: float = 1.0
    anchor_fb_px: float = 0.5
    anchor_max_px: float = 8.0
    near_anchor_max_px: float = 3.0
    anchor_residual: float = 3.0
    lost_below: float = 0.25
    n_helpers: int = 80
    flat_frame_std: float = 2.0
    lower_lip_shift: float = 3.0
    lid_shift: float = 0.5
    rest_share: float = 0.67
    away_lost: float = 0.5
    refind_share: float = 0.15
    redetect_every: int = 5
    brow_shift: float = 1.25
    eye_corner_shift: float = 1.5
    edge_min_score: float = 0.6
    reach_margin: float = 0.03
    edge_peak_margin: float = 0.1
    lip_jump_max: float = 0.05
    shape_miss: float = 0.05
    shape_follow: bool = True
    shape_points: tuple = ("P5", "P6", "P7", "P8", "P9", "P10", "P11", "P12", "P13", "P14")
    affine_gain: float = 0.05
    head_model: str = "image"
    head_pull: float = 0.3
    open_eye_min: float = 0.8


CHOSEN_ON = {
    "open_eye_min": "the rendered turning heads of bench/bench_turn.py (0.75-0.85 tie; at 0.9 the neutral's right eye "
                    "reads shut again) and dev in turning mode (0.7 and up tie; at 0.6 a closed eye's lid line matches "
                    "the open band and a laughing blink at frames 252-276 reads open); OPEN_SEARCH across, 0.04: "
                    "the turn films tie at 0.02-0.06, and on the held-out film with a new noise seed the neutral's "
                    "band was found at the edge of 0.02 while the head turned, which for that choice therefore no "
                    "longer counts as held out",
    "work_eye_px": "dev (over 4 starts 160 has the slightly lower median NME, 100 the lower p95 and eye curves "
                   "nearer the annotation's, at twice the speed)",
    "near_anchor_max_px": "dev, and the sample's closed loop (a wider reach misses its face-curve goal)",
    "anchor_residual": "dev, and the sample's closed loop (ungated, its eye curves held at rest in blinks)",
    "edge_min_score": "dev (0.5 and 0.6 tie) and the sample's closed loop (at 0.5 a lid sticks to its crease "
                      "in the blink during the smile)",
    "reach_margin": "dev (0.03 and 0.04 tie; the narrower)",
    "lip_jump_max": "dev and rendered ICT-FaceKit faces performing the known weights (scripts/film_ict.py, the "
                    "neutral and sampled face 3 at 360 px): the lips' matches correct flow by 0.025 E at most on "
                    "dev and 0.017 on the films; twice the largest (dev ties at every value from 0.025 up)",
    "away_lost": "dev (the face is always in view there); tests/core/test_face_away.py checks it on dev2",
    "SCAN_REACH": "ICT-FaceKit's 53 expression scans (scripts/derive_scan_reach.py), no footage",
    "SCAN_ACROSS": "ICT-FaceKit's 53 expression scans (scripts/derive_scan_reach.py), no footage; the lower lip is "
                   "held on the midline itself (dev from frame 1's annotation: P2's median 0.012 held there, 0.035 "
                   "with 0.04 of room), and the midline's share of a head turn comes from the face's depths "
                   "(P2 0.019 with the rest place's share alone, 0.012 with the turn's). On the rendered turning heads "
                   "of bench/bench_turn.py, whose mouth corners are 0.08-0.10 off, the median NME reads 0.060, 0.051 "
                   "and 0.047 against 0.055, 0.046 and 0.049 without the midline for the upper lip (each over three "
                   "starts that spread by 0.01-0.03)",
    "_EDGE_SPECS": "dev (strip sizes; the lower lip's chin strip over a lip-edge strip); the upper lip's strip on "
                   "rendered ICT-FaceKit faces performing the known weights (the neutral and sampled face 3, "
                   "scripts/film_ict.py --size 360 --samples 16; P1's worst error 0.031/0.035 E without it, 0.004/"
                   "0.005 with it), dev ties (0.011 median for P1 with every strip tried, the same as without); "
                   "closed_bottom: a "
                   "rendered ICT-FaceKit face sampled from its identities (seed 5, scripts/film_ict.py --face 5 "
                   "--size 240 --samples 16), its eye curves against the known weights r 0.74/0.60 with the whole "
                   "strip alone, 0.87/0.91 with the lid's own rows where the whole strip matches nowhere, "
                   "0.97/0.91 with the better of the two; the sample's closed loop (eye RMSE 0.021/0.045 → "
                   "0.018/0.039); dev: the lid's own rows win 7 of 2000 searches there, the same figures from the "
                   "annotation's start, the left eye's curve 0.77–0.80 over four starts (0.80–0.81 before). Since, "
                   "the two strips' peaks are one pool (those within edge_peak_margin of the best of either, the "
                   "nearest to flow's estimate), not the better strip's best: seen on dev2 (held out; frames "
                   "761–768, the lid's own rows matched the lower lid's margin at 0.71 where the whole strip "
                   "matched the open lid beside flow's estimate at 0.65); dev and the films of seeds 3 and 5 and "
                   "the neutral tie (calibrated eye r over four starts on dev 0.92–0.93/0.88–0.90)",
    "lids crossing": "the scans' eyeBlink (the lower lid rises a seventh as far as the upper comes down: the upper "
                     "lid is put onto the lower, not both midway); dev, dev2 and the rendered face sampled with seed 5 "
                     "(scripts/film_ict.py --face 5 --size 240 --samples 16) tie with the midway rule",
    "shape_miss": "ICT-FaceKit's scans: every point of every scan expression in full, on identities the shape "
                  "was not made from, sits nearer the fitted shape (tests/core/test_shape.py); dev: 0.001–0.066 "
                  "tie; at 0.025 the sample's closed loop misses its goal on the right eye",
    "shape_follow": "speed: a fresh fit each frame gives the same figures (compared on dev2, where the check "
                    "acts) at four times the cost",
    "head_model": "the image plane's map stays the default (affine_gain, chosen on dev); the turning head, with the "
                  "flocks at their points' depths (at the surface's under each patch the turn films and dev2 tie), "
                  "was built on the rendered ICT-FaceKit heads of bench/bench_turn.py and "
                  "reads better there and on the held-out films (--new-seed) and the sample head's turn film, about "
                  "the same on dev and a little worse on dev2 (the README's Head turns, measured)",
    "turning lids": "with head_model 'turning', the lids' rest places are the head map's, not carried by the eye "
                    "corners: seen first on the held-out performance film (bench/bench_turn.py --performance, which "
                    "for this choice no longer counts as held out), then chosen on a performance film of sampled "
                    "face 5 (bench_turn.py --performance, its tuning rows; eye curves r 0.16/0.36 -> "
                    "0.46/0.46, median NME 0.054 -> 0.049 over six starts); the still turn films tie (0.041, 0.030, "
                    "0.046 against 0.040, 0.030, 0.045), dev ties",
    "head_pull": "the five-minute clip of tests/core/test_long_clip.py (its last frames against its first: 1.66x at "
                 "0, 0.99x at 0.1, 1.00x at 0.3) and the turn films of bench/bench_turn.py (0.1 and 0.3 tie)",
    "shape_points": "ICT-FaceKit's scans (tests/core/test_shape.py: the points whose slides the shape tells); on "
                    "dev, moving the mouth points too costs the mouth curve (r against the annotation's)",
}
"""Which split each of :class:`TrackerSettings`' constants (and the edge tables) was chosen on; the rest
on ``dev`` (FGNet frames 0–999, 720×576). ``bench/bench_tracking.py`` prints it beside the figures of the
held-out splits."""


def work_reduction(eye_px: float, settings: TrackerSettings = TrackerSettings()) -> int:
    """The decode reduction (1, 2, 4 or 8) for a face whose eye distance is ``eye_px`` full-size pixels."""
    r = 1
    while r < 8 and eye_px / (2 * r) >= 0.75 * settings.work_eye_px:
        r *= 2
    return r


def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.zeros_like(v)


def _check_points(pts, what="points") -> np.ndarray:
    a = np.asarray(pts, dtype=np.float64)
    if a.shape != (P.N_POINTS, 2):
        raise ValueError(f"{what} must have shape ({P.N_POINTS}, 2) (x, y pixels in points.POINTS order), "
                         f"got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = [P.POINTS[i].id for i in np.where(~np.isfinite(a).all(axis=1))[0]]
        raise ValueError(f"{what}: no position for {', '.join(bad)} (NaN or infinite)")
    return a


@dataclass
class FrameTrack:
    """The tracker's answer for one frame.

    Attributes
    ----------
    points : (15, 2) float64
        Positions in the tracker's working pixels.
    confidence : (15,) float64
        In [0, 1]: the share of the point's patches that voted (1 for hints).
    lost : (15,) bool
        Points not to be trusted in this frame.
    bad_frame : bool
        The frame failed to decode or carried no image; every point is lost.
    face_away : bool
        No face in view (it left the frame, or the points sit on what is not it): every point is lost.
    anchored : float
        Share of the points' patches that found the neutral frame's appearance again in this frame (the
        face's look: near 0 where the patches sit on something else).
    """

    points: np.ndarray
    confidence: np.ndarray
    lost: np.ndarray
    bad_frame: bool = False
    face_away: bool = False
    anchored: float = 1.0


@dataclass
class _Frame:
    """One frame's work in progress inside :meth:`FaceTracker.step` (working pixels; patch arrays have
    the helpers first, then each point's flock of ``n_patches``)."""

    grey: np.ndarray                       # this frame
    before: np.ndarray                     # (P, 2) patch positions in the last frame
    head_before: "_Head"                   # the head's map (neutral → last frame)
    at: np.ndarray | None = None           # (P, 2) patch estimates in this frame
    ok: np.ndarray | None = None           # (P,) trusted estimates
    neutral: np.ndarray | None = None      # (P, 2) each patch matched to the neutral frame from its estimate
    neutral_ok: np.ndarray | None = None   # (P,) that match is good
    residual: np.ndarray | None = None     # LK's mean grey difference of every neutral-frame match
    moved: np.ndarray | None = None        # (P,) how far each neutral match is from its estimate
    rest_rows: np.ndarray | None = None    # (15·K,) flock patches looked for at their rest places
    rest_from: np.ndarray | None = None    # their neutral-frame positions
    rest_z: np.ndarray | None = None       # and depths
    at_rest: np.ndarray | None = None      # where they were found in this frame
    at_rest_ok: np.ndarray | None = None
    anchored: np.ndarray | None = None     # (P,) re-anchored to the neutral appearance
    offsets: np.ndarray | None = None      # (15, K, 2) the flocks' offsets carried by the head
    flock: np.ndarray | None = None        # (15, K, 2) flock patch positions
    flock_ok: np.ndarray | None = None     # (15, K) which of them vote
    votes: np.ndarray | None = None        # (15, K, 2) each patch's vote for its point
    est: np.ndarray | None = None          # (15, 2) the points
    conf: np.ndarray | None = None         # (15,)
    lost: np.ndarray | None = None         # (15,)
    edge_found: np.ndarray | None = None   # (15,) placed by their edge's match this frame
    report: np.ndarray | None = None       # (15, 2) the points reported: est, where the face's shape holds
    report_conf: np.ndarray | None = None


class FaceTracker:
    """Follows the fifteen points from an initialisation frame on. One call of :meth:`step` per frame.

    Parameters
    ----------
    first : (H, W) uint8
        The initialisation frame (grey, working size).
    init_points : (15, 2)
        The points on it, working pixels.
    settings : TrackerSettings
    """

    def __init__(self, first: np.ndarray, init_points, settings: TrackerSettings = TrackerSettings()):
        import cv2

        self._cv2 = cv2
        self.settings = settings
        g0 = _grey(first)
        if _flat(g0, settings.flat_frame_std):
            raise ValueError("the initialisation frame is blank (grey or black): no face to track")
        x0 = _check_points(init_points, "init_points")
        e = float(np.linalg.norm(x0[P.index_of("P9")] - x0[P.index_of("P10")]))
        if e < 8.0:
            raise ValueError(f"the eye corners P9 and P10 are {e:.1f} px apart: too close to track a face "
                             "(place them on the outer eye corners)")
        self.eye_px = e
        k = e / 160.0
        w = int(round(settings.window_px * k)) | 1
        self.win = (min(max(w, 9), 31),) * 2
        self.fb_max = settings.fb_max_px * max(k, 0.5)
        self.anchor_fb = settings.anchor_fb_px * max(k, 0.5)
        self.anchor_max = settings.anchor_max_px * max(k, 0.5)
        self.tol = 2.0 * k                  # how far a vote or a rest match may sit from the point
        self.crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.03)
        self.shape = g0.shape
        self.x0 = x0

        # Patch grid per point, shifted away from what changes.
        d = np.zeros((P.N_POINTS, 2))
        ix = P.index_of
        mouth_c = x0[[ix("P1"), ix("P2"), ix("P3"), ix("P4")]].mean(axis=0)
        eye_c = {"L": x0[[ix("P5"), ix("P7")]].mean(axis=0), "R": x0[[ix("P6"), ix("P8")]].mean(axis=0)}
        d[ix("P1")] = (0, -1)
        d[ix("P2")] = (0, 1)
        for c in ("P3", "P4"):
            d[ix(c)] = _unit(x0[ix(c)] - mouth_c)
        for c in ("P5", "P6"):
            d[ix(c)] = (0, -1)
        for c in ("P7", "P8"):
            d[ix(c)] = (0, 1)
        d[ix("P9")] = _unit(x0[ix("P9")] - eye_c["L"])
        d[ix("P10")] = _unit(x0[ix("P10")] - eye_c["R"])
        for c in ("P11", "P12", "P13", "P14"):
            d[ix(c)] = (0, -1)                      # brows: away from the eyes, whose blinks disturb
        g = np.array([-1.0, 0.0, 1.0])
        grid = np.array([(a, b) for b in g for a in g])
        self.n_patches = len(grid)
        shift = np.full(P.N_POINTS, settings.patch_shift)
        shift[ix("P2")] = settings.lower_lip_shift
        for c in ("P5", "P6", "P7", "P8"):
            shift[ix(c)] = settings.lid_shift
        for c in ("P11", "P12", "P13", "P14"):
            shift[ix(c)] = settings.brow_shift
        for c in ("P9", "P10"):
            shift[ix(c)] = settings.eye_corner_shift
        self.offsets = (grid[None] + shift[:, None, None] * d[:, None, :]) * settings.patch_spacing * e

        # Helper features on the rigid face: inside the face's box, away from the mouth and the eyes.
        lo = np.maximum(x0.min(axis=0) - 0.2 * e, 0)
        hi = np.minimum(x0.max(axis=0) + (0.2 * e, 0.1 * e), (g0.shape[1] - 1, g0.shape[0] - 1))
        mask = np.zeros_like(g0)
        mask[int(lo[1]):int(hi[1]), int(lo[0]):int(hi[0])] = 255
        for c in ("P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8"):
            cv2.circle(mask, tuple(int(v) for v in x0[ix(c)]), int(0.25 * e), 0, -1)
        h = cv2.goodFeaturesToTrack(g0, settings.n_helpers, 0.01, 0.08 * e, mask=mask)
        h = np.zeros((0, 2)) if h is None else h.reshape(-1, 2).astype(np.float64)
        self.n_helpers = len(h)
        self.patch0 = np.vstack([h, (x0[:, None, :] + self.offsets).reshape(-1, 2)]).astype(np.float32)
        # Every patch's depth toward the camera (working pixels), for the head's map: the points' from this
        # face's shape (pose.face_depth), and their flocks' with them (the surface under a flock that
        # reaches past an eye corner falls away steeply, and the flock votes for its point); the helpers'
        # from a real face's surface laid onto the points.
        depth = face_depth(x0 * (1.0, -1.0))
        self._zpt = depth * e
        field = _depth_field(x0, self._zpt) if settings.head_model == "turning" else lambda q: np.zeros(len(q))
        self._zp = np.concatenate([field(h), np.repeat(self._zpt, self.n_patches)])
        # Rigid points' patches join the helpers in the head estimate (needed on a textureless face).
        rigid = [ix("N"), ix("P9"), ix("P10")]
        self._head_rows = np.concatenate([np.arange(self.n_helpers)] + [
            self.n_helpers + i * self.n_patches + np.arange(self.n_patches) for i in rigid])
        j = ix("P4")
        ax = x0[ix("P3")] - x0[j]
        # The lips' middles on the mouth's midline: how far along the corners' line each sits at rest, how
        # much farther per turn of the head (the nose tip's share along the eye corners' line: a lip's middle
        # lies nearer the camera than the corners, by this face's depths), and how far off it may go.
        eye = x0[ix("P9")] - x0[ix("P10")]
        self._midline_points = (j, ix("P3"), ix("P10"), ix("P9"))
        self._nose_along = float((x0[P.NOSE] - x0[ix("P10")]) @ eye / (eye @ eye))
        per_turn = e / np.linalg.norm(ax) / (depth[P.NOSE] - depth[[ix("P9"), ix("P10")]].mean())
        self._lip_middles = [(i, float((x0[i] - x0[j]) @ ax / (ax @ ax)),
                              (depth[i] - depth[[j, ix("P3")]].mean()) * per_turn, reach)
                             for i, reach in ((ix("P1"), SCAN_ACROSS["P1"]), (ix("P2"), 0.0))]

        self._vert = np.array([ix(c) for c in ("P5", "P6", "P7", "P8")])
        # How far re-anchoring may move each patch (helpers first, then the points' flocks).
        reach = np.full(P.N_POINTS, self.anchor_max)
        self.near_max = settings.near_anchor_max_px * max(k, 0.5)
        reach[[ix("P9"), ix("P10")]] = self.near_max
        self._reach_pt = reach
        self._reach = np.concatenate([np.full(self.n_helpers, self.anchor_max), np.repeat(reach, self.n_patches)])
        # The patches whose far corrections must pass the residual test: the lids and mouth corners.
        changing = np.r_[self._vert, ix("P3"), ix("P4")]
        self._gated = (self.n_helpers + changing[:, None] * self.n_patches + np.arange(self.n_patches)).ravel()
        # Edge strips of the lips and the lids (neutral frame) and how far each is looked for, in
        # canonical pixels: as far as the scans move it (SCAN_REACH) and a margin for where the rest
        # place is taken from.
        self._edge_scale = e / EDGE_EYE_PX          # neutral-frame pixels per canonical pixel
        self._edges = {}
        self._open_bands = {}
        c = lambda v: int(round(v * EDGE_EYE_PX))                # noqa: E731
        for pid, spec in _EDGE_SPECS.items():
            i = ix(pid)
            up, down = SCAN_REACH[pid]
            if spec.closes_onto:                                 # a blink takes the lid onto the lower
                down = max(down, float(x0[ix(spec.closes_onto), 1] - x0[i, 1]) / e)
            lo = int(np.floor(-(up + settings.reach_margin) * EDGE_EYE_PX))
            hi = int(np.ceil((down + settings.reach_margin) * EDGE_EYE_PX))
            hw, top = c(spec.half_width), c(spec.top)
            bottom = max(c(spec.bottom), top + 2)
            sc = self._edge_scale
            tmpl = self._canonical(g0, np.eye(2), np.zeros(2), x0[i] + sc * np.array([-hw, top]),
                                   (2 * hw + 1, bottom - top + 1))
            tmpls = [tmpl]
            if spec.closed_bottom is not None:           # the lid's own rows, for when it covers the eye
                tmpls.append(tmpl[:max(c(spec.closed_bottom) - top, 1) + 1])
            jump = settings.lip_jump_max * EDGE_EYE_PX if pid in ("P1", "P2") else np.inf
            self._edges[i] = (tmpls, hw, top, lo, hi, c(spec.side), ix(spec.ref), spec.keep_across, jump)
            # An upper lid's open eye: the neutral frame's eye between its margins, low in the opening (the
            # iris and the sclera that a closing lid covers last). While it is seen, the lid is not closed.
            if spec.closes_onto and settings.head_model == "turning" and settings.open_eye_min < 1.0:
                gap = float(x0[ix(spec.closes_onto), 1] - x0[i, 1]) / e
                b0, b1 = c(OPEN_BAND[0] * gap), c(OPEN_BAND[1] * gap)
                if b1 - b0 >= 2:
                    band0 = self._canonical(g0, np.eye(2), np.zeros(2), x0[i] + sc * np.array([-hw, b0]),
                                            (2 * hw + 1, b1 - b0 + 1))
                    self._open_bands[i] = (band0, b0, c(OPEN_SEARCH[0]), c(OPEN_SEARCH[1]))
        self._shape = FaceShape(x0)
        self._told = np.zeros(P.N_POINTS, bool)
        self._told[[ix(c) for c in settings.shape_points]] = True
        self._lid_pairs = [(ix(a), ix(b)) for a, b in (("P5", "P7"), ("P6", "P8"))]
        self.g0 = g0  # (OpenCV's Python binding cannot take prebuilt pyramids: opencv#4777)
        self._prev = g0
        self._cur = self.patch0.copy()
        self._head = _Head(x0[P.NOSE])
        self._aligned = x0.copy()               # each point in neutral-aligned coordinates, last trusted
        self.points = x0.copy()

    # --------------------------------------------------------------------------------------------
    def _lk(self, a, b, p, init, levels, extent=None, residual=False):
        """Pyramidal LK of points ``p`` in ``a`` to ``b``, starting at ``init``; (positions, ok), and
        with ``residual`` each match's mean absolute grey difference too.

        Only the part of the frames the points can reach is handed to OpenCV: its cost is mostly the
        image pyramid and gradients, built over whatever it is given. The crop's origin sits on the
        coarsest level's grid, so the pyramid is the one the whole frame would have there.
        ``extent`` (points, init) sets the crop instead of ``p`` and ``init``: a check run on some of
        a call's points passes the call's own, so that it sees the same crop and gives the same result.
        """
        cv2 = self._cv2
        step = 1 << levels
        reach = (self.win[0] // 2 + 2) * step
        ep, ei = (p, init) if extent is None else extent
        lo = np.minimum(ep.min(axis=0), ei.min(axis=0)) - reach
        hi = np.maximum(ep.max(axis=0), ei.max(axis=0)) + reach
        h, w = self.shape
        x0 = max(int(lo[0]) // step * step, 0)
        y0 = max(int(lo[1]) // step * step, 0)
        x1 = min(int(hi[0]) + 1, w)
        y1 = min(int(hi[1]) + 1, h)
        if x1 - x0 < 2 * reach or y1 - y0 < 2 * reach:      # far outside the frame: nothing to crop to
            x0, y0, x1, y1 = 0, 0, w, h
        o = np.array([x0, y0], np.float32)
        q, st, err = cv2.calcOpticalFlowPyrLK(a[y0:y1, x0:x1], b[y0:y1, x0:x1], p - o, init - o,
                                              winSize=self.win, maxLevel=levels, criteria=self.crit,
                                              flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
        if residual:
            return q + o, st[:, 0] == 1, err[:, 0]
        return q + o, st[:, 0] == 1

    def _apply(self, pts, z):
        return self._head.apply(pts, z)

    def hint(self, hints: np.ndarray) -> None:
        """Take hand-placed positions as truth now: ``(15, 2)`` working pixels, NaN where none."""
        h = np.asarray(hints, dtype=np.float64)
        have = np.isfinite(h).all(axis=1)
        if not have.any():
            return
        self.points[have] = h[have]
        A = self._head.A
        self._aligned[have] = self._head.unapply(h[have], self._zpt[have])
        sub = self._cur[self.n_helpers:].reshape(P.N_POINTS, self.n_patches, 2)
        sub[have] = (h[have][:, None, :] + self.offsets[have] @ A.T).astype(np.float32)

    def reacquire(self, frame: np.ndarray, found) -> bool:
        """Start again from a face found afresh on ``frame`` (working pixels), e.g. after it was out of
        view; True if the face there is the tracked one.

        The head's similarity is fitted from the neutral points to ``found``, then refined by matching
        every patch of the neutral frame into this one (wide search, forward–backward checked) and
        refitting with RANSAC; the face is taken back only where at least ``back_above`` of the
        patches match (``refind_share``). Flow then continues from this frame.
        """
        cv2 = self._cv2
        x = _check_points(found, "found points")
        g = _grey(frame)
        if g.shape != self.shape:
            return False
        D, _ = cv2.estimateAffinePartial2D(self.x0.astype(np.float32), x.astype(np.float32), method=cv2.LMEDS)
        if D is None or not np.all(np.isfinite(D)):
            return False
        guess = (self.patch0.astype(np.float64) @ D[:, :2].T + D[:, 2]).astype(np.float32)
        m, st = self._lk(self.g0, g, self.patch0, guess, self.settings.levels)
        mb, stb = self._lk(g, self.g0, m, self.patch0, self.settings.levels)
        ok = st & stb & (np.linalg.norm(mb - self.patch0, axis=1) < self.anchor_fb)
        if ok[self.n_helpers:].mean() < self.settings.refind_share or ok.sum() < 3:
            return False
        R, inl = cv2.estimateAffinePartial2D(self.patch0[ok], m[ok], method=cv2.RANSAC,
                                             ransacReprojThreshold=self.tol)
        if R is None or not np.all(np.isfinite(R)):
            return False
        self._head = _Head.from_similarity(self.x0[P.NOSE], R.astype(np.float64))
        A = self._head.A
        est = self._apply(self.x0, self._zpt)
        sub = (est[:, None, :] + self.offsets @ A.T).reshape(-1, 2)
        cur = np.vstack([self._apply(self.patch0[:self.n_helpers].astype(np.float64), self._zp[:self.n_helpers]),
                         sub])
        cur[ok] = m[ok]
        self.points = est
        self._aligned = self.x0.copy()
        self._cur = cur.astype(np.float32)
        self._prev = g
        return True

    def step(self, frame: np.ndarray | None) -> FrameTrack:
        """Track into the next frame (grey, working size; None for a frame that failed to decode).

        The stages, each a method over one :class:`_Frame`: frame-to-frame flow with its
        forward–backward check; one match of every patch against the neutral frame, which serves
        re-anchoring and return to rest; the head's map; each point's vote; return to rest;
        the face's constraints; re-seeding the patches for the next frame.
        """
        n = P.N_POINTS
        if frame is None or frame.shape[:2] != self.shape or _flat(frame, self.settings.flat_frame_std):
            return FrameTrack(self.points.copy(), np.zeros(n), np.ones(n, bool), bad_frame=True)
        f = _Frame(grey=_grey(frame), before=self._cur, head_before=self._head)
        self._flow(f)
        self._match_neutral(f)
        self._reanchor(f)
        self._follow_head(f)
        self._vote_points(f)
        self._return_to_rest(f)
        self._measure_edges(f)
        self._constrain(f)
        self._check_shape(f)
        self._reseed(f)
        return FrameTrack(f.report, f.report_conf, f.lost, anchored=float(f.anchored[self.n_helpers:].mean()))

    # ---- the stages of step ------------------------------------------------------------------
    def _flow(self, f: "_Frame") -> None:
        """Every patch from the last frame into this one, kept where the flow comes back (``at``, ``ok``)."""
        cur = f.before
        f.at, st = self._lk(self._prev, f.grey, cur, cur, self.settings.levels)
        # Backward from where the flow went, starting where it should come back: fine levels suffice.
        back, st_back = self._lk(f.grey, self._prev, f.at, cur, 1)
        f.ok = st & st_back & (np.linalg.norm(back - cur, axis=1) < self.fb_max)

    def _match_neutral(self, f: "_Frame") -> None:
        """One match against the neutral frame for two checks: every patch from its frame-to-frame
        estimate (re-anchoring), and the patches of the points away from rest from their rest places
        carried by the head (return to rest; this frame's head motion is the helpers' median flow)."""
        nh, K = self.n_helpers, self.n_patches
        q, ok, cur = f.at, f.ok, f.before
        hok = ok[:nh]
        shift = np.median(q[:nh][hok] - cur[:nh][hok], axis=0) if hok.sum() >= 3 else np.zeros(2, np.float32)
        # Return to rest is looked for only where a point is farther from its rest place (carried by
        # the head) than re-anchoring reaches: nearer, re-anchoring corrects it by itself.
        f.rest_rows = np.repeat(np.linalg.norm(self.points - self._apply(self.x0, self._zpt), axis=1)
                                > self._reach_pt, K)
        f.rest_from = self.patch0[nh:][f.rest_rows]
        f.rest_z = self._zp[nh:][f.rest_rows]
        rest_guess = (self._apply(f.rest_from.astype(np.float64), f.rest_z) + shift).astype(np.float32)
        src = np.vstack([self.patch0, f.rest_from])
        m, stm, res = self._lk(self.g0, f.grey, src, np.vstack([q, rest_guess]), 1, residual=True)
        na = len(self.patch0)
        f.neutral, f.at_rest, f.residual = m[:na], m[na:], res
        # The backward check only where the match could be used: near the frame-to-frame estimate
        # (re-anchoring: about half the patches) or near the rest place (return to rest, checked
        # later with this frame's head; the guess here is the helpers' shift, hence the margin).
        cand = stm.copy()
        f.moved = np.linalg.norm(f.neutral - q, axis=1)          # the correction each match would make
        cand[:na] &= f.moved < self._reach
        cand[na:] &= np.linalg.norm(f.at_rest - rest_guess, axis=1) < 2.0 * self.tol
        mok = np.zeros(len(src), bool)
        c = np.flatnonzero(cand)
        if len(c):
            mb, stmb = self._lk(f.grey, self.g0, m[c], src[c], 1, extent=(m, src))
            mok[c] = stmb & (np.linalg.norm(mb - src[c], axis=1) < self.anchor_fb)
        f.neutral_ok, f.at_rest_ok = mok[:na], mok[na:]

    def _reanchor(self, f: "_Frame") -> None:
        """Replace each estimate by its neutral-frame match where that is good and close."""
        nh = self.n_helpers
        aok = f.neutral_ok
        # A lid's or mouth corner's far correction counts only where its match looks as much like
        # the first frame as the rigid face's do (with fewer than three helpers matched, none does).
        hm = aok[:nh]
        ref = np.median(f.residual[:nh][hm]) if hm.sum() >= 3 else -np.inf
        gi = self._gated
        aok[gi] &= (f.moved[gi] < self.near_max) | (f.residual[gi] < self.settings.anchor_residual * ref)
        f.at[aok] = f.neutral[aok]
        f.ok |= aok
        f.anchored = aok

    def _follow_head(self, f: "_Frame") -> None:
        """The head's motion since the last frame, composed onto the last estimate: a similarity, or an
        affine map where that explains ``affine_gain`` more of the rigid face's patches (a turn or a nod
        foreshortens the face; on a still head the extra freedom only fits noise); or, with ``head_model``
        "turning", a rigid face turning in 3D, each patch moving by its depth (:class:`_Head`,
        :func:`_fit_motion`). (Fitting neutral → now directly is unstable: after a while expressions leave
        few helpers consistent with one map, and RANSAC's pick jumps between frames: on the held-out FGNet
        frames 5–10% of the point-frames were lost that way with the turning face.)"""
        rows = self._head_rows[f.ok[self._head_rows]]
        if self.settings.head_model == "turning":
            if len(rows) >= 6:
                # The motion from where the last frame's patches were, drawn a little toward where the head's
                # map puts them (``head_pull``): a turn composed over thousands of frames otherwise walks off.
                k = self.settings.head_pull
                before = (1.0 - k) * f.before[rows] + k * f.head_before.apply(self.patch0[rows], self._zp[rows])
                new, _ = _fit_motion(f.head_before, self.patch0[rows], self._zp[rows],
                                     f.at[rows].astype(np.float64) - before, self.fb_max)
                if np.isfinite(new.L).all() and np.isfinite(new.b).all() and abs(np.linalg.det(new.L)) > 1e-9:
                    self._head = new
        elif len(rows) >= 3:
            cv2 = self._cv2
            a, b = f.before[rows], f.at[rows]
            D, sim = cv2.estimateAffinePartial2D(a, b, method=cv2.RANSAC, ransacReprojThreshold=self.fb_max)
            # A face turning out of the image plane is foreshortened: an affine map, where it explains
            # clearly more of the rigid face's motion than the similarity does.
            A, aff = cv2.estimateAffine2D(a, b, method=cv2.RANSAC, ransacReprojThreshold=self.fb_max)
            if A is not None and (D is None or aff.sum() > sim.sum() + self.settings.affine_gain * len(rows)):
                D = A
            if D is not None and np.all(np.isfinite(D)):
                self._head = f.head_before.composed(D)

    def _vote_points(self, f: "_Frame") -> None:
        """Each point: the median of its patches' votes through their offsets carried by the head."""
        n, K = P.N_POINTS, self.n_patches
        f.offsets = self.offsets @ self._head.A.T                       # (15, K, 2)
        f.flock = f.at[self.n_helpers:].reshape(n, K, 2).astype(np.float64)
        f.flock_ok = f.ok[self.n_helpers:].reshape(n, K)
        f.votes = f.flock - f.offsets
        f.est, f.conf = _vote(f.votes, f.flock_ok, self.points, self.tol)

    def _return_to_rest(self, f: "_Frame") -> None:
        """Where the neutral appearance is found again at a point's rest place (carried by the head),
        the point is there: this undoes drift larger than re-anchoring may correct."""
        n, K, tol = P.N_POINTS, self.n_patches, self.tol
        at_rest = self._apply(f.rest_from.astype(np.float64), f.rest_z)
        rok = np.zeros(n * K, bool)
        rok[f.rest_rows] = f.at_rest_ok & (np.linalg.norm(f.at_rest - at_rest, axis=1) < tol)
        rok = rok.reshape(n, K)
        r_all = np.zeros((n * K, 2))
        r_all[f.rest_rows] = f.at_rest
        rvotes = r_all.reshape(n, K, 2) - f.offsets
        back = np.flatnonzero(rok.mean(axis=1) >= self.settings.rest_share)
        if len(back):
            e_rest, _ = _vote(rvotes[back], rok[back], f.est[back], np.inf)
            far = np.linalg.norm(e_rest - f.est[back], axis=1) > tol
            for i, e_i in zip(back[far], e_rest[far]):
                f.est[i] = e_i
                f.flock[i] = e_i + f.offsets[i]
                f.flock_ok[i] = rok[i]
                f.votes[i] = rvotes[i]
                f.conf[i] = max(f.conf[i], rok[i].mean())

    def _measure_edges(self, f: "_Frame") -> None:
        """The lips' middles and the lids found again on the image (mechanism 5 of the module's docstring):
        each one's strip of the neutral frame matched up and down the face in this frame, aligned by
        the head, within its reach from its rest place (an upper lid's own rows, its skin and margin, too:
        closing, the lid covers the eye below its margin); an upper lid never below its lower lid."""
        cv2 = self._cv2
        head, zpt = self._head, self._zpt
        A = head.A
        turning = self.settings.head_model == "turning"
        f.edge_found = np.zeros(P.N_POINTS, bool)
        sc = self._edge_scale
        for i, (tmpls, hw, top, lo, hi, side, ref, keep_across, jump) in self._edges.items():
            tmpl = tmpls[0]
            # In canonical pixels from the point's rest place, which moves with a nearby rigid point (a
            # nod moves the eyes against the face's similarity, which helpers all over the face set).
            t = head.shift(zpt[i])
            if turning and i in self._vert:
                # The lids' rest places where the turning head's map has them: it carries a nod as the
                # face does, and an eye corner that slides (in a blink during a turn) takes them nowhere.
                rest = self.x0[i].copy()
            else:
                rest = self.x0[i] + head.unapply(f.est[ref], zpt[ref]) - self.x0[ref]
            u = (head.unapply(f.est[i], zpt[i]) - rest) / sc
            # Never outside its reach (flow that slipped onto the brow in a blink comes back).
            u[1] = min(max(u[1], lo), hi)
            f.est[i] = A @ (rest + sc * u) + t
            cx = u[0] if keep_across else min(max(int(round(u[0])), -side), side) if side else 0
            o = rest + sc * np.array([cx - hw - side, lo + top])           # the band's corner
            band = self._canonical(f.grey, A, t, o, (tmpl.shape[1] + 2 * side, tmpl.shape[0] + hi - lo))
            # The whole strip, or an upper lid's own rows: of the peaks of either that score within
            # edge_peak_margin of the best, the one nearest the estimate from flow (a short strip scores
            # high by chance more often; closing, the lid covers the eye below its margin, where the whole
            # strip matches nothing, or the crease above).
            # An upper lid over an eye that is plainly open is above the open eye's band, wherever its
            # strips match best below it (the lower lid's margin, seen across a turning head, matches an upper
            # lid's own rows as well as its closing does).
            below = self._open_below(f.grey, i, rest, cx, A, t) if i in self._open_bands else None
            best, peaks = -np.inf, []
            for tm in tmpls:
                S_t = cv2.matchTemplate(band, tm, cv2.TM_CCOEFF_NORMED)
                if below is not None:
                    S_t[max(below - lo + 1, 0):] = -np.inf
                jx_t = int(np.argmax(S_t.max(axis=0)))
                peaks.append((S_t, jx_t))
                b_t = float(S_t[:, jx_t].max())
                if np.isfinite(b_t):                                       # NaN (a flat band) never wins
                    best = max(best, b_t)
            if best < self.settings.edge_min_score:
                continue
            near = []                   # (distance from the estimate, −score, row, which strip)
            for j, (S_t, jx_t) in enumerate(peaks):
                s_t = S_t[:, jx_t]
                pk = s_t >= best - self.settings.edge_peak_margin
                pk[1:] &= s_t[1:] >= s_t[:-1]
                pk[:-1] &= s_t[:-1] >= s_t[1:]
                near += [(abs(lo + q - u[1]), -float(s_t[q]), int(q), j) for q in np.flatnonzero(pk)]
            if not near:                # the best row beside a flat (NaN) one: no peak to take
                continue
            _, _, k, j = min(near)
            S, jx = peaks[j]
            s = S[:, jx]
            dy = _parabola(s, k)
            if abs(lo + k + dy - u[1]) > jump:          # another feature that looks like the lip's strip
                continue
            dx = _parabola(S[k], jx) if side else 0.0
            e_i = A @ (o + sc * np.array([hw + jx + dx, -top + k + dy])) + t
            f.est[i] = e_i
            f.flock[i] = e_i + f.offsets[i]
            f.flock_ok[i] = True
            f.votes[i] = e_i
            f.conf[i] = max(f.conf[i], best)
            f.edge_found[i] = True
        # A lower lid is never above its upper lid: where they cross, the upper lid has come down onto the
        # lower (a blink is the upper lid's: in the scans' eyeBlink the lower lid rises a seventh as far),
        # which stays where its own evidence put it.
        for up, low in self._lid_pairs:
            uu, ul = head.unapply(f.est[[up, low]], zpt[[up, low]])
            if ul[1] < uu[1]:
                uu[1] = ul[1]
                f.est[up] = head.apply(uu, zpt[up])

    def _canonical(self, grey, A, t, corner, size):
        """The part of ``grey`` at the edge search's canonical scale (``EDGE_EYE_PX``) whose top-left corner
        is ``corner`` (neutral-frame pixels), seen through the head's map ``A`` and shift ``t``; ``size``
        (width, height) in canonical pixels. The strips' templates (``A`` the identity, on the neutral
        frame) and the bands they are looked for in are cut the same way."""
        cv2 = self._cv2
        M = np.hstack([A * self._edge_scale, (A @ corner + t)[:, None]])
        return cv2.warpAffine(grey, M, size, flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_REPLICATE)

    def _open_below(self, grey, i, rest, cx, A, t) -> int | None:
        """The middle of the open eye below the upper lid ``i`` (its band's middle row, canonical pixels from
        the lid's rest place) if the neutral frame's eye is seen there (matched within ``OPEN_SEARCH``
        at ``open_eye_min`` or better); None if it is not (the lid may be closing)."""
        band0, b0, rx, r = self._open_bands[i]
        hw = band0.shape[1] // 2
        area = self._canonical(grey, A, t, rest + self._edge_scale * np.array([cx - hw - rx, b0 - r]),
                               (band0.shape[1] + 2 * rx, band0.shape[0] + 2 * r))
        S = self._cv2.matchTemplate(area, band0, self._cv2.TM_CCOEFF_NORMED)
        if not np.isfinite(S).all() or S.max() < self.settings.open_eye_min:
            return None
        k = int(np.unravel_index(np.argmax(S), S.shape)[0])
        return b0 - r + k + band0.shape[0] // 2

    def _constrain(self, f: "_Frame") -> None:
        """Lost points where too few patches agree (put at the head's prediction), the lower lip on the
        mouth's midline, the lids at their neutral place across the face, points off the image lost."""
        est, conf = f.est, f.conf
        lost = conf < self.settings.lost_below
        pred = self._apply(self._aligned, self._zpt)
        est[lost] = pred[lost]
        # The lips' middles stay on the mouth's midline (the lips' texture lets them slide sideways): the
        # lower lip on it, the upper lip within the scans' reach of it (SCAN_ACROSS; it has flow's place
        # there), the midline as far along the corners' line as at rest, and as much farther as the head
        # turns (the nose tip's share along the eye corners' line) and the lip lies nearer the camera.
        right, left, eye_r, eye_l = self._midline_points
        if not (lost[right] or lost[left]):
            ax, eye = est[left] - est[right], est[eye_l] - est[eye_r]
            turn = 0.0 if lost[[eye_r, eye_l, P.NOSE]].any() else \
                (est[P.NOSE] - est[eye_r]) @ eye / (eye @ eye) - self._nose_along
            for lip, along, per_turn, reach in self._lip_middles:
                mid = along + per_turn * turn
                band = reach * np.linalg.norm(eye) / np.linalg.norm(ax)
                at = (est[lip] - est[right]) @ ax / (ax @ ax)
                est[lip] += (min(max(at, mid - band), mid + band) - at) * ax
        # The lids move up and down the face: in head-aligned coordinates they keep their neutral x.
        vert = self._vert[~f.edge_found[self._vert]]
        u = self._head.unapply(est[vert], self._zpt[vert])
        u[:, 0] = self.x0[vert, 0]
        est[vert] = self._apply(u, self._zpt[vert])
        h, w = self.shape
        inside = (est[:, 0] >= 0) & (est[:, 0] <= w - 1) & (est[:, 1] >= 0) & (est[:, 1] <= h - 1)
        lost |= ~inside
        conf[~inside] = 0.0
        good = ~lost
        self._aligned[good] = self._head.unapply(est[good], self._zpt[good])
        f.lost = lost

    def _check_shape(self, f: "_Frame") -> None:
        """A point the face's shape cannot explain (:mod:`.shape`: farther than ``shape_miss`` from the
        robust fit of the scans' expressions to all the points) has slid off its feature: it is reported
        where the shape has it. The tracker's own state is left as it is (a correction of a point that
        was right would otherwise be carried on by the flow), so the report follows the image again as
        soon as the point's patches agree with the face. A lost point of any kind is reported where the
        shape has it too (on rendered heads turning ±25°, bench/bench_turn.py, the median NME per face
        0.067–0.085 with lost points at the head's prediction, 0.046–0.053 at the shape's)."""
        f.report, f.report_conf = f.est.copy(), f.conf.copy()
        tau = self.settings.shape_miss
        if not tau:
            return
        fitted, miss = self._shape.fit(f.est, np.where(f.lost, 0.0, 1.0), follow=self.settings.shape_follow)
        off = ~f.lost & (miss > tau) & self._told
        f.report[off] = fitted[off]
        f.report_conf[off] = np.minimum(f.conf[off], 0.5)
        # A lost point is reported where the shape has it given the others (the fit ran: enough of them),
        # not where the head's map carries its last place: a turn out of the image plane bends that map
        # most where the face is farthest from its middle, the mouth and brow corners it loses first.
        if f.lost.any() and np.isfinite(miss[~f.lost]).all():
            f.report[f.lost] = fitted[f.lost]

    def _reseed(self, f: "_Frame") -> None:
        """The patches for the next frame: those that did not vote (or voted far off) re-seeded on their
        point, a lost point's carried by the head, failed helpers put back by the head."""
        nh, n, K = self.n_helpers, P.N_POINTS, self.n_patches
        est, flock, lost, q = f.est, f.flock, f.lost, f.at
        A = self._head.A
        far = ~f.flock_ok | (np.linalg.norm(f.votes - est[:, None, :], axis=2) > self.tol)
        flock[far] = (est[:, None, :] + f.offsets)[far]
        # A lost point's patches are not re-seeded on the prediction (a poor head estimate would
        # then be locked in): they stay where they were, carried by this frame's head motion.
        if lost.any():
            prev = f.before[nh:].reshape(n, K, 2)[lost].astype(np.float64).reshape(-1, 2)
            z = self._zp[nh:].reshape(n, K)[lost].reshape(-1)
            flock[lost] = self._apply(f.head_before.unapply(prev, z), z).reshape(-1, K, 2)
        q[nh:] = flock.reshape(-1, 2)
        hbad = ~f.ok[:nh]
        q[:nh][hbad] = self._apply(self.patch0[:nh][hbad].astype(np.float64), self._zp[:nh][hbad])
        self._cur = q.astype(np.float32)
        self._prev = f.grey
        self.points = est


class _Head:
    """The head's map from the neutral frame to the current one, for a neutral point at ``p`` on the
    neutral frame and ``z`` toward the camera: ``x = L·p + b + z·m``, i.e. ``x = M·(p − centre, z) + t``
    with ``M = [L | m]`` and ``t`` where the centre goes (an affine camera's view of the face).

    Two ways to move it (``TrackerSettings.head_model``): by a map of the image plane (a similarity, or
    an affine map: ``m`` stays as it is, 0 from the start, so depth changes nothing), or by a turn of the
    rigid face, ``M → e^σ·M·Rot(ω)``, which moves each point by how near the camera it lies (a turn
    carries the nose tip farther across the image than the eye corners). ``A`` maps offsets on the face
    at one depth; ``shift(z)`` is the translation of the points at depth ``z`` (working pixels, toward
    the camera positive)."""

    __slots__ = ("L", "b", "m", "centre")

    def __init__(self, centre, L=None, b=None, m=None):
        self.centre = np.asarray(centre, dtype=np.float64)
        self.L = np.eye(2) if L is None else L
        self.b = np.zeros(2) if b is None else np.asarray(b, dtype=np.float64)
        self.m = np.zeros(2) if m is None else np.asarray(m, dtype=np.float64)

    @property
    def A(self) -> np.ndarray:
        return self.L

    def shift(self, z) -> np.ndarray:
        """The translation of the points at depths ``z`` ((N,) → (N, 2); a number → (2,))."""
        return self.b + np.multiply.outer(np.asarray(z, dtype=np.float64), self.m)

    def apply(self, pts, z) -> np.ndarray:
        return np.asarray(pts, dtype=np.float64) @ self.L.T + self.shift(z)

    def unapply(self, x, z) -> np.ndarray:
        """Where on the neutral frame the points at ``x``, of depths ``z``, were."""
        return (np.asarray(x, dtype=np.float64) - self.shift(z)) @ np.linalg.inv(self.L).T

    def composed(self, D) -> "_Head":
        """The map after a motion ``D`` (2, 3) of the image plane."""
        return _Head(self.centre, D[:, :2] @ self.L, D[:, :2] @ self.b + D[:, 2], D[:, :2] @ self.m)

    def turned(self, omega, sigma, tau) -> "_Head":
        """The map after a small turn ``omega`` (rotation vector, the face's own axes) about the centre, a
        scale change by ``exp(sigma)`` and a shift ``tau`` of the image (the rigid face's motion)."""
        M = np.exp(sigma) * np.c_[self.L, self.m] @ axis_angle(omega)
        t = self.b + self.L @ self.centre + tau                    # where the centre goes
        L = M[:, :2]
        return _Head(self.centre, L, t - L @ self.centre, M[:, 2])

    @classmethod
    def from_similarity(cls, centre, D) -> "_Head":
        """The map that a similarity of the image plane ``D`` (2, 3) is: a turn about the view axis."""
        return cls(centre, D[:, :2].copy(), D[:, 2].copy())


@lru_cache(maxsize=256)
def _minimal_sets(n: int, m: int, tries: int) -> np.ndarray:
    """(tries, m) RANSAC's minimal sets of ``m`` of ``n`` patches: the same for every frame with as many
    patches (the same frame, the same answer; drawn once, not every frame)."""
    rng = np.random.default_rng(n)
    sets = np.array([rng.choice(n, m, replace=False) for _ in range(tries)])
    sets.setflags(write=False)
    return sets


def _fit_motion(head: _Head, X2, z, flow, scale_px: float, tries: int = 64):
    """The head's motion in one frame from patches on the rigid face: their neutral places ``X2`` (N, 2)
    and depths ``z`` (N,), and how far each moved since the last frame (``flow``, N × 2) against where
    ``head`` maps them. A small motion is nearly linear in its parameters (a turn, a scale change, a
    shift), so it is found by RANSAC over minimal sets of patches of the linear model (a patch on skin
    that an expression moves is out), then fitted to those within ``scale_px`` of the best by
    Gauss–Newton. Returns the new map and which patches it explains."""
    target = head.apply(X2, z) + np.asarray(flow, dtype=np.float64)

    X = np.c_[np.asarray(X2, dtype=np.float64) - head.centre, z]          # (N, 3) about the centre

    def jacobian(h):
        M = np.c_[h.L, h.m]
        Xx = np.zeros((len(X), 3, 3))                          # [X]×, so that ω × X = −[X]× ω
        Xx[:, 0, 1], Xx[:, 0, 2], Xx[:, 1, 2] = -X[:, 2], X[:, 1], -X[:, 0]
        Xx -= Xx.transpose(0, 2, 1)
        J = np.zeros((len(X), 2, 6))
        J[:, :, :3] = -np.einsum("ij,njk->nik", M, Xx)
        J[:, :, 3] = X @ M.T
        J[:, 0, 4] = J[:, 1, 5] = 1.0
        return J

    def step(h, delta):
        return h.turned(delta[:3], delta[3], delta[4:])

    J = jacobian(head)
    b = target - head.apply(X2, z)
    n, m = len(b), 3                                          # patches, patches in a minimal set
    sets = _minimal_sets(n, m, tries)
    Js = J[sets].reshape(tries, 2 * m, 6)
    bs = b[sets].reshape(tries, 2 * m)
    Jt = Js.transpose(0, 2, 1)
    ok = np.abs(np.linalg.det(Jt @ Js)) > 1e-9
    deltas = np.zeros((tries, 6))
    if ok.any():
        deltas[ok] = np.linalg.solve(Jt[ok] @ Js[ok], Jt[ok] @ bs[ok][..., None])[..., 0]
    resid = np.linalg.norm(b[None] - np.einsum("nkc,tc->tnk", J, deltas), axis=2)     # (tries, n)
    inl = (resid < scale_px) & ok[:, None]
    best = inl[np.argmax(inl.sum(axis=1))]
    if best.sum() < m + 1:
        best = np.ones(n, bool)
    new = head
    for _ in range(3):                         # Gauss–Newton on the inliers, which are then taken again
        r = target - new.apply(X2, z)
        Jn = jacobian(new)
        delta = np.linalg.lstsq(Jn[best].reshape(-1, 6), r[best].reshape(-1), rcond=None)[0]
        new = step(new, delta)
        near = np.linalg.norm(target - new.apply(X2, z), axis=1) < scale_px
        if near.sum() >= m + 1:
            best = near
    return new, best


@dataclass(frozen=True)
class _EdgeSpec:
    """How one point's edge is found again on the image. Lengths in eye distances E, down the face positive.

    ``half_width``, ``top``, ``bottom``: the strip of the neutral frame matched (rows from the point);
    ``ref``: the rigid point whose motion carries the rest place (a nod moves the eyes and the mouth
    against the similarity that helpers all over the face set); ``side``: how far it is also looked for
    across the face; ``closes_onto``: the lower lid an upper lid closes down onto in a blink;
    ``closed_bottom``: the strip's rows down to this are matched too, their peaks beside the whole strip's
    (an upper lid's skin and margin: closing, it covers the iris and sclera below its margin, which the
    whole strip holds, and the open lid's strip then matches nothing, or the crease above);
    ``keep_across``: the strip is matched where flow puts the point across the face (and the point stays
    there), not at its rest place's.
    """

    half_width: float
    top: float
    bottom: float
    ref: str
    side: float = 0.0
    closes_onto: str | None = None
    closed_bottom: float | None = None
    keep_across: bool = False


_EDGE_SPECS = {
    # The lower lip's outer edge is faint; the chin below it (the lip-chin fold and the chin) moves with
    # it as one piece when the jaw opens, and is what is matched.
    "P2": _EdgeSpec(0.20, 0.03, 0.35, "N"),
    # The upper lip's border: the skin above it and the lip's top, not down to the slit (an opening mouth
    # changes what lies below the lip). It keeps the place across the face that flow gives it.
    "P1": _EdgeSpec(0.15, -0.10, 0.03, "N", keep_across=True),
    "P5": _EdgeSpec(0.05, -0.03, 0.03, "P9", 0.02, "P7", 0.0),
    "P6": _EdgeSpec(0.05, -0.03, 0.03, "P10", 0.02, "P8", 0.0),
    "P7": _EdgeSpec(0.05, -0.03, 0.03, "P9", 0.02),
    "P8": _EdgeSpec(0.05, -0.03, 0.03, "P10", 0.02),
}

SCAN_REACH = {"P1": (0.068, 0.062), "P2": (0.104, 0.393), "P5": (0.035, 0.087), "P6": (0.035, 0.087),
              "P7": (0.021, 0.021), "P8": (0.021, 0.021)}
"""How far each edge point moves up and down the face, in eye distances, over the 53 expression scans of
ICT-FaceKit (MIT; light-stage scans of real faces): the reach of its edge search.
``scripts/derive_scan_reach.py`` computes it; tests/core/test_scan_reach.py checks this table against it."""

SCAN_ACROSS = {"P1": 0.07}
"""How far the upper lip's middle moves across the mouth from its place between the corners (eye distances)
over the same scans (``mouthLeft``/``Right``, which slide the lips across the teeth, the farthest): the
room it keeps about the mouth's midline. ``scripts/derive_scan_reach.py`` computes it too."""

OPEN_BAND = (0.5, 0.9)
"""The open eye's band below an upper lid, as shares of the neutral frame's lid opening down from its
margin (the part that a closing lid covers last)."""
OPEN_SEARCH = (0.04, 0.02)
"""How far (eye distances) the open eye's band is looked for about where the head puts it, across the face
and up and down."""

EDGE_EYE_PX = 160.0
"""The canonical scale of the edge search (eye distance in pixels): every frame size runs the same search."""


def _depth_field(x0: np.ndarray, z: np.ndarray):
    """Depth toward the camera over the face seen on the neutral frame: a real face's surface
    (ICT-FaceKit's mean face, ``mesh_landmarks.TEMPLATE_FILE``) laid onto the points ``x0`` (15, 2, image
    pixels, y down) by a similarity, its depths then tilted and shifted by the plane that best takes them
    to the points' own ``z`` (15,). Returns positions (N, 2) → depths (N,), the nearest surface point's
    outside the surface."""
    from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

    from .mesh_landmarks import TEMPLATE_FILE

    with np.load(TEMPLATE_FILE) as tz:
        surf, marks = tz["points"].astype(np.float64), tz["landmarks"][:P.N_POINTS].astype(np.float64)
    src = marks[:, :2] * (1.0, -1.0)
    sm, dm = src.mean(axis=0), x0.mean(axis=0)
    a, b = src - sm, x0 - dm
    U, S, Vt = np.linalg.svd(b.T @ a)
    Rm = U @ np.diag([1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    k = S.sum() / (a ** 2).sum()
    where = (surf[:, :2] * (1.0, -1.0) - sm) @ Rm.T * k + dm
    zs = surf[:, 2] * k
    lin, near = LinearNDInterpolator(where, zs), NearestNDInterpolator(where, zs)

    def raw(q):
        v = lin(q)
        bad = ~np.isfinite(v)
        if bad.any():
            v[bad] = near(q[bad])
        return v

    plane = np.linalg.lstsq(np.c_[np.ones(len(x0)), x0], z - raw(x0), rcond=None)[0]
    return lambda q: raw(q) + np.c_[np.ones(len(q)), q] @ plane


def _parabola(s, k):
    """Sub-sample offset of the peak of ``s`` at ``k`` (a parabola through it and its neighbours)."""
    if 0 < k < len(s) - 1 and np.isfinite(s[k - 1]) and np.isfinite(s[k + 1]):
        den = s[k - 1] - 2 * s[k] + s[k + 1]
        if den < 0:
            return float(0.5 * (s[k - 1] - s[k + 1]) / den)
    return 0.0


def _flat(img: np.ndarray, below: float) -> bool:
    """Whether an image carries no picture (its grey levels' standard deviation is below ``below``), read
    on every fourth pixel of every fourth row: a picture's spread shows there as well, at a sixteenth of
    the cost of reading every pixel, every frame."""
    import cv2

    return float(cv2.meanStdDev(np.ascontiguousarray(img[::4, ::4]))[1].mean()) < below


def _vote(votes: np.ndarray, ok: np.ndarray, fallback: np.ndarray, tol: float):
    """Each point's position from its patches' votes: ``(points, confidence)``.

    ``votes`` (n, K, 2) and ``ok`` (n, K): the median of a point's passing votes (where at least two
    pass; else ``fallback``), and the share of its K votes within ``tol`` of that median.
    """
    cnt = ok.sum(axis=1)
    have = cnt >= 2
    med = np.zeros_like(fallback, dtype=np.float64)
    if have.any():
        # The median of each point's passing votes: sorted with the others last (NaN), the middle one or
        # two of the ``cnt`` that pass (np.nanmedian's result, which on arrays this small goes through
        # numpy's slow masked arrays).
        srt = np.sort(np.where(ok[have][..., None], votes[have], np.nan), axis=1)
        n, rows = cnt[have], np.arange(int(have.sum()))
        med[have] = 0.5 * (srt[rows, (n - 1) // 2] + srt[rows, n // 2])
    est = np.where(have[:, None], med, fallback)
    near = ok & (np.linalg.norm(votes - est[:, None, :], axis=2) <= tol)
    conf = np.where(have, near.mean(axis=1), 0.0)
    return est, conf


def _grey(img: np.ndarray) -> np.ndarray:
    import cv2

    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    return np.ascontiguousarray(img, dtype=np.uint8)


@dataclass
class TrackResult:
    """The track of a clip.

    Attributes
    ----------
    frames : (F,) int
        0-based clip frame indices.
    points : (F, 15, 2) float64
        Full-size image pixels; where ``lost`` a prediction (the face's shape, or the head's motion; see
        :meth:`points_or_nan`).
    confidence : (F, 15) float64
    lost : (F, 15) bool
    bad_frames : list of int
        Frames that failed to decode or carried no image.
    reduction : int
        The decode reduction used (1 = full size).
    seconds : float
        Wall time, decode included.
    face_away : (F,) bool, optional
        Frames with no face in view.
    """

    frames: np.ndarray
    points: np.ndarray
    confidence: np.ndarray
    lost: np.ndarray
    bad_frames: list = field(default_factory=list)
    reduction: int = 1
    seconds: float = 0.0
    face_away: np.ndarray | None = None

    def points_or_nan(self) -> np.ndarray:
        """``points`` with NaN where lost: what :func:`.curves.compute_curves` bridges."""
        out = self.points.copy()
        out[self.lost] = np.nan
        return out

    @property
    def lost_share(self) -> float:
        return float(self.lost.mean()) if self.lost.size else 0.0

    def summary(self, with_bad: bool = True) -> str:
        f = len(self.frames)
        s = f"{f} frames, {100 * self.lost_share:.1f}% of point-frames lost"
        if self.bad_frames and with_bad:
            s += f", {len(self.bad_frames)} unreadable/blank frame(s) (first: {self.bad_frames[0]})"
        if self.seconds > 0:
            s += f", {f / self.seconds:.0f} fps"
        return s


def track_frames(frames: Iterable[tuple[int, np.ndarray | None]], init_points, scale: float = 1.0,
                 hints: dict | None = None, settings: TrackerSettings = TrackerSettings(),
                 mirrored: bool = False) -> Iterator[tuple[int, FrameTrack]]:
    """Track through a stream of ``(index, grey)`` frames; the first frame is the initialisation frame.

    Parameters
    ----------
    frames : iterable of (int, (H, W) uint8 or None)
        E.g. :meth:`.video.VideoSource.frames`.
    init_points : (15, 2)
        Points on the first frame, full-size pixels.
    scale : float
        Working pixels per full-size pixel (1 / the decode reduction).
    hints : dict int → (15, 2), optional
        Hand-placed positions (full-size pixels, NaN where none) that are truth on their frames.
    mirrored : bool
        Mirrored (selfie) footage, for finding the face again after it was out of view.

    Yields
    ------
    (index, FrameTrack)
        Points in full-size pixels.

    Closing the generator (or reaching the end, or an error) closes ``frames`` too.
    """
    hints = hints or {}
    it = iter(frames)
    try:
        yield from _track(it, init_points, scale, hints, settings, mirrored)
    finally:
        close = getattr(it, "close", None)        # e.g. stop a read-ahead thread
        if close is not None:
            close()


def _find_again(img, mirrored: bool):
    """Points of a face found afresh on ``img`` (working pixels), or None."""
    from .detect import NoFaceError, check_upright, detect_points

    try:
        det = detect_points(img, mirrored=mirrored)
    except NoFaceError:
        return None
    return None if check_upright(det.points, mirrored) else det.points


SEARCH_EVERY = 5
"""A clip that opens on no face is looked at for one on every this many frames (0.2 s at 25 fps; a face
detection costs far more than reading a frame, and a clip with no face at all is read to its end before
it is refused), and on every frame with markers."""

SETTLED = 0.02
"""A frame's exposure has settled where its mean grey differs from the last frame's by less than this share.
The tracker matches every frame against its first frame's appearance, so a start on a frame of a fade-in
would hold a face darker than the rest of the clip, which then matches nowhere (the README says what that
did to a fade-in from black)."""

SETTLE_FRAMES = 50
"""Frames a start waits at most for the exposure to settle (then it starts where it is)."""


class StartSearch:
    """The first frame of a clip where tracking can start, for a clip whose first frame shows no face
    (black, a fade-in, a title card, a person not yet in view): one with the user's markers on all fifteen
    points, or one that shows the face, once the picture's exposure holds (:data:`SETTLED`; the points
    without a marker there placed by the detector given those with one).

    Works one frame per :meth:`step`, so that a caller can show progress and stop it.

    Parameters
    ----------
    frames : iterable of (int, (H, W, 3) uint8 BGR or None)
        The frames after the first, full size (:meth:`.video.VideoSource.frames` with ``colour=True``).
    hints : dict int → (15, 2), optional
        Hand-placed positions (full-size pixels, NaN where none).
    mirrored : bool

    Attributes
    ----------
    found : (index, points (15, 2), notes list of str, auto list of point ids) or None
        Where tracking starts, the points there, what the detector said, the points it placed.
    looked : int
        Frames read so far.
    done : bool
        The search is over (``found`` is None: the clip ended with no face).
    """

    def __init__(self, frames, hints=None, mirrored: bool = False):
        self._it = iter(frames)
        self._hints = hints or {}
        self._mirrored = mirrored
        self._seen = None            # (index, points, notes, auto) of the first frame that showed the face
        self._grey = None            # the last frame's mean grey
        self.found = None
        self.looked = 0
        self.done = False

    def _try(self, i, img):
        from .detect import NoFaceError, check_upright, detect_points, has_face

        known = self._hints.get(i)
        if known is not None and np.isfinite(known).all():
            return i, np.array(known, dtype=np.float64), [], []
        if img is None or (known is None and not has_face(img)):
            return None
        try:
            det = detect_points(img, mirrored=self._mirrored, known=known)
        except NoFaceError:
            return None
        if check_upright(det.points, self._mirrored):
            return None
        auto = ~np.isfinite(known).all(axis=1) if known is not None else np.ones(P.N_POINTS, bool)
        return i, det.points, det.notes, [P.POINTS[k].id for k in np.flatnonzero(auto)]

    def step(self) -> bool:
        """Look at the next frame; True when the search is over (:attr:`found` set, or the clip ended)."""
        if self.done:
            return True
        try:
            i, img = next(self._it)
        except StopIteration:
            self.found, self.done = self._seen, True         # still settling at the end: start where it was seen
            return True
        self.looked += 1
        grey = None if img is None else float(img.mean())
        if i in self._hints and np.isfinite(self._hints[i]).all():
            self.found, self.done = self._try(i, img), True   # the user's markers: start there
            return True
        last = self._grey
        settled = grey is not None and last is not None and abs(grey - last) <= SETTLED * max(last, 1.0)
        self._grey = grey
        if self._seen is None:
            if (self.looked - 1) % SEARCH_EVERY and i not in self._hints:
                return False
            self._seen = self._try(i, img)
            if self._seen is None or not settled:
                return False
            self.found = self._seen
        elif settled or i - self._seen[0] >= SETTLE_FRAMES:
            self.found = self._try(i, img)
            if self.found is None:       # the face went again while the exposure moved: look on
                self._seen = None
                return False
        else:
            return False
        self.done = True
        return True

    def close(self) -> None:
        close = getattr(self._it, "close", None)
        if close is not None:
            close()


def _track(it, init_points, scale, hints, settings, mirrored=False):
    try:
        i0, first = next(it)
    except StopIteration:
        raise ValueError("the clip holds no frames in the range asked for") from None
    if first is None:
        raise ValueError(f"the initialisation frame {i0} cannot be decoded")
    x0 = _check_points(init_points, "init_points")
    tracker = FaceTracker(first, x0 * scale, settings)
    if i0 in hints:
        tracker.hint(np.asarray(hints[i0], dtype=np.float64) * scale)
    yield i0, FrameTrack(tracker.points / scale, np.ones(P.N_POINTS), np.zeros(P.N_POINTS, bool))
    away = False
    since = 0
    n = P.N_POINTS
    for i, img in it:
        ft = tracker.step(img)
        if not ft.bad_frame:
            if away:
                since += 1
                if since % settings.redetect_every == 0:
                    found = _find_again(img, mirrored)
                    if found is not None and tracker.reacquire(img, found):
                        ft = FrameTrack(tracker.points.copy(), np.full(n, 0.5), np.zeros(n, bool))
                        away = False
            elif ft.lost.mean() >= settings.away_lost:
                away, since = True, 0
        if away:
            ft.lost[:] = True
            ft.confidence[:] = 0.0
            ft.face_away = True
        if i in hints:
            h = np.asarray(hints[i], dtype=np.float64)
            tracker.hint(h * scale)
            have = np.isfinite(h).all(axis=1)
            ft.points[have] = h[have] * scale
            ft.confidence[have] = 1.0
            ft.lost[have] = False
            if have.all():                      # the user placed the whole face here: it is in view
                away = ft.face_away = False
        ft.points = ft.points / scale
        yield i, ft


def track_clip(source, init_points, start: int = 0, stop: int | None = None, hints: dict | None = None,
               settings: TrackerSettings = TrackerSettings(),
               progress: Callable[[int, int], None] | None = None,
               should_stop: Callable[[], bool] | None = None) -> TrackResult:
    """Track a whole range of a :class:`.video.VideoSource` (streamed) into a :class:`TrackResult`.

    ``progress(done, total)`` is called after each frame; when ``should_stop()`` returns True the
    tracking stops between frames with :class:`TrackingCancelled`.
    """
    x0 = _check_points(init_points, "init_points")
    n = source.info.n_frames
    stop = n if stop is None else min(stop, n)
    if stop - start < 2:
        raise ValueError(f"the range {start}…{stop - 1} holds fewer than 2 frames; tracking needs the "
                         "initialisation frame and at least one more")
    e = float(np.linalg.norm(x0[P.index_of("P9")] - x0[P.index_of("P10")]))
    r = work_reduction(e, settings)
    total = stop - start
    frames = np.empty(total, int)
    pts = np.full((total, P.N_POINTS, 2), np.nan)
    conf = np.zeros((total, P.N_POINTS))
    lost = np.ones((total, P.N_POINTS), bool)
    away = np.zeros(total, bool)
    bad = []
    t0 = time.perf_counter()
    k = 0
    stream = track_frames(read_ahead(source.frames(start, stop, reduce=r)), x0, 1.0 / r, hints, settings)
    try:
        for k, (i, ft) in enumerate(stream):
            frames[k], pts[k], conf[k], lost[k], away[k] = i, ft.points, ft.confidence, ft.lost, ft.face_away
            if ft.bad_frame:
                bad.append(int(i))
            if progress is not None:
                progress(k + 1, total)
            if should_stop is not None and should_stop():
                raise TrackingCancelled(f"tracking stopped by the user at frame {i}")
    finally:
        stream.close()
    k += 1
    return TrackResult(frames[:k], pts[:k], conf[:k], lost[:k], bad, r, time.perf_counter() - t0, away[:k])
