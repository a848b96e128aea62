"""Per-frame cost of the per-frame function (muscles + jaw + lids) against a plain numpy copy.

    .venv/bin/python bench/bench_drive.py

For sample heads of about 5k, 50k and 200k vertices with the full rig (22 muscles, the jaw linkage,
both eyelids), times ``FaceDriver.offsets`` on changing curve values, and a plain ``rest.copy()`` of
the same (N, 3) float32 array in the same process. Goal (issue 2): under 1 ms per frame at 50k.
"""
from _common import best_of, table  # noqa: E402  (sets the thread count first)

import time

import numpy as np

from facedrive_addon.core.drive import FaceDriver
from facedrive_addon.samples.head import HeadParams, make_head
from facedrive_addon.core.rigdef import build_rig

SIZES = {"5k": (88, 56), "50k": (280, 178), "200k": (560, 356)}


def main():
    rows = []
    rng = np.random.default_rng(0)
    for label, (n_around, n_down) in SIZES.items():
        t0 = time.perf_counter()
        head = make_head(HeadParams(n_around=n_around, n_down=n_down))
        build_s = time.perf_counter() - t0
        excl = np.zeros(len(head.vertices), bool)
        excl[head.groups["exclude"]] = True
        t0 = time.perf_counter()
        rig = build_rig(head.vertices, head.landmarks, exclude=excl, edges=head.edges())
        driver = FaceDriver(head.vertices, rig)
        setup_s = time.perf_counter() - t0
        rest = head.vertices.astype(np.float32)
        curves = rng.uniform(0, 1, (64, 5))
        out = np.empty_like(rest)
        k = [0]

        def frame():
            k[0] = (k[0] + 1) % 64
            driver.offsets(curves[k[0]], out=out)

        t_frame = best_of(frame)
        t_copy = best_of(rest.copy)
        rows.append((label, len(rest), len(rig.muscles), driver.touched.size, f"{t_frame * 1e3:.3f}",
                     f"{t_copy * 1e3:.3f}", f"{t_frame / t_copy:.1f}", f"{build_s:.1f}", f"{setup_s:.2f}"))
    table(rows, ("mesh", "vertices", "muscles", "touched", "frame ms", "copy ms", "frame/copy",
                 "head build s", "rig+precompute s"))


if __name__ == "__main__":
    main()
