import math

import numpy as np
import pytest

from facedrive_addon.core.muscles import (LinearMuscle, MuscleField, SheetMuscle, SphincterMuscle,
                                          angular_factor, radial_factor)

THETA = math.radians(30)


def cloud(n=4000, seed=0, scale=2.0):
    return np.random.default_rng(seed).uniform(-scale, scale, (n, 3))


def zygomatic(side=1.0):
    return LinearMuscle("zyg.L" if side > 0 else "zyg.R", origin=(side * 1.0, 0.0, 0.5), insertion=(side * 0.3, -0.8, 0.6),
                        zone_angle=THETA, r_start=1.0, r_finish=1.5, k=0.8)


def test_boundary_values_of_eqs_2_and_3():
    assert angular_factor(0.0, THETA) == 1.0
    assert angular_factor(THETA, THETA) == 0.0
    assert radial_factor(0.0, 1.0, 1.5) == 0.0
    assert radial_factor(1.0, 1.0, 1.5) == 1.0
    assert radial_factor(1.5, 1.0, 1.5) == 0.0
    assert radial_factor(2.0, 1.0, 1.5) == 0.0
    d = np.linspace(0, 1.5, 301)
    r = radial_factor(d, 1.0, 1.5)
    assert np.all(np.diff(r[d <= 1.0]) >= 0) and np.all(np.diff(r[d >= 1.0]) <= 0)


def test_equation_1_at_a_vertex():
    m = zygomatic()
    o, ax = np.array(m.origin), np.subtract(m.insertion, m.origin)
    ax /= np.linalg.norm(ax)
    perp = np.cross(ax, [0, 0, 1.0])
    perp /= np.linalg.norm(perp)
    a, d = math.radians(12), 1.2
    p = o + d * (math.cos(a) * ax + math.sin(a) * perp)
    expected = m.k * math.cos(a / THETA * math.pi / 2) * math.cos((d - 1.0) / 0.5 * math.pi / 2) * (o - p) / d
    np.testing.assert_allclose(m.unit_field(p[None])[0], expected, atol=1e-12)


def test_zero_contraction_moves_nothing():
    pts = cloud()
    field = MuscleField(pts, [zygomatic(), zygomatic(-1.0)])
    assert np.all(field.apply([0.0, 0.0]) == 0.0)


def test_outside_the_cone_or_beyond_rf_nothing_moves():
    m = zygomatic()
    pts = cloud(20000)
    disp = m.unit_field(pts)
    v = pts - np.array(m.origin)
    d = np.linalg.norm(v, axis=1)
    ax = np.subtract(m.insertion, m.origin) / np.linalg.norm(np.subtract(m.insertion, m.origin))
    alpha = np.arccos(np.clip(v @ ax / d, -1, 1))
    outside = (alpha > THETA) | (d > m.r_finish)
    assert outside.sum() > 1000 and (~outside).sum() > 100
    assert np.all(disp[outside] == 0.0)
    moved = np.linalg.norm(disp, axis=1) > 0
    assert np.all(~outside[moved])
    # Every moved vertex moves toward the origin, by at most k.
    assert np.all(np.einsum("ij,ij->i", disp[moved], -v[moved]) > 0)
    assert np.linalg.norm(disp, axis=1).max() <= m.k + 1e-12


def test_mirrored_muscle_gives_the_mirrored_field():
    pts = cloud(5000, seed=2)
    flip = np.array([-1.0, 1.0, 1.0])
    left = zygomatic(1.0).unit_field(pts)
    right = zygomatic(-1.0).unit_field(pts * flip)
    np.testing.assert_allclose(right, left * flip, atol=1e-12)
    s = SheetMuscle("s", (0.4, -1, 0), (0.4, 0, 0.2), (1, 0, 0), 0.3, 0.8, 1.2, 0.5)
    s_m = SheetMuscle("s", (-0.4, -1, 0), (-0.4, 0, 0.2), (-1, 0, 0), 0.3, 0.8, 1.2, 0.5)
    np.testing.assert_allclose(s_m.unit_field(pts * flip), s.unit_field(pts) * flip, atol=1e-12)


def test_summing_is_independent_of_muscle_order_and_linear():
    pts = cloud(6000, seed=3)
    ms = [zygomatic(), zygomatic(-1.0),
          SphincterMuscle("oo", (0, -0.8, 0.6), (1, 0, 0), (0, 1, 0), 0.6, 0.3, 0.4),
          SheetMuscle("dli", (0, -1.6, 0.5), (0, -0.9, 0.6), (1, 0, 0), 0.3, 0.6, 0.9, 0.3)]
    c = np.array([0.1, 0.05, 0.02, 0.07])
    order = [2, 0, 3, 1]
    a = MuscleField(pts, ms).apply(c)
    b = MuscleField(pts, [ms[i] for i in order]).apply(c[order])
    np.testing.assert_allclose(a, b, atol=1e-7)
    single = sum(MuscleField(pts, [m]).apply([x]) for m, x in zip(ms, c))
    np.testing.assert_allclose(a, single, atol=1e-7)
    np.testing.assert_allclose(MuscleField(pts, ms).apply(2 * c), 2 * a, atol=1e-6)


def test_per_vertex_exclusion():
    pts = cloud(3000, seed=4)
    m = zygomatic()
    moved = np.flatnonzero(np.linalg.norm(m.unit_field(pts), axis=1) > 0)
    field = MuscleField(pts, [m], exclude=[moved[:10]])
    out = field.apply([0.1])
    assert np.all(out[moved[:10]] == 0) and np.all(np.linalg.norm(out[moved[10:]], axis=1) > 0)


def test_sphincter():
    m = SphincterMuscle("oo", (0, 0, 0), (1, 0, 0), (0, 1, 0), semi_x=2.0, semi_y=1.0, depth=0.5, k=1.0)
    pts = np.array([[1.0, 0, 0], [0, 0.5, 0], [1.0, 0, 0.25], [2.0, 0, 0], [0, 1.2, 0], [1.0, 0, 0.6], [0, 0, 0]])
    d = m.unit_field(pts)
    np.testing.assert_allclose(d[0], [-0.5, 0, 0], atol=1e-12)           # f = 1 − 1/2, toward c
    np.testing.assert_allclose(d[1], [0, -0.5, 0], atol=1e-12)
    np.testing.assert_allclose(d[2], [-0.5 * math.cos(math.pi / 4), 0, 0], atol=1e-12)   # depth falloff
    assert np.all(d[3:] == 0)                                             # on/over the ellipse, too deep, centre


def test_sheet():
    m = SheetMuscle("s", origin=(0, 0, 0), insertion=(0, 1, 0), width_axis=(1, 0, 0), half_width=0.5,
                    r_start=1.0, r_finish=1.5, depth=0.2)
    pts = np.array([[0, 1.0, 0], [0.25, 1.0, 0], [0, 0.5, 0], [0.6, 1.0, 0], [0, 1.6, 0], [0, -0.1, 0],
                    [0, 1.0, 0.3]])
    d = m.unit_field(pts)
    np.testing.assert_allclose(d[0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(d[1], [0, -math.cos(math.pi / 4), 0], atol=1e-12)
    np.testing.assert_allclose(d[2], [0, -math.cos(math.pi / 4), 0], atol=1e-12)
    assert np.all(d[3:] == 0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(insertion=(1.0, 0.0, 0.5)), "zero length"),
    (dict(r_start=1.5, r_finish=1.5), "R_f"),
    (dict(r_start=2.0, r_finish=1.5), "R_f"),
    (dict(zone_angle=0.0), r"\(0, π\)"),
    (dict(zone_angle=math.pi), r"\(0, π\)"),
    (dict(r_start=0.0), "r_start"),
    (dict(origin=(np.nan, 0, 0)), "origin"),
    (dict(k=float("inf")), "k"),
])
def test_bad_muscles(kwargs, match):
    base = dict(name="m", origin=(1.0, 0.0, 0.5), insertion=(0.3, -0.8, 0.6), zone_angle=THETA,
                r_start=1.0, r_finish=1.5)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        LinearMuscle(**base)


def test_bad_rest_and_contractions():
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        MuscleField(np.zeros((10, 2)), [zygomatic()])
    bad = cloud(10)
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        MuscleField(bad, [zygomatic()])
    field = MuscleField(cloud(10), [zygomatic()])
    with pytest.raises(ValueError, match=r"\(1,\)"):
        field.apply([0.1, 0.2])
    with pytest.raises(ValueError, match="NaN"):
        field.apply([np.nan])
    with pytest.raises(ValueError, match="unique"):
        MuscleField(cloud(10), [zygomatic(), zygomatic(1.0)])
    with pytest.raises(ValueError, match="zero length"):
        SheetMuscle("s", (0, 0, 0), (0, 0, 0), (1, 0, 0), 0.5, 1.0, 1.5, 0.2)
