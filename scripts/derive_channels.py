"""The extra channels' table (``facedrive_addon/core/channels.json``) from ICT-FaceKit's light-stage scans
(MIT): how each ARKit shape that an extra channel stands for moves FaceDrive's mouth points (P1 … P4) and
brow points (P11 … P14) on the image plane of a camera in front of the generic neutral face, in the
eye-corner frame (:func:`facedrive_addon.core.curves.eye_frame`), as :mod:`facedrive_addon.core.channels`
unmixes them.

    .venv/bin/python scripts/derive_channels.py [ict_facekit folder]      # writes the table
    .venv/bin/python scripts/derive_channels.py --check [folder]          # exits 1 where it differs

tests/core/test_channels.py checks the shipped table against this.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from derive_full_range import _image  # noqa: E402
from ict import ICT  # noqa: E402

TABLE = ROOT / "facedrive_addon" / "core" / "channels.json"

MOUTH_SHAPES = {
    "jawOpen": ("jawOpen",),
    "mouthSmileLeft": ("mouthSmile_L",), "mouthSmileRight": ("mouthSmile_R",),
    "mouthStretchLeft": ("mouthStretch_L",), "mouthStretchRight": ("mouthStretch_R",),
    "mouthPucker": ("mouthPucker",),
    "jawLeft": ("jawLeft",), "jawRight": ("jawRight",),
    "mouthLeft": ("mouthLeft",), "mouthRight": ("mouthRight",),
}
"""The shapes the mouth points' motion is unmixed into: ARKit name → ICT's scans summed for it."""
BROW_SHAPES = {
    "browInnerUp": ("browInnerUp_L", "browInnerUp_R"),
    "browOuterUpLeft": ("browOuterUp_L",), "browOuterUpRight": ("browOuterUp_R",),
}
MOUTH_POINTS = ("P1", "P2", "P3", "P4")
BROW_POINTS = ("P11", "P12", "P13", "P14")


def table(folder: Path) -> dict:
    from facedrive_addon.core import points as P

    ict = ICT(folder)
    rest = _image(ict)

    def columns(shapes, ids):
        idx = [P.index_of(i) for i in ids]
        return {name: [round(float(v), 4) for v in (_image(ict, scans) - rest)[idx].ravel()]
                for name, scans in shapes.items()}

    return {
        "source": "ICT-FaceKit (USC Institute for Creative Technologies, MIT licence): how its expression scans "
                  "move FaceDrive's points on the generic neutral face; scripts/derive_channels.py",
        "axes": "the eye-corner frame of a camera in front of the face: x toward the subject's left, y up, "
                "unit the outer eye corners' distance; each column lists x, y of every point in turn",
        "mouth_points": list(MOUTH_POINTS),
        "mouth": columns(MOUTH_SHAPES, MOUTH_POINTS),
        "brow_points": list(BROW_POINTS),
        "brow": columns(BROW_SHAPES, BROW_POINTS),
    }


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--check"]
    folder = Path(args[0]) if args else ROOT.parent / "shared" / "data" / "ict_facekit"
    new = table(folder)
    if "--check" in sys.argv:
        old = json.loads(TABLE.read_text())
        sys.exit(0 if old == new else f"{TABLE.name} differs from the scans' table: run without --check")
    TABLE.write_text(json.dumps(new, indent=1) + "\n")
    print(f"wrote {TABLE.relative_to(ROOT)}")
