"""FaceDrive's motion against real faces' (issue 16): every channel at 1 on ICT-FaceKit faces against the
light-stage scan's shape of the same expression (``scripts/scan_match.py`` says how it is measured).

    .venv/bin/python bench/bench_scan_match.py

Prints the cosine and magnitude ratio per channel for the ICT neutral and the identities the rig was not
fitted on (``scripts/calibrate_rig.py`` fits on identities 0–4), then the median and worst over all of
those; then the same over faces sampled from all 50 identity shapes (``ICT.sampled_face``, seeds
0–19: one identity shape alone above the first few is the neutral within a millimetre, so these are the
fair test of other faces). Goal: cosine ≥ 0.90 and ratio within 0.8–1.25 on every channel.
"""
from _common import REPO, ict_facekit, table  # noqa: E402  (sets the thread count first)

import sys

import numpy as np

sys.path.insert(0, str(REPO / "scripts"))

SAMPLED = 20
"""How many sampled faces are measured."""
SHOWN = 10
"""How many held-out identities get a row of their own (all count in the summary)."""


def main():
    ict = ict_facekit()
    if ict is None:
        return 1
    import scan_match as S
    from calibrate_rig import TRAIN

    from facedrive_addon.core.curves import CURVES

    held_out = [None] + [i for i in range(len(ict.identities)) if i not in TRAIN]
    figures = {}
    for face in held_out:
        figures[face] = S.match(ict, face)
    header = ["face"] + [f"fd_{c} cos / ratio" for c in CURVES]
    rows = [["neutral" if f is None else f"identity {f:02d}"] + [f"{m.cosine:.2f} / {m.ratio:.2f}" for m in ms]
            for f, ms in list(figures.items())[:SHOWN + 1]]
    print(f"ICT neutral and {len(held_out) - 1} identities the rig was not fitted on (fitted on {list(TRAIN)})")
    _summarise(rows, figures, header, CURVES)
    sampled = {seed: S.match_face(ict, ict.sampled_face(seed)) for seed in range(SAMPLED)}
    rows = [[f"sampled face {f:02d}"] + [f"{m.cosine:.2f} / {m.ratio:.2f}" for m in ms]
            for f, ms in list(sampled.items())[:SHOWN]]
    print(f"\n{SAMPLED} faces sampled from ICT's identity shapes (seeds 0–{SAMPLED - 1})")
    _summarise(rows, sampled, header, CURVES)
    return 0


def _summarise(rows, figures, header, curves):
    cos = np.array([[m.cosine for m in ms] for ms in figures.values()])
    ratio = np.array([[m.ratio for m in ms] for ms in figures.values()])
    rows.append([f"median of {len(figures)}"] + [f"{c:.2f} / {r:.2f}" for c, r in zip(np.median(cos, 0), np.median(ratio, 0))])
    far = np.abs(np.log(ratio))
    worst_ratio = ratio[np.argmax(far, axis=0), np.arange(len(curves))]
    rows.append(["worst"] + [f"{c:.2f} / {r:.2f}" for c, r in zip(cos.min(0), worst_ratio)])
    table(rows, header)
    met = [c for k, c in enumerate(curves) if cos[:, k].min() >= 0.9 and np.all((ratio[:, k] >= 0.8) & (ratio[:, k] <= 1.25))]
    print(f"goal (cosine ≥ 0.90, ratio 0.8–1.25 on every face) met by: {', '.join(met) or 'none'}")


if __name__ == "__main__":
    sys.exit(main())
