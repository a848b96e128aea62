"""Blender tests: the real ``bpy`` module, each test from a clean file, the add-on registered once.

The add-on is imported the way Blender imports an extension: as a package (the repository root,
through a symlink named ``facedrive`` in a temporary folder on ``sys.path``; scripts/_addon.py).
The built extension zip, installed as a user installs it, is tested in tests/install/.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def addon():
    sys.path.insert(0, str(REPO / "scripts"))
    from _addon import import_addon

    facedrive = import_addon()
    yield facedrive
    facedrive.unregister()


@pytest.fixture
def bl(addon):
    """A clean file with the add-on registered; returns bpy."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy


@pytest.fixture
def head(bl):
    """The sample head, active and selected."""
    bl.ops.facedrive.add_sample_head()
    return bl.context.active_object


@pytest.fixture
def grid_clip(shared_data):
    return shared_data / "grid_corpus" / "bbaf2n.mpg"


def key_co(kb):
    import numpy as np

    co = np.empty(len(kb.data) * 3, np.float32)
    kb.data.foreach_get("co", co)
    return co.reshape(-1, 3)


def vertex_co(me):
    import numpy as np

    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)
