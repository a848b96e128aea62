"""Fixtures shared by all tests. Nothing here imports bpy: core tests run without Blender."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def shared_data_dir() -> Path | None:
    """``../shared/data`` beside the clone (or ``$FACEDRIVE_SHARED_DATA``), if it is there."""
    env = os.environ.get("FACEDRIVE_SHARED_DATA")
    for cand in ([Path(env)] if env else []) + [REPO.parent / "shared" / "data"]:
        if cand.is_dir():
            return cand
    return None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    d = shared_data_dir()
    if d is None:
        if os.environ.get("CI"):
            pytest.fail("../shared/data is missing on CI, where the real footage must be present")
        pytest.skip("real footage ../shared/data is not beside this clone (set FACEDRIVE_SHARED_DATA)")
    return d


@pytest.fixture(scope="session")
def fgnet(shared_data):
    """The FGNet talking-face sequence: (frame paths, (1000, 68, 2) landmarks)."""
    import numpy as np

    root = shared_data / "fgnet_talking_face_dev"
    frames = sorted((root / "frames").glob("franck_*.jpg"))
    landmarks = np.load(root / "landmarks68_frames0000-0999.npy")
    return frames, landmarks


@pytest.fixture(scope="session")
def sample_head():
    """The project's own sample head (core arrays) and its rig, built once per test session."""
    import numpy as np

    from facedrive_addon.samples.head import make_head
    from facedrive_addon.core.rigdef import build_rig

    head = make_head()
    exclude = np.zeros(len(head.vertices), bool)
    exclude[head.groups["exclude"]] = True
    rig = build_rig(head.vertices, head.landmarks, exclude=exclude, edges=head.edges())
    return head, rig
