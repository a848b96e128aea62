"""The mesh-independent rig definition, and building a :class:`~facedrive_addon.core.rig.Rig` from it.

Every muscle is written in the face frame of :mod:`facedrive_addon.core.landmarks` (u across to the
subject's left, v up, w out of the face; lengths in E, the outer-eye-corner distance), anchored on
landmarks. Bilateral muscles are written once for the left side; the right one is the mirror image
(left and right landmarks swapped, u negated). So one definition fits any face mesh whose landmarks
are known: :func:`build_rig`.

Which curve drives what (the paper, §2.2 and §4): l1 (mouth) opens the jaw through the linkage; l4
(face) drives the face muscles — the paper's seven plus the virtual quadratus labii superioris; l5
(brow) the frontalis and corrugator; l2 / l3 close the left / right eyelids (SPEC §5).

Per-vertex data (jaw and lid weights, lip masks, eyeball exclusion) are made from the geometry in the
face frame (:func:`regions`); an optional user mask excludes further vertices (teeth, tongue …) from
all muscles.

Beyond the paper (our definitions, documented in the README): the lateral part of orbicularis oculi
(a small sphincter at each eye's outer corner, driven by l4) — in a real smile the eye outer corners
move, and the face curve F mixes their motion in (d'_9, d'_10); without it a face driven by l4 could
not reproduce its own face curve.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .curves import CURVES
from .landmarks import FaceFrame, check_landmarks, face_frame
from .linkage import DEFAULT_OMEGA
from .muscles import LinearMuscle, SheetMuscle, SphincterMuscle, check_rest
from .points import mirror_id  # the one mirror rule (re-exported: rigdef.mirror_id)
from .rig import Eyelid, Jaw, Rig, RigMuscle

__all__ = ["Anchor", "MuscleDef", "JawDef", "LidDef", "RigDefinition", "BASE_DEFINITION", "DEFAULT_DEFINITION",
           "FIT_FILE", "FIT_FILE_V2", "SECOND_DEFINITION", "FOURTH_DEFINITION", "SIXTH_DEFINITION", "SEVENTH_DEFINITION", "EIGHTH_DEFINITION", "CURRENT_BASE", "apply_fit", "lid_weights", "jaw_weights", "mouth_parts",
           "FIRST_DEFINITION", "Regions", "regions", "build_rig", "loose_parts_inside", "part_members", "mirror_id"]


def _smoothstep(a, b, x):
    """0 at x ≤ a, 1 at x ≥ b, smooth between (a > b gives the falling version)."""
    t = np.clip((np.asarray(x, dtype=np.float64) - a) / (b - a), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


@dataclass(frozen=True)
class Anchor:
    """A point in the face frame: the mean of some landmarks plus an offset (u, v, w) in units of E.

    With ``depth`` set, w is not taken from the landmarks but from the mesh: the point lies ``depth``
    (units of E) behind the skin surface at its (u, v). Muscle origins are placed this way, on the bone
    under the skin whatever the face's shape, with the muscle running along the skin.
    """

    landmarks: tuple[str, ...]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    depth: float | None = None

    def mirrored(self) -> "Anchor":
        return Anchor(tuple(mirror_id(k) for k in self.landmarks),
                      (-self.offset[0], self.offset[1], self.offset[2]), self.depth)

    def resolve(self, q: dict[str, np.ndarray], surface=None) -> np.ndarray:
        """Face coordinates (3,) given landmark face coordinates ``q`` and, for ``depth``, a function
        ``surface(u, v) -> w`` of the skin."""
        p = np.mean([q[k] for k in self.landmarks], axis=0) + np.asarray(self.offset, dtype=np.float64)
        if self.depth is not None and surface is not None:
            w = surface(p[0], p[1])
            if w is not None:
                p[2] = w - self.depth
        return p


@dataclass(frozen=True)
class MuscleDef:
    """One muscle of the definition (for bilateral ones: the left side).

    Linear: ``origin``, ``insertion``, ``zone_angle_deg``; ``r_start``/``r_finish`` as multiples of
    the muscle length. Sheet: the same plus ``half_width`` and ``depth`` (units of E).
    Sphincter: ``origin`` is the centre; ``semi_x``/``semi_y`` are multiples of half the mouth width,
    ``depth`` in E.
    """

    name: str
    kind: str                      # "linear" | "sheet" | "sphincter"
    origin: Anchor
    insertion: Anchor | None = None
    curve: str = "face"
    max_contraction: float = 0.05  # units of E, at curve 1 and gain 1
    gain: float = 1.0
    k: float = 1.0
    zone_angle_deg: float = 25.0
    r_start: float = 0.9
    r_finish: float = 1.4
    half_width: float = 0.2
    depth: float = 0.2
    semi_x: float = 1.3
    semi_y: float = 1.0
    size_of: str = "mouth"         # sphincter semi-axes: multiples of half the mouth width, or of E ("E")
    bilateral: bool = True
    exclude: str | None = None     # "upper_lip" | "lower_lip" | "eyes" (lids and eye corners) | "brows" | None
    group: str = "mouth"


@dataclass(frozen=True)
class JawDef:
    """The jaw: pivot from the ``JAW`` landmark, axis along u; α in degrees; the crank mode."""

    alpha_deg: float = 10.0
    mode: str = "AMPLITUDE"
    omega: float = DEFAULT_OMEGA
    lip_band: float = 0.03         # E: width of the upper/lower transition across the lips
    cheek_band: float = 0.35       # E: the same on the cheeks beyond the mouth corners
    corner_weight: float = 0.15    # jaw weight at the mouth corners
    corner_reach: float = 0.5      # … reached from this share of the half mouth width inward
    corner_depth: float = 0.25     # E: and fading out this far below the slit
    behind_fade: float = 0.12      # E: half the depth over which the weight fades out at the jaw joint
    chin_drop: float = 0.55        # E below the lower lip where the fade down the neck ends (weight 1 above)
    neck_fade: float = 0.35        # E: … and below which the neck does not follow at all
    loose_parts: bool = True       # teeth, gums, tongue as parts of their own follow the jaw by side (mouth_parts)
    tilted_teeth: bool = False     # … told apart across the tilted cut that separates them best (version 4 on)
    lateral_reach: float = 0.3     # E beyond the mouth corners where the cheeks' band is reached
    cheek_below: float = 0.05      # E: on the cheeks the band starts this far below the slit's height
    weight_max: float = 1.0        # the skin's weight where it follows the jaw most (the chin)
    # Above the slit (version 4 on): the skin over the upper lip and beside the mouth corners, in front
    # of the corners' depth, is drawn down by the opening jaw, a little at the lip's middle and more
    # toward and beyond the corners, as in the scans' jawOpen. Both 0: the upper side stays.
    upper_middle: float = 0.0      # the weight just above the slit at the lip's middle
    upper_corner: float = 0.0      # … at and beyond the mouth corners
    upper_reach: float = 1.0       # … reached from this share of the half mouth width inside the corners
    upper_height: float = 0.3      # E above the slit where it has faded out
    # Where split lips' surfaces are one sheet (inside the mouth, at the corners: an edge joins a vertex
    # above the slit to one below it), the weights within this geodesic reach (E) of those edges are
    # made harmonic along the surface, so the opening stretches that sheet instead of folding it
    # (:func:`smooth_across_joins`; version 5 on). 0: the weight steps there as the sides have it.
    join_reach: float = 0.0
    # … by Laplace's equation (1: the weight is continuous at the zone's edge, its slope is not, and
    # the skin there bends at that kink; version 5) or by the biharmonic one (2: weight and slope both
    # run on from the weights around; version 6 on).
    join_order: int = 1
    # Fused lips: the reach of that smoothing about the mouth corners' joins (None: join_reach). Their
    # weights' blend across the slit is what parts them, and a wide reach smoothed it away: the lips
    # stretched down with the chin instead of opening (version 6 on: version 5's reach).
    fused_join_reach: float | None = None
    # Version 5 on: split lips are told by pairs of the skin's own vertices (the largest part), not by a
    # tooth or gum lying against a lip (which made fused lips read as split).
    skin_seams_only: bool = False
    # Which member of a seam pair (two vertices a hair apart, one on each lip) is the upper lip's:
    # "height", the one whose neighbours lie higher (versions 1–7; a vertex paired on both sides went to
    # the lower lip, and where a scan-based head's lip edges curl round each other the upper lip's edge
    # read as the lower's, so the opening jaw's weight reached it); "reach" (version 8 on), the one nearer
    # along the surface to the upper lip's outer skin than to the lower's (:func:`_seam_sides`).
    seam_sides: str = "height"
    # Version 8 on: the seam's vertices in the lips' middle (inside where the corners' weight begins to
    # fade, ``corner_reach``), where the lips only lie on each other, keep their own lip's weight when the
    # joins are smoothed: that smoothing is for the sheet that joins them inside the mouth and at the
    # corners, and on a head whose lips join close behind their edges it drew the upper lip's edge down.
    seam_hold: bool = False


@dataclass(frozen=True)
class LidDef:
    """The eyelids: closing angles come from the landmarks (the lids meet at ``meet`` of the way
    from the lower to the upper lid margin); ``fold_deg``: how far above (below) the margin the
    upper (lower) lid weights fall to zero, as an angle about the eyeball centre."""

    meet: float = 0.3
    upper_fold_deg: float = 40.0
    lower_fold_deg: float = 30.0
    across: tuple[float, float] = (0.6, 1.1)   # full weight within the first share of the half eye width (from the centre), none beyond the second
    shell: tuple[float, float] = (1.35, 1.9)   # full weight out to the first multiple of the eyeball's radius, none beyond the second
    attach: float = 0.0                        # E: loose parts this near a lid (lashes, eye shells) ride it; 0: they stay
    # The lids' slide toward the nose as the eye closes (version 4 on): the lower lid of a real blink
    # hardly rises, it slides medially over the eyeball (as in ICT's eyeBlink scans), and the upper
    # lid's margin with it. A turn about the eye's vertical axis through the eyeball centre, so that the
    # skin slides over the ball, never into it.
    slide: float = 0.0                         # E: how far the lids slide medially at curve 1, where fully weighted; 0: no slide
    slide_fold_deg: float = 30.0               # how far below the lower margin the slide's weight falls to zero (angle about the eyeball centre)
    slide_upper: float = 0.5                   # the slide's weight on the upper lid, against the lower lid's 1
    slide_upper_fold_deg: float = 20.0         # how far above the upper margin the slide's weight falls to zero
    slide_across: tuple[float, float] = (0.3, 1.0)   # full slide within the first share of the half eye width from its middle, none beyond the second
    slide_shift: float = 0.0                   # the slide's middle, in shares of the half eye width from the eyeball centre (+: toward the outer corner)


@dataclass(frozen=True)
class RigDefinition:
    muscles: tuple[MuscleDef, ...]
    jaw: JawDef = field(default_factory=JawDef)
    lids: LidDef = field(default_factory=LidDef)

    def with_jaw(self, **kw) -> "RigDefinition":
        return replace(self, jaw=replace(self.jaw, **kw))


A = Anchor
FIRST_DEFINITION = RigDefinition(muscles=(
    # --- face muscles, driven by l4 (the paper's seven + the virtual quadratus) ---------------
    # Origins lie on the bone, `depth` behind the skin; insertions just under the skin.
    # The zygomatic major's and the risorius' cones (30°, 35°) take in the cheek beside the mouth
    # corner, which goes along with the corner in a smile (narrower cones slid the corner over a
    # still cheek).
    MuscleDef("zygomatic_major", "linear", A(("P9",), (0.24, -0.32, 0), depth=0.12),
              A(("P3",), (0.01, 0.0, 0), depth=0.03), max_contraction=0.10, zone_angle_deg=30,
              r_start=0.92, r_finish=1.3, group="cheek"),
    MuscleDef("risorius", "linear", A(("P3",), (0.42, 0.03, 0), depth=0.10), A(("P3",), depth=0.03),
              max_contraction=0.05, zone_angle_deg=35, r_start=0.92, r_finish=1.25, group="cheek"),
    MuscleDef("levator_labii_superioris", "linear", A(("P9", "P5"), (-0.10, -0.34, 0), depth=0.10),
              A(("P1", "P3"), (0.0, 0.02, 0), depth=0.02), max_contraction=0.035, zone_angle_deg=20,
              r_start=0.92, r_finish=1.2, exclude="lower_lip", group="mouth"),
    MuscleDef("quadratus_labii_superioris", "linear", A(("N",), (0.16, 0.08, 0), depth=0.10),
              A(("P1",), (0.07, 0.0, 0), depth=0.02), max_contraction=0.03, zone_angle_deg=20,
              r_start=0.92, r_finish=1.2, exclude="lower_lip", group="mouth"),
    MuscleDef("depressor_anguli_oris", "linear", A(("P3",), (0.10, -0.42, 0), depth=0.08),
              A(("P3",), depth=0.03), max_contraction=0.02, zone_angle_deg=20, r_start=0.92,
              r_finish=1.2, exclude="upper_lip", group="mouth"),
    MuscleDef("masseter", "linear", A(("P9",), (0.30, -0.42, 0), depth=0.10),
              A(("P3",), (0.48, -0.48, 0), depth=0.05), max_contraction=0.03, zone_angle_deg=18,
              r_start=0.9, r_finish=1.25, group="cheek"),
    MuscleDef("orbicularis_oris", "sphincter", A(("P1", "P2", "P3", "P4"), (0.0, 0.0, -0.05)),
              max_contraction=0.015, semi_x=1.45, semi_y=1.0, depth=0.22, bilateral=False, group="mouth"),
    MuscleDef("depressor_labii_inferioris", "sheet", A(("P2",), (0.0, -0.40, 0), depth=0.08),
              A(("P2",), depth=0.02), max_contraction=0.025, half_width=0.2, r_start=0.9, r_finish=1.12,
              depth=0.2, bilateral=False, exclude="upper_lip", group="mouth"),
    # Our addition (module docstring): the lateral part of orbicularis oculi, which in a smile draws
    # the eye's outer corner and the skin around and below it inward and up (crow's feet, the cheek
    # raised). A sheet, so that the corner and its surroundings move alike; it leaves the lid
    # middles (behind its origin line) and the brows out.
    MuscleDef("orbicularis_oculi", "sheet", A(("P9",), (-0.14, 0.06, 0), depth=0.02),
              A(("P9",), (0.20, -0.08, 0), depth=0.02), max_contraction=0.03, half_width=0.12,
              r_start=0.5, r_finish=1.3, depth=0.25, exclude="brows", group="cheek"),
    # --- brows, driven by l5 ------------------------------------------------------------------
    MuscleDef("frontalis_inner", "linear", A(("P11",), (-0.02, 0.55, 0), depth=0.08), A(("P11",), depth=0.02),
              curve="brow", max_contraction=0.06, zone_angle_deg=28, r_start=1.0, r_finish=1.15, exclude="eyes",
              group="brow"),
    MuscleDef("frontalis_outer", "linear", A(("P13",), (-0.04, 0.5, 0), depth=0.08), A(("P13",), depth=0.02),
              curve="brow", max_contraction=0.05, zone_angle_deg=28, r_start=1.0, r_finish=1.15, exclude="eyes",
              group="brow"),
    MuscleDef("corrugator", "linear", A(("P11", "P12"), (0.04, -0.05, 0), depth=0.08), A(("P11",), depth=0.02),
              curve="brow", max_contraction=0.025, gain=0.5, zone_angle_deg=25, r_start=0.95, r_finish=1.2,
              exclude="eyes", group="brow"),
), jaw=JawDef(loose_parts=False))
"""Rig version 1, verbatim: the hand-placed rig of the first releases, which scenes rigged then keep
(:mod:`.rig_versions`). Never edit it (fields added to JawDef and LidDef since default to what it did).
Version 2 starts from its face muscles."""

BASE_DEFINITION = RigDefinition(muscles=tuple(m for m in FIRST_DEFINITION.muscles if m.curve != "brow") + (
    # --- brows, driven by l5 ------------------------------------------------------------------
    # The frontalis is a broad sheet over the forehead (our definition; SPEC §5 has linear brow muscles,
    # which cannot raise the forehead with the brows as the scans do: a cosine of 0.84 at best against
    # 0.91): one over each brow and one between them (the inner brows and the skin over the nose root,
    # which browInnerUp raises). Their fibres run up from the brows; they leave the lids to the eye curves.
    MuscleDef("frontalis", "sheet", A(("P11", "P13"), (0.0, 0.37, 0), depth=0.10), A(("P11", "P13"), (0.0, -0.17, 0), depth=0.02),
              curve="brow", max_contraction=0.10, half_width=0.42, r_start=0.78, r_finish=1.12, depth=0.58,
              exclude="eyes", group="brow"),
    MuscleDef("frontalis_medial", "sheet", A(("P11", "P12"), (0.0, 0.26, 0), depth=0.10),
              A(("P11", "P12"), (0.0, -0.33, 0), depth=0.02), curve="brow", max_contraction=0.10, half_width=0.49,
              r_start=0.67, r_finish=0.92, depth=0.58, bilateral=False, exclude="eyes", group="brow"),
    # The corrugator draws the brows together and down: a frown, the opposite of the raise that the brow
    # curve's full value is on the calibrated scale; off by default (gain 0), for the animator to dial in.
    replace(next(m for m in FIRST_DEFINITION.muscles if m.name == "corrugator"), gain=0.0),
))
"""The rig's structure (which muscles, of which kind, anchored on which landmarks) and the starting values
of what the calibration fits (:data:`FIT_FILE`)."""
del A

FIT_FILE = Path(__file__).with_name("rig_fit.json")
"""The values fitted to ICT-FaceKit's light-stage scans by ``scripts/calibrate_rig.py`` (which says
what it fitted, on which faces, and how well): per muscle by name, the lids and the jaw."""


def _replaced(obj, changes: dict):
    """A dataclass with ``changes`` applied; nested dicts go into nested dataclasses, lists become tuples."""
    kw = {}
    for key, value in changes.items():
        if not hasattr(obj, key):
            raise ValueError(f"the rig fit names {key!r}, which {type(obj).__name__} does not have")
        if isinstance(value, dict):
            value = _replaced(getattr(obj, key), value)
        elif isinstance(value, list):
            value = tuple(value)
        kw[key] = value
    return replace(obj, **kw)


def apply_fit(definition: RigDefinition, fit: dict) -> RigDefinition:
    """``definition`` with fitted values in place: ``fit["muscles"][name]`` (a muscle's fields),
    ``fit["lids"]`` and ``fit["jaw"]``, as ``scripts/calibrate_rig.py`` writes them."""
    names = {m.name for m in definition.muscles}
    unknown = sorted(set(fit.get("muscles", {})) - names)
    if unknown:
        raise ValueError(f"the rig fit names muscles the definition does not have: {', '.join(unknown)}")
    muscles = tuple(_replaced(m, fit.get("muscles", {}).get(m.name, {})) for m in definition.muscles)
    return RigDefinition(muscles=muscles, jaw=_replaced(definition.jaw, fit.get("jaw", {})),
                         lids=_replaced(definition.lids, fit.get("lids", {})))


FIT_FILE_V2 = Path(__file__).with_name("rig_fit_v2.json")
"""The fit of rig version 2, kept as it shipped (the jaw joint's narrow fade folded the skin over the
jaw's angle; the calibration's coordinate search found the wider one of version 3)."""


def _load_fit(path: Path = FIT_FILE) -> dict:
    import json

    return json.loads(path.read_text()) if path.exists() else {}


FIT_FILE_V3 = Path(__file__).with_name("rig_fit_v3.json")
"""The fit of rig version 3, kept as it shipped (its lids only turned and its jaw left everything above
the slit; version 4's lids also slide toward the nose, and its jaw draws the skin beside the corners)."""

LID_ATTACH = 0.1
"""Version 3 on: loose parts within this of a lid (eye distances) ride it, as lashes and the thin shells
over the eyes do in the scans (versions 1 and 2 left them where they were, and the lids closed through
them)."""
SECOND_DEFINITION = apply_fit(BASE_DEFINITION, _load_fit(FIT_FILE_V2))
"""Rig version 2, as it shipped: :data:`BASE_DEFINITION` with :data:`FIT_FILE_V2`."""
THIRD_BASE = replace(BASE_DEFINITION, lids=replace(BASE_DEFINITION.lids, attach=LID_ATTACH))
"""What version 3 added to :data:`BASE_DEFINITION` beside its fit (lashes riding the lids)."""
THIRD_DEFINITION = apply_fit(THIRD_BASE, _load_fit(FIT_FILE_V3))
"""Rig version 3, as it shipped: :data:`THIRD_BASE` with :data:`FIT_FILE_V3`."""
FOURTH_BASE = replace(THIRD_BASE, jaw=replace(THIRD_BASE.jaw, tilted_teeth=True))
"""What version 4 added beside its fit: version 3's, and the tilted cut between upper and lower mouth parts
(:func:`mouth_parts`; not fitted, it moves nothing of the face area the scans are compared over)."""
FIT_FILE_V4 = Path(__file__).with_name("rig_fit_v4.json")
"""The fit of rig version 4, kept as it shipped (its jaw's weight stepped from one lip to the other where
the lips' inner surfaces join, and folded them)."""
FOURTH_DEFINITION = apply_fit(FOURTH_BASE, _load_fit(FIT_FILE_V4))
"""Rig version 4, as it shipped: :data:`FOURTH_BASE` with :data:`FIT_FILE_V4`."""

JOIN_REACH = 0.1
"""E: version 5's :attr:`JawDef.join_reach`. Chosen on the calibration's training faces (ICT identities
0–4) among 0.03–0.2, where their jawOpen cosine is highest; ``bench/bench_scan_match.py`` reports the
held-out faces. From version 6 on the calibration fits it with the jaw's other knobs."""
FIFTH_BASE = replace(FOURTH_BASE, jaw=replace(FOURTH_BASE.jaw, join_reach=JOIN_REACH, skin_seams_only=True))
"""What version 5 added beside its fit: version 4's, the jaw's weights made harmonic where the lips'
surfaces join (:func:`smooth_across_joins`), and split lips told by the skin's own vertices alone
(:attr:`JawDef.skin_seams_only`)."""
FIT_FILE_V5 = Path(__file__).with_name("rig_fit_v5.json")
"""The fit of rig version 5, kept as it shipped (version 4's fit: its jaw was fitted before the joins were
smoothed, and where Laplace's smoothing met the lower lip's outer surface the skin bent at its kink)."""
FIFTH_DEFINITION = apply_fit(FIFTH_BASE, _load_fit(FIT_FILE_V5))
"""Rig version 5, as it shipped: :data:`FIFTH_BASE` with :data:`FIT_FILE_V5`."""

SIXTH_BASE = replace(FIFTH_BASE, jaw=replace(FIFTH_BASE.jaw, join_order=2, fused_join_reach=JOIN_REACH))
"""What version 6 added beside its fit: version 5's, with the joins smoothed by the biharmonic equation
(:attr:`JawDef.join_order` 2: no kink in the weight's slope where the smoothing ends), on fused lips
within version 5's reach of the corners (:attr:`JawDef.fused_join_reach`: the fit, made on split lips,
takes a wider one, which smoothed away the blend across a fused slit that parts it), and the jaw fitted
through the whole of its weights (:func:`jaw_field`, the joins' smoothing included, which version 5's
fit did not see)."""
FIT_FILE_V6 = Path(__file__).with_name("rig_fit_v6.json")
"""The fit of rig version 6, kept as it shipped (its medial frontalis, one sheet on the midline reaching
down to the nose, raised the nose's bridge with the brows)."""
SIXTH_DEFINITION = apply_fit(SIXTH_BASE, _load_fit(FIT_FILE_V6))
"""Rig version 6, as it shipped: :data:`SIXTH_BASE` with :data:`FIT_FILE_V6`."""

A = Anchor
SEVENTH_BASE = replace(SIXTH_BASE, muscles=tuple(
    # The inner brow raise: the medial frontalis of each side, a sheet whose fibres run up from the inner
    # brow, between the brow's middle and the face's, as in browInnerUp, which lifts both inner brows and
    # the forehead above them and hardly the nose (version 6's one sheet on the midline reached down the
    # nose's bridge). Its shape and place as the search on the part's own scan left them (identities
    # 0-4); the calibration fits them on from here (FIT_FILE).
    replace(m, bilateral=True, origin=A(("P11",), (-0.269, 0.261, 0.0), depth=0.008),
            insertion=A(("P11",), (-0.211, -0.399, 0.0), depth=0.002), half_width=0.625, r_start=0.422,
            r_finish=0.917, depth=0.633) if m.name == "frontalis_medial" else m
    for m in SIXTH_BASE.muscles))
"""What version 7 added beside its fit: version 6's, with the medial frontalis one sheet per side (above)."""
del A
FIT_FILE_V7 = Path(__file__).with_name("rig_fit_v7.json")
"""The fit of rig version 7, kept as it shipped (its seam sides told by height: on a scan-based head the
upper lip's edge moved 0.11 of the chin's motion with the opening jaw, the scan's own 0.06)."""
SEVENTH_DEFINITION = apply_fit(SEVENTH_BASE, _load_fit(FIT_FILE_V7))
"""Rig version 7, as it shipped: :data:`SEVENTH_BASE` with :data:`FIT_FILE_V7`."""

CURRENT_BASE = replace(SEVENTH_BASE, jaw=replace(SEVENTH_BASE.jaw, seam_sides="reach", seam_hold=True))
"""What version 8 added beside the fit: version 7's, with the lips' seam told by reach along the
surface (:attr:`JawDef.seam_sides`) and its middle held at each lip's own weight where the joins are
smoothed (:attr:`JawDef.seam_hold`). The definition the calibration fits; version 8 applied version 7's
fit unchanged (the README gives what that does to the jaw's figures on the training faces), version 9
the brows fitted again on it."""
FIT_FILE_V8 = Path(__file__).with_name("rig_fit_v8.json")
"""The fit of rig version 8, kept as it shipped (version 7's; its brows fitted with the parts weighed as
much as the whole raise, where the inner raise's baked key matched its scan at 0.899)."""
EIGHTH_DEFINITION = apply_fit(CURRENT_BASE, _load_fit(FIT_FILE_V8))
"""Rig version 8, as it shipped: :data:`CURRENT_BASE` with :data:`FIT_FILE_V8`."""
DEFAULT_DEFINITION = apply_fit(CURRENT_BASE, _load_fit())
"""The rig every mesh gets (version 9): :data:`CURRENT_BASE` with the scans' fit (:data:`FIT_FILE`)."""


@dataclass
class Regions:
    """Per-vertex geometry of a face mesh in its face frame.

    Attributes
    ----------
    face : (N, 3) float64
        Vertex face coordinates (u, v, w), units of E.
    jaw : (N,) float32
        Jaw weights.
    upper_lip, lower_lip : (N,) bool
        Vertices of the upper / lower lip region (above / below the mouth slit, near the mouth).
    eyeball : (N,) bool
        Vertices on the eyeballs (never moved by muscles or lids).
    lids : dict side → (upper (N,) float32, lower (N,) float32, centre (3,) object, upper_angle, lower_angle,
        slide (N,) float32, slide_axis (3,) face frame, slide_angle)
    separate_lips : bool
        Whether the mesh has separate lips (coincident but unconnected vertices along the slit). With
        fused lips the jaw weights blend across the lips, which then stretch as the mouth opens.
    radii : dict side → float
        Each eyeball's radius (E), from its centre to the lid margins.
    slit, beyond : (N,) float64
        Each vertex's height above the mouth slit, and its distance beyond the mouth corners (E): what
        the jaw weights are made of (:func:`jaw_weights`).
    half_mouth : float
        Half the mouth's width (E).
    seam : (K,) int or None
        Split lips' seam vertices, both lips' (None for fused lips), for :func:`jaw_field`.
    """

    face: np.ndarray
    jaw: np.ndarray
    upper_lip: np.ndarray
    lower_lip: np.ndarray
    eyeball: np.ndarray
    lids: dict
    separate_lips: bool = False
    radii: dict = field(default_factory=dict)
    slit: np.ndarray | None = None
    beyond: np.ndarray | None = None
    half_mouth: float = 0.0
    seam: np.ndarray | None = None


def _slit(q: dict, u: np.ndarray) -> np.ndarray:
    """Height v of the mouth slit at across-position u: a parabola through the corners and the
    middle of the lips, held level beyond the corners."""
    (u4, v4), (u3, v3) = q["P4"][:2], q["P3"][:2]
    um, vm = 0.5 * (q["P1"][:2] + q["P2"][:2])
    coef = np.polyfit([u4, um, u3], [v4, vm, v3], 2)
    inside = np.polyval(coef, np.clip(u, u4, u3))
    return inside


SEAM_GAP = 0.02
"""Lips made as two surfaces (split lips: a mouth that can open) show along the slit as vertex pairs
nearer than this (eye distances) that the mesh does not join by a short path: coincident vertices of a
cut, or the two lips' edges lying on each other as in a scan-based head."""


def _seam_pairs(p, edges, zone, gap):
    """Index pairs (into ``zone``) of vertices within ``gap`` of each other whose shortest path along the
    mesh is more than five times as long (or none): the two sides of a seam, not neighbours on one
    surface."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    from scipy.spatial import cKDTree

    pairs = cKDTree(p[zone]).query_pairs(gap, output_type="ndarray")
    if len(pairs) == 0:
        return pairs
    n = len(p)
    length = np.linalg.norm(p[edges[:, 0]] - p[edges[:, 1]], axis=1) + 1e-12
    graph = coo_matrix((length, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    starts, back = np.unique(zone[pairs[:, 0]], return_inverse=True)
    dist = dijkstra(graph, directed=False, indices=starts, limit=5 * gap)
    along = dist[back, zone[pairs[:, 1]]]
    return pairs[~np.isfinite(along)]


def _reach_from(p, edges, sets, limit):
    """Distance along the mesh's edges (shortest path, within ``limit``; inf beyond) from each vertex
    set of ``sets`` to every vertex: (len(sets), N). Each set is one virtual source joined to its
    vertices."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    n = len(p)
    length = np.linalg.norm(p[edges[:, 0]] - p[edges[:, 1]], axis=1) + 1e-12
    rows = np.concatenate([edges[:, 0]] + [np.full(len(x), n + k) for k, x in enumerate(sets)])
    cols = np.concatenate([edges[:, 1]] + list(sets))
    vals = np.concatenate([length, np.full(sum(len(x) for x in sets), 1e-12)])
    big = coo_matrix((vals, (rows, cols)), shape=(n + len(sets), n + len(sets))).tocsr()
    return dijkstra(big, directed=False, indices=list(range(n, n + len(sets))), limit=limit)[:, :n]


SEAM_SIDE_BAND = (0.08, 0.16)
"""E above (below) the slit: the band of the upper (lower) side's skin, in front of the mouth corners'
depth and inside the corners, from which a seam vertex's reach along the surface is measured
(:func:`_seam_sides`): just beyond the heights within which the seam is looked for (0.08, the mouth zone
of :func:`regions`), so that no seam vertex is a seed. Not tuned: bands from 0.06–0.12 to 0.10–0.20 tell
the same sides on every ICT face measured; from 0.04 the seeds reached seam vertices of the other lip
near the corners, and one sampled face's lips came out swapped there."""
SEAM_SIDE_LIMIT = 0.6
"""E: how far along the surface that reach is followed (further counts as this far)."""


def _seam_sides(p, edges, f, q, rel, beyond, eyeball, a, b, rule: str, unit: float):
    """The seam pairs' (``a``, ``b``: vertex indices) upper and lower members, by :attr:`JawDef.seam_sides`.

    "height": the member whose neighbours lie higher (face v) is the upper one. "reach": the member nearer
    along the mesh to the upper lip's outer skin (:data:`SEAM_SIDE_BAND`) than to the lower lip's, against
    the other member (by height where both are alike, as where neither lip's skin is within
    :data:`SEAM_SIDE_LIMIT`, or where the mesh has no skin in either band); a vertex in pairs on both sides
    goes by its own reach. A lip's edge is joined to its
    own lip's front by a short path and to the other lip's only round the corners or through the mouth,
    where heights tell little: the edges of a scan-based head's lips curl round each other, and a lip's
    edge can lie below its partner with its neighbours lower too."""
    if rule not in ("height", "reach"):
        raise ValueError(f"seam sides must be told by 'height' or 'reach', got {rule!r}")
    v = f[:, 1]
    total, count = np.zeros(len(v)), np.zeros(len(v))
    np.add.at(total, edges[:, 0], v[edges[:, 1]])
    np.add.at(total, edges[:, 1], v[edges[:, 0]])
    np.add.at(count, edges.ravel(), 1.0)
    nb = total / np.maximum(count, 1.0)
    a_up = nb[a] >= nb[b]
    if rule == "height":
        return np.where(a_up, a, b), np.where(a_up, b, a)
    lo, hi = SEAM_SIDE_BAND
    front = (f[:, 2] > q["P3"][2]) & (beyond < -0.05) & ~eyeball
    seeds = [np.flatnonzero(front & (rel > lo) & (rel < hi)), np.flatnonzero(front & (rel < -lo) & (rel > -hi))]
    if not all(len(x) for x in seeds):
        return np.where(a_up, a, b), np.where(a_up, b, a)
    du, dl = _reach_from(p, edges, seeds, SEAM_SIDE_LIMIT * unit)
    up = np.minimum(dl, SEAM_SIDE_LIMIT * unit) - np.minimum(du, SEAM_SIDE_LIMIT * unit)   # > 0: nearer the upper lip
    a_up = np.where(up[a] != up[b], up[a] > up[b], a_up)      # out of reach of both alike: by height
    upper, lower = np.where(a_up, a, b), np.where(a_up, b, a)
    both = np.intersect1d(upper, lower)
    if both.size:
        upper = np.setdiff1d(upper, both[up[both] < 0])
        lower = np.setdiff1d(lower, both[up[both] >= 0])
    return upper, lower


def _nearer_edge(p, edges, upper, lower, limit):
    """+1 / −1 for vertices nearer (along mesh edges, within ``limit``) to the ``upper`` / ``lower``
    vertex sets, 0 where neither is within reach."""
    du, dl = _reach_from(p, edges, [upper, lower], limit)
    side = np.where(du < dl, 1, -1)
    return np.where(np.isfinite(np.minimum(du, dl)), side, 0)


def _mouth_zone(beyond, rel, eyeball):
    """The vertices near the mouth's slit, between (and a little beyond) its corners: where split lips'
    seam is looked for and where their surfaces may join."""
    return (beyond < 0.05) & (np.abs(rel) < 0.08) & ~eyeball


def regions(rest, landmarks: dict, definition: RigDefinition = DEFAULT_DEFINITION, edges=None) -> Regions:
    """Per-vertex regions and weights of a face mesh (see :class:`Regions`).

    Parameters
    ----------
    rest : (N, 3) float
    landmarks : dict id → (3,)
    definition : RigDefinition
    edges : (E, 2) int, optional
        The mesh's edges. With them, a vertex on the mouth slit is put on the side of its neighbours,
        which is what tells the upper lip from the lower one where they touch; without them, the
        lips are told apart by height alone and blend over ``JawDef.lip_band``.
    """
    p = check_rest(rest)
    lm = check_landmarks(landmarks)
    frame = face_frame(lm)
    q = {k: frame.to_face(v) for k, v in lm.items()}
    f = frame.to_face(p)
    u, v, w = f[:, 0], f[:, 1], f[:, 2]

    # Eyeballs: vertices on or inside the sphere through the lid margins.
    eyeball = np.zeros(p.shape[0], dtype=bool)
    radii = {}
    for side, (up_id, lo_id, eye_id) in {"L": ("P5", "P7", "EYE_L"), "R": ("P6", "P8", "EYE_R")}.items():
        c = q[eye_id]
        r = 0.5 * (np.linalg.norm(q[up_id] - c) + np.linalg.norm(q[lo_id] - c))
        radii[side] = r
        eyeball |= np.linalg.norm(f - c, axis=1) < 0.97 * r

    # Mouth: the slit, the lip regions, the jaw weights.
    slit = _slit(q, u)
    mouth_u = 0.5 * (q["P3"][0] + q["P4"][0])
    half_mouth = 0.5 * (q["P3"][0] - q["P4"][0])
    beyond = np.abs(u - mouth_u) - half_mouth          # > 0 outside the mouth corners
    rel = v - slit
    separate = False
    seam = None
    e = None if edges is None else np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if e is not None:
        # Separate lips show as unconnected vertex pairs along the slit (coincident where the mouth is a
        # cut, a hair apart where the two lips lie on each other, as on a scan-based head): they *are*
        # the slit. Fit it through them, and put each pair's members on the side of their neighbours.
        near_slit = _mouth_zone(beyond, rel, eyeball)
        if definition.jaw.skin_seams_only:
            parts = _parts(len(p), e)
            if parts is not None:
                near_slit &= parts[1] == parts[3]
        zone = np.flatnonzero(near_slit)
        if zone.size > 1:
            from scipy.spatial import cKDTree

            # Coincident vertices first (a cut mouth); else lips lying on each other (a scan-based head).
            pairs = cKDTree(p[zone]).query_pairs(1e-7 * frame.unit, output_type="ndarray")
            if len(pairs) < 3:
                pairs = _seam_pairs(p, e, zone, SEAM_GAP * frame.unit)
            if len(pairs) >= 3:
                separate = True
                a, b = zone[pairs[:, 0]], zone[pairs[:, 1]]
                upper, lower = _seam_sides(p, e, f, q, rel, beyond, eyeball, a, b, definition.jaw.seam_sides,
                                           frame.unit)
                seam = np.unique(np.concatenate([upper, lower]))
                pu = np.concatenate([u[upper], [q["P3"][0], q["P4"][0]]])
                pv = np.concatenate([v[upper], [q["P3"][1], q["P4"][1]]])
                coef = np.polyfit(pu, pv, 2)
                rel = v - np.polyval(coef, np.clip(u, q["P4"][0], q["P3"][0]))
                # Height alone cannot tell the lips apart where they touch (a lip's underside can lie
                # level with the slit): a vertex near the slit belongs to the lip whose edge is
                # nearer along the surface.
                side = _nearer_edge(p, e, upper, lower, limit=0.12 * frame.unit)
                near = (np.abs(rel) < 0.04) & (beyond < 0.02) & (side != 0)
                rel = np.where(near, side * (np.abs(rel) + 0.003), rel)
    jaw_w = jaw_field(p, e, f, q, rel, beyond, eyeball, half_mouth, separate, definition.jaw, frame.unit,
                      seam=seam)
    pivot_w = q["JAW"][2]
    near_mouth = (np.abs(u - mouth_u) < 1.35 * half_mouth) & (v > q["P2"][1] - 0.45) & (v < q["N"][1]) \
        & (w > pivot_w)
    upper_lip = near_mouth & (rel > 0)
    lower_lip = near_mouth & (rel <= 0)

    lids = lid_weights(f, q, radii, eyeball, frame, definition.lids)
    return Regions(face=f, jaw=jaw_w.astype(np.float32), upper_lip=upper_lip, lower_lip=lower_lip,
                   eyeball=eyeball, lids=lids, separate_lips=separate, radii=radii, slit=rel, beyond=beyond,
                   half_mouth=float(half_mouth), seam=seam)


def jaw_field(p, edges, f, q: dict, rel, beyond, eyeball, half_mouth: float, separate: bool, J: JawDef,
              unit: float, inside=None, seam=None) -> np.ndarray:
    """The jaw's per-vertex weights (N,) float64 as the rig gives them: :func:`jaw_weights`, made smooth
    where split lips' surfaces join (:func:`smooth_across_joins`), the parts inside the mouth by side
    (:func:`mouth_parts`; ``inside``: that function's answer, where the caller has it already), none on
    the eyeballs. ``p``: the vertices (object units, ``unit`` to one E); ``edges`` None: by height alone;
    ``seam``: split lips' seam vertices (:attr:`Regions.seam`; those in the lips' middle keep their own
    weight where :attr:`JawDef.seam_hold`).
    The calibration (``scripts/calibrate_rig.py``) fits the jaw through this function."""
    jaw_w = jaw_weights(f, q, rel, beyond, half_mouth, separate, J)
    if edges is not None and J.join_reach > 0:
        # Split lips join inside the mouth and at the corners; fused lips join all along the slit, where
        # the weight's blend across the lips is what parts them: there only the corners' joins count.
        mouth = _mouth_zone(beyond, rel, eyeball)
        reach = J.join_reach if separate or J.fused_join_reach is None else J.fused_join_reach
        held = None
        if J.seam_hold and seam is not None:
            held = seam[beyond[seam] < -J.corner_reach * half_mouth]
        jaw_w = smooth_across_joins(p, edges, jaw_w, rel > 0, reach * unit,
                                    where=mouth if separate else mouth & (beyond > -0.05), order=J.join_order,
                                    keep=held)
    if edges is not None and J.loose_parts:
        if inside is None:
            inside = mouth_parts(f, edges, q, half_mouth, J.tilted_teeth)
        jaw_w = np.where(np.isnan(inside), jaw_w, inside)
    jaw_w[eyeball] = 0.0
    return jaw_w


def smooth_across_joins(p, edges, weights, upper, reach: float, where=None, order: int = 1, keep=None) -> np.ndarray:
    """Jaw weights ``weights`` (N,) made harmonic near where split lips' surfaces are one sheet.

    Split lips lie on each other in front, but a mesh joins them somewhere: inside the mouth (a
    scan-based head's lips curl in and meet) and at the corners. There an edge joins a vertex of the
    upper side (``upper``) to one of the lower, and the weight steps across it from the upper lip's to
    the lower lip's: the opening jaw pulls that one row of triangles through itself, and they turn
    over (rig version 4 did). Every vertex within ``reach`` (object units, along the
    edges) of such an edge gets instead the weight that solves Laplace's equation on the mesh (edges
    weighted by their inverse length), held at the weights around that zone: the weight goes from one
    lip's to the other's evenly along the joining sheet, which stretches as a real mouth's does.
    Nothing changes where the sides meet only across the split (no edge), nor on a part that has no
    such edge or lies wholly within reach of one. ``where`` (N,) bool, optional: only edges between two
    of these vertices count (the mouth: elsewhere the slit's height runs across the cheeks and the back
    of the head, where nothing joins two lips). ``keep`` (indices), optional: vertices left at their own
    weight, which then hold the solution around them as the zone's edge does.

    ``order`` 2 solves the biharmonic equation instead (the graph Laplacian applied twice, through the
    inverse degrees), held by the two rings of weights around the zone: the weight then also leaves the
    zone at the slope it finds there. Laplace's solution meets the weights around with a kink in slope,
    and on a lip's outer surface, where the zone ends, the opening jaw bent the skin at that kink.
    """
    from scipy.sparse import coo_matrix, diags
    from scipy.sparse.csgraph import connected_components
    from scipy.sparse.linalg import spsolve

    w = np.asarray(weights, dtype=np.float64)
    a, b = edges[:, 0], edges[:, 1]
    join = upper[a] != upper[b]
    if where is not None:
        join &= where[a] & where[b]
    seeds = np.unique(edges[join])
    if seeds.size == 0 or reach <= 0:
        return w
    n = len(p)
    zone = np.isfinite(_reach_from(p, edges, [seeds], reach)[0])
    if keep is not None:
        zone[keep] = False                  # these keep their own weight, and hold the zone's around them
    k = 1.0 / (np.linalg.norm(p[a] - p[b], axis=1) + 1e-12)
    W = coo_matrix((np.concatenate([k, k]), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(n, n)).tocsr()
    _, part = connected_components(W, directed=False)
    held = np.zeros(part.max() + 1, dtype=bool)
    held[part[~zone]] = True
    zone &= held[part]                      # a part wholly within reach (a small piece) has nothing to hold it
    inside = np.flatnonzero(zone)
    if inside.size == 0:
        return w
    degree = np.asarray(W.sum(axis=1)).ravel()
    if order not in (1, 2):
        raise ValueError(f"join smoothing order must be 1 (harmonic) or 2 (biharmonic), got {order!r}")
    L = (diags(degree) - W).tocsr()
    if order == 2:
        L = (L @ diags(1.0 / np.maximum(degree, 1e-12)) @ L).tocsr()
    rows = L[inside]
    out = w.copy()
    out[inside] = spsolve(rows[:, inside].tocsc(), -(rows[:, np.flatnonzero(~zone)] @ w[~zone]))
    return out


def _parts(n: int, edges):
    """The mesh's connected parts: (count, label (N,), sizes (count,), the skin = the largest), or None
    for a mesh of one part (or none)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if n == 0 or len(e) == 0:
        return None
    count, label = connected_components(coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)),
                                        directed=False)
    if count < 2:
        return None
    sizes = np.bincount(label, minlength=count)
    return count, label, sizes, int(np.argmax(sizes))


def part_members(label: np.ndarray) -> list[np.ndarray]:
    """The vertex indices of each part (``label`` from :func:`_parts`), in one sort: a mesh of many
    loose parts (hair cards) costs no pass over the mesh per part."""
    order = np.argsort(label, kind="stable")
    return np.split(order, np.cumsum(np.bincount(label))[:-1])


def mouth_parts(f, edges, q: dict, half_mouth: float, tilted: bool = False) -> np.ndarray:
    """Jaw weights of the parts inside the mouth that are not the skin (teeth, gums, tongue made as
    pieces of their own): (N,) float, NaN for every other vertex.

    The parts in the mouth (their middle within the mouth's width, between the chin and the nose tip,
    behind the lips) are told upper from lower where their heights leave the widest gap (the teeth of
    the two jaws); a lower part follows the jaw whole (weight 1), an upper one stays (0). A part that
    reaches across that gap (gums and tongue in one piece) is split there, vertex by vertex.

    ``tilted`` (version 4 on): the heights are taken across a plane tilted front to back, the tilt
    that leaves the widest gap (:data:`TEETH_TILTS`). The teeth meet along a bite that rises toward
    the back of the mouth: where each tooth is a part of its own, the upper front teeth hang lower than
    the lower back ones, and a level cut sent them down with the jaw.
    """
    n = len(f)
    out = np.full(n, np.nan)
    parts = _parts(n, edges)
    if parts is None:
        return out
    count, label, sizes, skin = parts
    centre = np.zeros((count, 3))
    for k in range(3):
        centre[:, k] = np.bincount(label, weights=f[:, k], minlength=count) / np.maximum(sizes, 1)
    mouth_u = 0.5 * (q["P3"][0] + q["P4"][0])
    lips_w = min(q["P1"][2], q["P2"][2])
    chin_v = q["P2"][1] - 0.6
    inside = [k for k in range(count) if k != skin and abs(centre[k, 0] - mouth_u) < 1.5 * half_mouth
              and chin_v < centre[k, 1] < q["N"][1] and centre[k, 2] < lips_w]
    if not inside:
        return out
    slope = 0.0
    if tilted and len(inside) >= 2:         # the tilt whose cut leaves the widest gap (level on a tie)
        widest = -1.0
        for b in TEETH_TILTS:
            g = np.diff(np.sort(centre[inside, 1] - b * centre[inside, 2])).max()
            if g > widest + 1e-9 or (abs(g - widest) <= 1e-9 and abs(b) < abs(slope)):
                widest, slope = g, b
    height = f[:, 1] - slope * f[:, 2]
    centre_h = centre[:, 1] - slope * centre[:, 2]
    heights = np.sort(centre_h[inside])
    if len(heights) >= 2:
        gaps = np.diff(heights)
        split = float(heights[np.argmax(gaps)] + 0.5 * gaps.max())
    else:                                   # one part: the gap in its own vertices' heights
        vv = np.sort(height[label == inside[0]])
        gaps = np.diff(vv)
        split = float(vv[np.argmax(gaps)] + 0.5 * gaps.max()) if len(vv) > 1 else float(vv[0]) - 1.0
    for k in inside:
        member = label == k
        lo, hi = height[member].min(), height[member].max()
        tall = np.ptp(f[member, 1]) > MOUTH_PART_SPAN       # its own height: a tilted cut lengthens a tooth
        if lo < split < hi and tall:
            out[member] = 1.0 - _smoothstep(split - 0.03, split + 0.03, height[member])
        else:
            out[member] = 1.0 if centre_h[k] < split else 0.0
    return out


TEETH_TILTS = np.tan(np.radians(np.arange(-60.0, 61.0, 1.0)))
"""The tilts tried for the cut between upper and lower mouth parts (:func:`mouth_parts`): height less
this times depth, for tilts from −60° to 60° in 1° steps."""


MOUTH_PART_SPAN = 0.3
"""E: a part inside the mouth taller than this that reaches across the upper/lower split (gums and tongue
in one piece) is split vertex by vertex; smaller ones (a tooth) go whole to one side."""


UPPER_GATE = 0.05
"""E: the jaw's weight above the slit (:attr:`JawDef.upper_middle` …) fades in over this depth in front of
the mouth corners' depth: behind it lie the lips' inner surfaces, which a scan-based head joins into one
sheet inside the mouth, and which folded where that weight reached them."""


def jaw_weights(f, q: dict, rel, beyond, half_mouth: float, separate: bool, J: JawDef) -> np.ndarray:
    """The jaw's per-vertex weights (N,) float64 from the vertices' face coordinates ``f``, their height
    above the mouth slit ``rel`` and their distance beyond the mouth corners ``beyond`` (both in E,
    :class:`Regions` ``slit`` and ``beyond``)."""
    v, w = f[:, 1], f[:, 2]
    lip_band = 0.004 if separate else J.lip_band
    lateral = _smoothstep(0.0, J.lateral_reach, beyond)
    band = lip_band + (J.cheek_band - lip_band) * lateral
    lo = -0.5 * lip_band * (1 - lateral) - J.cheek_below * lateral
    jaw_w = J.weight_max * (1.0 - _smoothstep(lo, lo + band, rel))
    # The mouth corners follow the jaw only a little (the lower lip stretches toward them): near the
    # slit and the corners the weight falls to corner_weight.
    corner = _smoothstep(-J.corner_reach * half_mouth, 0.0, beyond) * (1.0 - _smoothstep(0.0, J.corner_depth, -rel))
    jaw_w *= 1.0 - (1.0 - J.corner_weight) * corner
    if J.upper_middle or J.upper_corner:
        toward = _smoothstep(-J.upper_reach * half_mouth, 0.0, beyond)
        upper = (J.upper_middle + (J.upper_corner - J.upper_middle) * toward) * (1.0 - _smoothstep(0.0, J.upper_height, rel))
        upper *= _smoothstep(q["P3"][2] - UPPER_GATE, q["P3"][2], w)     # the skin, not the lips' inner sheet
        jaw_w = np.where(rel > 0, np.maximum(jaw_w, upper), jaw_w)
    pivot_w = q["JAW"][2]
    jaw_w *= _smoothstep(pivot_w - J.behind_fade, pivot_w + J.behind_fade, w)   # nothing behind the jaw joint
    chin_v = q["P2"][1] - J.chin_drop
    jaw_w *= _smoothstep(chin_v - J.neck_fade, chin_v, v)                      # fade out down the neck
    return jaw_w


def lid_weights(f, q: dict, radii: dict, eyeball, frame: FaceFrame, L: LidDef) -> dict:
    """The eyelids' weights by the angle about each eyeball centre's horizontal axis (see
    :class:`Regions` ``lids``), from the vertices' face coordinates ``f`` and the landmarks'
    ``q``, the eyeballs' radii and vertices."""
    lids = {}
    for side, (up_id, lo_id, corner_id, eye_id) in {"L": ("P5", "P7", "P9", "EYE_L"),
                                                    "R": ("P6", "P8", "P10", "EYE_R")}.items():
        c = q[eye_id]
        r = radii[side]
        d = f - c
        rho = np.linalg.norm(d, axis=1)
        ang = np.arctan2(d[:, 1], d[:, 2])            # 0 straight out of the face, + up
        a_up = math.atan2(*(q[up_id] - c)[[1, 2]])
        a_lo = math.atan2(*(q[lo_id] - c)[[1, 2]])
        a_meet = a_lo + L.meet * (a_up - a_lo)
        half_eye = abs(q[corner_id][0] - c[0]) * 1.05
        across = 1.0 - _smoothstep(L.across[0] * half_eye, L.across[1] * half_eye, np.abs(d[:, 0]))
        shell = (1.0 - _smoothstep(L.shell[0] * r, L.shell[1] * r, rho)) * (rho >= 0.97 * r)
        front = d[:, 2] > -0.2 * r
        up_fold = math.radians(L.upper_fold_deg)
        lo_fold = math.radians(L.lower_fold_deg)
        upper = (1.0 - _smoothstep(a_up + 0.25 * up_fold, a_up + up_fold, ang)) * (ang > a_meet)
        lower = (1.0 - _smoothstep(a_lo - 0.25 * lo_fold, a_lo - lo_fold, ang)) * (ang < a_meet)
        lower = lower * (ang > a_lo - lo_fold - 0.1)
        upper = upper * (ang < a_up + up_fold + 0.1)
        wu = (upper * across * shell * front).astype(np.float32)
        wl = (lower * across * shell * front).astype(np.float32)
        wu[eyeball] = 0.0
        wl[eyeball] = 0.0
        # The slide: both lids' bands (reaching slide_fold_deg below the lower margin and
        # slide_upper_fold_deg above the upper one), across a middle of its own. Toward the nose is −u
        # for the left eye (its outer corner at +u), +u for the right.
        out = 1.0 if q[corner_id][0] >= c[0] else -1.0
        s_fold = math.radians(L.slide_fold_deg)
        s_lower = (1.0 - _smoothstep(a_lo - 0.25 * s_fold, a_lo - s_fold, ang)) * (ang < a_meet)
        s_lower = s_lower * (ang > a_lo - s_fold - 0.1)
        s_across = 1.0 - _smoothstep(L.slide_across[0] * half_eye, L.slide_across[1] * half_eye,
                                     np.abs(out * d[:, 0] - L.slide_shift * half_eye))
        s_up_fold = math.radians(L.slide_upper_fold_deg)
        s_upper = (1.0 - _smoothstep(a_up + 0.25 * s_up_fold, a_up + s_up_fold, ang)) * (ang > a_meet)
        ws = ((s_lower + L.slide_upper * s_upper) * s_across * shell * front).astype(np.float32)
        ws[eyeball] = 0.0
        # A turn by +angle about −out·v moves the front of the eye (+w) by −out·u: toward the nose.
        lids[side] = (wu, wl, frame.to_object(c), a_up - a_meet, a_meet - a_lo,
                      ws, np.array([0.0, -out, 0.0]), L.slide / r if L.slide else 0.0)
    return lids


def _place(md: MuscleDef, q: dict, frame: FaceFrame, mirrored: bool, surface):
    origin = md.origin.mirrored() if mirrored else md.origin
    name = md.name + ((".R" if mirrored else ".L") if md.bilateral else "")
    o = frame.to_object(origin.resolve(q, surface))
    if md.kind == "sphincter":
        if md.size_of == "E":
            sx, sy = md.semi_x * frame.unit, md.semi_y * frame.unit
        else:
            half_mouth = 0.5 * frame.unit * np.linalg.norm(q["P3"] - q["P4"])
            lip_h = frame.unit * np.linalg.norm(q["P1"] - q["P2"])
            sx, sy = md.semi_x * half_mouth, md.semi_y * max(lip_h, 0.5 * half_mouth)
        return name, SphincterMuscle(name, tuple(o), tuple(frame.axes[0]), tuple(frame.axes[1]),
                                     semi_x=sx, semi_y=sy, depth=md.depth * frame.unit, k=md.k)
    ins = md.insertion.mirrored() if mirrored else md.insertion
    m = frame.to_object(ins.resolve(q, surface))
    length = float(np.linalg.norm(m - o))
    if length < 1e-9:
        raise ValueError(f"muscle {name!r}: origin and insertion coincide on this face")
    if md.kind == "linear":
        return name, LinearMuscle(name, tuple(o), tuple(m), math.radians(md.zone_angle_deg),
                                  md.r_start * length, md.r_finish * length, md.k)
    if md.kind == "sheet":
        return name, SheetMuscle(name, tuple(o), tuple(m), tuple(frame.axes[0]), md.half_width * frame.unit,
                                 md.r_start * length, md.r_finish * length, md.depth * frame.unit, md.k)
    raise ValueError(f"muscle {md.name!r}: unknown kind {md.kind!r}")


def loose_parts_inside(rest, edges) -> tuple[np.ndarray, int]:
    """Vertices of loose parts inside the head: eyeballs, teeth, a tongue modelled as separate pieces of
    the same mesh, which no muscle should move as if they were skin.

    The skin is the largest connected part; every other part that is smaller than a quarter of the
    mesh and lies wholly within the skin's bounding box counts. Returns ``(mask (N,) bool, parts)``.
    """
    p = check_rest(rest)
    n = len(p)
    mask = np.zeros(n, bool)
    found = _parts(n, edges)
    if found is None:
        return mask, 0
    count, label, sizes, skin = found
    lo, hi = p[label == skin].min(axis=0), p[label == skin].max(axis=0)
    parts = 0
    for k in np.flatnonzero((np.arange(count) != skin) & (sizes < 0.25 * n)):
        part = label == k
        q = p[part]
        if np.all(q.min(axis=0) >= lo) and np.all(q.max(axis=0) <= hi):
            mask |= part
            parts += 1
    return mask, parts


def _lid_riders(p, loose, skin, edges, reach, eyes):
    """Loose vertices that ride the lids: those of ``loose`` (excluded from the muscles, not on an
    eyeball) within ``reach`` of a ``skin`` vertex, on parts that are not part of an eye: not a ball
    (a sphere all round), and not centred within an eyeball's sphere (``eyes``: (centre, radius) each;
    an iris or a cornea modelled apart). Returns (their indices, the skin vertex each sits on), or
    None."""
    from scipy.spatial import cKDTree

    from .mesh_landmarks import fit_sphere

    keep = np.flatnonzero(skin)
    found = _parts(len(p), edges) if edges is not None else None
    if keep.size == 0 or not loose.any():
        return None
    tree = cKDTree(p[keep])
    if found is None:                       # no parts known: each vertex rides the skin nearest it
        idx = np.flatnonzero(loose)
        dist, near = tree.query(p[idx])
        return idx[dist < reach], keep[near[dist < reach]]
    riders, under = [], []
    for whole in part_members(found[1]):
        members = whole[loose[whole]]
        if members.size == 0:
            continue
        part = p[whole]                     # an eye's part is told by all of it
        centre = part.mean(axis=0)
        if any(np.linalg.norm(centre - c) < r for c, r in eyes):
            continue
        if len(part) >= 20:
            _, r, spread = fit_sphere(part)
            if spread < 0.1 and np.ptp(part, axis=0).min() > r:
                continue                    # a ball: an eyeball
        if tree.query(p[members])[0].min() < reach:     # rides as one piece, with the skin nearest its middle
            riders.append(members)
            under.append(np.full(members.size, keep[tree.query(p[members].mean(axis=0))[1]]))
    if not riders:
        return None
    return np.concatenate(riders), np.concatenate(under)


def skin_surface(face_coords, usable=None, radius: float = 0.04):
    """A function ``(u, v) -> w`` giving the front-most skin at (u, v) (face coordinates, units of E),
    or None where the mesh has no vertex within ``radius``."""
    from scipy.spatial import cKDTree

    f = np.asarray(face_coords, dtype=np.float64)
    if usable is not None:
        f = f[np.asarray(usable, dtype=bool)]
    tree = cKDTree(f[:, :2])

    def surface(u, v):
        idx = tree.query_ball_point([u, v], radius)
        return float(f[idx, 2].max()) if idx else None

    return surface


def _lip_vertices(p, lm, reg: Regions, exclude) -> tuple[int, int] | None:
    """The mesh vertices nearest to P1 on the upper lip and to P2 on the lower lip (any vertex where
    the lips cannot be told apart); None for a mesh with a single vertex."""
    if p.shape[0] < 2:
        return None
    free = np.ones(p.shape[0], bool) if exclude is None else ~np.asarray(exclude, bool)
    out = []
    for pid, region in (("P1", reg.upper_lip), ("P2", reg.lower_lip)):
        pool = free & region if (free & region).any() else free if free.any() else np.ones(p.shape[0], bool)
        idx = np.flatnonzero(pool)
        out.append(int(idx[np.argmin(np.linalg.norm(p[idx] - lm[pid], axis=1))]))
    if out[0] == out[1]:
        return None
    return out[0], out[1]


def build_rig(rest, landmarks: dict, definition: RigDefinition = DEFAULT_DEFINITION,
              exclude=None, edges=None, regions_: Regions | None = None, jaw=None) -> Rig:
    """Fit the rig definition to one face mesh.

    Parameters
    ----------
    rest : (N, 3) float
        Rest positions, object space.
    landmarks : dict
        ``{id: (3,)}`` for every id of :data:`facedrive_addon.core.landmarks.LANDMARK_IDS`, object space.
    definition : RigDefinition
    exclude : (N,) bool, optional
        Vertices no muscle may move (teeth, tongue, …: a user mask).
    edges : (E, 2) int, optional
        The mesh's edges (see :func:`regions`); needed to keep separate lips apart.
    regions_ : Regions, optional
        Precomputed :func:`regions` of this mesh and these landmarks.
    jaw : (N,) float, optional
        Jaw weights chosen by the user (a vertex group), NaN where the rig's own weights stay.

    Returns
    -------
    Rig

    Raises
    ------
    ValueError
        Missing or impossible landmarks (named), bad rest positions.
    """
    p = check_rest(rest)
    lm = check_landmarks(landmarks)
    frame = face_frame(lm)
    q = {k: frame.to_face(v) for k, v in lm.items()}
    reg = regions(p, lm, definition, edges) if regions_ is None else regions_
    base_excl = reg.eyeball.copy()
    if exclude is not None:
        ex = np.asarray(exclude, dtype=bool)
        if ex.shape != (p.shape[0],):
            raise ValueError(f"exclude mask must have shape ({p.shape[0]},), got {ex.shape}")
        base_excl |= ex
    surface = skin_surface(reg.face, ~base_excl)
    eye_zone = np.zeros(p.shape[0], dtype=bool)
    for side, corner in (("L", "P9"), ("R", "P10")):
        wu, wl = reg.lids[side][0], reg.lids[side][1]
        eye_zone |= (wu > 0.2) | (wl > 0.2)
        eye_zone |= np.linalg.norm(reg.face[:, :2] - q[corner][:2], axis=1) < 0.035
    brow_zone = np.zeros(p.shape[0], dtype=bool)
    for inner, outer in (("P11", "P13"), ("P12", "P14")):
        a, b = q[inner][:2], q[outer][:2]
        ab = b - a
        t = np.clip((reg.face[:, :2] - a) @ ab / (ab @ ab), -0.3, 1.0)
        brow_zone |= np.linalg.norm(reg.face[:, :2] - (a + t[:, None] * ab), axis=1) < 0.035
    # Regions a muscle may leave alone. "eyes": the brows' muscles leave the lids and the eye corners
    # to the eye curves and the face curve (else raising the brows reads as opening the eyes and as a
    # smile); "brows": the eye-corner muscle leaves the brows to the brow curve.
    zones = {None: None, "upper_lip": reg.upper_lip, "lower_lip": reg.lower_lip, "eyes": eye_zone,
             "brows": brow_zone}
    muscles = []
    for md in definition.muscles:
        if md.curve not in CURVES:
            raise ValueError(f"muscle {md.name!r}: curve must be one of {CURVES}, got {md.curve!r}")
        if md.exclude not in zones:
            raise ValueError(f"muscle {md.name!r}: exclude must be one of "
                             f"{[z for z in zones if z]} or None, got {md.exclude!r}")
        mask = base_excl if zones[md.exclude] is None else base_excl | zones[md.exclude]
        excl = np.flatnonzero(mask)
        for mirrored in ((False, True) if md.bilateral else (False,)):
            name, muscle = _place(md, q, frame, mirrored, surface)
            muscles.append(RigMuscle(muscle, CURVES.index(md.curve), md.max_contraction * frame.unit,
                                     md.gain, excl, md.group))
    jd = definition.jaw
    jaw_w = reg.jaw
    if jaw is not None:
        chosen = np.asarray(jaw, dtype=np.float64)
        if chosen.shape != (p.shape[0],):
            raise ValueError(f"jaw weights must have shape ({p.shape[0]},), got {chosen.shape}")
        jaw_w = np.where(np.isnan(chosen), jaw_w, np.clip(chosen, 0.0, 1.0)).astype(np.float32)
    jaw = Jaw(pivot=lm["JAW"], axis=frame.axes[0], alpha=math.radians(jd.alpha_deg), weights=jaw_w,
              mode=jd.mode, omega=jd.omega, lips=_lip_vertices(p, lm, reg, exclude), up=frame.axes[1])
    lids = []
    riders = None
    if exclude is not None and definition.lids.attach > 0:
        eyes = [(lm[k], reg.radii[s] * frame.unit) for s, k in (("L", "EYE_L"), ("R", "EYE_R"))]
        riders = _lid_riders(p, np.asarray(exclude, bool) & ~reg.eyeball, ~base_excl, edges,
                             definition.lids.attach * frame.unit, eyes)
    for side, curve in (("L", CURVES.index("eye_l")), ("R", CURVES.index("eye_r"))):
        wu, wl, centre, up_angle, lo_angle, ws, slide_axis, slide_angle = reg.lids[side]
        if exclude is not None:
            wu = np.where(np.asarray(exclude, bool), 0, wu)
            wl = np.where(np.asarray(exclude, bool), 0, wl)
            ws = np.where(np.asarray(exclude, bool), 0, ws)
        if riders is not None:                     # lashes and eye shells turn with the lid they sit on
            rider, skin = riders
            wu, wl, ws = wu.copy(), wl.copy(), ws.copy()
            wu[rider], wl[rider], ws[rider] = wu[skin], wl[skin], ws[skin]
        slide = {} if not slide_angle else {"slide_axis": frame.direction(slide_axis), "slide_angle": slide_angle,
                                            "slide_weights": ws}
        lids.append(Eyelid(side, curve, centre, frame.axes[0], max(up_angle, 0.0), max(lo_angle, 0.0), wu, wl,
                           **slide))
    return Rig(muscles=tuple(muscles), jaw=jaw, eyelids=tuple(lids))
