"""The face template of :mod:`facedrive_addon.core.mesh_landmarks` from ICT-FaceKit (MIT): the generic
face's surface (a farthest-point sample of its face area that keeps every landmark vertex), its normals,
its landmarks, and the main ways the scanned identities differ from it, all in the face frame
(:mod:`facedrive_addon.core.landmarks`: origin the nose tip, unit the eye-corner distance). Only the
identities in :data:`TRAIN` go in; the others are left for measuring (bench/bench_landmarks.py).
Writes ``facedrive_addon/core/face_template.npz``; tests/core/test_mesh_landmarks.py checks the file
against this.

    .venv/bin/python scripts/derive_face_template.py [ict_facekit folder]
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from ict import ICT  # noqa: E402
from scan_match import true_landmarks  # noqa: E402

from facedrive_addon.core.landmarks import face_frame  # noqa: E402

TRAIN = tuple(range(25))
"""The identities the template learns from; 25–49 are held out."""
N_POINTS = 1200
"""Surface points kept (the face area has 6706 vertices)."""
N_MODES = 10
"""Identity modes kept (the run prints the share of the training faces' differences they hold)."""
FACE_AREA = 6706
"""ICT's narrow face area: vertices 0–6705 (../shared/data/ict_facekit/README)."""
SURFACE_IDS = ("P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "P9", "P10", "P11", "P12", "P13", "P14", "N")
INNER_IDS = ("EYE_L", "EYE_R")


def _farthest(x: np.ndarray, n: int, keep: list[int]) -> np.ndarray:
    chosen = list(keep)
    d = np.min(np.linalg.norm(x[:, None] - x[chosen][None], axis=2), axis=1)
    while len(chosen) < n:
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, np.linalg.norm(x - x[i], axis=1))
    return np.array(chosen)


def _normals(ict: ICT, v: np.ndarray) -> np.ndarray:
    n = np.zeros_like(v)
    for f in ict.polygons:
        for k in range(1, len(f) - 1):
            c = np.cross(v[f[k]] - v[f[0]], v[f[k + 1]] - v[f[0]])
            n[[f[0], f[k], f[k + 1]]] += c
    return n / (np.linalg.norm(n, axis=1, keepdims=True) + 1e-30)


def face_template(folder: Path) -> dict:
    ict = ICT(folder)
    v0 = ict.neutral
    ids = SURFACE_IDS + INNER_IDS
    frame0 = face_frame(true_landmarks(ict, v0))
    keep = sorted({int(i) for i in ict.landmarks68 if i < FACE_AREA})
    sample = _farthest(frame0.to_face(v0[:FACE_AREA]), N_POINTS, keep)

    def in_frame(v):
        lm = true_landmarks(ict, v)
        fr = face_frame(lm)
        return fr.to_face(v[sample]), np.array([fr.to_face(lm[k]) for k in ids])

    faces = [in_frame(ict.face(i)) for i in TRAIN]
    pts = np.array([f[0] for f in faces])
    lms = np.array([f[1] for f in faces])
    mean_pts, mean_lms = pts.mean(axis=0), lms.mean(axis=0)
    diff = np.concatenate([(pts - mean_pts).reshape(len(pts), -1), (lms - mean_lms).reshape(len(lms), -1)], axis=1)
    _, s, vt = np.linalg.svd(diff, full_matrices=False)
    held = float((s[:N_MODES] ** 2).sum() / (s ** 2).sum())
    modes = (vt[:N_MODES] * (s[:N_MODES, None] / np.sqrt(len(pts)))).reshape(N_MODES, -1, 3)
    normals = _normals(ict, v0)[sample] @ frame0.axes.T
    return {"points": mean_pts.astype(np.float32), "normals": normals.astype(np.float32),
            "landmarks": mean_lms.astype(np.float32), "landmark_ids": np.array(ids),
            "modes": modes.astype(np.float32), "held": np.float64(held),
            "source": np.array("ICT-FaceKit (USC Institute for Creative Technologies, MIT licence): the generic "
                               f"face's surface, {N_POINTS} points of its face area, and the main modes of "
                               f"identities {TRAIN[0]}-{TRAIN[-1]}, in the face frame; "
                               "scripts/derive_face_template.py")}


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    d = face_template(folder)
    out = ROOT / "facedrive_addon" / "core" / "face_template.npz"
    np.savez_compressed(out, **d)
    print(f"{len(d['modes'])} modes hold {100 * d['held']:.1f}% of the training identities' differences; "
          f"wrote {out} ({out.stat().st_size // 1024} KB)")
