"""Tracking on real footage (FGNet talking face, GRID corpus) and on broken input.

Figures are measured on the annotated FGNet splits, each initialised from the annotation on its first
frame: frames 0–999 (720×576, where the tracker's constants are chosen) and the held-out frames
2000–3999 (the public 360×288 copy). ``bench/bench_tracking.py`` prints them for every split; the
README quotes them. The bounds are issue 15's goals (median NME 0.030, p95 0.050, 2% lost, no point's
median above 0.05, drift 1.3; curves r ≥ 0.9 for mouth, face and brow, ≥ 0.8 for the eyes): a bound
above a goal would hide a miss. Goals not met yet are marked ``xfail(strict=True)`` with the reason, so
that meeting one fails the run until its mark is removed. The FGNet frame-0 annotation is itself off
from frame 1's (see test_frame0_annotation_is_inconsistent), an offset a faithful tracker carries
through the clip; the curves are therefore compared with neutral frame 1.
"""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from facedrive_addon.core import points as P
from facedrive_addon.core.curves import compute_curves
from facedrive_addon.core.detect import NoFaceError, detect_points
from facedrive_addon.core.tracking import TrackingCancelled, track_clip
from facedrive_addon.core.video import open_source
from tests.fixtures.fgnet import curves_r, eye_distance, fgnet_to_points, nme

MEDIAN_NME_MAX = 0.030     # the goals (issues 3 and 15); see the module docstring
P95_NME_MAX = 0.050
LOST_MAX = 0.02
POINT_MEDIAN_MAX = 0.05
DRIFT_MAX = 1.3
AUTO_START_MAX = 0.05       # issue 15: the median over the points, in eye-corner distances
CURVE_R_MIN = {0: 0.9, 1: 0.8, 2: 0.8, 3: 0.9, 4: 0.9}
CURVES = ("mouth", "eye_l", "eye_r", "face", "brow")
OPEN_15 = "issue 15 open: bench/bench_tracking.py prints the measured figure"


@pytest.fixture(scope="module")
def fgnet_track(fgnet):
    frames, lm = fgnet
    src = open_source(frames[0])
    res = track_clip(src, fgnet_to_points(lm)[0])
    return src, res


def test_fgnet_clip_opens_as_a_sequence(fgnet_track):
    src, _ = fgnet_track
    assert (src.info.kind, src.info.n_frames, src.info.width, src.info.height) == ("sequence", 1000, 720, 576)


def test_fgnet_accuracy_from_the_annotation(fgnet_track, fgnet):
    _, res = fgnet_track
    _, lm = fgnet
    assert res.points.shape == (1000, 15, 2) and np.all(np.isfinite(res.points))
    e = nme(res.points, lm)
    assert np.median(e) <= MEDIAN_NME_MAX, np.median(e)
    assert np.percentile(e, 95) <= P95_NME_MAX, np.percentile(e, 95)
    assert res.lost_share <= LOST_MAX, res.lost_share
    assert not res.bad_frames


def test_frame0_annotation_is_inconsistent(fgnet):
    """The frame-0 markup jumps against frame 1's: an offset every faithful track carries."""
    _, lm = fgnet
    gt = fgnet_to_points(lm)
    ed = eye_distance(lm)
    rel = lambda f: gt[f] - gt[f, P.NOSE]              # noqa: E731
    jump01 = np.linalg.norm(rel(1) - rel(0), axis=1).mean() / ed[0]
    typical = np.median([np.linalg.norm(rel(f + 1) - rel(f), axis=1).mean() / ed[f] for f in range(1, 999)])
    assert jump01 > 0.02 and typical < 0.006


def _curve_r(res, lm, k, scale="CLIP_MAX"):
    return curves_r(res.points, res.lost, lm, scale)[k]


def _open(*ks, reasons=None):
    """The curves 0…4, those in ``ks`` (and in ``reasons``, with their own reason) marked as goals not met yet."""
    reasons = {**{k: OPEN_15 for k in ks}, **(reasons or {})}
    return [pytest.param(k, marks=pytest.mark.xfail(strict=True, reason=reasons[k])) if k in reasons else k
            for k in range(5)]


@pytest.mark.parametrize("k", _open(1, 2, 4), ids=CURVES)
def test_curves_from_tracks_follow_the_annotation_curves(fgnet_track, fgnet, k):
    """The left eye's curve sits at the goal's edge, on one side or the other from start to start
    (``bench_tracking.py --jitter 3`` prints each start's)."""
    _, res = fgnet_track
    _, lm = fgnet
    r = _curve_r(res, lm, k)
    assert r >= CURVE_R_MIN[k], (CURVES[k], r)


DEV_BROW_CALIBRATED = ("issue 15 open: r 0.48: in the head turn at frames 280–310 the tracked brows read 0.25 of a "
                       "full raise where the annotation's read 0.05, and in the raises at frames 755 and 915 they "
                       "read 0.1 where the annotation's read 0.3–0.4; the annotation's brow curve goes with the "
                       "head's nod (r −0.52), and with the nod's share out of both the two agree at r 0.44 "
                       "(bench_tracking.py's lines on the nod)")


@pytest.mark.parametrize("k", _open(reasons={4: DEV_BROW_CALIBRATED}), ids=CURVES)
def test_calibrated_curves_from_tracks_follow_the_annotation_curves(fgnet_track, fgnet, k):
    """The same as a new fit takes them by default, what a user's face is driven by: the calibrated scale,
    each curve its own expression's motion over a real face's full one (the lids closing, the brows rising,
    the mouth corners going a smile's way), from the neutral frame each picks."""
    _, res = fgnet_track
    _, lm = fgnet
    r = _curve_r(res, lm, k, "CALIBRATED")
    assert r >= CURVE_R_MIN[k], (CURVES[k], r)


# ---- the held-out split: frames 2000–3999, 360×288, another compression --------------------------

@pytest.fixture(scope="module")
def held_out(shared_data):
    root = shared_data / "fgnet_talking_face_dev2"
    lm = np.load(root / "fgnet_2000_3999_landmarks68_360x288.npy")
    res = track_clip(open_source(root / "fgnet_2000_3999.avi"), fgnet_to_points(lm)[0])
    return res, lm


def test_held_out_is_tracked_to_the_end_with_few_points_lost(held_out):
    res, lm = held_out
    assert res.points.shape == (2000, 15, 2) and np.all(np.isfinite(res.points))
    assert res.lost_share <= LOST_MAX, res.lost_share
    assert not res.bad_frames and not res.face_away.any()


@pytest.mark.parametrize("figure", [pytest.param(f, marks=pytest.mark.xfail(strict=True, reason=OPEN_15))
                                    if f in ("median", "worst point") else f
                                    for f in ("median", "p95", "worst point", "drift")])
def test_held_out_accuracy_meets_the_goals(held_out, figure):
    res, lm = held_out
    e = nme(res.points, lm)
    per = np.median(np.linalg.norm(res.points - fgnet_to_points(lm), axis=2) / eye_distance(lm)[:, None], axis=0)
    value, goal = {"median": (np.median(e), MEDIAN_NME_MAX), "p95": (np.percentile(e, 95), P95_NME_MAX),
                   "worst point": (per.max(), POINT_MEDIAN_MAX),
                   "drift": (np.median(e[-100:]) / np.median(e[:100]), DRIFT_MAX)}[figure]
    assert value <= goal, (figure, value)


HELD_OUT_LIPS = {
    "P2": "issue 15 open: the lower lip's halves read 0.042 and 0.056 from the annotation's start: the markup has "
          "it on the slit in frame 0 and on the lower lip's outer border later, 0.03–0.05 eye distances lower, "
          "where the track, carried by the chin below it, keeps frame 0's place on the lip",
}


@pytest.mark.parametrize("pid", [pytest.param(p, marks=pytest.mark.xfail(strict=True, reason=HELD_OUT_LIPS[p]))
                                 if p in HELD_OUT_LIPS else p for p in ("P1", "P2")])
def test_held_out_lips_stay_on_their_edges(held_out, pid):
    """The lips' middles, looked for again on the image every frame and held about the mouth's midline, do
    not slide over the 2000 held-out frames (the upper lip's patches slid up the philtrum before its border
    was searched, 0.061, and then along the lip, 0.07–0.12 sideways from frame 700 on, before it was held
    within the scans' reach of the midline): each one's median error within the goal for a point, in the
    first half and in the second."""
    res, lm = held_out
    i = P.index_of(pid)
    err = np.linalg.norm(res.points[:, i] - fgnet_to_points(lm)[:, i], axis=1) / eye_distance(lm)
    halves = [float(np.median(h)) for h in np.array_split(err, 2)]
    assert max(halves) <= POINT_MEDIAN_MAX, (pid, halves)


HELD_OUT_MOUTH = ("issue 15 open: the held-out mouth curve reads r 0.89 from the annotation's start: the tracked "
                  "lower lip alone, put in the annotation's points, brings it from 1.00 to 0.85 (HELD_OUT_LIPS "
                  "says why; bench/bench_tracking.py --jitter 3 prints the figure over four starts)")


@pytest.mark.parametrize("k", _open(1, 2, reasons={0: HELD_OUT_MOUTH}), ids=CURVES)
def test_held_out_curves_follow_the_annotation_curves(held_out, k):
    """The five curves on the held-out frames (``bench_tracking.py --jitter 3`` prints each start's)."""
    res, lm = held_out
    r = _curve_r(res, lm, k)
    assert r >= CURVE_R_MIN[k], (CURVES[k], r)


HELD_OUT_CALIBRATED = {
    0: "issue 15 open: r 0.85: the calibrated mouth curve is the lower lip's drop, and the markup moves the lower lip "
       "from the slit (frame 0) to its outer border (later), 0.03–0.05 eye distances, a tenth of a jaw's full "
       "opening, where the track keeps frame 0's place on the lip (HELD_OUT_LIPS)",
    1: "issue 15 open: r 0.69: the tracked lids close in blinks that the markup keeps open (frame 16: 0.55 of a "
       "blink, the markup's 0.15; frame 1010: 0.55 and 0.25) and in the squint of a laugh (frame 1605: 0.62 and "
       "0.17)",
    2: "issue 15 open: r 0.47: as the left eye's (frame 3: 0.72 of a blink, the markup's 0.15), and in the closing "
       "laugh the tracked right lid reads shut (frame 1995: 0.92, the markup's 0.35)",
    4: "issue 15 open: r 0.47: over frames 0–500 the tracked brows sit 0.14 of a full raise (median) above the "
       "neutral frame the track picks (1427), where the annotation's stay at 0 above its own (1116); the "
       "annotation's brow curve goes with the head's nod (r −0.77), and with the nod's share out of both the two "
       "agree at r 0.12: the clip holds no brow raise beyond it (bench_tracking.py's lines on the nod)",
}


@pytest.mark.parametrize("k", _open(reasons=HELD_OUT_CALIBRATED), ids=CURVES)
def test_held_out_calibrated_curves_follow_the_annotation_curves(held_out, k):
    """The held-out frames' curves as a new fit takes them by default (what a user's face is driven by)."""
    res, lm = held_out
    r = _curve_r(res, lm, k, "CALIBRATED")
    assert r >= CURVE_R_MIN[k], (CURVES[k], r)


def _auto_start_error(img, gt, e):
    return float(np.median(np.linalg.norm(detect_points(img).points - gt, axis=1)) / e)


def test_automatic_initialisation_on_frame_0(fgnet):
    import cv2

    frames, lm = fgnet
    det = detect_points(cv2.imread(str(frames[0])))
    assert _auto_start_error(cv2.imread(str(frames[0])), fgnet_to_points(lm)[0], eye_distance(lm)[0]) \
        <= AUTO_START_MAX
    assert det.confidence.shape == (15,) and np.all((det.confidence >= 0) & (det.confidence <= 1))


def test_eyes_the_cascade_misses_are_found_as_pupils(fgnet):
    """Frame 200 of dev: OpenCV's eye cascade finds no pair there; the pupils found where the face box has
    its eyes place the face, not the face box alone (the template on it sits farther off)."""
    import cv2

    from facedrive_addon.core.detect import TEMPLATE, _face_and_eyes

    frames, lm = fgnet
    img = cv2.imread(str(frames[200]))
    found = _face_and_eyes(cv2.equalizeHist(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)))
    assert found is not None and not (found[1] and found[2])
    det = detect_points(img)
    assert any("darkest spots" in n for n in det.notes), det.notes
    assert det.confidence[P.index_of("P9")] == 0.5
    gt = fgnet_to_points(lm)[200]
    x, y, w, h = det.face_box                  # the face-box fallback: eyes at 30% and 70% across, 40% down
    mid, d = np.array([x + 0.5 * w, y + 0.4 * h]), 0.4 * w
    on_box = np.array([mid + np.array(TEMPLATE[p.id]) * d for p in P.POINTS])
    assert np.median(np.linalg.norm(det.points - gt, axis=1)) < np.median(np.linalg.norm(on_box - gt, axis=1))


HELD_OUT_AUTO_START = ("issue 15 open: the worst held-out frame reads 0.062 (frame 600: the upper lip's middle and "
                       "a brow's outer end 0.10-0.11 off; 0.032 against this copy's markup moved by the 3.5 px that "
                       "bench/bench_markup.py finds it off its video)")


@pytest.mark.parametrize("split", ["dev", pytest.param("dev2", marks=pytest.mark.xfail(strict=True,
                                                                                        reason=HELD_OUT_AUTO_START))])
def test_automatic_start_anywhere_in_a_clip(shared_data, split):
    """A start from every 100th frame, not only frame 0 (bench/bench_tracking.py prints the figures; the
    detector's constants are chosen on dev, so dev2 is the figure that counts)."""
    if split == "dev":
        root = shared_data / "fgnet_talking_face_dev"
        first, lm = root / "frames" / "franck_00000.jpg", np.load(root / "landmarks68_frames0000-0999.npy")
    else:
        root = shared_data / "fgnet_talking_face_dev2"
        first, lm = root / "fgnet_2000_3999.avi", np.load(root / "fgnet_2000_3999_landmarks68_360x288.npy")
    gt, e = fgnet_to_points(lm), eye_distance(lm)
    worst = max(_auto_start_error(img, gt[i], e[i])
                for i, img in open_source(first).frames(0, len(lm), colour=True) if i % 100 == 0)
    assert worst <= AUTO_START_MAX, worst


@pytest.fixture(scope="module")
def held_out_placements(shared_data):
    """The automatic placement on every 50th held-out frame: (frames, 15) errors in eye distances."""
    root = shared_data / "fgnet_talking_face_dev2"
    lm = np.load(root / "fgnet_2000_3999_landmarks68_360x288.npy")
    gt, e = fgnet_to_points(lm), eye_distance(lm)
    return np.array([np.linalg.norm(detect_points(img).points - gt[i], axis=1) / e[i]
                     for i, img in open_source(root / "fgnet_2000_3999.avi").frames(0, len(lm), colour=True)
                     if i % 50 == 0])


@pytest.mark.parametrize("pid", ["N", "P1", "P2"])
def test_automatic_start_finds_the_nose_tip_and_the_lips_middles_on_held_out_frames(held_out_placements, pid):
    """The nose tip found above the nostrils, the lips' middles at each lip's highlight beside the slit
    (before: the nose tip placed from the rest of the face, 0.09 E off on the median held-out frame, the
    lips' middles from their red chroma, 0.06 and 0.09 E): each one's median error over every 50th
    held-out frame within the goal for a point (against the markup as it is, which bench/bench_markup.py
    finds 3.5 px off this copy's video: the figure carries it)."""
    err = held_out_placements[:, P.index_of(pid)]
    assert np.median(err) <= POINT_MEDIAN_MAX, (pid, np.round(err, 3))


CORNER_INSIDE = 0.1
"""A mouth corner found where the slit it follows fades inside the mouth (a broad smile's lower lip against
the teeth) sits 0.15–0.35 eye distances from the mouth's end."""


@pytest.mark.parametrize("pid", ["P3", "P4"])
def test_automatic_start_finds_a_smiles_mouth_corners_at_the_mouths_ends(held_out_placements, pid):
    """In a broad smile the slit followed from the middle is the lower lip's edge against the teeth, which
    ends short of the mouth's dark corners: the corner is looked for beyond it (detect.CORNER_REACH, chosen
    on dev). Over every 50th held-out frame, nine in ten of each corner within what a corner found at the
    teeth's end is off (before: the 90th percentiles 0.12 and 0.26; the markup's 3.5 px offset included)."""
    err = held_out_placements[:, P.index_of(pid)]
    assert np.percentile(err, 90) <= CORNER_INSIDE, (pid, np.round(err, 3))


def test_automatic_start_places_the_rest_given_hand_placed_points(fgnet):
    """A user placed the eye corners and the nose tip by hand: they are kept exactly, and the other points,
    placed given them, are within the goal (the median over them) on every 100th frame."""
    import cv2

    frames, lm = fgnet
    gt, e = fgnet_to_points(lm), eye_distance(lm)
    hand = [P.index_of(p) for p in ("P9", "P10", "N")]
    rest = [i for i in range(P.N_POINTS) if i not in hand]
    worst = 0.0
    for i in range(0, len(frames), 100):
        known = np.full((P.N_POINTS, 2), np.nan)
        known[hand] = gt[i, hand]
        det = detect_points(cv2.imread(str(frames[i])), known=known)
        np.testing.assert_array_equal(det.points[hand], gt[i, hand])
        assert np.all(det.confidence[hand] == 1.0)
        worst = max(worst, float(np.median(np.linalg.norm(det.points[rest] - gt[i, rest], axis=1)) / e[i]))
    assert worst <= AUTO_START_MAX, worst
    with pytest.raises(ValueError, match="known points"):
        detect_points(cv2.imread(str(frames[0])), known=np.zeros((3, 2)))


@pytest.mark.parametrize("clip", ["bbaf2n.mpg", "lwbsza.mpg"])
def test_grid_clips_track_to_the_end(shared_data, clip):
    import cv2

    src = open_source(shared_data / "grid_corpus" / clip)
    cap = cv2.VideoCapture(str(shared_data / "grid_corpus" / clip))
    ok, first = cap.read()
    cap.release()
    assert ok
    det = detect_points(first)
    res = track_clip(src, det.points)
    assert len(res.frames) == 75
    assert np.all(np.isfinite(res.points)) and np.all(np.isfinite(res.confidence))
    assert res.lost_share < 0.05
    c = compute_curves(res.points_or_nan(), valid=~res.lost)
    assert np.all(np.isfinite(c.fitted)) and c.fitted.min() >= 0 and c.fitted.max() <= 1


# ---- bad input ----------------------------------------------------------------------------------

def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no movie file"):
        open_source(tmp_path / "nothing.mp4")
    with pytest.raises(FileNotFoundError, match="no image sequence"):
        open_source(tmp_path / "shot_0001.png")


def test_unreadable_file(tmp_path):
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"this is not a movie" * 100)
    with pytest.raises(ValueError, match="cannot read the movie"):
        open_source(bad)


def test_one_frame_is_too_few(tmp_path, fgnet):
    frames, _ = fgnet
    one = tmp_path / "still_0001.jpg"
    shutil.copy(frames[0], one)
    with pytest.raises(ValueError, match="holds 1 frame"):
        open_source(one)


@pytest.fixture
def short_sequence(tmp_path, fgnet):
    """FGNet frames 0–29 copied as a sequence: frame 10 corrupt, frame 20 grey."""
    import cv2

    frames, lm = fgnet
    for i in range(30):
        dst = tmp_path / f"f_{i:04d}.jpg"
        if i == 10:
            dst.write_bytes(b"\xff\xd8 broken jpeg")
        elif i == 20:
            cv2.imwrite(str(dst), np.full((576, 720, 3), 128, np.uint8))
        else:
            shutil.copy(frames[i], dst)
    return tmp_path / "f_0000.jpg", fgnet_to_points(lm)


def test_undecodable_and_grey_frames_are_flagged_not_fatal(short_sequence):
    first, gt = short_sequence
    res = track_clip(open_source(first), gt[0])
    assert len(res.frames) == 30
    assert res.bad_frames == [10, 20]
    assert res.lost[10].all() and res.lost[20].all() and not res.lost[[9, 11, 19, 21]].any()
    assert np.all(np.isfinite(res.points))
    e = np.linalg.norm(res.points[29] - gt[29], axis=1).mean() / np.linalg.norm(gt[29, 8] - gt[29, 9])
    assert e < 0.06                                    # it went on tracking after both


def test_no_face():
    rng = np.random.default_rng(1)
    with pytest.raises(NoFaceError, match="no face"):
        detect_points(rng.integers(0, 255, (480, 640, 3), dtype=np.uint8))
    with pytest.raises(NoFaceError, match="blank"):
        detect_points(np.zeros((480, 640, 3), np.uint8))


def test_points_leaving_the_image_are_lost_not_nan(tmp_path, fgnet):
    import cv2

    frames, lm = fgnet
    img = cv2.imread(str(frames[0]))
    for i in range(16):                                 # slide the face out to the left
        m = np.float32([[1, 0, -45 * i], [0, 1, 0]])
        cv2.imwrite(str(tmp_path / f"s_{i:04d}.png"), cv2.warpAffine(img, m, (720, 576)))
    res = track_clip(open_source(tmp_path / "s_0000.png"), fgnet_to_points(lm)[0])
    assert np.all(np.isfinite(res.points))
    gone = res.points[:, :, 0] < 0.5                    # the head-motion prediction leaves too
    assert res.lost[-1].all()
    assert np.all(res.confidence[-1] == 0)
    assert not gone[:3].any()


def test_cancel_between_frames(fgnet):
    frames, lm = fgnet
    seen = []
    with pytest.raises(TrackingCancelled, match="stopped by the user"):
        track_clip(open_source(frames[0]), fgnet_to_points(lm)[0], stop=200,
                   progress=lambda done, total: seen.append((done, total)), should_stop=lambda: len(seen) >= 5)
    assert seen[-1] == (5, 200)
    import threading
    assert not [t for t in threading.enumerate() if t.name == "facedrive-read-ahead"]   # reading stopped


def test_hints_are_truth_on_their_frames(fgnet):
    frames, lm = fgnet
    gt = fgnet_to_points(lm)
    hint = np.full((15, 2), np.nan)
    hint[P.index_of("P2")] = gt[40, P.index_of("P2")] + (5.0, -3.0)
    res = track_clip(open_source(frames[0]), gt[0], stop=60, hints={40: hint})
    np.testing.assert_allclose(res.points[40, P.index_of("P2")], hint[P.index_of("P2")])
    assert res.confidence[40, P.index_of("P2")] == 1.0 and not res.lost[40, P.index_of("P2")]


def test_init_points_are_checked(fgnet):
    frames, lm = fgnet
    src = open_source(frames[0])
    with pytest.raises(ValueError, match=r"shape \(15, 2\)"):
        track_clip(src, np.zeros((14, 2)))
    bad = fgnet_to_points(lm)[0].copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="no position for P4"):
        track_clip(src, bad)


# ---- a clip that opens on no face ------------------------------------------------------------------

def _fade_in(frames, black=5, fade=8, n=40):
    """``(index, BGR)`` of a clip that opens on ``black`` black frames, fades FGNet frames 0… in over
    ``fade`` more, and then plays them as they are (frame ``black + k`` shows FGNet frame ``k``)."""
    import cv2

    for i in range(black + n):
        k = i - black
        if k < 0:
            yield i, np.zeros((576, 720, 3), np.uint8)
            continue
        img = cv2.imread(str(frames[k]))
        yield i, img if k >= fade else (img * ((k + 1) / (fade + 1))).astype(np.uint8)


def test_a_clip_that_fades_in_from_black_starts_where_the_face_is_seen(fgnet):
    """Black, then a fade-in: the search passes over the black frames and the fade (a start on a faded
    frame holds a darker face than the clip's: tracked from there, 99% of the point-frames were lost) and
    starts on the first frame whose picture holds, with the points placed there as on any first frame."""
    from facedrive_addon.core.tracking import StartSearch

    frames, lm = fgnet
    search = StartSearch((x for x in _fade_in(frames) if x[0] > 0))
    while not search.step():
        pass
    i, points, _, auto = search.found
    k = i - 5                                              # the FGNet frame it shows
    assert k == 9                                          # the first frame as bright as the one before it
    gt, e = fgnet_to_points(lm)[k], eye_distance(lm)[k]
    assert np.median(np.linalg.norm(points - gt, axis=1)) / e <= AUTO_START_MAX
    assert len(auto) == 15 and search.looked == i


def test_the_users_markers_on_a_later_frame_are_where_the_search_starts(fgnet):
    """A full set of hand-placed markers on a frame before any face is found: the start, as they are."""
    from facedrive_addon.core.tracking import StartSearch

    frames, lm = fgnet
    mine = fgnet_to_points(lm)[2] + 1.0
    search = StartSearch((x for x in _fade_in(frames) if x[0] > 0), hints={3: np.full((15, 2), np.nan), 7: mine})
    while not search.step():
        pass
    i, points, notes, auto = search.found
    assert i == 7 and np.array_equal(points, mine) and auto == [] and notes == []


def test_a_clip_with_no_face_ends_the_search_with_none():
    from facedrive_addon.core.tracking import StartSearch

    rng = np.random.default_rng(0)
    search = StartSearch((i, rng.integers(90, 110, (240, 320, 3), dtype=np.uint8)) for i in range(1, 12))
    steps = 0
    while not search.step():
        steps += 1
    assert search.found is None and search.done and search.looked == 11 and steps == 11


def test_the_search_looks_for_a_face_with_the_face_cascades_alone(fgnet):
    """has_face, what the search asks of each frame it looks at: the face on every 100th FGNet frame, none
    on noise or on black (without detect_points' turned views, which a frame with no face costs)."""
    import cv2

    from facedrive_addon.core.detect import has_face

    frames, _ = fgnet
    assert all(has_face(cv2.imread(str(f))) for f in frames[::100])
    rng = np.random.default_rng(1)
    assert not has_face(rng.integers(90, 110, (576, 720, 3), dtype=np.uint8))
    assert not has_face(np.zeros((576, 720, 3), np.uint8))
