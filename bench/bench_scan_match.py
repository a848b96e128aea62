"""FaceDrive's motion against real faces' (issue 16): every channel at 1 on ICT-FaceKit faces against the
light-stage scan's shape of the same expression (``scripts/scan_match.py`` says how it is measured).

    .venv/bin/python bench/bench_scan_match.py

Prints the cosine and magnitude ratio per channel for the ICT neutral and the identities the rig was not
fitted on (``scripts/calibrate_rig.py`` fits on identities 0–4), then the median and worst over all of
those; then the same over faces sampled from all 50 identity shapes (``ICT.sampled_face``, seeds
0–19: one identity shape alone above the first few is the neutral within a millimetre, so these are the
fair test of other faces). Goal: cosine ≥ 0.90 and ratio within 0.8–1.25 on every channel.

After each table, the open jaw's folds on the same faces (``scripts/scan_match.py``'s ``folds``): how many
of the face's triangles turn over and the 99th percentile of the bend between neighbours, against the
scan's own jawOpen on that face. Goal: no more triangles turned than the scan turns, the bend within 30°.
Then how far the open jaw moves the upper lip's inner edge against the chin (``scan_match.upper_lip_share``;
goal: below 0.1 on every face). Then the ARKit keys Bake ARKit Shape Keys makes on those faces against the
scans of those shapes (issue 19: cosine ≥ 0.90).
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
    figures, folds, keys = {}, {}, {}
    for face in held_out:
        figures[face], folds[face], keys[face] = _measure(S, ict, ict.face(face))
    header = ["face"] + [f"fd_{c} cos / ratio" for c in CURVES]
    rows = [["neutral" if f is None else f"identity {f:02d}"] + [f"{m.cosine:.2f} / {m.ratio:.2f}" for m in ms]
            for f, ms in list(figures.items())[:SHOWN + 1]]
    print(f"ICT neutral and {len(held_out) - 1} identities the rig was not fitted on (fitted on {list(TRAIN)})")
    _summarise(rows, figures, header, CURVES)
    _folds(folds)
    _keys(keys)
    sampled, sampled_folds, sampled_keys = {}, {}, {}
    for seed in range(SAMPLED):
        sampled[seed], sampled_folds[seed], sampled_keys[seed] = _measure(S, ict, ict.sampled_face(seed))
    rows = [[f"sampled face {f:02d}"] + [f"{m.cosine:.2f} / {m.ratio:.2f}" for m in ms]
            for f, ms in list(sampled.items())[:SHOWN]]
    print(f"\n{SAMPLED} faces sampled from ICT's identity shapes (seeds 0–{SAMPLED - 1})")
    _summarise(rows, sampled, header, CURVES)
    _folds(sampled_folds)
    _keys(sampled_keys)
    return 0


def _keys(keys):
    """The baked ARKit keys (Bake ARKit Shape Keys, issue 19) against the scans of those shapes."""
    names = list(next(iter(keys.values())))
    cos = np.array([[k[n][0] for n in names] for k in keys.values()])
    ratio = np.array([[k[n][1] for n in names] for k in keys.values()])
    table([[n, f"{np.median(cos[:, j]):.2f}", f"{cos[:, j].min():.2f}", f"{np.median(ratio[:, j]):.2f}",
            f"{ratio[:, j].min():.2f}–{ratio[:, j].max():.2f}"] for j, n in enumerate(names)],
          ["baked ARKit key", f"cosine, median of {len(keys)}", "worst", "ratio, median", "range"])
    met = [n for j, n in enumerate(names) if cos[:, j].min() >= 0.9]
    print(f"goal (cosine ≥ 0.90 on every face) met by: {', '.join(met) or 'none'}")


def _measure(S, ict, v):
    """The channels' matches on the face ``v``, the open jaw's folds (FaceDrive's and the scan's) and the
    baked ARKit keys' matches, from one rig of the face."""
    driver = S.rigged(ict, v)
    fields = S.channel_fields(ict, v, driver=driver)
    matches = [S.Match(c, *S.compare(fields[c], S.scan_field(ict, c))) for c in fields]
    ours, scan = v + fields["mouth"], v + ict.expressions["jawOpen"]
    return matches, (S.folds(ict, v, ours), S.folds(ict, v, scan), S.visible_folds(ict, v, ours),
                     S.visible_folds(ict, v, scan), S.upper_lip_share(ict, fields["mouth"]),
                     S.upper_lip_share(ict, ict.expressions["jawOpen"])), S.baked_keys(ict, v, driver=driver)


def _folds(folds):
    ours = np.array([f[0][:2] for f in folds.values()])
    scan = np.array([f[1][:2] for f in folds.values()])
    table([[f"median of {len(folds)}", f"{np.median(ours[:, 0]):.0f}", f"{np.median(scan[:, 0]):.0f}",
            f"{np.median(ours[:, 1]):.1f}", f"{np.median(scan[:, 1]):.1f}"],
           ["worst", f"{ours[:, 0].max():.0f}", f"{scan[:, 0].max():.0f}", f"{ours[:, 1].max():.1f}",
            f"{scan[:, 1].max():.1f}"]],
          ["open jaw", "triangles turned over", "scan's jawOpen", "bend p99 (°)", "scan's"])
    met = np.all(ours[:, 0] <= scan[:, 0]) and np.all(ours[:, 1] <= 30.0)
    print(f"goal (no more turned over than the scan, bend within 30° on every face): {'met' if met else 'not met'}")
    seen = np.array([f[2] for f in folds.values()])
    seen_scan = np.array([f[3] for f in folds.values()])
    table([[f"median of {len(folds)}", f"{np.median(seen[:, 0]):.0f}", f"{np.median(seen_scan[:, 0]):.0f}",
            f"{np.median(seen[:, 1]):.1f}", f"{np.median(seen_scan[:, 1]):.1f}"],
           ["worst", f"{seen[:, 0].max():.0f}", f"{seen_scan[:, 0].max():.0f}", f"{seen[:, 1].max():.1f}",
            f"{seen_scan[:, 1].max():.1f}"]],
          ["open jaw, the face seen at rest from the front", "turned over", "scan's", "largest bend (°)",
           "scan's"])
    met = np.all(seen[:, 0] == 0) and np.all(seen[:, 1] <= 30.0)
    print(f"goal on the face seen (none turned over, no edge bent by more than 30°): {'met' if met else 'not met'}")
    share = np.array([f[4] for f in folds.values()])
    share_scan = np.array([f[5] for f in folds.values()])
    print(f"the upper lip's inner edge moves {np.median(share):.3f} of the chin's motion (median; {share.max():.3f} at "
          f"worst; the scan's jawOpen {np.median(share_scan):.3f}, {share_scan.max():.3f}): goal below 0.1 on every face "
          f"{'met' if share.max() < 0.1 else 'not met'}")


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
