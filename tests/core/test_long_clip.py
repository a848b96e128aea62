"""A five-minute clip (issue 15, item 5): tracked to its end without drifting, in memory that does not grow
with its length.

The clip is real footage made long: the held-out recording's first 250 frames (360×288, another
compression than the tuning frames) played forward and back, 7500 frames, five minutes at 25 fps. The
same images come back every 498 frames, so the track's error over the last 498 frames against the first
498 is its drift over five minutes, measured on the same faces. Bounds at issue 15's goals (2% of the point-frames
lost, drift 1.3) and, for memory, at what the track itself must keep: its points and flags grow with the
clip (0.4 KB a frame), a frame kept per frame would add 104 KB (one 360×288 grey image).
"""
from __future__ import annotations

import numpy as np
import pytest

from tests.core.test_tracking import DRIFT_MAX, LOST_MAX

FIRST, MINUTES, FPS = 250, 5, 25
N = MINUTES * 60 * FPS
ORDER = np.array((list(range(FIRST)) + list(range(FIRST - 2, 0, -1))) * (N // (2 * FIRST - 2) + 1))[:N]
"""Which of the first 250 frames each frame of the long clip shows."""

GROWTH_PER_FRAME_KB = 1.0
"""Peak memory may grow by at most this per frame of clip: room for the track's own record (points,
confidence, flags: 0.4 KB), a hundredth of one frame's image."""


@pytest.fixture(scope="module")
def long_clip(shared_data, tmp_path_factory):
    import cv2

    from facedrive_addon.core.video import open_source

    root = shared_data / "fgnet_talking_face_dev2"
    frames = [img for _, img in open_source(root / "fgnet_2000_3999.avi").frames(0, FIRST, colour=True)]
    path = tmp_path_factory.mktemp("long_clip") / "five_minutes.avi"
    h, w = frames[0].shape[:2]
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (w, h))
    for k in ORDER:
        out.write(frames[k])
    out.release()
    lm = np.load(root / "fgnet_2000_3999_landmarks68_360x288.npy")[:FIRST]
    return path, lm


def _track(path, lm, frames):
    """Track the first ``frames`` frames: (the peak of the memory Python and numpy allocate meanwhile, in
    KB; the track). Frames reach the tracker as numpy arrays, so one kept would count."""
    import tracemalloc

    from facedrive_addon.core.tracking import track_clip
    from facedrive_addon.core.video import open_source
    from tests.fixtures.fgnet import fgnet_to_points

    tracemalloc.start()
    try:
        res = track_clip(open_source(path), fgnet_to_points(lm)[0], stop=frames)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak / 1024, res


@pytest.fixture(scope="module")
def tracks(long_clip):
    path, lm = long_clip
    return {n: _track(path, lm, n) for n in (N // 10, N)}


def test_five_minutes_are_tracked_to_the_end_without_drifting(tracks, long_clip):
    from tests.fixtures.fgnet import nme

    _, lm = long_clip
    _, res = tracks[N]
    pts, lost = res.points, res.lost
    assert pts.shape == (N, 15, 2) and np.isfinite(pts).all()
    print(f"five minutes: {100 * lost.mean():.2f}% of the point-frames lost")
    assert lost.mean() <= LOST_MAX, lost.mean()
    e = nme(pts, lm[ORDER])
    period = 2 * FIRST - 2                      # any run of this many frames shows each image as often
    first, last = np.median(e[:period]), np.median(e[-period:])
    print(f"five minutes: median NME over the first {period} frames {first:.4f}, over the last {last:.4f} "
          f"({last / first:.2f}x)")
    assert last / first <= DRIFT_MAX, (round(float(first), 4), round(float(last), 4))


def test_memory_does_not_grow_with_the_clip(tracks):
    (short_kb, _), (long_kb, _) = tracks[N // 10], tracks[N]
    per_frame = (long_kb - short_kb) / (N - N // 10)
    print(f"peak memory: {short_kb / 1024:.1f} MB for {N // 10} frames, {long_kb / 1024:.1f} MB for {N} "
          f"({per_frame:.2f} KB a frame)")
    assert per_frame <= GROWTH_PER_FRAME_KB, (short_kb, long_kb, round(per_frame, 3))
