"""docs/scan_match.png: per channel, the light-stage scan's expression beside FaceDrive's at curve = 1, on the
same ICT-FaceKit face (the neutral), seen from the front; colour is how far each point of the face moves
(both in the same scale, eye distances), arrows its motion across the picture.

    .venv/bin/python scripts/scan_figure.py [--identity K] [--out docs/scan_match.png]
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


def main(argv=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from facedrive_addon.core.curves import CURVES
    from facedrive_addon.core.landmarks import face_frame

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "ict_facekit")
    ap.add_argument("--identity", type=int, default=None, help="an ICT identity (default: the neutral)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "scan_match.png")
    a = ap.parse_args(argv)
    ict = ICT(a.data)
    v = ict.face(a.identity)
    frame = face_frame(S.true_landmarks(ict, v))
    q = frame.to_face(v[S.FACE_AREA])
    front = q[:, 2] > -0.9                                   # the skin a camera in front sees
    ours = S.channel_fields(ict, v)
    fig, axes = plt.subplots(2, len(CURVES), figsize=(3.0 * len(CURVES), 6.4), constrained_layout=True)
    for k, curve in enumerate(CURVES):
        scan = S.scan_field(ict, curve)
        cos, ratio = S.compare(ours[curve], scan)
        names = S.SCAN_OF[curve]
        shown = " + ".join(names) if len(names) < 3 else " + ".join(names[:2]) + "\n+ " + " + ".join(names[2:])
        fields = (("scan: " + shown, scan), (f"FaceDrive fd_{curve} = 1", ours[curve]))
        top = max(np.linalg.norm(f[S.FACE_AREA] @ frame.axes.T, axis=1).max() for _, f in fields) / frame.unit
        for row, (title, f) in enumerate(fields):
            d = (f[S.FACE_AREA] @ frame.axes.T / frame.unit)[front]
            p = q[front]
            ax = axes[row, k]
            ax.scatter(p[:, 0], p[:, 1], c=np.linalg.norm(d, axis=1), s=0.6, cmap="magma", vmin=0, vmax=top)
            step = slice(None, None, 23)
            ax.quiver(p[step, 0], p[step, 1], d[step, 0], d[step, 1], angles="xy", scale_units="xy", scale=1.0,
                      width=0.003, color="#2a9df4")
            ax.set_aspect("equal")
            ax.set_xlim(-0.9, 0.9)
            ax.set_ylim(-1.1, 1.05)
            ax.set_xticks([])
            ax.set_yticks([])
            label = title if row == 0 else f"{title}\ncosine {cos:.2f}, ratio {ratio:.2f}"
            ax.set_title(label, fontsize=8)
    who = "ICT neutral" if a.identity is None else f"ICT identity {a.identity}"
    fig.suptitle(f"{who}: the scans' expressions (top) and FaceDrive's (bottom); colour: motion, 0 … the "
                 "larger of the two (eye distances)", fontsize=9)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
