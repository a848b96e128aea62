"""Every rig definition FaceDrive has shipped, by version, so that a scene rigged by an earlier release
still deforms as it did: a face object keeps the version it was set up with (``object.facedrive
.rig_version``), and Set Up Rig moves it to the newest.

Version 1: the hand-placed rig of the first releases (linear brow muscles, lids and jaw as placed by
hand, no parts inside the mouth following the jaw). Version 2: the first fit to ICT-FaceKit's scans
(``scripts/calibrate_rig.py``; :data:`.rigdef.SECOND_DEFINITION`). Version 3:
:data:`.rigdef.THIRD_DEFINITION`, the jaw refitted (a wider fade at the jaw joint: the skin over the
jaw's angle no longer folds). Version 4: :data:`.rigdef.FOURTH_DEFINITION`, refitted with the lids'
slide toward the nose (a real blink's lower lid slides medially more than it rises) and the jaw drawing
the skin above the slit down beside the mouth corners. Version 5: :data:`.rigdef.FIFTH_DEFINITION`,
version 4's fit with the jaw's weights made smooth where split lips' surfaces join (inside the mouth,
at the corners), which version 4 folded, and split lips told by the skin's own vertices (version 4 took
teeth lying against fused lips for a seam). Version 6: :data:`.rigdef.SIXTH_DEFINITION`, those joins
smoothed by the biharmonic equation (no kink in the weight's slope where the smoothing ends, at which
version 5 bent the lower lip), the jaw fitted again through its whole weights, and the brows fitted
also to each part's own scan (the inner raise to browInnerUp, the outer to browOuterUp). Version 7:
:data:`.rigdef.SEVENTH_DEFINITION`, the inner brow raise made by a medial frontalis on each side, above
the inner brow (version 6's one sheet on the midline raised the nose's bridge with the brows), and the
brows fitted again. Version 8: :data:`.rigdef.DEFAULT_DEFINITION`, version 7's fit with the lips' seam
told apart by reach along the surface (:attr:`.rigdef.JawDef.seam_sides`) and its middle kept at each lip's
own weight where the joins are smoothed (:attr:`.rigdef.JawDef.seam_hold`): where a scan-based head's lip
edges curl round each other, version 7 took the upper lip's edge for the lower's, and where they join close
behind the edges it smoothed the lower lip's weight onto the upper; either way the opening jaw drew the
upper lip down. Version 9: :data:`.rigdef.DEFAULT_DEFINITION`, version 8 with the brows fitted again,
each part's own scan weighed twice the whole raise (``scripts/calibrate_rig.py``'s ``PART_WEIGHT``), so that
the inner raise baked as browInnerUp matches its scan as issue 19 asks. Never edit a shipped version: add one.
"""
from __future__ import annotations

from .rigdef import (DEFAULT_DEFINITION, EIGHTH_DEFINITION, FIFTH_DEFINITION, FIRST_DEFINITION, FOURTH_DEFINITION, SECOND_DEFINITION,
                     SEVENTH_DEFINITION, SIXTH_DEFINITION, THIRD_DEFINITION, RigDefinition)

__all__ = ["RIG_VERSION", "FIRST_DEFINITION", "definition_of"]

RIG_VERSION = 9
"""The version new rigs get."""


def definition_of(version: int) -> RigDefinition:
    """The rig definition of a version (:data:`RIG_VERSION` for the newest)."""
    if version == 1:
        return FIRST_DEFINITION
    if version == 2:
        return SECOND_DEFINITION
    if version == 3:
        return THIRD_DEFINITION
    if version == 4:
        return FOURTH_DEFINITION
    if version == 5:
        return FIFTH_DEFINITION
    if version == 6:
        return SIXTH_DEFINITION
    if version == 7:
        return SEVENTH_DEFINITION
    if version == 8:
        return EIGHTH_DEFINITION
    if version == 9:
        return DEFAULT_DEFINITION
    raise ValueError(f"rig version {version} is not one this FaceDrive knows (1 … {RIG_VERSION}): the file was "
                     "rigged by a newer FaceDrive; update the add-on, or Set Up Rig again")
