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
