"""The expression modes of :mod:`facedrive_addon.core.shape` from ICT-FaceKit's light-stage scans: how
the 53 expression shapes (``mouthClose`` left out, see ``derive_scan_reach.py``) move FaceDrive's fifteen
points on the generic neutral face, in its eye distances, and the main directions of those moves
(principal components about the neutral, no mean taken out). Writes ``facedrive_addon/core/face_shape.json``;
tests/core/test_shape.py checks the file against this.

    .venv/bin/python scripts/derive_face_shape.py [ict_facekit folder]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from derive_scan_reach import NOT_A_FACE  # noqa: E402
from ict import ICT  # noqa: E402

N_MODES = 12
"""Modes kept (the run prints the share of the scans' motion of the points they hold)."""


def face_shape(folder: Path) -> dict:
    ict = ICT(folder)
    v0 = ict.neutral
    e = ict.eye_distance(v0)
    p0 = ict.points(v0)
    moves = np.array([(ict.points(v0 + off) - p0) / e for name, off in ict.expressions.items()
                      if name not in NOT_A_FACE])                       # (S, 15, 3)
    _, s, vt = np.linalg.svd(moves.reshape(len(moves), -1), full_matrices=False)
    held = float((s[:N_MODES] ** 2).sum() / (s ** 2).sum())
    modes = np.round(vt[:N_MODES].reshape(N_MODES, -1, 3), 5)
    spread = np.round(s[:N_MODES] / np.sqrt(len(moves)), 5)
    return {"source": "ICT-FaceKit (USC Institute for Creative Technologies, MIT licence): the principal "
                      f"directions of how its {len(moves)} expression scans move the fifteen points on the "
                      "generic neutral face; scripts/derive_face_shape.py",
            "axes": "x toward the subject's left, y up, z toward a camera in front of the face; eye distances",
            "held": round(held, 4), "spread": spread.tolist(), "modes": modes.tolist()}


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    d = face_shape(folder)
    out = ROOT / "facedrive_addon" / "core" / "face_shape.json"
    out.write_text(json.dumps(d, indent=None) + "\n")
    print(f"{len(d['modes'])} modes hold {100 * d['held']:.1f}% of the scans' motion; wrote {out}")
