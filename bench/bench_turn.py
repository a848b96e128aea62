"""Tracking through head turns: rendered ICT-FaceKit faces (MIT; the neutral and two faces sampled from its
identity shapes) that keep a neutral expression and turn ±25° and nod ±15° about the neck in two seconds
(``scripts/film_ict.py --turn --still``, 240 px, the eye corners about 93 px apart), tracked from their
true points on the first frame, as the tracker's settings are, with the head followed as a rigid face turning
in 3D (``TrackerSettings.head_model``), and with the head as a similarity only.

    .venv/bin/python bench/bench_turn.py [--starts 3] [--out out/bench_turn] [--fresh] [--new-seed]

``--new-seed``: the films rendered with a new noise seed every frame, as a camera's noise changes (the
neutral and sampled face 3; into ``--out``'s ``_new_seed`` sibling), which no constant was chosen on.
``--performance``: instead, the neutral and sampled face 3 performing the known weights (jaw, blinks, a
wink, a smile, raised brows; ``scripts/film_ict.py --turn --new-seed``, 150 frames) while the head turns
±25° and nods ±15°, and sampled face 5 doing the same, the film the turning head's lids were chosen on
(CHOSEN_ON["turning lids"]): the calibrated curves (the lens known) from the tracked points against the
weights, r and RMSE per channel.

Per face and setting: median NME over the starts (the first start from the true points, the others moved
by 0.3 px, Gaussian, per point), the share of point-frames lost, each point's median error, the head
rotation the pinhole pose (focal length known) recovers from the tracked points against the truth, and
the largest calibrated curve over the film from its first frame, the head's pose taken out with the lens
and as from afar (a turn alone should move none).
The films are rendered once into ``--out`` (about 40 s each) and reused.
Then the automatic placement on every other frame of each film against its true points (a start from a
turned head). Goals: issue 15's (median NME ≤ 0.030, no point's median above 0.05; the placement within
0.05) and issue 18's (rotation within 2°, every curve below 0.1).
"""
from _common import REPO, shared_data_dir, table  # noqa: E402  (sets the thread count first)

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(REPO / "scripts"))

FACES = {"neutral": None, "sampled 3": 3, "sampled 5": 5}
FRAMES, SIZE, SAMPLES = 50, 240, 8
FOCAL_PX = 85.0 / 36.0 * SIZE     # the studio's 85 mm lens (sample.add_studio) on Blender's 36 mm sensor


def films(out: Path, fresh: bool, new_seed: bool = False):
    """Face name → the film's folder, rendered where it is not there yet."""
    data = shared_data_dir()
    folders = {}
    for name, seed in FACES.items():
        if new_seed and name == "sampled 5":
            continue
        d = out / name.replace(" ", "_")
        if fresh or not (d / "true_points.csv").is_file():
            import subprocess

            cmd = [sys.executable, str(REPO / "scripts" / "film_ict.py"), "--out", str(d), "--frames", str(FRAMES),
                   "--size", str(SIZE), "--samples", str(SAMPLES), "--turn", "--still"]
            if seed is not None:
                cmd += ["--face", str(seed)]
            if new_seed:
                cmd += ["--new-seed"]
            cmd += ["--data", str(data / "ict_facekit")]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        folders[name] = d
    return folders


def truth_of(folder: Path) -> np.ndarray:
    return np.loadtxt(folder / "true_points.csv", delimiter=",", skiprows=1)[:, 1:].reshape(-1, 15, 2)


def rotation_errors(pts: np.ndarray) -> np.ndarray:
    """Degrees between the pose recovered from ``pts`` and the film's turn, per frame."""
    from film_ict import head_turn
    from scipy.spatial.transform import Rotation

    from facedrive_addon.core.pose import head_pose

    pose = head_pose(pts, centre=(SIZE / 2, SIZE / 2), focal_px=FOCAL_PX)
    yp = head_turn(len(pts))
    # The neck turns by yaw about the world's Z (up), then pitch about its X (Blender's ZXY order); in the
    # pose's frame (x right, y down, z away from the camera, which looks along +Y) that is the yaw about
    # y, then the pitch about x.
    want = Rotation.from_euler("yx", yp, degrees=True)
    got = Rotation.from_rotvec(pose.rotvec)
    return np.degrees((want.inv() * got).magnitude())


def curves_max(pts: np.ndarray, lens: bool) -> float:
    """The largest calibrated curve over the film from the first frame (a turn alone should move none),
    the head's pose taken out with the lens (focal length and optical centre) or as from afar."""
    from facedrive_addon.core.curves import CurveParams, raw_curves

    extra = {"focal_px": FOCAL_PX, "centre": (SIZE / 2, SIZE / 2)} if lens else {}
    return float(raw_curves(pts, CurveParams(scale="CALIBRATED", noise_floor=0.0, **extra)).max())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=3)
    ap.add_argument("--out", default=str(REPO / "out" / "bench_turn"))
    ap.add_argument("--fresh", action="store_true", help="render the films again")
    ap.add_argument("--new-seed", action="store_true", help="the films with a new render noise every frame")
    ap.add_argument("--performance", action="store_true",
                    help="the known performance while the head turns: curves against the weights")
    args = ap.parse_args(argv)
    if shared_data_dir() is None:
        print("bench_turn: ../shared/data is not here; nothing to measure")
        return 0
    from facedrive_addon.core import points as P
    from facedrive_addon.core.tracking import TrackerSettings, track_clip
    from facedrive_addon.core.video import open_source

    out = Path(args.out)
    if args.performance:
        return performance(out.with_name(out.name + "_performance"), args.fresh, args.starts)
    folders = films(out.with_name(out.name + "_new_seed") if args.new_seed else out, args.fresh, args.new_seed)
    settings = {"tracker's settings": TrackerSettings(),
                "turning head model": dataclasses.replace(TrackerSettings(), head_model="turning"),
                "similarity only": dataclasses.replace(TrackerSettings(), affine_gain=float("inf"))}
    rows, per_point = [], []
    for name, d in folders.items():
        truth = truth_of(d)
        e = np.linalg.norm(truth[:, P.index_of("P9")] - truth[:, P.index_of("P10")], axis=1)
        rot = rotation_errors(truth)
        rows.append([name, "true points", "0", "0.0%", "—", f"{np.median(rot):.2f}° / {rot.max():.2f}°",
                     f"{curves_max(truth, True):.3f} / {curves_max(truth, False):.3f}"])
        for label, st in settings.items():
            meds, lost, pts_err, rot, cmax = [], [], [], [], []
            for j in range(args.starts):
                init = truth[0] + (np.random.default_rng(j).normal(0.0, 0.3, (15, 2)) if j else 0.0)
                res = track_clip(open_source(d / "ict_0001.png"), init, settings=st)
                err = np.linalg.norm(res.points - truth, axis=2) / e[:, None]
                meds.append(np.median(err.mean(axis=1)))
                lost.append(res.lost.mean())
                pts_err.append(np.median(err, axis=0))
                rot.append(rotation_errors(res.points))
                cmax.append((curves_max(res.points, True), curves_max(res.points, False)))
            per = np.median(pts_err, axis=0)
            worst = int(np.argmax(per))
            rot = np.array(rot)
            rows.append([name, label, f"{np.median(meds):.3f} ({min(meds):.3f}–{max(meds):.3f})",
                         f"{100 * np.mean(lost):.1f}%", f"{P.POINTS[worst].id} {per[worst]:.3f}",
                         f"{np.median(rot):.2f}° / {rot.max():.2f}°",
                         " / ".join(f"{v:.3f}" for v in np.median(cmax, axis=0))])
            if label == "tracker's settings":
                per_point.append([name] + [f"{v:.3f}" for v in per])
    print(f"Head turns, {FRAMES} frames at {SIZE} px, {args.starts} starts per face"
          + (", a new render noise every frame" if args.new_seed else ""))
    table(rows, ["face", "tracked with", "median NME (range over starts)", "lost", "worst point (median)",
                 "rotation error median / worst", "largest curve, with the lens / from afar"])
    print("\nEach point's median error (tracker's settings, median over the starts)")
    table(per_point, ["face"] + [p.id for p in P.POINTS])
    print("\nThe automatic placement (facedrive_addon.core.detect) on every other frame of the films, against the "
          "true points: each point's median error over the frames it found a face on")
    table(placements(folders), ["face", "frames"] + [p.id for p in P.POINTS])
    return 0


PERF_FRAMES = 150


def performance(out: Path, fresh: bool, starts: int) -> int:
    """The ``--performance`` table: per film and head model, the median NME over the starts and each
    calibrated curve's r and RMSE against the weights it was rendered with (medians over the starts)."""
    import subprocess

    from facedrive_addon.core import points as P
    from facedrive_addon.core.curves import CURVES, CurveParams, raw_curves
    from facedrive_addon.core.tracking import TrackerSettings, track_clip
    from facedrive_addon.core.video import open_source

    data = shared_data_dir()
    params = CurveParams(scale="CALIBRATED", noise_floor=0.0, focal_px=FOCAL_PX, centre=(SIZE / 2, SIZE / 2))
    rows = []
    for name, seed in (("neutral", None), ("sampled 3", 3), ("sampled 5 (tuning)", 5)):
        d = out / name.split(" (")[0].replace(" ", "_")
        if fresh or not (d / "weights.csv").is_file():
            cmd = [sys.executable, str(REPO / "scripts" / "film_ict.py"), "--out", str(d), "--frames", str(PERF_FRAMES),
                   "--size", str(SIZE), "--samples", str(SAMPLES), "--turn", "--new-seed",
                   "--data", str(data / "ict_facekit")] + ([] if seed is None else ["--face", str(seed)])
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        truth = truth_of(d)
        weights = np.genfromtxt(d / "weights.csv", delimiter=",", names=True)
        want = np.stack([weights[f"fd_{c}"] for c in CURVES], axis=1)
        e = np.linalg.norm(truth[:, P.index_of("P9")] - truth[:, P.index_of("P10")], axis=1)

        def score(pts):
            got = raw_curves(pts, params)
            r = [np.corrcoef(got[:, k], want[:, k])[0, 1] for k in range(len(CURVES))]
            return np.array(r), np.sqrt(np.mean((got - want) ** 2, axis=0))

        r, rmse = score(truth)
        rows.append([name, "true points", "0", " ".join(f"{v:.2f}" for v in r), " ".join(f"{v:.3f}" for v in rmse)])
        for label, st in (("tracker's settings", TrackerSettings()),
                          ("turning head model", TrackerSettings(head_model="turning"))):
            meds, rs, rmses = [], [], []
            for j in range(starts):
                init = truth[0] + (np.random.default_rng(j).normal(0.0, 0.3, (15, 2)) if j else 0.0)
                res = track_clip(open_source(d / "ict_0001.png"), init, settings=st)
                meds.append(np.median((np.linalg.norm(res.points - truth, axis=2) / e[:, None]).mean(axis=1)))
                r, rmse = score(res.points)
                rs.append(r)
                rmses.append(rmse)
            rows.append([name, label, f"{np.median(meds):.3f} ({min(meds):.3f}–{max(meds):.3f})",
                         " ".join(f"{v:.2f}" for v in np.median(rs, axis=0)),
                         " ".join(f"{v:.3f}" for v in np.median(rmses, axis=0))])
    print(f"The known performance while the head turns, {PERF_FRAMES} frames at {SIZE} px, a new render noise every "
          f"frame, {starts} starts per face (goals: r ≥ 0.9, RMSE ≤ 0.1 per curve)")
    table(rows, ["face", "tracked with", "median NME (range over starts)", "curves r (mouth eyeL eyeR face brow)",
                 "RMSE"])
    return 0


def placements(folders):
    """A row per film: how many of its every-other frames got a face, and each point's median placement
    error there (eye distances)."""
    import cv2

    from facedrive_addon.core import points as P
    from facedrive_addon.core.detect import NoFaceError, detect_points

    rows = []
    for name, d in folders.items():
        truth = truth_of(d)
        errs = []
        for f in range(0, len(truth), 2):
            try:
                found = detect_points(cv2.imread(str(d / f"ict_{f + 1:04d}.png"))).points
            except NoFaceError:
                continue
            e = np.linalg.norm(truth[f, P.index_of("P9")] - truth[f, P.index_of("P10")])
            errs.append(np.linalg.norm(found - truth[f], axis=1) / e)
        med = np.median(errs, axis=0) if errs else np.full(P.N_POINTS, np.nan)
        rows.append([name, f"{len(errs)} of {len(range(0, len(truth), 2))}"] + [f"{v:.3f}" for v in med])
    return rows


if __name__ == "__main__":
    sys.exit(main())
