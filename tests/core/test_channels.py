"""The extra channels (issue 19, item 2): the motions the points measure beyond the paper's five curves,
each the weight of the ARKit shape it stands for, measured against ICT-FaceKit's scans of those shapes
on faces other than the one the table comes from."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from facedrive_addon.core.channels import ARKIT_OF, EXTRA_CHANNELS, extra_channels
from facedrive_addon.core.curves import CURVES, CurveParams, compute_curves, extra_curves, raw_curves

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
CAL = CurveParams(scale="CALIBRATED", neutral=0)


@pytest.fixture(scope="module")
def ict(shared_data):
    from ict import ICT

    return ICT(shared_data / "ict_facekit")


@pytest.mark.shared_data
def test_the_table_is_the_scans(shared_data):
    import json

    from derive_channels import TABLE, table

    assert table(shared_data / "ict_facekit") == json.loads(TABLE.read_text())


def test_every_channel_stands_for_an_arkit_shape():
    from facedrive_addon.core.arkit import ARKIT_NAMES

    assert set(ARKIT_OF) == set(EXTRA_CHANNELS) and set(ARKIT_OF.values()) <= set(ARKIT_NAMES)


ALONE_MISSED = {
    "jaw_left": "issue 19 open: on one of the ten faces (seed 5) jawLeft alone reads 0.797: its lower lip moves "
                "less against its eye distance than the generic face's does",
    "jaw_right": "issue 19 open: as jaw_left (seed 5, 0.797)",
    "mouth_left": "issue 19 open: on seed 1 mouthLeft alone reads 0.78, and 0.27 of it goes to jawLeft (the two "
                  "differ in how far the upper lip goes with the lower, which differs between faces)",
    "mouth_right": "issue 19 open: as mouth_left (seed 1: 0.78, 0.27 to jawRight)",
    "brow_inner": "issue 19 open: on seed 0 browInnerUp alone reads 0.75: no point sits on the inner brow, and "
                  "the brow middles' share of its motion differs between faces",
}


@pytest.mark.shared_data
@pytest.mark.parametrize("channel", [c if c not in ALONE_MISSED else
                                     pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=ALONE_MISSED[c]))
                                     for c in EXTRA_CHANNELS])
def test_each_shape_alone_reads_its_own_channel_on_other_faces(ict, channel):
    """Ten faces sampled from the identities make one channel's scan at 1, the head still: that channel
    reads within 0.8 … 1.25 (as the five curves do: the faces' sizes differ from the table's), every other extra channel and every one of the five curves that
    the shape's part of the face does not carry stays below 0.3."""
    from extra_film import SCANS, points

    k = EXTRA_CHANNELS.index(channel)
    W = np.zeros((2, len(EXTRA_CHANNELS)))
    W[1, k] = 1.0
    for seed in range(10):
        p = points(ict, ict.sampled_face(seed), W, np.zeros(2))
        got = extra_curves(p, CAL)[1]
        assert 0.8 <= got[k] <= 1.25, (channel, seed, got.round(2))
        assert np.delete(got, k).max() < 0.3, (channel, seed, got.round(2))
        five = raw_curves(p, CAL)[1]
        carried = {"face"} if channel.startswith(("smile", "stretch", "pucker", "mouth_")) else set()
        carried |= {"brow"} if channel.startswith("brow") else set()
        carried |= {"face"} if channel.startswith("jaw_") else set()
        others = [j for j, c in enumerate(CURVES) if c not in carried]
        assert five[others].max() < 0.3, (channel, seed, dict(zip(CURVES, five.round(2))))


TURNING_MISSED = ("issue 19 open (and 18's depths): while the head turns, what is left of the turn in the front view "
                  "moves the lower lip and the mouth corners across: on the 50 identities (bench/bench_channels.py) "
                  "jawLeft/Right read r 0.84/0.79, mouthPucker 0.87, mouthStretchLeft 0.87; still, every channel "
                  "r ≥ 0.94, RMSE ≤ 0.06")


@pytest.mark.shared_data
@pytest.mark.parametrize("turning", [False, pytest.param(True, marks=pytest.mark.xfail(strict=True, reason=TURNING_MISSED))],
                         ids=["still", "turning"])
def test_a_performance_of_the_channels_reads_back_its_weights(ict, turning):
    """Ten of ICT's scanned identities (the channels' table is the generic neutral's) perform known runs of
    the twelve channels' scans over an opening jaw (scripts/extra_film.py), the head still or turning ±20°
    and nodding ±10°: from the true points, every fitted channel against its weight, r ≥ 0.9 and RMSE ≤ 0.1
    (issue 19's bound for every mapped key). bench/bench_channels.py prints the same on all 50, and with
    the points off as the tracker's are on the real recording."""
    from extra_film import performance, points

    n = 150
    t = np.linspace(0.0, 1.0, n)
    yaw, pitch = (20 * np.sin(3 * np.pi * t), 10 * np.sin(4.6 * np.pi * t)) if turning else (None, None)
    Ws, got = [], []
    for i in range(10):
        W, jaw = performance(n, 1000 + i)
        res = compute_curves(points(ict, ict.face(i), W, jaw, yaw, pitch), params=CAL)
        Ws.append(W), got.append(res.extra_fitted)
    W, G = np.vstack(Ws), np.vstack(got)
    missed = {}
    for k, c in enumerate(EXTRA_CHANNELS):
        r = np.corrcoef(W[:, k], G[:, k])[0, 1]
        rmse = float(np.sqrt(np.mean((W[:, k] - G[:, k]) ** 2)))
        if not (r >= 0.9 and rmse <= 0.1):
            missed[c] = (round(r, 3), round(rmse, 3))
    assert not missed, missed


def test_a_still_face_moves_no_channel_and_the_papers_scale_leaves_them_calibrated():
    """A face that only leans, tilts and slides (a similarity per frame) moves no extra channel, on either
    scale: the extra channels are weights of scan shapes, never a clip's own maximum."""
    rng = np.random.default_rng(0)
    face = rng.normal(0.0, 30.0, (15, 2)) + 200.0
    t = np.linspace(0.0, 1.0, 40)
    frames = np.stack([(face - 200.0) * (1 + 0.2 * x) @ np.array([[np.cos(x / 4), np.sin(x / 4)],
                                                                 [-np.sin(x / 4), np.cos(x / 4)]]) + 200 + 30 * x
                       for x in t])
    for scale in ("CALIBRATED", "CLIP_MAX"):
        assert np.abs(extra_curves(frames, CurveParams(scale=scale, noise_floor=0.0))).max() < 1e-6


def test_bad_points_are_refused():
    with pytest.raises(ValueError, match="finite points"):
        extra_channels(np.full((3, 15, 2), np.nan), 0)
    with pytest.raises(ValueError, match="shape"):
        extra_channels(np.zeros((3, 14, 2)), 0)


@pytest.mark.shared_data
@pytest.mark.parametrize("split", ["fgnet_talking_face_dev/landmarks68_frames0000-0999.npy",
                                   "fgnet_talking_face_dev2/fgnet_2000_3999_landmarks68_360x288.npy"],
                         ids=["dev", "dev2"])
def test_a_talking_face_moves_its_jaw_and_lips_sideways_little(shared_data, split):
    """The real recording's annotated points (a man talking and laughing toward the camera, the neutral
    frame picked): the motions a talking face barely makes, the jaw and the lips sideways, stay below 0.3
    in 95 % of the frames (issue 18's bound for a channel the clip barely moves), while the laughs reach
    full smiles."""
    from tests.fixtures.fgnet import fgnet_to_points

    res = compute_curves(fgnet_to_points(np.load(shared_data / split)),
                         params=CurveParams(scale="CALIBRATED", neutral=None))
    p95 = dict(zip(EXTRA_CHANNELS, np.percentile(res.extra_fitted, 95, axis=0)))
    for c in ("jaw_left", "jaw_right", "mouth_left", "mouth_right"):
        assert p95[c] < 0.3, (c, round(p95[c], 3))
    assert min(p95["smile_l"], p95["smile_r"]) > 0.7, p95
