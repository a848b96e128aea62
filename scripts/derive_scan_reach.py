"""How far the tracker's edge points (lower lip, lids) move up and down the face over ICT-FaceKit's 53
expression scans, in eye distances: the reach of each point's edge search (``SCAN_REACH`` in
facedrive_addon/core/tracking.py); and how far the upper lip's middle moves across the mouth from its
place between the mouth corners (``SCAN_ACROSS``). tests/core/test_scan_reach.py checks the tables
against this.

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


def scan_across(folder: Path) -> dict[str, float]:
    """Lip point id → the largest move across the mouth from its place along the mouth corners' line
    (as far along it as on the neutral, in eye distances), rounded to 0.001."""
    from facedrive_addon.core import points as P
    from facedrive_addon.core.tracking import SCAN_ACROSS

    ict = ICT(folder)
    v0 = ict.neutral
    e = ict.eye_distance(v0)
    right, left = P.index_of("P4"), P.index_of("P3")

    def across(p, i):
        ax = p[left, :2] - p[right, :2]
        return (p[i, :2] - p[right, :2]) @ ax / (ax @ ax), float(np.linalg.norm(ax))

    p0 = ict.points(v0)
    out = {}
    for pid in SCAN_ACROSS:
        i = P.index_of(pid)
        at0, _ = across(p0, i)
        moves = [abs(at - at0) * w / e for at, w in (across(ict.points(v0 + off), i)
                                                     for name, off in ict.expressions.items() if name not in NOT_A_FACE)]
        out[pid] = round(float(max(moves)), 3)
    return out


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    print(scan_reach(folder))
    print(scan_across(folder))
