"""Landmarks and the rig definition: validation, and one definition on different meshes."""
import numpy as np
import pytest

from facedrive_addon.core.landmarks import LANDMARK_IDS, check_landmarks, face_frame
from facedrive_addon.core.rigdef import build_rig, regions


def test_face_frame_of_the_sample_head(sample_head):
    head, _ = sample_head
    f = face_frame(head.landmarks)
    np.testing.assert_allclose(f.axes[0], [1, 0, 0], atol=1e-9)          # u: toward the subject's left, +X
    assert f.axes[1] @ [0, 0, 1] > np.cos(np.radians(20))               # v: up (tilted back by the face's slope)
    assert f.axes[2] @ [0, -1, 0] > np.cos(np.radians(20))              # w: out of the face, toward −Y
    assert f.unit == pytest.approx(0.09, abs=0.005)
    q = f.to_face(head.landmarks["P1"])
    np.testing.assert_allclose(f.to_object(q), head.landmarks["P1"], atol=1e-12)


def test_rig_is_complete(sample_head):
    head, rig = sample_head
    names = set(rig.muscle_names)
    for m in ("zygomatic_major", "risorius", "levator_labii_superioris", "quadratus_labii_superioris",
              "depressor_anguli_oris", "masseter", "orbicularis_oculi", "frontalis", "frontalis_medial", "corrugator"):
        assert {m + ".L", m + ".R"} <= names
    assert {"orbicularis_oris", "depressor_labii_inferioris"} <= names
    assert rig.jaw is not None and len(rig.eyelids) == 2
    assert regions(head.vertices, head.landmarks, edges=head.edges()).separate_lips


def test_same_definition_fits_a_scaled_rotated_copy(sample_head):
    """The rig is written relative to the landmarks: transform the face, the rig follows."""
    head, rig = sample_head
    a = np.radians(30)
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]) * 2.5
    t = np.array([0.3, -1.0, 0.5])
    move = lambda p: np.asarray(p) @ R.T + t
    lm2 = {k: move(v) for k, v in head.landmarks.items()}
    excl = np.zeros(len(head.vertices), bool)
    excl[head.groups["exclude"]] = True
    rig2 = build_rig(move(head.vertices), lm2, exclude=excl, edges=head.edges())
    for m1, m2 in zip(rig.muscles, rig2.muscles):
        if hasattr(m1.muscle, "origin"):
            np.testing.assert_allclose(move(m1.muscle.origin), m2.muscle.origin, atol=1e-12)
    np.testing.assert_allclose(rig.jaw.weights, rig2.jaw.weights, atol=1e-6)


def _lm(head):
    return {k: np.array(v) for k, v in head.landmarks.items()}


def test_missing_landmarks_are_named(sample_head):
    head, _ = sample_head
    lm = _lm(head)
    del lm["P7"], lm["JAW"]
    with pytest.raises(ValueError, match=r"missing landmarks: P7 \(lower eyelid L\), JAW \(jaw pivot\)"):
        check_landmarks(lm)


@pytest.mark.parametrize("change, match", [
    (lambda lm: lm.update(P10=lm["P9"].copy()), "zero eye distance"),
    (lambda lm: [lm.__setitem__(k, lm[k] + (0, 0, 0.2)) for k in ("P1", "P2", "P3", "P4")], "mouth is above the eyes|brows"),
    (lambda lm: lm.update(P1=lm["P2"] - (0, 0, 0.01)), "upper lip"),
    (lambda lm: [lm.__setitem__(k, lm[k] * (-1, 1, 1)) for k in LANDMARK_IDS], "swapped"),
    (lambda lm: lm.update(N=np.array([np.nan, 0, 0])), "not finite"),
])
def test_impossible_landmarks(sample_head, change, match):
    head, _ = sample_head
    lm = _lm(head)
    change(lm)
    with pytest.raises(ValueError, match=match):
        build_rig(head.vertices, lm)


def test_jaw_lips_are_checked(sample_head):
    import dataclasses

    _, rig = sample_head
    jaw = rig.jaw
    with pytest.raises(ValueError, match="give both or neither"):
        dataclasses.replace(jaw, up=None)
    with pytest.raises(ValueError, match="two different vertex indices"):
        dataclasses.replace(jaw, lips=(jaw.lips[0], jaw.lips[0]))
    with pytest.raises(ValueError, match="two different vertex indices"):
        dataclasses.replace(jaw, lips=(0, len(jaw.weights)))
    with pytest.raises(ValueError, match="non-zero 3-vector"):
        dataclasses.replace(jaw, up=(0.0, 0.0, 0.0))


def _smile(sample_head, version=None):
    """The sample head under l4 = 1 alone: (head, rest vertices, eye distance E, per-vertex offsets,
    which vertices the rig may move); the rig of ``version`` (default the newest)."""
    from facedrive_addon.core.drive import FaceDriver
    from facedrive_addon.core.rig_versions import definition_of

    head, rig = sample_head
    V = head.vertices
    if version is not None:
        rig = build_rig(V, head.landmarks, definition_of(version), exclude=np.isin(np.arange(len(V)), head.groups["exclude"]),
                        edges=head.edges())
    off = FaceDriver(V, rig).offsets(np.array([0.0, 0.0, 0.0, 1.0, 0.0]))
    free = np.ones(len(V), bool)
    free[head.groups["exclude"]] = False
    return head, V, np.linalg.norm(head.landmarks["P9"] - head.landmarks["P10"]), off, free


def test_the_face_curve_moves_the_eye_corner_with_its_surroundings_and_not_the_brows(sample_head):
    """Rig version 1 (the sample's, placed by hand so that the paper's face curve reads itself back): a
    smile (l4 alone) draws each eye's outer corner and the skin beside it inward and up alike — what a
    tracker following the skin around the corner can see — and leaves the brows to l5. (Version 2
    follows the scans, where a smile hardly moves the eye corners: tests/core/test_scan_match.py.)"""
    head, V, e, off, free = _smile(sample_head, version=1)
    near = lambda p: np.flatnonzero(free)[np.argmin(np.linalg.norm(V[free] - p, axis=1))]
    for corner, brow, out in (("P9", "P13", 1.0), ("P10", "P14", -1.0)):
        c = head.landmarks[corner]
        d_corner = off[near(c)][[0, 2]]
        d_beside = off[near(c + (out * 0.1 * e, 0.0, -0.03 * e))][[0, 2]]
        assert np.linalg.norm(d_corner) > 0.02 * e
        assert d_corner[0] * out < 0 and d_corner[1] > 0                  # inward and up
        cos = d_corner @ d_beside / (np.linalg.norm(d_corner) * np.linalg.norm(d_beside))
        assert cos > np.cos(np.radians(30)) and np.linalg.norm(d_beside) > 0.5 * np.linalg.norm(d_corner)
        assert np.linalg.norm(off[near(head.landmarks[brow])]) < 1e-4 * e


def test_the_face_curve_moves_the_cheek_beside_the_mouth_corner_with_it(sample_head):
    """In a smile (l4 alone) the cheek beside each mouth corner goes along with the corner, as on a
    real face: 0.15 E out from the corner, on the skin the camera sees, at least half the corner's
    motion and in about its direction. (Cones of 22° and 20° for the zygomatic major and the
    risorius left 0.37 of it there and none at 0.2 E: the corner slid over a still cheek.)"""
    head, V, e, off, free = _smile(sample_head)

    def seen(p):                    # the front-most skin vertex under p, the camera looking along +Y
        c = np.flatnonzero(free & (np.hypot(V[:, 0] - p[0], V[:, 2] - p[2]) < 0.02 * e))
        return c[np.argmin(V[c, 1])]

    for corner, out in (("P3", 1.0), ("P4", -1.0)):
        c = head.landmarks[corner]
        d_corner = off[seen(c)][[0, 2]]
        d_cheek = off[seen(c + (out * 0.15 * e, 0.0, 0.0))][[0, 2]]
        assert d_corner[0] * out > 0 and d_corner[1] > 0                  # outward and up
        cos = d_corner @ d_cheek / (np.linalg.norm(d_corner) * np.linalg.norm(d_cheek))
        assert cos > np.cos(np.radians(20))
        assert np.linalg.norm(d_cheek) > 0.5 * np.linalg.norm(d_corner)


def test_an_unknown_exclusion_is_named(sample_head):
    import dataclasses

    from facedrive_addon.core.rigdef import DEFAULT_DEFINITION

    head, _ = sample_head
    bad = dataclasses.replace(DEFAULT_DEFINITION.muscles[0], exclude="brow")
    definition = dataclasses.replace(DEFAULT_DEFINITION, muscles=(bad,) + DEFAULT_DEFINITION.muscles[1:])
    with pytest.raises(ValueError, match=r"zygomatic_major.*exclude must be one of .*'brows'.*got 'brow'"):
        build_rig(head.vertices, head.landmarks, definition=definition, edges=head.edges())


def test_loose_parts_inside_the_head_are_the_sample_heads_own_exclusions(sample_head):
    """Issue 17: teeth, tongue and eyeballs modelled as loose parts are found without a vertex group;
    on the sample head they are exactly what its "FaceDrive exclude" group names (teeth, mouth)."""
    from facedrive_addon.core.rigdef import loose_parts_inside

    head, _ = sample_head
    mask, parts = loose_parts_inside(head.vertices, head.edges())
    want = np.zeros(len(head.vertices), bool)
    want[head.groups["exclude"]] = True
    assert parts > 0 and np.array_equal(mask, want)
    one = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    assert loose_parts_inside(one, [[0, 1], [1, 2], [2, 3]]) == (pytest.approx(np.zeros(4, bool)), 0)


def _grid(n=21):
    """An n × n grid of unit squares in the plane z = 0, as vertices and edges (rows of v = const)."""
    u, v = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    p = np.stack([u.ravel(), v.ravel(), np.zeros(n * n)], axis=1)
    idx = np.arange(n * n).reshape(n, n)
    edges = np.concatenate([np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1),
                            np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], 1)])
    return p, edges


def test_a_weight_step_where_the_lips_join_becomes_an_even_ramp_along_the_sheet():
    """A sheet joining the two lips (the rows above v = 10 the upper side, at weight 0; the rest the
    lower, at 1): the weights within reach of the joining edges come to an even ramp between the two
    sides' weights, and nothing beyond reach changes."""
    from facedrive_addon.core.rigdef import smooth_across_joins

    p, edges = _grid()
    upper = p[:, 1] > 10
    w = np.where(upper, 0.0, 1.0)
    out = smooth_across_joins(p, edges, w, upper, reach=3.0)
    far = np.abs(p[:, 1] - 10.5) > 4.0
    np.testing.assert_array_equal(out[far], w[far])
    column = out[p[:, 0] == 10][np.argsort(p[p[:, 0] == 10, 1])]      # up one column, v = 0 … 20
    changed = np.flatnonzero(column != w[p[:, 0] == 10][np.argsort(p[p[:, 0] == 10, 1])])
    lo, hi = changed.min() - 1, changed.max() + 1                      # the rows that hold the ramp
    assert lo <= 8 and hi >= 13                                         # reach 3 from the rows 10 and 11
    np.testing.assert_allclose(column[lo:hi + 1], np.linspace(1.0, 0.0, hi - lo + 1), atol=1e-9)


def test_the_biharmonic_ramp_leaves_the_zone_without_a_kink():
    """Version 6's smoothing (order 2) on the same sheet: the weights still go from one side's to the
    other's, monotone, and nothing beyond reach changes, but where the zone ends the weight's slope
    runs on from the side's (0) instead of turning at once to the ramp's: the largest change of slope
    between neighbouring rows, which is where the skin bends, is smaller than Laplace's."""
    from facedrive_addon.core.rigdef import smooth_across_joins

    p, edges = _grid()
    upper = p[:, 1] > 10
    w = np.where(upper, 0.0, 1.0)
    col = p[:, 0] == 10
    order = np.argsort(p[col, 1])
    kinks = {}
    for k in (1, 2):
        out = smooth_across_joins(p, edges, w, upper, reach=3.0, order=k)
        far = np.abs(p[:, 1] - 10.5) > 4.0
        np.testing.assert_array_equal(out[far], w[far])
        column = out[col][order]
        assert np.all(np.diff(column) <= 1e-12) and column[0] == 1.0 and column[-1] == 0.0
        kinks[k] = np.abs(np.diff(column, 2)).max()
    assert kinks[2] < 0.6 * kinks[1], kinks
    with pytest.raises(ValueError, match="order must be 1"):
        smooth_across_joins(p, edges, w, upper, reach=3.0, order=3)


def test_sides_that_meet_only_across_a_split_or_on_a_piece_within_reach_keep_their_weights():
    """No edge joins the two sides (a cut mouth, its lips apart): nothing changes. A small piece wholly
    within reach of a joining edge has nothing around it to hold the weights: it keeps its own."""
    from facedrive_addon.core.rigdef import smooth_across_joins

    p, edges = _grid()
    upper = p[:, 1] > 10
    w = np.where(upper, 0.0, 1.0)
    cut = edges[upper[edges[:, 0]] == upper[edges[:, 1]]]
    np.testing.assert_array_equal(smooth_across_joins(p, cut, w, upper, reach=3.0), w)
    piece = np.array([[0, 1], [1, 2], [2, 3]]) + len(p)              # a four-vertex piece, split in two sides
    p2 = np.concatenate([p, [[0, 30, 0], [0, 31, 0], [0, 32, 0], [0, 33, 0]]])
    upper2 = np.concatenate([upper, [False, False, True, True]])
    w2 = np.concatenate([w, [1.0, 1.0, 0.0, 0.0]])
    out = smooth_across_joins(p2, np.concatenate([edges, piece]), w2, upper2, reach=10.0)
    np.testing.assert_array_equal(out[-4:], w2[-4:])
    assert np.all(np.isfinite(out))


def _triangles(faces):
    return np.array([(f[0], f[k], f[k + 1]) for f in faces for k in range(1, len(f) - 1)])


@pytest.mark.parametrize("topology", ["latlong", "ico"])
def test_the_open_jaw_parts_the_lips_and_turns_no_triangle_of_the_face_over(topology):
    """Issue 16: when the jaw opens as far as it goes the lips part, and no triangle of the face turns
    over, on the sample head's split lips (quads, the slit cut) and on its second mesh's fused lips (an
    icosphere's triangles, with teeth lying against the lips: version 4 took those for a seam, read the
    lips as split and stepped the weight across the fused slit)."""
    from facedrive_addon.core.drive import FaceDriver
    from facedrive_addon.samples.head import HeadParams, make_head

    h = make_head(HeadParams(topology=topology))
    exclude = np.zeros(len(h.vertices), bool)
    exclude[h.groups["exclude"]] = True
    rig = build_rig(h.vertices, h.landmarks, exclude=exclude, edges=h.edges())
    moved = h.vertices + FaceDriver(h.vertices, rig).offsets(np.array([1.0, 0, 0, 0, 0]), rig.default_gains())
    t = _triangles(h.faces)
    t = t[~exclude[t].any(axis=1)]

    def normals(x):
        return np.cross(x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]])

    turned = np.einsum("ij,ij->i", normals(h.vertices), normals(moved)) < 0
    assert not turned.any(), face_frame(h.landmarks).to_face(h.vertices[t[turned]].mean(axis=1))
    up, low = (int(np.argmin(np.linalg.norm(h.vertices - h.landmarks[k], axis=1))) for k in ("P1", "P2"))
    opened = np.linalg.norm(moved[up] - moved[low]) - np.linalg.norm(h.vertices[up] - h.vertices[low])
    # Metres: the bound is the error it guards (an imported head's yawn parted its lips by under 3 mm).
    assert opened > 0.003 and np.linalg.norm(moved[up] - h.vertices[up]) < 0.2 * np.linalg.norm(moved[low] - h.vertices[low])
    # The lower lip goes down with the chin, on fused lips as on split ones: where the smoothing of the
    # corners' joins reached across a fused slit (rig version 6 before JawDef.fused_join_reach) it went
    # 0.69 of the chin's way, and the lips stretched down closed instead of opening (docs/two_meshes.png).
    f = face_frame(h.landmarks).to_face(h.vertices)
    p2 = face_frame(h.landmarks).to_face(h.landmarks["P2"])
    chin = int(np.argmin(np.where((np.abs(f[:, 0]) < 0.05) & (f[:, 2] > p2[2] - 0.5), f[:, 1], np.inf)))
    assert np.linalg.norm(moved[low] - h.vertices[low]) > 0.8 * np.linalg.norm(moved[chin] - h.vertices[chin])
    assert regions(h.vertices, h.landmarks, edges=h.edges()).separate_lips == (topology == "latlong")
