"""The rig's motion against real faces' (issue 16): each channel at 1 on ICT-FaceKit faces the rig was not
fitted on (the identities outside its training set, and faces sampled from all identity shapes), against the light-stage scan of the same expression (scripts/scan_match.py measures it,
bench/bench_scan_match.py prints every held-out face). Bounds at the issue's goals: cosine ≥ 0.90 and
magnitude ratio within 0.8–1.25."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from facedrive_addon.core.curves import CURVES
from facedrive_addon.core.rigdef import BASE_DEFINITION, CURRENT_BASE, DEFAULT_DEFINITION, FIT_FILE, apply_fit

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

HELD_OUT = (None,) + tuple(range(5, 50))
"""The ICT neutral and every identity outside the calibration's training set (identities 0–4)."""

NOT_MET: dict[str, str] = {}
"""Channels whose goal is not met yet, with the reason (strict expected failures)."""


@pytest.fixture(scope="module")
def figures(shared_data):
    import scan_match as S
    from calibrate_rig import TRAIN
    from ict import ICT

    assert not set(HELD_OUT) & set(TRAIN)
    ict = ICT(shared_data / "ict_facekit")
    return {face: {m.curve: m for m in S.match(ict, face)} for face in HELD_OUT}


def _channel(curve):
    mark = pytest.mark.xfail(strict=True, reason=NOT_MET[curve]) if curve in NOT_MET else ()
    return pytest.param(curve, marks=mark)


@pytest.mark.parametrize("curve", [_channel(c) for c in CURVES])
def test_each_channel_moves_the_face_as_the_scans_do(figures, curve):
    got = {("neutral" if f is None else f"identity {f}"): (round(m[curve].cosine, 3), round(m[curve].ratio, 3))
           for f, m in figures.items()}
    for face, (cos, ratio) in got.items():
        assert cos >= 0.90 and 0.8 <= ratio <= 1.25, got


SAMPLED = range(20)
"""Faces sampled from all 50 identity shapes (``ICT.sampled_face``): one identity shape alone above the
first few is the neutral within a millimetre, so these are the other faces that differ."""

NOT_MET_SAMPLED = {
    "eye_l": "issue 16 open: on sampled faces the lids reach a cosine of 0.90 median (0.82 worst) and ratios of "
             "0.75–1.20; ICT's eyeBlink is one offset field for every face, and on these faces' wider or narrower "
             "eyes it leaves the lids 0.008–0.036 E apart or pushes them past each other, where the rig closes "
             "each face's own eye",
    "eye_r": "issue 16 open: on sampled faces the lids reach a cosine of 0.90 median (0.83 worst) and ratios of "
             "0.73–1.20 (see eye_l)",
    "mouth": "issue 16 open: on sampled face 13 the open jaw moves the face 0.783 times as much as the scan's "
             "jawOpen (0.779 with rig version 7, 0.80 with version 5; the jaw joint's wider fade of version 6 moves less of the skin over the "
             "jaw's angle); ICT's jawOpen is one offset field for every face, the rig turns each face's own jaw",
}
"""The same on the sampled faces (bench/bench_scan_match.py prints them)."""


@pytest.fixture(scope="module")
def sampled_figures(shared_data):
    import scan_match as S
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    return {seed: {m.curve: m for m in S.match_face(ict, ict.sampled_face(seed))} for seed in SAMPLED}


@pytest.mark.parametrize("curve", [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=NOT_MET_SAMPLED[c]))
                                   if c in NOT_MET_SAMPLED else c for c in CURVES])
def test_each_channel_moves_faces_nobody_scanned_as_the_scans_do(sampled_figures, curve):
    got = {f"sampled {f}": (round(m[curve].cosine, 3), round(m[curve].ratio, 3)) for f, m in sampled_figures.items()}
    for face, (cos, ratio) in got.items():
        assert cos >= 0.90 and 0.8 <= ratio <= 1.25, got


def test_the_fit_file_is_what_the_default_rig_applies():
    """The default definition is the base one with the fit file's values, and the file says where they
    came from; every fitted value it lists is in the definition."""
    fit = json.loads(FIT_FILE.read_text())
    assert DEFAULT_DEFINITION == apply_fit(CURRENT_BASE, fit)
    assert "calibrate_rig.py" in fit["about"] and fit["train_identities"]
    names = {m.name for m in DEFAULT_DEFINITION.muscles}
    for path in fit["fitted"]:
        head = path.split(".")[0]
        assert head in names | {"lids", "jaw"}, path
    assert set(fit["report"]) >= {"brow", "face", "eyes", "mouth"}


def test_a_fit_naming_what_is_not_there_is_refused():
    with pytest.raises(ValueError, match="muscles the definition does not have: nasalis"):
        apply_fit(BASE_DEFINITION, {"muscles": {"nasalis": {"max_contraction": 0.1}}})
    with pytest.raises(ValueError, match="'bend'"):
        apply_fit(BASE_DEFINITION, {"lids": {"bend": 1.0}})


def test_the_calibration_fits_contractions_as_least_squares(shared_data):
    """One step of the calibration, run here: for the fitted shape, the contractions it wrote are the
    non-negative least-squares fit to the training scans (scaled to the scans' motion), so the file is
    the code's output and not numbers typed in."""
    import calibrate_rig as C
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    faces = [C.load_face(ict, i, DEFAULT_DEFINITION) for i in C.TRAIN]
    got, _ = C.fit_contractions(ict, faces, DEFAULT_DEFINITION, "brow")
    want = {m.name: m.max_contraction * m.gain for m in DEFAULT_DEFINITION.muscles
            if m.curve == "brow" and m.name not in C.OFF}
    assert set(got) == set(want)
    np.testing.assert_allclose([got[k] for k in want], list(want.values()), rtol=1e-3)


FOLD_FACES = (None, 12, 27, 44)
"""Held-out faces on which the open jaw's folds are measured (scan_match.folds)."""


@pytest.fixture(scope="module")
def jaw_folds(shared_data):
    import scan_match as S
    from ict import ICT

    from facedrive_addon.core.rig_versions import RIG_VERSION, definition_of

    ict = ICT(shared_data / "ict_facekit")
    out = {}
    for face in FOLD_FACES:
        v = ict.face(face)
        out[face] = {version: S.folds(ict, v, v + S.channel_fields(ict, v, definition_of(version))["mouth"])
                     for version in (2, 3, 4, RIG_VERSION)}
        out[face]["scan"] = S.folds(ict, v, v + ict.expressions["jawOpen"])
    return out


def test_the_open_jaw_folds_the_skin_over_its_angle_no_more(jaw_folds):
    """Rig version 2's jaw faded out within 0.14 eye distances of the jaw joint, and the skin over the
    jaw's angle turned over (228–262 triangles); version 3's wider fade folds fewer than half as many,
    and so does the newest version's."""
    for face, f in jaw_folds.items():
        assert f[3][0] < 0.5 * f[2][0] and f[max(f.keys() - {"scan"})][0] < 0.5 * f[2][0], (face, f)


def test_the_open_jaw_bends_the_face_as_a_real_one(jaw_folds):
    """Issue 16's goal: no more of the face turns over than the scan's own jawOpen turns (the inner lips
    as the mouth parts), and the 99th percentile of the change of angle between neighbouring triangles
    stays within 30°."""
    for face, f in jaw_folds.items():
        newest = f[max(f.keys() - {"scan"})]
        assert newest[0] <= f["scan"][0] and newest[1] <= 30.0, (face, f)


def _open_jaws(ict, faces):
    """Face → (its vertices, FaceDrive's offsets with the mouth curve at 1 alone)."""
    import scan_match as S

    return {face: (v, S.channel_fields(ict, v)["mouth"]) for face, v in faces.items()}


@pytest.fixture(scope="module")
def open_jaws(shared_data):
    """:func:`_open_jaws` on the neutral and every identity the rig was not fitted on."""
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    return ict, _open_jaws(ict, {face: ict.face(face) for face in HELD_OUT})


@pytest.fixture(scope="module")
def sampled_open_jaws(shared_data):
    """:func:`_open_jaws` on the sampled faces."""
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    return ict, _open_jaws(ict, {seed: ict.sampled_face(seed) for seed in SAMPLED})


def _seen_folds(ict, jaws):
    """Face → (FaceDrive's, the scan's jawOpen) :func:`scan_match.visible_folds` on the face that the
    front view shows at rest (the inner lips, hidden behind the outer ones, left out)."""
    import scan_match as S

    return {face: (S.visible_folds(ict, v, v + off), S.visible_folds(ict, v, v + ict.expressions["jawOpen"]))
            for face, (v, off) in jaws.items()}


@pytest.fixture(scope="module")
def seen_folds(open_jaws):
    """:func:`_seen_folds` on the neutral and every identity the rig was not fitted on."""
    return _seen_folds(*open_jaws)


@pytest.fixture(scope="module")
def sampled_seen_folds(sampled_open_jaws):
    """:func:`_seen_folds` on the sampled faces."""
    return _seen_folds(*sampled_open_jaws)


def test_the_open_jaw_turns_no_triangle_of_the_face_that_is_seen_over(seen_folds, sampled_seen_folds):
    """Issue 16: at full opening no triangle of the face seen turns over."""
    assert all(ours[0] == 0 for ours, _ in seen_folds.values()), seen_folds
    assert all(ours[0] == 0 for ours, _ in sampled_seen_folds.values()), sampled_seen_folds


def test_the_open_jaw_bends_no_edge_of_the_face_that_is_seen_more_than_30_degrees(seen_folds):
    """Issue 16's goal: no edge between two triangles of the face seen turns by more than 30° from rest,
    on every held-out identity (rig version 5 bent the lower lip's outer surface by 31° on the median
    face, where Laplace's smoothing of the joins ended with a kink in the weight's slope)."""
    bends = {face: round(ours[1], 1) for face, (ours, _) in seen_folds.items()}
    assert all(b <= 30.0 for b in bends.values()), bends


@pytest.mark.xfail(strict=True, reason="issue 16 open: on sampled faces 6 and 9 the open jaw bends the face seen by "
                   "32.6° and 31.2° at the mouth corners, whose crease is 45–55° at rest (median of the 20 faces "
                   "24.8°; rig version 7: 30.9° and 31.2°, the upper lip drawn down a little with the jaw; version "
                   "5: 36.7°, worst 61°); bench/bench_scan_match.py")
def test_the_open_jaw_bends_no_edge_of_faces_nobody_scanned_more_than_30_degrees(sampled_seen_folds):
    bends = {face: round(ours[1], 1) for face, (ours, _) in sampled_seen_folds.items()}
    assert all(b <= 30.0 for b in bends.values()), bends


def _upper_lip_shares(ict, jaws):
    """Face → :func:`scan_match.upper_lip_share` of its open jaw."""
    import scan_match as S

    return {face: round(S.upper_lip_share(ict, off), 3) for face, (_, off) in jaws.items()}


def test_the_upper_lip_stays_as_the_jaw_opens_on_every_held_out_identity(open_jaws):
    """Issue 16, item 3: the lips part, the upper one staying (its inner edge moves less than a tenth of
    the chin's motion; the scan's own jawOpen moves it 0.06). Rig version 7 took the upper lip's edge for
    the lower's where the lips' edges curl round each other, and moved it 0.11 of the chin (0.14 at
    worst) on these faces; tests/blender/test_imported_head.py checks the imported neutral."""
    shares = _upper_lip_shares(*open_jaws)
    assert max(shares.values()) < 0.1, shares


def test_the_upper_lip_stays_as_the_jaw_opens_on_faces_nobody_scanned(sampled_open_jaws):
    """The same on the sampled faces (rig version 7: up to 0.19, median 0.10). On sampled face 14 the lips
    join close behind their edges, and the joins' smoothing drew the upper lip's edge down by 0.13 of the
    chin until the seam's middle kept each lip's own weight (JawDef.seam_hold)."""
    shares = _upper_lip_shares(*sampled_open_jaws)
    assert max(shares.values()) < 0.1, shares


UPPER_TEETH, LOWER_TEETH = slice(17039, 19247), slice(19247, 21451)
"""ICT's teeth, sixteen parts of their own each (../shared/data/README.md)."""


@pytest.mark.parametrize("face", [None, 27])
def test_the_upper_teeth_stay_and_the_lower_ones_follow_the_jaw(shared_data, face):
    """The bite rises toward the back of the mouth: ICT's upper front teeth hang lower than its lower
    back ones. Version 3's level cut between upper and lower parts sent the upper front teeth down with
    the jaw (kept as it shipped); from version 4 the cut is tilted to the widest gap, and every upper
    tooth stays while every lower one follows."""
    from ict import ICT

    from facedrive_addon.core.rig_versions import RIG_VERSION, definition_of
    from facedrive_addon.core.rigdef import build_rig, loose_parts_inside

    import scan_match as S

    ict = ICT(shared_data / "ict_facekit")
    v = ict.face(face)
    exclude = loose_parts_inside(v, ict.edges)[0]
    weights = {version: build_rig(v, S.true_landmarks(ict, v), definition_of(version), exclude=exclude,
                                  edges=ict.edges).jaw.weights for version in (3, RIG_VERSION)}
    assert weights[3][UPPER_TEETH].max() == 1.0                       # as version 3 shipped
    assert weights[RIG_VERSION][UPPER_TEETH].max() == 0.0 and weights[RIG_VERSION][LOWER_TEETH].min() == 1.0
