"""ARKit names, FaceDrive's curves as ARKit weights, Live Link Face's CSV (issue 19, items 1 and 4)."""
from __future__ import annotations

import numpy as np
import pytest

from facedrive_addon.core import arkit as A
from facedrive_addon.core.curves import CURVES


@pytest.mark.parametrize("spelt, name", [
    ("jawOpen", "jawOpen"), ("JawOpen", "jawOpen"), ("jaw_open", "jawOpen"), ("JAW_OPEN", "jawOpen"),
    ("eyeBlinkLeft", "eyeBlinkLeft"), ("eyeBlink_L", "eyeBlinkLeft"), ("EyeBlink_L", "eyeBlinkLeft"),
    ("eye_blink.l", "eyeBlinkLeft"), ("EyeBlinkRight", "eyeBlinkRight"), ("eyeBlink_R", "eyeBlinkRight"),
    ("mouthSmile_L", "mouthSmileLeft"), ("browOuterUp_R", "browOuterUpRight"), ("browInnerUp", "browInnerUp"),
    ("mouthLeft", "mouthLeft"), ("mouthRollUpper", "mouthRollUpper"), ("mouthFunnel", "mouthFunnel"),
    ("mouthPucker", "mouthPucker"), ("cheekSquint_R", "cheekSquintRight"), ("tongueOut", "tongueOut"),
])
def test_the_usual_spellings_are_read(spelt, name):
    assert A.canonical(spelt) == name


@pytest.mark.parametrize("other", ["Basis", "FaceDrive", "smile", "Key 1", "eyeBlink", ""])
def test_other_names_are_no_arkit_shape(other):
    assert A.canonical(other) is None


def test_every_name_of_ict_facekits_expressions_is_read(shared_data):
    """ICT-FaceKit's 53 expression shapes carry ARKit names with _L/_R; it splits browInnerUp and cheekPuff,
    which ARKit has whole, into halves, and has no tongueOut: 51 of ARKit's 52 shapes."""
    with np.load(shared_data / "ict_facekit" / "expressions.npz") as z:
        names = list(z.files)
    read = {n: A.canonical(n) for n in names}
    assert None not in read.values(), [n for n, a in read.items() if a is None]
    assert read["browInnerUp_L"] == read["browInnerUp_R"] == "browInnerUp"
    assert set(A.ARKIT_NAMES) - set(read.values()) == {"tongueOut"}


def test_the_default_mapping_gives_each_curve_its_shapes():
    curves = np.array([[0.5, 0.2, 0.3, 0.4, 0.6]])
    w = A.weights(curves)[0]
    got = {n: w[i] for i, n in enumerate(A.ARKIT_NAMES) if w[i]}
    assert got == pytest.approx({"jawOpen": 0.5, "eyeBlinkLeft": 0.2, "eyeBlinkRight": 0.3, "mouthSmileLeft": 0.4,
                                 "mouthSmileRight": 0.4, "browInnerUp": 0.6, "browOuterUpLeft": 0.6,
                                 "browOuterUpRight": 0.6})


def test_a_mapping_sums_its_gains_within_0_and_1():
    mapping = {"face": (("mouthSmile_L", 0.5),), "mouth": (("mouthSmileLeft", 2.0),)}
    w = A.weights(np.array([[0.4, 0, 0, 0.6, 0]]), mapping)[0]
    assert w[A.ARKIT_NAMES.index("mouthSmileLeft")] == pytest.approx(1.0)      # 0.3 + 0.8, held at 1
    assert np.count_nonzero(w) == 1


@pytest.mark.parametrize("mapping, match", [({"nose": (("jawOpen", 1.0),)}, "channel FaceDrive does not have"),
                                            ({"mouth": (("yawn", 1.0),)}, "no ARKit blendshape name"),
                                            ({"mouth": (("jawOpen", float("nan")),)}, "finite number")])
def test_a_bad_mapping_is_refused_with_the_reason(mapping, match):
    with pytest.raises(ValueError, match=match):
        A.weights(np.zeros((2, len(CURVES))), mapping)


def test_bad_curves_are_refused():
    with pytest.raises(ValueError, match="shape"):
        A.weights(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="NaN"):
        A.weights(np.full((3, 5), np.nan))


def test_the_csv_is_live_link_faces_and_reads_back():
    rng = np.random.default_rng(0)
    w = rng.uniform(0, 1, (30, 52))
    head = rng.uniform(-0.5, 0.5, (30, 3))
    times = np.arange(30) / 30.0 + 3725.0              # an hour, two minutes and five seconds in
    text = A.write_live_link_csv(times, 30.0, w, head)
    lines = text.splitlines()
    assert lines[0].split(",")[:4] == ["Timecode", "BlendShapeCount", "EyeBlinkLeft", "EyeLookDownLeft"]
    assert lines[0].split(",")[-9:] == list(A.LIVE_LINK_ROTATIONS) and len(lines[0].split(",")) == 63
    assert lines[1].split(",")[:2] == ["01:02:05:00.000", "61"]
    assert lines[8].split(",")[0] == "01:02:05:07.000"
    back = A.read_live_link_csv(text)
    np.testing.assert_allclose(back.weights, w, atol=1e-6)
    np.testing.assert_allclose(back.head, head, atol=1e-6)
    assert back.timecodes[0] == "01:02:05:00.000"


def test_a_csv_is_read_by_its_column_names():
    text = "Timecode,BlendShapeCount,JawOpen,eyeBlink_L\n00:00:00:00.000,2,0.25,0.5\n"
    back = A.read_live_link_csv(text)
    assert back.weights[0, A.ARKIT_NAMES.index("jawOpen")] == 0.25
    assert back.weights[0, A.ARKIT_NAMES.index("eyeBlinkLeft")] == 0.5
    assert np.count_nonzero(back.weights) == 2 and not back.head.any()


@pytest.mark.parametrize("text, match", [("", "empty"), ("a,b\n1,2\n", "Timecode"),
                                         ("Timecode,Foo\n1,2\n", "no column is an ARKit"),
                                         ("Timecode,JawOpen\n1\n", "row 2 has 1 values"),
                                         ("Timecode,JawOpen\n1,x\n", "not a number"),
                                         ("Timecode,JawOpen\n1,nan\n", "NaN")])
def test_a_bad_csv_is_refused_with_the_reason(text, match):
    with pytest.raises(ValueError, match=match):
        A.read_live_link_csv(text)


def test_head_angles_are_yaw_pitch_roll_in_the_camera_frame():
    from scipy.spatial.transform import Rotation

    rv = Rotation.from_euler("YXZ", [[0.3, -0.2, 0.1], [0.0, 0.0, 0.0]]).as_rotvec()
    np.testing.assert_allclose(A.head_angles(rv), [[0.3, -0.2, 0.1], [0, 0, 0]], atol=1e-12)


def test_timecodes_are_read_at_the_rate_their_frames_count():
    sec, rate = A.timecode_seconds(["00:00:01:00.000", "00:00:01:59.500", "01:00:00:30"])
    assert rate == 60
    np.testing.assert_allclose(sec, [1.0, 1 + 59.5 / 60, 3600.5])
    assert A.timecode_seconds(["00:00:00:24"])[1] == 25
    with pytest.raises(ValueError, match="not HH:MM:SS:FF"):
        A.timecode_seconds(["12.5"])


def test_a_faster_capture_keeps_one_row_per_scene_frame():
    t = np.arange(121) / 60.0                       # two seconds at 60 fps
    frames, rows = A.rows_on_frames(t, 30.0, 10)
    np.testing.assert_array_equal(frames, np.arange(10, 71))
    np.testing.assert_array_equal(rows, np.arange(0, 121, 2))
    frames, rows = A.rows_on_frames(np.arange(10) / 24.0, 48.0, 1)      # slower: a frame between rows
    np.testing.assert_array_equal(frames, 1 + 2 * np.arange(10))
