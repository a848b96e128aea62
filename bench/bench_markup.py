"""Where each FGNet split's markup sits on its own video, measured from image features that no FaceDrive
code finds (so that figures against the markup can be read for what they are).

    .venv/bin/python bench/bench_markup.py [--every 10]

Two kinds of feature, each against the markup's own points, on every ``--every``-th frame:

- the face's outline against the blue backdrop: along the row of FGNet points 3 (image left, below the
  ear) and 10, 11 (image right, the cheek and the jaw), where the blue-difference chroma (Cb) crosses
  halfway from the skin's to the backdrop's;
- the pupils (FGNet 31, 36): the centroid of the darkest tenth of a blurred box of 0.25 eye distances
  around the marked pupil.

Each feature sits where it sits against the markup's convention; frames 0–999 (``dev``) are the
reference, and what ``dev2`` adds to that, in eye distances (E) and in its own pixels, is its markup's
offset from its video. ``dev2`` is the public 360×288 web copy with the 720×576 markup scaled by 0.5:
a shift or crop of that copy shows here as the same horizontal offset on every feature.
"""
from _common import shared_data_dir, table  # noqa: E402  (sets the thread count first)

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.fixtures.fgnet import eye_distance  # noqa: E402

OUTLINE = {3: -1, 10: +1, 11: +1}
"""FGNet outline points and the side (−1 image left, +1 image right) where the backdrop is."""
PUPILS = (31, 36)


def _outline_x(cb, x, y, e, side):
    """The skin-to-backdrop crossing's x on the row through (x, y), within 0.15 E, or None."""
    r = int(0.15 * e)
    xs = np.arange(int(x) - r, int(x) + r)
    xs = xs[(xs >= 0) & (xs < cb.shape[1])]
    yi = int(round(y))
    row = cb[max(yi - 1, 0): yi + 2, xs].mean(axis=0)
    lo, hi = np.percentile(row, 10), np.percentile(row, 90)
    if hi - lo < 15:                                      # no backdrop beside the skin here
        return None
    half = 0.5 * (lo + hi)
    vals, xx = (row, xs) if side > 0 else (row[::-1], xs[::-1])
    j = int(np.argmax(vals > half))
    if j == 0:
        return None
    t = (half - vals[j - 1]) / (vals[j] - vals[j - 1])
    return xx[j - 1] + t * (xx[j] - xx[j - 1])


def _pupil(grey, c, e):
    import cv2

    r = max(int(0.125 * e), 3)
    x0, y0 = int(c[0]) - r, int(c[1]) - r
    patch = cv2.GaussianBlur(grey[y0: y0 + 2 * r, x0: x0 + 2 * r], (0, 0), max(e / 80.0, 1.0)).astype(float)
    ys, xs = np.nonzero(patch <= np.percentile(patch, 10))
    return np.array([x0 + xs.mean(), y0 + ys.mean()])


def offsets(first, lm, every=10):
    """Feature name → (median x, median y) of feature − markup, in eye distances."""
    import cv2

    from facedrive_addon.core.video import open_source

    e = eye_distance(lm)
    got = {f"outline {k}": [] for k in OUTLINE} | {f"pupil {k}": [] for k in PUPILS}
    for i, img in open_source(first).frames(0, len(lm), colour=True):
        if i % every:
            continue
        cb = cv2.cvtColor(img, cv2.COLOR_BGR2YCrCb)[..., 2].astype(np.float64)
        grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        for k, side in OUTLINE.items():
            x = _outline_x(cb, *lm[i, k], e[i], side)
            if x is not None:
                got[f"outline {k}"].append(((x - lm[i, k, 0]) / e[i], np.nan))
        for k in PUPILS:
            got[f"pupil {k}"].append((_pupil(grey, lm[i, k], e[i]) - lm[i, k]) / e[i])
    out = {}
    for name, v in got.items():
        v = np.array(v, dtype=float)
        out[name] = np.array([np.median(v[:, 0]), np.median(v[:, 1]) if np.isfinite(v[:, 1]).all() else np.nan])
    return out


def dev2_shift(data, every=10):
    """Frames 0–999's and dev2's feature − markup (:func:`offsets`), and dev2's median eye distance in
    pixels: :func:`markup_shift_px` makes dev2's offset of them."""
    dev, dev2 = data / "fgnet_talking_face_dev", data / "fgnet_talking_face_dev2"
    lm = np.load(dev / "landmarks68_frames0000-0999.npy")
    lm2 = np.load(dev2 / "fgnet_2000_3999_landmarks68_360x288.npy")
    ref = offsets(str(sorted((dev / "frames").glob("franck_*.jpg"))[0]), lm, every)
    held = offsets(str(dev2 / "fgnet_2000_3999.avi"), lm2, every)
    return ref, held, float(np.median(eye_distance(lm2)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=int, default=10)
    args = ap.parse_args(argv)
    data = shared_data_dir()
    if data is None:
        print("bench_markup: ../shared/data is not here; nothing to measure")
        return 0
    ref, held, e2 = dev2_shift(data, args.every)
    rows = []
    for name in ref:
        dx, dy = held[name] - ref[name]
        rows.append([name, f"{ref[name][0]:+.3f}", f"{held[name][0]:+.3f}", f"{dx:+.3f} E = {dx * e2:+.1f} px",
                     "—" if np.isnan(dy) else f"{dy:+.3f} E = {dy * e2:+.1f} px"])
    print(f"Feature − markup, median over every {args.every}th frame (E: outer eye-corner distance; "
          f"dev2's median E is {e2:.1f} px)")
    table(rows, ["feature", "dev x (E)", "dev2 x (E)", "dev2 − dev, x", "dev2 − dev, y"])
    print(f"dev2's video shows the face {markup_shift_px(ref, held, e2):+.1f} px (x) from where its markup has it, "
          "against frames 0–999's (the median over the features)")
    return 0


def markup_shift_px(ref, held, e2):
    """dev2's horizontal offset from its markup (its pixels, + right): the median over the features of
    what dev2 adds to frames 0–999's feature − markup."""
    return float(np.median([held[k][0] - ref[k][0] for k in ref]) * e2)


if __name__ == "__main__":
    sys.exit(main())
