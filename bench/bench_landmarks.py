"""Landmarks found on head meshes (issue 16, item 1): :func:`facedrive_addon.core.mesh_landmarks.find_landmarks`
against the true landmarks, in eye-corner distances over the fifteen points.

    .venv/bin/python bench/bench_landmarks.py

Faces: the ICT neutral as its file lies, as Blender's OBJ import leaves it and turned; every ICT identity
(0–24 are the template's training set, 25–49 held out: the summary keeps them apart; they are the modes
of the scanned faces' differences, largest first, so that each one above the first few is the neutral
within a millimetre); faces sampled from all 50 (``ICT.sampled_face``: as different from the neutral as
the scanned people are, none of them scanned; the lips' constants were chosen on seeds 0–9, 10–29 are
held out), from their shape alone and painted as scripts/film_ict.py paints ICT's head (given as a
colour per vertex: the brows are read from it; the brows' constants were chosen on the sample head and
the painted ICT neutral, mesh_landmarks.BROW_CHOSEN_ON); the ICT neutral stretched along its axes beyond
any identity; the sample head and the project's second mesh (not made from ICT), from shape alone and
with their own colour. Goal: mean ≤ 0.05, max ≤ 0.10 on every face.
"""
from _common import REPO, ict_facekit, table  # noqa: E402  (sets the thread count first)

import sys
import time

import numpy as np

sys.path.insert(0, str(REPO / "scripts"))

TURNS = {"as in the file": (0, 0, 0), "Blender's OBJ import (x 90°, m)": None, "turned 25°, nod 10°, tilt 8°": (25, -10, 8),
         "turned 45°": (45, 0, 0), "turned -30°, nod 15°, tilt -10°": (-30, 15, -10)}
SAMPLED_HELD_OUT = range(10, 30)
"""Sampled faces the lip reading's constants were not chosen on (seeds 0–9 were)."""
STRETCHES = {"15% wider": (1.15, 1, 1), "8% longer": (1, 1.08, 1), "15% longer": (1, 1.15, 1),
             "flatter and narrower": (0.92, 1, 0.85), "narrow, long and deep": (0.9, 1.1, 1.2)}


def _row(name, found, truth, seconds):
    from facedrive_addon.core import points as P

    e = np.linalg.norm(truth["P9"] - truth["P10"])
    err = np.array([np.linalg.norm(found.landmarks[k] - truth[k]) / e for k in P.POINT_IDS])
    worst = int(np.argmax(err))
    return [name, f"{err.mean():.3f}", f"{err.max():.3f}", f"{P.POINT_IDS[worst]}", f"{found.fit_error:.3f}",
            f"{seconds:.1f}"], err


def main():
    ict = ict_facekit()
    if ict is None:
        return 1
    import scan_match as S
    from derive_face_template import TRAIN
    from scipy.spatial.transform import Rotation

    from film_ict import vertex_colours

    from facedrive_addon.core.mesh_landmarks import BROW_CHOSEN_ON, find_landmarks
    from facedrive_addon.samples.head import HeadParams, make_head

    tris = np.array([(f[0], f[k], f[k + 1]) for f in ict.polygons for k in range(1, len(f) - 1)])

    def run(name, v, truth, t=tris, colours=None):
        t0 = time.perf_counter()
        found = find_landmarks(v, t, colours)
        return _row(name, found, truth, time.perf_counter() - t0)

    header = ["face", "mean", "max", "worst", "fit error", "s"]
    groups: dict[str, list] = {}
    rows = []
    truth0 = S.true_landmarks(ict, ict.neutral)
    for name, ang in TURNS.items():
        if ang is None:
            m, scale = Rotation.from_euler("x", 90, degrees=True).as_matrix(), 0.01
        else:
            m, scale = Rotation.from_euler("yxz", ang, degrees=True).as_matrix(), 1.0
        row, err = run(f"ICT neutral, {name}", scale * ict.neutral @ m.T, {k: scale * m @ x for k, x in truth0.items()})
        rows.append(row)
        groups.setdefault("ICT neutral, every pose", []).append(err)
    for i in range(len(ict.identities)):
        v = ict.face(i)
        row, err = run(f"identity {i:02d}" + (" (trained on)" if i in TRAIN else ""), v, S.true_landmarks(ict, v))
        groups.setdefault("identities 0-24 (trained on)" if i in TRAIN else "identities 25-49 (held out)", []).append(err)
        if i % 5 == 0:
            rows.append(row)
    for seed in range(SAMPLED_HELD_OUT.stop):
        v = ict.sampled_face(seed)
        row, err = run(f"sampled face, seed {seed}", v, S.true_landmarks(ict, v))
        held = seed in SAMPLED_HELD_OUT
        if not held:
            rows.append(row)
        groups.setdefault("sampled faces, seeds 10-29 (held out)" if held
                          else "sampled faces, seeds 0-9 (the lips' constants chosen on)", []).append(err)
        if held:
            row, err = run(f"sampled face, seed {seed}, painted", v, S.true_landmarks(ict, v),
                           colours=vertex_colours(ict, v))
            rows.append(row)
            groups.setdefault("sampled faces, seeds 10-29, painted (held out)", []).append(err)
    row, err = run("ICT neutral, painted (the brows' constants chosen on)", ict.neutral, truth0,
                   colours=vertex_colours(ict))
    rows.append(row)
    for name, st in STRETCHES.items():
        v = (ict.neutral - ict.neutral[ict.landmarks68[30]]) * st
        row, err = run(f"ICT neutral {name}", v, S.true_landmarks(ict, v))
        rows.append(row)
        groups.setdefault("stretched beyond the identities", []).append(err)
    for topo, what in (("latlong", "sample head (quads, split lips)"), ("ico", "second mesh (triangles, fused lips)")):
        h = make_head(HeadParams(topology=topo))
        t = np.array([(f[0], f[k], f[k + 1]) for f in h.faces for k in range(1, len(f) - 1)])
        row, err = run(what, h.vertices, h.landmarks, t)
        rows.append(row)
        groups.setdefault("sample head and second mesh, shape alone", []).append(err)
        row, err = run(what + ", with its colour", h.vertices, h.landmarks, t, colours=h.colors)
        rows.append(row)
        groups.setdefault("sample head and second mesh, with their colour", []).append(err)
    table(rows, header)
    print()
    summary = []
    for name, errs in groups.items():
        errs = np.array(errs)
        means, maxes = errs.mean(axis=1), errs.max(axis=1)
        ok = int(((means <= 0.05) & (maxes <= 0.10)).sum())
        summary.append([name, len(errs), f"{np.median(means):.3f}", f"{means.max():.3f}", f"{maxes.max():.3f}",
                        f"{ok}/{len(errs)}"])
    table(summary, ["faces", "n", "median of means", "worst mean", "worst point", "within the goal"])
    print("\nGoal (issue 16): mean ≤ 0.05 and max ≤ 0.10 eye-corner distances on every face.")
    print(f"The brows' constants (BROW_*) were chosen on {BROW_CHOSEN_ON}.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
