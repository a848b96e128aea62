"""docs/open_jaw.jpg: the open jaw on an ICT-FaceKit face, from the front and from the side (cut down the
middle), at rest, by the rig's versions and by the light-stage scan's own jawOpen; triangles that turned
over are red (``scripts/scan_match.py``'s ``folds`` counts them over the face area; here the whole skin
near the mouth is drawn, the inner lips too).

    .venv/bin/python scripts/jaw_figure.py [--identity K] [--versions 4 5] [--out docs/open_jaw.jpg]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import scan_match as S  # noqa: E402
from ict import ICT  # noqa: E402

LIGHT = np.array([0.4, 0.6, 1.0]) / np.linalg.norm([0.4, 0.6, 1.0])
"""The front view's light, in the face frame (from above, left, in front)."""


def _normals(x, t):
    n = np.cross(x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]])
    return n / (np.linalg.norm(n, axis=1, keepdims=True) + 1e-12)


def main(argv=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    from facedrive_addon.core.landmarks import face_frame
    from facedrive_addon.core.rig_versions import RIG_VERSION, definition_of

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "ict_facekit")
    ap.add_argument("--identity", type=int, default=None, help="an ICT identity (default: the neutral)")
    ap.add_argument("--versions", type=int, nargs="+", default=[RIG_VERSION - 1, RIG_VERSION])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "open_jaw.jpg")
    a = ap.parse_args(argv)
    ict = ICT(a.data)
    v = ict.face(a.identity)
    frame = face_frame(S.true_landmarks(ict, v))
    shapes = {"rest": v}
    for version in a.versions:
        shapes[f"rig version {version}, fd_mouth = 1"] = v + S.channel_fields(ict, v, definition_of(version))["mouth"]
    shapes["scan: jawOpen"] = v + ict.expressions["jawOpen"]
    t = np.array([(f[0], f[k], f[k + 1]) for f in ict.polygons if max(f) < S.SKIN.stop for k in range(1, len(f) - 1)])
    rest = frame.to_face(v)
    c = rest[t].mean(axis=1)
    t = t[(np.abs(c[:, 0]) < 0.6) & (c[:, 1] > -1.0) & (c[:, 1] < 0.1) & (c[:, 2] > -1.2)]
    n0 = _normals(rest, t)
    fig, axes = plt.subplots(2, len(shapes), figsize=(3.6 * len(shapes), 6.6), constrained_layout=True)
    for k, (name, x) in enumerate(shapes.items()):
        f = frame.to_face(x)
        n = _normals(f, t)
        turned = np.einsum("ij,ij->i", n0, n) < 0
        for row, (across, depth, shade) in enumerate(((0, 2, np.clip(n @ LIGHT, 0.05, 1.0)),
                                                      (2, 0, np.clip(np.abs(n[:, 0]), 0.05, 1.0)))):
            order = np.argsort(f[t][:, :, depth].mean(axis=1))          # far first (painter's order)
            if row == 1:                                                 # the half left of the middle
                order = order[f[t[order]][:, :, 0].mean(axis=1) < 0.02]
            colour = np.stack([shade * 0.95, shade * 0.78, shade * 0.72, np.ones_like(shade)], axis=1)
            colour[turned] = (0.9, 0.0, 0.0, 1.0)
            ax = axes[row, k]
            ax.add_collection(PolyCollection(f[t[order]][:, :, [across, 1]], facecolors=colour[order],
                                             edgecolors="none"))
            ax.set_xlim(*((-0.6, 0.6) if row == 0 else (-1.2, 0.1)))
            ax.set_ylim(-1.0, 0.1)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f"{name}\n{turned.sum()} triangles turned over (red)", fontsize=9)
    who = "ICT neutral" if a.identity is None else f"ICT identity {a.identity}"
    fig.suptitle(f"{who}: the open jaw from the front (top) and from the side, cut down the middle (bottom)",
                 fontsize=10)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=80, pil_kwargs={"quality": 88})
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
