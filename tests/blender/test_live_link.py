"""The capture as ARKit weights in a Live Link Face CSV (issue 19, item 4: the export half): written from
the curves as the scene plays them, the animator's keys included, with the head's angles from the clip."""
from __future__ import annotations

import numpy as np
import pytest

from tests.blender.test_track_and_drive import drive_grid


def _read(path):
    from facedrive.facedrive_addon.core import arkit

    return arkit.read_live_link_csv(path.read_text())


def test_the_export_writes_every_frame_of_each_curve_as_its_arkit_shapes(bl, head, grid_clip, tmp_path):
    from facedrive.facedrive_addon.core import arkit

    scene = drive_grid(bl, head, grid_clip)
    scene.frame_set(40)
    head["fd_mouth"] = 0.7                                    # an animator's key over the fit
    head.keyframe_insert('["fd_mouth"]', frame=40)
    frames = range(scene.frame_start, scene.frame_end + 1)
    scene.frame_set(frames[-1])                               # the key's change evaluated before frame 1 is read
    played = {}
    for f in frames:
        scene.frame_set(f)
        played[f] = [head[p] for p in ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")]
    scene.frame_set(12)
    out = tmp_path / "capture.csv"
    assert bl.ops.facedrive.export_live_link(filepath=str(out)) == {"FINISHED"}
    assert scene.frame_current == 12
    cap = _read(out)
    assert len(cap.timecodes) == len(frames)
    col = {n: cap.weights[:, i] for i, n in enumerate(arkit.ARKIT_NAMES)}
    expect = np.array([played[f] for f in frames])
    for k, curve in enumerate(("mouth", "eye_l", "eye_r", "face", "brow")):
        for name, gain in arkit.DEFAULT_MAPPING[curve]:
            np.testing.assert_allclose(col[name], np.clip(gain * expect[:, k], 0, 1), atol=2e-6, err_msg=name)
    assert col["jawOpen"][40 - scene.frame_start] == pytest.approx(0.7, abs=2e-6)
    mapped = {n for t in arkit.DEFAULT_MAPPING.values() for n, _ in t}
    assert not any(col[n].any() for n in arkit.ARKIT_NAMES if n not in mapped)
    assert cap.timecodes[0] == "00:00:00:00.000"
    # The GRID speaker faces the camera and holds still: the head's angles are small but measured.
    assert np.all(np.isfinite(cap.head)) and np.abs(cap.head).max() < np.radians(10) and np.abs(cap.head).max() > 0


def test_without_curves_there_is_nothing_to_export(bl, head, tmp_path):
    out = tmp_path / "none.csv"
    assert not bl.ops.facedrive.export_live_link.poll()
    from facedrive.facedrive_addon import arkit_io
    from facedrive.facedrive_addon.errors import FaceDriveError

    with pytest.raises(FaceDriveError, match="no FaceDrive curves"):
        arkit_io.export_live_link(head, bl.context.scene, str(out))
    assert not out.exists()


def test_a_file_that_cannot_be_written_is_said_and_nothing_is_left(bl, head, grid_clip, tmp_path):
    """A folder that is a file (a mistyped path): the report says the file cannot be written, and no
    partial file or temporary one is left anywhere."""
    drive_grid(bl, head, grid_clip)
    blocker = tmp_path / "notes.txt"
    blocker.write_text("not a folder")
    before = sorted(tmp_path.iterdir())
    with pytest.raises(RuntimeError, match="cannot be written"):
        bl.ops.facedrive.export_live_link(filepath=str(blocker / "capture.csv"))
    assert sorted(tmp_path.iterdir()) == before and blocker.read_text() == "not a folder"
