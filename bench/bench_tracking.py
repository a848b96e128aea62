"""Tracking: FaceDrive's tracker against plain OpenCV LK and Blender's own libmv, on every split, in one run.

    .venv/bin/python bench/bench_tracking.py [--splits ...] [--jitter 2] [--speed-frames 300] [--repeat 3]

The splits (every tracker initialised from the annotation on the split's first frame, and FaceDrive also
from its own automatic placement there, as a user without markers runs it):

- ``dev``: FGNet frames 0–999 at 720×576, the split the tracker's constants are chosen on
  (:data:`facedrive_addon.core.tracking.CHOSEN_ON` says which was chosen where; the run prints it);
- ``dev2``: FGNet frames 2000–3999 from the public 360×288 copy (another compression), held out;
- ``dev@360``: frames 0–999 resampled to 360×288; ``dev2@720``: frames 2000–3999 resampled to
  720×576 (the same content at the other resolution: what a constant tied to a pixel size misses).

Per split and tracker: median and 95th-percentile NME (mean point error over the fifteen points /
outer-eye-corner distance, per frame; a lost libmv marker at its last position, a lost FaceDrive point at
its prediction), point-frames lost, the worst point's median error, drift (the last 100 frames' median
NME over the first 100's), and the five curves from the track against the curves from the annotation
(same fit): Pearson r, as the paper fits them (its scale, from frame 1) and as a new fit does by default
(the calibrated scale, from the neutral frame each picks). The tracker's path depends on sub-pixel detail, so one run is one
draw: ``--jitter`` extra FaceDrive runs start from the annotation, and from the automatic start, moved by
0.3 px (Gaussian) per point, and their spread is printed. Then, per split, how much of the calibrated
curves goes with the head's nod in the markup and in the track, and their r with the nod's share taken out
of both (``tests/fixtures/fgnet.curves_and_nod``): a curve whose expression hardly moves on a split reads
mostly what taking out the pose leaves of the nod, and its r there says how alike the two leave it.

Speed: frames per second at 360×288, 720×576 and 1920×1080 (frames 0–299 rescaled, a JPEG sequence),
FaceDrive against libmv (LocScale) on the same frames, best of --repeat alternating runs, and FaceDrive's
time against its own without the face-shape check (``shape_miss=0``), what the check costs.
Goals (issue 15): median NME ≤ 0.030, p95 ≤ 0.050, ≤ 2 % lost, no point's median above 0.05, drift
≤ 1.3, curves r ≥ 0.9 (mouth, face, brow) and ≥ 0.8 (eyes), on every split; ≥ 2× libmv at 720×576 and
≥ 25 fps at 1080p.
"""
from _common import shared_data_dir, table  # noqa: E402  (sets the thread count first)

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from facedrive_addon.core import points as P
from facedrive_addon.core.detect import NoFaceError, detect_points
from facedrive_addon.core.tracking import track_clip
from facedrive_addon.core.video import open_source

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.fixtures.fgnet import curves_and_nod, curves_r, eye_distance, fgnet_to_points, nme  # noqa: E402


def plain_lk(files, init):
    """The anchor: one 21 px window per point, 3 pyramid levels, frame to frame, nothing else."""
    import cv2

    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01)
    t0 = time.perf_counter()
    prev = cv2.imread(files[0], cv2.IMREAD_GRAYSCALE)
    p = init.astype(np.float32)
    out = [p.copy()]
    for f in files[1:]:
        g = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
        p, st, _ = cv2.calcOpticalFlowPyrLK(prev, g, p, None, winSize=(21, 21), maxLevel=3, criteria=crit)
        out.append(p.copy())
        prev = g
    return np.array(out, np.float64), np.zeros((len(files), 15), bool), time.perf_counter() - t0


def libmv(first_file, n, init, model, pattern=21, search=71):
    """Blender's tracker on the same sequence: one track per point, tracked forward headless."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=False)
    clip = bpy.data.movieclips.load(str(first_file))
    w, h = clip.size
    s = clip.tracking.settings
    s.default_pattern_size, s.default_search_size = pattern, search
    s.default_motion_model = model
    s.default_pattern_match = "KEYFRAME"
    s.use_default_brute = True
    tracks = []
    for i, p in enumerate(P.POINTS):
        t = clip.tracking.tracks.new(name=p.id, frame=1)
        t.markers.find_frame(1).co = (init[i, 0] / w, 1.0 - init[i, 1] / h)
        tracks.append(t)
    clip.frame_start = 1
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, n
    scene.frame_set(1)
    window = bpy.context.window_manager.windows[0]
    area = max(window.screen.areas, key=lambda a: a.width * a.height)
    area.type = "CLIP_EDITOR"
    space = area.spaces.active
    space.clip = clip
    region = next(r for r in area.regions if r.type == "WINDOW")
    for t in tracks:
        t.select = True
    with bpy.context.temp_override(window=window, screen=window.screen, area=area, region=region,
                                   space_data=space, edit_movieclip=clip):
        t0 = time.perf_counter()
        bpy.ops.clip.track_markers(backwards=False, sequence=True)
        dt = time.perf_counter() - t0
    pts = np.empty((n, 15, 2))
    lost = np.zeros((n, 15), bool)
    for i, t in enumerate(tracks):
        last = init[i]
        for f in range(1, n + 1):
            m = t.markers.find_frame(f, exact=True)
            if m is None or m.mute:
                lost[f - 1, i] = True
            else:
                last = np.array([m.co[0] * w, (1.0 - m.co[1]) * h])
            pts[f - 1, i] = last
    bpy.data.movieclips.remove(clip)
    return pts, lost, dt


HEAD_MODEL = None
"""``--head-model``: the tracker's head model for every FaceDrive run (None: the default settings')."""


def ours(first_file, n, init, settings=None):
    from facedrive_addon.core.tracking import TrackerSettings

    if settings is None:
        settings = TrackerSettings() if HEAD_MODEL is None else TrackerSettings(head_model=HEAD_MODEL)
    res = track_clip(open_source(first_file), init, stop=n, settings=settings)
    return res.points, res.lost, res.seconds


GOALS = {"median": 0.030, "p95": 0.050, "lost": 0.02, "point": 0.05, "drift": 1.3}


CURVE_NAMES = ("mouth", "eyeL", "eyeR", "face", "brow")


SCALES = ("CLIP_MAX", "CALIBRATED")
"""The curves are compared as the paper fits them (each curve over its clip's maximum, from the first
frame) and as a new fit does by default, which is what a user's face is driven by: the calibrated scale
(each curve over a real face's full expression, the head's pose taken out) from the neutral frame each
set of points picks for itself."""


def score(pts, lost, gt68, dt):
    """The row of figures for one track of one split."""
    e = nme(pts, gt68)
    gt = fgnet_to_points(gt68)
    per = np.median(np.linalg.norm(pts - gt, axis=2) / eye_distance(gt68)[:, None], axis=0)
    worst = int(np.argmax(per))
    r = [curves_r(pts, lost, gt68, scale) for scale in SCALES]
    return [f"{np.median(e):.3f}", f"{np.percentile(e, 95):.3f}", f"{100 * lost.mean():.1f}%",
            f"{P.POINTS[worst].id} {per[worst]:.3f}", f"{np.median(e[-100:]) / np.median(e[:100]):.2f}",
            *(" ".join(f"{x:.2f}" for x in r_s) for r_s in r), f"{len(pts) / dt:.0f}"]


def nod_line(split, pts, lost, lm):
    """How much of the calibrated curves' agreement with the markup's goes with the head's nod (a brow that
    barely moves reads mostly the nod's share that taking out the pose leaves, in the markup as in the track)."""
    c = curves_and_nod(pts, lost, lm)
    f = lambda xs: " ".join(f"{x:+.2f}" for x in xs)                  # noqa: E731
    g = lambda xs: " ".join(f"{x:.2f}" for x in xs)                   # noqa: E731
    return (f"  {split}: r with the nod, markup {f(c['markup'])}, FaceDrive {f(c['ours'])}; r between the two with "
            f"the nod's share out of both {f(c['beyond'])}; the markup curves' spread {g(c['spread'])}, without the "
            f"nod's share {g(c['spread_beyond'])}")


def scaled_sequence(files, size, folder):
    import cv2

    Path(folder).mkdir(parents=True, exist_ok=True)
    out = []
    for i, f in enumerate(files):
        img = cv2.imread(f)
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA if size[0] < img.shape[1] else cv2.INTER_CUBIC)
        dst = Path(folder) / f"s_{i:05d}.jpg"
        cv2.imwrite(str(dst), img, [cv2.IMWRITE_JPEG_QUALITY, 95])
        out.append(str(dst))
    return out


def splits(data, folder):
    """Split name → (first frame or movie path, (F, 68, 2) annotation); the resampled ones written to ``folder``."""
    dev = data / "fgnet_talking_face_dev"
    dev2 = data / "fgnet_talking_face_dev2"
    lm = np.load(dev / "landmarks68_frames0000-0999.npy")
    lm2 = np.load(dev2 / "fgnet_2000_3999_landmarks68_360x288.npy")
    files = [str(f) for f in sorted((dev / "frames").glob("franck_*.jpg"))]
    out = {"dev": (files[0], lm), "dev2": (str(dev2 / "fgnet_2000_3999.avi"), lm2)}
    out["dev@360"] = (lambda: scaled_sequence(files, (360, 288), folder / "dev_360")[0], lm * 0.5)
    out["dev2@720"] = (lambda: scaled_movie(dev2 / "fgnet_2000_3999.avi", (720, 576), folder / "dev2_720")[0],
                       lm2 * 2.0)
    return out


def scaled_movie(path, size, folder):
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        dst = folder / f"s_{len(out):05d}.jpg"
        cv2.imwrite(str(dst), cv2.resize(img, size, interpolation=cv2.INTER_CUBIC), [cv2.IMWRITE_JPEG_QUALITY, 95])
        out.append(str(dst))
    cap.release()
    return out


def frame_files(first, n):
    """The frames of a split as files (plain LK reads them one by one)."""
    src = open_source(first)
    if src.files is not None:
        return src.files[:n]
    import cv2

    folder = Path(tempfile.mkdtemp(prefix="fd_bench_"))
    out = []
    for i, img in src.frames(0, n, colour=True):
        dst = folder / f"f_{i:05d}.jpg"
        cv2.imwrite(str(dst), img, [cv2.IMWRITE_JPEG_QUALITY, 95])
        out.append(str(dst))
    return out


def auto_start(first, lm, every=100, shift_x=0.0):
    """The detector's placement on every ``every``-th frame of a split, against the annotation (moved by
    ``shift_x`` pixels): the median over the points per frame, and each point's median over the frames."""
    gt = fgnet_to_points(lm) + np.array([shift_x, 0.0])
    e = eye_distance(lm)
    med, mean, per, missed = [], [], [], 0
    for i, img in open_source(first).frames(0, len(lm), colour=True):
        if i % every:
            continue
        try:
            err = np.linalg.norm(detect_points(img).points - gt[i], axis=1) / e[i]
        except NoFaceError:
            missed += 1
            continue
        med.append(np.median(err))
        mean.append(err.mean())
        per.append(err)
    moved = f" (the markup moved by {shift_x:+.1f} px)" if shift_x else ""
    each = " ".join(f"{p.id} {v:.3f}" for p, v in zip(P.POINTS, np.median(per, axis=0)))
    return (f"{first.split('/')[-1] if isinstance(first, str) else first}{moved}: {len(med)} frames, median over the "
            f"points {np.median(med):.3f} (worst frame {max(med):.3f}), mean over the points {np.median(mean):.3f}"
            f"; no face found on {missed}\n    each point's median over those frames: {each}")


def mid_clip_start(first, lm, start, n=300):
    """Tracked for ``n`` frames from the detector's placement on frame ``start`` (a user whose clip begins
    there): the median NME and each mouth corner's median error, eye-corner distances."""
    src = open_source(first)
    img = next(iter(src.frames(start, start + 1, colour=True)))[1]
    res = track_clip(src, detect_points(img).points, start=start, stop=min(start + n, len(lm)))
    span = slice(start, start + len(res.points))
    gt, e = fgnet_to_points(lm)[span], eye_distance(lm)[span]
    corners = np.median(np.linalg.norm(res.points[:, 2:4] - gt[:, 2:4], axis=2) / e[:, None], axis=0)
    return (f"from frame {start}, {len(res.points)} frames: median NME {np.median(nme(res.points, lm[span])):.3f}, "
            f"mouth corners P3 {corners[0]:.3f}, P4 {corners[1]:.3f}")


def over_starts(first, n, lm, init, first_run, jitter, shift_x=0.0):
    """The spread of FaceDrive's figures over ``jitter`` more starts from ``init`` moved by 0.3 px (Gaussian)
    per point, beside ``first_run`` (its points and lost flags from ``init`` itself); with ``shift_x``, the
    median NME against the markup moved by that many pixels too."""
    meds, drifts, rs, moved = [], [], [], []
    for seed in range(jitter + 1):
        if seed:
            x0 = init + np.random.default_rng(seed).normal(0.0, 0.3, init.shape)
            p_j, l_j, _ = ours(first, n, x0)
        else:
            p_j, l_j = first_run
        e_j = nme(p_j, lm)
        meds.append(np.median(e_j))
        if shift_x:
            moved.append(np.median(nme(p_j, lm + np.array([shift_x, 0.0]))))
        drifts.append(np.median(e_j[-100:]) / np.median(e_j[:100]))
        rs.append([curves_r(p_j, l_j, lm, scale) for scale in SCALES])
    lo, hi = np.min(rs, axis=0), np.max(rs, axis=0)
    against = (f" (against the markup moved by {shift_x:+.1f} px: median {np.median(moved):.4f}, min {min(moved):.4f}, "
               f"max {max(moved):.4f})") if shift_x else ""
    return (f"median NME over {len(meds)} starts: mean {np.mean(meds):.4f}, median {np.median(meds):.4f}, min "
            f"{min(meds):.4f}, max {max(meds):.4f}{against}; drift {min(drifts):.2f}–{max(drifts):.2f}"
            + "".join(f"; curves r ({scale.lower()}), lowest–highest: "
                      + ", ".join(f"{c} {a:.2f}–{b:.2f}" for c, a, b in zip(CURVE_NAMES, lo[j], hi[j]))
                      for j, scale in enumerate(SCALES)))


def main(argv=None):
    from facedrive_addon.core.tracking import CHOSEN_ON, TrackerSettings

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--splits", nargs="*", default=["dev", "dev2", "dev@360", "dev2@720"])
    ap.add_argument("--speed-frames", type=int, default=300, help="0: accuracy only")
    ap.add_argument("--repeat", type=int, default=3, help="speed runs per tracker and size (best counts)")
    ap.add_argument("--jitter", type=int, default=2,
                    help="extra FaceDrive runs per split from the annotation, and from the automatic start, "
                         "moved by 0.3 px (Gaussian) per point")
    ap.add_argument("--no-libmv", action="store_true")
    ap.add_argument("--head-model", choices=("image", "turning"), default=None,
                    help="FaceDrive's head model (TrackerSettings.head_model; default: its settings')")
    ap.add_argument("--auto-every", type=int, default=100, metavar="N",
                    help="the automatic placement is scored on every N-th frame (the goal's 100; 10 and 50 "
                         "were the detector's constants' choosing and checking steps)")
    ap.add_argument("--mid-starts", nargs="*", default=[], metavar="SPLIT:FRAME",
                    help="also track 300 frames from the automatic placement on these frames (dev2:1750 …)")
    args = ap.parse_args(argv)
    global HEAD_MODEL
    HEAD_MODEL = args.head_model
    data = shared_data_dir()
    if data is None:
        print("bench_tracking: ../shared/data is not here; nothing to measure")
        return 0
    print("Where each tracker constant was chosen:")
    for name in TrackerSettings.__dataclass_fields__:
        print(f"  {name} = {getattr(TrackerSettings(), name)}: {CHOSEN_ON.get(name, 'dev')}")
    for name, where in CHOSEN_ON.items():
        if name not in TrackerSettings.__dataclass_fields__:
            print(f"  {name}: {where}")
    tmp = tempfile.TemporaryDirectory()
    folder = Path(tmp.name)
    # The held-out copy's markup is offset from its video (bench/bench_markup.py measures it from the face's
    # outline and the pupils, reading the clips once): its figures are also given against the markup moved
    # by that offset.
    shift_dev2 = 0.0
    if "dev2" in args.splits:
        from bench_markup import dev2_shift, markup_shift_px

        shift_dev2 = markup_shift_px(*dev2_shift(data))
    table_rows = []
    spread = []
    nods = []
    for split in args.splits:
        first, lm = splits(data, folder)[split]
        first = first() if callable(first) else first
        n = len(lm)
        init = fgnet_to_points(lm)[0]
        pts, lost, dt = ours(first, n, init)
        table_rows.append([split, "FaceDrive"] + score(pts, lost, lm, dt))
        shift = shift_dev2 if split == "dev2" else 0.0
        spread.append(f"{split}: FaceDrive " + over_starts(first, n, lm, init, (pts, lost), args.jitter, shift))
        nods.append(nod_line(split, pts, lost, lm))
        # As a user without markers runs it: started from the automatic placement on the first frame.
        placed = detect_points(next(iter(open_source(first).frames(0, 1, colour=True)))[1]).points
        p_a, l_a, t_a = ours(first, n, placed)
        table_rows.append([split, "FaceDrive, automatic start"] + score(p_a, l_a, lm, t_a))
        spread.append(f"{split}: FaceDrive from the automatic start " + over_starts(first, n, lm, placed, (p_a, l_a),
                                                                                     args.jitter, shift))
        p_lk, l_lk, t_lk = plain_lk(frame_files(first, n), init)
        table_rows.append([split, "plain LK (21 px, 3 levels)"] + score(p_lk, l_lk, lm, t_lk))
        if not args.no_libmv:
            p_mv, l_mv, t_mv = libmv(first, n, init, "LocScale")
            table_rows.append([split, "libmv LocScale 21/71 px"] + score(p_mv, l_mv, lm, t_mv))
        print(f"... {split} done", flush=True)
    print("\nAutomatic start (facedrive_addon.core.detect on single frames; goal: the median over the points "
          f"within 0.05 eye-corner distances, on every 100th frame; here every {args.auto_every}th):")
    for split in [sp for sp in args.splits if sp in ("dev", "dev2")]:
        print("  " + auto_start(*splits(data, folder)[split], every=args.auto_every))
        if split == "dev2":                 # the same placement against the markup moved by its offset
            print("  " + auto_start(*splits(data, folder)[split], every=args.auto_every, shift_x=shift_dev2))
    for item in args.mid_starts:
        split, frame = item.split(":")
        first, lm = splits(data, folder)[split]
        first = first() if callable(first) else first
        print(f"  {split}, automatic start mid-clip: " + mid_clip_start(first, lm, int(frame)))
    print("\nAccuracy, each tracker from the annotation on the split's first frame "
          f"(goals: {GOALS}; curves r ≥ 0.9 mouth/face/brow, ≥ 0.8 eyes)")
    table(table_rows, ["split", "tracker", "median NME", "p95", "lost", "worst point", "drift",
                       "curves r, paper's scale (mouth eyeL eyeR face brow)", "curves r, calibrated", "fps"])
    for line in spread:
        print(line)
    print("\nThe calibrated curves and the head's nod (the nose tip's height between the eye corners, from the "
          "markup: a nod moves it, no expression does), FaceDrive from the annotation; per curve (mouth eyeL eyeR "
          "face brow):")
    for line in nods:
        print(line)

    if args.speed_frames <= 0:
        return 0
    dev = data / "fgnet_talking_face_dev"
    files = [str(f) for f in sorted((dev / "frames").glob("franck_*.jpg"))][:args.speed_frames]
    init = fgnet_to_points(np.load(dev / "landmarks68_frames0000-0999.npy"))[0]
    print(f"\nSpeed, {len(files)} frames (FGNet rescaled, JPEG sequence), one process")
    no_shape = dataclasses.replace(TrackerSettings(), shape_miss=0.0)
    turning = dataclasses.replace(TrackerSettings(), head_model="turning")
    rows = []
    for size in ((360, 288), (720, 576), (1920, 1080)):
        seq = scaled_sequence(files, size, folder / f"{size[0]}x{size[1]}")
        x0 = init * np.array([size[0] / 720.0, size[1] / 576.0])
        m = len(seq)
        t_ours = t_libmv = t_plain = t_turn = float("inf")
        for _ in range(args.repeat):        # alternating, best of each: this machine's timing is noisy
            t_ours = min(t_ours, ours(seq[0], m, x0)[2])
            t_plain = min(t_plain, ours(seq[0], m, x0, no_shape)[2])
            t_turn = min(t_turn, ours(seq[0], m, x0, turning)[2])
            t_libmv = min(t_libmv, libmv(seq[0], m, x0, "LocScale")[2])
        rows.append([f"{size[0]}×{size[1]}", f"{m / t_ours:.0f}", f"{m / t_libmv:.0f}", f"{t_libmv / t_ours:.2f}×",
                     f"{t_ours / t_plain:.2f}×", f"{t_turn / t_ours:.2f}×"])
    table(rows, ["frame size", "FaceDrive fps", "libmv LocScale fps", "FaceDrive / libmv speed",
                 "time against no shape check", "Turning Head's time against it"])
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
