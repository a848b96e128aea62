"""Fit the rig definition to real faces: ICT-FaceKit's light-stage scans (issue 16).

    .venv/bin/python scripts/calibrate_rig.py [--channels eyes,mouth,brow,face] [--maxfev 800] [--knobs PATH,…]

One definition for every mesh (no per-face tuning): for each channel, the shape knobs of its muscles (or
lids) are searched (bounded Nelder–Mead) for the largest mean cosine between FaceDrive's offsets at
curve = 1 and the scan's shape of the same expression (``scripts/scan_match.py``) over the training
faces; for each shape tried, the muscles' contractions are the non-negative least-squares fit to the
scans, scaled so that the motion in all matches theirs (ratio 1); the brow's shapes are also scored on
how each part matches its own scan (:data:`PART_SCANS`: the inner raise, the outer). The jaw's weights
are shaped the same way, as the rig makes them (:func:`rigdef.jaw_field`), with costs on folds
(triangles turned over, sharp bends: :data:`FOLD_COST`, :data:`BEND_COST`, :data:`SEEN_BEND_COST`) and
on moving more or less in all than the scan (:data:`RATIO_COST`), its α half of how far ``jawOpen``
turns the scans' lower teeth.

Training faces: ICT identities :data:`TRAIN` (the neutral and the other identities are held out:
``bench/bench_scan_match.py`` reports them). Writes ``facedrive_addon/core/rig_fit.json`` (what was
fitted, from which start, on which faces, and the training figures), which
:data:`facedrive_addon.core.rigdef.DEFAULT_DEFINITION` applies. Takes about an hour on two cores (the
brow and face channels; the lids and the jaw are searched on the face area alone, in minutes).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import scan_match as S  # noqa: E402
from ict import ICT  # noqa: E402

from facedrive_addon.core import rigdef  # noqa: E402
from facedrive_addon.core.curves import CURVES  # noqa: E402
from facedrive_addon.core.drive import FaceDriver  # noqa: E402
from facedrive_addon.core.landmarks import face_frame  # noqa: E402

TRAIN = (0, 1, 2, 3, 4)
"""The ICT identities the definition is fitted on."""

OFF = {m.name for m in rigdef.BASE_DEFINITION.muscles if m.gain == 0}
"""Muscles off by default in the base definition (the corrugator: a frown, not the raise that the brow
curve's full value is): not fitted."""


@dataclass(frozen=True)
class Knob:
    """One fitted number: ``path`` into the definition (``muscle.field[.sub][.index]``, ``lids.field``,
    ``jaw.field``) and its bounds."""

    path: str
    lo: float
    hi: float


def _muscle_knobs(name, *fields):
    bounds = {"zone_angle_deg": (8.0, 70.0), "r_start": (0.3, 1.5), "r_finish": (0.6, 2.5), "half_width": (0.05, 0.8),
              "depth": (0.05, 0.8), "origin.offset.0": (-0.6, 0.6), "origin.offset.1": (-0.8, 1.0),
              "origin.depth": (0.0, 0.3), "insertion.offset.0": (-0.3, 0.3), "insertion.offset.1": (-0.6, 0.3),
              "insertion.depth": (0.0, 0.3)}
    return [Knob(f"{name}.{f}", *bounds[f]) for f in fields]


SHAPE = ("zone_angle_deg", "r_start", "r_finish")
SHEET = ("half_width", "r_start", "r_finish", "depth")
PLACE = ("origin.offset.0", "origin.offset.1", "origin.depth")

CHANNELS = {
    "brow": ("brow", _muscle_knobs("frontalis", *SHEET, *PLACE, "insertion.offset.1")
             + _muscle_knobs("frontalis_medial", *SHEET, *PLACE, "insertion.offset.0", "insertion.offset.1",
                             "insertion.depth")),
    "face": ("face", _muscle_knobs("zygomatic_major", *SHAPE, *PLACE)
             + _muscle_knobs("risorius", *SHAPE)
             + _muscle_knobs("levator_labii_superioris", *SHAPE, *PLACE)),
    # The jaw joint's fade stops at 0.5: beyond it the skin behind the joint follows the jaw by a third or
    # more, and under the jaw, where the fold cost (ICT's face area) does not look, the sample head's
    # coarse rows fold (tests/core/test_rigdef.py), although ICT's scans would take it wider.
    "mouth": ("mouth", [Knob("jaw.join_reach", 0.03, 0.3), Knob("jaw.behind_fade", 0.05, 0.5),
                        Knob("jaw.cheek_band", 0.05, 1.6), Knob("jaw.cheek_below", 0.0, 0.8),
                        Knob("jaw.lateral_reach", 0.05, 0.8), Knob("jaw.weight_max", 0.5, 1.0),
                        Knob("jaw.corner_weight", 0.0, 0.8),
                         Knob("jaw.corner_reach", 0.1, 1.5), Knob("jaw.corner_depth", 0.05, 0.8),
                         Knob("jaw.chin_drop", 0.1, 1.2),
                         Knob("jaw.neck_fade", 0.1, 1.2), Knob("jaw.upper_middle", 0.0, 0.3),
                         Knob("jaw.upper_corner", 0.0, 0.6), Knob("jaw.upper_reach", 0.1, 2.5),
                         Knob("jaw.upper_height", 0.05, 1.0)]),
    "eyes": ("eye_l", [Knob("lids.meet", 0.05, 0.6), Knob("lids.upper_fold_deg", 15.0, 70.0),
                       Knob("lids.lower_fold_deg", 2.0, 60.0), Knob("lids.across.0", 0.1, 1.2),
                       Knob("lids.across.1", 0.8, 3.0), Knob("lids.shell.0", 1.0, 1.8),
                       Knob("lids.shell.1", 1.2, 2.6), Knob("lids.slide", 0.0, 0.08),
                       Knob("lids.slide_fold_deg", 5.0, 60.0), Knob("lids.slide_upper", 0.0, 1.2),
                       Knob("lids.slide_upper_fold_deg", 3.0, 60.0),
                       Knob("lids.slide_across.0", 0.0, 1.0), Knob("lids.slide_across.1", 0.5, 2.5),
                       Knob("lids.slide_shift", -0.8, 0.6)]),
}
"""Channel → (the curve it fits, its knobs). ``eyes`` fits both eyes' curves with one set of lid knobs;
``mouth`` the jaw weights' shape, then α (see the module docstring)."""

JOINT_FIRST = {"mouth": ("jaw.join_reach", "jaw.behind_fade")}
"""Knobs searched together on a grid (:data:`SEARCH_STEPS` values each across their bounds) before the
passes over single knobs (version 6 on): the joins' reach and the jaw joint's fade decide where the open
jaw folds the skin (at the lips or under the chin), each moves the fold to where the other decides, and
set one at a time from a start that folded they led the search to a worse basin than pairs on this grid."""


# --- reading and writing knobs ------------------------------------------------------------------

def _get(obj, parts):
    for p in parts:
        obj = obj[int(p)] if p.isdigit() else getattr(obj, p)
    return obj


def _set(obj, parts, value):
    head, rest = parts[0], parts[1:]
    if head.isdigit():
        seq = list(obj)
        seq[int(head)] = _set(seq[int(head)], rest, value) if rest else value
        return tuple(seq)
    return replace(obj, **{head: _set(getattr(obj, head), rest, value) if rest else value})


def get_knob(definition, path: str) -> float:
    head, *parts = path.split(".")
    if head in ("lids", "jaw"):
        return float(_get(getattr(definition, head), parts))
    return float(_get(_muscle(definition, head), parts))


def set_knob(definition, path: str, value: float):
    head, *parts = path.split(".")
    if head in ("lids", "jaw"):
        return replace(definition, **{head: _set(getattr(definition, head), parts, float(value))})
    return replace(definition, muscles=tuple(_set(m, parts, float(value)) if m.name == head else m
                                             for m in definition.muscles))


def _muscle(definition, name):
    for m in definition.muscles:
        if m.name == name:
            return m
    raise KeyError(f"no muscle {name!r} in the definition")


# --- the faces and the objective ----------------------------------------------------------------

@dataclass
class Face:
    vertices: np.ndarray
    exclude: np.ndarray
    landmarks: dict
    regions: rigdef.Regions
    q: dict
    unit: float
    jaw_cache: dict = field(default_factory=dict)   # (α, mode, ω) → what _fast_jaw_offsets takes once
    seen: np.ndarray | None = None                   # the face triangles the front view shows at rest


def load_face(ict: ICT, identity, definition) -> Face:
    v = ict.face(identity)
    exclude = np.zeros(len(v), bool)
    exclude[S.SKIN.stop:] = True
    lm = S.true_landmarks(ict, v)
    frame = face_frame(lm)
    q = {k: frame.to_face(x) for k, x in lm.items()}
    reg = rigdef.regions(v, lm, definition, ict.edges)
    return Face(v, exclude, lm, reg, q, frame.unit, seen=S.seen_triangles(v, ict.face_triangles))


def driver(ict: ICT, face: Face, definition, lids_changed=False, jaw_changed=False) -> FaceDriver:
    reg = face.regions
    if lids_changed:
        reg = replace(reg, lids=rigdef.lid_weights(reg.face, face.q, reg.radii, reg.eyeball,
                                                   face_frame(face.landmarks), definition.lids))
    if jaw_changed:
        reg = replace(reg, jaw=_jaw_weights(ict, face, definition).astype(np.float32))
    rig = rigdef.build_rig(face.vertices, face.landmarks, definition, exclude=face.exclude, edges=ict.edges,
                           regions_=reg)
    return FaceDriver(face.vertices, rig)


def muscle_columns(drv: FaceDriver, curve: str, unit: float) -> dict[str, np.ndarray]:
    """Per muscle definition (both sides together) its offsets over the face area per Δl of one E."""
    ci = CURVES.index(curve)
    c = np.zeros(len(CURVES))
    c[ci] = 1.0
    cols = {}
    for m, rm in enumerate(drv.rig.muscles):
        if rm.curve != ci or rm.muscle.name.rsplit(".", 1)[0] in OFF:
            continue
        g = np.zeros(len(drv.rig.muscles))
        g[m] = 1.0
        f = drv.offsets(c, g).astype(np.float64)[S.FACE_AREA].ravel() * (unit / rm.max_contraction)
        name = rm.muscle.name.rsplit(".", 1)[0] if rm.muscle.name.endswith((".L", ".R")) else rm.muscle.name
        cols[name] = cols.get(name, 0.0) + f
    return cols


def face_columns(ict, faces, definition, curve) -> list[dict[str, np.ndarray]]:
    """:func:`muscle_columns` of each face."""
    return [muscle_columns(driver(ict, face, definition), curve, face.unit) for face in faces]


def fit_contractions(ict, faces, definition, curve, columns=None):
    """NNLS contractions (E) of the curve's muscles over the faces, scaled to ratio 1; with the mean
    cosine. ``columns``: :func:`face_columns`, where the caller has them already."""
    from scipy.optimize import nnls

    scan = S.scan_field(ict, curve)[S.FACE_AREA].ravel()
    blocks, targets, names = [], [], None
    for face, cols in zip(faces, columns or face_columns(ict, faces, definition, curve)):
        names = list(cols)
        blocks.append(np.column_stack([cols[n] for n in names]) / face.unit)
        targets.append(scan / face.unit)
    x, _ = nnls(np.vstack(blocks), np.concatenate(targets))
    fits = [b @ x for b in blocks]
    ratio = np.mean([np.linalg.norm(f) / np.linalg.norm(t) for f, t in zip(fits, targets)])
    if ratio > 0:
        x = x / ratio
    cosines = [float(f @ t / (np.linalg.norm(f) * np.linalg.norm(t))) if np.linalg.norm(f) > 0 else 0.0
               for f, t in zip(fits, targets)]
    return dict(zip(names, x)), float(np.mean(cosines))


PART_SCANS = {"frontalis": ("browOuterUp_L", "browOuterUp_R"), "frontalis_medial": ("browInnerUp_L", "browInnerUp_R")}
"""Muscles (both sides together) that make an ARKit shape of their own when baked (``core/bake.py``:
browOuterUpLeft/Right each side's frontalis, browInnerUp the medial one), and the scans of that part of
the expression. Version 6 on, the brow's shapes are fitted to these too, not only to the whole raise:
fitted to the whole alone, the medial frontalis took some of the outer raise, and its own field, baked as
browInnerUp, matched that scan less than issue 19 asks."""
PART_WEIGHT = 2.0
"""The brow's objective: the whole raise's mean cosine, plus this times the parts' mean cosine (a baked
part is a key of its own, held to the same goal as the whole; version 6 weighed them half, versions 7
and 8 as much as the whole, where the inner raise's part reached 0.899 on the training faces; version 9
twice: 0.903, the outer 0.948, the whole 0.946 against 0.947). The fit's report in the fit file gives the
training figures it reached."""


def part_cosines(ict, faces, definition, curve, columns=None) -> dict[str, float]:
    """Mean cosine over the faces of each :data:`PART_SCANS` muscle's own field (its columns at any
    contraction: a cosine does not see the scale) against its part of the scans, for the muscles of
    ``curve`` that have one. ``columns``: :func:`face_columns`, where the caller has them already."""
    out: dict[str, list] = {}
    for cols in columns or face_columns(ict, faces, definition, curve):
        for name, shapes in PART_SCANS.items():
            if name in cols:
                scan = sum(ict.expressions[s] for s in shapes)[S.FACE_AREA].ravel()
                col = cols[name]
                n = np.linalg.norm(col) * np.linalg.norm(scan)
                out.setdefault(name, []).append(float(col @ scan / n) if n > 0 else 0.0)
    return {k: float(np.mean(v)) for k, v in out.items()}


def refit_contractions(ict, faces, definition, channel) -> tuple:
    """The channel's contractions fitted again for its shapes as the fit file rounds them (the file's
    contractions are then the least-squares fit of the shapes as written): the definition with them,
    the training cosine, the rounded contractions."""
    contractions, cos = fit_contractions(ict, faces, definition, CHANNELS[channel][0])
    return (with_contractions(definition, contractions), round(cos, 4),
            {k: round(float(v), 5) for k, v in contractions.items()})


def with_contractions(definition, contractions: dict):
    """The definition with each muscle contracting by its fitted amount (E) at curve 1: its
    max_contraction at gain 1; a muscle the fit leaves out (0) keeps its contraction and gets gain 0, so
    that the animator can still dial it in."""
    for name, x in contractions.items():
        if x > 0:
            definition = set_knob(set_knob(definition, f"{name}.max_contraction", x), f"{name}.gain", 1.0)
        else:
            definition = set_knob(definition, f"{name}.gain", 0.0)
    return definition


def lid_figures(ict, faces, definition, fast=False):
    """Mean cosine and ratio of the closed lids (each eye's curve at 1) against ``eyeBlink``; ``fast``:
    the lids' turns over the face area alone, as the driver makes them there (the search's objective:
    no muscle moves with the eye curves, and what the rig leaves out, the parts beyond the skin, lies
    outside the face area), else through the whole driver."""
    from facedrive_addon.core.rotation import Rotor

    cos, ratio = [], []
    for face in faces:
        if fast:
            reg = face.regions
            lids = rigdef.lid_weights(reg.face, face.q, reg.radii, reg.eyeball, face_frame(face.landmarks),
                                      definition.lids)
            v = face.vertices[S.FACE_AREA]
            frame = face_frame(face.landmarks)
            fields = {}
            for side, curve in (("L", "eye_l"), ("R", "eye_r")):
                wu, wl, centre, up, lo, ws, s_axis, s_angle = lids[side]
                off = np.zeros((len(v), 3), np.float32)
                for w, axis, angle in ((wu, frame.axes[0], max(up, 0.0)), (wl, frame.axes[0], -max(lo, 0.0)),
                                       (ws, frame.direction(s_axis), s_angle)):
                    if angle and np.any(w[S.FACE_AREA]):
                        Rotor(v, centre, axis, w[S.FACE_AREA]).offsets(angle, out=off)
                full = np.zeros_like(face.vertices)
                full[S.FACE_AREA] = off
                fields[curve] = full
        else:
            drv = driver(ict, face, definition, lids_changed=True)
            fields = {}
            for curve in ("eye_l", "eye_r"):
                c = np.zeros(len(CURVES))
                c[CURVES.index(curve)] = 1.0
                fields[curve] = drv.offsets(c).astype(np.float64)
        for curve, off in fields.items():
            a, b = S.compare(off, S.scan_field(ict, curve))
            cos.append(a)
            ratio.append(b)
    return float(np.mean(cos)), float(np.mean(ratio))


def _jaw_weights(ict, face, definition, inside=None):
    """The jaw's weights on the face as the rig gives them (:func:`rigdef.jaw_field`: the joins' smoothing
    and the parts inside the mouth included), for the definition's jaw."""
    reg = face.regions
    return rigdef.jaw_field(face.vertices, np.asarray(ict.edges, np.int64).reshape(-1, 2), reg.face, face.q, reg.slit,
                            reg.beyond, reg.eyeball, reg.half_mouth, reg.separate_lips, definition.jaw, face.unit,
                            inside=inside, seam=reg.seam)


def _fast_jaw_offsets(ict, face, definition):
    """The open jaw's offsets over the face area alone, as the driver makes them there: its weights
    (:func:`rigdef.jaw_weights`, the parts inside the mouth by side) turned by the β that the mouth
    curve at 1 gives (the AMPLITUDE linkage: β does not depend on the weights, so it is taken once per
    face and α). No muscle moves with the mouth curve."""
    from facedrive_addon.core.rotation import Rotor

    reg = face.regions
    key = (definition.jaw.alpha_deg, definition.jaw.mode, definition.jaw.omega)
    if key not in face.jaw_cache:
        if definition.jaw.mode != "AMPLITUDE":
            raise ValueError("the fast jaw figures need the AMPLITUDE linkage")
        drv = driver(ict, face, definition)
        inside = rigdef.mouth_parts(reg.face, np.asarray(ict.edges, np.int64).reshape(-1, 2), face.q, reg.half_mouth,
                                    definition.jaw.tilted_teeth)
        face.jaw_cache[key] = (drv.jaw_angle(np.array([1.0, 0, 0, 0, 0])), drv.rig.jaw.pivot, drv.rig.jaw.axis, inside)
    beta, pivot, axis, inside = face.jaw_cache[key]
    jaw = _jaw_weights(ict, face, definition, inside)
    off = np.zeros_like(face.vertices)
    off[S.FACE_AREA] = Rotor(face.vertices[S.FACE_AREA], pivot, axis, jaw[S.FACE_AREA].astype(np.float32)).offsets(beta)
    return off


def jaw_figures(ict, faces, definition, bends=False, fast=False):
    """Mean cosine and ratio of the open jaw (mouth = 1) against ``jawOpen`` over the faces; with
    ``bends``, also the mean count of face triangles turned over, the mean 99th percentile of the
    bend between neighbouring ones (:func:`scan_match.folds`), the largest bend between two
    triangles of the face seen from the front (:func:`scan_match.visible_folds`, over all the faces);
    ``fast``: the jaw over the face area alone (:func:`_fast_jaw_offsets`, the search's objective), else
    through the whole driver."""
    cos, ratio, flipped, bend, seen_bend = [], [], [], [], []
    for face in faces:
        if fast:
            off = _fast_jaw_offsets(ict, face, definition)
        else:
            off = driver(ict, face, definition, jaw_changed=True).offsets(np.array([1.0, 0, 0, 0, 0])).astype(np.float64)
        a, b = S.compare(off, S.scan_field(ict, "mouth"))
        cos.append(a)
        ratio.append(b)
        if bends:
            n, p99, _ = S.folds(ict, face.vertices, face.vertices + off)
            flipped.append(n)
            bend.append(p99)
            seen_bend.append(S.visible_folds(ict, face.vertices, face.vertices + off, seen=face.seen)[1])
    out = (float(np.mean(cos)), float(np.mean(ratio)))
    return out + (float(np.mean(flipped)), float(np.mean(bend)), float(np.max(seen_bend))) if bends else out


FOLD_COST = 1e-3
"""Mouth fit: a face triangle turned over costs this much cosine."""
RATIO_COST = 1.0
"""… and the log of how far the open jaw's motion in all is from the scan's (its α is the scans' own).
The lids' fit pays it for the log of their mean ratio beyond :data:`RATIO_FREE`."""
RATIO_FREE = 0.05
BEND_COST, BEND_FREE = 5e-3, 12.0
"""… and each degree of the 99th-percentile bend between neighbouring triangles beyond what the scan's
own jawOpen bends (12° on the neutral)."""
SEEN_BEND_COST, SEEN_BEND_FREE = 5e-3, 20.0
"""… and each degree of the largest bend between two triangles of the face seen from the front, over the
training faces, beyond 20° (issue 16's goal is 30° on every face: the margin is for faces not trained
on). Version 6 on; version 5's fit, which did not pay it, bent the lower lip's outer surface beyond 30°."""


def jaw_alpha(ict, faces) -> float:
    """α (degrees) from the scans: half of how far jawOpen turns the lower teeth (the linkage's widest
    opening is 2α), averaged over the faces."""
    return 0.5 * float(np.mean([S.jaw_opening_deg(ict, f.vertices) for f in faces]))


SEARCH_STEPS = 5
"""Values tried across each knob's bounds before the simplex starts."""
SEARCH_PASSES = 3
"""… in at most this many passes over the knobs, until a pass changes none (version 6 on: one pass took
the first knobs to make up for a start that folded, and the simplex stayed near there)."""


def joint_search(objective, x, bounds, which):
    """The best of :data:`SEARCH_STEPS` values across the bounds of each knob ``which`` (indices), every
    combination tried, the others held; ``x`` where none is better."""
    import itertools

    x = np.array(x, dtype=np.float64)
    best = objective(x)
    grids = [np.linspace(*bounds[i], SEARCH_STEPS) for i in which]
    for values in itertools.product(*grids):
        y = x.copy()
        y[list(which)] = values
        f = objective(y)
        if f < best:
            best, x = f, y
    return x


def coordinate_search(objective, x, bounds, passes=SEARCH_PASSES):
    """Passes over the knobs, each set to the best of :data:`SEARCH_STEPS` values across its bounds
    (the others held), until a pass changes none: the simplex that follows starts near its own scale
    of the start, and a knob whose better value lies far off (the jaw joint's fade, where a narrow one
    folds the skin over the jaw's angle) would otherwise never be reached."""
    x = np.array(x, dtype=np.float64)
    best = objective(x)
    for _ in range(passes):
        moved = False
        for i, (lo, hi) in enumerate(bounds):
            for value in np.linspace(lo, hi, SEARCH_STEPS):
                y = x.copy()
                y[i] = value
                f = objective(y)
                if f < best:
                    best, x, moved = f, y, True
        if not moved:
            break
    return x


def fit_channel(ict, faces, definition, channel, maxfev, only=None):
    from scipy.optimize import minimize

    curve, knobs = CHANNELS[channel]
    if only:                                # a few knobs searched, the others kept as the definition has them
        knobs = [k for k in knobs if k.path in only]
        if not knobs:
            raise SystemExit(f"none of {sorted(only)} is a knob of the {channel!r} channel")
    extra = {}
    if channel == "mouth":                 # the jaw turns as the scans' teeth do; its weights are fitted
        alpha0 = get_knob(definition, "jaw.alpha_deg")
        definition = set_knob(definition, "jaw.alpha_deg", jaw_alpha(ict, faces))
    start = np.array([get_knob(definition, k.path) for k in knobs])
    bounds = [(k.lo, k.hi) for k in knobs]
    start = np.clip(start, [b[0] for b in bounds], [b[1] for b in bounds])

    def shaped(x):
        d = definition
        for k, value in zip(knobs, x):
            d = set_knob(d, k.path, value)
        return d

    def objective(x):
        f = _objective(x)
        return f if np.isfinite(f) else 1.0     # a degenerate falloff (both ends at one value): the worst score

    def _objective(x):
        try:
            d = shaped(x)
            if channel == "eyes":
                cos, ratio = lid_figures(ict, faces, d, fast=True)
                return -cos + RATIO_COST * max(abs(np.log(ratio)) - RATIO_FREE, 0.0)
            if channel == "mouth":
                cos, ratio, flipped, bend, seen_bend = jaw_figures(ict, faces, d, bends=True, fast=True)
                return (-cos + FOLD_COST * flipped + BEND_COST * max(bend - BEND_FREE, 0.0)
                        + SEEN_BEND_COST * max(seen_bend - SEEN_BEND_FREE, 0.0) + RATIO_COST * abs(np.log(ratio)))
            columns = face_columns(ict, faces, d, curve)
            whole = fit_contractions(ict, faces, d, curve, columns)[1]
            parts = part_cosines(ict, faces, d, curve, columns) if channel == "brow" else {}
            return -(whole + PART_WEIGHT * np.mean(list(parts.values()))) if parts else -whole
        except ValueError:                      # an impossible shape (R_f ≤ R_s, …): the worst score
            return 1.0

    if channel == "mouth":
        before = jaw_figures(ict, faces, shaped(start))[0]
    elif channel == "eyes":
        before = -objective(start)
    else:
        before = fit_contractions(ict, faces, shaped(start), curve)[1]
    if channel in JOINT_FIRST and all(p in [k.path for k in knobs] for p in JOINT_FIRST[channel]):
        start = joint_search(objective, start, bounds, [[k.path for k in knobs].index(p) for p in JOINT_FIRST[channel]])
    start = coordinate_search(objective, start, bounds)
    res = minimize(objective, start, method="Nelder-Mead", bounds=bounds,
                   options={"maxfev": maxfev, "xatol": 1e-3, "fatol": 1e-4})
    d = shaped(res.x)
    if channel == "eyes":
        cos, ratio = lid_figures(ict, faces, d)
        contractions = {}
    elif channel == "mouth":
        contractions = {}
        cos, ratio, flipped, bend, seen_bend = jaw_figures(ict, faces, d, bends=True)
        extra = {"flipped_triangles": round(flipped, 1), "bend_p99_deg": round(bend, 1),
                 "seen_bend_max_deg": round(seen_bend, 1)}
    else:
        contractions, cos = fit_contractions(ict, faces, d, curve)
        d = with_contractions(d, contractions)
        ratio = 1.0
        if channel == "brow":
            extra = {"part_cosines": {k: round(v, 4) for k, v in part_cosines(ict, faces, d, curve).items()}}
    changes = {k.path: (float(a), float(b)) for k, a, b in zip(knobs, start, res.x)}
    if channel == "mouth":
        changes["jaw.alpha_deg"] = (float(alpha0), float(get_knob(d, "jaw.alpha_deg")))
    return d, {"cosine_before": round(before, 4), "cosine": round(cos, 4), "ratio": round(ratio, 4), **extra,
               "evaluations": int(res.nfev), "knobs": changes,
               "contractions": {k: round(float(v), 5) for k, v in contractions.items()}}


def as_fit(definition, fitted_paths) -> dict:
    """The fit file's ``muscles``/``lids``/``jaw`` entries: every fitted path's value in ``definition``."""
    out: dict = {"muscles": {}, "lids": {}, "jaw": {}}
    for path in sorted(fitted_paths):
        head, *parts = path.split(".")
        if head in ("lids", "jaw"):
            node, obj = out[head], getattr(definition, head)
        else:
            node, obj = out["muscles"].setdefault(head, {}), _muscle(definition, head)
        field = parts[0]
        value = getattr(obj, field)
        if hasattr(value, "__dataclass_fields__"):      # an Anchor: its offset and depth
            node[field] = {"offset": [round(float(c), 4) for c in value.offset],
                           "depth": None if value.depth is None else round(float(value.depth), 4)}
        elif isinstance(value, tuple):
            node[field] = [round(float(c), 4) for c in value]
        else:
            node[field] = round(float(value), 5)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "ict_facekit")
    # The lids first: the brow and cheek muscles leave the lids' zone alone, so their fit depends on it.
    ap.add_argument("--channels", default="eyes,mouth,brow,face")
    ap.add_argument("--maxfev", type=int, default=800, help="shape evaluations per channel")
    ap.add_argument("--out", type=Path, default=rigdef.FIT_FILE)
    ap.add_argument("--knobs", default="", help="search only these knobs of the channels (comma-separated paths, "
                    "e.g. jaw.behind_fade); the others keep the fit file's values")
    ap.add_argument("--contractions-only", action="store_true",
                    help="keep the muscles' shapes as the fit file holds them (rounded as written) and fit "
                         "only the contractions of the given muscle channels (brow, face) again")
    a = ap.parse_args(argv)
    ict = ICT(a.data)
    old = json.loads(a.out.read_text()) if a.out.exists() else {}
    definition = rigdef.apply_fit(rigdef.CURRENT_BASE, old)
    faces = [load_face(ict, i, definition) for i in TRAIN]
    report = dict(old.get("report", {}))
    fitted = set(old.get("fitted", []))
    for channel in a.channels.split(","):
        t0 = time.perf_counter()
        if a.contractions_only:
            if channel not in ("brow", "face"):
                raise SystemExit(f"--contractions-only fits muscle channels (brow, face), not {channel!r}")
            definition, cos, contractions = refit_contractions(ict, faces, definition, channel)
            report[channel] = {**report.get(channel, {}), "cosine": cos, "contractions": contractions,
                               "contractions_refit_for_written_shapes": True}
            print(f"{channel}: contractions for the written shapes, training cosine {cos:.4f}")
            for name, x in report[channel]["contractions"].items():
                print(f"    {name + '.max_contraction':<40} {x:9.4f} E")
            fitted |= {f"{m}.{f}" for m in report[channel]["contractions"] for f in ("max_contraction", "gain")}
            continue
        only = set(filter(None, a.knobs.split(",")))
        earlier = report.get(channel, {})
        definition, report[channel] = fit_channel(ict, faces, definition, channel, a.maxfev, only=only)
        if only:                            # what the earlier runs fitted stays on record beside these
            report[channel]["knobs"] = {**earlier.get("knobs", {}), **report[channel]["knobs"]}
            report[channel]["refit_knobs"] = sorted(only)
        fitted |= set(report[channel]["knobs"])
        if report[channel]["contractions"]:
            # The file holds the shapes rounded: the contractions are fitted again for those, so that
            # they are the least-squares fit of the shapes as written.
            definition, report[channel]["cosine"], report[channel]["contractions"] = refit_contractions(
                ict, faces, rigdef.apply_fit(definition, as_fit(definition, fitted)), channel)
        fitted |= {f"{m}.{f}" for m in report[channel]["contractions"] for f in ("max_contraction", "gain")}
        r = report[channel]
        print(f"{channel}: training cosine {r['cosine_before']} → {r['cosine']}, ratio {r['ratio']} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
        for path, v in r["knobs"].items():
            print(f"    {path:<40} {v[0]:9.4f} → {v[1]:9.4f}")
        for name, x in r.get("contractions", {}).items():
            print(f"    {name + '.max_contraction':<40} {x:9.4f} E")
    fit = {"about": "Fitted by scripts/calibrate_rig.py to ICT-FaceKit's expression scans (MIT, USC ICT); "
                    "re-run it rather than editing this file.",
           "train_identities": list(TRAIN), "fitted": sorted(fitted), "report": report,
           **as_fit(definition, fitted)}
    a.out.write_text(json.dumps(fit, indent=1) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
