"""The face-points model in facedrive_addon/core/face_points.json: where the fifteen points of a face
nobody scanned lie on the image, learnt from ICT-FaceKit (MIT; see ../shared/data).

    .venv/bin/python scripts/derive_face_points.py [ict_facekit folder]

The automatic start (:mod:`.core.detect`) finds some points from image evidence (the lids, the brows,
the lips) and places the others from a template on the pupils; :mod:`.core.face_points` fits this model
to the found ones and puts the others where the fitted face has them. The examples:

- faces: ICT's neutral plus its 50 identity shapes times standard normal weights (``ICT.sampled_face``,
  seeds :data:`SEEDS`; the tests' and the benches' faces are seeds 0–29 and are not among them);
- each with :data:`PER_FACE` expressions: up to three of the 52 expression scans (``mouthClose`` left
  out, see ``derive_scan_reach.py``) at uniform weights, and none for some;
- each turned by up to :data:`TURN_DEG` (yaw, pitch, roll) and seen by a camera in front (orthographic);
  half of them mirrored (a mirrored face is a face: the model comes out symmetric);
- each brought to one frame (the points' centroid at 0, the outer eye
  corners along +x at unit distance), then the principal components of the points about their mean.

It prints the share of the examples' spread that the kept modes hold and writes the model.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from derive_scan_reach import NOT_A_FACE  # noqa: E402
from ict import ICT  # noqa: E402

from facedrive_addon.core import points as P  # noqa: E402
from facedrive_addon.core.face_points import to_model_frame  # noqa: E402

SEEDS = range(1000, 1400)
PER_FACE = 8
TURN_DEG = (20.0, 15.0, 10.0)
N_MODES = 12
"""Modes kept: chosen on FGNet frames 0–999 (every 20th frame's automatic start; 8, 12 and 20 tie)."""


def examples(ict: ICT, seeds=SEEDS, per_face: int = PER_FACE, rng_seed: int = 0) -> np.ndarray:
    """(N, 15, 2) image points (x right, y down) of sampled faces, expressions and turns."""
    rng = np.random.default_rng(rng_seed)
    names = [n for n in ict.expressions if n not in NOT_A_FACE]
    shapes = np.stack([ict.expressions[n] for n in names])
    swap = [P.index_of(P.mirror_id(p.id)) for p in P.POINTS]
    out = []
    for s in seeds:
        face = ict.sampled_face(s)
        for _ in range(per_face):
            w = np.zeros(len(names))
            k = rng.integers(0, 4)
            w[rng.choice(len(names), k, replace=False)] = rng.uniform(0.0, 1.0, k)
            p = ict.points(face + np.tensordot(w, shapes, axes=1))
            R = Rotation.from_euler("yxz", rng.uniform(-1.0, 1.0, 3) * TURN_DEG, degrees=True).as_matrix()
            q = p @ R.T
            xy = np.c_[q[:, 0], -q[:, 1]]          # ICT: x toward the subject's left, y up
            if rng.random() < 0.5:
                xy = np.c_[-xy[:, 0], xy[:, 1]][swap]
            out.append(xy)
    return np.array(out)


def face_points(folder: Path) -> dict:
    ict = ICT(folder)
    S = np.array([to_model_frame(x) for x in examples(ict)])
    mean = S.mean(axis=0)
    _, s, vt = np.linalg.svd((S - mean).reshape(len(S), -1), full_matrices=False)
    var = s ** 2 / len(S)
    return {"source": "ICT-FaceKit (USC Institute for Creative Technologies, MIT licence): the fifteen points "
                      f"of {len(SEEDS)} faces sampled from its identity shapes, {PER_FACE} expressions each, "
                      f"turned by up to {TURN_DEG} degrees; scripts/derive_face_points.py",
            "axes": "image: x right (subject's left), y down; centroid 0, outer eye corners 1 apart along x",
            "held": round(float(var[:N_MODES].sum() / var.sum()), 4),
            "mean": np.round(mean, 5).tolist(),
            "modes": np.round(vt[:N_MODES].reshape(N_MODES, P.N_POINTS, 2), 5).tolist(),
            "spread": np.round(np.sqrt(var[:N_MODES]), 5).tolist()}


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    d = face_points(folder)
    out = ROOT / "facedrive_addon" / "core" / "face_points.json"
    out.write_text(json.dumps(d, indent=None) + "\n")
    print(f"{N_MODES} modes hold {100 * d['held']:.1f}% of the examples' spread; wrote {out}")
