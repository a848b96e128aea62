"""A scene rigged by an earlier release deforms as it did: version 1 of the rig definition is kept verbatim.

The reference figures are the deformation of a small sample head (88 × 56) by the rig of commit 57ed57c
(the last release with version 1 as its only rig), summed over the vertices: a change to version 1's
muscles, jaw or lids changes them. They are compared at float32's resolution of the total motion
(2⁻²³ × Σ|offset|): the per-frame function computes in float32, and a different order of its sums
(a faster layout) may move a figure by that much, where any change to the rig moves it by far more.
"""
import numpy as np
import pytest

from facedrive_addon.core.drive import FaceDriver
from facedrive_addon.core.rig_versions import FIRST_DEFINITION, RIG_VERSION, definition_of
from facedrive_addon.core.rigdef import DEFAULT_DEFINITION, build_rig
from facedrive_addon.samples.head import HeadParams, make_head

REFERENCE = {  # curves → (Σ|offset|, Σ offset², Σ z-offset), metres
    (1, 0, 0, 0, 0): (33.3621801, 0.725990379, -14.6748135),
    (0, 1, 0, 0, 0): (0.109869, 0.000382754, -0.0343053),
    (0, 0, 0, 1, 0): (6.0360301, 0.025751859, 2.1046884),
    (0, 0, 0, 0, 1): (4.2506811, 0.01921687, 1.5720464),
    (0.3, 0.5, 0.2, 0.7, 0.4): (12.9768478, 0.051402428, -1.6346344),
}


def _brows_as_recorded(params, landmarks) -> dict:
    """The landmarks with the brows placed as the sample generator placed them when the references were
    recorded (a ray from the head's centre through a point in front of the painted brow; since 1a2220e
    the brows are the surface in front of the paint): a rigged scene keeps the landmarks it stored, so
    what must not change is the deformation from those."""
    from facedrive_addon.samples.head import _brow_arch, _Shape

    shape = _Shape(params)
    out = dict(landmarks)
    for sx, mid_id, outer_id in ((1, "P11", "P13"), (-1, "P12", "P14")):
        for pid, bx in ((mid_id, 0.45), (outer_id, 0.97)):
            arch, _ = _brow_arch(params, bx)
            d = np.array([sx * (0.010 + 0.045 * bx), -0.08, float(arch)]) - shape.centre
            out[pid] = shape.cast(d[None] / np.linalg.norm(d))[0]
    return out


@pytest.fixture(scope="module")
def small_head():
    params = HeadParams(n_around=88, n_down=56)
    h = make_head(params)
    h.landmarks.update(_brows_as_recorded(params, h.landmarks))
    exclude = np.zeros(len(h.vertices), bool)
    exclude[h.groups["exclude"]] = True
    return h, exclude


def test_version_1_deforms_as_it_did(small_head):
    h, exclude = small_head
    rig = build_rig(h.vertices, h.landmarks, definition_of(1), exclude=exclude, edges=h.edges())
    drv = FaceDriver(h.vertices, rig)
    gains = np.ones(len(rig.muscles))          # what Blender drove version 1 with (every gain listed at 1)
    for curves, want in REFERENCE.items():
        o = drv.offsets(np.array(curves, float), gains).astype(np.float64)
        got = (np.abs(o).sum(), (o ** 2).sum(), o[:, 2].sum())
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=2.0 ** -23 * want[0], err_msg=str(curves))


REFERENCE_2 = {  # the same figures for version 2 (the scans' first fit), by the rig of commit 9abcbe9
    (1, 0, 0, 0, 0): (43.6442085, 1.11423354, -19.3431675),
    (0, 1, 0, 0, 0): (0.0965920094, 0.000456583011, -0.0648428665),
    (0, 0, 0, 1, 0): (18.0912926, 0.11429343, 5.57283541),
    (0, 0, 0, 0, 1): (3.63993636, 0.0241324396, 2.93471407),
    (0.3, 0.5, 0.2, 0.7, 0.4): (21.7058877, 0.109133751, -0.0582378537),
}

REFERENCE_3 = {  # the same figures for version 3 (the jaw's wider fade), by the rig of commit 67e9df8
    (1, 0, 0, 0, 0): (43.6143831, 1.08708106, -19.3857535),
    (0, 1, 0, 0, 0): (0.0965920078, 0.000456582972, -0.0648428609),
    (0, 0, 0, 1, 0): (18.0912929, 0.114293433, 5.5728355),
    (0, 0, 0, 0, 1): (3.63993625, 0.0241324383, 2.93471398),
    (0.3, 0.5, 0.2, 0.7, 0.4): (21.6591415, 0.107624444, -0.0299214906),
}


REFERENCE_4 = {  # the same figures for version 4 (lids that slide, the jaw drawing the skin above the slit), by the rig of commit ad061fe
    (1, 0, 0, 0, 0): (46.7580309, 1.13814023, -22.4616482),
    (0, 1, 0, 0, 0): (0.135315831, 0.000517138487, -0.0631560189),
    (0, 0, 0, 1, 0): (15.4177308, 0.0909597483, 6.41696927),
    (0, 0, 0, 0, 1): (3.31887254, 0.0148639724, 2.1972173),
    (0.3, 0.5, 0.2, 0.7, 0.4): (20.2456547, 0.0943265849, -0.402047716),
}


REFERENCE_5 = {  # the same figures for version 5 (the joins' harmonic smoothing), by the rig of commit 150a54a
    (1, 0, 0, 0, 0): (47.1028387, 1.14257958, -22.7051119),
    (0, 1, 0, 0, 0): (0.135315831, 0.000517138487, -0.0631560189),
    (0, 0, 0, 1, 0): (15.4177308, 0.0909597483, 6.41696927),
    (0, 0, 0, 0, 1): (3.31887254, 0.0148639724, 2.1972173),
    (0.3, 0.5, 0.2, 0.7, 0.4): (20.207213, 0.0939485929, -0.45762952),
}


REFERENCE_6 = {  # the same figures for version 6 (the joins' biharmonic smoothing, the brows' parts), by the rig of commit 6bd74d7
    (1, 0, 0, 0, 0): (47.0248893, 1.05984473, -23.2359588),
    (0, 1, 0, 0, 0): (0.135315831, 0.000517138487, -0.0631560189),
    (0, 0, 0, 1, 0): (15.4177308, 0.0909597483, 6.41696927),
    (0, 0, 0, 0, 1): (4.1117206, 0.0231431703, 3.11848791),
    (0.3, 0.5, 0.2, 0.7, 0.4): (20.1837167, 0.0901626043, -0.139881241),
}


REFERENCE_7 = {  # the same figures for version 7 (the medial frontalis on each side), by the rig of commit 1d92a9a
    (1, 0, 0, 0, 0): (47.0248893, 1.05984473, -23.2359588),
    (0, 1, 0, 0, 0): (0.135315831, 0.000517138487, -0.0631560189),
    (0, 0, 0, 1, 0): (15.4177308, 0.0909597483, 6.41696927),
    (0, 0, 0, 0, 1): (3.519318, 0.0229883415, 2.67333802),
    (0.3, 0.5, 0.2, 0.7, 0.4): (19.9493794, 0.0899693104, -0.317941195),
}


REFERENCE_8 = {  # the same figures for version 8 (the lips' seam told by reach), by the rig of commit 8478a42
    (1, 0, 0, 0, 0): (47.0006627, 1.06031586, -23.2136746),
    (0, 1, 0, 0, 0): (0.135315831, 0.000517138487, -0.0631560189),
    (0, 0, 0, 1, 0): (15.4177308, 0.0909597483, 6.41696927),
    (0, 0, 0, 0, 1): (3.519318, 0.0229883415, 2.67333802),
    (0.3, 0.5, 0.2, 0.7, 0.4): (19.9576544, 0.0900358103, -0.313310504),
}


@pytest.mark.parametrize("version, reference", [(2, REFERENCE_2), (3, REFERENCE_3), (4, REFERENCE_4),
                                                (5, REFERENCE_5), (6, REFERENCE_6), (7, REFERENCE_7),
                                                (8, REFERENCE_8)])
def test_fitted_versions_deform_as_they_did(small_head, version, reference):
    h, exclude = small_head
    rig = build_rig(h.vertices, h.landmarks, definition_of(version), exclude=exclude, edges=h.edges())
    drv = FaceDriver(h.vertices, rig)
    for curves, want in reference.items():
        o = drv.offsets(np.array(curves, float), rig.default_gains()).astype(np.float64)
        got = (np.abs(o).sum(), (o ** 2).sum(), o[:, 2].sum())
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=2.0 ** -23 * want[0], err_msg=str(curves))


def test_the_newest_version_is_the_default_definition():
    assert definition_of(RIG_VERSION) is DEFAULT_DEFINITION and definition_of(1) is FIRST_DEFINITION
    assert all(definition_of(v) != DEFAULT_DEFINITION for v in range(1, RIG_VERSION))
    with pytest.raises(ValueError, match=f"rig version {RIG_VERSION + 1} is not one this FaceDrive knows"):
        definition_of(RIG_VERSION + 1)
