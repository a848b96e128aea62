"""The fifteen feature points of the method (SPEC §1), defined once.

Every other part of FaceDrive (tracking, curves, rig, the Blender side) takes its point ids, names,
order and left/right pairing from here.

Array convention: a track of the points through a clip is an array ``(F, 15, 2)`` of image pixel
coordinates (x to the right, y *down*, origin at the top-left pixel corner), in the order of
:data:`POINTS`. Missing samples are NaN.

"Left" and "right" are the *subject's* own sides. In a frontal, non-mirrored video the subject's left
appears on the image's right; selfie footage is usually mirrored (see :func:`subject_left_is_image_right`).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "FeaturePoint", "POINTS", "POINT_IDS", "N_POINTS", "NOSE", "index_of", "track_name",
    "parse_track_name", "mirror_id", "mirror_permutation", "subject_left_is_image_right",
    "MOUTH_PAIR", "EYE_L_PAIR", "EYE_R_PAIR", "FACE_POINTS", "BROW_POINTS",
]


@dataclass(frozen=True)
class FeaturePoint:
    """One feature point.

    Attributes
    ----------
    id : str
        Public id, stable across versions (``"P1"`` … ``"P14"``, ``"N"``). Tracks in a movie clip are
        named by it (SPEC §7).
    index : int
        Position in :data:`POINTS` and in every ``(F, 15, 2)`` array.
    name : str
        Human-readable name, also the optional suffix of a track name (``"P1 upper lip"``).
    fdp : str
        MPEG-4 FDP number, a guide only.
    side : str
        ``"L"`` / ``"R"`` (subject's left / right) or ``"C"`` (on the midline).
    mirror : str
        Id of the point on the other side (itself for midline points).
    """

    id: str
    index: int
    name: str
    fdp: str
    side: str
    mirror: str


_TABLE = (
    # id     name                   FDP    side mirror
    ("P1", "upper lip", "8.1", "C", "P1"),
    ("P2", "lower lip", "8.2", "C", "P2"),
    ("P3", "mouth corner L", "8.3", "L", "P4"),
    ("P4", "mouth corner R", "8.4", "R", "P3"),
    ("P5", "upper eyelid L", "3.1", "L", "P6"),
    ("P6", "upper eyelid R", "3.2", "R", "P5"),
    ("P7", "lower eyelid L", "3.3", "L", "P8"),
    ("P8", "lower eyelid R", "3.4", "R", "P7"),
    ("P9", "eye corner L", "3.7", "L", "P10"),
    ("P10", "eye corner R", "3.8", "R", "P9"),
    ("P11", "brow middle L", "4.3", "L", "P12"),
    ("P12", "brow middle R", "4.4", "R", "P11"),
    ("P13", "brow corner L", "4.5", "L", "P14"),
    ("P14", "brow corner R", "4.6", "R", "P13"),
    ("N", "nose tip", "9.3", "C", "N"),
)

POINTS: tuple[FeaturePoint, ...] = tuple(
    FeaturePoint(pid, i, name, fdp, side, mirror) for i, (pid, name, fdp, side, mirror) in enumerate(_TABLE)
)
"""All fifteen points, in array order."""

POINT_IDS: tuple[str, ...] = tuple(p.id for p in POINTS)
N_POINTS: int = len(POINTS)
_BY_ID = {p.id: p for p in POINTS}


def index_of(point_id: str) -> int:
    """Array index of a point id (``"P1"`` → 0, ``"N"`` → 14); ``KeyError`` names the valid ids."""
    try:
        return _BY_ID[point_id].index
    except KeyError:
        raise KeyError(f"unknown feature point {point_id!r}; valid ids: {', '.join(POINT_IDS)}") from None


NOSE: int = index_of("N")
"""Index of the nose tip, the origin of the local frame."""

# The pairs and groups the curves are made of (SPEC §2), as array indices.
MOUTH_PAIR = (index_of("P1"), index_of("P2"))
EYE_L_PAIR = (index_of("P5"), index_of("P7"))
EYE_R_PAIR = (index_of("P6"), index_of("P8"))
FACE_POINTS = (index_of("P3"), index_of("P4"), index_of("P9"), index_of("P10"))
BROW_POINTS = (index_of("P11"), index_of("P12"), index_of("P13"), index_of("P14"))


def track_name(point: FeaturePoint | str, with_name: bool = True) -> str:
    """The name of the movie-clip track for a point: ``"P1 upper lip"`` (or ``"P1"``)."""
    p = _BY_ID[point] if isinstance(point, str) else point
    return f"{p.id} {p.name}" if with_name else p.id


def parse_track_name(name: str) -> str | None:
    """The point id a track name refers to, or ``None``.

    Accepts the id alone or followed by a space and any text (``"P1"``, ``"P1 upper lip"``,
    ``"P1 my note"``); matching is case-insensitive on the id. ``"P1.001"`` (Blender's duplicate
    suffix) is *not* a point track: a duplicate must not silently replace the original.
    """
    head = name.strip().split(" ", 1)[0].upper()
    if head == "N":
        return "N"
    return head if head in _BY_ID else None


_OTHER_SIDE = {"EYE_L": "EYE_R", "EYE_R": "EYE_L"}
"""The landmarks beyond the points that have a side (:mod:`.landmarks`): the eyeball centres."""


def mirror_id(point_id: str) -> str:
    """The id on the subject's other side: the one mirror rule for points and landmarks alike
    (``"P3"`` ↔ ``"P4"``, ``"EYE_L"`` ↔ ``"EYE_R"``; a midline id, ``"N"`` or ``"JAW"``, is itself)."""
    p = _BY_ID.get(point_id)
    return p.mirror if p is not None else _OTHER_SIDE.get(point_id, point_id)


def mirror_permutation() -> tuple[int, ...]:
    """Index permutation that swaps every left point with its right partner.

    ``points[:, mirror_permutation()]`` relabels a track made under the wrong mirrored-video assumption.
    """
    return tuple(_BY_ID[p.mirror].index for p in POINTS)


def subject_left_is_image_right(mirrored_video: bool) -> bool:
    """Whether the subject's left side appears on the image's right.

    True for ordinary (non-mirrored) footage of a face looking at the camera; False for mirrored
    (selfie) footage.
    """
    return not mirrored_video
