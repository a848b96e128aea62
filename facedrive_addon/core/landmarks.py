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

__all__ = ["LANDMARK_IDS", "EXTRA_LANDMARKS", "FaceFrame", "check_landmarks", "face_frame"]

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
