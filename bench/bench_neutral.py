"""How far a clip moves away from the picked neutral frame (issue 18), on the annotated recordings: the
development frames 0–999, where the picker's constants were chosen, and frames 2000–3999, held out.

    .venv/bin/python bench/bench_neutral.py

For each stretch of 500 frames: the picked frame, and the median over the stretch of the points' mean
displacement from the neutral frame in the eye-corner frame, in eye distances (the annotation's points,
so that the tracker is not what is measured), from the picked frame, from the first frame (the paper's
neutral), and from every 25th frame (how many of those the stretch moves less away from than from the
pick). A talking face is mostly near rest, so the better the neutral, the lower the figure. (Not the
calibrated curves: each reads only its expression's way, so a neutral with a little smile or half-shut
eyes reads the frames without them as no expression at all, and the most expressive neutral would win.)
"""
from _common import shared_data_dir, table  # noqa: E402  (sets the thread count first)

import sys

import numpy as np


def typical(points, neutral):
    from facedrive_addon.core.curves import displacements, eye_frame, to_local

    return float(np.median(displacements(eye_frame(to_local(points)), neutral).mean(axis=1)))


def main():
    data = shared_data_dir()
    if data is None:
        print("no ../shared/data (set FACEDRIVE_SHARED_DATA): nothing measured")
        return 1
    from facedrive_addon.core.neutral import pick_neutral
    from tests.fixtures.fgnet import fgnet_to_points

    splits = {"dev 0–999 (chosen on)": data / "fgnet_talking_face_dev" / "landmarks68_frames0000-0999.npy",
              "dev2 2000–3999 (held out)": data / "fgnet_talking_face_dev2" / "fgnet_2000_3999_landmarks68_360x288.npy"}
    rows = []
    for name, path in splits.items():
        pts = fgnet_to_points(np.load(path))
        for lo in range(0, len(pts), 500):
            p = pts[lo:lo + 500]
            pick = pick_neutral(p)
            auto, first = typical(p, pick.index), typical(p, 0)
            others = np.array([typical(p, k) for k in range(0, len(p), 25)])
            rows.append([name, f"{lo}–{lo + len(p) - 1}", lo + pick.index, f"{auto:.3f}", f"{first:.3f}",
                         f"{np.median(others):.3f}", f"{(others < auto).mean():.0%}"])
    table(rows, ["annotation", "frames", "picked", "median displacement from it", "from the first frame",
                 "from every 25th (median)", "of those, better"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
