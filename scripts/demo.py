"""The main job on the bundled sample (``make demo``).

Builds the sample head and its rig, drives it with a known laugh, tracks its feature points through a
camera (a landmark track the repository generates itself), computes the five curves from the track,
and writes them as a CSV and a plot (the paper's Figs. 4–5) to the output folder.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

from facedrive_addon.core import points as P  # noqa: E402
from facedrive_addon.core.curves import compute_curves  # noqa: E402
from facedrive_addon.core.drive import FaceDriver  # noqa: E402
from facedrive_addon.core.head import make_head  # noqa: E402
from facedrive_addon.core.performance import laugh  # noqa: E402
from facedrive_addon.core.rigdef import build_rig  # noqa: E402
from plots import plot_curves, write_curves_csv  # noqa: E402


def project(points, width=720, height=576, distance=0.6, lens_mm=85.0, sensor_mm=36.0):
    """Pinhole camera on the −Y axis looking at the face: (…, 3) metres → (…, 2) pixels, y down."""
    f = lens_mm / sensor_mm * width
    depth = points[..., 1] + distance
    x = width / 2 + f * points[..., 0] / depth
    y = height / 2 - f * (points[..., 2] + 0.01) / depth
    return np.stack([x, y], axis=-1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out/demo", help="output folder")
    ap.add_argument("--frames", type=int, default=156, help="frames of the laugh (the paper's 6.24 s at 25 fps)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    head = make_head()
    exclude = np.zeros(len(head.vertices), bool)
    exclude[head.groups["exclude"]] = True
    rig = build_rig(head.vertices, head.landmarks, exclude=exclude, edges=head.edges())
    driver = FaceDriver(head.vertices, rig)
    print(f"sample head: {len(head.vertices)} vertices, {len(rig.muscles)} muscles ({time.perf_counter() - t0:.1f} s)")

    truth = laugh(args.frames)
    feature = [int(np.argmin(np.linalg.norm(head.vertices - head.landmarks[p.id], axis=1))) for p in P.POINTS]
    rng = np.random.default_rng(0)
    track = np.stack([project(head.vertices[feature] + driver.offsets(c)[feature]) for c in truth])
    track += rng.normal(0.0, 0.2, track.shape)            # a tracker's sub-pixel noise
    np.save(out / "landmark_track.npy", track)

    res = compute_curves(track, frames=np.arange(1, args.frames + 1))
    write_curves_csv(out / "curves.csv", res.frames, res.raw, res.fitted, truth)
    np.savetxt(out / "coefficients.csv", res.fit.coefficients, delimiter=",", fmt="%.9g",
               header="Legendre coefficients (rows: degree 0..15) over frames "
                      f"{res.fit.frames[0]:g}..{res.fit.frames[1]:g}; columns: mouth,eye_l,eye_r,face,brow")
    r = [np.corrcoef(res.fitted[:, k], truth[:, k])[0, 1] for k in range(5)]
    note = f"fit: {res.fit.reason}.  r(fit, truth) = " + ", ".join(f"{x:.3f}" for x in r)
    plot_curves(out / "curves.png", res.frames, res.raw, res.fitted, truth,
                title="FaceDrive: the five curves of the sample laugh", note=note)
    print(note)
    for name in ("landmark_track.npy", "curves.csv", "coefficients.csv", "curves.png"):
        print(f"wrote {out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
