"""The per-frame function on the sample head: pure, order-independent, and doing what each curve says."""
import dataclasses
import math

import numpy as np
import pytest

from facedrive_addon.core.drive import FaceDriver, frame_offsets
from facedrive_addon.core.linkage import jaw_angle


@pytest.fixture(scope="module")
def driver(sample_head):
    head, rig = sample_head
    return FaceDriver(head.vertices, rig)


def test_neutral_curves_move_nothing(driver):
    assert np.all(driver.offsets(np.zeros(5)) == 0.0)


def test_pure_and_independent_of_frame_order(driver):
    rng = np.random.default_rng(0)
    frames = rng.uniform(0, 1, (12, 5))
    forward = [driver.offsets(c).copy() for c in frames]
    backward = [driver.offsets(c).copy() for c in frames[::-1]][::-1]
    for a, b in zip(forward, backward):
        np.testing.assert_array_equal(a, b)
    head_vertices = driver.muscles.n_vertices
    assert forward[0].shape == (head_vertices, 3) and forward[0].dtype == np.float32


def test_the_frame_is_the_sum_of_each_muscles_own_field(sample_head, driver):
    """Computed independently of the driver's sparse operator and layout: each muscle's eq. (1) field
    on the rest pose, times gain × largest contraction × its curve, summed (no jaw or lids moving)."""
    head, rig = sample_head
    c = np.array([0.0, 0.0, 0.0, 0.7, 0.2])
    want = np.zeros((len(head.vertices), 3))
    for m in rig.muscles:
        field = m.muscle.unit_field(head.vertices)
        if m.exclude is not None:
            field[m.exclude] = 0.0
        want += m.gain * m.max_contraction * c[m.curve] * field
    np.testing.assert_allclose(driver.offsets(c), want, atol=1e-7)
    np.testing.assert_allclose(frame_offsets(head.vertices, rig, c), want, atol=1e-7)


def test_mouth_curve_opens_the_jaw_and_parts_the_lips(sample_head, driver):
    head, rig = sample_head
    off = driver.offsets([1, 0, 0, 0, 0])
    upper, lower = head.groups["upper_lip_edge"], head.groups["lower_lip_edge"]
    # The lips part: the upper lip moves less than any point of the lower one (from rig version 4 the
    # jaw draws the skin above the slit down a little, most at the corners, as a real jaw does).
    up, gap = np.linalg.norm(off[upper], axis=1), np.linalg.norm(off[lower], axis=1)
    assert up.max() < gap.min() and np.median(up) < 0.2 * np.median(gap)
    assert gap.min() > 0.004                                # the lower lip comes down by > 4 mm
    # A jaw-weight-1 vertex rotates by exactly β = 2α about the jaw axis.
    j = int(np.argmax(rig.jaw.weights))
    v = head.vertices[j] - rig.jaw.pivot
    r = np.linalg.norm(v - (v @ rig.jaw.axis) * rig.jaw.axis)
    beta = jaw_angle(math.pi + 2 * rig.jaw.alpha, rig.jaw.alpha)
    assert np.linalg.norm(off[j]) == pytest.approx(2 * r * math.sin(beta / 2), rel=1e-4)


def test_eye_curves_close_the_lids(sample_head, driver):
    head, rig = sample_head
    lm = head.landmarks
    verts = head.vertices
    idx = {k: int(np.argmin(np.linalg.norm(verts - lm[k], axis=1))) for k in ("P5", "P7", "P6", "P8")}
    open_l = np.linalg.norm(verts[idx["P5"]] - verts[idx["P7"]])
    closed = verts + driver.offsets([0, 1, 0, 0, 0])
    # The left lid margins meet: their height apart (the face's up axis), as the lids slide toward the
    # nose by different amounts (rig version 4), as in a real blink.
    up = rig.jaw.up / np.linalg.norm(rig.jaw.up)
    assert abs((closed[idx["P5"]] - closed[idx["P7"]]) @ up) < 0.1 * open_l
    assert np.linalg.norm(closed[idx["P6"]] - closed[idx["P8"]]) == pytest.approx(
        np.linalg.norm(verts[idx["P6"]] - verts[idx["P8"]]), abs=1e-6)                 # right eye untouched


def test_eye_curves_turn_each_lid_as_scipys_rotations_do_where_two_lids_share_vertices(sample_head):
    """The lids against scipy's rotations in float64, each lid's vertices turned by weight × curve ×
    its angle (the lower lids the other way) and slid toward the nose by its slide's turn about the eye's
    vertical axis, summed where two lids move the same vertex (here every lower lid also reaches into its
    upper lid's margin). Bound: float32's resolution of each vertex's distance from each axis, the
    accuracy the series is fitted to."""
    from scipy.spatial.transform import Rotation

    head, rig = sample_head
    lids = tuple(dataclasses.replace(lid, lower_weights=lid.lower_weights + 0.5 * lid.upper_weights)
                 for lid in rig.eyelids)
    assert all(np.any((lid.upper_weights > 0) & (lid.lower_weights > 0)) for lid in lids)
    assert all(lid.slide_angle > 0 for lid in lids)
    drv = FaceDriver(head.vertices, dataclasses.replace(rig, eyelids=lids))
    p = head.vertices.astype(np.float64)
    for c in ([0, 1, 0, 0, 0], [0, 0.3, 0.8, 0, 0], [0, 0.05, 0, 0, 0]):
        want, bound = np.zeros_like(p), np.zeros(len(p))
        for lid in lids:
            for w, angle, axis in ((lid.upper_weights, lid.upper_angle, lid.axis),
                                   (lid.lower_weights, -lid.lower_angle, lid.axis),
                                   (lid.slide_weights, lid.slide_angle, lid.slide_axis)):
                k = axis / np.linalg.norm(axis)
                v = p - lid.centre
                turn = Rotation.from_rotvec(np.outer(w.astype(np.float64) * c[lid.curve] * angle, k))
                want += turn.apply(v) - v
                bound += (w != 0) * 2.0 ** -23 * np.linalg.norm(v - np.outer(v @ k, k), axis=1)
        got = drv.offsets(c).astype(np.float64)
        err = np.linalg.norm(got - want, axis=1)
        assert np.all(err <= bound + 2.0 ** -24 * np.linalg.norm(want, axis=1)), (c, float((err - bound).max()))
        assert np.all(got[bound == 0] == 0)


def test_face_and_brow_curves_move_their_regions(sample_head, driver):
    head, _ = sample_head
    lm, verts = head.landmarks, head.vertices
    near = lambda k: int(np.argmin(np.linalg.norm(verts - lm[k], axis=1)))
    smile = driver.offsets([0, 0, 0, 1, 0])
    corner = smile[near("P3")]
    assert corner[2] > 0.002 and corner[0] > 0.002          # mouth corner up and out (subject's left, +X)
    brow = driver.offsets([0, 0, 0, 0, 1])
    assert brow[near("P11"), 2] > 0.003                     # brows rise
    assert np.abs(brow[near("P2")]).max() == 0              # the mouth does not


def test_muscles_are_mirror_images(sample_head):
    _, rig = sample_head
    by_name = {m.name: m.muscle for m in rig.muscles}
    for name, m in by_name.items():
        if name.endswith(".L"):
            r = by_name[name[:-2] + ".R"]
            for attr in ("origin", "insertion", "centre"):
                if hasattr(m, attr):
                    a, b = np.array(getattr(m, attr)), np.array(getattr(r, attr))
                    np.testing.assert_allclose(a * (-1, 1, 1), b, atol=1e-12, err_msg=f"{name}.{attr}")


def test_gains_scale_the_muscles(sample_head, driver):
    _, rig = sample_head
    c = np.array([0, 0, 0, 1, 0])
    g = rig.default_gains()
    j = rig.muscle_names.index("zygomatic_major.L")
    g2 = g.copy()
    g2[j] = 0.0
    diff = driver.offsets(c, gains=g) - driver.offsets(c, gains=g2)
    np.testing.assert_allclose(diff, driver.muscles.unit_field(j) * rig.muscles[j].max_contraction * g[j], atol=1e-7)


def test_bad_input(driver, sample_head):
    _, rig = sample_head
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        driver.offsets([0.1, 0.2])
    with pytest.raises(ValueError, match="NaN"):
        driver.offsets([0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="one per muscle"):
        driver.offsets(np.zeros(5), gains=np.ones(3))
    with pytest.raises(ValueError, match="mesh has 10"):
        FaceDriver(np.zeros((10, 3)), rig)


def test_opening_mode_opens_the_mouth_as_wide_as_the_curve_says(sample_head):
    """"OPENING": lips and jaw together part the lip middles by l1 × the widest opening, so a smile
    that already parts them (the face curve lifts the upper lip) takes its share off the jaw."""
    head, rig = sample_head
    rig = dataclasses.replace(rig, jaw=dataclasses.replace(rig.jaw, mode="OPENING"))
    drv = FaceDriver(head.vertices, rig)
    upper, lower = rig.jaw.lips
    assert upper in np.flatnonzero(np.linalg.norm(head.vertices - head.landmarks["P1"], axis=1) < 0.003)
    assert lower in np.flatnonzero(np.linalg.norm(head.vertices - head.landmarks["P2"], axis=1) < 0.003)

    def opening(c):
        o = drv.offsets(np.asarray(c, float))
        return float((o[upper] - o[lower]) @ rig.jaw.up)

    widest = opening([1, 0, 0, 0, 0])
    assert widest > 0.1 * np.linalg.norm(head.landmarks["P9"] - head.landmarks["P10"])
    assert drv.jaw_angle([1, 0, 0, 0, 0]) == pytest.approx(2 * rig.jaw.alpha)
    smile = opening([0, 0, 0, 1, 0])
    assert 0 < smile < 0.3 * widest                       # the smile alone parts the lips a little
    for l1 in (0.25, 0.5, 0.8, 1.0):
        assert opening([l1, 0, 0, 0, 0]) == pytest.approx(l1 * widest, rel=2e-3)
        assert opening([l1, 0, 0, 1, 0]) == pytest.approx(l1 * widest, rel=2e-3)
        assert drv.jaw_angle([l1, 0, 0, 1, 0]) < drv.jaw_angle([l1, 0, 0, 0, 0])
    assert drv.jaw_angle([0.5 * smile / widest, 0, 0, 1, 0]) == 0.0      # the jaw cannot close further
    # Lower gains on the smile's muscles leave more of the opening to the jaw.
    assert drv.jaw_angle([0.5, 0, 0, 1, 0], 0.5 * rig.default_gains()) > drv.jaw_angle([0.5, 0, 0, 1, 0])
    # A rig without lip vertices opens the jaw in proportion to l1.
    plain = FaceDriver(head.vertices, dataclasses.replace(rig, jaw=dataclasses.replace(rig.jaw, lips=None, up=None)))
    assert plain.jaw_angle([0.5, 0, 0, 1, 0]) == pytest.approx(rig.jaw.alpha, abs=1e-4)


def test_changing_jaw_alpha_changes_the_widest_opening(sample_head):
    """Issue 17: in "OPENING" mode the widest opening is 2α for the α set now, not the rig's first α."""
    import dataclasses

    from facedrive_addon.core.drive import FaceDriver

    head, rig = sample_head
    drv = FaceDriver(head.vertices, dataclasses.replace(rig, jaw=dataclasses.replace(rig.jaw, mode="OPENING")))
    for alpha in (0.3, 0.12):
        drv.set_jaw(alpha, "OPENING", drv.rig.jaw.omega)
        beta = drv.jaw_angle([1.0, 0, 0, 0, 0], np.zeros(len(rig.muscles)))
        assert beta == pytest.approx(2 * alpha, abs=1e-9), alpha


def _reordered(head, rig, order):
    """The sample head and its rig with the vertices in another order (new vertex i = old order[i])."""
    inv = np.empty_like(order)
    inv[order] = np.arange(order.size)
    jaw = dataclasses.replace(rig.jaw, weights=rig.jaw.weights[order],
                              lips=None if rig.jaw.lips is None else tuple(int(inv[v]) for v in rig.jaw.lips))
    lids = tuple(dataclasses.replace(lid, upper_weights=lid.upper_weights[order], lower_weights=lid.lower_weights[order],
                                     slide_weights=None if lid.slide_weights is None else lid.slide_weights[order])
                 for lid in rig.eyelids)
    muscles = tuple(dataclasses.replace(m, exclude=None if m.exclude is None else inv[np.asarray(m.exclude)])
                    for m in rig.muscles)
    return head.vertices[order], dataclasses.replace(rig, jaw=jaw, eyelids=lids, muscles=muscles)


@pytest.fixture(scope="module")
def split_face(sample_head, driver):
    """The sample head's vertices reordered as an importer might leave them: the lower face, then
    every vertex the rig never moves, then the eyes and brows (so the rig's terms have a long gap)."""
    head, rig = sample_head
    moved = np.zeros(len(head.vertices), bool)
    moved[driver.touched] = True
    lids = np.zeros(len(head.vertices), bool)
    lids[[i for lid in rig.eyelids for w in (lid.upper_weights, lid.lower_weights, lid.slide_weights)
          if w is not None for i in np.flatnonzero(w)]] = True
    low = moved & ~lids & (head.vertices[:, 2] < head.landmarks["P10"][2])
    order = np.concatenate([np.flatnonzero(low), np.flatnonzero(~moved), np.flatnonzero(moved & ~low)])
    rest, rig2 = _reordered(head, rig, order)
    return order, rest, FaceDriver(rest, rig2)


def test_the_frame_does_not_depend_on_the_order_of_the_vertices(driver, split_face):
    order, _, split = split_face
    rng = np.random.default_rng(5)
    for c in [np.ones(5), *rng.uniform(0, 1, (6, 5))]:
        np.testing.assert_allclose(split.offsets(c), driver.offsets(c)[order], rtol=0, atol=1e-8)


def test_positions_are_rest_plus_offsets_and_leave_what_never_moves_alone(sample_head, split_face):
    """`positions` writes only where something can move (the gap is not written: a NaN put there
    stays), and after other gains, curves and a muscle switched off and on again it holds exactly
    what a fresh driver gives: nothing of an earlier frame is left behind."""
    head, rig = sample_head
    order, rest, split = split_face
    still = np.setdiff1d(np.arange(len(rest)), split.touched)
    co = rest.astype(np.float32)
    co[still] = np.nan
    rng = np.random.default_rng(6)
    g = rig.default_gains()
    off = g.copy()
    off[rig.muscle_names.index("zygomatic_major.L")] = 0.0
    for gains in (g, off, 1.5 * g, g):
        for c in rng.uniform(0, 1, (3, 5)):
            split.positions(co, c, gains)
            fresh = FaceDriver(rest, split.rig).offsets(c, gains)
            np.testing.assert_allclose(co[split.touched], rest[split.touched] + fresh[split.touched], rtol=0, atol=2e-7)
    assert np.all(np.isnan(co[still]))
