"""FaceDrive's motion against real faces' (issue 16): each channel at 1 on an ICT-FaceKit face, against
the light-stage scan's shape of the same expression on the same face.

    .venv/bin/python scripts/scan_match.py [--identities 0-9]

For each face (the ICT neutral, and neutral + identity k) the rig is built from the face's true
landmarks (its 68 landmark vertices; eyeball centres from the eyeball vertices), with the one rig
definition used on every mesh; each curve is set to 1 alone and the offsets compared with the scan's
over the face area (ICT vertices 0–6705, the skin in front of the ears, see the data's README):

- cosine: of the two offset fields, flattened (1: the same direction everywhere, in proportion);
- ratio: |FaceDrive's field| / |the scan's| (1: as much motion in all).

Which scan shape each channel is compared with: :data:`SCAN_OF`.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from ict import ICT  # noqa: E402

SCAN_OF = {
    "mouth": ("jawOpen",),
    "eye_l": ("eyeBlink_L",),
    "eye_r": ("eyeBlink_R",),
    "face": ("mouthSmile_L", "mouthSmile_R"),
    "brow": ("browInnerUp_L", "browInnerUp_R", "browOuterUp_L", "browOuterUp_R"),
}
"""FaceDrive's curve → the scan shapes (summed) that its full expression is."""

FACE_AREA = slice(0, 6706)
"""ICT's narrow face area: the skin the muscles move (the data's README)."""

SKIN = slice(0, 11248)
"""Face, head and neck: the skin. Beyond it (mouth socket, gums, teeth, eyes, lashes) no muscle acts."""

EYEBALLS = {"EYE_L": slice(21451, 23021), "EYE_R": slice(23021, 24591)}

LOWER_TEETH = slice(19247, 21451)
"""ICT's lower teeth (one piece each; jawOpen moves them 0.25–0.36 eye distances, the upper ones,
17039–19246, not at all)."""


def jaw_opening_deg(ict: ICT, v: np.ndarray) -> float:
    """How far ``jawOpen`` turns the jaw on the face ``v``: the rigid rotation of the lower teeth
    (degrees)."""
    from scipy.spatial.transform import Rotation

    a = v[LOWER_TEETH]
    b = a + ict.expressions["jawOpen"][LOWER_TEETH]
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    u, _, vt = np.linalg.svd((b - cb).T @ (a - ca))
    d = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    return float(np.degrees(Rotation.from_matrix(u @ d @ vt).magnitude()))

JAW_IN_FACE = (0.0, 0.272, -1.194)
"""The jaw pivot in the face frame (eye distances): where the sample head has it."""


def true_landmarks(ict: ICT, v: np.ndarray) -> dict[str, np.ndarray]:
    """Every landmark the rig needs, on the face with vertices ``v``: the fifteen points from ICT's 68
    landmark vertices, the eyeball centres from the eyeballs' vertices, the jaw pivot from
    :data:`JAW_IN_FACE`."""
    from facedrive_addon.core import points as P
    from facedrive_addon.core.landmarks import face_frame

    p = ict.points(v)
    lm = {q.id: p[i] for i, q in enumerate(P.POINTS)}
    for k, s in EYEBALLS.items():
        lm[k] = v[s].mean(axis=0)
    lm["JAW"] = face_frame(lm).to_object(JAW_IN_FACE)
    return lm


@dataclass
class Match:
    curve: str
    cosine: float
    ratio: float


def rigged(ict: ICT, v: np.ndarray, definition=None, landmarks=None):
    """A :class:`FaceDriver` of the face ``v`` rigged with ``definition`` (the default one) from
    ``landmarks`` (its true ones), everything beyond the skin left out."""
    from facedrive_addon.core.drive import FaceDriver
    from facedrive_addon.core.rigdef import DEFAULT_DEFINITION, build_rig

    exclude = np.zeros(len(v), bool)
    exclude[SKIN.stop:] = True
    lm = true_landmarks(ict, v) if landmarks is None else landmarks
    return FaceDriver(v, build_rig(v, lm, definition or DEFAULT_DEFINITION, exclude=exclude, edges=ict.edges))


def channel_fields(ict: ICT, v: np.ndarray, definition=None, landmarks=None, driver=None) -> dict[str, np.ndarray]:
    """FaceDrive's offsets (N, 3) with each curve at 1 alone, on the face ``v`` (``driver``: its
    :func:`rigged`, where the caller has it already)."""
    from facedrive_addon.core.curves import CURVES

    driver = driver or rigged(ict, v, definition, landmarks)
    out = {}
    for k, name in enumerate(CURVES):
        c = np.zeros(len(CURVES))
        c[k] = 1.0
        out[name] = driver.offsets(c).astype(np.float64)
    return out


SCAN_OF_KEY = {"jawOpen": ("jawOpen",), "eyeBlinkLeft": ("eyeBlink_L",), "eyeBlinkRight": ("eyeBlink_R",),
               "mouthSmileLeft": ("mouthSmile_L",), "mouthSmileRight": ("mouthSmile_R",),
               "browInnerUp": ("browInnerUp_L", "browInnerUp_R"), "browOuterUpLeft": ("browOuterUp_L",),
               "browOuterUpRight": ("browOuterUp_R",)}
"""The ARKit keys Bake ARKit Shape Keys makes (``core/bake.py``'s ``ARKIT_BAKE``) → ICT's scans of that shape
(both halves of a shape ICT splits)."""


def baked_keys(ict: ICT, v: np.ndarray, definition=None, driver=None) -> dict[str, tuple[float, float]]:
    """Each ARKit key that Bake ARKit Shape Keys makes on the face ``v`` rigged from its true landmarks
    (``core/bake.py``'s ``arkit_shapes``, as the operator bakes them) against ICT's scan of that shape:
    {key: (cosine, ratio)} over the face area (issue 19's measure). ``driver``: the face's
    :func:`rigged`, where the caller has it already."""
    from facedrive_addon.core.bake import arkit_shapes

    shapes = arkit_shapes(driver or rigged(ict, v, definition))
    return {k: compare(shapes[k].astype(np.float64), sum(ict.expressions[s] for s in scans))
            for k, scans in SCAN_OF_KEY.items()}


def scan_field(ict: ICT, curve: str) -> np.ndarray:
    return sum(ict.expressions[s] for s in SCAN_OF[curve])


def compare(ours: np.ndarray, scan: np.ndarray, area=FACE_AREA) -> tuple[float, float]:
    a, b = ours[area].ravel(), scan[area].ravel()
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    return float(a @ b / (na * nb)) if na > 0 else 0.0, float(na / nb)


def match(ict: ICT, identity: int | None = None, definition=None) -> list[Match]:
    return match_face(ict, ict.face(identity), definition)


def match_face(ict: ICT, v: np.ndarray, definition=None) -> list[Match]:
    """Each channel on the face with vertices ``v`` (e.g. :meth:`ICT.sampled_face`) against the scans."""
    fields = channel_fields(ict, v, definition)
    return [Match(c, *compare(fields[c], scan_field(ict, c))) for c in fields]


def folds(ict: ICT, rest: np.ndarray, moved: np.ndarray) -> tuple[int, float, float]:
    """How the face's surface bends under a deformation, over the narrow face area: the triangles that
    turned over (their normal more than 90° from rest), and the change of the angle between two
    neighbouring triangles (degrees), its 99th percentile and its largest (issue 16's goal for the open
    jaw: 30)."""
    t = ict.face_triangles

    def normals(v):
        n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)

    n0, n1 = normals(rest), normals(moved)
    flipped = int((np.einsum("ij,ij->i", n0, n1) < 0).sum())
    pairs = ict.face_triangle_pairs
    bend0 = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n0[pairs[:, 0]], n0[pairs[:, 1]]), -1, 1)))
    bend1 = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n1[pairs[:, 0]], n1[pairs[:, 1]]), -1, 1)))
    turn = np.abs(bend1 - bend0)
    return flipped, float(np.percentile(turn, 99)), float(turn.max())


def seen_triangles(v: np.ndarray, t: np.ndarray, pixel: float = 0.05) -> np.ndarray:
    """Which triangles ``t`` of the vertices ``v`` (the file's axes: the face looks along +Z) the front
    view shows: each is sampled at its corners, edge middles and centre, and a triangle is seen where it
    is the frontmost in a pixel of ``pixel`` (cm). At rest the outer lips hide the inner ones."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    bary = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [.5, .5, 0], [0, .5, .5], [.5, 0, .5], [1 / 3, 1 / 3, 1 / 3],
                     [2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])
    p = np.einsum("kc,tcd->tkd", bary, np.stack([a, b, c], axis=1)).reshape(-1, 3)
    tri = np.repeat(np.arange(len(t)), len(bary))
    ij = np.floor((p[:, :2] - p[:, :2].min(axis=0)) / pixel).astype(np.int64)
    cell = ij[:, 0] * (ij[:, 1].max() + 1) + ij[:, 1]
    order = np.lexsort((-p[:, 2], cell))                 # by pixel, the frontmost first
    first = order[np.r_[True, cell[order][1:] != cell[order][:-1]]]
    seen = np.zeros(len(t), bool)
    seen[tri[first]] = True
    return seen


def visible_folds(ict: ICT, rest: np.ndarray, moved: np.ndarray, seen=None) -> tuple[int, float]:
    """:func:`folds` over the face that is seen from the front at rest (:func:`seen_triangles`), leaving
    out the inner lips, which the outer ones hide: they curl into the mouth and join there (the scan's
    own jawOpen turns 31–42 of the face's triangles over and bends them by up to 165°, all but a few
    there). Returns the triangles that turned over there and the largest change of angle between two
    neighbours both seen (degrees; issue 16's goal: 30). ``seen``: :func:`seen_triangles` of ``rest``,
    where the caller has it already."""
    t, pairs = ict.face_triangles, ict.face_triangle_pairs

    def normals(v):
        n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)

    seen = seen_triangles(rest, t) if seen is None else seen
    n0, n1 = normals(rest), normals(moved)
    flipped = int(((np.einsum("ij,ij->i", n0, n1) < 0) & seen).sum())
    both = pairs[seen[pairs[:, 0]] & seen[pairs[:, 1]]]

    def bend(n):
        return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n[both[:, 0]], n[both[:, 1]]), -1, 1)))

    return flipped, float(np.abs(bend(n1) - bend(n0)).max())


def upper_lip_share(ict: ICT, offsets: np.ndarray) -> float:
    """How far an open jaw's ``offsets`` (N, 3) move the upper lip's inner edge (ICT landmark 62) against
    the chin (landmark 8): issue 16's goal is below 0.1 (the scan's own jawOpen moves it about 0.06)."""
    moved = np.linalg.norm(offsets[ict.landmarks68[[62, 8]]], axis=1)
    return float(moved[0] / moved[1])


def _ids(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "ict_facekit")
    ap.add_argument("--identities", default="0-9", help="identity range, e.g. 0-9 (default)")
    a = ap.parse_args(argv)
    ict = ICT(a.data)
    faces = [None] + _ids(a.identities)
    rows = {f: match(ict, f) for f in faces}
    from facedrive_addon.core.curves import CURVES

    print(f"{'face':<10}" + "".join(f"{'fd_' + c:>20}" for c in CURVES))
    print(f"{'':<10}" + "".join(f"{'cosine  ratio':>20}" for _ in CURVES))
    for f, ms in rows.items():
        print(f"{'neutral' if f is None else f'id {f:03d}':<10}" + "".join(f"{m.cosine:>13.2f}{m.ratio:>7.2f}" for m in ms))
    return rows


if __name__ == "__main__":
    main()
