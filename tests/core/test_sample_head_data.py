"""The shipped sample head is the code's own output (issue 17: adding it must not freeze the UI)."""
from __future__ import annotations

import numpy as np

from facedrive_addon.samples.head import SHIPPED, load_head, sample_head, source_digest

ROUNDING = 1e-12
"""Metres. The same code gives positions a rounding step apart on another CPU (numpy picks its SIMD
kernels by the machine); a stale file differs by far more."""


def test_the_shipped_head_is_what_the_code_builds(sample_head):
    built, _ = sample_head                                   # tests/conftest.py: make_head()
    with np.load(SHIPPED, allow_pickle=False) as d:
        assert str(d["digest"]) == source_digest(), "stale: run .venv/bin/python scripts/make_sample_head_data.py"
    shipped = load_head(SHIPPED)
    np.testing.assert_allclose(shipped.vertices, built.vertices, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(shipped.colors, built.colors, rtol=0, atol=ROUNDING)
    assert shipped.faces == [tuple(f) for f in built.faces]
    assert shipped.groups.keys() == built.groups.keys()
    for k in built.groups:
        np.testing.assert_array_equal(shipped.groups[k], built.groups[k])
    assert shipped.landmarks.keys() == built.landmarks.keys()
    for k in built.landmarks:
        np.testing.assert_allclose(shipped.landmarks[k], built.landmarks[k], rtol=0, atol=ROUNDING)
    assert shipped.notes == list(built.notes)


def test_the_default_head_comes_from_the_shipped_copy(monkeypatch):
    from facedrive_addon.samples import head as module

    def no_build(*a, **kw):
        raise AssertionError("the default head was built instead of read")

    monkeypatch.setattr(module, "make_head", no_build)
    assert len(sample_head().vertices) > 20000
