"""How far the tracker's edge points (lower lip, lids) move up and down the face over ICT-FaceKit's 53
expression scans, in eye distances: the reach of each point's edge search (``SCAN_REACH`` in
facedrive_addon/core/tracking.py; tests/core/test_scan_reach.py checks the table against this).

    .venv/bin/python scripts/derive_scan_reach.py [ict_facekit folder]

``mouthClose`` is left out: it is ICT's corrective shape, which closes the lips of ``jawOpen`` and moves
the lower lip up by a jaw's opening when applied alone, as no face does.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from ict import ICT  # noqa: E402

NOT_A_FACE = ("mouthClose",)


def scan_reach(folder: Path) -> dict[str, tuple[float, float]]:
    """Edge point id → (largest move up, largest move down), eye distances, rounded to 0.001."""
    from facedrive_addon.core import points as P
    from facedrive_addon.core.tracking import SCAN_REACH

    ict = ICT(folder)
    v0 = ict.neutral
    e = ict.eye_distance(v0)
    p0 = ict.points(v0)
    dy = np.array([(ict.points(v0 + off) - p0)[:, 1] / e      # Y is up in the scans
                   for name, off in ict.expressions.items() if name not in NOT_A_FACE])
    return {pid: (round(float(max(dy[:, P.index_of(pid)].max(), 0.0)), 3),
                  round(float(max(-dy[:, P.index_of(pid)].min(), 0.0)), 3)) for pid in SCAN_REACH}


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    print(scan_reach(folder))
