"""The bake reproduces the driven face as plain shape-key blends, within its stated bound."""
import dataclasses

import numpy as np
import pytest

from facedrive_addon.core.bake import JAW_SAMPLES, LID_SAMPLES, bake_error_bound, bake_keys, bake_values
from facedrive_addon.core.drive import FaceDriver
from facedrive_addon.samples.performance import laugh


@pytest.mark.parametrize("mode", ["AMPLITUDE", "OPENING"])
def test_baked_blend_matches_the_driver(sample_head, mode):
    head, rig = sample_head
    rig = dataclasses.replace(rig, jaw=dataclasses.replace(rig.jaw, mode=mode))
    drv = FaceDriver(head.vertices, rig)
    gains = rig.default_gains() * np.linspace(0.5, 1.5, len(rig.muscles))
    keys = bake_keys(drv, gains)
    curves = laugh(60)
    values = bake_values(drv, keys, curves, gains=gains)
    stack = np.stack([k.offsets for k in keys])                 # (K, N, 3)
    bound = bake_error_bound(drv)
    e = np.linalg.norm(head.landmarks["P9"] - head.landmarks["P10"])
    assert 0 < bound < 1e-3 * e                                 # far below what anyone can see
    worst = 0.0
    for f in range(0, 60, 3):
        baked = np.tensordot(values[f], stack, axes=1)
        driven = drv.offsets(curves[f], gains)
        worst = max(worst, float(np.linalg.norm(baked - driven, axis=1).max()))
    assert worst <= bound + 1e-6, (worst, bound)
    assert values.min() >= 0 and values.max() <= 1
    assert len(keys) == len(rig.muscles) + JAW_SAMPLES + LID_SAMPLES * len(rig.eyelids)


def test_the_arkit_shapes_split_each_channel_by_side_and_muscle():
    """A left and a right smile make the face curve's shape (the shared muscles at half gain each: the
    muscles' fields are linear in the gain up to float32); the brow's inner and outer parts are their
    own muscles'; every shape moves the face."""
    from facedrive_addon.core.bake import ARKIT_BAKE, arkit_shapes
    from facedrive_addon.core.drive import FaceDriver
    from facedrive_addon.core.rigdef import build_rig
    from facedrive_addon.samples.head import HeadParams, make_head

    h = make_head(HeadParams(n_around=88, n_down=56))
    exclude = np.zeros(len(h.vertices), bool)
    exclude[h.groups["exclude"]] = True
    drv = FaceDriver(h.vertices, build_rig(h.vertices, h.landmarks, exclude=exclude, edges=h.edges()))
    shapes = arkit_shapes(drv)
    assert set(shapes) == set(ARKIT_BAKE)
    assert all(np.abs(o).max() > 1e-4 for o in shapes.values()), {k: float(np.abs(o).max()) for k, o in shapes.items()}
    face = drv.offsets(np.array([0, 0, 0, 1.0, 0]))
    both = shapes["mouthSmileLeft"] + shapes["mouthSmileRight"]
    assert np.abs(both - face).max() <= 1e-3 * np.abs(face).max()
    left = shapes["mouthSmileLeft"]
    x = h.vertices[:, 0] - h.landmarks["N"][0]
    assert np.abs(left[x > 0.02]).sum() > 5 * np.abs(left[x < -0.02]).sum()     # the subject's left (+x) moves
