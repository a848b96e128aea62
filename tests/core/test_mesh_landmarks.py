"""Landmarks found on head meshes (issue 16, item 1): whatever the mesh's axes, size and turn, on faces the
template did not learn from. Bounds at the issue's goals: mean ≤ 0.05 and max ≤ 0.10 eye-corner
distances from the true landmarks over the fifteen points. bench/bench_landmarks.py prints every face."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facedrive_addon.core import points as P
from facedrive_addon.core.landmarks import LANDMARK_IDS
from facedrive_addon.core.mesh_landmarks import TEMPLATE_FILE, find_landmarks

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

GOAL_MEAN, GOAL_MAX = 0.05, 0.10
HELD_OUT = (25, 29, 33, 37, 41, 45, 49)
"""Identities outside the template's (derive_face_template.TRAIN: 0–24); the bench runs all 50."""


@pytest.fixture(scope="module")
def ict(shared_data):
    from ict import ICT

    return ICT(shared_data / "ict_facekit")


@pytest.fixture(scope="module")
def ict_triangles(ict):
    return np.array([(f[0], f[k], f[k + 1]) for f in ict.polygons for k in range(1, len(f) - 1)])


def errors(found, truth) -> np.ndarray:
    """The fifteen points' distances from the truth, in the truth's eye-corner distances."""
    e = np.linalg.norm(truth["P9"] - truth["P10"])
    return np.array([np.linalg.norm(found.landmarks[k] - truth[k]) / e for k in P.POINT_IDS])


def _moved(lm: dict, m: np.ndarray, scale: float) -> dict:
    return {k: scale * m @ v for k, v in lm.items()}


ORIENTATIONS = {
    "as in the file (Y up, facing +Z, cm)": (np.eye(3), 1.0),
    "as Blender's OBJ import leaves it (Z up, facing -Y, m)": (Rotation.from_euler("x", 90, degrees=True).as_matrix(), 0.01),
    "turned 25°, nodding 10°, tilted 8°": (Rotation.from_euler("yxz", [25, -10, 8], degrees=True).as_matrix(), 1.0),
    "upside down, facing +X": (Rotation.from_euler("zy", [180, 90], degrees=True).as_matrix(), 1.0),
}


@pytest.mark.parametrize("name", ORIENTATIONS)
def test_found_on_the_ict_neutral_however_it_lies(ict, ict_triangles, name):
    import scan_match as S

    m, scale = ORIENTATIONS[name]
    truth = _moved(S.true_landmarks(ict, ict.neutral), m, scale)
    found = find_landmarks(scale * ict.neutral @ m.T, ict_triangles)
    err = errors(found, truth)
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, dict(zip(P.POINT_IDS, err.round(3)))
    assert set(found.landmarks) == set(LANDMARK_IDS)
    for k in ("EYE_L", "EYE_R"):                  # the eyeballs are loose spheres: their centres are found
        assert np.linalg.norm(found.landmarks[k] - truth[k]) / np.linalg.norm(truth["P9"] - truth["P10"]) <= GOAL_MAX


@pytest.mark.parametrize("identity", HELD_OUT)
def test_found_on_identities_the_template_did_not_learn(ict, ict_triangles, identity):
    import scan_match as S
    from derive_face_template import TRAIN

    assert identity not in TRAIN
    v = ict.face(identity)
    err = errors(find_landmarks(v, ict_triangles), S.true_landmarks(ict, v))
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, dict(zip(P.POINT_IDS, err.round(3)))


def test_lips_that_stand_out_of_the_template_are_found_on_their_front(ict, ict_triangles):
    """A sampled face whose lips stand 0.2 eye distances farther out than ICT's neutral (seed 6): the lip
    points are read on the lips' front, not put onto the inner lip behind it (0.15 behind before the
    lips were read from the skin's profile)."""
    import scan_match as S

    v = ict.sampled_face(6)
    truth, found = S.true_landmarks(ict, v), find_landmarks(v, ict_triangles)
    err = errors(found, truth)
    assert max(err[P.index_of(k)] for k in ("P1", "P2", "P3", "P4")) <= GOAL_MAX, dict(zip(P.POINT_IDS, err.round(3)))


SAMPLED_HELD_OUT = range(10, 20)


@pytest.fixture(scope="module")
def sampled_errors(ict, ict_triangles):
    """Seed → each point's error on the held-out sampled faces."""
    import scan_match as S

    out = {}
    for seed in SAMPLED_HELD_OUT:
        v = ict.sampled_face(seed)
        out[seed] = errors(find_landmarks(v, ict_triangles), S.true_landmarks(ict, v))
    return out


@pytest.mark.xfail(strict=True, reason="issue 16 open for meshes without colour: on faces sampled from ICT's "
                   "identity shapes (held out from the lips' constants) 18 of 20 are within the goal "
                   "(bench/bench_landmarks.py); the other two miss the brows (0.12–0.17 eye distances), which are "
                   "hair, not shape, and follow the fitted face where the mesh carries no colour to read them from")
def test_found_on_faces_nobody_scanned(sampled_errors):
    for seed, err in sampled_errors.items():
        assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, (seed, dict(zip(P.POINT_IDS, err.round(3))))


@pytest.fixture(scope="module")
def painted(ict, ict_triangles):
    """Seed → (found with the colours, the truth) on the held-out sampled faces painted as the known-weights
    film paints ICT's head (held out from the brows' constants too: mesh_landmarks.BROW_CHOSEN_ON)."""
    import scan_match as S
    from film_ict import vertex_colours

    out = {}
    for seed in SAMPLED_HELD_OUT:
        v = ict.sampled_face(seed)
        out[seed] = (find_landmarks(v, ict_triangles, vertex_colours(ict, v)), S.true_landmarks(ict, v))
    return out


def test_found_on_painted_faces_nobody_scanned(painted):
    """Where the mesh carries its colour, the brows are read from it: every point of every face within the
    goal (shape alone misses two of these faces' brows)."""
    got = {seed: errors(found, truth) for seed, (found, truth) in painted.items()}
    bad = {seed: dict(zip(P.POINT_IDS, e.round(3))) for seed, e in got.items()
           if not (e.mean() <= GOAL_MEAN and e.max() <= GOAL_MAX)}
    assert not bad, bad
    assert all(not found.unsure for found, _ in painted.values()), {s: f.unsure for s, (f, _) in painted.items()}


def test_a_face_painted_without_brows_keeps_the_placed_ones_and_says_so(ict, ict_triangles):
    """No dark band above the eyes (a lid line, the lashes and the hairline are no brow): the brows stay
    where the fitted face has them, named as not confirmed, and the note says why."""
    from film_ict import vertex_colours

    v = ict.sampled_face(SAMPLED_HELD_OUT[0])
    found = find_landmarks(v, ict_triangles, vertex_colours(ict, v, leave_out=("brows",)))
    shape_only = find_landmarks(v, ict_triangles)
    assert set(found.unsure) >= {"P11", "P12", "P13", "P14"}
    for k in ("P11", "P12", "P13", "P14"):
        np.testing.assert_allclose(found.landmarks[k], shape_only.landmarks[k])
    assert any("shows no dark band" in n for n in found.notes), found.notes


def test_the_mouth_of_split_lips_is_found_at_their_seam(sampled_errors):
    """ICT's lips are two surfaces lying on each other: the slit is read where they meet, not at a fold
    under the lower lip that is sharper than the slit, and the corners go with it (before, three of these
    faces had a lip point 0.13–0.15 eye distances off: two read the mouth a lip too low)."""
    lips = [P.index_of(k) for k in ("P1", "P2", "P3", "P4")]
    got = {seed: dict(zip(("P1", "P2", "P3", "P4"), err[lips].round(3))) for seed, err in sampled_errors.items()}
    assert all(max(e.values()) <= GOAL_MAX for e in got.values()), got


STRETCHES = {"15% wider": (1.15, 1.0, 1.0), "8% longer": (1.0, 1.08, 1.0), "flatter and narrower": (0.92, 1.0, 0.85),
             "15% longer": (1.0, 1.15, 1.0)}


@pytest.mark.parametrize("name", list(STRETCHES))
def test_found_on_faces_stretched_out_of_the_identities(ict, ict_triangles, name):
    """No identity is 15% wider than the generic face: the placement's own stretch along the face's axes
    takes it (a similarity alone put the eye corners 0.11 eye distances off on the wider face)."""
    import scan_match as S

    v = (ict.neutral - ict.neutral[ict.landmarks68[30]]) * STRETCHES[name]
    err = errors(find_landmarks(v, ict_triangles), S.true_landmarks(ict, v))
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, dict(zip(P.POINT_IDS, err.round(3)))


@pytest.fixture(scope="module", params=["latlong", "ico"])
def sample_mesh(request):
    from facedrive_addon.samples.head import HeadParams, make_head

    h = make_head(HeadParams(topology=request.param))
    tris = np.array([(f[0], f[k], f[k + 1]) for f in h.faces for k in range(1, len(f) - 1)])
    return request.param, h, find_landmarks(h.vertices, tris), find_landmarks(h.vertices, tris, h.colors)


def test_found_on_the_sample_head_and_the_second_mesh(sample_mesh):
    """Meshes not made from ICT (a signed-distance head: quads with split lips and holes for eyes, or
    triangles with fused lips): the eye openings, nose and lips are found (mean within the goal)."""
    name, h, found, _ = sample_mesh
    err = errors(found, h.landmarks)
    assert err.mean() <= GOAL_MEAN, (name, dict(zip(P.POINT_IDS, err.round(3))))
    eyes = [P.index_of(k) for k in ("P5", "P6", "P7", "P8", "P9", "P10")]
    assert err[eyes].max() <= GOAL_MEAN, (name, dict(zip(P.POINT_IDS, err.round(3))))


def test_every_point_within_the_goal_on_the_sample_meshes(sample_mesh):
    """With the meshes' own colour (their brows painted on): every point within the goal, the brows read
    from the paint. (From shape alone their brows' outer ends are placed 0.11 off: these brows sit lower
    over the eyes than the fitted face's.)"""
    name, h, _, found = sample_mesh
    err = errors(found, h.landmarks)
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, (name, dict(zip(P.POINT_IDS, err.round(3))))
    assert not found.unsure and any("read from the mesh's colour" in n for n in found.notes), found.notes


def test_what_is_not_confirmed_is_named(sample_mesh):
    _, _, found, _ = sample_mesh
    assert set(found.unsure) == {"P11", "P12", "P13", "P14"}
    assert any("brows" in n and "no colour" in n for n in found.notes)


def test_a_sphere_is_no_face():
    from facedrive_addon.samples.head import _icosphere

    v, f = _icosphere(4)
    with pytest.raises(ValueError, match="the mesh shows no face"):
        find_landmarks(np.asarray(v) * 0.1, np.asarray(f))


def test_bad_meshes_are_refused_with_the_reason():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    with pytest.raises(ValueError, match="flat"):
        find_landmarks(v, [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(ValueError, match="finite"):
        find_landmarks(np.full((4, 3), np.nan), [[0, 1, 2]])
    with pytest.raises(ValueError, match="vertices it does not have"):
        find_landmarks(v + [[0, 0, 0], [0, 0, 1], [0, 0, 2], [0, 0, 3]], [[0, 1, 9]])
    tet = v + [[0, 0, 0], [0, 0, 1], [0, 0, 2], [0, 0, 3]]
    with pytest.raises(ValueError, match="one RGB or RGBA per vertex"):
        find_landmarks(tet, [[0, 1, 2], [1, 3, 2]], np.ones((3, 3)))
    with pytest.raises(ValueError, match="colours must be finite"):
        find_landmarks(tet, [[0, 1, 2], [1, 3, 2]], np.full((4, 3), np.nan))


def test_the_template_file_is_what_the_script_derives(shared_data):
    """The shipped template is the derivation's output (modes compared up to their sign, which SVD does
    not fix), to the float32 it is stored in."""
    import derive_face_template as D

    fresh = D.face_template(shared_data / "ict_facekit")
    with np.load(TEMPLATE_FILE) as z:
        for k in ("points", "normals", "landmarks"):
            np.testing.assert_allclose(z[k], fresh[k], atol=1e-6)
        assert list(z["landmark_ids"]) == list(fresh["landmark_ids"])
        for a, b in zip(z["modes"], fresh["modes"]):
            sign = np.sign(np.sum(a * b))
            np.testing.assert_allclose(a, sign * b, atol=1e-6)
        assert "MIT" in str(z["source"])
