"""Every rig definition FaceDrive has shipped, by version, so that a scene rigged by an earlier release
still deforms as it did: a face object keeps the version it was set up with (``object.facedrive
.rig_version``), and Set Up Rig moves it to the newest.

Version 1: the hand-placed rig of the first releases (linear brow muscles, lids and jaw as placed by
hand, no parts inside the mouth following the jaw). Version 2: :data:`.rigdef.DEFAULT_DEFINITION`,
fitted to ICT-FaceKit's scans (``scripts/calibrate_rig.py``). Never edit a shipped version: add one.
"""
from __future__ import annotations

from .rigdef import DEFAULT_DEFINITION, Anchor as A, JawDef, MuscleDef, RigDefinition

__all__ = ["RIG_VERSION", "FIRST_DEFINITION", "definition_of"]

RIG_VERSION = 2
"""The version new rigs get."""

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
"""Version 1, verbatim (its JawDef and LidDef fields as they were then; fields added since default to what
version 1 did)."""


def definition_of(version: int) -> RigDefinition:
    """The rig definition of a version (:data:`RIG_VERSION` for the newest)."""
    if version == 1:
        return FIRST_DEFINITION
    if version == 2:
        return DEFAULT_DEFINITION
    raise ValueError(f"rig version {version} is not one this FaceDrive knows (1 … {RIG_VERSION}): the file was "
                     "rigged by a newer FaceDrive; update the add-on, or Set Up Rig again")
