"""Tracking: FaceDrive's tracker against plain OpenCV LK and Blender's own libmv, in one run.

    .venv/bin/python bench/bench_tracking.py [--frames 1000] [--speed-frames 300] [--repeat 3] [--jitter 3]

Accuracy on the 1000 annotated FGNet frames (720×576), every tracker initialised from the
annotation at frame 0: median and 95th-percentile NME (mean point error / outer-eye-corner
distance, per frame), share of point-frames lost, frames per second with decoding included.
NME is given two ways. "All points": every point in every frame, a lost libmv marker (disabled after
a failure) at its last position, a lost FaceDrive point at its prediction — what the acceptance
bounds, with at most 2% lost. "Tracked points": each frame's mean over the points the tracker still
tracks there, the measure of the issue's anchor table (libmv's rows come within 0.003 of its
0.045/0.070 and 0.030/0.049 on it). libmv keeps mostly the easy points (it loses the mouth corners
by frame 26), so FaceDrive is also scored on exactly the point-frames libmv LocScale still tracks.

Speed: frames per second at 360×288, 720×576 and 1920×1080 (the real frames rescaled and written as
a JPEG sequence first), FaceDrive against libmv (LocScale) on the same frames, and their ratio; each
the best of --repeat alternating runs.
Goals (issue 3): ≥ 2× libmv at 720×576 and > 25 fps at 1080p.
"""
from _common import shared_data_dir, table  # noqa: E402  (sets the thread count first)

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from facedrive_addon.core import points as P
from facedrive_addon.core.tracking import track_clip
from facedrive_addon.core.video import open_source

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.fixtures.fgnet import fgnet_to_points, nme  # noqa: E402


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


def ours(first_file, n, init):
    res = track_clip(open_source(first_file), init, stop=n)
    return res.points, res.lost, res.seconds


def score(pts, lost, gt68, dt):
    a, t = nme(pts, gt68), nme(pts, gt68, ~lost)
    return [f"{np.median(a):.3f}", f"{np.percentile(a, 95):.3f}", f"{np.median(t):.3f}",
            f"{np.percentile(t, 95):.3f}", f"{100 * lost.mean():.1f}%", f"{len(pts) / dt:.0f}"]


def scaled_sequence(files, size, folder):
    import cv2

    out = []
    for i, f in enumerate(files):
        img = cv2.imread(f)
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA if size[0] < img.shape[1] else cv2.INTER_CUBIC)
        dst = Path(folder) / f"s_{i:05d}.jpg"
        cv2.imwrite(str(dst), img, [cv2.IMWRITE_JPEG_QUALITY, 95])
        out.append(str(dst))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--speed-frames", type=int, default=300, help="0: accuracy only")
    ap.add_argument("--repeat", type=int, default=3, help="speed runs per tracker and size (best counts)")
    ap.add_argument("--jitter", type=int, default=3,
                    help="extra FaceDrive runs from the annotation moved by 0.3 px (Gaussian) per point")
    args = ap.parse_args(argv)
    data = shared_data_dir()
    if data is None:
        print("bench_tracking: ../shared/data is not here; nothing to measure")
        return 0
    root = data / "fgnet_talking_face_dev"
    files = [str(f) for f in sorted((root / "frames").glob("franck_*.jpg"))][:args.frames]
    lm = np.load(root / "landmarks68_frames0000-0999.npy")[:len(files)]
    init = fgnet_to_points(lm)[0]
    n = len(files)

    print(f"Accuracy on FGNet, {n} frames 720×576, initialised from the annotation at frame 0")
    rows = []
    pts, lost, dt = plain_lk(files, init)
    rows.append(["plain OpenCV pyramidal LK (21 px, 3 levels)"] + score(pts, lost, lm, dt))
    for model, label in (("Loc", "Blender libmv, Loc, 21/71 px"), ("LocScale", "Blender libmv, LocScale, 21/71 px")):
        pts, lost, dt = libmv(files[0], n, init, model)
        rows.append([label] + score(pts, lost, lm, dt))
    libmv_kept = ~lost                      # LocScale's, the last of the loop
    pts, lost, dt = ours(files[0], n, init)
    rows.append(["FaceDrive"] + score(pts, lost, lm, dt))
    table(rows, ["tracker", "median NME, all points", "p95", "median NME, tracked points", "p95",
                 "point-frames lost", "fps (incl. decode)"])
    same = nme(pts, lm, libmv_kept & ~lost)
    print(f"FaceDrive on the point-frames libmv LocScale still tracks ({100 * libmv_kept.mean():.0f}% of them): "
          f"median NME {np.median(same):.3f}, p95 {np.percentile(same, 95):.3f}")
    if args.jitter > 0:
        # The tracker's path depends on sub-pixel detail (a re-anchoring accepted or not), so one run's
        # median is one draw: the spread over slightly moved starts shows how far a figure is luck.
        meds = [np.median(nme(pts, lm))]
        for seed in range(1, args.jitter + 1):
            x0 = init + np.random.default_rng(seed).normal(0.0, 0.3, init.shape)
            p_j, _, _ = ours(files[0], n, x0)
            meds.append(np.median(nme(p_j, lm)))
        print(f"FaceDrive median NME over {len(meds)} starts (the annotation, then moved by 0.3 px): "
              f"mean {np.mean(meds):.4f}, min {min(meds):.4f}, max {max(meds):.4f}")

    if args.speed_frames <= 0:
        return 0
    print(f"\nSpeed, {args.speed_frames} frames (FGNet rescaled, JPEG sequence), one process")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in ((360, 288), (720, 576), (1920, 1080)):
            folder = Path(tmp) / f"{size[0]}x{size[1]}"
            folder.mkdir()
            seq = scaled_sequence(files[:args.speed_frames], size, folder)
            k = np.array([size[0] / 720.0, size[1] / 576.0])
            x0 = init * k
            m = len(seq)
            t_ours = t_libmv = float("inf")
            for _ in range(args.repeat):        # alternating, best of each: this machine's timing is noisy
                t_ours = min(t_ours, ours(seq[0], m, x0)[2])
                t_libmv = min(t_libmv, libmv(seq[0], m, x0, "LocScale")[2])
            rows.append([f"{size[0]}×{size[1]}", f"{m / t_ours:.0f}", f"{m / t_libmv:.0f}",
                         f"{t_libmv / t_ours:.2f}×"])
    table(rows, ["frame size", "FaceDrive fps", "libmv LocScale fps", "FaceDrive / libmv speed"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
