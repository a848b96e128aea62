"""3D facial landmarks of a face mesh and the face frame they define.

The landmarks are the 3D counterparts of the fifteen feature points (same ids, SPEC §1) plus the jaw
pivot and the two eyeball centres. From them comes the *face frame*, in which the rig definition
(:mod:`facedrive_addon.core.rigdef`) is written, so one definition fits any face mesh:

- u: across the face, toward the subject's left (from P10 to P9);
- v: up (from the mouth toward the eyes, orthogonal to u);
- w: out of the face (u × v), toward a camera that looks at the face;
- unit length: E, the distance between the eye outer corners P9 and P10.

In Blender's convention for a character facing −Y (front view), u = +X, v = +Z, w = −Y.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import points as P

__all__ = ["LANDMARK_IDS", "EXTRA_LANDMARKS", "FaceFrame", "check_landmarks", "face_frame", "suggest_landmarks"]

EXTRA_LANDMARKS = ("JAW", "EYE_L", "EYE_R")
"""Landmarks beyond the feature points: jaw pivot, left and right eyeball centres."""
LANDMARK_IDS = P.POINT_IDS + EXTRA_LANDMARKS
LANDMARK_NAMES = {**{p.id: p.name for p in P.POINTS},
                  "JAW": "jaw pivot", "EYE_L": "eyeball centre L", "EYE_R": "eyeball centre R"}


@dataclass(frozen=True)
class FaceFrame:
    """An orthonormal frame on the face, and its unit of length.

    Attributes
    ----------
    origin : (3,) float
        The nose tip N.
    axes : (3, 3) float
        Rows u, v, w (across to the subject's left, up, out of the face), object space.
    unit : float
        E = |P9 − P10|, object units.
    """

    origin: np.ndarray
    axes: np.ndarray
    unit: float

    def to_face(self, p) -> np.ndarray:
        """Object space → face coordinates in units of E; (..., 3)."""
        return (np.asarray(p, dtype=np.float64) - self.origin) @ self.axes.T / self.unit

    def to_object(self, q) -> np.ndarray:
        """Face coordinates (units of E) → object space; (..., 3)."""
        return np.asarray(q, dtype=np.float64) * self.unit @ self.axes + self.origin

    def direction(self, d) -> np.ndarray:
        """A face-frame direction → object space (not scaled)."""
        return np.asarray(d, dtype=np.float64) @ self.axes


def check_landmarks(landmarks: dict, need=LANDMARK_IDS) -> dict[str, np.ndarray]:
    """Validate a landmark dictionary ``{id: (3,) position}``.

    Returns the landmarks as float64 arrays. Raises ``ValueError`` that names every missing or
    non-finite landmark, or the first impossible arrangement found (mouth above the eyes, zero eye
    distance, left and right swapped, …).
    """
    missing = [k for k in need if k not in landmarks]
    if missing:
        names = ", ".join(f"{k} ({LANDMARK_NAMES[k]})" for k in missing)
        raise ValueError(f"missing landmarks: {names}")
    out = {}
    bad = []
    for k in need:
        a = np.asarray(landmarks[k], dtype=np.float64)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            bad.append(k)
        out[k] = a
    if bad:
        raise ValueError(f"landmarks that are not finite 3D positions: {', '.join(bad)}")
    frame = face_frame(out)
    q = {k: frame.to_face(v) for k, v in out.items()}
    eyes_v = 0.5 * (q["P9"][1] + q["P10"][1])
    mouth_v = 0.25 * (q["P1"][1] + q["P2"][1] + q["P3"][1] + q["P4"][1])
    problems = []
    if not (q["P11"][1] > q["P9"][1] - 0.05 and q["P12"][1] > q["P10"][1] - 0.05):
        problems.append("the brows are not above the eyes (or the mouth is above the eyes)")
    if not (mouth_v < q["N"][1] < eyes_v):
        problems.append("the nose tip is not between the mouth and the eyes")
    if not q["P1"][1] > q["P2"][1] - 1e-6:
        problems.append("the upper lip P1 is below the lower lip P2")
    if not (q["P5"][1] >= q["P7"][1] - 1e-6 and q["P6"][1] >= q["P8"][1] - 1e-6):
        problems.append("an upper eyelid is below its lower eyelid")
    if not (q["P3"][0] > q["P4"][0] and q["P11"][0] > q["P12"][0] and q["P13"][0] > q["P14"][0]):
        problems.append("left and right landmarks are swapped (a left point lies on the subject's right)")
    if q["N"][2] <= max(q["P9"][2], q["P10"][2]):
        problems.append("the nose tip is not in front of the eye corners: left and right may be swapped")
    if np.linalg.norm(out["P3"] - out["P4"]) < 1e-3 * frame.unit:
        problems.append("the mouth corners P3 and P4 coincide")
    if problems:
        raise ValueError("impossible landmark positions: " + "; ".join(problems))
    return out


def face_frame(landmarks: dict) -> FaceFrame:
    """The face frame of a landmark set (see the module docstring).

    Raises
    ------
    ValueError
        Zero eye distance, or mouth and eyes at the same height.
    """
    p9, p10 = (np.asarray(landmarks[k], dtype=np.float64) for k in ("P9", "P10"))
    e = p9 - p10
    unit = float(np.linalg.norm(e))
    if not unit > 1e-9:
        raise ValueError("zero eye distance: the eye outer corners P9 and P10 coincide")
    u = e / unit
    mouth = np.mean([np.asarray(landmarks[k], dtype=np.float64) for k in ("P1", "P2", "P3", "P4")], axis=0)
    up = 0.5 * (p9 + p10) - mouth
    up = up - (up @ u) * u
    if np.linalg.norm(up) < 1e-3 * unit:
        raise ValueError("the mouth lies on the line through the eye corners: cannot tell up from down")
    v = up / np.linalg.norm(up)
    w = np.cross(u, v)
    return FaceFrame(origin=np.asarray(landmarks["N"], dtype=np.float64), axes=np.stack([u, v, w]), unit=unit)


def suggest_landmarks(rest) -> dict[str, np.ndarray]:
    """A first guess of the landmarks of a head mesh that faces −Y with +Z up (Blender's front view).

    The nose tip is the most forward vertex near the middle; the other points follow average facial
    proportions (relative to the face's width at the nose) and are snapped onto the front of the surface. It is
    a starting point for the user to correct, not a detection.

    Parameters
    ----------
    rest : (N, 3) float
        Object-space vertex positions.

    Returns
    -------
    dict id → (3,) for every id of :data:`LANDMARK_IDS`.
    """
    from .detect import TEMPLATE

    v = np.asarray(rest, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.all(np.isfinite(v)):
        raise ValueError(f"rest must be finite (N, 3) positions with N ≥ 4, got {v.shape}")
    lo, hi = v.min(axis=0), v.max(axis=0)
    height = hi[2] - lo[2]
    if height <= 0 or hi[0] - lo[0] <= 0:
        raise ValueError("the mesh is flat: no head to place landmarks on")
    cx = float(np.median(v[:, 0]))
    band = (np.abs(v[:, 0] - cx) < 0.1 * (hi[0] - lo[0])) & (v[:, 2] > lo[2] + 0.2 * height) & (v[:, 2] < lo[2] + 0.8 * height)
    cand = v[band] if band.any() else v
    nose = cand[np.argmin(cand[:, 1])]
    level = np.abs(v[:, 2] - nose[2]) < 0.05 * height
    width = np.ptp(v[level, 0]) if level.sum() > 2 else hi[0] - lo[0]
    e = 0.64 * width                               # outer eye corners ≈ 0.64 × face width at the nose
    d = e / 1.43                                   # between the eye centres
    eye_z = nose[2] + TEMPLATE["N"][1] * d
    from scipy.spatial import cKDTree

    out = {}
    front = v[:, 1] < np.median(v[:, 1])
    pool = v[front] if front.any() else v
    tree = cKDTree(pool[:, [0, 2]])

    def on_surface(x, z):
        _, k = tree.query([x, z], k=min(8, len(pool)))
        near = pool[np.atleast_1d(k)]
        return np.array([x, near[:, 1].min(), z])

    for pid, (tx, ty) in TEMPLATE.items():
        x = cx + tx * d                            # the subject's left is +X for a face looking at −Y
        z = eye_z - ty * d
        out[pid] = nose.copy() if pid == "N" else on_surface(x, z)
    for side, lid in (("EYE_L", "P5"), ("EYE_R", "P6")):
        c = out[lid].copy()
        c[1] += 0.13 * e
        c[2] = eye_z
        out[side] = c
    out["JAW"] = np.array([cx, nose[1] + 0.45 * (hi[1] - lo[1]), nose[2] + 0.02 * height])
    return out
