"""The face-depth model in facedrive_addon/core/face_depth.json: each point's depth from the neutral
frame's shape on the image, learnt from ICT-FaceKit's identity model (MIT; see ../shared/data).

    .venv/bin/python scripts/derive_face_depth.py [ict_facekit folder]

A turned head is told from an expression by where its points lie in depth (:mod:`.core.pose`). One
table of depths for everyone (``FACE_DEPTH``, ICT's neutral) misreads a face whose nose stands farther
out: the eye corners of faces sampled from ICT's identities lie 0.40–0.56 eye distances behind the
nose tip, against the neutral's 0.50. The shape a camera in front sees tells much of it (a long nose
stands out farther), so the depths are a linear function of the neutral frame's points on the image
(:func:`.core.pose.face_depth`), fitted here by ridge regression:

- faces: ICT's neutral plus its 50 identity shapes times standard normal weights
  (``ICT.sampled_face``: as different from each other as the scanned people are), seeds 1000–2999 to
  fit, 3000–3499 to choose the ridge weight and the augmentation; the tests' faces are seeds 0–9;
- each face also mirrored (a mirrored face is a face: the model comes out symmetric), seen turned by up
  to 6° and with its points shifted by tracking noise of 0.01 eye distances, as a neutral frame of a
  real clip is seen;
- features: the points but the lids relative to the nose tip in the eye-corner frame (x from P10 to
  P9, y up; :func:`.core.pose.depth_features`);
  outputs: each point's depth toward the camera, nose tip 0, in eye distances.

A face whose shape is unlike all of them (the features' squared Mahalanobis distance beyond what 99% of
the fitted examples reach) is not one the model knows: :func:`.core.pose.face_depth` then goes back to
the one table, by degrees up to twice that distance. The FGNet talking face as annotated and the
project's sample head are such faces (distances 70–85 and 126 against 36).

It prints the validation error of the eye corners' depth beside the one table's, and writes the model.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from ict import ICT  # noqa: E402

from facedrive_addon.core import points as P  # noqa: E402
from facedrive_addon.core.pose import FACE_DEPTH, depth_features  # noqa: E402

OUT = ROOT / "facedrive_addon" / "core" / "face_depth.json"
FIT, CHOOSE = range(1000, 3000), range(3000, 3500)
TURN_DEG, NOISE = 6.0, 0.01
RIDGES = (1e-3, 1e-2, 3e-2, 1e-1, 3e-1, 1.0)
MIRROR = [P.index_of(p.mirror) for p in P.POINTS]


def faces(ict: ICT, seeds) -> np.ndarray:
    """The fifteen points (3D, ICT's axes: x to the subject's left, y up, z out) of ``ICT.sampled_face``
    for each seed; the points are means of vertices, so a face's points are the neutral's plus the
    weighted shapes' (without making each whole mesh)."""
    base = ict.points(ict.neutral)
    shapes = np.stack([ict.points(ict.neutral + s) - base for s in ict.identities])
    return np.stack([base + np.tensordot(ict.sampled_weights(s), shapes, axes=1) for s in seeds])


def examples(points3d, rng, turn_deg=TURN_DEG, noise=NOISE):
    """(features, depths) of faces and their mirror images, each seen a little turned and noisy."""
    from scipy.spatial.transform import Rotation

    mirrored = points3d[:, MIRROR] * (-1.0, 1.0, 1.0)
    p = np.concatenate([points3d, mirrored])
    e = np.linalg.norm(p[:, P.index_of("P9")] - p[:, P.index_of("P10")], axis=1)
    rel = (p - p[:, P.NOSE:P.NOSE + 1]) / e[:, None, None]
    depth = rel[..., 2]
    turn = Rotation.from_euler("yxz", rng.uniform(-turn_deg, turn_deg, (len(p), 3)), degrees=True).as_matrix()
    seen = np.einsum("fij,fpj->fpi", turn, rel)[..., :2] + rng.normal(0.0, noise, (len(p), P.N_POINTS, 2))
    return depth_features(seen), depth


def ridge(F, Z, lam):
    """Z ≈ F W + b by ridge regression on standardised features: (W, b)."""
    mu, sd = F.mean(axis=0), F.std(axis=0)
    sd[sd == 0] = 1.0
    A = (F - mu) / sd
    W = np.linalg.solve(A.T @ A + lam * len(A) * np.eye(A.shape[1]), A.T @ (Z - Z.mean(axis=0)))
    W = W / sd[:, None]
    return W, Z.mean(axis=0) - mu @ W


def derive(folder: Path, report=print) -> dict:
    """The model as ``face_depth.json`` holds it, the ridge weight chosen on the validation faces."""
    ict = ICT(folder)
    rng = np.random.default_rng(0)
    F, Z = examples(faces(ict, FIT), rng)
    Fv, Zv = examples(faces(ict, CHOOSE), rng)
    corners = [P.index_of("P9"), P.index_of("P10")]
    one_table = float(np.sqrt(np.mean((np.asarray(FACE_DEPTH)[corners] - Zv[:, corners]) ** 2)))
    best = None
    for lam in RIDGES:
        W, b = ridge(F, Z, lam)
        err = float(np.sqrt(np.mean((Fv @ W + b - Zv)[:, corners] ** 2)))
        report(f"ridge {lam:g}: eye corners' depth RMSE {err:.4f} eye distances (one table: {one_table:.4f})")
        if best is None or err < best[0]:
            best = (err, lam, W, b)
    err, lam, W, b = best
    # How typical a face's shape is of the faces fitted on: the squared Mahalanobis distance of its
    # features, and the value that 99% of the fitted examples stay within.
    mean = F.mean(axis=0)
    inverse = np.linalg.pinv(np.cov(F.T))
    d = F - mean
    typical = float(np.percentile(np.einsum("fi,ij,fj->f", d, inverse, d), 99))
    return {
        "about": "Each point's depth (eye distances toward the camera, nose tip 0) = features @ weights + "
                 "bias, features from pose.depth_features; fitted by scripts/derive_face_depth.py on faces "
                 "sampled from ICT-FaceKit's identity model (MIT licence, see ../shared/data)",
        "ridge": lam, "validation_rmse_eye_corners": round(err, 4), "one_table_rmse_eye_corners": round(one_table, 4),
        "weights": np.round(W, 6).tolist(), "bias": np.round(b, 6).tolist(),
        "lowest": np.round(Z.min(axis=0), 4).tolist(), "highest": np.round(Z.max(axis=0), 4).tolist(),
        "mean": np.round(mean, 6).tolist(), "inverse_covariance": np.round(inverse, 4).tolist(),
        "typical": round(typical, 3),
    }


def main(folder: Path) -> int:
    model = derive(folder)
    OUT.write_text(json.dumps(model, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)} (ridge {model['ridge']:g})")
    return 0


if __name__ == "__main__":
    here = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "ict_facekit"
    sys.exit(main(here))
