"""Shared helpers for the benchmarks (not tests: they print numbers, they assert nothing)."""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

# One core, as the goals are stated: keep BLAS and friends single-threaded.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def best_of(fn, repeat=7, number=None, min_time=0.2):
    """Best per-call time in seconds of ``fn()`` (the least disturbed of ``repeat`` runs)."""
    if number is None:
        number, t = 1, 0.0
        while True:
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            t = time.perf_counter() - t0
            if t >= min_time / 5 or number > 1 << 20:
                break
            number *= 4
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def shared_data_dir() -> Path | None:
    env = os.environ.get("FACEDRIVE_SHARED_DATA")
    for cand in ([Path(env)] if env else []) + [REPO.parent / "shared" / "data"]:
        if cand.is_dir():
            return cand
    return None


def ict_facekit():
    """ICT-FaceKit from ../shared/data (``scripts/ict.py``), or None after saying that nothing is measured."""
    data = shared_data_dir()
    if data is None:
        print("no ../shared/data (set FACEDRIVE_SHARED_DATA): nothing measured")
        return None
    sys.path.insert(0, str(REPO / "scripts"))
    from ict import ICT

    return ICT(data / "ict_facekit")


def table(rows, header):
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    line = lambda r: "| " + " | ".join(str(c).rjust(w) for c, w in zip(r, widths)) + " |"
    print(line(header))
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in rows:
        print(line(r))
