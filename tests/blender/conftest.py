"""Blender tests: the real ``bpy`` module, each test from a clean file, the add-on registered once.

The add-on is imported the way Blender imports an extension: as a package (the repository root,
through a symlink named ``facedrive`` in a temporary folder on ``sys.path``).
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def addon():
    home = Path(tempfile.mkdtemp(prefix="facedrive-addon-"))
    os.environ.setdefault("BLENDER_USER_RESOURCES", str(home / "user"))   # never the real user config
    import bpy  # noqa: F401  (the real module)

    (home / "facedrive").symlink_to(REPO, target_is_directory=True)
    sys.path.insert(0, str(home))
    import facedrive

    facedrive.register()
    yield facedrive
    facedrive.unregister()
    sys.path.remove(str(home))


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
