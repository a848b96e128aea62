"""The extra channels (issue 19, item 2) against known weights: ICT-FaceKit faces making known
performances of the twelve channels' scans (``scripts/extra_film.py``), the points as a camera sees them.

    FACEDRIVE_SHARED_DATA=../shared/data .venv/bin/python bench/bench_channels.py

:data:`facedrive_addon.core.channels.RIDGE` is chosen here on faces sampled from the identities (seeds
0–9, the head still), their points exact and off as FaceDrive's tracker's are on the real recording's
frames 0–999 (its errors against the annotation, in eye distances, a stretch of them on each film): the
value of the grid with the least mean RMSE of the fitted channels over both. The figures are on the 50 scanned
identities (held out), through :func:`~facedrive_addon.core.curves.compute_curves` (raw and fitted), the
head still or turning ±20° and nodding ±10°, the points exact or off as the tracker's are on frames
2000–3999 (held out too; at 360×288 the annotation's own jitter is part of that error). First, on the
real recording itself: the channels from the tracker's points against those from the annotation.
"""
from _common import ict_facekit, shared_data_dir, table  # noqa: E402  (sets the thread count first)

import tempfile
from pathlib import Path

import numpy as np

GRID = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5)
N = 150


def _rmse_r(W, G):
    rmse = np.sqrt(((W - G) ** 2).mean(axis=0))
    r = np.array([np.corrcoef(W[:, k], G[:, k])[0, 1] for k in range(W.shape[1])])
    return rmse, r


def tracking_errors(data):
    """FaceDrive's tracker's errors against the annotation on the real recording (F, 15, 2), in eye
    distances: frames 0–999 (720×576, the tracker's own development split) and 2000–3999 (360×288)."""
    from bench_tracking import ours, splits

    from tests.fixtures.fgnet import eye_distance, fgnet_to_points

    out, tracks = {}, {}
    for name in ("dev", "dev2"):
        first, lm = splits(data, Path(tempfile.mkdtemp(prefix="fd_channels_")))[name]
        gt = fgnet_to_points(lm)
        pts, lost, _ = ours(first, len(lm), gt[0])
        out[name] = (pts - gt) / eye_distance(lm)[:, None, None]
        tracks[name] = (gt, pts, lost)
    return out, tracks


def real_recording(tracks):
    """The real recording: the extra channels from FaceDrive's track against those from the annotation
    (the same fit; the neutral frame picked on the annotation), r, and the share of frames each reaches."""
    from facedrive_addon.core.channels import EXTRA_CHANNELS
    from facedrive_addon.core.curves import CurveParams, compute_curves

    for name, (gt, pts, lost) in tracks.items():
        a = compute_curves(gt, params=CurveParams(scale="CALIBRATED", neutral=None))
        b = compute_curves(np.where(lost[..., None], np.nan, pts), valid=~lost,
                           params=CurveParams(scale="CALIBRATED", neutral=a.neutral))
        rows = []
        for k, c in enumerate(EXTRA_CHANNELS):
            x, y = a.extra_fitted[:, k], b.extra_fitted[:, k]
            r = np.corrcoef(x, y)[0, 1] if x.std() > 0 and y.std() > 0 else float("nan")
            rows.append((c, f"{r:.2f}", f"{np.percentile(x, 95):.2f}", f"{np.percentile(y, 95):.2f}"))
        print(f"FGNet {name} ({'frames 0–999' if name == 'dev' else 'frames 2000–3999'}), tracked against the "
              f"annotation ({a.neutral_note}):")
        table(rows, ("channel", "r", "95th pct, annotation", "95th pct, tracked"))
        print()


def _films(ict, seeds, faces, yaw=None, pitch=None, errors=None):
    """Known performances as points; ``errors`` (F, 15, 2), eye distances: a tracker's, a stretch of them
    added to each film (in its own eye distances)."""
    from extra_film import performance, points

    out = []
    for k, (seed, face) in enumerate(zip(seeds, faces)):
        W, jaw = performance(N, seed)
        p = points(ict, face, W, jaw, yaw, pitch)
        if errors is not None:
            at = (k * N) % (len(errors) - N)
            p = p + errors[at:at + N] * np.linalg.norm(p[0, 9] - p[0, 8])
        out.append((W, p))
    return out


def _measure(films, ridge):
    from facedrive_addon.core import channels as C
    from facedrive_addon.core.curves import CurveParams, compute_curves

    old, C.RIDGE = C.RIDGE, ridge
    try:
        res = [compute_curves(p, params=CurveParams(scale="CALIBRATED", neutral=0)) for _, p in films]
    finally:
        C.RIDGE = old
    W = np.vstack([W for W, _ in films])
    return _rmse_r(W, np.vstack([r.extra_raw for r in res])), _rmse_r(W, np.vstack([r.extra_fitted for r in res]))


def choose(ict, errors):
    faces = [ict.sampled_face(s) for s in range(10)]
    exact, tracked = _films(ict, range(10), faces), _films(ict, range(10), faces, errors=errors)
    rows, best = [], None
    for ridge in GRID:
        _, (rmse_exact, _) = _measure(exact, ridge)
        _, (rmse, _) = _measure(tracked, ridge)
        score = 0.5 * (rmse_exact.mean() + rmse.mean())
        rows.append((ridge, f"{rmse_exact.mean():.3f}", f"{rmse.mean():.3f}", f"{rmse.max():.3f}", f"{score:.4f}"))
        if best is None or score < best[1]:
            best = (ridge, score)
    print("RIDGE chosen on faces sampled from the identities (seeds 0–9; head still), the points exact and off as "
          "the tracker's are on frames 0–999 of the real recording; the fitted channels' RMSE:")
    table(rows, ("ridge", "mean RMSE exact", "mean RMSE tracked", "worst channel tracked", "score (mean of both)"))
    print(f"chosen: {best[0]}\n")
    return best[0]


def held_out(ict, ridge, errors):
    from facedrive_addon.core.channels import EXTRA_CHANNELS

    t = np.linspace(0.0, 1.0, N)
    turns = {"still": (None, None), "turning ±20°/±10°": (20 * np.sin(3 * np.pi * t), 10 * np.sin(4.6 * np.pi * t))}
    n = len(ict.identities)
    for turn, (yaw, pitch) in turns.items():
        for noise, err in (("exact", None), ("off as tracked on frames 2000–3999", errors)):
            films = _films(ict, range(1000, 1000 + n), [ict.face(i) for i in range(n)], yaw, pitch, err)
            (rr, r_raw), (fr, r_fit) = _measure(films, ridge)
            print(f"{n} identities (held out), head {turn}, points {noise}:")
            table([(c, f"{r_raw[k]:.2f}", f"{rr[k]:.3f}", f"{r_fit[k]:.2f}", f"{fr[k]:.3f}")
                   for k, c in enumerate(EXTRA_CHANNELS)], ("channel", "r raw", "RMSE raw", "r fitted", "RMSE fitted"))
            print()


def main():
    ict = ict_facekit()
    if ict is None:
        return 1
    from facedrive_addon.core.channels import RIDGE

    errors, tracks = tracking_errors(shared_data_dir())
    real_recording(tracks)
    ridge = choose(ict, errors["dev"])
    if ridge != RIDGE:
        print(f"(the shipped RIDGE is {RIDGE}: the figures below are with the chosen {ridge})\n")
    held_out(ict, ridge, errors["dev2"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
