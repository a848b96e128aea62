"""The calibrated scale's tables in facedrive_addon/core/curves.py, from ICT-FaceKit's light-stage scans
(tests/core/test_full_range.py checks them against this): ``FULL_RANGE``, what each curve's measurement
is, in eye distances, when a real face makes that curve's full expression; ``JAW_CORNERS``, how the jaw
alone moves the mouth corners (what tells an open jaw from a smile); ``SMILE_CORNERS``, the way a
smile moves them; ``SCAN_EYE_OPEN``, the open lids'
distance; and ``FACE_DEPTH``, how far each
point lies toward the camera on a real face (what tells a turned head from an expression).

    .venv/bin/python scripts/derive_full_range.py [ict_facekit folder]

Measured as the curves measure a face: the points projected on the image plane of a camera in front of
the face (x across, y up), in the eye-corner frame (:func:`facedrive_addon.core.curves.eye_frame`):

- mouth: how far the lower lip middle P2 comes down in ``jawOpen`` (the mouth curve is the jaw's: a
  smile that bares the teeth parts the lips with the jaw closed);
- eye_l / eye_r: the share of the lid middles' distance (P5–P7, P6–P8) that ``eyeBlink_L`` / ``eyeBlink_R``
  closes (a share, not a length: a blink shuts a small eye as it shuts a large one);
- face: the displacements of P3, P4, P9, P10 in ``mouthSmile_L`` + ``mouthSmile_R``, one value per point;
- brow: how far P11 … P14 rise in ``browInnerUp_L/R`` + ``browOuterUp_L/R``, one per point (the brow curve
  measures the brows' rise: a frown lowers them, and is no raise).

On the image plane the values are a little below the same motions in 3D (a smile's mouth corner moves
0.175 eye distances in 3D, 0.14 on the image; jawOpen parts the lip middles by 0.42 in 3D, 0.367 on the
image, the chin also swinging back): a camera in front of the face sees the image-plane part only.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from ict import ICT  # noqa: E402

SMILE = ("mouthSmile_L", "mouthSmile_R")
BROWS_UP = ("browInnerUp_L", "browInnerUp_R", "browOuterUp_L", "browOuterUp_R")


def face_depth(folder: Path) -> tuple[float, ...]:
    """``FACE_DEPTH``: each point's distance toward a camera in front of the neutral face, from the nose
    tip, in eye distances (ICT's +Z is out of the face)."""
    from facedrive_addon.core import points as P

    ict = ICT(folder)
    p = ict.points(ict.neutral)
    return tuple(round(float(z), 3) for z in (p[:, 2] - p[P.NOSE, 2]) / ict.eye_distance(ict.neutral))


def _image(ict: ICT, offsets=()) -> np.ndarray:
    """The neutral face's points (plus the named expressions) on a front camera's image plane, in the
    eye-corner frame."""
    from facedrive_addon.core.curves import eye_frame

    v0 = ict.neutral
    p = ict.points(v0 + sum((ict.expressions[k] for k in offsets), np.zeros_like(v0)))[:, :2]
    return eye_frame(p[None])[0]


def _corners(folder: Path, expressions) -> tuple[tuple[float, float], tuple[float, float]]:
    """The mouth corners' (P3, P4) motion in the named expressions together (x, y in the eye-corner frame)."""
    from facedrive_addon.core import points as P

    ict = ICT(folder)
    d = _image(ict, expressions) - _image(ict)
    return tuple(tuple(round(float(v), 3) for v in d[P.index_of(i)]) for i in ("P3", "P4"))


def jaw_corners(folder: Path) -> tuple[tuple[float, float], tuple[float, float]]:
    """``JAW_CORNERS``: the mouth corners' (P3, P4) motion in ``jawOpen`` (x, y in the eye-corner frame),
    per unit of the mouth curve (which is 1 at ``jawOpen``). An open jaw pulls the corners down as far
    as a smile lifts them; the face curve takes this share out."""
    return _corners(folder, ("jawOpen",))


def smile_corners(folder: Path) -> tuple[tuple[float, float], tuple[float, float]]:
    """``SMILE_CORNERS``: the mouth corners' (P3, P4) motion in both ``mouthSmile``s (x, y in the
    eye-corner frame): the way the calibrated face curve measures them along (a pucker draws them in, a
    stretch out and down; neither is a smile)."""
    return _corners(folder, SMILE)


def scan_eye_open(folder: Path) -> float:
    """``SCAN_EYE_OPEN``: the neutral face's lid opening (the lid middles' distance, both eyes' mean), in
    eye distances."""
    from facedrive_addon.core import points as P

    rest = _image(ICT(folder))
    return round(float(np.mean([np.linalg.norm(rest[a] - rest[b]) for a, b in (P.EYE_L_PAIR, P.EYE_R_PAIR)])), 3)


def full_range(folder: Path) -> dict[str, tuple[float, ...]]:
    from facedrive_addon.core import points as P

    ict = ICT(folder)

    def image(offsets=()):
        return _image(ict, offsets)

    rest = image()

    def opening(img, pair):
        return float(np.linalg.norm(img[pair[0]] - img[pair[1]]))

    def closes(expr, pair):
        return round(abs(opening(image(expr), pair) - opening(rest, pair)) / opening(rest, pair), 3)

    def moves(expr, ids):
        d = np.linalg.norm(image(expr) - rest, axis=1)
        return tuple(round(float(d[i]), 3) for i in ids)

    def rises(expr, ids):
        d = image(expr)[:, 1] - rest[:, 1]
        return tuple(round(float(d[i]), 3) for i in ids)

    return {
        "mouth": (round(float(rest[P.index_of("P2"), 1] - image(("jawOpen",))[P.index_of("P2"), 1]), 3),),
        "eye_l": (closes(("eyeBlink_L",), P.EYE_L_PAIR),),
        "eye_r": (closes(("eyeBlink_R",), P.EYE_R_PAIR),),
        "face": moves(SMILE, P.FACE_POINTS),
        "brow": rises(BROWS_UP, P.BROW_POINTS),
    }


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    print("FULL_RANGE =", full_range(folder))
    print("JAW_CORNERS =", jaw_corners(folder))
    print("SMILE_CORNERS =", smile_corners(folder))
    print("SCAN_EYE_OPEN =", scan_eye_open(folder))
    print("FACE_DEPTH =", face_depth(folder))
