"""Rotation of weighted vertices (jaw and lids): against scipy's rotations, exactly and as a series."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facedrive_addon.core.rotation import Rotor, frame_terms, series_terms


def _rest(n=400, seed=0):
    return np.random.default_rng(seed).normal(0.0, 1.0, (n, 3))


def _expected(rest, pivot, axis, weights, angle):
    """Each vertex turned by its own weight × angle with scipy, in float64."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    rot = Rotation.from_rotvec(np.outer(np.asarray(weights, float) * angle, k))
    return rot.apply(rest - pivot) + pivot - rest


def test_a_rotor_turns_each_vertex_by_its_weight():
    rest = _rest()
    w = np.random.default_rng(1).uniform(0, 1, len(rest)) * (np.arange(len(rest)) % 3 != 0)
    pivot, axis = np.array([0.1, -0.2, 0.3]), np.array([1.0, 0.2, -0.1])
    r = Rotor(rest, pivot, axis, w)
    got = r.offsets(0.4)
    # float32 offsets of unit-sized vectors: a few float32 ulps.
    np.testing.assert_allclose(got, _expected(rest, pivot, axis, w, 0.4), rtol=0, atol=1e-6)
    assert np.all(got[w == 0] == 0)
    out = np.ones((r.index.size, 3), np.float32)
    r.local_offsets(0.4, out=out)
    np.testing.assert_allclose(out - 1, got[r.index], rtol=0, atol=1e-6)


def test_one_frames_terms_are_the_series_terms():
    for n in (1, 4, 6, 9):
        for t in (0.0, 0.13, 0.5, 0.77, 1.0):
            np.testing.assert_allclose(frame_terms(t, n), series_terms(np.array([t]), n)[0], rtol=0, atol=1e-14)
            np.testing.assert_array_equal(series_terms(t, n), frame_terms(t, n))
        assert frame_terms(0.0, n) == [0.0] * n                  # no turn, exactly no offset


@pytest.mark.parametrize("max_angle", [0.35, 1.2, 3.0, -0.6])
def test_a_rotors_series_turns_as_the_rotor_does_up_to_its_largest_angle(max_angle):
    """The polynomial the per-frame function uses for the jaw and the lids (a negative largest angle: a
    lower lid), against scipy's rotations in float64:
    within the bound the series is fitted to (float32's epsilon times each vertex's distance from the
    axis) plus the tolerance the exact turn has in float32 for vectors of this size (the test above)."""
    rest = _rest(2000, seed=3)
    w = np.random.default_rng(4).uniform(0, 1, len(rest)) * (np.arange(len(rest)) % 4 != 0)
    pivot, axis = np.array([0.2, 0.1, -0.3]), np.array([0.3, 1.0, 0.2])
    r = Rotor(rest, pivot, axis, w)
    rows = r.series(max_angle)
    k = axis / np.linalg.norm(axis)
    v = rest[r.index] - pivot
    distance = np.linalg.norm(v - np.outer(v @ k, k), axis=1)
    for angle in np.linspace(0.0, max_angle, 33):
        got = (series_terms(angle / max_angle, rows.shape[0]).astype(np.float32) @ rows).reshape(-1, 3)
        want = _expected(rest, pivot, axis, w, angle)[r.index]
        err = np.linalg.norm(got - want, axis=1)
        assert np.all(err <= 2.0 ** -23 * distance + 1e-6), (angle, float((err / distance).max()))
    with pytest.raises(ValueError, match="not 0"):
        r.series(0.0)
