"""Rotation of weighted vertices (jaw and lids): against scipy's rotations, one rotor and several at once."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facedrive_addon.core.rotation import Rotor, RotorSet, series_terms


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


def test_a_rotor_set_turns_each_rotor_by_its_own_angle_even_where_rotors_share_vertices():
    rest = _rest()
    rng = np.random.default_rng(2)
    rotors, specs = [], []
    for i in range(4):
        w = rng.uniform(0, 1, len(rest)) * (rng.uniform(0, 1, len(rest)) < 0.4)   # overlapping supports
        pivot, axis = rng.normal(0, 1, 3), rng.normal(0, 1, 3)
        rotors.append(Rotor(rest, pivot, axis, w))
        specs.append((pivot, axis, w))
    angles = [0.3, -0.2, 0.0, 0.5]
    bank = RotorSet(rotors)
    got = np.zeros_like(rest)
    np.add.at(got, bank.index, bank.local_offsets(angles))
    want = sum(_expected(rest, p, a, w, ang) for (p, a, w), ang in zip(specs, angles))
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-6)
    with pytest.raises(ValueError, match="4 finite"):
        bank.local_offsets([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="4 finite"):
        bank.local_offsets([0.1, 0.2, 0.3, float("nan")])


@pytest.mark.parametrize("max_angle", [0.35, 1.2, 3.0])
def test_a_rotors_series_turns_as_the_rotor_does_up_to_its_largest_angle(max_angle):
    """The polynomial the per-frame function uses for the jaw, against scipy's rotations in float64:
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
    with pytest.raises(ValueError, match="> 0"):
        r.series(0.0)
